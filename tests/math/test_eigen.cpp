// Tests for deepsig/math/eigen.hpp: known decompositions, residuals and orthonormality on random
// symmetric matrices, repeated and zero eigenvalues, sign convention, determinism, speed.
#include <deepsig/math/eigen.hpp>
#include <deepsig/math/random.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

namespace {

using deepsig::Matrix;
using deepsig::SymmetricEigen;

// A random orthogonal n x n matrix (rows orthonormal): Gram-Schmidt (twice) on Gaussian rows.
Matrix<double> random_orthogonal(std::size_t n, std::uint64_t seed) {
  deepsig::Rng rng(seed);
  Matrix<double> q(n, n);
  for (std::size_t i = 0; i < n * n; ++i) q.data()[i] = rng.normal();
  for (std::size_t i = 0; i < n; ++i) {
    for (int pass = 0; pass < 2; ++pass) {
      for (std::size_t j = 0; j < i; ++j) {
        double dot = 0.0;
        for (std::size_t k = 0; k < n; ++k) dot += q(i, k) * q(j, k);
        for (std::size_t k = 0; k < n; ++k) q(i, k) -= dot * q(j, k);
      }
    }
    double norm = 0.0;
    for (std::size_t k = 0; k < n; ++k) norm += q(i, k) * q(i, k);
    norm = std::sqrt(norm);
    for (std::size_t k = 0; k < n; ++k) q(i, k) /= norm;
  }
  return q;
}

// A = sum_i lambda_i q_i q_i^T (q_i = row i of q).
Matrix<double> compose(const Matrix<double>& q, const std::vector<double>& lambda) {
  const std::size_t n = q.rows();
  Matrix<double> a(n, n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t r = 0; r < n; ++r)
      for (std::size_t c = 0; c < n; ++c) a(r, c) += lambda[i] * q(i, r) * q(i, c);
  return a;
}

Matrix<double> random_spd(std::size_t n, std::size_t inner, std::uint64_t seed) {
  deepsig::Rng rng(seed);
  Matrix<double> b(n, inner);
  for (std::size_t i = 0; i < n * inner; ++i) b.data()[i] = rng.normal();
  Matrix<double> a(n, n, 0.0);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c <= r; ++c) {
      double acc = 0.0;
      for (std::size_t k = 0; k < inner; ++k) acc += b(r, k) * b(c, k);
      a(r, c) = acc / static_cast<double>(inner);
      a(c, r) = a(r, c);
    }
  return a;
}

// max_i ||A u_i - lambda_i u_i|| / max|lambda| and max |U U^T - I|.
void expect_valid(const Matrix<double>& a, const SymmetricEigen& eig, double tol) {
  const std::size_t n = a.rows(), k = eig.values.size();
  ASSERT_EQ(eig.vectors.rows(), k);
  ASSERT_EQ(eig.vectors.cols(), n);
  double scale = 0.0;
  for (std::size_t i = 0; i < n * n; ++i) scale = (std::max)(scale, std::fabs(a.data()[i]));
  scale = (std::max)(scale * static_cast<double>(n), 1e-300);
  double worst_residual = 0.0, worst_orth = 0.0;
  for (std::size_t i = 0; i < k; ++i) {
    if (i > 0) {
      EXPECT_GE(eig.values[i - 1], eig.values[i]) << "not sorted at " << i;
    }
    double res = 0.0;
    for (std::size_t r = 0; r < n; ++r) {
      double av = 0.0;
      for (std::size_t c = 0; c < n; ++c) av += a(r, c) * eig.vectors(i, c);
      const double diff = av - eig.values[i] * eig.vectors(i, r);
      res += diff * diff;
    }
    worst_residual = (std::max)(worst_residual, std::sqrt(res) / scale);
    for (std::size_t j = 0; j <= i; ++j) {
      double dot = 0.0;
      for (std::size_t c = 0; c < n; ++c) dot += eig.vectors(i, c) * eig.vectors(j, c);
      worst_orth = (std::max)(worst_orth, std::fabs(dot - (i == j ? 1.0 : 0.0)));
    }
  }
  EXPECT_LE(worst_residual, tol);
  EXPECT_LE(worst_orth, tol);
}

