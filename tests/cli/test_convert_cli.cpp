// `deepsig convert` on a foreign BVH rig: a dummy root and constant position channels become
// ASF/AMC, `--onto RIG.bvh` puts the motion back onto the rig with the same forward kinematics,
// and what cannot be converted is one line naming the joint and channel, status 2. The
// Bandai-Namco clips are read from DEEPSIG_DATA (their licence forbids copying them here).
#include "cli/cli_fixtures.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "deepsig/io/bvh.hpp"
#include "deepsig/motion/fk.hpp"

using namespace cli_test;

namespace {

void put(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
}

// A motionless joint_Root above Hips, 6 channels Z-X-Y on every joint, constant position
// channels below Hips (the Bandai-Namco style), 3 frames.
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
    "      End Site\n      {\n        OFFSET 40 0 0\n      }\n    }\n  }\n}\n"
    "MOTION\nFrames: 3\nFrame Time: 0.0333333\n"
    "0 0 0 0 0 -0  0.5 93 -9 89 -5 4.5  15 5e-06 -5e-07 90 85 -90  -2 0 9 10 20 30\n"
    "0 0 0 0 0 0  0.7 93.5 -8 88 -4 5.5  15 5e-06 -5e-07 91 84 -89  -2 0 9 12 18 33\n"
    "0 0 0 0 0 0  0.9 94 -7 87 -3 6.5  15 5e-06 -5e-07 92 83 -88  -2 0 9 14 16 36\n";

/// Largest distance between the world positions of joints 1.. (the dummy root comes back at
/// rest) of two clips on the same rig, and the largest coordinate.
std::pair<double, double> fk_error(const deepsig::Clip& a, const deepsig::Clip& b) {
  EXPECT_EQ(a.motion.frames(), b.motion.frames());
  EXPECT_EQ(a.skeleton.joint_count(), b.skeleton.joint_count());
  const auto pa = deepsig::world_positions(a.skeleton, a.motion);
  const auto pb = deepsig::world_positions(b.skeleton, b.motion);
  const std::size_t n = a.skeleton.joint_count();
  double err = 0.0, scale = 1.0;
  for (std::size_t i = 0; i < pa.size() && i < pb.size(); ++i) {
    scale = (std::max)({scale, std::abs(pa[i].x), std::abs(pa[i].y), std::abs(pa[i].z)});
    if (i % n != 0) err = (std::max)(err, deepsig::norm(pa[i] - pb[i]));
  }
  return {err, scale};
}

TEST(ConvertCli, ForeignRigToAmcAndBackOntoTheRig) {
  const fs::path dir = tmp_dir("convert-foreign");
  put(dir / "rig.bvh", kForeignRig);
  CliResult r = run_cli("convert " + quoted(dir / "rig.bvh") + " " + quoted(dir / "o.amc"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "o.asf"));
  r = run_cli("convert --onto " + quoted(dir / "rig.bvh") + " " + quoted(dir / "o.amc") + " " + quoted(dir / "back.bvh"),
              dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("on the rig of"), std::string::npos) << r.out;
  const deepsig::Clip original = deepsig::read_bvh(dir / "rig.bvh");
  const deepsig::Clip back = deepsig::read_bvh(dir / "back.bvh");
  ASSERT_EQ(back.skeleton.joint_count(), original.skeleton.joint_count());
  EXPECT_EQ(back.skeleton.joint(0).name, "joint_Root");
  const auto [err, scale] = fk_error(original, back);
  EXPECT_LT(err, 1e-9 * scale);
}

TEST(ConvertCli, OntoErrorsAreOneLineWithStatus2) {
  const fs::path dir = tmp_dir("convert-onto-errors");
  put(dir / "rig.bvh", kForeignRig);
  // OUT must be a BVH file.
  CliResult r = run_cli("convert --onto " + quoted(dir / "rig.bvh") + " " + quoted(dir / "rig.bvh") + " " +
                            quoted(dir / "o.amc"),
                        dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("o.amc: error: --onto puts the motion on the BVH rig"), std::string::npos) << r.err;
  EXPECT_EQ(count(r.err, "\n"), 1u) << r.err;
  // A rig whose joint the input lacks: reported at that joint in the rig file.
  std::string other = kForeignRig;
  other.replace(other.find("JOINT Spine"), 11, "JOINT Chest");
  put(dir / "other.bvh", other);
  r = run_cli("convert --onto " + quoted(dir / "other.bvh") + " " + quoted(dir / "rig.bvh") + " " +
                  quoted(dir / "o.bvh"),
              dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("other.bvh:10:5: error: joint 'Chest' of skeleton 'joint_Root' has DOFs but skeleton "
                       "'joint_Root' has no joint of that name"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(count(r.err, "\n"), 1u) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o.bvh"));
  // A position channel below the root that varies: named with the joint and channel, at its
  // CHANNELS line.
  std::string sliding = kForeignRig;
  sliding.replace(sliding.rfind("-2 0 9 14"), 9, "-2 3 9 14");
  put(dir / "sliding.bvh", sliding);
  r = run_cli("convert " + quoted(dir / "sliding.bvh") + " " + quoted(dir / "o.amc"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("sliding.bvh:22:7: error: joint 'UpperLeg_L' of skeleton 'joint_Root': its channel "
                       "Yposition varies (by 3 from frame 1 to frame 3), and ASF allows moving positions only on "
                       "the root"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(count(r.err, "\n"), 1u) << r.err;
}

// Every Bandai-Namco clip: BVH -> AMC -> BVH --onto its own rig reproduces the joint world
// positions. Results on "Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc.".
TEST(ConvertCli, BandaiNamcoRoundTripOntoTheRig) {
  const char* data = std::getenv("DEEPSIG_DATA");
  if (data == nullptr || *data == '\0') GTEST_SKIP() << "DEEPSIG_DATA is not set; the Bandai-Namco clips are not checked";
  const fs::path src = fs::path(data) / "bandai/bvh";
  if (!fs::is_directory(src)) GTEST_SKIP() << src.string() << " does not exist";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(src))
    if (e.path().extension() == ".bvh") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 86u);
  const fs::path dir = tmp_dir("convert-bandai");
  double worst = 0.0, worst_relative = 0.0;
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.string());
    const fs::path amc = dir / (file.stem().string() + ".amc");
    const fs::path back = dir / (file.stem().string() + ".bvh");
    CliResult r = run_cli("convert " + quoted(file) + " " + quoted(amc), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    r = run_cli("convert --onto " + quoted(file) + " " + quoted(amc) + " " + quoted(back), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(r.err, "");
    const auto [err, scale] = fk_error(deepsig::read_bvh(file), deepsig::read_bvh(back));
    EXPECT_LT(err, 1e-6 * scale);
    worst = (std::max)(worst, err);
    worst_relative = (std::max)(worst_relative, err / scale);
  }
  fs::remove_all(dir);  // converted Bandai-Namco data stays out of every kept folder
  std::printf("note: %zu Bandai-Namco clips through AMC and back onto their rig: max FK position error %.3g cm "
              "(relative %.3g)\n",
              files.size(), worst, worst_relative);
}

}  // namespace
