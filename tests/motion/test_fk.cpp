// Tests for motion/fk.hpp: hand-computed poses, rotation conventions, the ASF axis, the
// three overloads agreeing, bone lengths preserved, and (with DEEPSIG_DATA) real clips.
#include "deepsig/motion/fk.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <vector>

#include "motion/kin_fixtures.hpp"

#include "deepsig/io/amc.hpp"
#include "deepsig/io/asf.hpp"
#include "deepsig/io/bvh.hpp"

namespace {

using namespace deepsig;
using kin_test::end_site;
using kin_test::joint;
using kin_test::max_abs_diff;

void expect_vec_near(Vec3 a, Vec3 b, double tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

// root (tx ty tz rz) -> elbow at (2,0,0) (rz) -> hand end site at (0,1,0).
Skeleton planar_arm(RotationConvention conv) {
  RawSkeleton raw;
  raw.name = "arm";
  raw.joints.push_back(joint("root", -1, {}, {DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz}, conv));
  raw.joints.push_back(joint("elbow", 0, {2, 0, 0}, {DofKind::rz}, conv));
  raw.joints.push_back(end_site("hand", 1, {0, 1, 0}));
  return build_skeleton(raw);
}

TEST(ForwardKinematics, HandComputedArm) {
  const Skeleton s = planar_arm(RotationConvention::matrix_order);
  const std::array<double, 5> frame{1, 2, 3, 90, 90};
  const std::vector<JointTransform> t = forward_kinematics(s, frame);
  ASSERT_EQ(t.size(), 3u);
  // Root at its translation, turned 90 degrees about z.
  expect_vec_near(t[0].position, {1, 2, 3}, 1e-12);
  // Elbow: (1,2,3) + Rz(90) * (2,0,0) = (1,4,3); its rotation is Rz(180).
  expect_vec_near(t[1].position, {1, 4, 3}, 1e-12);
  EXPECT_LT(max_abs_diff(t[1].rotation, rotation(Axis::z, 180)), 1e-12);
  // Hand: (1,4,3) + Rz(180) * (0,1,0) = (1,3,3).
  expect_vec_near(t[2].position, {1, 3, 3}, 1e-12);
  // Rest pose: plain offsets.
  const std::array<double, 5> rest{0, 0, 0, 0, 0};
  const auto r = forward_kinematics(s, rest);
  expect_vec_near(r[2].position, {2, 1, 0}, 1e-15);
}

TEST(ForwardKinematics, AsfAxisRotatesTheDofAxes) {
  // A bone whose axis is "0 0 90 XYZ" (C = Rz(90)): its local x axis is world y, so
  // `dof rx` 90 is a rotation about world y: the child at (0,0,1) swings to (1,0,0).
  RawSkeleton raw;
  raw.name = "axis";
  raw.format = SourceFormat::asf;
  raw.joints.push_back(joint("root", -1, {}));
  RawJoint b = joint("bone", 0, {}, {DofKind::rx});
  b.axis_degrees = {0, 0, 90};
  b.direction = {0, 0, 1};
  b.length = 1;
  raw.joints.push_back(b);
  raw.joints.push_back(end_site("bone_end", 1, {0, 0, 1}));
  const Skeleton s = build_skeleton(raw);
  const std::array<double, 1> frame{90};
  const auto t = forward_kinematics(s, frame);
  expect_vec_near(t[2].position, {1, 0, 0}, 1e-12);
  EXPECT_LT(max_abs_diff(t[1].rotation, rotation(Axis::y, 90)), 1e-12);
  // Same bone without the axis: a rotation about world x takes (0,0,1) to (0,-1,0).
  raw.joints[1].axis_degrees = {};
  const auto u = forward_kinematics(build_skeleton(raw), frame);
  expect_vec_near(u[2].position, {0, -1, 0}, 1e-12);
}

TEST(ForwardKinematics, ConventionsGiveTheDocumentedProducts) {
  for (const auto conv : {RotationConvention::first_applied_first, RotationConvention::matrix_order}) {
    RawSkeleton raw;
    raw.name = "c";
    raw.joints.push_back(joint("root", -1, {}, {DofKind::rx, DofKind::ry, DofKind::rz}, conv));
    raw.joints.push_back(end_site("tip", 0, {0.3, -1.2, 2.5}));
    const Skeleton s = build_skeleton(raw);
    const std::array<double, 3> frame{25, -40, 70};
    const auto t = forward_kinematics(s, frame);
    // ASF "rx ry rz": rx first, M = Rz Ry Rx. BVH "Xrotation Yrotation Zrotation": M = Rx Ry Rz.
    const Mat3 m = conv == RotationConvention::first_applied_first
                       ? euler({Axis::z, Axis::y, Axis::x}, {70, -40, 25})
                       : euler({Axis::x, Axis::y, Axis::z}, {25, -40, 70});
    EXPECT_LT(max_abs_diff(t[0].rotation, m), 1e-14);
    expect_vec_near(t[1].position, m * Vec3{0.3, -1.2, 2.5}, 1e-14);
  }
}

TEST(ForwardKinematics, TranslationOnAnyJoint) {
  RawSkeleton raw;
  raw.name = "t";
  raw.joints.push_back(joint("root", -1, {1, 1, 1}, {DofKind::rz}));
  raw.joints.push_back(joint("slider", 0, {1, 0, 0}, {DofKind::ty, DofKind::tx}));
  const Skeleton s = build_skeleton(raw);
  const std::array<double, 3> frame{90, 5, 2};
  const auto t = forward_kinematics(s, frame);
  // local = offset + (tx, ty) = (3, 5, 0); world = (1,1,1) + Rz(90) (3,5,0) = (-4, 4, 1).
  expect_vec_near(t[1].position, {-4, 4, 1}, 1e-12);
}

// BVH position channels give the joint's position on their axes in place of the OFFSET (as
// MotionBuilder, Blender and three.js read them), so a rig that repeats every OFFSET in its
// channels keeps its bone lengths; the rest pose puts each joint at its OFFSET.
constexpr const char* kChannelsEverywhere =
    "HIERARCHY\nROOT Hips\n{\n  OFFSET 5 90 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Spine\n  {\n    OFFSET 0 10 0\n    CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "    End Site\n    {\n      OFFSET 0 20 0\n    }\n  }\n}\n"
    "MOTION\nFrames: 1\nFrame Time: 0.0333333\n1 92 3 90 0 0  0 10 0 0 0 0\n";

