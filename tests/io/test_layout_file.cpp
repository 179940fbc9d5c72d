// Tests for io/layout_file.hpp: the layout-file format (keywords, rotations/positions
// shorthands, weights, joints, comments, line ends, BOM), every parse_error with its position,
// the round trip format_layout -> parse_layout for the CMU layout and for a foreign rig, and
// binding a parsed layout to a real BVH skeleton.
#include "deepsig/io/layout_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "deepsig/io/bvh.hpp"
#include "deepsig/motion/cmu_layout.hpp"

using namespace deepsig;

namespace {

std::string layout_error(const std::string& text) {
  try {
    (void)parse_layout(text, "rig.layout");
  } catch (const parse_error& e) {
    return e.what();
  }
  return "";
}

const char* const kRig =
    "# a small rig\n"
    "layout tiny\n"
    "channel arm   # the left arm\n"
    "  rotations UpperArm_L LowerArm_L\n"
    "  dofs Hand_L.rx\n"
    "  joints UpperArm_L LowerArm_L Hand_L\n"
    "\n"
    "channel torso\n"
    "  positions Hips\n"
    "  dofs Hips.rz Hips.rx Hips.ry\n"
    "  weights 0 0 0 1 0.5 2.25\n"
    "  joints Hips Spine\n";

TEST(LayoutFile, KeywordsShorthandsAndDefaults) {
  const LayoutSpec s = parse_layout(kRig, "rig.layout");
  EXPECT_EQ(s.name, "tiny");
  ASSERT_EQ(s.channels.size(), 2u);
  const ChannelSpecRt& arm = s.channels[0];
  EXPECT_EQ(arm.name, "arm");
  ASSERT_EQ(arm.dofs.size(), 7u);
  EXPECT_EQ(arm.dofs[0], (DofSpec{"UpperArm_L", DofKind::rx}));
  EXPECT_EQ(arm.dofs[2], (DofSpec{"UpperArm_L", DofKind::rz}));
  EXPECT_EQ(arm.dofs[3], (DofSpec{"LowerArm_L", DofKind::rx}));
  EXPECT_EQ(arm.dofs[6], (DofSpec{"Hand_L", DofKind::rx}));
  EXPECT_EQ(arm.velocity_weights, std::vector<float>(7, 1.0f));  // rotations default to 1
  EXPECT_EQ(arm.joints, (std::vector<std::string>{"UpperArm_L", "LowerArm_L", "Hand_L"}));
  const ChannelSpecRt& torso = s.channels[1];
  ASSERT_EQ(torso.dofs.size(), 6u);
  EXPECT_EQ(torso.dofs[0], (DofSpec{"Hips", DofKind::tx}));
  EXPECT_EQ(torso.dofs[3], (DofSpec{"Hips", DofKind::rz}));
  EXPECT_EQ(torso.velocity_weights, (std::vector<float>{0, 0, 0, 1, 0.5f, 2.25f}));
  EXPECT_TRUE(s.has_joints());
}

TEST(LayoutFile, TranslationsDefaultToWeightZeroAndJointsAreOptional) {
  const LayoutSpec s = parse_layout("layout a\nchannel c\n positions root\n dofs root.ry\n", "x");
  EXPECT_EQ(s.channels[0].velocity_weights, (std::vector<float>{0, 0, 0, 1}));
  EXPECT_FALSE(s.has_joints());
}

TEST(LayoutFile, LineEndsBomAndBoneNamesWithDots) {
  std::string crlf = kRig;
  std::string cr = kRig;
  for (std::size_t i = crlf.find('\n'); i != std::string::npos; i = crlf.find('\n', i + 2)) crlf.replace(i, 1, "\r\n");
  for (char& c : cr)
    if (c == '\n') c = '\r';
  const LayoutSpec want = parse_layout(kRig, "rig.layout");
  EXPECT_EQ(parse_layout(crlf, "crlf"), want);
  EXPECT_EQ(parse_layout(cr, "cr"), want);
  std::string bom = "\xEF\xBB\xBF";
  bom.append(kRig);  // (append: GCC 12 reports a false -Wrestrict on operator+ here)
  EXPECT_EQ(parse_layout(bom, "bom"), want);
  // A '#' anywhere starts a comment, also inside what would be a token.
  const LayoutSpec commented = parse_layout("layout a#rig\nchannel c\n dofs b.rx#not.rz\n dofs d.ry # e.rz\n", "x");
  EXPECT_EQ(commented.name, "a");
  EXPECT_EQ(commented.channels[0].dofs, (std::vector<DofSpec>{{"b", DofKind::rx}, {"d", DofKind::ry}}));
  const LayoutSpec dotted = parse_layout("layout a\nchannel c\n dofs mixamorig.Left.Arm.rz\n", "x");
  EXPECT_EQ(dotted.channels[0].dofs[0], (DofSpec{"mixamorig.Left.Arm", DofKind::rz}));
}

TEST(LayoutFile, EveryMistakeIsAParseErrorAtItsPlace) {
  EXPECT_EQ(layout_error(""), "rig.layout:1:1: error: expected 'layout NAME' (the file has no layout line)");
  EXPECT_EQ(layout_error("channel a\n"), "rig.layout:1:1: error: expected 'layout NAME' before the first channel");
  EXPECT_EQ(layout_error("layout x\n"), "rig.layout:1:1: error: layout 'x' has no channels");
  EXPECT_EQ(layout_error("layout x\nlayout y\n"), "rig.layout:2:1: error: a second 'layout' line");
  EXPECT_EQ(layout_error("layout\n"), "rig.layout:1:7: error: expected the layout's name after 'layout', found end of line");
  EXPECT_EQ(layout_error("layout x\n  dofs a.rx\n"), "rig.layout:2:3: error: 'dofs' before the first 'channel' line");
  EXPECT_EQ(layout_error("layout x\nchannel c\n  dofs a.rq\n"),
            "rig.layout:3:10: error: unknown DOF kind 'rq' (one of tx ty tz rx ry rz)");
  EXPECT_EQ(layout_error("layout x\nchannel c\n  dofs arx\n"),
            "rig.layout:3:8: error: expected BONE.KIND (for example lhumerus.rx), found 'arx'");
  EXPECT_EQ(layout_error("layout x\nchannel c\n  dofs\n"),
            "rig.layout:3:7: error: expected at least one BONE.KIND after 'dofs', found end of line");
  EXPECT_EQ(layout_error("layout x\nchannel c\n  rotations A\nchannel d\n  dofs B.rx A.ry\n"),
            "rig.layout:5:13: error: DOF A.ry is already in channel 'c' (line 3, column 13)");
  EXPECT_EQ(layout_error("layout x\nchannel c\n  dofs a.rx\nchannel c\n"),
            "rig.layout:4:9: error: a second channel called 'c'");
  EXPECT_EQ(layout_error("layout x\nchannel c\nchannel d\n dofs a.rx\n"),
            "rig.layout:2:1: error: channel 'c' has no DOFs (add a dofs, rotations or positions line)");
  EXPECT_EQ(layout_error("layout x\nchannel c\n rotations a\n weights 1 1\n"),
            "rig.layout:4:2: error: 2 weights for the 3 DOFs of channel 'c'");
  EXPECT_EQ(layout_error("layout x\nchannel c\n dofs a.rx\n weights -1\n"),
            "rig.layout:4:10: error: weight '-1' is negative or too large");
  EXPECT_EQ(layout_error("layout x\nchannel c\n dofs a.rx\n weights nan\n"),
            "rig.layout:4:10: error: a weight 'nan' is not finite");
  EXPECT_EQ(layout_error("layout x\nchannel c\n dofs a.rx\n weights 1\n dofs b.rx\n"),
            "rig.layout:5:7: error: DOFs after the channel's 'weights' line (give weights last)");
  EXPECT_EQ(layout_error("layout x\nchannel c\n dofs a.rx\n joints a a\n"),
            "rig.layout:4:11: error: joint 'a' is listed twice in this channel");
  EXPECT_EQ(layout_error("layout x\nchannel c\n dofs a.rx\n joints a\nchannel d\n dofs b.rx\n"),
            "rig.layout:5:1: error: channel 'd' lists no joints but channel 'c' does (either every channel has a "
            "joints line, for positions features, or none)");
  EXPECT_EQ(layout_error("layout x\nchannel c\n dofs a.rx\n bones a\n"),
            "rig.layout:4:2: error: unknown keyword 'bones' (layout, size, channel, dofs, rotations, positions, weights, "
            "joints)");
  EXPECT_EQ(layout_error("size Head Foot\nlayout x\n"), "rig.layout:1:1: error: expected 'layout NAME' before 'size'");
  EXPECT_EQ(layout_error("layout x\nchannel c\n dofs a.rx\nsize Head Foot\n"),
            "rig.layout:4:1: error: 'size' must come before the channels");
  EXPECT_EQ(layout_error("layout x\nsize Head Foot\nsize Head Toe\n"), "rig.layout:3:1: error: a second 'size' line");
  EXPECT_EQ(layout_error("layout x\nsize Head\n"),
            "rig.layout:2:10: error: expected two joints after 'size' (the ends of the bone chain that measures the "
            "skeleton, for example Head Foot_L), found end of line");
  EXPECT_EQ(layout_error("layout x\nsize Head Head\n"), "rig.layout:2:11: error: 'size' names 'Head' twice");
  EXPECT_EQ(layout_error("layout x\nsize Head Foot Toe\n"), "rig.layout:2:16: error: unexpected 'Toe' at the end of the line");
  EXPECT_EQ(layout_error("layout x y\n"), "rig.layout:1:10: error: unexpected 'y' at the end of the line");
}

TEST(LayoutFile, CmuLayoutRoundTrips) {
  const LayoutSpec cmu = make_layout_spec<CmuLayout>();
  const std::string text = format_layout(cmu);
  EXPECT_EQ(parse_layout(text, "cmu.layout"), cmu) << text;
  // The shorthands are used where they apply, and CMU's non-default weights are written.
  EXPECT_NE(text.find("  rotations root lowerback upperback thorax\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  positions root\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  weights 0.7 0.7 0.7 0.7 0.7 0.4 0.2\n"), std::string::npos) << text;
}

// with_path_channel moves the root's translations (with their weights) and the root joint to a
// new last channel, and refuses what it cannot do.
TEST(LayoutFile, PathChannelMovesTheRootsTranslationsAndJoint) {
  const LayoutSpec s = with_path_channel(parse_layout(kRig, "rig.layout"));
  ASSERT_EQ(s.channels.size(), 3u);
  EXPECT_EQ(s.channels[0], parse_layout(kRig, "rig.layout").channels[0]);
  const ChannelSpecRt& torso = s.channels[1];
  const ChannelSpecRt& path = s.channels[2];
  EXPECT_EQ(path.name, "path");
  ASSERT_EQ(path.dofs.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(path.dofs[i].bone, "Hips");
    EXPECT_EQ(path.dofs[i].kind, static_cast<DofKind>(i));  // tx ty tz
  }
  EXPECT_EQ(path.velocity_weights, (std::vector<float>{0.0f, 0.0f, 0.0f}));
  EXPECT_EQ(path.joints, (std::vector<std::string>{"Hips"}));
  ASSERT_EQ(torso.dofs.size(), 3u);
  EXPECT_EQ(torso.dofs[0].kind, DofKind::rz);
  EXPECT_EQ(torso.velocity_weights, (std::vector<float>{1.0f, 0.5f, 2.25f}));
  EXPECT_EQ(torso.joints, (std::vector<std::string>{"Spine"}));
  EXPECT_EQ(parse_layout(format_layout(s), "again"), s);

  auto message = [](const LayoutSpec& spec, const std::string& name) {
    try {
      (void)with_path_channel(spec, name);
    } catch (const error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message(s, "path"), "with_path_channel: layout 'tiny' already has a channel 'path'");
  EXPECT_EQ(message(s, "trail"),
            "with_path_channel: channel 'path' holds only the root's translations (it is a path channel already)");
  const LayoutSpec still = parse_layout("layout still\nchannel arm\n  rotations A B\n", "still.layout");
  EXPECT_EQ(message(still, "path"), "with_path_channel: layout 'still' has no translation DOF (no root path)");
  const LayoutSpec lone =
      parse_layout("layout lone\nchannel body\n  positions Hips\n  rotations Hips\n  joints Hips\n", "lone.layout");
  EXPECT_EQ(message(lone, "path"), "with_path_channel: channel 'body' would keep no joint without 'Hips'");
}

// examples/layouts/cmu62_path.layout is the built-in CMU layout with its path channel.
TEST(LayoutFile, ShippedCmuPathLayoutIsTheBuiltinWithItsPathChannel) {
  LayoutSpec expect = with_path_channel(make_layout_spec<CmuLayout>());
  expect.name = "cmu62_path";
  const LayoutSpec shipped =
      read_layout_file(std::filesystem::path(DEEPSIG_SAMPLE_DIR) / ".." / "examples/layouts/cmu62_path.layout");
  EXPECT_EQ(shipped, expect) << format_layout(shipped);
  ASSERT_EQ(shipped.channels.size(), 6u);
  EXPECT_EQ(shipped.channels[4].joints, (std::vector<std::string>{"upperback", "thorax", "lowerneck", "head"}));
}

TEST(LayoutFile, ForeignRigRoundTripsAndNamesAreChecked) {
  const LayoutSpec s = parse_layout(kRig, "rig.layout");
  EXPECT_EQ(parse_layout(format_layout(s), "again"), s);
  LayoutSpec bad = s;
  bad.channels[0].joints[0] = "Upper Arm";
  EXPECT_THROW((void)format_layout(bad), error);
  bad = s;
  bad.channels[1].dofs.push_back(bad.channels[1].dofs[0]);  // invalid spec: DOF twice
  bad.channels[1].velocity_weights.push_back(0.0f);
  EXPECT_THROW((void)format_layout(bad), error);
}

// `size A B` (LayoutSpec::size_joints) reads, writes back after the layout line, and binds to
// the skeleton's joints by name like the channels, naming a missing one with its near match.
TEST(LayoutFile, SizeJointsReadWriteAndBind) {
  std::string text = kRig;
  text.replace(text.find("channel arm"), 0, "size Hand_L Spine  # the bone chain that measures the skeleton\n");
  const LayoutSpec s = parse_layout(text, "rig.layout");
  EXPECT_EQ(s.size_joints, (std::vector<std::string>{"Hand_L", "Spine"}));
  const std::string back = format_layout(s);
  EXPECT_NE(back.find("layout tiny\nsize Hand_L Spine\nchannel arm\n"), std::string::npos) << back;
  EXPECT_EQ(parse_layout(back, "again"), s);
  EXPECT_TRUE(parse_layout(kRig, "rig.layout").size_joints.empty());
  EXPECT_EQ(format_layout(parse_layout(kRig, "rig.layout")).find("size"), std::string::npos);
  LayoutSpec bad = s;
  bad.size_joints.pop_back();
  EXPECT_THROW(bad.validate(), error);
  bad.size_joints = {"Spine", "Spine"};
  EXPECT_THROW(bad.validate(), error);
  bad.size_joints = {"Spine", ""};
  EXPECT_THROW(bad.validate(), error);
}

// A parsed layout binds to a BVH skeleton by name, and the binding names every missing bone.
TEST(LayoutFile, BindsToABvhSkeleton) {
  const std::string bvh =
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      " JOINT UpperArm_L\n {\n  OFFSET 1 0 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
      "  JOINT LowerArm_L\n  {\n   OFFSET 1 0 0\n   CHANNELS 3 Zrotation Xrotation Yrotation\n"
      "   JOINT Hand_L\n   {\n    OFFSET 1 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
      "    End Site\n    {\n     OFFSET 1 0 0\n    }\n   }\n  }\n }\n"
      " JOINT Spine\n {\n  OFFSET 0 1 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.033333\n0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n";
  const Clip clip = parse_bvh(bvh, "rig.bvh");
  const LayoutSpec s = parse_layout(kRig, "rig.layout");
  const BoundLayout bound(s, clip.skeleton, true);
  EXPECT_EQ(bound.channel_dofs(0).size(), 7u);
  EXPECT_EQ(bound.channel_joints(1).size(), 2u);
  const LayoutSpec wrong = parse_layout("layout w\nchannel c\n rotations UpperArm_l Elbow\n", "w.layout");
  try {
    const BoundLayout b(wrong, clip.skeleton, false);
    FAIL() << "expected skeleton_error";
  } catch (const skeleton_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("no bone 'UpperArm_l'"), std::string::npos) << m;
    EXPECT_NE(m.find("no bone 'Elbow'"), std::string::npos) << m;
    // Each missing bone once, although all three of its DOFs are missing.
    EXPECT_EQ(m.find("no bone 'Elbow'"), m.rfind("no bone 'Elbow'")) << m;
    EXPECT_NE(m.find("no bone 'UpperArm_l' (the skeleton has 'UpperArm_L')"), std::string::npos) << m;
  }
  LayoutSpec sized = s;
  sized.size_joints = {"hand_l", "Spine"};
  try {
    const BoundLayout b(sized, clip.skeleton, true);
    FAIL() << "expected skeleton_error";
  } catch (const skeleton_error& e) {
    EXPECT_NE(std::string(e.what()).find("no joint 'hand_l' for the size (the skeleton has 'Hand_L')"), std::string::npos)
        << e.what();
  }
  sized.size_joints = {"Hand_L", "Spine"};
  const BoundLayout b(sized, clip.skeleton, true);
  ASSERT_TRUE(b.size_joints().has_value());
  EXPECT_EQ(clip.skeleton.joint((*b.size_joints())[0]).name, "Hand_L");
  EXPECT_EQ(clip.skeleton.joint((*b.size_joints())[1]).name, "Spine");
  EXPECT_FALSE(bound.size_joints().has_value());
  sized.size_joints = {"Hand_L_end", "Spine_end"};  // end sites too, as for channel joints
  const BoundLayout tips(sized, clip.skeleton, false);
  ASSERT_TRUE(tips.size_joints().has_value());
  EXPECT_EQ(clip.skeleton.joint((*tips.size_joints())[0]).name, "Hand_L_end");
}

}  // namespace
