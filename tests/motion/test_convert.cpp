// Tests for motion/convert.hpp: both directions keep forward kinematics (synthetic skeletons
// with axis rotations, every rotation order and sibling offsets that differ; the CMU/HDM05
// corpus when DEEPSIG_DATA is set), the documented structure of the results, known poses,
// and the text round trips through the writers and readers.
#include "deepsig/motion/convert.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <filesystem>
#include <utility>
#include <cstdint>
#include <string>
#include <vector>

#include "deepsig/motion/fk.hpp"
#include "motion/kin_fixtures.hpp"

#include "deepsig/io/amc.hpp"
#include "deepsig/io/asf.hpp"
#include "deepsig/io/bvh.hpp"

namespace {

using namespace deepsig;
using kin_test::end_site;
using kin_test::joint;
using kin_test::max_abs_diff;
using kin_test::max_position_error;

std::vector<std::int64_t> identity_map(const Skeleton& s) {
  std::vector<std::int64_t> m(s.joint_count());
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = static_cast<std::int64_t>(i);
  return m;
}

/// Where each joint of `from` went in `to` after bvh_to_asf (and any text round trip): the
/// root is joint 0, bones keep their names, an end site of P is "<P>_end" under P or, when P
/// had other children, "<P>_end_offset_end" under the intermediate "<P>_end_offset".
std::vector<std::int64_t> name_map(const Skeleton& from, const Skeleton& to) {
  std::vector<std::int64_t> m(from.joint_count(), -1);
  for (std::size_t i = 0; i < from.joint_count(); ++i) {
    const Joint& j = from.joint(i);
    if (i == 0) {
      m[i] = 0;
    } else if (!j.end_site) {
      const auto k = to.find_joint(j.name);
      if (k) m[i] = static_cast<std::int64_t>(*k);
    } else {
      const std::string p = from.joint(static_cast<std::size_t>(j.parent)).name;
      for (const std::string& want : {p + "_end", p + "_end_offset_end"}) {
        for (std::size_t k = 0; k < to.joint_count() && m[i] < 0; ++k) {
          if (to.joint(k).end_site && to.joint(k).name == want) m[i] = static_cast<std::int64_t>(k);
        }
      }
    }
    EXPECT_GE(m[i], 0) << "joint '" << j.name << "' has no counterpart";
  }
  return m;
}

/// write_asf's precondition, checked exactly: a child starts at its parent's bone end.
void expect_asf_shaped(const Skeleton& s) {
  for (std::size_t i = 1; i < s.joint_count(); ++i) {
    const Joint& j = s.joint(i);
    const Joint& p = s.joint(static_cast<std::size_t>(j.parent));
    const Vec3 expected = j.parent == 0 ? Vec3{} : p.direction * p.length;
    EXPECT_EQ(j.offset, expected) << j.name;
    if (j.end_site) {
      std::size_t siblings = 0;
      for (std::size_t k = 1; k < s.joint_count(); ++k) siblings += s.joint(k).parent == j.parent ? 1 : 0;
      EXPECT_EQ(siblings, 1u) << "end site " << j.name << " must be the only child";
    } else {
      EXPECT_EQ(j.convention, RotationConvention::first_applied_first);
      for (DofKind k : j.dof_kinds()) EXPECT_TRUE(is_rotation(k)) << j.name << " translates";
      if (p.length > 0) {
        EXPECT_NEAR(norm(p.direction), 1.0, 1e-15);
      }
    }
  }
  // Every leaf bone ends in an end site, as the ASF reader creates them.
  for (std::size_t i = 0; i < s.joint_count(); ++i) {
    if (s.joint(i).end_site || i == 0) continue;
    bool has_child = false;
    for (std::size_t k = 1; k < s.joint_count(); ++k)
      has_child = has_child || s.joint(k).parent == static_cast<std::int32_t>(i);
    EXPECT_TRUE(has_child) << s.joint(i).name << " is a leaf without an end site";
  }
}

void expect_bvh_shaped(const Skeleton& asf, const Skeleton& bvh) {
  ASSERT_EQ(bvh.joint_count(), asf.joint_count());
  EXPECT_EQ(bvh.format(), SourceFormat::bvh);
  EXPECT_EQ(bvh.name(), asf.name());
  EXPECT_EQ(bvh.length_unit(), asf.length_unit());
  for (std::size_t i = 0; i < asf.joint_count(); ++i) {
    const Joint& a = asf.joint(i);
    const Joint& b = bvh.joint(i);
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(b.parent, a.parent);
    EXPECT_EQ(b.offset, a.offset);
    EXPECT_EQ(b.end_site, a.end_site);
    EXPECT_EQ(b.axis_degrees, Vec3{});
    if (b.end_site) {
      EXPECT_EQ(b.dof_count, 0);
      continue;
    }
    EXPECT_EQ(b.convention, RotationConvention::matrix_order);
    const std::vector<DofKind> kinds(b.dof_kinds().begin(), b.dof_kinds().end());
    if (i == 0) {
      EXPECT_EQ(kinds, (std::vector<DofKind>{DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz, DofKind::ry,
                                             DofKind::rx}));
    } else {
      EXPECT_EQ(kinds, (std::vector<DofKind>{DofKind::rz, DofKind::ry, DofKind::rx}));
    }
  }
}

// ---- synthetic ----------------------------------------------------------------------------

TEST(AsfToBvh, KeepsForwardKinematicsOnRandomSkeletons) {
  for (std::uint32_t seed = 1; seed <= 40; ++seed) {
    const Skeleton asf = build_skeleton(kin_test::random_asf(seed, 18));
    const Motion m = kin_test::random_motion(asf, 25, seed * 7);
    const Clip bvh = asf_to_bvh(asf, m);
    expect_bvh_shaped(asf, bvh.skeleton);
    EXPECT_EQ(bvh.motion.frame_time(), m.frame_time());
    EXPECT_LT(max_position_error(asf, m, bvh.skeleton, bvh.motion, identity_map(asf)), 1e-9) << seed;
    // Rotations too, not only positions.
    for (std::size_t f = 0; f < m.frames(); ++f) {
      const auto a = forward_kinematics(asf, m.frame(f));
      const auto b = forward_kinematics(bvh.skeleton, bvh.motion.frame(f));
      for (std::size_t j = 0; j < a.size(); ++j) EXPECT_LT(max_abs_diff(a[j].rotation, b[j].rotation), 1e-12);
    }
  }
}

TEST(AsfToBvh, KnownPoseWithAxis) {
  // Axis "0 0 90 XYZ" and rx = 90: C * Rx(90) * C^T = Ry(90), i.e. BVH Z=0 Y=90 X=0.
  RawSkeleton raw;
  raw.name = "VICON";
  raw.format = SourceFormat::asf;
  raw.joints.push_back(joint("root", -1, {}, {DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rx, DofKind::ry,
                                             DofKind::rz}));
  RawJoint b = joint("bone", 0, {}, {DofKind::rx});
  b.axis_degrees = {0, 0, 90};
  b.direction = {0, 0, 1};
  b.length = 2;
  raw.joints.push_back(b);
  raw.joints.push_back(joint("still", 1, {0, 0, 2}));  // no DOFs: BVH channels are zero
  raw.joints.push_back(end_site("still_end", 2, {1, 0, 0}));
  const Skeleton asf = build_skeleton(raw);
  Motion m(1, asf.dof_count(), 0.01);
  const std::array<double, 7> values{1, 2, 3, 0, 0, 0, 90};
  std::copy(values.begin(), values.end(), m.frame(0).begin());
  const Clip c = asf_to_bvh(asf, m);
  ASSERT_EQ(c.skeleton.dof_count(), 12u);
  const std::array<double, 12> expected{1, 2, 3, 0, 0, 0, 0, 90, 0, 0, 0, 0};
  for (std::size_t d = 0; d < expected.size(); ++d) EXPECT_NEAR(c.motion(0, d), expected[d], 1e-12) << d;
  const auto t = forward_kinematics(c.skeleton, c.motion.frame(0));
  // bone at (1,2,3); still at + Ry(90) (0,0,2) = (3,2,3); tip + Ry(90) (1,0,0) = (3,2,2).
  EXPECT_LT(norm(t[3].position - Vec3{3, 2, 2}), 1e-12);
}

TEST(AsfToBvh, RejectsAMotionOfAnotherSkeleton) {
  const Skeleton asf = build_skeleton(kin_test::random_asf(3));
  const Motion m(2, asf.dof_count() + 1, 0.01);
  EXPECT_THROW((void)asf_to_bvh(asf, m), skeleton_error);
}

TEST(BvhToAsf, KeepsForwardKinematicsOnRandomSkeletons) {
  for (std::uint32_t seed = 1; seed <= 40; ++seed) {
    const Skeleton bvh = build_skeleton(kin_test::random_bvh(seed, 18));
    const Motion m = kin_test::random_motion(bvh, 25, seed * 11);
    const Clip asf = bvh_to_asf(bvh, m);
    EXPECT_EQ(asf.skeleton.format(), SourceFormat::asf);
    EXPECT_EQ(asf.skeleton.dof_count(), bvh.dof_count());
    expect_asf_shaped(asf.skeleton);
    const auto map = name_map(bvh, asf.skeleton);
    EXPECT_LT(max_position_error(bvh, m, asf.skeleton, asf.motion, map), 1e-9) << seed;
    // And back: BVH -> ASF -> BVH lands on the same positions.
    const Clip back = asf_to_bvh(asf.skeleton, asf.motion);
    EXPECT_LT(max_position_error(bvh, m, back.skeleton, back.motion, name_map(bvh, back.skeleton)), 1e-9);
  }
}

TEST(BvhToAsf, NonIdentityAxisAndAsfInputAreKept) {
  // bvh_to_asf accepts any skeleton: an ASF skeleton converts to itself (up to the names of
  // nothing, since its children already start at bone ends) and keeps FK.
  for (std::uint32_t seed = 50; seed <= 60; ++seed) {
    const Skeleton asf = build_skeleton(kin_test::random_asf(seed));
    const Motion m = kin_test::random_motion(asf, 10, seed);
    const Clip c = bvh_to_asf(asf, m);
    EXPECT_EQ(c.skeleton.joint_count(), asf.joint_count()) << "no intermediate bones needed";
    EXPECT_LT(max_position_error(asf, m, c.skeleton, c.motion, identity_map(asf)), 1e-9);
  }
}

TEST(BvhToAsf, SiblingOffsetsBecomeIntermediateBones) {
  RawSkeleton raw;
  raw.name = "Hips";
  raw.format = SourceFormat::bvh;
  const auto mo = RotationConvention::matrix_order;
  raw.joints.push_back(joint("Hips", -1, {0, 10, 0},
                             {DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz, DofKind::rx, DofKind::ry}, mo));
  raw.joints.push_back(joint("Spine", 0, {0, 0, 0}, {DofKind::rz, DofKind::ry, DofKind::rx}, mo));
  raw.joints.push_back(joint("Head", 1, {0, 5, 0}, {DofKind::rx}, mo));
  raw.joints.push_back(end_site("Head_end", 2, {0, 1, 0}));
  raw.joints.push_back(joint("Arm", 1, {2, 4, 0}, {DofKind::rz, DofKind::ry, DofKind::rx}, mo));
  raw.joints.push_back(joint("Leg", 0, {1, -1, 0}, {DofKind::rx}, mo));
  const Skeleton bvh = build_skeleton(raw);
  const Motion m = kin_test::random_motion(bvh, 5, 1);
  const Clip c = bvh_to_asf(bvh, m);
  const Skeleton& s = c.skeleton;
  std::vector<std::string> names;
  for (const Joint& j : s.joints()) names.push_back(j.name);
  EXPECT_EQ(names, (std::vector<std::string>{"Hips", "Spine", "Head", "Head_end", "Arm_offset", "Arm",
                                             "Arm_end", "Leg_offset", "Leg", "Leg_end"}));
  // Spine starts at the root (offset 0, no intermediate); its bone runs to Head.
  EXPECT_EQ(s.joint(1).length, 5.0);
  EXPECT_EQ(s.joint(1).direction, (Vec3{0, 1, 0}));
  // Arm_offset: from Spine's bone end (0,5,0) to Arm's start (2,4,0), no DOFs.
  EXPECT_EQ(s.joint(4).parent, 1);
  EXPECT_EQ(s.joint(4).dof_count, 0);
  EXPECT_NEAR(s.joint(4).length, std::sqrt(5.0), 1e-15);
  EXPECT_EQ(s.joint(5).parent, 4);
  // Root child with an offset gets an intermediate from the root position.
  EXPECT_EQ(s.joint(7).parent, 0);
  EXPECT_EQ(s.joint(7).offset, Vec3{});
  // DOFs: translations first, rotations reversed (BVH Z X Y -> ASF ry rx rz).
  const std::vector<DofKind> root(s.joint(0).dof_kinds().begin(), s.joint(0).dof_kinds().end());
  EXPECT_EQ(root, (std::vector<DofKind>{DofKind::tx, DofKind::ty, DofKind::tz, DofKind::ry, DofKind::rx,
                                        DofKind::rz}));
  EXPECT_EQ(s.joint(0).offset, (Vec3{0, 10, 0}));
  expect_asf_shaped(s);
  EXPECT_LT(max_position_error(bvh, m, s, c.motion, name_map(bvh, s)), 1e-12);
  // Values move with their DOFs.
  EXPECT_EQ(c.motion(2, 3), m(2, 5));
  EXPECT_EQ(c.motion(2, 5), m(2, 3));
}

TEST(BvhToAsf, RejectsPositionChannelsBelowTheRoot) {
  RawSkeleton raw;
  raw.name = "Hips";
  raw.format = SourceFormat::bvh;
  const auto mo = RotationConvention::matrix_order;
  raw.joints.push_back(joint("Hips", -1, {}, {DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz, DofKind::ry,
                                              DofKind::rx}, mo));
  raw.joints.push_back(joint("Slider", 0, {1, 0, 0}, {DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz,
                                                     DofKind::ry, DofKind::rx}, mo));
  const Skeleton bvh = build_skeleton(raw);
  // Slider's Yposition slides by 0.5 in frame 2, and Hips rotates (so it is not a dummy root
  // that simplify_bvh_rig would drop).
  Motion m(2, bvh.dof_count(), 0.01);
  m(0, 3) = 10.0;
  m(1, 7) = 0.5;
  // The message names the joint and the channel in the user's terms (no internal function
  // name) and the error says which joint it is, so the deepsig command can point at its
  // CHANNELS line.
  try {
    (void)bvh_to_asf(bvh, m);
    ADD_FAILURE() << "expected conversion_error";
  } catch (const conversion_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "joint 'Slider' of skeleton 'Hips': its channel Yposition varies (by 0.5 from frame 1 to frame 2), "
              "and ASF allows moving positions only on the root");
    EXPECT_EQ(e.skeleton(), conversion_error::Side::source);
    EXPECT_EQ(e.joint(), 1u);
    EXPECT_EQ(e.part(), conversion_error::Part::channels);
  }
  // Constant within the tolerance (relative to |OFFSET| + |position| = 1 here): folded.
  m(1, 7) = 0.5 * kConstantChannelTolerance;
  const Clip asf = bvh_to_asf(bvh, m);
  EXPECT_LT(max_position_error(bvh, m, asf.skeleton, asf.motion, name_map(bvh, asf.skeleton)), 1e-9);
  m(1, 7) = 2.0 * kConstantChannelTolerance;
  EXPECT_THROW((void)bvh_to_asf(bvh, m), conversion_error);
  EXPECT_THROW((void)bvh_to_asf(bvh, Motion(1, 3, 0.01)), skeleton_error);
  try {
    (void)bvh_to_asf(bvh, Motion(1, 3, 0.01));
  } catch (const conversion_error& e) {
    EXPECT_EQ(std::string(e.what()), "the motion has 3 values per frame but skeleton 'Hips' has 12 DOFs");
    EXPECT_EQ(e.joint(), conversion_error::kNoJoint);
  }
}

