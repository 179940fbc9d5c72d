// Drives `deepsig info --joints`, `deepsig layout` and `--layout FILE` the way a user with
// another rig does: list the rig, write a starter layout (every guess marked), train on it,
// index and query without the flag (the model records the layout), read clips of another rig
// through a layout file for a model trained elsewhere, and one clear line with exit status 2
// for a layout file that is wrong or does not fit. With DEEPSIG_DATA set, the Bandai-Namco rig.
#include "cli/cli_fixtures.hpp"

#include <cstdlib>
#include <string>

using namespace cli_test;

namespace {

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

TEST(LayoutCli, InfoJointsListsTheRig) {
  const fs::path dir = tmp_dir("layout-joints");
  const CliResult r = run_cli("info --joints " + sample("cmu/bvh/01_01.bvh"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("skeleton Hips, 38 joints, 96 DOFs per frame"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  Hips                     tx ty tz rz ry rx       rotation order ZYX"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("      LeftLeg"), std::string::npos) << r.out;  // indented by depth
  EXPECT_NE(r.out.find("(end site)"), std::string::npos) << r.out;
  const CliResult j = run_cli("info --joints --json " + sample("cmu/bvh/01_01.bvh"), dir);
  ASSERT_EQ(j.status, 0) << j.err;
  EXPECT_NE(j.out.find("{\"name\": \"Hips\", \"parent\": null, \"end_site\": false, \"dofs\": \"tx ty tz rz ry rx\", "
                       "\"rotation_order\": \"ZYX\"}"),
            std::string::npos)
      << j.out;
  EXPECT_EQ(count(j.out, "\"name\": "), 38u);
}

// deepsig layout -> train --layout -> index -> query, on the sample's CMU BVH rig (which the
// built-in CMU layout, written for the ASF bone names, does not fit).
TEST(LayoutCli, StarterLayoutTrainsIndexesAndQueries) {
  const fs::path dir = tmp_dir("layout-train");
  const std::string rig = quoted(dir / "rig.layout");
  CliResult r = run_cli("layout " + sample("cmu/bvh/01_01.bvh") + " --name cgspeed -o " + rig, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string text = slurp(dir / "rig.layout");
  EXPECT_NE(text.find("# guess: LeftForeArm is the left forearm (from 'forearm' and 'Left')"), std::string::npos) << text;
  EXPECT_NE(text.find("# guess: Hips is the root"), std::string::npos) << text;
  EXPECT_NE(text.find("channel left_arm\n  rotations LeftArm LeftForeArm LeftHand\n  joints LeftArm LeftForeArm LeftHand "
                      "LeftFingerBase\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("channel right_leg\n  rotations RightUpLeg RightLeg\n"), std::string::npos) << text;
  // A T-pose stands upright: its height is the size, no size line. So for the 3ds Max BVH rig
  // and a CMU ASF skeleton.
  EXPECT_EQ(text.find("\nsize "), std::string::npos) << text;
  for (const char* upright : {"cmu/bvh/131_01.bvh", "cmu/asf/16.asf"}) {
    const CliResult u = run_cli("layout " + sample(upright), dir);
    ASSERT_EQ(u.status, 0) << upright << "\n" << u.err;
    EXPECT_NE(u.out.find("\nchannel left_arm\n"), std::string::npos) << u.out;
    EXPECT_EQ(u.out.find("\nsize "), std::string::npos) << upright << "\n" << u.out;
  }
  const std::string model = quoted(dir / "rig.dsm"), db = quoted(dir / "rig.dsdb");
  // 131_01.bvh is another rig (3ds Max names): train on 01_01.bvh only.
  r = run_cli("train " + sample("cmu/bvh/01_01.bvh") + " --layout " + rig + " --epochs 10 --finetune 2 -o " + model, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("wrote "), std::string::npos) << r.err;
  r = run_cli("info " + model, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("layout cgspeed: left_arm (9 DOFs, 4 joints), right_arm (9 DOFs, 4 joints), left_leg (6 DOFs, 4 joints)"),
            std::string::npos)
      << r.out;
  r = run_cli("index --model " + model + " " + sample("cmu/bvh/01_01.bvh") + " -o " + db, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("query --db " + db + " --model " + model + " " + sample("cmu/bvh/01_01.bvh") + " --frames 1:60 --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("01_01.bvh"), std::string::npos) << r.out;
  // The other sample rig's starter layout recognises its 3ds Max names.
  r = run_cli("layout " + sample("cmu/bvh/131_01.bvh"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("# guess: LeftShoulder is the left upper arm (from 'shoulder' and 'Left', below the collar LeftCollar)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("channel left_leg\n  rotations LeftHip LeftKnee\n"), std::string::npos) << r.out;
}

// --path-channel: the root's translations and trajectory become a sixth channel, 'path'; the
// model trained on it has 192-bit signatures and queries weigh the path on its own.
TEST(LayoutCli, PathChannelIsASixthChannel) {
  const fs::path dir = tmp_dir("layout-path");
  const std::string rig = quoted(dir / "rig.layout");
  CliResult r = run_cli("layout " + sample("cmu/bvh/01_01.bvh") + " --name cgspeed --path-channel -o " + rig, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("layout cgspeed, 6 channels (16 guesses to check)"), std::string::npos) << r.err;
  const std::string text = slurp(dir / "rig.layout");
  EXPECT_NE(text.find("channel torso\n  rotations Hips LowerBack Spine Spine1\n  joints LowerBack Spine Spine1 Neck Head\n"
                      "channel path\n  positions Hips\n  joints Hips\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("# path: the root's translations and trajectory are their own channel"), std::string::npos) << text;
  const std::string model = quoted(dir / "rig.dsm"), db = quoted(dir / "rig.dsdb");
  r = run_cli("train " + sample("cmu/bvh/01_01.bvh") + " --layout " + rig + " --epochs 5 --finetune 1 -o " + model, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("(192-bit signatures)"), std::string::npos) << r.err;
  r = run_cli("index --model " + model + " " + sample("cmu/bvh/01_01.bvh") + " -o " + db, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("query --db " + db + " --model " + model + " " + sample("cmu/bvh/01_01.bvh") +
                  " --frames 1:60 --channels path --json",
              dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("01_01.bvh"), std::string::npos) << r.out;
  // The path is the root's own: a repair keeps it, so repairing that channel is an error.
  r = run_cli("reconstruct --db " + db + " --model " + model + " " + sample("cmu/bvh/01_01.bvh") + " --channel path -o " +
                  quoted(dir / "repaired.bvh"),
              dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("channel 'path' holds only the root's DOFs (Hips), which a repair keeps as the clip's own "
                       "position and heading: nothing to repair"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "repaired.bvh"));
  // The --cpp struct has the six channels too.
  r = run_cli("layout " + sample("cmu/bvh/01_01.bvh") + " --name cgspeed --path-channel --cpp", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("{\"torso\", 12}, {\"path\", 3}, }});"), std::string::npos) << r.out;
}

TEST(LayoutCli, ALayoutThatDoesNotFitIsOneLine) {
  const TrainedSample t = train_sample("layout-fit");
  const fs::path dir = t.dir;
  const std::string rig = quoted(dir / "rig.layout");
  ASSERT_EQ(run_cli("layout " + sample("cmu/bvh/01_01.bvh") + " -o " + rig, dir).status, 0);
  // The CMU-trained positions model has 5 torso joints; this rig's starter layout lists 6.
  CliResult r = run_cli("query --db " + t.db + " --model " + t.model + " --layout " + rig + " " +
                            sample("cmu/bvh/01_01.bvh") + " --frames 1:60",
                        dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("rig.layout: channel 'torso' has 6 joints, but the model's channel 'torso' has 5 (900 against 750 "
                       "inputs)"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(count(r.err, "\n"), 1u) << r.err;
  // Edited to the model's shape (drop LowerBack from the joints), the same clip is encoded.
  std::string text = slurp(dir / "rig.layout");
  const std::size_t at = text.find("joints Hips LowerBack ");
  ASSERT_NE(at, std::string::npos) << text;
  text.replace(at, 22, "joints Hips ");
  {
    std::ofstream(dir / "fit.layout", std::ios::binary) << text;
  }
  r = run_cli("query --db " + t.db + " --model " + t.model + " --layout " + quoted(dir / "fit.layout") + " " +
                  sample("cmu/bvh/01_01.bvh") + " --frames 1:60 --json",
              dir);
  EXPECT_EQ(r.status, 0) << r.err;
  // A broken layout file: file:line:col, exit 2.
  {
    std::ofstream(dir / "bad.layout", std::ios::binary) << "layout x\nchannel a\n  dofs Hips.rw\n";
  }
  r = run_cli("train " + sample("cmu/bvh") + " --layout " + quoted(dir / "bad.layout") + " -o " + quoted(dir / "x.dsm"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("bad.layout:3:13: error: unknown DOF kind 'rw' (one of tx ty tz rx ry rz)"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "x.dsm"));
}

// A rig whose rest pose lies along its bones' x axes, as Bandai-Namco's does
// (tests/data/lying_rig.bvh, written for this test: Hips with the Unity-style joints below it,
// every bone along x, 60 frames of made-up motion). Its rest-pose height (94.19, the reach) is
// not its size: the starter layout measures it by the chain from the head to the left foot,
// the model records that, and info says so.
TEST(LayoutCli, ARestPoseLyingFlatIsMeasuredByABoneChain) {
  const fs::path dir = tmp_dir("layout-lying");
  const std::string rig = quoted(fs::path(DEEPSIG_TEST_DATA_DIR) / "lying_rig.bvh");
  const std::string layout = quoted(dir / "lying.layout"), model = quoted(dir / "lying.dsm");
  CliResult r = run_cli("layout " + rig + " --name lying -o " + layout, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string text = slurp(dir / "lying.layout");
  EXPECT_NE(text.find("# guess: the rest pose does not stand upright: the rest pose's height (94.19) is less than 0.9 of "
                      "the bone chain Head to Foot_L (133.3), so the size is that chain (the size line)\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("\nlayout lying\nsize Head Foot_L\nchannel left_arm\n"), std::string::npos) << text;
  r = run_cli("train " + rig + " --layout " + layout + " --segments windows:20:5 --epochs 2 --finetune 1 -o " + model, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("info " + model, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("features positions x 50 frames (size: rest-pose bone chain Head to Foot_L);"), std::string::npos)
      << r.out;
  r = run_cli("info " + model + " --json", dir);
  EXPECT_NE(r.out.find("\"size_joints\": [\"Head\", \"Foot_L\"]"), std::string::npos) << r.out;
  // A size joint the rig lacks is named with its near match, like a channel's bone.
  std::string wrong = text;
  wrong.replace(wrong.find("size Head Foot_L"), 16, "size head Foot_L");
  std::ofstream(dir / "wrong.layout", std::ios::binary) << wrong;
  r = run_cli("train " + rig + " --layout " + quoted(dir / "wrong.layout") + " --segments windows:20:5 --epochs 2 -o " +
                  quoted(dir / "wrong.dsm"),
              dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("no joint 'head' for the size (the skeleton has 'Head')"), std::string::npos) << r.err;
}

// The Bandai-Namco rig (DEEPSIG_DATA): the starter layout needs no edits, names its 16 guesses
// (15 joints and the size), binds, and gives the CMU layout's positions shape (4, 4, 4, 4, 5
// joints).
TEST(LayoutCli, BandaiRigNeedsNoEdits) {
  const char* data = std::getenv("DEEPSIG_DATA");
  if (data == nullptr || *data == '\0') GTEST_SKIP() << "DEEPSIG_DATA is not set (the Bandai clips are in ../shared/data)";
  const fs::path clip = fs::path(data) / "bandai" / "bvh" / "dataset-1_walk_normal_001.bvh";
  if (!fs::exists(clip)) GTEST_SKIP() << clip << " not found";
  const fs::path dir = tmp_dir("layout-bandai");
  const CliResult r = run_cli("layout " + quoted(clip) + " --name bandai22", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(count(r.out, "# guess: "), 16u) << r.out;
  // Its rest pose lies along the bones' x axes: the size is the chain from the head to the left foot.
  EXPECT_NE(r.out.find("# guess: the rest pose does not stand upright: the rest pose's height (94.24) is less than 0.9 of "
                       "the bone chain Head to Foot_L (134.5), so the size is that chain (the size line)\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("\nlayout bandai22\nsize Head Foot_L\nchannel left_arm\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("# guess: Hips is the root (the first joint whose position channels move)"), std::string::npos)
      << r.out;  // not the all-zero joint_Root above it
  EXPECT_NE(r.out.find("channel left_arm\n  rotations UpperArm_L LowerArm_L Hand_L\n  joints UpperArm_L LowerArm_L Hand_L "
                       "Hand_L_end\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("channel left_leg\n  rotations UpperLeg_L LowerLeg_L\n  joints UpperLeg_L LowerLeg_L Foot_L Toes_L\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("channel torso\n  positions Hips\n  rotations Hips Spine Chest\n  joints Hips Spine Chest Neck Head\n"),
            std::string::npos)
      << r.out;
  const CliResult cpp = run_cli("layout " + quoted(clip) + " --name bandai22 --cpp", dir);
  ASSERT_EQ(cpp.status, 0) << cpp.err;
  EXPECT_NE(cpp.out.find("struct bandai22_layout {"), std::string::npos) << cpp.out;
  EXPECT_NE(cpp.out.find("{\"UpperArm_L\", deepsig::DofKind::rx},"), std::string::npos) << cpp.out;
  EXPECT_NE(cpp.out.find("  static constexpr std::array<std::string_view, 2> size_joints{{\"Head\", \"Foot_L\"}};\n"),
            std::string::npos)
      << cpp.out;
}

}  // namespace
