// Tests for deepsig/features/features.hpp and deepsig/motion/layout_spec.hpp: channel widths,
// relocation (a clip moved and turned in the room gives the same features), resampling
// (identity when no resampling is needed, linear in between), angle unwrapping at +-180,
// bad ranges and skeletons that do not fit.
#include <deepsig/features/features.hpp>
#include <deepsig/io/amc.hpp>
#include <deepsig/io/asf.hpp>
#include <deepsig/io/bvh.hpp>
#include <deepsig/motion/cmu_layout.hpp>
#include <deepsig/motion/layout_spec.hpp>
#include <deepsig/motion/segment.hpp>

#include <gtest/gtest.h>

#include "io/dummy_root.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace {

using namespace deepsig;
namespace fs = std::filesystem;

const fs::path kSample = DEEPSIG_SAMPLE_DIR;

struct Loaded {
  Skeleton skeleton;
  Motion motion;
};

const Loaded& walk() {
  static const Loaded l = [] {
    Loaded x;
    x.skeleton = read_asf(kSample / "cmu/asf/02.asf");
    x.motion = read_amc(kSample / "cmu/amc/02_01.amc", x.skeleton);
    return x;
  }();
  return l;
}

std::vector<std::vector<float>> features(const Loaded& l, FeatureKind kind, FrameRange r, std::uint32_t frames = 50,
                                         const LayoutSpec& spec = make_layout_spec<CmuLayout>()) {
  FeatureExtractor fx(spec, FeatureSpec{kind, frames}, l.skeleton);
  std::vector<std::vector<float>> out(fx.channels());
  std::vector<std::span<float>> spans;
  for (std::size_t c = 0; c < fx.channels(); ++c) {
    out[c].assign(fx.input_size(c), 0.0f);
    spans.emplace_back(out[c]);
  }
  fx.extract(l.motion, r, spans);
  return out;
}

// The same motion turned by `yaw` degrees about the vertical and moved by `shift`: the root's
// rotation R becomes Ry(yaw) R and its translation t becomes Ry(yaw) t + shift.
Loaded moved(const Loaded& l, double yaw, Vec3 shift) {
  Loaded out = l;
  const Joint& root = l.skeleton.joint(0);
  const Mat3 turn = rotation(Axis::y, yaw);
  std::array<Axis, 3> axes{};
  for (std::size_t i = 0; i < 3; ++i) axes[i] = dof_axis(root.dofs[root.rotation_order[i]]);
  for (std::size_t f = 0; f < l.motion.frames(); ++f) {
    const auto src = l.motion.frame(f);
    auto dst = out.motion.frame(f);
    const Vec3 t = turn * local_translation(root, src) + shift;
    const Mat3 r = turn * local_rotation(root, src);
    const Mat3 m = root.axis_degrees == Vec3{} ? r : root.axis.transposed() * r * root.axis;
    const std::array<double, 3> e = to_euler(m, axes);
    for (std::uint8_t k = 0; k < root.dof_count; ++k) {
      const DofKind kind = root.dofs[k];
      if (!is_rotation(kind)) dst[root.first_dof + k] = t[static_cast<int>(dof_axis(kind))];
    }
    for (std::size_t i = 0; i < 3; ++i) dst[root.first_dof + root.rotation_order[i]] = e[i];
  }
  return out;
}

TEST(Features, ChannelWidthsOfTheCmuLayout) {
  const LayoutSpec spec = make_layout_spec<CmuLayout>();
  ASSERT_EQ(spec.channel_count(), 5u);
  EXPECT_TRUE(spec.has_joints());
  const std::vector<std::size_t> angles{7, 7, 4, 4, 15};
  const std::vector<std::size_t> positions{12, 12, 12, 12, 15};
  for (std::size_t c = 0; c < 5; ++c) {
    EXPECT_EQ(channel_width(spec, FeatureKind::angles, c), angles[c]);
    EXPECT_EQ(channel_width(spec, FeatureKind::positions, c), positions[c]);
    EXPECT_EQ(channel_input_size(spec, FeatureSpec{FeatureKind::positions, 50}, c), 50 * positions[c]);
  }
  EXPECT_EQ(spec.channels[4].velocity_weights.size(), 15u);
  EXPECT_EQ(spec.channels[4].velocity_weights[0], 0.0f);  // root tx is not a rotation
  EXPECT_EQ(parse_feature_kind("positions"), FeatureKind::positions);
  EXPECT_EQ(parse_feature_kind("Angles"), std::nullopt);
}