// Offsets near 1e308 are finite in the BVH but the ASF bone length (their norm) overflows:
// the error names the joint whose offset it is, never "a value that is not finite" of an
// internal "_offset" bone.
TEST(BvhToAsf, OverflowingBoneLengthNamesTheJoint) {
  RawSkeleton raw;
  raw.name = "Hips";
  raw.format = SourceFormat::bvh;
  const auto mo = RotationConvention::matrix_order;
  raw.joints.push_back(joint("Hips", -1, {}, {DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz, DofKind::ry,
                                              DofKind::rx}, mo));
  raw.joints.push_back(joint("Spine", 0, {0, 1, 0}, {DofKind::rz, DofKind::ry, DofKind::rx}, mo));
  raw.joints.push_back(joint("Neck", 1, {1e308, 1e308, 1e308}, {DofKind::rz, DofKind::ry, DofKind::rx}, mo));
  raw.joints.push_back(end_site("Neck_end", 2, {0, 1, 0}));
  const Skeleton bvh = build_skeleton(raw);
  try {
    (void)bvh_to_asf(bvh, Motion(1, bvh.dof_count(), 0.01));
    ADD_FAILURE() << "expected conversion_error";
  } catch (const conversion_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "the bone of joint 'Spine' of skeleton 'Hips', up to joint 'Neck', is too long: its length overflows");
    EXPECT_EQ(e.joint(), 2u);
    EXPECT_EQ(e.part(), conversion_error::Part::offset);
  }
  // A sibling far from the first child's bone end: the intermediate bone overflows.
  raw.joints[2].offset = {1, 0, 0};
  raw.joints.push_back(joint("Arm", 1, {-1e200, 0, 0}, {DofKind::rz, DofKind::ry, DofKind::rx}, mo));
  raw.joints.push_back(end_site("Arm_end", 4, {0, 1, 0}));
  const Skeleton wide = build_skeleton(raw);
  try {
    (void)bvh_to_asf(wide, Motion(1, wide.dof_count(), 0.01));
    ADD_FAILURE() << "expected conversion_error";
  } catch (const conversion_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "joint 'Arm' of skeleton 'Hips' is too far from the end of its parent's bone: the distance overflows");
    EXPECT_EQ(e.joint(), 4u);
  }
}

