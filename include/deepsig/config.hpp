// deepsig: configuration, version and the versioned inline namespace.
//
// Every public declaration lives in `deepsig::DEEPSIG_ABI_NAMESPACE`, an inline namespace
// whose name carries the library version. Two translation units that include different
// versions of deepsig therefore produce different mangled names and fail to link instead
// of silently mixing layouts (the same idea as nlohmann/json's ABI macros and fmt's `v11`).
//
// Translation units of one program built with different instruction-set flags (-mavx2,
// -march=...) are fine: the SIMD kernels are compiled once per kernel set in namespaces named
// after the set and chosen at run time (math/cpu.hpp), so their layouts never depend on the
// flags of the file that includes them. DEEPSIG_NO_DISPATCH must be the same in every
// translation unit.
#pragma once

#include <cstdio>
#include <cstdlib>

#define DEEPSIG_VERSION_MAJOR 0
#define DEEPSIG_VERSION_MINOR 1
#define DEEPSIG_VERSION_PATCH 0
#define DEEPSIG_VERSION (DEEPSIG_VERSION_MAJOR * 10000 + DEEPSIG_VERSION_MINOR * 100 + DEEPSIG_VERSION_PATCH)

#define DEEPSIG_ABI_NAMESPACE v0_1

#define DEEPSIG_BEGIN_NAMESPACE \
  namespace deepsig {           \
  inline namespace DEEPSIG_ABI_NAMESPACE {
#define DEEPSIG_END_NAMESPACE \
  }                           \
  }

// DEEPSIG_ASSERT guards programming errors on hot paths (index out of range, mismatched
// shapes). It is on in Debug builds and in the tests (define DEEPSIG_ENABLE_ASSERTS), off
// when NDEBUG is defined. Untrusted input (files, user strings) is never checked with it:
// that is validated in every build type and reported with a typed exception.
#if !defined(DEEPSIG_ENABLE_ASSERTS) && !defined(NDEBUG)
#define DEEPSIG_ENABLE_ASSERTS 1
#endif

#if defined(DEEPSIG_ENABLE_ASSERTS) && DEEPSIG_ENABLE_ASSERTS
#define DEEPSIG_ASSERT(cond)                                                              \
  ((cond) ? static_cast<void>(0)                                                         \
          : ::deepsig::detail_assert::fail(#cond, __FILE__, __LINE__))
#else
#define DEEPSIG_ASSERT(cond) static_cast<void>(0)
#endif

namespace deepsig::detail_assert {
[[noreturn]] inline void fail(const char* cond, const char* file, int line) noexcept {
  std::fprintf(stderr, "%s:%d: deepsig assertion failed: %s\n", file, line, cond);
  std::abort();
}
}  // namespace deepsig::detail_assert
