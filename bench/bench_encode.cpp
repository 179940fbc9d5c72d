// Benchmark of signature extraction (deepsig/learn/encoder.hpp) in the paper's configuration:
// MultiChannelEncoder<CmuLayout> = 5 channels (7, 7, 4, 4, 15 DOFs) x 50 frames, stacks
// 200-128-64-32, Signature160. items_per_second = segments encoded per second, one thread.
//
// Baselines in the same binary: encode_one() in a loop with a reused workspace (no batching:
// every layer is a matrix-vector product), and, when Eigen is available, the same mean-field forward pass with
// Eigen products on the same weights (standardize, 4 layers of sigmoid(x W + b), threshold).
// Weights are random (N(0, 0.05^2)): encoding cost does not depend on the values.
// BM_TrainPaperEncoder times training the same configuration once (20 s to 2.5 minutes per
// thread count depending on the flags, docs/benchmarks.md; filter it out with --benchmark_filter=Encode).
#include <deepsig/learn/encoder.hpp>
#include <deepsig/motion/cmu_layout.hpp>

#include <benchmark/benchmark.h>

#include "bench_kernel_set.hpp"

#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "eigen_prelude.hpp"

namespace {

using Encoder = deepsig::MultiChannelEncoder<deepsig::CmuLayout>;
constexpr std::size_t kSegments = 16045;

struct Fixture {
  Encoder encoder;
  std::array<deepsig::Matrix<float>, 5> inputs;
  Fixture() {
    deepsig::Rng rng(1);
    for (std::size_t c = 0; c < 5; ++c) {
      auto& st = encoder.stack(c);
      st.bottom().initialize(rng, 0.05f);
      for (std::size_t l = 1; l < 4; ++l) st.upper(l).initialize(rng, 0.05f);
      inputs[c] = deepsig::Matrix<float>(kSegments, Encoder::input_size(c));
      for (std::size_t r = 0; r < kSegments; ++r) {
        for (float& x : inputs[c].row(r)) x = static_cast<float>(rng.normal(0.0, 30.0));
      }
      encoder.standardizer(c).fit(inputs[c]);
    }
  }
  Encoder::ChannelInputs views() const {
    Encoder::ChannelInputs v;
    for (std::size_t c = 0; c < 5; ++c) v[c] = inputs[c].view();
    return v;
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

std::int64_t input_bytes_per_segment() {
  std::size_t n = 0;
  for (std::size_t c = 0; c < 5; ++c) n += Encoder::input_size(c);
  return static_cast<std::int64_t>(n * sizeof(float));
}

void BM_EncodeBatch(benchmark::State& state) {
  const BenchKernelSet isa(state, state.range(2));
  const Fixture& f = fixture();
  const auto n = static_cast<std::size_t>(state.range(0));
  const bool reuse = state.range(1) != 0;
  std::vector<deepsig::Signature160> out(n);
  Encoder::ChannelInputs v = f.views();
  for (auto& m : v) m = m.rows_range(0, n);
  deepsig::EncoderWorkspace work;
  for (auto _ : state) {
    if (reuse) {
      f.encoder.encode(v, out, work);
    } else {
      f.encoder.encode(v, out);  // allocates its buffers per call
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(n) * input_bytes_per_segment());
}
// Arguments: segments, reuse_workspace, isa (0 baseline, 1 avx2, 2 avx512).
BENCHMARK(BM_EncodeBatch)
    ->ArgsProduct({{256, static_cast<std::int64_t>(kSegments)}, {0, 1}, {0, 1, 2}})
    ->ArgNames({"segments", "reuse_workspace", "isa"})
    ->Unit(benchmark::kMillisecond);

// Training the whole paper configuration once: 5 channels x 4 layers x 50 epochs of greedy
// CD-1 on the 16,045 segments (the first layers see 350, 350, 200, 200 and 750 inputs), with the
// defaults of EncoderTrainOptions; Arg = channels trained in parallel. One iteration; Time is
// the whole train() call, counter epochs = RBM epochs run.
void BM_TrainPaperEncoder(benchmark::State& state) {
  const Fixture& f = fixture();
  const Encoder::ChannelInputs data = f.views();
  for (auto _ : state) {
    Encoder e;
    deepsig::EncoderTrainOptions opt;
    opt.threads = static_cast<unsigned>(state.range(0));
    const auto report = e.train(data, opt);
    state.counters["epochs"] = static_cast<double>(report.epochs.size());
    benchmark::DoNotOptimize(e);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kSegments));
}
BENCHMARK(BM_TrainPaperEncoder)->Arg(1)->Arg(2)->ArgName("threads")->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);

void BM_EncodeOneByOne(benchmark::State& state) {
  const BenchKernelSet isa(state, state.range(0));
  const Fixture& f = fixture();
  const std::size_t n = 2000;
  deepsig::EncoderWorkspace work;
  for (auto _ : state) {
    for (std::size_t r = 0; r < n; ++r) {
      const auto s = f.encoder.encode_one({f.inputs[0].row(r), f.inputs[1].row(r), f.inputs[2].row(r),
                                           f.inputs[3].row(r), f.inputs[4].row(r)},
                                          work);
      benchmark::DoNotOptimize(s);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(n) * input_bytes_per_segment());
}
BENCHMARK(BM_EncodeOneByOne)->DenseRange(0, 2)->ArgName("isa")->Unit(benchmark::kMillisecond);

#if defined(DEEPSIG_HAVE_EIGEN)
using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void BM_EncodeBatch_Eigen(benchmark::State& state) {
  Eigen::setNbThreads(1);
  const Fixture& f = fixture();
  const Eigen::Index chunk = 256;
  struct Layer {
    RowMat w;
    Eigen::RowVectorXf b;
  };
  std::array<std::vector<Layer>, 5> layers;
  std::array<Eigen::RowVectorXf, 5> mean, inv_std;
  for (std::size_t c = 0; c < 5; ++c) {
    const auto& st = f.encoder.stack(c);
    auto add = [&](const auto& rbm) {
      Layer l{RowMat(rbm.visible(), rbm.hidden()), Eigen::RowVectorXf(rbm.hidden())};
      for (std::size_t i = 0; i < rbm.visible(); ++i) {
        for (std::size_t j = 0; j < rbm.hidden(); ++j) l.w(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rbm.weights()(i, j);
      }
      for (std::size_t j = 0; j < rbm.hidden(); ++j) l.b(static_cast<Eigen::Index>(j)) = rbm.hidden_bias()[j];
      layers[c].push_back(std::move(l));
    };
    add(st.bottom());
    for (std::size_t l = 1; l < 4; ++l) add(st.upper(l));
    const auto& sd = f.encoder.standardizer(c);
    mean[c] = Eigen::Map<const Eigen::RowVectorXf>(sd.mean().data(), static_cast<Eigen::Index>(sd.size()));
    inv_std[c] = Eigen::Map<const Eigen::RowVectorXf>(sd.stddev().data(), static_cast<Eigen::Index>(sd.size())).cwiseInverse();
  }
  std::vector<deepsig::Signature160> out(kSegments);
  auto sigmoid = [](float s) { return 1.0f / (1.0f + std::exp(-s)); };
  std::array<RowMat, 4> act;
  RowMat x;
  for (auto _ : state) {
    for (std::size_t c = 0; c < 5; ++c) {
      const auto& in = f.inputs[c];
      Eigen::Map<const RowMat> all(in.data(), static_cast<Eigen::Index>(in.rows()), static_cast<Eigen::Index>(in.cols()));
      for (Eigen::Index start = 0; start < static_cast<Eigen::Index>(kSegments); start += chunk) {
        const Eigen::Index n = (std::min)(chunk, static_cast<Eigen::Index>(kSegments) - start);
        x = ((all.middleRows(start, n).rowwise() - mean[c]).array().rowwise() * inv_std[c].array()).matrix();
        const RowMat* prev = &x;
        for (std::size_t l = 0; l < 4; ++l) {
          act[l].noalias() = *prev * layers[c][l].w;
          act[l] = (act[l].rowwise() + layers[c][l].b).unaryExpr(sigmoid);
          prev = &act[l];
        }
        for (Eigen::Index r = 0; r < n; ++r) {
          std::uint64_t code = 0;
          for (Eigen::Index j = 0; j < 32; ++j) code |= static_cast<std::uint64_t>(act[3](r, j) > 0.5f) << j;
          out[static_cast<std::size_t>(start + r)].set_channel(c, code);
        }
      }
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kSegments));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(kSegments) * input_bytes_per_segment());
}
BENCHMARK(BM_EncodeBatch_Eigen)->Unit(benchmark::kMillisecond);
#endif

}  // namespace

BENCHMARK_MAIN();
