// Tests for viz/stick.hpp on the sample data: the bones follow the parent links, the side view
// finds Y-up in CMU ASF and BVH files and Z-up in a skeleton built Z-up, sees a walk from the
// side (it travels to the right), heads are about one body height above the ground, the strip
// is a well-formed SVG document with one row per motion and the asked number of poses, captions
// are escaped, and empty or invalid input throws std::invalid_argument.
#include "deepsig/viz/stick.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "viz/markup_checks.hpp"

#include "deepsig/io/amc.hpp"
#include "deepsig/io/asf.hpp"
#include "deepsig/io/bvh.hpp"

using namespace deepsig;
namespace fs = std::filesystem;

namespace {

using viz_test::count;
using viz_test::expect_well_formed;

const fs::path kCmu = fs::path(DEEPSIG_SAMPLE_DIR) / "cmu";

struct Sample {
  Skeleton skeleton;
  Motion motion;
};

const Sample& walk() {  // 16_15: a walk, 471 frames
  static const Sample s = [] {
    Sample x;
    x.skeleton = read_asf(kCmu / "asf" / "16.asf");
    x.motion = read_amc(kCmu / "amc" / "16_15.amc", x.skeleton, 1.0 / 120.0);
    return x;
  }();
  return s;
}

const Sample& jump() {  // 16_05: a forward jump
  static const Sample s = [] {
    Sample x;
    x.skeleton = read_asf(kCmu / "asf" / "16.asf");
    x.motion = read_amc(kCmu / "amc" / "16_05.amc", x.skeleton, 1.0 / 120.0);
    return x;
  }();
  return s;
}

const Clip& bvh() {  // 01_01: playground jumps, 31-joint BVH
  static const Clip c = read_bvh(kCmu / "bvh" / "01_01.bvh");
  return c;
}

FrameRange all_frames(const Motion& m) { return {0, static_cast<std::uint32_t>(m.frames() - 1)}; }

}  // namespace

TEST(StickBones, FollowTheParentLinksAndSkipZeroLengthOnes) {
  const Skeleton& s = walk().skeleton;
  const std::vector<Bone> bones = skeleton_bones(s);
  std::size_t linked = 0;
  for (std::size_t j = 1; j < s.joint_count(); ++j) linked += s.joint(j).offset == Vec3{} ? 0 : 1;
  EXPECT_EQ(bones.size(), linked);
  EXPECT_GT(bones.size(), 20u);  // CMU: about 30 bones
  for (const Bone& b : bones) {
    ASSERT_LT(b.child, s.joint_count());
    EXPECT_EQ(static_cast<std::int32_t>(b.parent), s.joint(b.child).parent);
  }
}

TEST(StickView, CmuWalkIsYUpSeenFromTheSideAndWalksRight) {
  const Sample& w = walk();
  const std::vector<Vec3> pos = range_positions(w.skeleton, w.motion, all_frames(w.motion));
  const SideView v = choose_side_view(w.skeleton, pos);
  EXPECT_EQ(v.up, (Vec3{0, 1, 0}));
  EXPECT_NEAR(v.across.y, 0.0, 1e-12);
  EXPECT_NEAR(norm(v.across), 1.0, 1e-9);
  // The walk's path lies along `across`, forwards.
  const std::size_t joints = w.skeleton.joint_count();
  const Vec3 travel = pos[(w.motion.frames() - 1) * joints] - pos[0];
  const Vec3 flat{travel.x, 0.0, travel.z};
  EXPECT_GT(dot(travel, v.across), 0.9 * norm(flat)) << "travel " << travel.x << " " << travel.z;
  EXPECT_GT(norm(flat), 1.0 * v.height) << "a walk of 4 seconds covers more than one body height";

  // Poses: the head about one body height up, the lowest joint on the ground.
  const StickTrack t = stick_track({&w.skeleton, &w.motion, all_frames(w.motion), "walk"}, evenly_spaced_frames(all_frames(w.motion), 5));
  ASSERT_EQ(t.frames.size(), 5u);
  const std::size_t head = *w.skeleton.find_joint("head");
  for (std::size_t i = 0; i < t.frames.size(); ++i) {
    double low = 1e9;
    for (std::size_t j = 0; j < t.joints; ++j) low = std::min(low, t.points[2 * (i * t.joints + j) + 1]);
    EXPECT_NEAR(low, 0.0, 0.08) << "pose " << i;
    EXPECT_NEAR(t.points[2 * (i * t.joints + head) + 1], 0.9, 0.12) << "pose " << i;
  }
  EXPECT_GT(t.max_x - t.min_x, 1.0);
}

