// Peak memory of training (issue 11, "training that streams"): Model::train in the configuration
// of `deepsig train` (the CMU layout, positions features, 50 frames: channel inputs of 600, 600,
// 600, 600 and 750 values; layers 200-128-64-32; fine-tuning on; two channels in parallel),
// against the number of segments, for three ways of giving it the data:
//
//   mode 0  "matrix, every layer cached": the features in memory (one matrix per channel) and
//           layer_cache_bytes = SIZE_MAX, so every upper layer's input is kept as a matrix.
//           Before streaming, train() did this and also kept a standardized copy of each
//           channel it was training (n x input floats more per channel in flight).
//   mode 1  "matrix, default": the features in memory, the default 256 MiB layer cache.
//   mode 2  "streamed": rows made on demand by a RowSource (nothing stored) and
//           layer_cache_bytes = 0: training's own memory.
//
// Each measurement runs in a child process (fork) and reports that process's peak resident set
// (getrusage via wait4: ru_maxrss), so one case's memory does not hide the next one's. The rows
// are synthetic (four classes of rows with a per-row wobble, the shape of standardized mocap
// features); memory does not depend on the values. Each layer trains for ONE epoch and
// fine-tuning for one: peak memory does not depend on the number of epochs, the time does.
// The time column is one epoch per layer, so it is not a training-time claim.
//
// Run (1M segments streamed takes a few minutes on 2 cores; the matrix modes stop at 100k,
// since 1M segments of features alone are 12.6 GB):
//   build/bench/bench_train_memory
#include <benchmark/benchmark.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <vector>

#include "deepsig/learn/model.hpp"
#include "deepsig/motion/cmu_layout.hpp"

// DEEPSIG_TRAIN_MEMORY_BEFORE: the same measurement of modes 0 and 1 compiled against the
// headers from before streaming (commit c2b3b27, which has no RowSource), for the "before"
// column of docs/scale.md:
//   git -C . archive c2b3b27 include | tar -x -C /tmp/before
//   g++ -std=c++20 -O2 -DNDEBUG -DDEEPSIG_TRAIN_MEMORY_BEFORE -I/tmp/before/include
//       bench/bench_train_memory.cpp -lbenchmark -lpthread -o /tmp/before/bench_train_memory
// (one command line).
#if !defined(DEEPSIG_TRAIN_MEMORY_BEFORE)
#include "deepsig/learn/row_source.hpp"
#endif

namespace {

#if defined(DEEPSIG_TRAIN_MEMORY_BEFORE)
#define DEEPSIG_OVERRIDE_
struct SyntheticBase {};
#else
#define DEEPSIG_OVERRIDE_ override
using SyntheticBase = deepsig::RowSource;
#endif

class SyntheticRows final : public SyntheticBase {
 public:
  SyntheticRows(std::size_t rows, std::size_t cols, std::uint64_t salt) : rows_(rows), cols_(cols), salt_(salt) {}
  [[nodiscard]] std::size_t rows() const noexcept DEEPSIG_OVERRIDE_ { return rows_; }
  [[nodiscard]] std::size_t cols() const noexcept DEEPSIG_OVERRIDE_ { return cols_; }
  void gather(std::span<const std::uint32_t> idx, deepsig::MatrixView<float> out) DEEPSIG_OVERRIDE_ {
    for (std::size_t i = 0; i < idx.size(); ++i) fill(idx[i], out.row(i));
  }
  void read(std::size_t first, deepsig::MatrixView<float> out) DEEPSIG_OVERRIDE_ {
    for (std::size_t i = 0; i < out.rows(); ++i) fill(first + i, out.row(i));
  }
  void fill(std::size_t r, std::span<float> row) const {
    const double cls = static_cast<double>((r * 2654435761u + salt_) % 4);
    for (std::size_t c = 0; c < row.size(); ++c) {
      const double wobble = std::sin(0.37 * static_cast<double>(r) + 1.3 * static_cast<double>(c + salt_));
      row[c] = static_cast<float>(0.5 * cls * static_cast<double>(c % 3 + 1) - 0.75 + 0.3 * wobble);
    }
  }

 private:
  std::size_t rows_, cols_;
  std::uint64_t salt_;
};

deepsig::Model paper_model() {
  return deepsig::Model(deepsig::make_layout_spec<deepsig::CmuLayout>(),
                        deepsig::FeatureSpec{deepsig::FeatureKind::positions, 50}, {200, 128, 64, 32});
}

// The child's work: train once in `mode` on n rows. Returns 0 on success.
int train_once(std::size_t n, int mode) {
  deepsig::Model model = paper_model();
  deepsig::EncoderTrainOptions o;
  o.threads = 2;
  o.layers.gaussian.epochs = 1;
  o.layers.bernoulli.epochs = 1;
  o.finetune.epochs = 1;
  std::vector<std::unique_ptr<SyntheticRows>> gen;
  for (std::size_t c = 0; c < model.channels(); ++c) {
    gen.push_back(std::make_unique<SyntheticRows>(n, model.input_size(c), c));
  }
#if defined(DEEPSIG_TRAIN_MEMORY_BEFORE)
  if (mode == 2) return 3;  // no streaming before
#else
  o.layers.layer_cache_bytes = mode == 0 ? std::numeric_limits<std::size_t>::max()
                               : mode == 1 ? deepsig::StackTrainOptions{}.layer_cache_bytes
                                           : 0;
  if (mode == 2) {
    std::vector<deepsig::RowSource*> sources;
    for (auto& g : gen) sources.push_back(g.get());
    return model.train(std::span<deepsig::RowSource* const>(sources), o).stopped ? 1 : 0;
  }
#endif
  std::vector<deepsig::Matrix<float>> data;
  std::vector<deepsig::MatrixView<const float>> views;
  for (std::size_t c = 0; c < model.channels(); ++c) {
    data.emplace_back(n, model.input_size(c));
    for (std::size_t r = 0; r < n; ++r) gen[c]->fill(r, data.back().row(r));
  }
  for (const auto& m : data) views.push_back(m.view());
  return model.train(views, o).stopped ? 1 : 0;
}

void BM_TrainPeakMemory(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const int mode = static_cast<int>(state.range(1));
  long peak_kb = 0;
  for (auto _ : state) {
    std::fflush(nullptr);
    const pid_t pid = fork();
    if (pid < 0) {
      state.SkipWithError("fork failed");
      return;
    }
    if (pid == 0) {
      int rc = 2;
      try {
        rc = train_once(n, mode);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "training failed: %s\n", e.what());
      }
      std::_Exit(rc);
    }
    int status = 0;
    rusage ru{};
    if (wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      state.SkipWithError("the training child failed");
      return;
    }
    peak_kb = ru.ru_maxrss;
  }
  const double peak = static_cast<double>(peak_kb) * 1024.0;
  state.counters["peak_MB"] = peak / 1e6;
  state.counters["peak_B_per_segment"] = peak / static_cast<double>(n);
}

}  // namespace

BENCHMARK(BM_TrainPeakMemory)
    ->ArgNames({"segments", "mode"})
    ->Args({10'000, 0})->Args({10'000, 1})->Args({10'000, 2})
    ->Args({100'000, 0})->Args({100'000, 1})->Args({100'000, 2})
    ->Args({1'000'000, 2})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

BENCHMARK_MAIN();
