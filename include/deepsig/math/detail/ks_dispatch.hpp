// deepsig: DEEPSIG_KS_DISPATCH_(set, prefix, statement) runs `statement` with the namespace alias K
// naming prefix::ks_baseline, prefix::ks_avx2 or prefix::ks_avx512, the copy of the kernels of
// kernel set `set` (see ks_each.hpp). Internal.
#pragma once

#include "deepsig/math/cpu.hpp"

#if DEEPSIG_DISPATCH
#define DEEPSIG_KS_DISPATCH_(set, prefix, ...)         \
  do {                                         \
    switch (set) {                             \
      case ::deepsig::KernelSet::avx512: {     \
        namespace K = prefix::ks_avx512;               \
        __VA_ARGS__;                           \
      } break;                                 \
      case ::deepsig::KernelSet::avx2: {       \
        namespace K = prefix::ks_avx2;                 \
        __VA_ARGS__;                           \
      } break;                                 \
      case ::deepsig::KernelSet::baseline: {   \
        namespace K = prefix::ks_baseline;             \
        __VA_ARGS__;                           \
      } break;                                 \
    }                                          \
  } while (0)
#else
#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
#define DEEPSIG_KS_COMPILED_NS_ ks_avx512
#elif defined(__AVX2__) && defined(__FMA__)
#define DEEPSIG_KS_COMPILED_NS_ ks_avx2
#else
#define DEEPSIG_KS_COMPILED_NS_ ks_baseline
#endif
#define DEEPSIG_KS_DISPATCH_(set, prefix, ...)    \
  do {                                    \
    (void)(set);                          \
    namespace K = prefix::DEEPSIG_KS_COMPILED_NS_; \
    __VA_ARGS__;                          \
  } while (0)
#endif