// ---- the corpus ---------------------------------------------------------------------------



using kin_test::worst_bone_length_error;

/// Every AMC file of the corpus (CMU and HDM05), each with the ASF that find_asf_for_amc
/// picks; subject 13 has no skeleton in the corpus and uses 14.asf, as its README says.
std::vector<std::pair<std::filesystem::path, std::filesystem::path>> corpus_amc_files(
    const std::filesystem::path& data) {
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> out;
  for (const char* dir : {"cmu/amc", "hdm05/amc"}) {
    for (const auto& e : std::filesystem::directory_iterator(data / dir)) {
      if (e.path().extension() != ".amc") continue;
      auto asf = find_asf_for_amc(e.path());
      if (!asf && e.path().filename().string().rfind("13_", 0) == 0) asf = data / "cmu/asf/14.asf";
      out.emplace_back(e.path(), asf.value_or(std::filesystem::path()));
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// The corpus (DEEPSIG_DATA) when set, else the sample data shipped in the repository, which
/// has the same folder layout; the second member says which.
std::pair<std::filesystem::path, bool> corpus_or_sample() {
  if (const auto data = kin_test::data_dir()) return {*data, true};
  std::printf("note: DEEPSIG_DATA not set; converting the sample data in %s only\n", DEEPSIG_SAMPLE_DIR);
  return {std::filesystem::path(DEEPSIG_SAMPLE_DIR), false};
}

TEST(AsfToBvhCorpus, EveryFrameEveryJointAndTextRoundTrip) {
  const auto [root, full] = corpus_or_sample();
  const auto data = std::optional<std::filesystem::path>(root);
  const auto files = corpus_amc_files(*data);
  EXPECT_GE(files.size(), full ? 223u : 19u);  // corpus: 113 CMU + 110 HDM05; sample: 8 + 11
  for (const auto& [amc, asf_path] : files) {
    SCOPED_TRACE(amc.string());
    ASSERT_FALSE(asf_path.empty()) << "no ASF found";
    const Skeleton asf = read_asf(asf_path);
    const Motion m = read_amc(amc, asf);
    ASSERT_GT(m.frames(), 0u);
    const Clip bvh = asf_to_bvh(asf, m);
    expect_bvh_shaped(asf, bvh.skeleton);
    EXPECT_LT(max_position_error(asf, m, bvh.skeleton, bvh.motion, identity_map(asf)), 1e-4);
    EXPECT_LT(worst_bone_length_error(asf, m), 1e-6);
    // Through the BVH text and back.
    const Clip parsed = parse_bvh(write_bvh(bvh.skeleton, bvh.motion), "converted.bvh");
    ASSERT_EQ(parsed.skeleton.joint_count(), asf.joint_count());
    EXPECT_LT(max_position_error(asf, m, parsed.skeleton, parsed.motion, name_map(asf, parsed.skeleton)), 1e-4);
  }
}

TEST(BvhToAsfCorpus, ForwardKinematicsAndTextRoundTrip) {
  const auto [root, full] = corpus_or_sample();
  const auto data = std::optional<std::filesystem::path>(root);
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(*data / "cmu/bvh"))
    if (e.path().extension() == ".bvh") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  EXPECT_GE(files.size(), full ? 4u : 2u);
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    const Clip bvh = read_bvh(file);
    ASSERT_GT(bvh.motion.frames(), 0u);
    const Clip asf = bvh_to_asf(bvh.skeleton, bvh.motion);
    expect_asf_shaped(asf.skeleton);
    EXPECT_LT(max_position_error(bvh.skeleton, bvh.motion, asf.skeleton, asf.motion,
                                 name_map(bvh.skeleton, asf.skeleton)),
              1e-4);
    EXPECT_LT(worst_bone_length_error(bvh.skeleton, bvh.motion), 1e-6);
    // Through ASF and AMC text: the reader renames the root `root` and recreates end sites.
    const Skeleton s2 = parse_asf(write_asf(asf.skeleton), "converted.asf");
    const Motion m2 = parse_amc(write_amc(asf.skeleton, asf.motion), "converted.amc", s2,
                                asf.motion.frame_time());
    EXPECT_EQ(s2.joint_count(), asf.skeleton.joint_count());
    EXPECT_LT(max_position_error(bvh.skeleton, bvh.motion, s2, m2, name_map(bvh.skeleton, s2)), 1e-4);
  }
}


/// |a - b| for angles, modulo 360.
double angle_diff(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 360.0);
  return (std::min)(d, 360.0 - d);
}

