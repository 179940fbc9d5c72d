// deepsig: implementation of math/eigen.hpp. Include math/eigen.hpp instead.
#pragma once

#include "deepsig/math/eigen.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

// Householder reduction of the symmetric matrix held in full in `w` (n x n, both triangles) to
// tridiagonal form: on return d (diagonal) and e (e[i] = T(i, i+1), e[n-1] = 0) describe T, and
// row k of `w`, columns k+1..n-1, holds the Householder vector v_k of H_k = I - beta[k] v_k v_k^T
// (beta[k] == 0 means H_k = I). Q = H_0 H_1 ... H_{n-3}, T = Q^T A Q.
inline void householder_tridiagonalize(Matrix<double>& w, std::vector<double>& d, std::vector<double>& e,
                                       std::vector<double>& beta) {
  const std::size_t n = w.rows();
  d.assign(n, 0.0);
  e.assign(n, 0.0);
  beta.assign(n, 0.0);
  std::vector<double> p(n);
  // Entries below eps * max|A| are rounding noise. A column whose part below the subdiagonal is
  // all noise is taken as tridiagonal: a reflector built from it would divide by the square of
  // a number near 1e-156 and overflow to inf (a rank-1 covariance of two rows did, and the NaN
  // it left sent the QL search past the end of d).
  double largest = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) largest = (std::max)(largest, std::fabs(w(i, j)));
  const double noise = 0x1.0p-52 * largest;
  const double negligible = noise * noise;
  for (std::size_t k = 0; k + 2 < n; ++k) {
    const std::size_t m = n - k - 1;
    d[k] = w(k, k);
    double* x = &w(k, k + 1);  // row k equals column k: the trailing block is kept symmetric
    double sigma = 0.0;
    for (std::size_t i = 1; i < m; ++i) sigma += x[i] * x[i];
    if (sigma <= negligible) {  // already tridiagonal in this column, up to rounding
      e[k] = x[0];
      continue;
    }
    const double norm = std::sqrt(x[0] * x[0] + sigma);
    const double alpha = x[0] > 0.0 ? -norm : norm;  // v0 = x0 - alpha without cancellation
    x[0] -= alpha;
    const double b = 2.0 / (x[0] * x[0] + sigma);
    beta[k] = b;
    e[k] = alpha;
    // B := H B H for the trailing block B = w[k+1.., k+1..]: p = b B v, q = p - (b/2)(p.v) v,
    // B -= v q^T + q v^T (Golub & Van Loan algorithm 8.3.1).
    double pv = 0.0;
    for (std::size_t i = 0; i < m; ++i) {
      const double* row = &w(k + 1 + i, k + 1);
      double acc = 0.0;
      for (std::size_t j = 0; j < m; ++j) acc += row[j] * x[j];
      p[i] = b * acc;
      pv += p[i] * x[i];
    }
    const double kk = 0.5 * b * pv;
    for (std::size_t i = 0; i < m; ++i) p[i] -= kk * x[i];
    for (std::size_t i = 0; i < m; ++i) {
      double* row = &w(k + 1 + i, k + 1);
      const double vi = x[i], qi = p[i];
      for (std::size_t j = 0; j < m; ++j) row[j] -= vi * p[j] + qi * x[j];
    }
  }
  if (n >= 2) {
    d[n - 2] = w(n - 2, n - 2);
    e[n - 2] = w(n - 1, n - 2);
  }
  if (n >= 1) d[n - 1] = w(n - 1, n - 1);
}

// One plane rotation of the QL sweep: rows i and i+1 of the eigenvector accumulator Z^T become
// (c row_i - s row_{i+1}, s row_i + c row_{i+1}).
struct PlaneRotation {
  std::size_t i;
  double c, s;
};

