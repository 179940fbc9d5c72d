// deepsig: 3-vectors, 3x3 rotation matrices and quaternions for kinematics.
//
// Conventions: column vectors, right-handed axes, angles in degrees at the API boundary.
// `rotation(axis, deg)` is the active rotation about a principal axis. An Euler sequence is
// written as the matrix product in left-to-right order: `euler({Z, Y, X}, ...)` is
// Rz * Ry * Rx, so a vector is rotated about X first. This is how BVH's channel order
// reads (`Zrotation Yrotation Xrotation` means Rz * Ry * Rx).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "deepsig/config.hpp"

DEEPSIG_BEGIN_NAMESPACE

struct Vec3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;

  constexpr double& operator[](int i) noexcept { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr double operator[](int i) const noexcept { return i == 0 ? x : (i == 1 ? y : z); }
  friend constexpr Vec3 operator+(Vec3 a, Vec3 b) noexcept { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend constexpr Vec3 operator-(Vec3 a, Vec3 b) noexcept { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend constexpr Vec3 operator*(Vec3 a, double s) noexcept { return {a.x * s, a.y * s, a.z * s}; }
  friend constexpr Vec3 operator*(double s, Vec3 a) noexcept { return a * s; }
  constexpr Vec3& operator+=(Vec3 b) noexcept { return *this = *this + b; }
  friend constexpr bool operator==(Vec3, Vec3) = default;
};

constexpr double dot(Vec3 a, Vec3 b) noexcept { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(Vec3 a, Vec3 b) noexcept {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(Vec3 a) noexcept { return std::sqrt(dot(a, a)); }

/// Principal axes.
enum class Axis : std::uint8_t { x = 0, y = 1, z = 2 };

inline constexpr double kDegToRad = std::numbers::pi / 180.0;
inline constexpr double kRadToDeg = 180.0 / std::numbers::pi;

/// Row-major 3x3 matrix; used for rotations.
struct Mat3 {
  std::array<double, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};

  constexpr double operator()(int r, int c) const noexcept { return m[static_cast<std::size_t>(r * 3 + c)]; }
  constexpr double& operator()(int r, int c) noexcept { return m[static_cast<std::size_t>(r * 3 + c)]; }

  static constexpr Mat3 identity() noexcept { return {}; }

  friend constexpr Mat3 operator*(const Mat3& a, const Mat3& b) noexcept {
    Mat3 r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r(i, j) = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j);
    return r;
  }
  friend constexpr Vec3 operator*(const Mat3& a, Vec3 v) noexcept {
    return {a(0, 0) * v.x + a(0, 1) * v.y + a(0, 2) * v.z, a(1, 0) * v.x + a(1, 1) * v.y + a(1, 2) * v.z,
            a(2, 0) * v.x + a(2, 1) * v.y + a(2, 2) * v.z};
  }
  [[nodiscard]] constexpr Mat3 transposed() const noexcept {
    Mat3 r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r(i, j) = (*this)(j, i);
    return r;
  }
};

/// Active rotation by `degrees` about `axis`.
inline Mat3 rotation(Axis axis, double degrees) noexcept {
  const double a = degrees * kDegToRad;
  const double c = std::cos(a);
  const double s = std::sin(a);
  Mat3 r;
  switch (axis) {
    case Axis::x: r.m = {1, 0, 0, 0, c, -s, 0, s, c}; break;
    case Axis::y: r.m = {c, 0, s, 0, 1, 0, -s, 0, c}; break;
    case Axis::z: r.m = {c, -s, 0, s, c, 0, 0, 0, 1}; break;
  }
  return r;
}

/// Product R(order[0], deg[0]) * R(order[1], deg[1]) * R(order[2], deg[2]).
inline Mat3 euler(std::array<Axis, 3> order, std::array<double, 3> degrees) noexcept {
  return rotation(order[0], degrees[0]) * rotation(order[1], degrees[1]) * rotation(order[2], degrees[2]);
}

/// Inverse of `euler`: angles (degrees) such that euler(order, angles) == r, for a proper
/// rotation `r` and an order using three distinct axes (Tait-Bryan). The middle angle is in
/// [-90, 90]. At gimbal lock (middle angle +/-90) the third angle is 0 up to rounding. The
/// matrix is reproduced to rounding error everywhere, including close to gimbal lock.
inline std::array<double, 3> to_euler(const Mat3& r, std::array<Axis, 3> order) noexcept {
  // Write R = R_a(t0) R_b(t1) R_c(t2) with (a, b, c) a permutation of (x, y, z). With
  // indices i=a, j=b, k=c and sign s = +1 for even permutations, the entries are
  // R(i,k) = s * sin(t1); R(j,k) = -s * sin(t0) cos(t1), R(k,k) = cos(t0) cos(t1);
  // R(i,j) = -s * cos(t1) sin(t2), R(i,i) = cos(t1) cos(t2).
  const int i = static_cast<int>(order[0]);
  const int j = static_cast<int>(order[1]);
  const int k = static_cast<int>(order[2]);
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  // cos(t1) from the two entries of row i that carry it, not from asin: near gimbal lock
  // asin loses half the digits and the angles from it no longer reproduce R.
  const double c1 = std::hypot(r(i, i), r(i, j));
  const double t1 = std::atan2(s * r(i, k), c1);
  double t0 = 0.0;
  if (c1 > 1e-12) {
    t0 = std::atan2(-s * r(j, k), r(k, k));
  } else {
    // Gimbal lock: only t0 +/- t2 is determined; put it all into t0.
    t0 = std::atan2(s * r(k, j), r(j, j));
  }
  // t2 from N = R_a(t0)^T R = R_b(t1) R_c(t2), whose row j is row j of R_c(t2):
  // N(j,i) = s * sin(t2), N(j,j) = cos(t2). Taking t2 from the residual of t0 keeps the
  // product exact even when t0 itself is poorly determined (close to gimbal lock).
  const double c0 = std::cos(t0);
  const double s0 = std::sin(t0);
  // Row j of R_a(t0)^T is e_j * c0 + e_k * (s * s0) in the (i, j, k) frame.
  const double nji = c0 * r(j, i) + s * s0 * r(k, i);
  const double njj = c0 * r(j, j) + s * s0 * r(k, j);
  const double t2 = std::atan2(s * nji, njj);
  return {t0 * kRadToDeg, t1 * kRadToDeg, t2 * kRadToDeg};
}

/// Unit quaternion (w, x, y, z).
struct Quat {
  double w = 1.0;
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

/// Quaternion of a proper rotation matrix (Shepperd's method, numerically stable).
inline Quat to_quat(const Mat3& r) noexcept {
  Quat q;
  const double tr = r(0, 0) + r(1, 1) + r(2, 2);
  if (tr > 0.0) {
    const double s = std::sqrt(tr + 1.0) * 2.0;
    q = {0.25 * s, (r(2, 1) - r(1, 2)) / s, (r(0, 2) - r(2, 0)) / s, (r(1, 0) - r(0, 1)) / s};
  } else if (r(0, 0) > r(1, 1) && r(0, 0) > r(2, 2)) {
    const double s = std::sqrt(1.0 + r(0, 0) - r(1, 1) - r(2, 2)) * 2.0;
    q = {(r(2, 1) - r(1, 2)) / s, 0.25 * s, (r(0, 1) + r(1, 0)) / s, (r(0, 2) + r(2, 0)) / s};
  } else if (r(1, 1) > r(2, 2)) {
    const double s = std::sqrt(1.0 + r(1, 1) - r(0, 0) - r(2, 2)) * 2.0;
    q = {(r(0, 2) - r(2, 0)) / s, (r(0, 1) + r(1, 0)) / s, 0.25 * s, (r(1, 2) + r(2, 1)) / s};
  } else {
    const double s = std::sqrt(1.0 + r(2, 2) - r(0, 0) - r(1, 1)) * 2.0;
    q = {(r(1, 0) - r(0, 1)) / s, (r(0, 2) + r(2, 0)) / s, (r(1, 2) + r(2, 1)) / s, 0.25 * s};
  }
  return q;
}

DEEPSIG_END_NAMESPACE