TEST(TransferMotion, AmcToBvhAndBackGivesTheAmcValues) {
  const auto [root, full] = corpus_or_sample();
  std::size_t exact = 0;
  std::size_t clips = 0;
  for (const auto& [amc, asf_path] : corpus_amc_files(root)) {
    SCOPED_TRACE(amc.string());
    const Skeleton asf = read_asf(asf_path);
    const Motion m = read_amc(amc, asf);
    const Clip bvh = asf_to_bvh(asf, m);
    const Clip text = parse_bvh(write_bvh(bvh.skeleton, bvh.motion), "converted.bvh");
    TransferReport report;
    const Clip back = bvh_to_asf(text.skeleton, text.motion, asf, &report);
    ASSERT_EQ(back.motion.dofs(), asf.dof_count());
    ASSERT_EQ(back.motion.frames(), m.frames());
    EXPECT_LT(report.max_residual_degrees, 1e-6) << report.worst_joint << " frame " << report.worst_frame;
    EXPECT_TRUE(report.unmatched_joints.empty()) << report.unmatched_joints.front();
    double worst_angle = 0.0;
    double worst_translation = 0.0;
    for (std::size_t f = 0; f < m.frames(); ++f) {
      for (std::size_t d = 0; d < m.dofs(); ++d) {
        if (is_rotation(asf.dof_kind(d))) {
          worst_angle = (std::max)(worst_angle, angle_diff(back.motion(f, d), m(f, d)));
        } else {
          worst_translation = (std::max)(worst_translation, std::abs(back.motion(f, d) - m(f, d)));
        }
      }
    }
    // The angles are the AMC's wherever the file starts from the equivalent triple nearest
    // zero and moves continuously, which these sample clips do; elsewhere (checked via the
    // rotations above) an equivalent triple may come back.
    const std::string name = amc.filename().string();
    if (name == "02_01.amc" || name == "09_06.amc" || name == "16_15.amc" || name == "14_14.amc") {
      EXPECT_LT(worst_angle, 1e-6);
    }
    if (worst_angle < 1e-6) ++exact;
    ++clips;
    EXPECT_LT(worst_translation, 1e-9);
    EXPECT_LT(max_position_error(asf, m, asf, back.motion, identity_map(asf)), 1e-6);
    // No joint's angles jump by more than 90 degrees between frames unless the original's do
    // (near gimbal lock every Euler triple jumps somewhere).
    auto jump = [&](const Motion& mm, const Joint& j, std::size_t f) {
      double worst = 0.0;
      for (std::uint8_t k = 0; k < j.dof_count; ++k)
        if (is_rotation(j.dofs[k])) worst = (std::max)(worst, std::abs(mm(f, j.first_dof + k) - mm(f - 1, j.first_dof + k)));
      return worst;
    };
    for (std::size_t f = 1; f < m.frames(); ++f) {
      for (const Joint& j : asf.joints()) {
        if (j.rotation_count == 0 || jump(m, j, f) > 90.0) continue;
        ASSERT_LT(jump(back.motion, j, f), 90.0) << j.name << " frame " << f;
      }
    }
  }
  std::printf("note: %zu of %zu clips came back with identical angle values\n", exact, clips);
}

