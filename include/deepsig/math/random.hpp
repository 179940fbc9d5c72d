// deepsig: a small, fast, seedable random number generator with portable distributions.
//
// `Rng` is xoshiro256** (Blackman and Vigna, 2018; period 2^256 - 1, 32 bytes of state) seeded
// from one uint64 through splitmix64, as its authors recommend. It is always passed explicitly
// (there is no global generator), so a training run is reproduced exactly by its seed.
//
// Why not <random>'s distributions: std::uniform_real_distribution, std::normal_distribution and
// std::shuffle are specified only in what they produce statistically; libstdc++, libc++ and the
// MSVC STL produce different sequences from the same engine. Every distribution here is written
// out, so the same seed gives the same numbers with every standard library.
//
// Portability of the floating-point results: the uniform, bernoulli and shuffle functions use
// integer arithmetic and exact conversions only, and are bit-identical everywhere. `normal()` also
// uses only +, -, *, / and sqrt (all correctly rounded by IEEE-754) and a logarithm written here
// instead of std::log (whose last bit differs between C libraries); it is bit-identical on every
// platform for one kernel set (math/cpu.hpp): its arithmetic is compiled once per set, and
// the FMA sets (avx2, avx512) contract a*b+c into fused multiply-adds where the baseline set
// does not, exactly as builds with and without -march=x86-64-v3 did before run-time dispatch.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <utility>

#include "deepsig/config.hpp"
#include "deepsig/math/cpu.hpp"
#include "deepsig/math/detail/ks_dispatch.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// One step of splitmix64: advances `state` and returns the next output. Used to expand a
/// seed into generator state and to derive independent seeds (for example one per channel).
constexpr std::uint64_t splitmix64(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// A seed derived from `seed` and a stream index, so that parallel workers (channels, threads)
/// get independent, reproducible generators regardless of scheduling.
constexpr std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) noexcept {
  std::uint64_t s = seed ^ (0xD1B54A32D192ED03ull * (stream + 1));
  return splitmix64(s);
}

/// xoshiro256** with portable distributions. Satisfies std::uniform_random_bit_generator, so it
/// can also drive <random> distributions (which are then not portable, see above).
/// Not thread-safe: give each thread its own Rng (see derive_seed).
class Rng {
 public:
  using result_type = std::uint64_t;

  /// Seeds the state with four splitmix64 outputs of `seed` (never all zero).
  constexpr explicit Rng(std::uint64_t seed = 0x5EED5EED5EED5EEDull) noexcept { reseed(seed); }

  constexpr void reseed(std::uint64_t seed) noexcept {
    std::uint64_t s = seed;
    for (auto& word : state_) word = splitmix64(s);
    has_spare_ = false;
    spare_ = 0.0;
  }

  static constexpr result_type min() noexcept { return 0; }
  static constexpr result_type max() noexcept { return std::numeric_limits<result_type>::max(); }

  /// The next 64 random bits. O(1).
  constexpr result_type operator()() noexcept { return next_u64(); }
  constexpr std::uint64_t next_u64() noexcept {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 24 random bits (every float of the form k * 2^-24). Exact.
  constexpr float uniform_float() noexcept {
    return static_cast<float>(next_u64() >> 40) * 0x1.0p-24f;
  }
  /// Uniform in [0, 1) with 53 random bits. Exact.
  constexpr double uniform_double() noexcept {
    return static_cast<double>(next_u64() >> 11) * 0x1.0p-53;
  }
  /// Uniform in [lo, hi).
  constexpr double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform_double(); }

  /// Uniform integer in [0, bound), unbiased (Lemire's multiply-and-reject). bound must be > 0.
  constexpr std::uint64_t below(std::uint64_t bound) noexcept {
    DEEPSIG_ASSERT(bound > 0);
    // 128-bit product via 32-bit halves (portable: no __int128 on MSVC).
    for (;;) {
      const std::uint64_t x = next_u64();
      std::uint64_t hi = 0;
      const std::uint64_t lo = mul128(x, bound, hi);
      if (lo >= bound) return hi;
      const std::uint64_t threshold = (0 - bound) % bound;  // 2^64 mod bound
      if (lo >= threshold) return hi;
    }
  }

  /// true with probability p (p outside [0, 1] is clamped by the comparison).
  constexpr bool bernoulli(float p) noexcept { return uniform_float() < p; }

  /// Standard normal N(0, 1), Marsaglia's polar method (two values per accepted pair; the
  /// second is kept for the next call). See the header comment on portability. The arithmetic
  /// is compiled per kernel set (math/cpu.hpp) and runs the active set's copy: the baseline
  /// set gives the bits of a build without FMA, avx2 and avx512 those of a build with it.
  double normal() noexcept;
  /// N(mean, stddev^2).
  double normal(double mean, double stddev) noexcept;

  /// Natural logarithm of x > 0 using only IEEE-exact operations (frexp, +, *, /), accurate to
  /// about 1 ulp; used by normal() so that it does not depend on the C library's log. Per
  /// kernel set like normal().
  static double portable_log(double x) noexcept;

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept {
    return (x << k) | (x >> (64 - k));
  }
  static constexpr std::uint64_t mul128(std::uint64_t a, std::uint64_t b, std::uint64_t& hi) noexcept {
    const std::uint64_t a_lo = a & 0xffffffffu, a_hi = a >> 32;
    const std::uint64_t b_lo = b & 0xffffffffu, b_hi = b >> 32;
    const std::uint64_t p0 = a_lo * b_lo, p1 = a_lo * b_hi, p2 = a_hi * b_lo, p3 = a_hi * b_hi;
    const std::uint64_t mid = (p0 >> 32) + (p1 & 0xffffffffu) + (p2 & 0xffffffffu);
    hi = p3 + (p1 >> 32) + (p2 >> 32) + (mid >> 32);
    return (mid << 32) | (p0 & 0xffffffffu);
  }

