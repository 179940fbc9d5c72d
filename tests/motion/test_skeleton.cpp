// Tests for motion/skeleton.hpp (the RawSkeleton -> Skeleton builder) and the rotation
// helpers of math/vec.hpp it relies on (rotation, euler, to_euler, to_quat).
#include "deepsig/motion/skeleton.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "deepsig/math/vec.hpp"
#include "motion/kin_fixtures.hpp"

namespace {

using namespace deepsig;
using kin_test::end_site;
using kin_test::joint;
using kin_test::max_abs_diff;

constexpr std::array<std::array<Axis, 3>, 6> kOrders{{{Axis::x, Axis::y, Axis::z},
                                                      {Axis::x, Axis::z, Axis::y},
                                                      {Axis::y, Axis::x, Axis::z},
                                                      {Axis::y, Axis::z, Axis::x},
                                                      {Axis::z, Axis::x, Axis::y},
                                                      {Axis::z, Axis::y, Axis::x}}};

std::string order_name(std::array<Axis, 3> o) {
  std::string s;
  for (Axis a : o) s += "XYZ"[static_cast<int>(a)];
  return s;
}

// ---- math/vec.hpp ---------------------------------------------------------------------------

TEST(Rotation, PrincipalAxesAreActiveRightHanded) {
  const Vec3 x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};
  EXPECT_LT(norm(rotation(Axis::z, 90) * x - y), 1e-15);
  EXPECT_LT(norm(rotation(Axis::x, 90) * y - z), 1e-15);
  EXPECT_LT(norm(rotation(Axis::y, 90) * z - x), 1e-15);
  EXPECT_LT(norm(rotation(Axis::y, -90) * x - z), 1e-15);
}

TEST(Euler, IsTheProductInListedOrder) {
  const Mat3 e = euler({Axis::z, Axis::y, Axis::x}, {10, 20, 30});
  const Mat3 p = rotation(Axis::z, 10) * rotation(Axis::y, 20) * rotation(Axis::x, 30);
  EXPECT_LT(max_abs_diff(e, p), 1e-15);
  // Rx applied first: x is unchanged by Rx(90), then Rz(90) maps it to y.
  const Vec3 v = euler({Axis::z, Axis::y, Axis::x}, {90, 0, 90}) * Vec3{1, 0, 0};
  EXPECT_LT(norm(v - Vec3{0, 1, 0}), 1e-15);
}

TEST(ToEuler, RecoversAnglesForAllTaitBryanOrders) {
  std::mt19937 rng(7);
  for (const auto& order : kOrders) {
    for (int trial = 0; trial < 2000; ++trial) {
      const std::array<double, 3> a{kin_test::uniform(rng, -179.9, 179.9), kin_test::uniform(rng, -89.9, 89.9),
                                    kin_test::uniform(rng, -179.9, 179.9)};
      const Mat3 r = euler(order, a);
      const std::array<double, 3> b = to_euler(r, order);
      // Inside the principal range the angles themselves come back.
      EXPECT_NEAR(a[0], b[0], 1e-9) << order_name(order);
      EXPECT_NEAR(a[1], b[1], 1e-9) << order_name(order);
      EXPECT_NEAR(a[2], b[2], 1e-9) << order_name(order);
      EXPECT_LT(max_abs_diff(euler(order, b), r), 1e-14) << order_name(order);
    }
  }
}

TEST(ToEuler, ReproducesTheMatrixForAnyAngles) {
  // Angles outside the principal range give another triple for the same matrix.
  std::mt19937 rng(8);
  for (const auto& order : kOrders) {
    for (int trial = 0; trial < 2000; ++trial) {
      const std::array<double, 3> a{kin_test::uniform(rng, -720, 720), kin_test::uniform(rng, -720, 720),
                                    kin_test::uniform(rng, -720, 720)};
      const Mat3 r = euler(order, a);
      const std::array<double, 3> b = to_euler(r, order);
      EXPECT_GE(b[1], -90.0);
      EXPECT_LE(b[1], 90.0);
      EXPECT_LT(max_abs_diff(euler(order, b), r), 1e-13) << order_name(order);
    }
  }
}

