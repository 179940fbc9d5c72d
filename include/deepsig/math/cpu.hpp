// deepsig: run-time choice of the SIMD kernel set from the CPU.
//
// The hot kernels (GEMM micro-kernel, driver and packing; the normal random numbers; the
// element-wise loops of RBM training) are compiled inside the headers once per kernel set,
// each copy in its own namespace (detail::ks_baseline, detail::ks_avx2, detail::ks_avx512)
// so that the copies never share a mangled name, and each with per-function target attributes
// (a `#pragma GCC target` / `#pragma clang attribute` region around a re-included kernel file,
// see detail/target_begin.hpp). The set is chosen once from CPUID and XGETBV (the OS must
// save the YMM / ZMM state) and can be capped:
//
//   KernelSet::baseline  x86-64 (SSE2), no FMA; also the only set on other architectures,
//                        on MSVC, and whenever dispatch is off
//   KernelSet::avx2      AVX2 + FMA (x86-64-v3)
//   KernelSet::avx512    AVX-512 F/BW/DQ/VL (x86-64-v4); VPOPCNTDQ where the CPU has it
//
// Results: for one kernel set every product and every trained model is bit-identical to the
// build of the corresponding -march (x86-64, x86-64-v3, x86-64-v4) without dispatch, across runs
// and thread counts. Sets differ in the last bits (FMA rounds once, a multiply and an add twice);
// avx2 and avx512 give the same bits as each other (same summation order, both with FMA).
//
// Control:
//   * set_max_kernel_set(s) caps the set for the whole program (tests use it to run every
//     set the CPU supports); it takes effect for calls that start after it returns.
//   * The environment variable DEEPSIG_MAX_ISA=baseline|avx2|avx512, read once at the first
//     query, has the same effect (for the command-line tools). Unknown values are ignored.
//   * Defining DEEPSIG_NO_DISPATCH (before including any deepsig header, the same in every
//     translation unit) turns dispatch off: only the set the compile flags allow is compiled
//     (avx512 with __AVX512F__ etc., as before run-time dispatch) and the cap is ignored.
//
// No global constructors: the detected set and the cap live in function-local statics with
// constant initialisers (std::atomic), computed on first use.
#pragma once

#include <atomic>
#include <cstdlib>
#include <cstring>

#include "deepsig/config.hpp"

// DEEPSIG_DISPATCH: 1 when the kernels are compiled for several sets and chosen at run time
// (GCC or Clang targeting x86-64, DEEPSIG_NO_DISPATCH not defined), else 0.
#if !defined(DEEPSIG_NO_DISPATCH) && (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
#define DEEPSIG_DISPATCH 1
#include <cpuid.h>
#else
#define DEEPSIG_DISPATCH 0
#endif

DEEPSIG_BEGIN_NAMESPACE

/// The kernel sets, from the most portable to the widest; the order is the cap order.
enum class KernelSet : unsigned char { baseline = 0, avx2 = 1, avx512 = 2 };

/// "baseline", "avx2" or "avx512".
[[nodiscard]] constexpr const char* kernel_set_name(KernelSet s) noexcept {
  switch (s) {
    case KernelSet::avx2: return "avx2";
    case KernelSet::avx512: return "avx512";
    case KernelSet::baseline: break;
  }
  return "baseline";
}

/// Parses "baseline", "avx2" or "avx512" (as in DEEPSIG_MAX_ISA); false for anything else.
[[nodiscard]] inline bool parse_kernel_set(const char* text, KernelSet& out) noexcept {
  if (text == nullptr) return false;
  for (const KernelSet s : {KernelSet::baseline, KernelSet::avx2, KernelSet::avx512}) {
    if (std::strcmp(text, kernel_set_name(s)) == 0) {
      out = s;
      return true;
    }
  }
  return false;
}

/// What the CPU (and the OS) support, independent of any cap.
struct CpuFeatures {
  bool avx2_fma = false;   ///< AVX2 + FMA + OS support of YMM state
  bool avx512 = false;     ///< AVX-512 F, BW, DQ, VL + OS support of ZMM and opmask state
  bool vpopcntdq = false;  ///< AVX512_VPOPCNTDQ (only set when avx512 is)
  bool popcnt = false;     ///< POPCNT
};

