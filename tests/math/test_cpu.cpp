// Tests for deepsig/math/cpu.hpp: kernel set names and parsing, the cap (set_max_kernel_set)
// and its restoration, and consistency of the detected features with the active set.
#include <deepsig/math/cpu.hpp>

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

namespace {

using deepsig::KernelSet;

TEST(Cpu, NamesAndParsing) {
  EXPECT_STREQ(deepsig::kernel_set_name(KernelSet::baseline), "baseline");
  EXPECT_STREQ(deepsig::kernel_set_name(KernelSet::avx2), "avx2");
  EXPECT_STREQ(deepsig::kernel_set_name(KernelSet::avx512), "avx512");
  KernelSet s = KernelSet::baseline;
  EXPECT_TRUE(deepsig::parse_kernel_set("avx512", s));
  EXPECT_EQ(s, KernelSet::avx512);
  EXPECT_TRUE(deepsig::parse_kernel_set("avx2", s));
  EXPECT_EQ(s, KernelSet::avx2);
  EXPECT_TRUE(deepsig::parse_kernel_set("baseline", s));
  EXPECT_EQ(s, KernelSet::baseline);
  for (const char* bad : {"", "AVX2", "avx", "avx5120", "sse2"}) {
    s = KernelSet::avx2;
    EXPECT_FALSE(deepsig::parse_kernel_set(bad, s)) << bad;
    EXPECT_EQ(s, KernelSet::avx2) << "a failed parse must leave the output alone";
  }
  EXPECT_FALSE(deepsig::parse_kernel_set(nullptr, s));
}

TEST(Cpu, FeaturesAreConsistent) {
  const deepsig::CpuFeatures& f = deepsig::cpu_features();
  if (f.avx512) {
    EXPECT_TRUE(f.avx2_fma);
  }
  if (f.vpopcntdq) {
    EXPECT_TRUE(f.avx512);
  }
#if DEEPSIG_DISPATCH
  EXPECT_TRUE(deepsig::kernel_set_supported(KernelSet::baseline));
  EXPECT_EQ(deepsig::kernel_set_supported(KernelSet::avx2), f.avx2_fma);
  EXPECT_EQ(deepsig::kernel_set_supported(KernelSet::avx512), f.avx512);
  // /proc/cpuinfo style cross-check with the compiler's own detection.
  EXPECT_EQ(f.avx2_fma, __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"));
  EXPECT_EQ(f.avx512, __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                          __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl"));
#endif
}

TEST(Cpu, CapLimitsTheActiveSetAndIsRestored) {
#if DEEPSIG_DISPATCH
  const KernelSet widest = deepsig::active_kernel_set();  // DEEPSIG_MAX_ISA may cap it already
  const KernelSet old = deepsig::set_max_kernel_set(KernelSet::baseline);
  EXPECT_EQ(deepsig::active_kernel_set(), KernelSet::baseline);
  EXPECT_EQ(deepsig::set_max_kernel_set(KernelSet::avx2), KernelSet::baseline);
  EXPECT_EQ(deepsig::active_kernel_set(), widest < KernelSet::avx2 ? widest : KernelSet::avx2);
  deepsig::set_max_kernel_set(KernelSet::avx512);
  EXPECT_EQ(deepsig::active_kernel_set(), widest);
  deepsig::set_max_kernel_set(old);
  EXPECT_EQ(deepsig::active_kernel_set(), widest);
  EXPECT_TRUE(deepsig::kernel_set_supported(widest));
#else
  // Without dispatch the compiled set is the only one and the cap is ignored.
  const KernelSet s = deepsig::active_kernel_set();
  deepsig::set_max_kernel_set(KernelSet::baseline);
  EXPECT_EQ(deepsig::active_kernel_set(), s);
  EXPECT_TRUE(deepsig::kernel_set_supported(s));
#endif
}

#if DEEPSIG_DISPATCH
// DEEPSIG_MAX_ISA is read once, at the first query: the child process of a "threadsafe" death
// test re-runs only this test from a fresh start, so it sees the variable set here.
TEST(CpuDeathTest, EnvironmentVariableCapsTheSet) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        setenv("DEEPSIG_MAX_ISA", "baseline", 1);
        std::exit(deepsig::active_kernel_set() == KernelSet::baseline ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
  EXPECT_EXIT(
      {
        setenv("DEEPSIG_MAX_ISA", "avx2", 1);
        const KernelSet want = deepsig::kernel_set_supported(KernelSet::avx2) ? KernelSet::avx2 : KernelSet::baseline;
        // The cap from the environment also bounds set_max_kernel_set.
        deepsig::set_max_kernel_set(KernelSet::avx512);
        std::exit(deepsig::active_kernel_set() == want ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
  EXPECT_EXIT(
      {
        setenv("DEEPSIG_MAX_ISA", "bogus", 1);  // ignored
        std::exit(deepsig::active_kernel_set() == deepsig::detail::cpu::best_supported() ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}
#endif

}  // namespace