TEST(Features, SkeletonSizeIsTheRestPoseHeight) {
  // CMU ASF units: 1/0.45 inch. A 1.6-1.9 m person is 28-34 units tall.
  const double h = skeleton_size(walk().skeleton);
  EXPECT_GT(h, 25.0);
  EXPECT_LT(h, 40.0);
}

// A small BVH rig, upright: a dummy root on the floor (optional), Hips at `hips` (its OFFSET, which
// its position channels replace: where the take starts in the room), a spine and one leg.
std::string small_rig(bool dummy, const std::string& hips) {
  std::string t = "HIERARCHY\n";
  if (dummy) t.append("ROOT joint_Root\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n JOINT Hips\n");
  else t.append("ROOT Hips\n");
  t.append("{\n OFFSET ").append(hips).append("\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n");
  t.append(" JOINT Spine\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n");
  t.append("  JOINT Head\n  {\n   OFFSET 0 50 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n   End Site\n   {\n    OFFSET 0 20 0\n   }\n  }\n }\n");
  t.append(" JOINT UpLeg\n {\n  OFFSET 10 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n");
  t.append("  JOINT Foot\n  {\n   OFFSET 0 -80 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n   End Site\n   {\n    OFFSET 0 0 15\n   }\n  }\n }\n}\n");
  if (dummy) t.append("}\n");
  const std::size_t values = dummy ? 24 : 18;
  t.append("MOTION\nFrames: 1\nFrame Time: 0.0333333\n");
  for (std::size_t v = 0; v < values; ++v) t.append(v == 0 ? "0" : " 0");
  return t.append("\n");
}

TEST(Features, SkeletonSizeIsMeasuredBelowTheRoot) {
  const Skeleton plain = parse_bvh(small_rig(false, "0 90 0"), "plain.bvh").skeleton;
  EXPECT_NEAR(skeleton_size(plain), 160.0, 1e-9);  // foot (-80) to head end (+80)
  // Where the take starts in the room does not change it.
  EXPECT_NEAR(skeleton_size(parse_bvh(small_rig(false, "300 90 -378"), "moved.bvh").skeleton), 160.0, 1e-9);
  // Below a dummy root on the floor: measured from Hips, whatever its OFFSET (joint 0's extent
  // would reach down to the floor, or out to the take's start).
  for (const char* hips : {"0 90 0", "300 90 -378", "0 0 0"}) {
    const Skeleton s = parse_bvh(small_rig(true, hips), "dummy.bvh").skeleton;
    ASSERT_EQ(s.joint(1).name, "Hips");
    EXPECT_NEAR(skeleton_size(s, 1), 160.0, 1e-9) << hips;
  }
  EXPECT_THROW((void)skeleton_size(plain, plain.joint_count()), shape_error);
}

// The bone chain between two joints: up to their common ancestor and down, whatever the
// direction of the bones at rest (the rig lying along x measures the same).
TEST(Features, SkeletonChainLengthIsTheRestPoseBonesBetweenTwoJoints) {
  const std::string upright = small_rig(false, "0 90 0");
  const Skeleton s = parse_bvh(upright, "plain.bvh").skeleton;
  const auto at = [&](const Skeleton& k, const char* name) {
    for (std::size_t i = 0; i < k.joint_count(); ++i)
      if (k.joint(i).name == name) return i;
    ADD_FAILURE() << "no joint " << name;
    return std::size_t{0};
  };
  EXPECT_NEAR(skeleton_chain_length(s, at(s, "Head"), at(s, "Foot")), 150.0, 1e-9);  // 50 + 10 + 10 + 80
  EXPECT_NEAR(skeleton_chain_length(s, at(s, "Foot"), at(s, "Head")), 150.0, 1e-9);
  EXPECT_NEAR(skeleton_chain_length(s, at(s, "Head_end"), at(s, "Foot_end")), 185.0, 1e-9);  // + 20 + 15
  EXPECT_NEAR(skeleton_chain_length(s, at(s, "Spine"), at(s, "Head")), 50.0, 1e-9);           // one bone, down the tree
  EXPECT_NEAR(skeleton_chain_length(s, at(s, "Head"), at(s, "Head")), 0.0, 1e-12);
  // Every bone along x: the rest pose's height is gone, the chain is the same.
  std::string lying = upright;
  for (const auto& [from, to] : {std::pair{"OFFSET 10 0 0", "OFFSET 0 0 10"}, std::pair{"OFFSET 0 10 0", "OFFSET 10 0 0"},
                                 std::pair{"OFFSET 0 50 0", "OFFSET 50 0 0"}, std::pair{"OFFSET 0 20 0", "OFFSET 20 0 0"},
                                 std::pair{"OFFSET 0 -80 0", "OFFSET -80 0 0"}}) {
    const std::size_t k = lying.find(from);
    ASSERT_NE(k, std::string::npos) << from;
    lying.replace(k, std::string_view(from).size(), to);
  }
  const Skeleton flat = parse_bvh(lying, "lying.bvh").skeleton;
  EXPECT_LT(skeleton_size(flat), 0.6 * skeleton_size(s));  // the reach from Hips, 84
  EXPECT_NEAR(skeleton_chain_length(flat, at(flat, "Head"), at(flat, "Foot")), 150.0, 1e-9);
  EXPECT_THROW((void)skeleton_chain_length(s, 0, s.joint_count()), shape_error);
}