TEST(ForwardKinematics, BvhPositionChannelsReplaceTheOffset) {
  const Clip c = parse_bvh(kChannelsEverywhere, "channels.bvh");
  const auto t = forward_kinematics(c.skeleton, c.motion.frame(0));
  expect_vec_near(t[0].position, {1, 92, 3}, 1e-12);   // the channels, not OFFSET + channels
  expect_vec_near(t[1].position, {-9, 92, 3}, 1e-12);  // + Rz(90) (0, 10, 0), not (0, 20, 0)
  expect_vec_near(t[2].position, {-29, 92, 3}, 1e-12);
  EXPECT_LT(kin_test::worst_bone_length_error(c.skeleton, c.motion), 1e-12);
  // The rest pose: each joint at its OFFSET, whatever the channels say.
  const std::vector<double> rest = rest_frame(c.skeleton);
  const std::vector<double> want{5, 90, 0, 0, 0, 0, 0, 10, 0, 0, 0, 0};
  EXPECT_EQ(rest, want);
  const auto r = forward_kinematics(c.skeleton, rest);
  expect_vec_near(r[2].position, {5, 120, 0}, 1e-12);
  // An ASF-style joint (translations added to the offset) is written as offset + value, so
  // the file read back places it the same.
  RawSkeleton raw;
  raw.name = "asf_style";
  raw.format = SourceFormat::bvh;
  raw.joints.push_back(joint("root", -1, {5, 0, 0},
                             {DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz, DofKind::ry, DofKind::rx},
                             RotationConvention::matrix_order));
  raw.joints.push_back(end_site("tip", 0, {0, 1, 0}));
  const Skeleton added = build_skeleton(raw);
  Motion m(1, 6, 0.01);
  m(0, 0) = 1;
  m(0, 1) = 2;
  const Clip back = parse_bvh(write_bvh(added, m), "added.bvh");
  EXPECT_EQ(back.motion(0, 0), 6.0);
  expect_vec_near(forward_kinematics(back.skeleton, back.motion.frame(0))[1].position,
                  forward_kinematics(added, m.frame(0))[1].position, 1e-12);
}

TEST(ForwardKinematics, OverloadsAgreeAndPreserveBoneLengths) {
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const Skeleton s = build_skeleton(seed % 2 ? kin_test::random_asf(seed) : kin_test::random_bvh(seed));
    const Motion m = kin_test::random_motion(s, 30, seed + 100);
    const std::vector<Vec3> p = world_positions(s, m);
    ASSERT_EQ(p.size(), m.frames() * s.joint_count());
    std::vector<JointTransform> out(s.joint_count());
    for (std::size_t f = 0; f < m.frames(); ++f) {
      forward_kinematics(s, m.frame(f), std::span<JointTransform>(out));
      const auto v = forward_kinematics(s, m.frame(f));
      for (std::size_t j = 0; j < s.joint_count(); ++j) {
        EXPECT_EQ(out[j].position, v[j].position);
        EXPECT_EQ(out[j].position, p[f * s.joint_count() + j]);
        // World rotations stay orthonormal.
        EXPECT_LT(max_abs_diff(out[j].rotation * out[j].rotation.transposed(), Mat3::identity()), 1e-12);
        const Joint& jt = s.joint(j);
        if (jt.parent < 0) continue;
        const bool translates = [&] {
          for (DofKind k : jt.dof_kinds())
            if (!is_rotation(k)) return true;
          return false;
        }();
        if (translates) continue;
        const double d = norm(out[j].position - out[static_cast<std::size_t>(jt.parent)].position);
        EXPECT_NEAR(d, norm(jt.offset), 1e-12 * (1 + norm(jt.offset)));
      }
    }
  }
}

