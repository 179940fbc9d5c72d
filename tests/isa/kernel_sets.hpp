// Test helper: value-parameterized fixtures that run a test once per kernel set
// (math/cpu.hpp), capped with set_max_kernel_set. Sets the CPU cannot run (or that a lower
// DEEPSIG_MAX_ISA, or DEEPSIG_NO_DISPATCH, rules out) are skipped, so every set the machine
// supports is tested inside the normal test binaries; a supported set that the cap fails to
// select is a failure, not a skip. Test names end in "/baseline", "/avx2"
// and "/avx512" (suite prefix "KernelSets/").
#pragma once

#include <deepsig/math/cpu.hpp>

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

namespace deepsig_test {

/// Caps the kernel set for its lifetime and restores the previous cap.
class ScopedKernelSet {
 public:
  explicit ScopedKernelSet(deepsig::KernelSet s) : old_(deepsig::set_max_kernel_set(s)) {}
  ~ScopedKernelSet() { deepsig::set_max_kernel_set(old_); }
  ScopedKernelSet(const ScopedKernelSet&) = delete;
  ScopedKernelSet& operator=(const ScopedKernelSet&) = delete;

 private:
  deepsig::KernelSet old_;
};

class KernelSetTest : public ::testing::TestWithParam<deepsig::KernelSet> {
 protected:
  void SetUp() override {
    if (!deepsig::kernel_set_supported(GetParam()))
      GTEST_SKIP() << "kernel set " << deepsig::kernel_set_name(GetParam()) << " is not supported here";
    old_ = deepsig::set_max_kernel_set(GetParam());
    capped_ = true;
    if (deepsig::active_kernel_set() != GetParam()) {
      // Only a lower DEEPSIG_MAX_ISA in the environment may keep a supported set from running.
      if (std::getenv("DEEPSIG_MAX_ISA") != nullptr)
        GTEST_SKIP() << "kernel set " << deepsig::kernel_set_name(GetParam()) << " is capped by DEEPSIG_MAX_ISA";
      FAIL() << "set_max_kernel_set(" << deepsig::kernel_set_name(GetParam()) << ") left the active set at "
             << deepsig::kernel_set_name(deepsig::active_kernel_set());
    }
  }
  void TearDown() override {
    if (capped_) deepsig::set_max_kernel_set(old_);
  }

 private:
  deepsig::KernelSet old_ = deepsig::KernelSet::avx512;
  bool capped_ = false;
};

inline std::string kernel_set_test_name(const ::testing::TestParamInfo<deepsig::KernelSet>& info) {
  return deepsig::kernel_set_name(info.param);
}

}  // namespace deepsig_test

// Instantiates the TEST_P tests of `Suite` (a class derived from KernelSetTest) once per set.
#define DEEPSIG_TEST_ALL_KERNEL_SETS(Suite)                                                              \
  INSTANTIATE_TEST_SUITE_P(KernelSets, Suite,                                                           \
                           ::testing::Values(::deepsig::KernelSet::baseline, ::deepsig::KernelSet::avx2, \
                                             ::deepsig::KernelSet::avx512),                             \
                           ::deepsig_test::kernel_set_test_name)