TEST(ToEuler, NearAndAtGimbalLock) {
  // Close to +/-90 degrees for the middle angle, asin-based extraction loses half the digits;
  // the result must still reproduce the matrix to rounding error.
  const std::array<double, 12> middles{89.9,   89.99,   89.999,  89.9999, 89.99999, 89.999999,
                                       -89.99, -89.999, -89.9999, 90.0,   -90.0,    89.9999999};
  for (const auto& order : kOrders) {
    for (const double t1 : middles) {
      for (const double t0 : {30.0, -170.0}) {
        const std::array<double, 3> a{t0, t1, -50.0};
        const Mat3 r = euler(order, a);
        const std::array<double, 3> b = to_euler(r, order);
        EXPECT_LT(max_abs_diff(euler(order, b), r), 1e-13) << order_name(order) << " t1=" << t1;
        if (std::abs(t1) == 90.0) {
          EXPECT_NEAR(b[2], 0.0, 1e-9) << "at gimbal lock the third angle is 0";
        }
      }
    }
  }
}

Vec3 rotate_by(const Quat& q, Vec3 v) {
  // v' = q v q*, written out with the vector part u: v + 2w(u x v) + 2 u x (u x v).
  const Vec3 u{q.x, q.y, q.z};
  const Vec3 t = cross(u, v) * 2.0;
  return v + t * q.w + cross(u, t);
}

TEST(ToQuat, MatchesTheMatrixOnAllBranches) {
  std::mt19937 rng(9);
  std::vector<Mat3> rs;
  for (int i = 0; i < 1000; ++i) {
    rs.push_back(euler({Axis::z, Axis::y, Axis::x}, {kin_test::uniform(rng, -180, 180),
                                                     kin_test::uniform(rng, -90, 90),
                                                     kin_test::uniform(rng, -180, 180)}));
  }
  // Half turns have trace -1 and exercise each non-trace branch of Shepperd's method.
  rs.push_back(rotation(Axis::x, 180));
  rs.push_back(rotation(Axis::y, 180));
  rs.push_back(rotation(Axis::z, 180));
  rs.push_back(rotation(Axis::x, 179.999) * rotation(Axis::y, 0.001));
  rs.push_back(Mat3::identity());
  for (const Mat3& r : rs) {
    const Quat q = to_quat(r);
    EXPECT_NEAR(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z, 1.0, 1e-12);
    for (const Vec3 v : {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}, Vec3{0.3, -2, 5}}) {
      EXPECT_LT(norm(rotate_by(q, v) - r * v), 1e-12 * (1 + norm(v)));
    }
  }
  const Quat q = to_quat(rotation(Axis::z, 90));
  EXPECT_NEAR(q.w, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(q.z, std::sqrt(0.5), 1e-15);
}

// ---- motion/skeleton.hpp --------------------------------------------------------------------

RawSkeleton arm() {
  RawSkeleton raw;
  raw.name = "arm";
  raw.format = SourceFormat::bvh;
  raw.joints.push_back(joint("root", -1, {0, 0, 0}, {DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz,
                                                    DofKind::ry, DofKind::rx},
                             RotationConvention::matrix_order));
  raw.joints.push_back(joint("upper", 0, {0, 2, 0}, {DofKind::rz, DofKind::rx}, RotationConvention::matrix_order));
  raw.joints.push_back(joint("lower", 1, {3, 0, 0}, {DofKind::ry}, RotationConvention::matrix_order));
  raw.joints.push_back(end_site("lower_end", 2, {0, 0, 4}));
  return raw;
}

TEST(BuildSkeleton, DofBookkeeping) {
  const Skeleton s = build_skeleton(arm());
  EXPECT_EQ(s.name(), "arm");
  EXPECT_EQ(s.format(), SourceFormat::bvh);
  EXPECT_EQ(s.joint_count(), 4u);
  EXPECT_EQ(s.bone_count(), 3u);
  EXPECT_EQ(s.dof_count(), 9u);
  EXPECT_EQ(s.joint(1).first_dof, 6u);
  EXPECT_EQ(s.joint(2).first_dof, 8u);
  EXPECT_EQ(s.dof_joint(7), 1u);
  EXPECT_EQ(s.dof_kind(7), DofKind::rx);
  EXPECT_EQ(s.dof_label(8), "lower.ry");
  EXPECT_EQ(s.find_dof("upper", DofKind::rx), std::optional<std::size_t>(7));
  EXPECT_EQ(s.find_dof("upper", DofKind::ry), std::nullopt);
  EXPECT_EQ(s.find_joint("lower_end"), std::nullopt) << "end sites are not found by name";
  EXPECT_EQ(s.find_joint("nope"), std::nullopt);
  // BVH bones take their vector from the first child.
  EXPECT_DOUBLE_EQ(s.joint(1).length, 3.0);
  EXPECT_EQ(s.joint(1).direction, (Vec3{1, 0, 0}));
  EXPECT_DOUBLE_EQ(s.joint(2).length, 4.0);
  EXPECT_EQ(s.joint(2).direction, (Vec3{0, 0, 1}));
}

