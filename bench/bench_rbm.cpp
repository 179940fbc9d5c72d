// Benchmark of one CD-1 training epoch (deepsig/learn/rbm.hpp) in the paper's largest layer:
// 16,045 segments (the CMU database of section 5.1) x 750 standardized inputs (torso channel,
// 50 frames x 15 DOFs) -> 200 hidden units, mini-batches of 100, one thread.
//
// Baseline in the same binary (when Eigen is available): the same CD-1 epoch written with Eigen
// products on the same data, with the same per-batch work (gather the shuffled batch, three
// products forward and back, two gradient products, sampling, momentum update).
// items_per_second = segments per second; bytes_per_second = input bytes per second.
// Random Gaussian data is fine for timing: the cost does not depend on the values.
#include <deepsig/learn/rbm.hpp>

#include <benchmark/benchmark.h>

#include "bench_kernel_set.hpp"

#include <cmath>
#include <cstddef>
#include <numeric>
#include <vector>

#include "eigen_prelude.hpp"

namespace {

constexpr std::size_t kRows = 16045;
constexpr std::size_t kVisible = 750;
constexpr std::size_t kHidden = 200;

const deepsig::Matrix<float>& data() {
  static const deepsig::Matrix<float> d = [] {
    deepsig::Matrix<float> m(kRows, kVisible);
    deepsig::Rng rng(1);
    for (std::size_t r = 0; r < kRows; ++r) {
      for (float& x : m.row(r)) x = static_cast<float>(rng.normal());
    }
    return m;
  }();
  return d;
}

// The model and options both deepsig benchmarks train: a fresh 750 x 200 Gaussian RBM,
// batch 100, `epochs` per train() call, state.range(0) GEMM threads.
struct EpochSetup {
  deepsig::Rng rng{2};
  deepsig::GaussianRbm rbm{kVisible, kHidden};
  deepsig::RbmTrainOptions opt;
  EpochSetup(const benchmark::State& state, std::uint32_t epochs) {
    rbm.initialize(rng, 0.01f);
    opt.epochs = epochs;
    opt.batch_size = 100;
    opt.threads = static_cast<unsigned>(state.range(0));
  }
};

// Arguments: threads, isa (kernel set: 0 baseline, 1 avx2, 2 avx512; see bench_kernel_set.hpp).
void BM_CdEpoch_deepsig(benchmark::State& state) {
  const BenchKernelSet isa(state, state.range(1));
  const auto& d = data();
  EpochSetup s(state, 1);
  auto& [rng, rbm, opt] = s;
  for (auto _ : state) {
    auto stats = rbm.train(d, opt, rng);
    benchmark::DoNotOptimize(stats);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kRows));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(kRows * kVisible * sizeof(float)));
}
BENCHMARK(BM_CdEpoch_deepsig)
    ->ArgsProduct({{1, 2}, {0, 1, 2}})
    ->ArgNames({"threads", "isa"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

// The same epoch inside a longer training run (one train() call of 5 epochs per iteration):
// what a 50-epoch training pays per epoch. BM_CdEpoch_deepsig above also pays train()'s
// one-time setup every iteration (about 3 MB of fresh buffers: workspace, gradients,
// packed weights; page faults cost about 10 us per 4 KiB page on this VM, ~8 ms per call).
// Counter epoch_s = mean seconds per epoch as train() measures it (EpochStats::seconds),
// over epochs 2-5 of each call; Time is per call (5 epochs plus setup).
void BM_CdEpochInTraining_deepsig(benchmark::State& state) {
  const BenchKernelSet isa(state, state.range(1));
  const auto& d = data();
  EpochSetup s(state, 5);
  auto& [rng, rbm, opt] = s;
  double epoch_seconds = 0.0;
  for (auto _ : state) {
    const auto stats = rbm.train(d, opt, rng);
    double sum = 0.0;
    for (std::size_t e = 1; e < stats.size(); ++e) sum += stats[e].seconds;
    epoch_seconds += sum / static_cast<double>(stats.size() - 1);
    benchmark::DoNotOptimize(stats);
  }
  state.counters["epoch_s"] = benchmark::Counter(epoch_seconds, benchmark::Counter::kAvgIterations);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kRows * opt.epochs));
  state.SetBytesProcessed(state.iterations() *
                          static_cast<std::int64_t>(kRows * kVisible * sizeof(float) * opt.epochs));
}
BENCHMARK(BM_CdEpochInTraining_deepsig)
    ->ArgsProduct({{1, 2}, {0, 1, 2}})
    ->ArgNames({"threads", "isa"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

#if defined(DEEPSIG_HAVE_EIGEN)
using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void BM_CdEpoch_Eigen(benchmark::State& state) {
  Eigen::setNbThreads(1);
  const auto& d = data();
  Eigen::Map<const RowMat> x(d.data(), kRows, kVisible);
  deepsig::Rng rng(2);
  RowMat w(kVisible, kHidden);
  for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = static_cast<float>(rng.normal() * 0.01);
  Eigen::RowVectorXf a = Eigen::RowVectorXf::Zero(kVisible), b = Eigen::RowVectorXf::Zero(kHidden);
  RowMat dw = RowMat::Zero(kVisible, kHidden), inc = RowMat::Zero(kVisible, kHidden);
  Eigen::RowVectorXf inc_a = Eigen::RowVectorXf::Zero(kVisible), inc_b = Eigen::RowVectorXf::Zero(kHidden);
  const Eigen::Index batch = 100;
  RowMat v0(batch, kVisible), vk(batch, kVisible), p0(batch, kHidden), h(batch, kHidden), pk(batch, kHidden);
  std::vector<std::uint32_t> order(kRows);
  std::iota(order.begin(), order.end(), 0u);
  const float rate = 0.001f, momentum = 0.5f, decay = 0.0002f;
  auto sigmoid = [](float s) { return 1.0f / (1.0f + std::exp(-s)); };
  for (auto _ : state) {
    deepsig::shuffle(std::span<std::uint32_t>(order), rng);
    for (std::size_t start = 0; start < kRows; start += static_cast<std::size_t>(batch)) {
      const auto n = static_cast<Eigen::Index>((std::min)(static_cast<std::size_t>(batch), kRows - start));
      for (Eigen::Index r = 0; r < n; ++r) v0.row(r) = x.row(order[start + static_cast<std::size_t>(r)]);
      auto V0 = v0.topRows(n);
      auto VK = vk.topRows(n);
      auto P0 = p0.topRows(n);
      auto H = h.topRows(n);
      auto PK = pk.topRows(n);
      P0.noalias() = V0 * w;
      P0 = (P0.rowwise() + b).unaryExpr(sigmoid);
      for (Eigen::Index i = 0; i < H.size(); ++i) {
        H.data()[i] = rng.bernoulli(P0.data()[i]) ? 1.0f : 0.0f;  // rows are contiguous
      }
      VK.noalias() = H * w.transpose();
      VK.rowwise() += a;
      PK.noalias() = VK * w;
      PK = (PK.rowwise() + b).unaryExpr(sigmoid);
      const float inv_n = 1.0f / static_cast<float>(n);
      dw.noalias() = inv_n * (V0.transpose() * P0);
      dw.noalias() -= inv_n * (VK.transpose() * PK);
      inc = momentum * inc + rate * (dw - decay * w);
      w += inc;
      inc_a = momentum * inc_a + rate * inv_n * (V0.colwise().sum() - VK.colwise().sum());
      inc_b = momentum * inc_b + rate * inv_n * (P0.colwise().sum() - PK.colwise().sum());
      a += inc_a;
      b += inc_b;
    }
    benchmark::DoNotOptimize(w.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kRows));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(kRows * kVisible * sizeof(float)));
}
BENCHMARK(BM_CdEpoch_Eigen)->Unit(benchmark::kMillisecond)->MinTime(2.0);
#endif

}  // namespace

BENCHMARK_MAIN();