TEST(StickView, BvhIsYUpAndAJumpRises) {
  const Clip& c = bvh();
  const SideView v = choose_side_view(c.skeleton, range_positions(c.skeleton, c.motion, all_frames(c.motion)));
  EXPECT_EQ(v.up, (Vec3{0, 1, 0}));
  EXPECT_GT(v.height, 0.0);

  const Sample& j = jump();
  const StickTrack t = stick_track({&j.skeleton, &j.motion, all_frames(j.motion), "jump"},
                                   evenly_spaced_frames(all_frames(j.motion), j.motion.frames()));
  double highest_low = 0.0;  // the lowest joint's height, at its highest over the jump
  for (std::size_t i = 0; i < t.frames.size(); ++i) {
    double low = 1e9;
    for (std::size_t k = 0; k < t.joints; ++k) low = std::min(low, t.points[2 * (i * t.joints + k) + 1]);
    highest_low = std::max(highest_low, low);
  }
  EXPECT_GT(highest_low, 0.05) << "both feet leave the ground";
}

// A motionless dummy root on the floor above the pelvis (Bandai-Namco's joint_Root above Hips):
// it is drawn at the pelvis, so a figure far from the room's origin stays one figure wide.
TEST(StickView, ADummyRootIsDrawnAtThePelvis) {
  const std::string text =
      "HIERARCHY\nROOT joint_Root\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "  JOINT Hips\n  {\n    OFFSET 0 90 0\n    CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "    JOINT Head\n    {\n      OFFSET 0 80 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
      "      End Site\n      {\n        OFFSET 0 10 0\n      }\n    }\n"
      "    JOINT Foot\n    {\n      OFFSET 10 -90 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n"
      "      End Site\n      {\n        OFFSET 0 0 10\n      }\n    }\n  }\n}\n"
      "MOTION\nFrames: 2\nFrame Time: 0.0333333\n"
      "0 0 0 0 0 0  800 90 0 0 0 0  0 0 0  0 0 0\n"
      "0 0 0 0 0 0  850 90 0 0 0 0  0 0 0  0 0 0\n";
  const Clip c = parse_bvh(text, "dummy.bvh");
  const StickTrack t = stick_track({&c.skeleton, &c.motion, all_frames(c.motion), "dummy"}, evenly_spaced_frames(all_frames(c.motion), 2));
  ASSERT_EQ(t.frames.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    double lo = 1e9, hi = -1e9;
    for (std::size_t k = 0; k < t.joints; ++k) {
      lo = std::min(lo, t.points[2 * (i * t.joints + k)]);
      hi = std::max(hi, t.points[2 * (i * t.joints + k)]);
    }
    EXPECT_LT(hi - lo, 0.2) << "pose " << i << ": the floor point at the origin is not drawn 8 m away";
  }
}

TEST(StickView, FindsZUpAndMinusZUpInSkeletonsBuiltSo) {
  // A root that moves along -x with a spine and a head along `up` z, and legs the other way.
  for (const double up : {1.0, -1.0}) {
    RawSkeleton raw;
    raw.name = "zup";
    raw.format = SourceFormat::bvh;
    auto joint = [&](std::string name, std::int32_t parent, Vec3 offset) {
      RawJoint j;
      j.name = std::move(name);
      j.parent = parent;
      j.offset = offset;
      j.convention = RotationConvention::matrix_order;
      raw.joints.push_back(j);
    };
    joint("Hips", -1, {});
    raw.joints[0].dofs = {DofKind::tx, DofKind::ty, DofKind::tz};
    joint("Spine", 0, {0, 0, 0.5 * up});
    joint("Head", 1, {0, 0, 0.4 * up});
    joint("LeftLeg", 0, {0, 0.1, -0.9 * up});
    joint("RightLeg", 0, {0, -0.1, -0.9 * up});
    const Skeleton s = build_skeleton(raw);
    Motion m(50, 3, 1.0 / 30.0);
    for (std::size_t f = 0; f < 50; ++f) m(f, 0) = -0.05 * static_cast<double>(f), m(f, 2) = 0.9 * up;
    const SideView v = choose_side_view(s, range_positions(s, m, all_frames(m)));
    EXPECT_EQ(v.up, (Vec3{0, 0, up}));
    EXPECT_NEAR(v.across.x, -1.0, 1e-9) << "it walks towards -x, which is drawn to the right";
    EXPECT_NEAR(v.height, 1.8, 1e-9);
    EXPECT_NEAR(v.ground, 0.0, 1e-9) << "the feet, at height 0 along the up axis";
    const StickTrack t = stick_track({&s, &m, all_frames(m), "z"}, evenly_spaced_frames(all_frames(m), 2));
    EXPECT_NEAR(t.points[2 * 2 + 1], 0.9 / 1.8 + 0.5, 1e-9) << "the head, a body height up";
  }
}

TEST(StickSvg, OneRowPerMotionWithItsPosesAndEscapedCaptions) {
  const Sample& w = walk();
  const Clip& c = bvh();
  const std::vector<StickClip> clips{{&w.skeleton, &w.motion, {65, 134}, "query <16_15.amc> & \"walk\" frames 66-135"},
                                     {&c.skeleton, &c.motion, {100, 400}, "rank 1, distance 3: 01_01.bvh frames 101-401"},
                                     {&w.skeleton, &w.motion, {0, 2}, "three frames"}};
  StickSvgOptions o;
  o.title = "results for 'walk'";
  const std::string svg = stick_svg(clips, o);
  expect_well_formed(svg);
  EXPECT_EQ(count(svg, "<g class=\"motion\">"), 3u);
  EXPECT_EQ(count(svg, "<g class=\"pose\">"), 5u + 5u + 3u) << "5 poses a row, fewer for a 3-frame range";
  EXPECT_EQ(count(svg, "<path d=\"M"), 13u);
  EXPECT_NE(svg.find("query &lt;16_15.amc&gt; &amp; &quot;walk&quot; frames 66-135"), std::string::npos);
  EXPECT_NE(svg.find("results for &apos;walk&apos;"), std::string::npos);
  EXPECT_NE(svg.find(">frame 66</text>"), std::string::npos);
  EXPECT_NE(svg.find(">frame 135</text>"), std::string::npos);
  // One line (M x y L x y) per bone in each pose, every coordinate inside the picture.
  const std::size_t bones_cmu = skeleton_bones(w.skeleton).size(), bones_bvh = skeleton_bones(c.skeleton).size();
  const std::size_t w_at = svg.find("width=\"") + 7, h_at = svg.find("height=\"") + 8;
  const double width = std::stod(svg.substr(w_at)), height = std::stod(svg.substr(h_at));
  std::size_t pose = 0;
  for (std::size_t at = svg.find("<path d=\""); at != std::string::npos; at = svg.find("<path d=\"", at + 1), ++pose) {
    const std::size_t end = svg.find('"', at + 9);
    std::string d = svg.substr(at + 9, end - at - 9);
    EXPECT_EQ(count(d, "L"), pose >= 5 && pose < 10 ? bones_bvh : bones_cmu) << "pose " << pose;
    for (char& ch : d)
      if (ch == 'M' || ch == 'L') ch = ' ';
    const char* p = d.c_str();
    char* next = nullptr;
    for (int i = 0;; ++i) {
      const double v = std::strtod(p, &next);
      if (next == p) break;
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, i % 2 == 0 ? width : height);
      p = next;
    }
  }
}

