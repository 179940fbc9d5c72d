// Benchmark helper: caps the kernel set (math/cpu.hpp) for one benchmark run, so that one
// default-flags binary measures every set the CPU supports side by side (the "isa" argument:
// 0 baseline, 1 avx2, 2 avx512). A set the CPU cannot run is reported as skipped.
#pragma once

#include <deepsig/math/cpu.hpp>

#include <benchmark/benchmark.h>

#include <cstdint>

class BenchKernelSet {
 public:
  BenchKernelSet(benchmark::State& state, std::int64_t isa)
      : set_(static_cast<deepsig::KernelSet>(isa)), old_(deepsig::set_max_kernel_set(set_)) {
    if (deepsig::active_kernel_set() != set_)
      state.SkipWithError("kernel set not supported by this CPU");
    else
      state.SetLabel(deepsig::kernel_set_name(set_));
  }
  ~BenchKernelSet() { deepsig::set_max_kernel_set(old_); }
  BenchKernelSet(const BenchKernelSet&) = delete;
  BenchKernelSet& operator=(const BenchKernelSet&) = delete;

 private:
  deepsig::KernelSet set_;
  deepsig::KernelSet old_;
};