// A layout's size_joints divide every position by the bone chain instead of the rest pose's
// height: the same features, scaled by height / chain.
TEST(Features, SizeJointsMeasureTheSkeletonByTheirBoneChain) {
  const Loaded& l = walk();
  LayoutSpec sized = make_layout_spec<CmuLayout>();
  sized.size_joints = {"head", "lfoot"};
  const double height = skeleton_size(l.skeleton);
  const double chain = skeleton_chain_length(l.skeleton, *l.skeleton.find_joint("head"), *l.skeleton.find_joint("lfoot"));
  EXPECT_GT(chain / height, 0.95);  // CMU's T-pose: the chain is nearly the height (docs/features.md)
  EXPECT_LT(chain / height, 1.0);
  const auto plain = features(l, FeatureKind::positions, {40, 139});
  const auto scaled = features(l, FeatureKind::positions, {40, 139}, 50, sized);
  std::size_t moved = 0;
  for (std::size_t c = 0; c < plain.size(); ++c) {
    for (std::size_t i = 0; i < plain[c].size(); ++i) {
      ASSERT_NEAR(scaled[c][i], plain[c][i] * height / chain, 1e-4 + 1e-5 * std::abs(plain[c][i])) << c << " " << i;
      if (std::abs(scaled[c][i] - plain[c][i]) > 1e-3) ++moved;
    }
  }
  EXPECT_GT(moved, 100u);
  // A joint the skeleton lacks is named, like a channel's.
  sized.size_joints = {"Head", "lfoot"};
  try {
    const FeatureExtractor fx(sized, FeatureSpec{FeatureKind::positions, 50}, l.skeleton);
    FAIL() << "expected skeleton_error";
  } catch (const skeleton_error& e) {
    EXPECT_NE(std::string(e.what()).find("no joint 'Head' for the size (the skeleton has 'head')"), std::string::npos)
        << e.what();
  }
}

// What docs/features.md says of the Bandai-Namco clips: measured from Hips, every clip's size
// is one of its two skeletons' (94.2 or 99.2 cm), although 22 of them have their first position
// in the room as the Hips OFFSET.
TEST(Features, SkeletonSizeIgnoresWhereTheRootStarts) {
  const char* data = std::getenv("DEEPSIG_DATA");
  if (data == nullptr) GTEST_SKIP() << "DEEPSIG_DATA not set; skipping the Bandai size test";
  const fs::path dir = fs::path(data) / "bandai/bvh";
  if (!fs::is_directory(dir)) GTEST_SKIP() << dir << " not found";
  std::size_t checked = 0, far = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".bvh") continue;
    const Clip c = read_bvh(entry.path());
    ASSERT_EQ(c.skeleton.joint(1).name, "Hips");
    const double size = skeleton_size(c.skeleton, 1);
    EXPECT_TRUE(std::abs(size - 94.2) < 0.1 || std::abs(size - 99.2) < 0.1) << entry.path() << ": " << size;
    // The two rest-pose heights are one body: the bone chain from the head to the left foot
    // (the starter layout's size line) is the same in every clip.
    EXPECT_NEAR(skeleton_chain_length(c.skeleton, *c.skeleton.find_joint("Head"), *c.skeleton.find_joint("Foot_L")), 134.46,
                0.01)
        << entry.path();
    if (norm(c.skeleton.joint(1).offset) > 300.0) ++far;
    ++checked;
  }
  EXPECT_EQ(checked, 86u);
  EXPECT_EQ(far, 22u);  // the clips that joint 0's reach used to measure at 473 cm
}