TEST(BuildSkeleton, RotationOrderFollowsTheConvention) {
  RawSkeleton raw;
  raw.name = "r";
  raw.joints.push_back(joint("a", -1, {}, {DofKind::tx, DofKind::rx, DofKind::ty, DofKind::ry, DofKind::rz},
                             RotationConvention::first_applied_first));
  raw.joints.push_back(joint("b", 0, {}, {DofKind::rz, DofKind::rx, DofKind::ry}, RotationConvention::matrix_order));
  const Skeleton s = build_skeleton(raw);
  // ASF "rx ry rz": rx is applied first, so M = Rz Ry Rx: positions 4, 3, 1 in matrix order.
  EXPECT_EQ(s.joint(0).rotation_count, 3);
  EXPECT_EQ(s.joint(0).rotation_order, (std::array<std::uint8_t, 3>{4, 3, 1}));
  // BVH "Zrotation Xrotation Yrotation": M = Rz Rx Ry, positions in listed order.
  EXPECT_EQ(s.joint(1).rotation_order, (std::array<std::uint8_t, 3>{0, 1, 2}));
}

TEST(BuildSkeleton, AxisRotationIsFirstAppliedFirst) {
  RawSkeleton raw;
  raw.name = "ax";
  RawJoint r = joint("root", -1, {});
  r.axis_degrees = {10, 20, 30};
  r.axis_order = {Axis::z, Axis::x, Axis::y};  // "ZXY": Z first, so C = Ry Rx Rz
  raw.joints.push_back(r);
  const Skeleton s = build_skeleton(raw);
  const Mat3 expected = rotation(Axis::y, 20) * rotation(Axis::x, 10) * rotation(Axis::z, 30);
  EXPECT_LT(max_abs_diff(s.joint(0).axis, expected), 1e-15);
}

