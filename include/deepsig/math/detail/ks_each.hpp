// deepsig: includes DEEPSIG_KS_FILE_ once per kernel set (internal; no include guard). With
// dispatch on: three copies (baseline, avx2, avx512), each in its target region; with dispatch
// off (DEEPSIG_NO_DISPATCH, MSVC, other architectures): one copy, of the set the compile flags
// allow, without any target region.
#if DEEPSIG_DISPATCH
#define DEEPSIG_KS_ID_ 0
#include "deepsig/math/detail/target_begin.hpp"
#include DEEPSIG_KS_FILE_
#include "deepsig/math/detail/target_end.hpp"
#undef DEEPSIG_KS_ID_
#define DEEPSIG_KS_ID_ 1
#include "deepsig/math/detail/target_begin.hpp"
#include DEEPSIG_KS_FILE_
#include "deepsig/math/detail/target_end.hpp"
#undef DEEPSIG_KS_ID_
#define DEEPSIG_KS_ID_ 2
#include "deepsig/math/detail/target_begin.hpp"
#include DEEPSIG_KS_FILE_
#include "deepsig/math/detail/target_end.hpp"
#undef DEEPSIG_KS_ID_
#else
#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
#define DEEPSIG_KS_ID_ 2
#elif defined(__AVX2__) && defined(__FMA__)
#define DEEPSIG_KS_ID_ 1
#else
#define DEEPSIG_KS_ID_ 0
#endif
#include "deepsig/math/detail/target_begin.hpp"
#include DEEPSIG_KS_FILE_
#include "deepsig/math/detail/target_end.hpp"
#undef DEEPSIG_KS_ID_
#endif