TEST(TransferMotion, ReportsWhatTheTargetCannotExpress) {
  RawSkeleton raw;
  raw.name = "arm";
  raw.format = SourceFormat::asf;
  raw.joints.push_back(kin_test::joint("root", -1, {}, {DofKind::rx, DofKind::ry, DofKind::rz}));
  raw.joints.push_back(kin_test::joint("elbow", 0, {1, 0, 0}, {DofKind::rx, DofKind::ry, DofKind::rz}));
  raw.joints.push_back(kin_test::end_site("elbow_end", 1, {1, 0, 0}));
  const Skeleton full = build_skeleton(raw);
  raw.joints[1].dofs = {DofKind::rx};  // a hinge
  const Skeleton hinge = build_skeleton(raw);
  Motion m(1, full.dof_count(), 1.0 / 120);
  m(0, 3) = 40.0;   // elbow rx: expressible
  m(0, 4) = 10.0;   // elbow ry: not
  TransferReport report;
  const Motion h = transfer_motion(full, m, hinge, &report);
  EXPECT_NEAR(report.max_residual_degrees, 10.0, 0.5);
  EXPECT_EQ(report.worst_joint, "elbow");
  EXPECT_NEAR(h(0, 3), 40.0, 1.0);
  raw.joints[1].name = "knee";
  const Skeleton other = build_skeleton(raw);
  try {
    (void)transfer_motion(full, m, other);
    ADD_FAILURE() << "expected conversion_error";
  } catch (const conversion_error& e) {
    EXPECT_STREQ(e.what(), "joint 'knee' of skeleton 'arm' has DOFs but skeleton 'arm' has no joint of that name");
    EXPECT_EQ(e.skeleton(), conversion_error::Side::target);
    EXPECT_EQ(e.joint(), 1u);
  }
  // A root translation that overflows when moved to the target's root offset.
  raw.joints[1].name = "elbow";
  raw.joints[0].dofs = {DofKind::tx, DofKind::rx, DofKind::ry, DofKind::rz};
  const Skeleton sliding = build_skeleton(raw);
  Motion slide(2, sliding.dof_count(), 1.0 / 120);
  slide(1, 0) = 1e308;
  raw.joints[0].offset = {-1e308, 0, 0};
  const Skeleton target = build_skeleton(raw);
  try {
    (void)transfer_motion(sliding, slide, target);
    ADD_FAILURE() << "expected conversion_error";
  } catch (const conversion_error& e) {
    EXPECT_STREQ(e.what(), "frame 2: the position of joint 'root' of skeleton 'arm' overflows in skeleton 'arm'");
    EXPECT_EQ(e.skeleton(), conversion_error::Side::source);
    EXPECT_EQ(e.joint(), 0u);
  }
}

}  // namespace