TEST(SymmetricEigen, DiagonalMatrix) {
  const std::vector<double> diag = {3.0, -1.0, 7.0, 0.5, 2.0};
  Matrix<double> a(5, 5, 0.0);
  for (std::size_t i = 0; i < 5; ++i) a(i, i) = diag[i];
  const SymmetricEigen eig = deepsig::symmetric_eigen(a);
  const std::vector<double> want = {7.0, 3.0, 2.0, 0.5, -1.0};
  const std::vector<std::size_t> axis = {2, 0, 4, 3, 1};
  ASSERT_EQ(eig.values.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_NEAR(eig.values[i], want[i], 1e-14);
    for (std::size_t c = 0; c < 5; ++c) {
      // Unit axis vectors, sign positive by the convention.
      EXPECT_NEAR(eig.vectors(i, c), c == axis[i] ? 1.0 : 0.0, 1e-14) << i << "," << c;
    }
  }
}

TEST(SymmetricEigen, TinyMatrices) {
  Matrix<double> one(1, 1, -4.0);
  const SymmetricEigen e1 = deepsig::symmetric_eigen(one);
  ASSERT_EQ(e1.values.size(), 1u);
  EXPECT_EQ(e1.values[0], -4.0);
  EXPECT_EQ(e1.vectors(0, 0), 1.0);
  // [[2, 1], [1, 2]]: 3 with (1, 1)/sqrt2, 1 with (1, -1)/sqrt2 (sign: first largest positive).
  Matrix<double> two(2, 2, 1.0);
  two(0, 0) = two(1, 1) = 2.0;
  const SymmetricEigen e2 = deepsig::symmetric_eigen(two);
  EXPECT_NEAR(e2.values[0], 3.0, 1e-14);
  EXPECT_NEAR(e2.values[1], 1.0, 1e-14);
  const double h = std::sqrt(0.5);
  EXPECT_NEAR(e2.vectors(0, 0), h, 1e-14);
  EXPECT_NEAR(e2.vectors(0, 1), h, 1e-14);
  EXPECT_NEAR(std::fabs(e2.vectors(1, 0)), h, 1e-14);
  EXPECT_NEAR(e2.vectors(1, 0), -e2.vectors(1, 1), 1e-14);
  Matrix<double> empty;
  EXPECT_TRUE(deepsig::symmetric_eigen(empty).values.empty());
}

TEST(SymmetricEigen, RotatedDiagonalRecoversValuesAndVectors) {
  const std::size_t n = 40;
  const Matrix<double> q = random_orthogonal(n, 11);
  std::vector<double> lambda(n);
  for (std::size_t i = 0; i < n; ++i) lambda[i] = 100.0 / static_cast<double>(i + 1) - 3.0;  // distinct
  const Matrix<double> a = compose(q, lambda);
  const SymmetricEigen eig = deepsig::symmetric_eigen(a);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_NEAR(eig.values[i], lambda[i], 1e-11 * 100.0) << i;
    double dot = 0.0;
    for (std::size_t c = 0; c < n; ++c) dot += eig.vectors(i, c) * q(i, c);
    EXPECT_NEAR(std::fabs(dot), 1.0, 1e-9) << i;  // same direction up to sign
  }
  expect_valid(a, eig, 1e-12);
}

TEST(SymmetricEigen, RandomSpdResidualsAndOrthonormality) {
  for (std::size_t n : {3u, 17u, 64u, 150u}) {
    const Matrix<double> a = random_spd(n, n + 5, 100 + n);
    const SymmetricEigen eig = deepsig::symmetric_eigen(a);
    expect_valid(a, eig, 1e-12);
    for (double v : eig.values) EXPECT_GT(v, 0.0);
    // Only the lower triangle is read: garbage above the diagonal changes nothing.
    Matrix<double> lower = a;
    for (std::size_t r = 0; r < n; ++r)
      for (std::size_t c = r + 1; c < n; ++c) lower(r, c) = 1e30;
    const std::size_t k = (std::min)(n, std::size_t{5});
    const SymmetricEigen again = deepsig::symmetric_eigen(lower, k);
    for (std::size_t i = 0; i < k; ++i) EXPECT_EQ(again.values[i], eig.values[i]);
  }
}

