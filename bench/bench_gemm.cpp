// Benchmark of deepsig/math/gemm.hpp on the RBM shapes of the paper's network
// (750 -> 200 -> 128 -> 64 -> 32 visible/hidden units, mini-batches of 100, and the whole
// 16045-segment database), against the plain triple loop and Eigen in the same binary.
//
// Counter GFLOPS = 2 m n k / time / 1e9 (items_per_second counts the same flops).
// Names: gemm/<impl>/<form>/<m>x<k>x<n>[/threads:t], op(A) m x k, op(B) k x n. Our kernels run
// once per kernel set the CPU supports (gemm/ours-<set>/..., capped with set_max_kernel_set, so
// one default-flags binary shows every set side by side); "gemm/ours/" is the set chosen at run
// time. Threaded runs come twice: threads:2 starts threads per call (GemmOptions::threads
// alone), threads:2/workers reuses a caller-owned GemmWorkers.
#include <deepsig/math/gemm.hpp>

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <random>
#include <string>

#include "eigen_prelude.hpp"

namespace {

enum class Form { nn, tn, nt };
enum class Impl { ours, loop, eigen };

struct Operands {
  deepsig::Matrix<float> a, b, c;
};

// Stored shapes: nn A m x k, B k x n; tn A k x m, B k x n; nt A m x k, B n x k.
Operands make(Form f, std::size_t m, std::size_t k, std::size_t n) {
  Operands o;
  o.a = f == Form::tn ? deepsig::Matrix<float>(k, m) : deepsig::Matrix<float>(m, k);
  o.b = f == Form::nt ? deepsig::Matrix<float>(n, k) : deepsig::Matrix<float>(k, n);
  o.c = deepsig::Matrix<float>(m, n);
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (std::size_t i = 0; i < o.a.size(); ++i) o.a.data()[i] = u(rng);
  for (std::size_t i = 0; i < o.b.size(); ++i) o.b.data()[i] = u(rng);
  return o;
}

// Caps the kernel set for one benchmark and restores the previous cap.
struct KernelCap {
  explicit KernelCap(deepsig::KernelSet s) : old(deepsig::set_max_kernel_set(s)) {}
  ~KernelCap() { deepsig::set_max_kernel_set(old); }
  deepsig::KernelSet old;
};

void bm_gemm(benchmark::State& state, Impl impl, Form f, std::size_t m, std::size_t k, std::size_t n,
             unsigned threads, deepsig::KernelSet ks, bool pooled) {
  const KernelCap cap(ks);
  Operands o = make(f, m, k, n);
  deepsig::GemmWorkers workers(pooled ? threads : 1);
  const deepsig::GemmOptions opt{threads, pooled ? &workers : nullptr};
#if defined(DEEPSIG_HAVE_EIGEN)
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::setNbThreads(1);
  Eigen::Map<const RowMajor> ea(o.a.data(), static_cast<Eigen::Index>(o.a.rows()), static_cast<Eigen::Index>(o.a.cols()));
  Eigen::Map<const RowMajor> eb(o.b.data(), static_cast<Eigen::Index>(o.b.rows()), static_cast<Eigen::Index>(o.b.cols()));
  Eigen::Map<RowMajor> ec(o.c.data(), static_cast<Eigen::Index>(o.c.rows()), static_cast<Eigen::Index>(o.c.cols()));
#endif
  for (auto _ : state) {
    switch (impl) {
      case Impl::ours:
        if (f == Form::nn) deepsig::gemm_nn(o.a, o.b, o.c, 1.0f, 1.0f, opt);
        if (f == Form::tn) deepsig::gemm_tn(o.a, o.b, o.c, 1.0f, 1.0f, opt);
        if (f == Form::nt) deepsig::gemm_nt(o.a, o.b, o.c, 1.0f, 1.0f, opt);
        break;
      case Impl::loop:
        if (f == Form::nn) deepsig::gemm_reference_nn(o.a, o.b, o.c);
        if (f == Form::tn) deepsig::gemm_reference_tn(o.a, o.b, o.c);
        if (f == Form::nt) deepsig::gemm_reference_nt(o.a, o.b, o.c);
        break;
      case Impl::eigen:
#if defined(DEEPSIG_HAVE_EIGEN)
        if (f == Form::nn) ec.noalias() += ea * eb;
        if (f == Form::tn) ec.noalias() += ea.transpose() * eb;
        if (f == Form::nt) ec.noalias() += ea * eb.transpose();
#endif
        break;
    }
    benchmark::DoNotOptimize(o.c.data());
    benchmark::ClobberMemory();
  }
  const double flops = 2.0 * static_cast<double>(m) * static_cast<double>(n) * static_cast<double>(k);
  state.counters["GFLOPS"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(flops));
}

struct Shape {
  Form form;
  const char* form_name;
  std::size_t m, k, n;
  bool big;  // also benchmarked with 2 threads; the loop runs few iterations
};

const Shape kShapes[] = {
    {Form::nn, "nn", 100, 750, 200, false},   // V W, first layer, one mini-batch
    {Form::nn, "nn", 100, 350, 200, false},
    {Form::nn, "nn", 100, 200, 200, false},
    {Form::nn, "nn", 100, 200, 128, false},   // layer 2
    {Form::nn, "nn", 100, 128, 64, false},    // layer 3
    {Form::nn, "nn", 100, 64, 32, false},     // layer 4
    {Form::tn, "tn", 750, 100, 200, false},   // V^T H, first-layer weight gradient
    {Form::nt, "nt", 100, 200, 750, false},   // H W^T, first-layer reconstruction
    {Form::nn, "nn", 16045, 750, 200, true},  // the whole database through layer 1
};

int register_all() {
  for (const Shape& s : kShapes) {
    const std::string shape = std::string(s.form_name) + "/" + std::to_string(s.m) + "x" + std::to_string(s.k) + "x" +
                              std::to_string(s.n);
    auto add = [&](const std::string& impl_name, Impl impl, unsigned threads, deepsig::KernelSet ks, bool pooled) {
      std::string name = "gemm/" + impl_name + "/" + shape;
      if (impl == Impl::ours) name += "/threads:" + std::to_string(threads) + (pooled ? "/workers" : "");
      auto* b = benchmark::RegisterBenchmark(name.c_str(), bm_gemm, impl, s.form, s.m, s.k, s.n, threads, ks, pooled);
      b->Unit(benchmark::kMicrosecond)->UseRealTime();
      if (s.big && impl == Impl::loop) b->Iterations(1);
    };
    const deepsig::KernelSet best = deepsig::active_kernel_set();
    add("ours", Impl::ours, 1, best, false);
    add("ours", Impl::ours, 2, best, false);
    add("ours", Impl::ours, 2, best, true);
    for (const deepsig::KernelSet ks :
         {deepsig::KernelSet::baseline, deepsig::KernelSet::avx2, deepsig::KernelSet::avx512}) {
      if (!deepsig::kernel_set_supported(ks) || ks > best) continue;
      add(std::string("ours-") + deepsig::kernel_set_name(ks), Impl::ours, 1, ks, false);
    }
#if defined(DEEPSIG_HAVE_EIGEN)
    add("eigen", Impl::eigen, 1, best, false);
#endif
    add("loop", Impl::loop, 1, best, false);
  }
  return 0;
}

const int kRegistered = register_all();

}  // namespace

