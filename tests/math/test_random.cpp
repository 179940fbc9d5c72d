// Tests for deepsig/math/random.hpp: reference outputs (so a change of sequence is caught),
// determinism, and the statistics of every distribution.
#include <deepsig/math/random.hpp>

#include <gtest/gtest.h>

#include "isa/kernel_sets.hpp"

#include <algorithm>
#include <cstring>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

namespace {

using deepsig::Rng;

TEST(Splitmix64, ReferenceValues) {
  // From the reference implementation (Vigna's splitmix64.c) seeded with 0.
  std::uint64_t s = 0;
  EXPECT_EQ(deepsig::splitmix64(s), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(deepsig::splitmix64(s), 0x6E789E6AA1B965F4ull);
  EXPECT_EQ(deepsig::splitmix64(s), 0x06C45D188009454Full);
}

// Outputs of the reference C code of xoshiro256** 1.0 and splitmix64 by Blackman and Vigna
// (prng.di.unimi.it, xoshiro256starstar.c and splitmix64.c, written out as published): the
// state is four splitmix64 outputs of the seed, as Rng does. Produced by a scratch program that
// prints the first 8 outputs and the 1000th for seeds 0 and 42.
constexpr std::uint64_t kRefSeed0[8] = {0x99EC5F36CB75F2B4ull, 0xBF6E1F784956452Aull, 0x1A5F849D4933E6E0ull,
                                        0x6AA594F1262D2D2Cull, 0xBBA5AD4A1F842E59ull, 0xFFEF8375D9EBCACAull,
                                        0x6C160DEED2F54C98ull, 0x8920AD648FC30A3Full};
constexpr std::uint64_t kRefSeed0Nr1000 = 0x7AAC8C483A2EDD2Full;
constexpr std::uint64_t kRefSeed42[8] = {0x15780B2E0C2EC716ull, 0x6104D9866D113A7Eull, 0xAE17533239E499A1ull,
                                         0xECB8AD4703B360A1ull, 0xFDE6DC7FE2EC5E64ull, 0xC50DA53101795238ull,
                                         0xB82154855A65DDB2ull, 0xD99A2743EBE60087ull};
constexpr std::uint64_t kRefSeed42Nr1000 = 0x8DE5848C61AB8968ull;

TEST(Rng, XoshiroMatchesReferenceForKnownState) {
  Rng rng(0);
  for (const std::uint64_t want : kRefSeed0) EXPECT_EQ(rng(), want);
  for (int i = 8; i < 999; ++i) (void)rng();
  EXPECT_EQ(rng(), kRefSeed0Nr1000);
}

TEST(Rng, FixedSequenceForSeed42) {
  // Pinned so that any change to seeding or the generator (which would change every trained
  // model) is noticed.
  Rng a(42);
  for (const std::uint64_t want : kRefSeed42) EXPECT_EQ(a(), want);
  for (int i = 8; i < 999; ++i) (void)a();
  EXPECT_EQ(a(), kRefSeed42Nr1000);
  Rng c(43);
  Rng d(42);
  int same = 0;
  for (int i = 0; i < 1000; ++i) same += c() == d() ? 1 : 0;
  EXPECT_EQ(same, 0);
}

TEST(Rng, UniformRangesAndMean) {
  Rng rng(1);
  double sum = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const float f = rng.uniform_float();
    EXPECT_GE(f, 0.0f);
    EXPECT_LT(f, 1.0f);
    const double d = rng.uniform_double();
    EXPECT_GE(d, 0.0);
    EXPECT_LT(d, 1.0);
    sum += d;
  }
  EXPECT_NEAR(sum / n, 0.5, 0.005);
}

TEST(Rng, BelowIsUnbiased) {
  Rng rng(7);
  std::vector<int> hist(10, 0);
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const auto v = rng.below(10);
    ASSERT_LT(v, 10u);
    ++hist[v];
  }
  for (const int h : hist) EXPECT_NEAR(h, n / 10, 500);  // ~5 sigma
  EXPECT_EQ(rng.below(1), 0u);
}

// The floating-point part of normal() (and portable_log) is compiled per kernel set; these
// tests run once per set the CPU supports.
class RngKernels : public deepsig_test::KernelSetTest {};
DEEPSIG_TEST_ALL_KERNEL_SETS(RngKernels);