// The table of docs/features.md ("A rest pose that does not stand upright"): on every upright
// ASF skeleton of the corpus (CMU's 21 subjects, HDM05's 5 actors) the rest pose's bone chain
// from the head to the left foot is 0.95-0.99 of its height, so the chain measures a lying rig
// the way the height measures these. The ranges printed are the table's.
TEST(Features, HeadToFootChainIsNearlyTheUprightHeight) {
  const char* data = std::getenv("DEEPSIG_DATA");
  if (data == nullptr || *data == '\0') GTEST_SKIP() << "DEEPSIG_DATA not set; skipping the corpus skeleton sizes";
  struct Range {
    const char* dir;
    std::size_t files;
    double height_lo, height_hi, chain_lo, chain_hi, ratio_lo, ratio_hi;
  };
  for (const Range& want : {Range{"cmu/asf", 21, 26.25, 28.90, 25.57, 28.18, 0.953, 0.995},
                            Range{"hdm05/asf", 5, 28.18, 31.15, 26.73, 29.93, 0.949, 0.968}}) {
    const fs::path dir = fs::path(data) / want.dir;
    if (!fs::is_directory(dir)) GTEST_SKIP() << dir << " not found";
    std::size_t files = 0;
    double h_lo = 1e9, h_hi = 0, c_lo = 1e9, c_hi = 0, r_lo = 1e9, r_hi = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.path().extension() != ".asf") continue;
      const Skeleton sk = read_asf(entry.path());
      const double h = skeleton_size(sk);
      const double c = skeleton_chain_length(sk, *sk.find_joint("head"), *sk.find_joint("lfoot"));
      h_lo = std::min(h_lo, h), h_hi = std::max(h_hi, h), c_lo = std::min(c_lo, c), c_hi = std::max(c_hi, c);
      r_lo = std::min(r_lo, c / h), r_hi = std::max(r_hi, c / h);
      ++files;
    }
    std::printf("%s: %zu skeletons, height %.2f-%.2f, chain head-lfoot %.2f-%.2f, chain / height %.3f-%.3f\n", want.dir,
                files, h_lo, h_hi, c_lo, c_hi, r_lo, r_hi);
    EXPECT_EQ(files, want.files) << want.dir;
    EXPECT_NEAR(h_lo, want.height_lo, 0.005) << want.dir;
    EXPECT_NEAR(h_hi, want.height_hi, 0.005) << want.dir;
    EXPECT_NEAR(c_lo, want.chain_lo, 0.005) << want.dir;
    EXPECT_NEAR(c_hi, want.chain_hi, 0.005) << want.dir;
    EXPECT_NEAR(r_lo, want.ratio_lo, 0.0005) << want.dir;
    EXPECT_NEAR(r_hi, want.ratio_hi, 0.0005) << want.dir;
  }
}

TEST(Features, MovingAndTurningTheClipChangesNothing) {
  const FrameRange r{40, 199};
  for (const FeatureKind kind : {FeatureKind::angles, FeatureKind::positions}) {
    const auto a = features(walk(), kind, r);
    for (const double yaw : {30.0, -120.0, 175.0}) {
      const auto b = features(moved(walk(), yaw, Vec3{100.0, 3.0, -40.0}), kind, r);
      for (std::size_t c = 0; c < a.size(); ++c) {
        double worst = 0.0;
        for (std::size_t i = 0; i < a[c].size(); ++i) worst = (std::max)(worst, std::abs(double(a[c][i]) - b[c][i]));
        EXPECT_LT(worst, 2e-3) << feature_kind_name(kind) << " channel " << c << " yaw " << yaw;
      }
    }
  }
}

TEST(Features, TheSegmentStartsAtTheOriginFacingForward) {
  const auto p = features(walk(), FeatureKind::positions, FrameRange{100, 250});
  // Torso channel: the first 3 values of frame 0 are the root trajectory, 0 at the first frame.
  EXPECT_NEAR(p[4][0], 0.0f, 1e-6);
  EXPECT_NEAR(p[4][1], 0.0f, 1e-6);
  EXPECT_NEAR(p[4][2], 0.0f, 1e-6);
  // A walk moves: the trajectory at the last frame is well away from the origin.
  const std::size_t last = 49 * 15;
  EXPECT_GT(std::hypot(p[4][last], p[4][last + 2]), 0.1);
  const auto a = features(walk(), FeatureKind::angles, FrameRange{100, 250});
  EXPECT_NEAR(a[4][0], 0.0f, 1e-6);  // root tx relative to the first frame
  EXPECT_NEAR(a[4][2], 0.0f, 1e-6);  // root tz
}

