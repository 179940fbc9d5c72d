// Benchmark of the uniform floats behind RBM sampling (deepsig/math/random.hpp): filling the
// 20,000 uniforms of one mini-batch of the paper's largest hidden layer (100 x 200) with
// LaneRng (seeded from an Rng each time, as a CD step does), against the baseline in the same
// binary: Rng::uniform_float in a loop, the way sampling worked before LaneRng.
// items_per_second = uniform floats per second.
#include <deepsig/math/random.hpp>

#include <benchmark/benchmark.h>

#include "bench_kernel_set.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace {

constexpr std::size_t kValues = 100 * 200;

void BM_Uniforms_Rng(benchmark::State& state) {
  deepsig::Rng rng(1);
  std::vector<float> u(kValues);
  for (auto _ : state) {
    for (float& x : u) x = rng.uniform_float();
    benchmark::DoNotOptimize(u.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kValues));
}
BENCHMARK(BM_Uniforms_Rng);

void BM_Uniforms_LaneRng(benchmark::State& state) {
  deepsig::Rng rng(1);
  std::vector<float> u(kValues);
  for (auto _ : state) {
    deepsig::LaneRng lanes(rng);
    lanes.fill(std::span<float>(u));
    benchmark::DoNotOptimize(u.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kValues));
}
BENCHMARK(BM_Uniforms_LaneRng);

// Normal draws (Rng::normal, compiled per kernel set); Arg isa = 0 baseline, 1 avx2, 2 avx512.
void BM_Normals_Rng(benchmark::State& state) {
  const BenchKernelSet isa(state, state.range(0));
  deepsig::Rng rng(1);
  std::vector<float> u(kValues);
  for (auto _ : state) {
    for (float& x : u) x = static_cast<float>(rng.normal());
    benchmark::DoNotOptimize(u.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kValues));
}
BENCHMARK(BM_Normals_Rng)->DenseRange(0, 2)->ArgName("isa");

}  // namespace

BENCHMARK_MAIN();
