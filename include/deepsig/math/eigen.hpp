// deepsig: eigenvalues and eigenvectors of a dense symmetric matrix, in double precision.
//
// Used by the PCA-sign baseline (eval/baselines.hpp), which needs the leading 32 eigenvectors
// of a channel's feature covariance (up to 750 x 750 for the paper's segment length).
//
// Method: the classic two-phase algorithm (Golub & Van Loan, "Matrix Computations", 4th ed.,
// sections 8.3.1 and 8.3.3):
//   1. Householder reduction to a symmetric tridiagonal T = Q^T A Q (about 2 n^3 flops);
//   2. implicit QL iterations with Wilkinson-type shifts on T (as EISPACK tql2 / JAMA); the plane
//      rotations are recorded (about n^2 of them) instead of being accumulated into all n
//      eigenvectors, which would cost about 6 n^3 flops;
//   3. only the requested eigenvectors z of T are formed, by applying the recorded rotations to
//      unit vectors (O(n^2) per vector), and transformed back, u = Q z (2 n^2 flops each).
// Everything is deterministic: the same matrix gives the same bits on the same build (no
// threads, no random starts). The result is sorted by descending eigenvalue, ties in the order
// the QL iteration found them, and the sign of each vector is fixed so that its component of
// largest magnitude (the first such one) is positive.
//
// Accuracy: backward stable, so ||A u - lambda u|| is a small multiple of eps * ||A|| for every
// returned pair and the vectors are orthonormal to about n * eps, including for repeated or zero
// eigenvalues (any orthonormal basis of such an eigenspace may be returned).
//
// Cost: for n = 750 (full rank) and the leading 32 pairs, about 0.4 s on one core (Release,
// default flags, measured on a shared 2-core machine: 0.25 s reduction, 0.15 s QL; the whole
// decomposition about 1 s). tests/math/test_eigen.cpp prints the time of its 750 x 750 case.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/math/matrix.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Eigenpairs of a symmetric matrix, sorted by descending eigenvalue.
struct SymmetricEigen {
  /// values[i] is the i-th largest eigenvalue.
  std::vector<double> values;
  /// count x n: row i is the unit eigenvector of values[i] (sign: largest |component| positive).
  Matrix<double> vectors;
};

/// The `count` largest eigenvalues of the symmetric n x n matrix `a` and their eigenvectors.
/// Only the lower triangle (j <= i) of `a` is read. count <= n (asserted); count == n gives the
/// whole decomposition. Throws deepsig::error if `a` holds a NaN or an infinity, or if the QL
/// iteration does not converge (not observed in practice). Allocates an n x n double copy of `a`,
/// the recorded QL rotations (24 bytes each, about n^2 of them: 13 MB for n = 750) and
/// n x count doubles; O(n^3) time.
/// Precondition (asserted): a is square.
[[nodiscard]] inline SymmetricEigen symmetric_eigen(MatrixView<const double> a, std::size_t count);

/// The whole decomposition (count = n).
[[nodiscard]] inline SymmetricEigen symmetric_eigen(MatrixView<const double> a) {
  return symmetric_eigen(a, a.rows());
}

DEEPSIG_END_NAMESPACE

#include "deepsig/math/detail/eigen_impl.hpp"