// Implicit QL on the tridiagonal (d, e) (EISPACK tql2 as in JAMA). Instead of accumulating the
// rotations into all n eigenvectors (6 n^3 flops), it records them: Z^T = R_m ... R_1, so any
// single eigenvector (row of Z^T) is recovered later by applying the transposed rotations in
// reverse order to a unit vector, O(1) per rotation and vector.
inline void tridiagonal_ql(std::vector<double>& d, std::vector<double>& e, std::vector<PlaneRotation>& rotations) {
  const std::size_t n = d.size();
  constexpr double eps = 0x1.0p-52;
  constexpr int kMaxIterations = 60;
  double f = 0.0, tst1 = 0.0;
  for (std::size_t l = 0; l < n; ++l) {
    tst1 = (std::max)(tst1, std::fabs(d[l]) + std::fabs(e[l]));
    // The first negligible off-diagonal at or after l. e[n-1] is 0 in exact arithmetic; the
    // search stops there whatever it holds, so a value that is not finite cannot take it past
    // the end (it is caught below).
    std::size_t m = l;
    while (m + 1 < n && !(std::fabs(e[m]) <= eps * tst1)) ++m;
    if (m > l) {
      int iter = 0;
      do {
        if (++iter > kMaxIterations) throw error("symmetric_eigen: QL iteration did not converge");
        // Implicit shift from the leading 2 x 2 block.
        double g = d[l];
        double p = (d[l + 1] - g) / (2.0 * e[l]);
        double r = std::hypot(p, 1.0);
        if (p < 0) r = -r;
        d[l] = e[l] / (p + r);
        d[l + 1] = e[l] * (p + r);
        const double dl1 = d[l + 1];
        double h = g - d[l];
        for (std::size_t i = l + 2; i < n; ++i) d[i] -= h;
        f += h;
        // The QL sweep from m - 1 down to l.
        p = d[m];
        double c = 1.0, c2 = 1.0, c3 = 1.0;
        const double el1 = e[l + 1];
        double s = 0.0, s2 = 0.0;
        for (std::size_t i = m; i-- > l;) {
          c3 = c2;
          c2 = c;
          s2 = s;
          g = c * e[i];
          h = c * p;
          r = std::hypot(p, e[i]);
          e[i + 1] = s * r;
          s = e[i] / r;
          c = p / r;
          p = c * d[i] - s * g;
          d[i + 1] = h + s * (c * g + s * d[i]);
          rotations.push_back({i, c, s});
        }
        p = -s * s2 * c3 * el1 * e[l] / dl1;
        e[l] = s * p;
        d[l] = c * p;
        if (!std::isfinite(e[l]) || !std::isfinite(d[l])) throw error("symmetric_eigen: QL iteration broke down");
      } while (std::fabs(e[l]) > eps * tst1);
    }
    d[l] += f;
    e[l] = 0.0;
  }
}

}  // namespace detail

inline SymmetricEigen symmetric_eigen(MatrixView<const double> a, std::size_t count) {
  DEEPSIG_ASSERT(a.rows() == a.cols());
  const std::size_t n = a.rows();
  DEEPSIG_ASSERT(count <= n);
  count = (std::min)(count, n);
  Matrix<double> w(n, n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j <= i; ++j) {
      const double v = a(i, j);
      if (!std::isfinite(v)) {
        throw error("symmetric_eigen: element (" + std::to_string(i) + ", " + std::to_string(j) +
                    ") is not finite");
      }
      w(i, j) = v;
      w(j, i) = v;
    }
  }
  std::vector<double> d, e, beta;
  detail::householder_tridiagonalize(w, d, e, beta);
  std::vector<detail::PlaneRotation> rotations;
  detail::tridiagonal_ql(d, e, rotations);

  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return d[x] > d[y]; });

  // The selected eigenvectors of T, as the columns of z (n x count, so that every rotation
  // updates two contiguous rows): column r starts as e_{order[r]} and gets R_m^T ... R_1^T.
  Matrix<double> z(n, count, 0.0);
  for (std::size_t r = 0; r < count; ++r) z(order[r], r) = 1.0;
  for (std::size_t t = rotations.size(); t-- > 0;) {
    const detail::PlaneRotation g = rotations[t];
    double* zi = z.row(g.i).data();
    double* zi1 = z.row(g.i + 1).data();
    for (std::size_t r = 0; r < count; ++r) {
      const double x = zi[r], y = zi1[r];
      zi[r] = g.c * x + g.s * y;
      zi1[r] = g.c * y - g.s * x;
    }
  }

  SymmetricEigen out;
  out.values.resize(count);
  out.vectors.resize(count, n);
  for (std::size_t r = 0; r < count; ++r) {
    out.values[r] = d[order[r]];
    const std::span<double> u = out.vectors.row(r);
    for (std::size_t j = 0; j < n; ++j) u[j] = z(j, r);
    // u = H_0 (H_1 (... H_{n-3} z)).
    for (std::size_t k = n >= 3 ? n - 2 : 0; k-- > 0;) {
      if (beta[k] == 0.0) continue;
      const double* v = &w(k, k + 1);
      double dot = 0.0;
      for (std::size_t j = k + 1; j < n; ++j) dot += v[j - k - 1] * u[j];
      dot *= beta[k];
      for (std::size_t j = k + 1; j < n; ++j) u[j] -= dot * v[j - k - 1];
    }
    // Deterministic sign: the first component of largest magnitude is positive.
    std::size_t best = 0;
    for (std::size_t j = 1; j < n; ++j) {
      if (std::fabs(u[j]) > std::fabs(u[best])) best = j;
    }
    if (n > 0 && u[best] < 0.0) {
      for (double& x : u) x = -x;
    }
  }
  return out;
}

DEEPSIG_END_NAMESPACE