// Pinned outputs of normal() for Rng(42), per kernel set: the baseline set rounds every
// multiply and add (the bits of a build without FMA), avx2 and avx512 contract them into fused
// multiply-adds (the bits of a -march=x86-64-v3 build before run-time dispatch), so the first
// values differ in their last bits. Recorded with GCC 12 and Clang 14 (same bits); the hash is
// FNV-1a over the bit patterns of the next 100,000 values. (GCC contracts only from -O2 on, so
// an -O0 or -O1 build of an FMA set gives the baseline bits: `contracts` says which applies.)
TEST_P(RngKernels, NormalValuesPinnedPerKernelSet) {
  const bool fma = deepsig::detail::random::contracts(GetParam());
  if (GetParam() == deepsig::KernelSet::baseline) {
    EXPECT_FALSE(fma);
  }
  Rng rng(42);
  EXPECT_EQ(rng.normal(), fma ? -0x1.73d2feb0fb375p-1 : -0x1.73d2feb0fb377p-1);
  EXPECT_EQ(rng.normal(), fma ? -0x1.b088028693f9ap-3 : -0x1.b088028693f9cp-3);
  EXPECT_EQ(rng.normal(), 0x1.c5e21f7812a4cp-3);
  for (int i = 0; i < 3; ++i) (void)rng.normal();
  std::uint64_t h = 1469598103934665603ull;
  for (int i = 0; i < 100000; ++i) {
    const double x = rng.normal();
    std::uint64_t bits = 0;
    std::memcpy(&bits, &x, sizeof bits);
    h = (h ^ bits) * 1099511628211ull;
  }
  EXPECT_EQ(h, fma ? 0xa5d9d47378b07b32ull : 0x229890aa00ffad46ull);
  EXPECT_EQ(Rng::portable_log(0.3), -0x1.34378fcbda72p+0);
  EXPECT_EQ(rng.normal(2.0, 0.5), 0x1.dabcfaf558ec3p+0);
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
// The same expression compiled here for AVX2 + FMA: whether this compiler, at this
// optimization level, contracts it.
__attribute__((target("avx2,fma"))) double multiply_add_here(double a, double b, double c) { return a * b + c; }
#endif

// The FMA sets' copies must contract exactly when the compiler contracts such code (a kernel
// region that lost its FMA target would not); the baseline copy never does.
TEST_P(RngKernels, FmaSetsContractLikeTheCompiler) {
  const bool contracts = deepsig::detail::random::contracts(GetParam());
  if (GetParam() == deepsig::KernelSet::baseline) {
    EXPECT_FALSE(contracts);
    return;
  }
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  volatile double a = 1.0 + 0x1p-30, c = -(1.0 + 0x1p-29);
  EXPECT_EQ(contracts, multiply_add_here(a, a, c) != 0.0);
#endif
}

// LaneRng (the uniforms of Bernoulli sampling) is integer arithmetic: the same values for every
// kernel set and compiler.
TEST_P(RngKernels, LaneRngValuesPinned) {
  Rng seed(42);
  deepsig::LaneRng lanes(seed);
  std::vector<float> u(20);
  lanes.fill(u);
  EXPECT_EQ(u[0], 0x1.b4ce8p-2f);
  EXPECT_EQ(u[1], 0x1.34ea3p-3f);
  EXPECT_EQ(u[17], 0x1.f67e22p-1f);
  EXPECT_EQ(u[19], 0x1.77ce1p-4f);
}

TEST_P(RngKernels, NormalMomentsAndTails) {
  Rng rng(3);
  const int n = 400000;
  double s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0;
  int beyond2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal();
    s1 += x;
    s2 += x * x;
    s3 += x * x * x;
    s4 += x * x * x * x;
    beyond2 += std::abs(x) > 2.0 ? 1 : 0;
  }
  EXPECT_NEAR(s1 / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.01);
  EXPECT_NEAR(s3 / n, 0.0, 0.03);
  EXPECT_NEAR(s4 / n, 3.0, 0.05);
  EXPECT_NEAR(static_cast<double>(beyond2) / n, 0.0455, 0.002);
  Rng r2(3);
  double m = 0.0;
  for (int i = 0; i < 10000; ++i) m += r2.normal(5.0, 0.5);
  EXPECT_NEAR(m / 10000, 5.0, 0.02);
}

TEST_P(RngKernels, PortableLogMatchesStdLog) {
  for (double x : {1e-300, 1e-10, 0.001, 0.1, 0.5, 0.70710678, 0.9999, 1.0, 2.0, 10.0, 1e10}) {
    EXPECT_NEAR(Rng::portable_log(x), std::log(x), 4e-16 * std::max(1.0, std::abs(std::log(x)))) << x;
  }
  Rng rng(11);
  for (int i = 0; i < 10000; ++i) {
    const double x = rng.uniform_double() + 1e-12;
    EXPECT_NEAR(Rng::portable_log(x), std::log(x), 1e-15 * std::max(1.0, std::abs(std::log(x))));
  }
}

TEST(Rng, BernoulliFrequency) {
  Rng rng(5);
  int ones = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) ones += rng.bernoulli(0.3f) ? 1 : 0;
  EXPECT_NEAR(static_cast<double>(ones) / n, 0.3, 0.007);
  EXPECT_FALSE(rng.bernoulli(0.0f));
  EXPECT_TRUE(rng.bernoulli(1.0f));
}

