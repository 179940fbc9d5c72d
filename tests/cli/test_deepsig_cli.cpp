// Drives the `deepsig` example program the way a user does, on the sample data in data/.
#include "cli/cli_fixtures.hpp"

using namespace cli_test;

TEST(Cli, InfoFindsTheAsfAndReportsTheClip) {
  const auto dir = tmp_dir("info");
  const CliResult r = run_cli("info " + sample("cmu/amc/02_01.amc"), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("amc, 343 frames at 120 fps (2.86 s), 31 bones, 62 DOFs"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("02.asf"), std::string::npos) << r.out;
}

TEST(Cli, InfoJsonHasTheDocumentedKeys) {
  const auto dir = tmp_dir("json");
  const CliResult r = run_cli("info --json " + sample("cmu/amc/02_01.amc") + " " + sample("cmu/bvh/01_01.bvh") + " " +
                        sample("hdm05/amc/HDM_bd_squat1Reps_001_120.amc"),
                    dir);
  EXPECT_EQ(r.status, 0) << r.err;
  ASSERT_FALSE(r.out.empty());
  EXPECT_EQ(r.out.front(), '[');
  EXPECT_NE(r.out.find("\"format\": \"amc\", \"frames\": 343, \"fps\": 120, \"bones\": 31, \"dofs\": 62"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("\"format\": \"bvh\", \"frames\": 2752, \"fps\": 120"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("HDM_bd.asf"), std::string::npos) << r.out;
  for (const char* key : {"\"file\"", "\"format\"", "\"frames\"", "\"fps\"", "\"bones\"", "\"dofs\""}) {
    EXPECT_NE(r.out.find(key), std::string::npos) << key;
  }
}

TEST(Cli, BadFileReportsPositionKeepsGoingAndExitsTwo) {
  const auto dir = tmp_dir("bad");
  {
    std::ofstream bad(dir / "bad.bvh", std::ios::binary);
    bad << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 5 Xposition Yposition Zposition Zrotation Yrotation\n}\n";
  }
  const CliResult r = run_cli("info " + quoted(dir / "bad.bvh") + " " + sample("cmu/amc/09_06.amc"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("bad.bvh:5:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(": error: "), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("09_06.amc: amc, 141 frames"), std::string::npos) << r.out;
}

TEST(Cli, ConvertAmcToBvhAndBack) {
  const auto dir = tmp_dir("convert");
  const std::string bvh = quoted(dir / "02_01.bvh");
  const std::string amc = quoted(dir / "02_01_back.amc");
  CliResult r = run_cli("convert " + sample("cmu/amc/02_01.amc") + " " + bvh, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("convert " + bvh + " " + amc, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "02_01_back.asf"));
  r = run_cli("info " + bvh + " " + amc, dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("02_01.bvh: bvh, 343 frames at 120 fps"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("02_01_back.amc: amc, 343 frames at 120 fps"), std::string::npos) << r.out;
}

TEST(Cli, ConvertBvhBackOntoTheOriginalAsf) {
  const auto dir = tmp_dir("back");
  const std::string bvh = quoted(dir / "16_15.bvh");
  const std::string amc = quoted(dir / "16_15.amc");
  CliResult r = run_cli("convert " + sample("cmu/amc/16_15.amc") + " " + bvh, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("convert --asf " + sample("cmu/asf/16.asf") + " " + bvh + " " + amc, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  r = run_cli("info " + amc, dir);
  EXPECT_NE(r.out.find("16_15.amc: amc, 471 frames at 120 fps (3.92 s), 31 bones, 62 DOFs"), std::string::npos) << r.out;
}

TEST(Cli, UsageErrorsExitOne) {
  const auto dir = tmp_dir("usage");
  EXPECT_EQ(run_cli("", dir).status, 1);
  EXPECT_EQ(run_cli("frobnicate x", dir).status, 1);
  EXPECT_EQ(run_cli("info --fps -3 x.amc", dir).status, 1);
}