TEST(StickSvg, EmptyAndInvalidInputThrow) {
  const Sample& w = walk();
  EXPECT_THROW((void)stick_svg({}), std::invalid_argument);
  const std::vector<StickClip> ok{{&w.skeleton, &w.motion, {0, 10}, "a"}};
  StickSvgOptions o;
  o.poses = 0;
  EXPECT_THROW((void)stick_svg(ok, o), std::invalid_argument);
  const std::vector<StickClip> no_motion{{&w.skeleton, nullptr, {0, 10}, "a"}};
  EXPECT_THROW((void)stick_svg(no_motion), std::invalid_argument);
  const auto frames = static_cast<std::uint32_t>(w.motion.frames());
  const std::vector<StickClip> outside{{&w.skeleton, &w.motion, {frames - 5, frames}, "a"}};
  EXPECT_THROW((void)stick_svg(outside), std::invalid_argument);
  const Clip& c = bvh();
  const std::vector<StickClip> mismatched{{&c.skeleton, &w.motion, {0, 10}, "a"}};
  EXPECT_THROW((void)stick_svg(mismatched), std::invalid_argument);
  const std::uint32_t far[] = {20};
  EXPECT_THROW((void)stick_track(ok[0], far), std::invalid_argument);
  EXPECT_THROW((void)choose_side_view(w.skeleton, {}), std::invalid_argument);
}