TEST(Features, NoResamplingReproducesTheRawFrames) {
  // 50 raw frames into 50 output frames: frame k is raw frame first + k, exactly.
  const FrameRange r{10, 59};
  const auto a = features(walk(), FeatureKind::angles, r);
  const LayoutSpec spec = make_layout_spec<CmuLayout>();
  const BoundLayout bound(spec, walk().skeleton, false);
  for (std::size_t k = 0; k < 50; k += 7) {
    const auto frame = walk().motion.frame(r.first + k);
    // left_arm is channel 0: its raw DOF values, unwrapped (none cross +-180 in this clip).
    for (std::size_t i = 0; i < 7; ++i) {
      EXPECT_NEAR(a[0][k * 7 + i], frame[bound.channel_dofs(0)[i]], 1e-4) << k << " " << i;
    }
  }
}

TEST(Features, ResamplingInterpolatesLinearlyAndUnwrapsAngles) {
  // A two-frame clip where lhumerus rx goes from 179 to -179 (2 degrees across +-180):
  // with 3 output frames the middle one is 180, not 0.
  Loaded l;
  l.skeleton = walk().skeleton;
  l.motion = Motion(2, l.skeleton.dof_count(), 1.0 / 120.0);
  const std::size_t d = *l.skeleton.find_dof("lhumerus", DofKind::rx);
  l.motion(0, d) = 179.0;
  l.motion(1, d) = -179.0;
  const auto a = features(l, FeatureKind::angles, FrameRange{0, 1}, 3);
  // lhumerus rx is the third DOF of left_arm (clavicle ry rz, humerus rx ...).
  EXPECT_NEAR(a[0][0 * 7 + 2], 179.0f, 1e-4);
  EXPECT_NEAR(a[0][1 * 7 + 2], 180.0f, 1e-4);
  EXPECT_NEAR(a[0][2 * 7 + 2], 181.0f, 1e-4);
}

TEST(Features, BadRangesAndSkeletonsThrow) {
  EXPECT_THROW(features(walk(), FeatureKind::angles, FrameRange{0, 100000}), error);
  EXPECT_THROW(features(walk(), FeatureKind::angles, FrameRange{20, 10}), error);
  // A layout naming bones the skeleton lacks: every missing name in one message.
  LayoutSpec spec = make_layout_spec<CmuLayout>();
  spec.channels[0].dofs[0].bone = "leftclavicle";
  spec.channels[1].joints[0] = "rightshoulder";
  try {
    FeatureExtractor fx(spec, FeatureSpec{FeatureKind::positions, 50}, walk().skeleton);
    FAIL() << "expected skeleton_error";
  } catch (const skeleton_error& e) {
    EXPECT_STREQ(e.what(), "skeleton 'VICON' does not fit layout 'cmu62': no bone 'leftclavicle', no joint 'rightshoulder'");
  }
  // Angles need no joints, so the missing joint alone does not matter there.
  spec.channels[0].dofs[0].bone = "lclavicle";
  EXPECT_NO_THROW(FeatureExtractor(spec, FeatureSpec{FeatureKind::angles, 50}, walk().skeleton));
}

// The CMU BVH rig (cgspeed names, Z-Y-X rotation channels on every joint) as a run-time layout:
// any layout works, not only the compile-time CmuLayout.
LayoutSpec bvh_spec() {
  LayoutSpec s;
  s.name = "cmu_bvh_test";
  auto zyx = [](ChannelSpecRt& ch, const std::string& joint) {
    for (const DofKind k : {DofKind::rz, DofKind::ry, DofKind::rx}) ch.dofs.push_back({joint, k});
  };
  auto add = [&](const std::string& name, std::vector<std::string> rotating, std::vector<std::string> joints) {
    ChannelSpecRt ch;
    ch.name = name;
    if (name == "torso")
      for (const DofKind k : {DofKind::tx, DofKind::ty, DofKind::tz}) ch.dofs.push_back({"Hips", k});
    for (const std::string& j : rotating) zyx(ch, j);
    for (const DofSpec& d : ch.dofs) ch.velocity_weights.push_back(is_rotation(d.kind) ? 1.0f : 0.0f);
    ch.joints = std::move(joints);
    s.channels.push_back(std::move(ch));
  };
  add("left_arm", {"LeftArm", "LeftForeArm"}, {"LeftArm", "LeftForeArm", "LeftHand", "LeftFingerBase"});
  add("right_arm", {"RightArm", "RightForeArm"}, {"RightArm", "RightForeArm", "RightHand", "RightFingerBase"});
  add("left_leg", {"LeftUpLeg", "LeftLeg"}, {"LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"});
  add("right_leg", {"RightUpLeg", "RightLeg"}, {"RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"});
  add("torso", {"Hips", "LowerBack", "Spine", "Spine1"}, {"Hips", "Spine", "Spine1", "Neck1", "Head"});
  return s;
}