#if defined(__GNUC__)
// The machine's multiply-add peak for the vector width the compile flags allow (not the
// dispatched kernels: build with -march=native to see the AVX-512 peak), as the yardstick for
// the products above: 12 independent accumulator chains (more than FMA latency x pipes on
// current x86 cores), no loads. GFLOPS counts a multiply-add as 2. Contracted to FMA where
// the ISA has it (GCC and Clang contract by default in GNU mode, which CMake uses).
void BM_MultiplyAddPeak(benchmark::State& state) {
#if defined(__AVX512F__)
  constexpr std::size_t kBytes = 64;
#elif defined(__AVX__)
  constexpr std::size_t kBytes = 32;
#else
  constexpr std::size_t kBytes = 16;
#endif
  typedef float V __attribute__((vector_size(kBytes)));  // NOLINT(modernize-use-using)
  constexpr int kChains = 12;
  constexpr std::int64_t kSteps = 1 << 16;
  V acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = V{} + static_cast<float>(i);
  V x = V{} + 0.999999f, y = V{} + 1e-7f;
  benchmark::DoNotOptimize(x);
  benchmark::DoNotOptimize(y);
  for (auto _ : state) {
    for (std::int64_t s = 0; s < kSteps; ++s) {
#pragma GCC unroll 12
      for (int i = 0; i < kChains; ++i) acc[i] = acc[i] * x + y;
    }
    benchmark::DoNotOptimize(acc);
  }
  const double flops = 2.0 * static_cast<double>(kBytes / sizeof(float)) * kChains * static_cast<double>(kSteps);
  state.counters["GFLOPS"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_MultiplyAddPeak);
#endif

// The cost of handing a product to GemmWorkers: one run() of two empty tasks (the caller and
// one worker), with the worker spinning (spin_us:100, the default) or always asleep (spin_us:0).
// docs/benchmarks.md quotes it for the spin-then-sleep hand-off.
void BM_WorkersHandoff(benchmark::State& state) {
  deepsig::GemmWorkers workers(2, std::chrono::microseconds(state.range(0)));
  std::size_t sink[2] = {0, 0};
  for (auto _ : state) {
    workers.run(2, [&](std::size_t i) { ++sink[i]; });
    benchmark::DoNotOptimize(sink);
  }
  if (sink[0] != sink[1]) state.SkipWithError("a task did not run");
}
BENCHMARK(BM_WorkersHandoff)->Arg(100)->Arg(0)->ArgName("spin_us")->UseRealTime();

BENCHMARK_MAIN();