namespace detail::cpu {

#if DEEPSIG_DISPATCH
inline CpuFeatures detect() noexcept {
  CpuFeatures f;
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (__get_cpuid_max(0, nullptr) < 7) return f;
  __cpuid_count(1, 0, a, b, c, d);
  const bool osxsave = (c >> 27) & 1u, avx = (c >> 28) & 1u, fma = (c >> 12) & 1u;
  f.popcnt = (c >> 23) & 1u;
  if (!osxsave || !avx) return f;
  unsigned xcr0_lo = 0, xcr0_hi = 0;
  __asm__ volatile("xgetbv" : "=a"(xcr0_lo), "=d"(xcr0_hi) : "c"(0u));
  (void)xcr0_hi;
  const bool ymm_state = (xcr0_lo & 0x6u) == 0x6u;     // XMM and YMM
  const bool zmm_state = (xcr0_lo & 0xE6u) == 0xE6u;   // + opmask, ZMM_Hi256, Hi16_ZMM
  __cpuid_count(7, 0, a, b, c, d);
  const bool avx2 = (b >> 5) & 1u, bmi1 = (b >> 3) & 1u, bmi2 = (b >> 8) & 1u;
  const bool avx512f = (b >> 16) & 1u, avx512dq = (b >> 17) & 1u, avx512bw = (b >> 30) & 1u,
             avx512vl = (b >> 31) & 1u;
  f.avx2_fma = ymm_state && avx2 && fma && bmi1 && bmi2;
  f.avx512 = f.avx2_fma && zmm_state && avx512f && avx512dq && avx512bw && avx512vl;
  f.vpopcntdq = f.avx512 && ((c >> 14) & 1u);
  return f;
}
#else
inline CpuFeatures detect() noexcept { return {}; }
#endif

// The kernel set compiled in when dispatch is off: what the compile flags allow.
#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
inline constexpr KernelSet kCompiledSet = KernelSet::avx512;
#elif defined(__AVX2__) && defined(__FMA__)
inline constexpr KernelSet kCompiledSet = KernelSet::avx2;
#else
inline constexpr KernelSet kCompiledSet = KernelSet::baseline;
#endif

inline const CpuFeatures& features() noexcept {
  static const CpuFeatures f = detect();  // thread-safe one-time initialisation, no global ctor
  return f;
}

inline KernelSet best_supported() noexcept {
  const CpuFeatures& f = features();
  return f.avx512 ? KernelSet::avx512 : f.avx2_fma ? KernelSet::avx2 : KernelSet::baseline;
}

// The cap set by set_max_kernel_set (initially the widest set).
inline std::atomic<unsigned char>& cap_slot() noexcept {
  static std::atomic<unsigned char> slot{static_cast<unsigned char>(KernelSet::avx512)};
  return slot;
}

// The active set, 0xFF until first computed.
inline std::atomic<unsigned char>& active_slot() noexcept {
  static std::atomic<unsigned char> slot{0xFF};
  return slot;
}

// The cap from DEEPSIG_MAX_ISA, read once.
inline KernelSet env_cap() noexcept {
  static const KernelSet cap = [] {
    KernelSet s = KernelSet::avx512;
    if (!parse_kernel_set(std::getenv("DEEPSIG_MAX_ISA"), s)) s = KernelSet::avx512;
    return s;
  }();
  return cap;
}

inline KernelSet min_set(KernelSet a, KernelSet b) noexcept { return a < b ? a : b; }

inline KernelSet compute_active() noexcept {
  const auto cap = static_cast<KernelSet>(cap_slot().load(std::memory_order_relaxed));
  return min_set(min_set(best_supported(), env_cap()), cap);
}

}  // namespace detail::cpu

/// The CPU's features (CPUID + XGETBV, detected once). All false when dispatch is off.
[[nodiscard]] inline const CpuFeatures& cpu_features() noexcept { return detail::cpu::features(); }

/// Whether the CPU can run kernel set `s` (with dispatch off: whether it is the compiled set
/// or below it... only the compiled set exists then, so only that one is "supported").
[[nodiscard]] inline bool kernel_set_supported(KernelSet s) noexcept {
#if DEEPSIG_DISPATCH
  return s <= detail::cpu::best_supported();
#else
  return s == detail::cpu::kCompiledSet;
#endif
}

/// The kernel set the next call will use: the widest the CPU supports, capped by
/// DEEPSIG_MAX_ISA and set_max_kernel_set. O(1) after the first call (one atomic load).
[[nodiscard]] inline KernelSet active_kernel_set() noexcept {
#if DEEPSIG_DISPATCH
  unsigned char v = detail::cpu::active_slot().load(std::memory_order_relaxed);
  if (v == 0xFF) {
    v = static_cast<unsigned char>(detail::cpu::compute_active());
    detail::cpu::active_slot().store(v, std::memory_order_relaxed);
  }
  return static_cast<KernelSet>(v);
#else
  return detail::cpu::kCompiledSet;
#endif
}

/// Caps the kernel set at `s` for the whole program (sets above what the CPU supports are
/// never used anyway). Returns the previous cap. Calls already running keep their set.
/// Ignored (returns `s`) when dispatch is off.
inline KernelSet set_max_kernel_set(KernelSet s) noexcept {
#if DEEPSIG_DISPATCH
  const auto old = static_cast<KernelSet>(detail::cpu::cap_slot().exchange(static_cast<unsigned char>(s)));
  detail::cpu::active_slot().store(static_cast<unsigned char>(detail::cpu::compute_active()),
                                   std::memory_order_relaxed);
  return old;
#else
  return s;
#endif
}

DEEPSIG_END_NAMESPACE