TEST(Features, BothKindsWorkOnABvhRigWithItsOwnLayout) {
  Loaded l;
  Clip clip = read_bvh(kSample / "cmu/bvh/01_01.bvh");
  l.skeleton = clip.skeleton;
  l.motion = clip.motion;
  const LayoutSpec spec = bvh_spec();
  for (const FeatureKind kind : {FeatureKind::angles, FeatureKind::positions}) {
    FeatureExtractor fx(spec, FeatureSpec{kind, 50}, l.skeleton);
    EXPECT_EQ(fx.input_size(2), kind == FeatureKind::angles ? 6u * 50 : 12u * 50);
    FeatureSet set(fx.input_sizes());
    fx.extract_all(l.motion, std::vector<FrameRange>{{100, 299}, {1000, 1119}}, set);
    ASSERT_EQ(set.rows(), 2u);
    for (std::size_t c = 0; c < 5; ++c)
      for (const float v : set.row(c, 1)) ASSERT_TRUE(std::isfinite(v));
    // Moved and turned in the room: the same features (the BVH root rotates Z-Y-X, in matrix order).
    const Loaded m = moved(l, 70.0, Vec3{-20.0, 0.0, 55.0});
    FeatureExtractor fx2(spec, FeatureSpec{kind, 50}, m.skeleton);
    FeatureSet set2(fx2.input_sizes());
    fx2.extract_all(m.motion, std::vector<FrameRange>{{100, 299}, {1000, 1119}}, set2);
    for (std::size_t c = 0; c < 5; ++c) {
      for (std::size_t i = 0; i < set.row(c, 0).size(); ++i) {
        ASSERT_NEAR(set.row(c, 0)[i], set2.row(c, 0)[i], 2e-3) << feature_kind_name(kind) << " channel " << c << " " << i;
      }
    }
  }
}

// A motionless dummy root above the real one (Bandai-Namco's joint_Root above Hips, six zero
// channels): the features are relative to the layout's root (the joint of its first
// translation DOF, Hips), so they are the same as without the dummy.
TEST(Features, ADummyRootAboveTheLayoutsRootChangesNothing) {
  const Clip clip = read_bvh(kSample / "cmu/bvh/01_01.bvh");
  // The hierarchy wrapped in joint_Root, every frame given its six zero values first.
  const std::string wrapped = deepsig_test::with_dummy_root(write_bvh(clip.skeleton, clip.motion));
  const Clip dummy = parse_bvh(wrapped, "dummy.bvh");
  ASSERT_EQ(dummy.skeleton.joint_count(), clip.skeleton.joint_count() + 1);
  const LayoutSpec spec = bvh_spec();
  const std::vector<FrameRange> ranges{{100, 299}, {1000, 1119}};
  for (const FeatureKind kind : {FeatureKind::angles, FeatureKind::positions}) {
    FeatureExtractor fa(spec, FeatureSpec{kind, 50}, clip.skeleton), fb(spec, FeatureSpec{kind, 50}, dummy.skeleton);
    FeatureSet a(fa.input_sizes()), b(fb.input_sizes());
    fa.extract_all(clip.motion, ranges, a);
    fb.extract_all(dummy.motion, ranges, b);
    for (std::size_t r = 0; r < ranges.size(); ++r) {
      for (std::size_t c = 0; c < 5; ++c) {
        for (std::size_t i = 0; i < a.row(c, r).size(); ++i) {
          ASSERT_NEAR(a.row(c, r)[i], b.row(c, r)[i], 1e-5) << feature_kind_name(kind) << " row " << r << " channel " << c << " " << i;
        }
      }
    }
  }
}