TEST(ForwardKinematics, QuaternionOfTheWorldRotation) {
  const Skeleton s = planar_arm(RotationConvention::first_applied_first);
  const std::array<double, 5> frame{0, 0, 0, 30, 60};
  const auto t = forward_kinematics(s, frame);
  const Quat q = to_quat(t[1].rotation);  // Rz(90): (cos 45, 0, 0, sin 45)
  EXPECT_NEAR(q.w, std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(q.z, std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(q.x, 0.0, 1e-12);
  EXPECT_NEAR(q.y, 0.0, 1e-12);
}

TEST(ForwardKinematicsDeathTest, ChecksShapes) {
#if !(defined(DEEPSIG_ENABLE_ASSERTS) && DEEPSIG_ENABLE_ASSERTS)
  GTEST_SKIP() << "built with DEEPSIG_ASSERT off (DEEPSIG_TEST_ASSERTS=OFF)";
#endif
  const Skeleton s = planar_arm(RotationConvention::matrix_order);
  const std::array<double, 4> short_frame{};
  std::vector<JointTransform> out(s.joint_count());
  EXPECT_DEATH(forward_kinematics(s, short_frame, std::span<JointTransform>(out)), "deepsig assertion failed");
  const std::array<double, 5> frame{};
  std::vector<JointTransform> small(2);
  EXPECT_DEATH(forward_kinematics(s, frame, std::span<JointTransform>(small)), "deepsig assertion failed");
}

TEST(ForwardKinematicsCorpus, BoneLengthsHoldForEveryFrame) {
  const auto data = kin_test::data_dir();
  if (!data) GTEST_SKIP() << "DEEPSIG_DATA not set; skipping the corpus FK test";
  struct Case {
    const char* asf;
    const char* amc;
  };
  const std::array<Case, 5> cases{{{"cmu/asf/02.asf", "cmu/amc/02_01.amc"},
                                   {"cmu/asf/09.asf", "cmu/amc/09_06.amc"},
                                   {"cmu/asf/60.asf", "cmu/amc/60_01.amc"},
                                   {"cmu/asf/135.asf", "cmu/amc/135_06.amc"},
                                   {"hdm05/asf/HDM_bd.asf", "hdm05/amc/HDM_bd_kickLFront1Reps_001_120.amc"}}};
  for (const Case& c : cases) {
    const Skeleton s = read_asf(*data / c.asf);
    const Motion m = read_amc(*data / c.amc, s);
    ASSERT_GT(m.frames(), 0u) << c.amc;
    EXPECT_LT(kin_test::worst_bone_length_error(s, m), 1e-6) << c.amc;
  }
}

// The Bandai-Namco rig (DEEPSIG_DATA/bandai, CC BY-NC 4.0, read from there) lists 6 channels on
// every joint and repeats each OFFSET in them: its bones keep their OFFSET lengths.
TEST(ForwardKinematicsCorpus, BandaiBonesKeepTheirOffsetLengths) {
  const auto data = kin_test::data_dir();
  if (!data) GTEST_SKIP() << "DEEPSIG_DATA not set; skipping the Bandai FK test";
  const std::filesystem::path file = *data / "bandai/bvh/dataset-1_walk_normal_001.bvh";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not found";
  const Clip c = read_bvh(file);
  // Every joint below Hips (joint 1, which carries the root motion under the dummy root).
  const std::vector<Vec3> p = world_positions(c.skeleton, c.motion);
  const std::size_t n = c.skeleton.joint_count();
  ASSERT_GT(n, 10u);
  double worst = 0.0;
  for (std::size_t f = 0; f < c.motion.frames(); ++f) {
    for (std::size_t j = 2; j < n; ++j) {
      const Joint& jt = c.skeleton.joint(j);
      const double d = norm(p[f * n + j] - p[f * n + static_cast<std::size_t>(jt.parent)]);
      worst = (std::max)(worst, std::abs(d - norm(jt.offset)));
    }
  }
  EXPECT_LT(worst, 1e-6);  // in cm; adding channels to OFFSET made every bone twice as long
}

}  // namespace