TEST(SymmetricEigen, RepeatedAndZeroEigenvalues) {
  // Rank 3 in 30 dimensions: 27 zero eigenvalues, and a repeated pair among the rest.
  const std::size_t n = 30;
  const Matrix<double> q = random_orthogonal(n, 5);
  std::vector<double> lambda(n, 0.0);
  lambda[0] = 5.0;
  lambda[1] = 2.0;
  lambda[2] = 2.0;
  const Matrix<double> a = compose(q, lambda);
  const SymmetricEigen eig = deepsig::symmetric_eigen(a, 10);
  ASSERT_EQ(eig.values.size(), 10u);
  EXPECT_NEAR(eig.values[0], 5.0, 1e-12);
  EXPECT_NEAR(eig.values[1], 2.0, 1e-12);
  EXPECT_NEAR(eig.values[2], 2.0, 1e-12);
  for (std::size_t i = 3; i < 10; ++i) EXPECT_NEAR(eig.values[i], 0.0, 1e-12);
  expect_valid(a, eig, 1e-12);
  // The identity: every vector is an eigenvector; the result must still be orthonormal.
  Matrix<double> id(n, n, 0.0);
  for (std::size_t i = 0; i < n; ++i) id(i, i) = 1.0;
  expect_valid(id, deepsig::symmetric_eigen(id), 1e-14);
  Matrix<double> zero(n, n, 0.0);
  expect_valid(zero, deepsig::symmetric_eigen(zero), 1e-14);
}

TEST(SymmetricEigen, SignConventionAndDeterminism) {
  const Matrix<double> a = random_spd(50, 20, 9);
  const SymmetricEigen e1 = deepsig::symmetric_eigen(a, 12);
  const SymmetricEigen e2 = deepsig::symmetric_eigen(a, 12);
  EXPECT_EQ(e1.values, e2.values);
  EXPECT_EQ(e1.vectors, e2.vectors);
  for (std::size_t i = 0; i < 12; ++i) {
    std::size_t best = 0;
    for (std::size_t c = 1; c < 50; ++c)
      if (std::fabs(e1.vectors(i, c)) > std::fabs(e1.vectors(i, best))) best = c;
    EXPECT_GT(e1.vectors(i, best), 0.0) << i;
  }
  // A prefix of the full decomposition.
  const SymmetricEigen full = deepsig::symmetric_eigen(a);
  for (std::size_t i = 0; i < 12; ++i) {
    EXPECT_EQ(full.values[i], e1.values[i]);
    for (std::size_t c = 0; c < 50; ++c) EXPECT_EQ(full.vectors(i, c), e1.vectors(i, c));
  }
}

TEST(SymmetricEigen, RejectsNonFinite) {
  Matrix<double> a(3, 3, 1.0);
  a(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)deepsig::symmetric_eigen(a), deepsig::error);
  a(2, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)deepsig::symmetric_eigen(a), deepsig::error);
}

// Entries near 1e-160 below the subdiagonal (rounding noise, as a rank-1 covariance of two
// feature rows leaves after the first reflection) once made the reflector's 2 / (v.v) overflow:
// the NaN it left sent the QL search past the end of its arrays (an ASan heap overflow, a
// "malloc(): invalid size" abort in `deepsig eval retrieval` on two clips).
TEST(SymmetricEigen, NoiseBelowTheSubdiagonalIsTakenAsZero) {
  const std::size_t n = 6;
  Matrix<double> a(n, n, 0.0);
  for (std::size_t i = 0; i < n; ++i) a(i, i) = static_cast<double>(i + 1);
  for (std::size_t i = 2; i < n; ++i) a(i, 0) = a(0, i) = 1e-160;
  const SymmetricEigen e = deepsig::symmetric_eigen(a);
  ASSERT_EQ(e.values.size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(e.values[i], static_cast<double>(n - i));
    for (std::size_t c = 0; c < n; ++c) EXPECT_EQ(std::fabs(e.vectors(i, c)), c == n - 1 - i ? 1.0 : 0.0) << i << " " << c;
  }
}

// The PCA baseline's largest case: 750 x 750, leading 32 pairs, of rank 200 (so many zero
// eigenvalues too). Unit tests assert no times.
TEST(SymmetricEigen, Size750Top32) {
  const std::size_t n = 750;
  const Matrix<double> a = random_spd(n, 200, 3);
  const SymmetricEigen eig = deepsig::symmetric_eigen(a, 32);
  expect_valid(a, eig, 1e-12);
}

}  // namespace
