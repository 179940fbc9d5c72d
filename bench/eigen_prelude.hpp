// Eigen for the baselines measured in the same binary, when bench/CMakeLists.txt found it
// (DEEPSIG_HAVE_EIGEN). GCC 12 reports a false -Wmaybe-uninitialized inside Eigen's AVX-512
// packet code when the benchmarks are built with -march=native; it is Eigen's code, not ours.
#pragma once

#if defined(DEEPSIG_HAVE_EIGEN)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <Eigen/Core>
#endif