void expect_build_error(const RawSkeleton& raw, const std::string& message) {
  try {
    (void)build_skeleton(raw);
    ADD_FAILURE() << "expected skeleton_error: " << message;
  } catch (const skeleton_error& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

TEST(BuildSkeleton, RejectsInvalidInputWithNamedMessages) {
  RawSkeleton empty;
  empty.name = "e";
  expect_build_error(empty, "skeleton 'e': has no joints");

  RawSkeleton r = arm();
  r.joints[0].parent = 0;
  expect_build_error(r, "skeleton 'arm': joint 'root' (the first joint) must be the root");

  r = arm();
  r.joints[2].parent = -1;
  expect_build_error(r, "skeleton 'arm': joint 'lower' is a second root");

  r = arm();
  r.joints[1].parent = 2;
  expect_build_error(r, "skeleton 'arm': joint 'upper' comes before its parent");

  r = arm();
  r.joints[2].name = "upper";
  expect_build_error(r, "skeleton 'arm': joint 'upper' is defined twice");

  r = arm();
  r.joints[2].name.clear();
  expect_build_error(r, "skeleton 'arm': joint 2 has no name");

  r = arm();
  r.joints[1].dofs = {DofKind::rx, DofKind::rx};
  expect_build_error(r, "skeleton 'arm': joint 'upper' lists DOF rx twice");

  r = arm();
  r.joints[1].dofs.assign(7, DofKind::rx);
  expect_build_error(r, "skeleton 'arm': joint 'upper' has 7 DOFs (at most 6)");

  r = arm();
  r.joints[3].dofs = {DofKind::rx};
  expect_build_error(r, "skeleton 'arm': joint 'lower_end' is an end site with DOFs");

  r = arm();
  r.joints.push_back(joint("tip", 3, {}));
  expect_build_error(r, "skeleton 'arm': joint 'tip' has an end site as parent");

  r = arm();
  r.joints[1].limits = {DofLimits{-1, 1}};
  expect_build_error(r, "skeleton 'arm': joint 'upper' has 1 limits for 2 DOFs");

  r = arm();
  r.joints[2].offset.y = std::numeric_limits<double>::quiet_NaN();
  expect_build_error(r, "skeleton 'arm': joint 'lower' has a value that is not finite");

  r = arm();
  r.joints[1].limits = {DofLimits{-1, 1}, DofLimits{std::numeric_limits<double>::quiet_NaN(), 1}};
  expect_build_error(r, "skeleton 'arm': joint 'upper' has a limit that is NaN");
}

TEST(BuildSkeleton, KeepsLimitsAndAsfBones) {
  RawSkeleton raw;
  raw.name = "asf";
  raw.format = SourceFormat::asf;
  raw.joints.push_back(joint("root", -1, {}));
  RawJoint b = joint("b", 0, {}, {DofKind::rx, DofKind::rz});
  b.limits = {DofLimits{-10, 20}, DofLimits{-30, 40}};
  b.direction = {0, 1, 0};
  b.length = 0.0;  // an ASF zero-length bone stays zero length (not filled from children)
  raw.joints.push_back(b);
  raw.joints.push_back(joint("c", 1, {0, 0, 0}));
  raw.joints.push_back(end_site("c_end", 2, {}));
  const Skeleton s = build_skeleton(raw);
  EXPECT_EQ(s.joint(1).limits[1], (DofLimits{-30, 40}));
  EXPECT_EQ(s.joint(1).length, 0.0);
  EXPECT_EQ(s.joint(1).direction, (Vec3{0, 1, 0}));
}

// 100,000 joints (50,000 bones and their end sites): the duplicate-name check and the BVH
// bone vectors are linear (they were quadratic: 38 s for 100,000 ASF bones). No timing
// assertion; the test checks that the linear versions still find what the quadratic ones
// found, at the far end of a long list.
TEST(BuildSkeleton, ManyJointsDuplicatesAndFirstChildren) {
  constexpr int kJoints = 50000;
  RawSkeleton raw;
  raw.name = "many";
  raw.format = SourceFormat::bvh;
  raw.joints.reserve(2 * kJoints);
  raw.joints.push_back(joint("root", -1, {}, {DofKind::rx}, RotationConvention::matrix_order));
  for (int i = 1; i < kJoints; ++i) {
    // A star under the root, each joint with an end site whose name repeats a joint's name
    // (end sites are exempt from the name check).
    raw.joints.push_back(joint(kin_test::numbered("j", i), 0, {0, static_cast<double>(i), 0}));
    raw.joints.push_back(end_site(kin_test::numbered("j", i + 1), static_cast<std::int32_t>(raw.joints.size() - 1),
                                  {0, 0, 2}));
  }
  const Skeleton s = build_skeleton(raw);
  EXPECT_EQ(s.joint_count(), raw.joints.size());
  // The root's bone runs to its first child (joint 1, offset 0 1 0), not to a later one.
  EXPECT_EQ(s.joint(0).length, 1.0);
  EXPECT_EQ(s.joint(0).direction, (Vec3{0, 1, 0}));
  // Each star joint's bone runs to its end site.
  EXPECT_EQ(s.joint(raw.joints.size() - 2).length, 2.0);
  EXPECT_EQ(s.joint(raw.joints.size() - 2).direction, (Vec3{0, 0, 1}));

  // The last joint repeats the name of the first bone after the root.
  raw.joints.push_back(joint("j1", 0, {}));
  expect_build_error(raw, "skeleton 'many': joint 'j1' is defined twice");
  raw.joints.pop_back();
  // A bone called like an end site ("j2" is the first end site's name and joint 3's) is one
  // name among the joints: joint 3 is fine, since the end site does not count.
  EXPECT_EQ(s.joint(3).name, "j2");
  EXPECT_FALSE(s.joint(3).end_site);
}

// A bone's vector comes from its first child by index, also when its children are not next to
// each other in the list.
TEST(BuildSkeleton, BoneVectorFromTheFirstChildByIndex) {
  RawSkeleton raw;
  raw.name = "fork";
  raw.format = SourceFormat::unknown;
  raw.joints.push_back(joint("root", -1, {}));
  raw.joints.push_back(joint("a", 0, {0, 0, 0}));
  raw.joints.push_back(joint("b", 0, {0, 0, 0}));
  raw.joints.push_back(joint("b1", 2, {0, 0, 5}));  // b's first child
  raw.joints.push_back(joint("a1", 1, {3, 0, 0}));  // a's first child, after b's
  raw.joints.push_back(joint("b2", 2, {7, 0, 0}));
  const Skeleton s = build_skeleton(raw);
  EXPECT_EQ(s.joint(1).length, 3.0);
  EXPECT_EQ(s.joint(1).direction, (Vec3{1, 0, 0}));
  EXPECT_EQ(s.joint(2).length, 5.0);
  EXPECT_EQ(s.joint(2).direction, (Vec3{0, 0, 1}));
  EXPECT_EQ(s.joint(3).length, 0.0);  // a leaf keeps length 0
  EXPECT_EQ(s.joint(0).length, 0.0);  // the root's first child has a zero offset
  EXPECT_EQ(s.joint(0).direction, (Vec3{}));
}

}  // namespace