  std::array<std::uint64_t, 4> state_{};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// Sixteen interleaved xoshiro128+ generators (32-bit state words; Blackman and Vigna 2018,
/// the variant they recommend for floating-point output), seeded from an Rng. `fill` produces
/// long runs of uniform floats with 32-bit integer arithmetic only, written lane by lane so that
/// compilers vectorize it (4 lanes at SSE2, 16 with AVX-512); bench/bench_random.cpp compares
/// it with Rng::uniform_float in a loop (docs/benchmarks.md). Portable and deterministic like
/// Rng: the same Rng state gives the same floats on every platform. Used for the Bernoulli
/// sampling of RBM hidden states (20,000 draws per mini-batch in the paper's largest layer).
class LaneRng {
 public:
  static constexpr std::size_t kLanes = 16;

  /// Seeds the lanes with 2 * kLanes outputs of `seed_source` (advancing it).
  explicit LaneRng(Rng& seed_source) noexcept {
    for (std::size_t l = 0; l < kLanes; ++l) {
      const std::uint64_t a = seed_source.next_u64(), b = seed_source.next_u64();
      state_.s0[l] = static_cast<std::uint32_t>(a);
      state_.s1[l] = static_cast<std::uint32_t>(a >> 32);
      state_.s2[l] = static_cast<std::uint32_t>(b);
      state_.s3[l] = static_cast<std::uint32_t>(b >> 32) | (a == 0 && b == 0 ? 1u : 0u);  // never all zero
    }
  }

  /// out[i] uniform in [0, 1) with 24 random bits (k * 2^-24), lane after lane of each step of
  /// 16. A call whose size is not a multiple of 16 discards the rest of its last step.
  void fill(std::span<float> out) noexcept {
    // The state is copied into a local for the loop, so that the compiler need not assume
    // that the stores to `out` change it.
    State st = state_;
    std::size_t i = 0;
    for (; i + kLanes <= out.size(); i += kLanes) step(st, out.data() + i);
    if (i < out.size()) {
      float tail[kLanes];
      step(st, tail);
      for (std::size_t k = 0; i + k < out.size(); ++k) out[i + k] = tail[k];
    }
    state_ = st;
  }

 private:
  struct State {
    alignas(64) std::uint32_t s0[kLanes];
    alignas(64) std::uint32_t s1[kLanes];
    alignas(64) std::uint32_t s2[kLanes];
    alignas(64) std::uint32_t s3[kLanes];
  };
  static void step(State& st, float* out) noexcept {
    for (std::size_t l = 0; l < kLanes; ++l) {
      const std::uint32_t result = st.s0[l] + st.s3[l];
      const std::uint32_t t = st.s1[l] << 9;
      st.s2[l] ^= st.s0[l];
      st.s3[l] ^= st.s1[l];
      st.s1[l] ^= st.s2[l];
      st.s0[l] ^= st.s3[l];
      st.s2[l] ^= t;
      st.s3[l] = (st.s3[l] << 11) | (st.s3[l] >> 21);
      // The top 24 bits, as an int32 so the conversion is the signed one every ISA has.
      out[l] = static_cast<float>(static_cast<std::int32_t>(result >> 8)) * 0x1.0p-24f;
    }
  }

  State state_{};
};

DEEPSIG_END_NAMESPACE

// The floating-point parts of Rng::normal, once per kernel set.
#define DEEPSIG_KS_FILE_ "deepsig/math/detail/random_kernels.hpp"
#include "deepsig/math/detail/ks_each.hpp"
#undef DEEPSIG_KS_FILE_

DEEPSIG_BEGIN_NAMESPACE

inline double Rng::normal() noexcept {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double z = 0.0;
  DEEPSIG_KS_DISPATCH_(active_kernel_set(), ::deepsig::detail::random, z = K::polar_normal(*this, spare_));
  has_spare_ = true;
  return z;
}

inline double Rng::normal(double mean, double stddev) noexcept {
  const double z = normal();
  double out = 0.0;
  DEEPSIG_KS_DISPATCH_(active_kernel_set(), ::deepsig::detail::random, out = K::scale_shift(mean, stddev, z));
  return out;
}

namespace detail::random {
/// Whether kernel set `ks` contracts a * b + c into a fused multiply-add in this build: true for
/// avx2 and avx512 in optimized builds (GCC contracts from -O2 on, Clang always), false for
/// baseline. The last bits of normal() and of trained models depend on it.
inline bool contracts(KernelSet ks) noexcept {
  volatile double a = 1.0 + 0x1p-30, c = -(1.0 + 0x1p-29);  // volatile: no constant folding
  const double x = a, y = c;
  double r = 0.0;
  DEEPSIG_KS_DISPATCH_(ks, ::deepsig::detail::random, r = K::multiply_add(x, x, y));
  return r != 0.0;  // exactly 2^-60 with one rounding, 0 with two
}
}  // namespace detail::random

inline double Rng::portable_log(double x) noexcept {
  double out = 0.0;
  DEEPSIG_KS_DISPATCH_(active_kernel_set(), ::deepsig::detail::random, out = K::portable_log(x));
  return out;
}

/// Fisher-Yates shuffle driven by `rng` (portable, unlike std::shuffle). O(n), no allocation.
template <class T>
void shuffle(std::span<T> items, Rng& rng) noexcept {
  for (std::size_t i = items.size(); i > 1; --i) {
    const auto j = static_cast<std::size_t>(rng.below(i));
    using std::swap;
    swap(items[i - 1], items[j]);
  }
}

DEEPSIG_END_NAMESPACE