// What docs/evaluation.md says of the Bandai-Namco walks (DEEPSIG_DATA/bandai, CC BY-NC 4.0,
// read from there): walk, walk-left and walk-right all walk forward, within 40 degrees of the
// direction the actor faces at the first frame, and face another way in the room (-15..15,
// +50..+90 and -90..-50 degrees). They also differ in the body's own frame, which the relocated
// features keep: walk travels within 12 degrees of its facing, walk-left 3-26 degrees to the
// left of it (positive), walk-right 14-37 degrees to the right (negative).
TEST(Features, BandaiWalksLeftAndRightWalkForwardFacingAnotherWay) {
  const char* data = std::getenv("DEEPSIG_DATA");
  if (data == nullptr) GTEST_SKIP() << "DEEPSIG_DATA not set; skipping the Bandai heading test";
  const fs::path dir = fs::path(data) / "bandai/bvh";
  if (!fs::is_directory(dir)) GTEST_SKIP() << dir << " not found";
  std::size_t checked = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    double lo = 0.0, hi = 0.0, off_lo = 0.0, off_hi = 0.0;  // facing, and travel minus facing
    if (name.rfind("dataset-1_walk_", 0) == 0) lo = -15.0, hi = 15.0, off_lo = -12.0, off_hi = 12.0;
    else if (name.rfind("dataset-1_walk-left_", 0) == 0) lo = 50.0, hi = 90.0, off_lo = 3.0, off_hi = 26.0;
    else if (name.rfind("dataset-1_walk-right_", 0) == 0) lo = -90.0, hi = -50.0, off_lo = -37.0, off_hi = -14.0;
    else continue;
    const Clip c = read_bvh(entry.path());
    const Joint& hips = c.skeleton.joint(1);  // below the dummy joint_Root
    ASSERT_EQ(hips.name, "Hips");
    const double heading = detail::heading_degrees(local_rotation(hips, c.motion.frame(0)));
    EXPECT_GE(heading, lo) << name;
    EXPECT_LE(heading, hi) << name;
    const Vec3 a = forward_kinematics(c.skeleton, c.motion.frame(0))[1].position;
    const Vec3 b = forward_kinematics(c.skeleton, c.motion.frame(c.motion.frames() - 1))[1].position;
    const double travel = std::atan2(b.x - a.x, b.z - a.z) * 180.0 / 3.14159265358979323846;
    EXPECT_LT(std::abs(travel - heading), 40.0) << name << ": travels at " << travel << ", faces " << heading;
    EXPECT_GE(travel - heading, off_lo) << name << ": travels at " << travel << ", faces " << heading;
    EXPECT_LE(travel - heading, off_hi) << name << ": travels at " << travel << ", faces " << heading;
    ++checked;
  }
  EXPECT_EQ(checked, 28u);  // 14 walk, 7 walk-left, 7 walk-right
}

// What docs/evaluation.md says of the Bandai-Namco locomotion clips: every walk, walk-back,
// walk-left, walk-right, run and dash clip crosses the room, but in four "normal" takes (the
// issue's 24-frame run among them) the travel is in the dummy `joint_Root`, which the dataset's
// README calls all zeros, and the `Hips` channels end where they start. Forward kinematics (and
// so the positions features) sees the travel either way.
TEST(Features, BandaiFourNormalTakesTravelInTheDummyRoot) {
  const char* data = std::getenv("DEEPSIG_DATA");
  if (data == nullptr) GTEST_SKIP() << "DEEPSIG_DATA not set; skipping the Bandai travel test";
  const fs::path dir = fs::path(data) / "bandai/bvh";
  if (!fs::is_directory(dir)) GTEST_SKIP() << dir << " not found";
  const std::vector<std::string> in_root{"dataset-1_run_normal_001.bvh", "dataset-1_dash_normal_001.bvh",
                                         "dataset-1_walk-back_normal_001.bvh", "dataset-1_walk_normal_002.bvh"};
  std::size_t checked = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    bool locomotion = false;
    for (const char* content : {"walk", "walk-back", "walk-left", "walk-right", "run", "dash"}) {
      locomotion = locomotion || name.rfind(std::string("dataset-1_").append(content).append("_"), 0) == 0;
    }
    if (!locomotion) continue;
    const Clip c = read_bvh(entry.path());
    const Joint& hips = c.skeleton.joint(1);
    ASSERT_EQ(hips.name, "Hips");
    const std::span<const double> first = c.motion.frame(0), last = c.motion.frame(c.motion.frames() - 1);
    const Vec3 a = forward_kinematics(c.skeleton, first)[1].position;
    const Vec3 b = forward_kinematics(c.skeleton, last)[1].position;
    EXPECT_GT(std::hypot(b.x - a.x, b.z - a.z), 100.0) << name;
    const Vec3 ha = local_translation(hips, first), hb = local_translation(hips, last);
    const double own = std::hypot(hb.x - ha.x, hb.z - ha.z);
    if (std::find(in_root.begin(), in_root.end(), name) != in_root.end()) {
      EXPECT_LT(own, 1.0) << name;
    } else {
      EXPECT_GT(own, 100.0) << name;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 49u);  // 14 walk and 7 of each other content
}