namespace {

// What deepsig writes, deepsig reads: a converted clip without frames (a 0-frame BVH, an ASF
// alone) cannot become an AMC file, since parse_amc rejects one without frames; write_amc
// refuses it instead of writing a file deepsig would not read.
TEST(BvhToAsf, AClipWithoutFramesIsNotWrittenAsAmc) {
  const Clip bvh = parse_bvh(
      "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation "
      "Xrotation\n  JOINT Spine\n  {\n    OFFSET 0 1 0\n    CHANNELS 3 Zrotation Yrotation Xrotation\n    End Site\n"
      "    {\n      OFFSET 0 1 0\n    }\n  }\n}\nMOTION\nFrames: 0\nFrame Time: 0.01\n",
      "empty.bvh");
  ASSERT_EQ(bvh.motion.frames(), 0u);
  const Clip asf = bvh_to_asf(bvh.skeleton, bvh.motion);
  try {
    (void)write_amc(asf.skeleton, asf.motion);
    ADD_FAILURE() << "expected deepsig::error";
  } catch (const error& e) {
    EXPECT_STREQ(e.what(), "the motion has no frames, and an AMC file needs at least one (parse_amc rejects one without)");
  }
  const auto path = std::filesystem::path(DEEPSIG_TEST_TMP_DIR) / "convert-empty.amc";
  std::filesystem::remove(path);
  EXPECT_THROW(save_amc(path, asf.skeleton, asf.motion), error);
  EXPECT_FALSE(std::filesystem::exists(path));
  // With one frame it round-trips.
  const Motion one(1, asf.skeleton.dof_count(), 0.01);
  EXPECT_EQ(parse_amc(write_amc(asf.skeleton, one), "one.amc", asf.skeleton).frames(), 1u);
}

}  // namespace

// ---- foreign BVH rigs: a dummy root and constant position channels -------------------------