/// The d attributes of the <path class="KIND"> elements of doc, in order.
std::vector<std::string> paths_of(const std::string& doc, const std::string& kind) {
  std::vector<std::string> out;
  const std::string open = "<path class=\"" + kind + "\" d=\"";
  for (std::size_t at = doc.find(open); at != std::string::npos; at = doc.find(open, at + 1)) {
    const std::size_t from = at + open.size();
    out.push_back(doc.substr(from, doc.find('"', from) - from));
  }
  return out;
}

TEST(StickOverlay, DrawsTheSecondMotionOverTheFirstAndOnlyWhatDiffersShows) {
  const Sample& w = walk();
  const FrameRange r = all_frames(w.motion);
  // The same motion over itself: every pose's two paths are the same.
  const std::string same = stick_overlay_svg({&w.skeleton, &w.motion, r, "original"}, {&w.skeleton, &w.motion, r, "copy"});
  expect_well_formed(same);
  EXPECT_EQ(count(same, "<g class=\"overlay\">"), 1u);
  EXPECT_EQ(count(same, "<g class=\"pose\">"), 5u);
  EXPECT_EQ(paths_of(same, "under"), paths_of(same, "over"));
  EXPECT_NE(same.find(">copy (blue) over original (grey)</text>"), std::string::npos);

  // The left arm raised: the over paths differ from the under ones, by the arm's bones only.
  Motion raised = w.motion;
  const std::size_t humerus = *w.skeleton.find_joint("lhumerus");
  for (std::size_t d = 0; d < w.skeleton.dof_count(); ++d)
    if (w.skeleton.dof_joint(d) == humerus)
      for (std::size_t f = 0; f < raised.frames(); ++f) raised(f, d) += 60.0;
  StickSvgOptions o;
  o.poses = 8;
  const std::string moved = stick_overlay_svg({&w.skeleton, &w.motion, r, "original"}, {&w.skeleton, &raised, r, "raised"}, o);
  expect_well_formed(moved);
  const auto under = paths_of(moved, "under"), over = paths_of(moved, "over");
  ASSERT_EQ(under.size(), 8u);
  ASSERT_EQ(over.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_NE(under[i], over[i]) << "pose " << i;
    // Same number of bones, most of them (all but the arm's) in the same place.
    EXPECT_EQ(count(under[i], "M"), count(over[i], "M"));
    std::size_t same_bones = 0;
    for (std::size_t at = over[i].find('M'); at != std::string::npos; at = over[i].find('M', at + 1)) {
      const std::string bone = over[i].substr(at, over[i].find('M', at + 1) - at);
      same_bones += under[i].find(bone) != std::string::npos ? 1 : 0;
    }
    EXPECT_GT(same_bones, count(over[i], "M") * 2 / 3) << "pose " << i;
  }

  // Other frames, or no motion: refused.
  const FrameRange half{0, r.last / 2};
  EXPECT_THROW((void)stick_overlay_svg({&w.skeleton, &w.motion, r, "a"}, {&w.skeleton, &w.motion, half, "b"}),
               std::invalid_argument);
  EXPECT_THROW((void)stick_overlay_svg({&w.skeleton, &w.motion, r, "a"}, {&w.skeleton, nullptr, r, "b"}),
               std::invalid_argument);
  o.poses = 0;
  EXPECT_THROW((void)stick_overlay_svg({&w.skeleton, &w.motion, r, "a"}, {&w.skeleton, &w.motion, r, "b"}, o),
               std::invalid_argument);
}

TEST(StickFrames, EvenlySpacedWithBothEnds) {
  EXPECT_EQ(evenly_spaced_frames({10, 50}, 5), (std::vector<std::uint32_t>{10, 20, 30, 40, 50}));
  EXPECT_EQ(evenly_spaced_frames({10, 12}, 5), (std::vector<std::uint32_t>{10, 11, 12}));
  EXPECT_EQ(evenly_spaced_frames({10, 20}, 1), (std::vector<std::uint32_t>{15}));
  EXPECT_TRUE(evenly_spaced_frames({10, 20}, 0).empty());
  EXPECT_EQ(evenly_spaced_frames({7, 7}, 3), (std::vector<std::uint32_t>{7}));
}