// with_path_channel: the root's trajectory (the torso's first joint in CmuLayout) becomes a
// channel of its own, value for value, and every other channel is unchanged, for both kinds.
TEST(Features, APathChannelIsTheTorsosTrajectoryOnItsOwn) {
  const LayoutSpec five = make_layout_spec<CmuLayout>();
  const LayoutSpec six = with_path_channel(five);
  ASSERT_EQ(six.channels.size(), 6u);
  const FrameRange r{200, 319};
  for (const FeatureKind kind : {FeatureKind::positions, FeatureKind::angles}) {
    FeatureExtractor f5(five, FeatureSpec{kind, 50}, walk().skeleton), f6(six, FeatureSpec{kind, 50}, walk().skeleton);
    FeatureSet a(f5.input_sizes()), b(f6.input_sizes());
    f5.extract_all(walk().motion, std::vector<FrameRange>{r}, a);
    f6.extract_all(walk().motion, std::vector<FrameRange>{r}, b);
    for (std::size_t c = 0; c < 4; ++c) {
      ASSERT_EQ(a.row(c, 0).size(), b.row(c, 0).size());
      for (std::size_t i = 0; i < a.row(c, 0).size(); ++i) ASSERT_EQ(a.row(c, 0)[i], b.row(c, 0)[i]) << c << " " << i;
    }
    // Per frame the torso was 3 path values then the rest (15 for both kinds: the root joint's
    // 3 coordinates then 4 joints, or the root's 3 translations then 12 rotations).
    ASSERT_EQ(a.row(4, 0).size(), 50u * 15);
    ASSERT_EQ(b.row(4, 0).size(), 50u * 12);
    ASSERT_EQ(b.row(5, 0).size(), 50u * 3);
    double travel = 0.0;
    for (std::size_t k = 0; k < 50; ++k) {
      for (std::size_t i = 0; i < 3; ++i) ASSERT_EQ(b.row(5, 0)[k * 3 + i], a.row(4, 0)[k * 15 + i]) << k;
      for (std::size_t i = 0; i < 12; ++i) ASSERT_EQ(b.row(4, 0)[k * 12 + i], a.row(4, 0)[k * 15 + 3 + i]) << k;
      travel = (std::max)(travel, std::abs(static_cast<double>(b.row(5, 0)[k * 3 + 2])));
    }
    EXPECT_GT(travel, 0.1) << feature_kind_name(kind);  // the walk goes somewhere: the path is not all zeros
  }
}

// A compile-time layout's size_joints (HasSizeJoints) reach the run-time layout.
struct SizedCmuLayout : CmuLayout {
  static constexpr std::array<std::string_view, 2> size_joints{{"head", "lfoot"}};
};
static_assert(HasSizeJoints<SizedCmuLayout> && !HasSizeJoints<CmuLayout>);

TEST(Features, CompileTimeSizeJointsReachTheRunTimeLayout) {
  const LayoutSpec spec = make_layout_spec<SizedCmuLayout>();
  EXPECT_EQ(spec.size_joints, (std::vector<std::string>{"head", "lfoot"}));
  EXPECT_TRUE(make_layout_spec<CmuLayout>().size_joints.empty());
  const BoundLayout bound(spec, walk().skeleton, true);
  ASSERT_TRUE(bound.size_joints().has_value());
  EXPECT_EQ(walk().skeleton.joint((*bound.size_joints())[1]).name, "lfoot");
}

TEST(Features, RunTimeLayoutGivesTheCompileTimeVelocityWeights) {
  const BoundLayout bound(make_layout_spec<CmuLayout>(), walk().skeleton, false);
  const VelocityWeights rt = velocity_weights(bound);
  const VelocityWeights ct = velocity_weights(LayoutMap<CmuLayout>(walk().skeleton));
  EXPECT_EQ(rt.dofs, ct.dofs);
  EXPECT_EQ(rt.weights, ct.weights);
  EXPECT_EQ(rt.dofs.size(), 34u);  // 37 channel DOFs less the root's 3 translations
}

TEST(Features, FeatureSetCollectsRows) {
  const LayoutSpec spec = make_layout_spec<CmuLayout>();
  FeatureExtractor fx(spec, FeatureSpec{FeatureKind::positions, 20}, walk().skeleton);
  FeatureSet set(fx.input_sizes());
  const std::vector<FrameRange> ranges{{0, 99}, {100, 199}, {200, 299}};
  fx.extract_all(walk().motion, ranges, set);
  ASSERT_EQ(set.rows(), 3u);
  const auto one = features(walk(), FeatureKind::positions, ranges[1], 20);
  for (std::size_t c = 0; c < 5; ++c) {
    ASSERT_EQ(set.view(c).cols(), one[c].size());
    for (std::size_t i = 0; i < one[c].size(); ++i) EXPECT_EQ(set.row(c, 1)[i], one[c][i]);
  }
  // A failing range adds no row of its own (the good range before it stays).
  const std::vector<FrameRange> bad{{0, 9}, {0, 99999}};
  EXPECT_THROW(fx.extract_all(walk().motion, bad, set), error);
  EXPECT_EQ(set.rows(), 4u);
}

}  // namespace