namespace {

// A rig in the style of the Bandai-Namco files: a motionless root above Hips, 6 channels in
// Z-X-Y order on every joint, and below Hips position channels that repeat each OFFSET in
// every frame. Hips has two children at different offsets (so bvh_to_asf adds an intermediate
// bone) and carries the root motion.
constexpr const char* kForeignRig =
    "HIERARCHY\n"
    "ROOT joint_Root\n{\n  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Hips\n  {\n    OFFSET 1 90 -40\n"
    "    CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "    JOINT Spine\n    {\n      OFFSET 15 0 0\n"
    "      CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "      End Site\n      {\n        OFFSET 10 0 0\n      }\n    }\n"
    "    JOINT UpperLeg_L\n    {\n      OFFSET -2 0 9\n"
    "      CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "      JOINT LowerLeg_L\n      {\n        OFFSET 40 0.5 0\n"
    "        CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "        End Site\n        {\n          OFFSET 38 0 0\n        }\n      }\n    }\n  }\n}\n"
    "MOTION\nFrames: 3\nFrame Time: 0.0333333\n"
    "0 0 0 0 0 -0  0.5 93 -9 89 -5 4.5  15 5e-06 -5e-07 90 85 -90  -2 0 9 10 20 30  40 0.5 1e-07 -30 5 0\n"
    "0 0 0 0 0 0  0.7 93.5 -8 88 -4 5.5  15 5e-06 -5e-07 91 84 -89  -2 0 9 12 18 33  40 0.5 1e-07 -35 6 1\n"
    "0 0 0 0 0 0  0.9 94 -7 87 -3 6.5  15 5e-06 -5e-07 92 83 -88  -2 0 9 14 16 36  40 0.5 1e-07 -40 7 2\n";

/// Joint `i` of `from` to its counterpart in `to` by name (end sites as in name_map), the
/// root of `from` to the root of `to` only when `root_matches` (a dropped dummy root has none).
std::vector<std::int64_t> rig_map(const Skeleton& from, const Skeleton& to, bool root_matches,
                                  const std::string& to_root_name) {
  std::vector<std::int64_t> m(from.joint_count(), -1);
  for (std::size_t i = 0; i < from.joint_count(); ++i) {
    const Joint& j = from.joint(i);
    if (i == 0) {
      m[i] = root_matches ? 0 : -1;
    } else if (!j.end_site) {
      const auto k = to.find_joint(j.name == to_root_name ? to.joint(0).name : j.name);
      if (k) m[i] = static_cast<std::int64_t>(*k);
    } else {
      const std::string p = from.joint(static_cast<std::size_t>(j.parent)).name;
      for (const std::string& want : {p + "_end", p + "_end_offset_end"}) {
        for (std::size_t k = 0; k < to.joint_count() && m[i] < 0; ++k) {
          if (to.joint(k).end_site && to.joint(k).name == want) m[i] = static_cast<std::int64_t>(k);
        }
      }
    }
  }
  return m;
}