TEST(Shuffle, IsAPermutationAndDeterministic) {
  std::vector<int> a(1000);
  std::iota(a.begin(), a.end(), 0);
  std::vector<int> b = a;
  Rng r1(9), r2(9);
  deepsig::shuffle(std::span<int>(a), r1);
  deepsig::shuffle(std::span<int>(b), r2);
  EXPECT_EQ(a, b);
  std::vector<int> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(sorted[static_cast<std::size_t>(i)], i);
  int fixed = 0;
  for (int i = 0; i < 1000; ++i) fixed += a[static_cast<std::size_t>(i)] == i ? 1 : 0;
  EXPECT_LT(fixed, 10);  // about 1 expected
}

TEST(Shuffle, PositionsAreUniform) {
  // Where element 0 lands, over many shuffles of 5 elements.
  std::vector<int> hist(5, 0);
  Rng rng(21);
  for (int t = 0; t < 50000; ++t) {
    int v[5] = {0, 1, 2, 3, 4};
    deepsig::shuffle(std::span<int>(v), rng);
    for (int i = 0; i < 5; ++i) {
      if (v[i] == 0) ++hist[static_cast<std::size_t>(i)];
    }
  }
  for (const int h : hist) EXPECT_NEAR(h, 10000, 450);
}

TEST(DeriveSeed, StreamsDiffer) {
  EXPECT_NE(deepsig::derive_seed(1, 0), deepsig::derive_seed(1, 1));
  EXPECT_NE(deepsig::derive_seed(1, 0), deepsig::derive_seed(2, 0));
  EXPECT_EQ(deepsig::derive_seed(1, 3), deepsig::derive_seed(1, 3));
}

// xoshiro128+ one value at a time, written from the published algorithm (Blackman and Vigna,
// xoshiro128plus.c): the reference LaneRng's lanes must follow.
struct Xoshiro128Plus {
  std::uint32_t s[4];
  static std::uint32_t rotl(std::uint32_t x, int k) { return (x << k) | (x >> (32 - k)); }
  std::uint32_t next() {
    const std::uint32_t result = s[0] + s[3];
    const std::uint32_t t = s[1] << 9;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 11);
    return result;
  }
};

TEST(LaneRng, LanesAreXoshiro128PlusSeededFromTheRng) {
  Rng seeder(77);
  Rng copy = seeder;
  deepsig::LaneRng lanes(seeder);
  constexpr std::size_t kL = deepsig::LaneRng::kLanes;
  std::vector<Xoshiro128Plus> ref(kL);
  for (auto& r : ref) {
    const std::uint64_t a = copy.next_u64(), b = copy.next_u64();
    r.s[0] = static_cast<std::uint32_t>(a);
    r.s[1] = static_cast<std::uint32_t>(a >> 32);
    r.s[2] = static_cast<std::uint32_t>(b);
    r.s[3] = static_cast<std::uint32_t>(b >> 32);
  }
  EXPECT_EQ(seeder.next_u64(), copy.next_u64()) << "the seeding must use exactly 2 draws per lane";
  std::vector<float> out(kL * 50);
  lanes.fill(out);
  for (std::size_t step = 0; step < 50; ++step) {
    for (std::size_t l = 0; l < kL; ++l) {
      const float want = static_cast<float>(ref[l].next() >> 8) * 0x1.0p-24f;
      ASSERT_EQ(out[step * kL + l], want) << "step " << step << " lane " << l;
    }
  }
}

TEST(LaneRng, FillsAnyLengthDeterministicallyAndUniformly) {
  Rng r1(3), r2(3);
  deepsig::LaneRng a(r1), b(r2);
  std::vector<float> x(37), y(48);
  a.fill(x);  // two whole steps and 5 of a third; the rest of the third is discarded
  b.fill(y);
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_EQ(x[i], y[i]) << i;
  std::vector<float> next_a(16), next_b(16);
  a.fill(next_a);
  b.fill(next_b);
  EXPECT_EQ(next_a, next_b);  // both consumed three steps

  // Range, mean and a 20-bin histogram over a million values.
  std::vector<float> u(1 << 20);
  a.fill(u);
  std::vector<int> hist(20, 0);
  double sum = 0.0;
  for (const float v : u) {
    ASSERT_GE(v, 0.0f);
    ASSERT_LT(v, 1.0f);
    sum += v;
    ++hist[static_cast<std::size_t>(v * 20.0f)];
  }
  EXPECT_NEAR(sum / static_cast<double>(u.size()), 0.5, 0.002);
  double chi2 = 0.0;
  const double expect = static_cast<double>(u.size()) / 20.0;
  for (const int h : hist) chi2 += (h - expect) * (h - expect) / expect;
  EXPECT_LT(chi2, 50.0);  // 19 degrees of freedom: p < 1e-4 for a correct generator
}

}  // namespace