/// Largest |coordinate| of any joint in any frame: the scale position tolerances are relative to.
double position_scale(const Skeleton& s, const Motion& m) {
  double scale = 1.0;
  for (const Vec3& p : world_positions(s, m))
    scale = (std::max)({scale, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
  return scale;
}

struct RoundTrip {
  double simplify = 0.0;  // FK error of simplify_bvh_rig
  double asf = 0.0;       // of bvh_to_asf, then through the ASF and AMC text
  double back = 0.0;      // of transfer_motion back onto the original rig, through BVH text
  double scale = 1.0;
};

/// BVH -> simplify / ASF + AMC text -> back onto the BVH rig (through BVH text): FK errors.
RoundTrip round_trip(const Clip& bvh) {
  RoundTrip r;
  r.scale = position_scale(bvh.skeleton, bvh.motion);
  RigSimplification what;
  const Clip simple = simplify_bvh_rig(bvh.skeleton, bvh.motion, &what);
  const bool dropped = !what.dropped_root.empty();
  EXPECT_EQ(simple.skeleton.joint_count() + (dropped ? 1u : 0u), bvh.skeleton.joint_count());
  r.simplify = max_position_error(bvh.skeleton, bvh.motion, simple.skeleton, simple.motion,
                                  rig_map(bvh.skeleton, simple.skeleton, !dropped, ""));
  const Clip asf = bvh_to_asf(bvh.skeleton, bvh.motion);
  expect_asf_shaped(asf.skeleton);
  const Skeleton s2 = parse_asf(write_asf(asf.skeleton), "converted.asf");
  const Motion m2 = parse_amc(write_amc(asf.skeleton, asf.motion), "converted.amc", s2, asf.motion.frame_time());
  const std::string new_root = dropped ? simple.skeleton.joint(0).name : bvh.skeleton.joint(0).name;
  r.asf = max_position_error(bvh.skeleton, bvh.motion, s2, m2, rig_map(bvh.skeleton, s2, !dropped, new_root));
  TransferReport report;
  const Motion back = transfer_motion(s2, m2, bvh.skeleton, &report);
  EXPECT_LT(report.max_residual_degrees, 1e-6) << report.worst_joint;
  EXPECT_TRUE(report.unmatched_joints.empty()) << report.unmatched_joints.front();
  const Clip text = parse_bvh(write_bvh(bvh.skeleton, back), "back.bvh");
  // A dropped dummy root comes back at rest: its translation, if it had one, now moves its
  // child (every other joint is where it was).
  std::vector<std::int64_t> same = identity_map(bvh.skeleton);
  if (dropped) same[0] = -1;
  r.back = max_position_error(bvh.skeleton, bvh.motion, text.skeleton, text.motion, same);
  return r;
}

TEST(ForeignRig, DummyRootAndConstantChannelsKeepForwardKinematics) {
  const Clip bvh = parse_bvh(kForeignRig, "foreign.bvh");
  RigSimplification what;
  const Clip simple = simplify_bvh_rig(bvh.skeleton, bvh.motion, &what);
  EXPECT_EQ(what.dropped_root, "joint_Root");
  EXPECT_EQ(what.folded_channels.size(), 9u);  // 3 joints below Hips x 3 position channels
  ASSERT_EQ(simple.skeleton.joint_count(), bvh.skeleton.joint_count() - 1);
  const Joint& hips = simple.skeleton.joint(0);
  EXPECT_EQ(hips.name, "Hips");
  EXPECT_EQ(hips.offset, (Vec3{1, 90, -40}));
  EXPECT_EQ(hips.dof_count, 6);
  // A BVH position channel replaces the OFFSET on its axis: a constant channel equal to the
  // OFFSET folds into the OFFSET itself, where forward kinematics of the file puts the joint.
  const Joint& spine = simple.skeleton.joint(*simple.skeleton.find_joint("Spine"));
  EXPECT_NEAR(spine.offset.x, 15.0, 1e-12);
  EXPECT_NEAR(spine.offset.y, 5e-06, 1e-18);
  EXPECT_EQ(spine.dof_count, 3);
  EXPECT_EQ(simple.motion.dofs(), 6u + 3u * 3u);
  const RoundTrip r = round_trip(bvh);
  EXPECT_LT(r.simplify, 1e-12 * r.scale);
  EXPECT_LT(r.asf, 1e-9 * r.scale);
  EXPECT_LT(r.back, 1e-9 * r.scale);
  // Back on the rig, the constant channels are the file's again and the dummy root rests.
  const Clip asf = bvh_to_asf(bvh.skeleton, bvh.motion);
  const Motion back = transfer_motion(asf.skeleton, asf.motion, bvh.skeleton);
  for (std::size_t f = 0; f < back.frames(); ++f) {
    for (std::size_t d = 0; d < 6; ++d) EXPECT_EQ(back(f, d), 0.0) << f << " " << d;
    for (std::size_t d = 12; d < 15; ++d) EXPECT_NEAR(back(f, d), bvh.motion(f, d), 1e-9) << f << " " << d;
  }
}

TEST(ForeignRig, ATranslatingRootThatNeverRotatesIsDropped) {
  Clip bvh = parse_bvh(kForeignRig, "foreign.bvh");
  for (std::size_t f = 0; f < bvh.motion.frames(); ++f) bvh.motion(f, 2) = 14.5 * static_cast<double>(f);
  const RoundTrip r = round_trip(bvh);
  EXPECT_LT(r.simplify, 1e-12 * r.scale);
  EXPECT_LT(r.asf, 1e-9 * r.scale);
  EXPECT_LT(r.back, 1e-9 * r.scale);
  // A root that rotates is kept, and then Hips' moving positions cannot become ASF.
  bvh.motion(1, 3) = 1.0;
  try {
    (void)bvh_to_asf(bvh.skeleton, bvh.motion);
    ADD_FAILURE() << "expected conversion_error";
  } catch (const conversion_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "joint 'Hips' of skeleton 'joint_Root': its channel Xposition varies (by 0.4 from frame 1 to frame 3), "
              "and ASF allows moving positions only on the root");
    EXPECT_EQ(e.joint(), 1u);
    EXPECT_EQ(e.part(), conversion_error::Part::channels);
  }
}

// The Bandai-Namco clips (DEEPSIG_DATA/bandai, licence CC BY-NC 4.0: read from there, never
// copied): every clip converts to ASF/AMC and comes back onto its rig with the same FK.
// Results on "Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc.".
TEST(ForeignRig, BandaiNamcoClipsRoundTrip) {
  const auto data = kin_test::data_dir();
  if (!data) GTEST_SKIP() << "DEEPSIG_DATA is not set; the Bandai-Namco clips are not checked";
  const std::filesystem::path dir = *data / "bandai/bvh";
  if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << dir.string() << " does not exist";
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".bvh") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  EXPECT_GE(files.size(), 86u);
  RoundTrip worst;
  double worst_relative = 0.0;
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    const Clip bvh = read_bvh(file);
    ASSERT_EQ(bvh.skeleton.bone_count(), 22u);
    const RoundTrip r = round_trip(bvh);
    EXPECT_LT(r.simplify, 1e-6 * r.scale);
    EXPECT_LT(r.asf, 1e-6 * r.scale);
    EXPECT_LT(r.back, 1e-6 * r.scale);
    worst.simplify = (std::max)(worst.simplify, r.simplify);
    worst.asf = (std::max)(worst.asf, r.asf);
    worst.back = (std::max)(worst.back, r.back);
    worst.scale = (std::max)(worst.scale, r.scale);
    worst_relative = (std::max)(worst_relative, (std::max)({r.simplify, r.asf, r.back}) / r.scale);
  }
  std::printf("note: %zu Bandai-Namco clips: max FK position error %.3g (simplify), %.3g (ASF/AMC text), "
              "%.3g (back on the BVH rig) cm; largest coordinate %.4g cm; worst relative %.3g\n",
              files.size(), worst.simplify, worst.asf, worst.back, worst.scale, worst_relative);
}

}  // namespace
