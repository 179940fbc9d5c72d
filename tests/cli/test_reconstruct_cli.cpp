// Drives `deepsig reconstruct` and `deepsig eval reconstruction` end to end on the sample data:
// the repaired clip is written in the input's format, only the repaired channel's non-root DOFs
// change, the donors never come from the clip itself, and the evaluation refuses clips that are
// in the database and reports every method of its table. With DEEPSIG_DATA set, the evaluation
// also runs on held-out clips of the shared CMU corpus against a database of the others.
#include "cli/cli_fixtures.hpp"

#include <deepsig/deepsig.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

using namespace cli_test;
using namespace deepsig;

namespace {

const TrainedSample& trained() {
  static const TrainedSample t = train_sample("reconstruct");
  return t;
}

/// The number after `"key": ` at or after `from` (NaN if absent).
double json_value(const std::string& s, const std::string& key, std::size_t from = 0) {
  const std::string k = "\"" + key + "\": ";
  const std::size_t at = s.find(k, from);
  return at == std::string::npos ? std::nan("") : std::strtod(s.c_str() + at + k.size(), nullptr);
}

const fs::path kCmu = fs::path(DEEPSIG_SAMPLE_DIR) / "cmu";

}  // namespace

TEST(ReconstructCli, RepairsTheLeftArmAndLeavesTheRestAlone) {
  const TrainedSample& t = trained();
  const fs::path out = t.dir / "16_15_fixed.amc";
  const CliResult r = run_cli("reconstruct --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") +
                                  " --channel left_arm -o " + quoted(out) + " --json",
                              t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\"channel\": \"left_arm\", \"method\": \"denoiser\""), std::string::npos) << r.out;
  EXPECT_GE(count(r.out, "\"start_frame\": "), 2u) << r.out;
  EXPECT_EQ(r.out.find("16_15.amc\", \"start_frame\""), std::string::npos) << "a donor from the clip itself:\n" << r.out;
  EXPECT_EQ(count(r.out, "{\"segment\": "), count(r.out, "\"signature\": ") * 3) << "3 donors a piece:\n" << r.out;

  const Skeleton sk = read_asf(kCmu / "asf" / "16.asf");
  const Motion before = read_amc(kCmu / "amc" / "16_15.amc", sk, 1.0 / 120.0);
  const Motion after = read_amc(out, sk, 1.0 / 120.0);
  ASSERT_EQ(after.frames(), before.frames());
  ASSERT_EQ(after.dofs(), before.dofs());
  const LayoutSpec spec = make_layout_spec<CmuLayout>();
  const BoundLayout bound(spec, sk, false);
  std::vector<bool> in_arm(sk.dof_count(), false);
  std::size_t arm_dofs = 0;
  for (const auto d : bound.channel_dofs(0)) {
    if (sk.dof_joint(d) != 0) {
      in_arm[d] = true;
      ++arm_dofs;
    }
  }
  ASSERT_EQ(arm_dofs, 7u);
  double other = 0.0, arm = 0.0;
  for (std::size_t f = 0; f < before.frames(); ++f) {
    for (std::size_t d = 0; d < before.dofs(); ++d) {
      const double diff = std::abs(after(f, d) - before(f, d));
      ASSERT_TRUE(std::isfinite(after(f, d))) << "frame " << f << " DOF " << d;
      if (in_arm[d]) {
        arm += diff;
      } else {
        other = std::max(other, diff);
      }
    }
  }
  EXPECT_LT(other, 1e-4) << "a DOF outside the left arm changed (AMC keeps 6 decimals)";
  arm /= static_cast<double>(before.frames() * arm_dofs);
  EXPECT_GT(arm, 0.5) << "the left arm was not replaced";
  EXPECT_LT(arm, 90.0) << "the repaired left arm is nowhere near a real arm";

  // The masked Hamming search finds the clip's own segments at distance 0 (the database holds
  // 16_15): they must be passed over.
  const fs::path out2 = t.dir / "16_15_hamming.amc";
  const CliResult h = run_cli("reconstruct --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") +
                                  " --channel left_arm --method hamming --donors 1 -o " + quoted(out2) + " --json",
                              t.dir);
  ASSERT_EQ(h.status, 0) << h.err;
  EXPECT_NE(h.out.find("\"method\": \"hamming\""), std::string::npos) << h.out;
  EXPECT_EQ(h.out.find("16_15.amc\", \"start_frame\""), std::string::npos) << "a donor from the clip itself:\n" << h.out;
  EXPECT_EQ(count(h.out, "{\"segment\": "), count(h.out, "\"signature\": ")) << h.out;
  EXPECT_EQ(read_amc(out2, sk, 1.0 / 120.0).frames(), before.frames());

  // Plain text, and the pictures: the repaired clip drawn over the original, and the page.
  const fs::path out3 = t.dir / "16_15_text.amc", strip = t.dir / "fixed.svg", page = t.dir / "fixed.html";
  const CliResult p = run_cli("reconstruct --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") +
                                  " --channel right_leg -o " + quoted(out3) + " --stick " + quoted(strip) + " --html " +
                                  quoted(page),
                              t.dir);
  ASSERT_EQ(p.status, 0) << p.err;
  EXPECT_NE(p.out.find("repaired channel right_leg of "), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("wrote " + out3.string()), std::string::npos) << p.out;
  const std::string svg = slurp(strip);
  EXPECT_EQ(count(svg, "<g class=\"overlay\">"), 1u);
  EXPECT_EQ(count(svg, "<g class=\"pose\">"), 8u);
  EXPECT_EQ(count(svg, "<path class=\"under\""), 8u);
  EXPECT_EQ(count(svg, "<path class=\"over\""), 8u);
  const std::string n = std::to_string(before.frames());
  EXPECT_NE(svg.find(">right_leg repaired (denoiser): 16_15_text.amc frames 1-" + n + " (blue) over original: 16_15.amc frames 1-" +
                     n + " (grey)</text>"),
            std::string::npos)
      << svg.substr(0, 600);
  const std::string html = slurp(page);
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_EQ(count(html, "{\"caption\": "), 2u);
}

TEST(ReconstructCli, MistakesAreOneLineAndWriteNothing) {
  const TrainedSample& t = trained();
  const std::string base = "reconstruct --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc");
  const fs::path out = t.dir / "never.amc";
  // Usage mistakes exit with 1 and the usage after the error line; input that does not fit (a
  // channel the model lacks) exits with 2 and one line.
  struct Case {
    std::string args, message;
    int status;
  };
  const std::vector<Case> cases = {
      {" --channel left_wing -o " + quoted(out), "unknown channel 'left_wing' (the model's channels: left_arm", 2},
      {" --channel left_arm -o " + quoted(t.dir / "never.bvh"), "reconstruct writes the input's format", 1},
      {" --channel left_arm -o " + quoted(t.dir / "never.txt"), "reconstruct writes .amc or .bvh", 1},
      {" --channel left_arm -o " + quoted(out) + " --method magic", "--method must be denoiser or hamming", 1},
      {" -o " + quoted(out), "reconstruct needs --channel NAME", 1},
  };
  for (const Case& c : cases) {
    const CliResult r = run_cli(base + c.args, t.dir);
    EXPECT_EQ(r.status, c.status) << c.args << "\n" << r.err;
    EXPECT_EQ(r.err.rfind("deepsig: error: " + c.message, 0), 0u) << c.args << "\n" << r.err;
    if (c.status == 2) {
      EXPECT_EQ(count(r.err, "\n"), 1u) << r.err;
    }
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(t.dir / "never.bvh"));
}

TEST(ReconstructCli, EvaluationRefusesDatabaseClipsAndReportsEveryMethod) {
  const TrainedSample& t = trained();
  const CliResult in_db = run_cli("eval reconstruction --model " + t.model + " --db " + t.db + " " +
                                      sample("cmu/amc/16_15.amc"),
                                  t.dir);
  EXPECT_EQ(in_db.status, 2) << in_db.err;
  EXPECT_NE(in_db.err.find("is in the database"), std::string::npos) << in_db.err;

  // A database without 16_15 and 16_05: they are held out.
  std::string rest;
  // (append: GCC 12 reports a false -Wrestrict on `" " + sample(...)` here)
  for (const char* f : {"02_01", "02_03", "02_04", "09_06", "14_14", "49_06"}) {
    std::string file = "cmu/amc/";
    file.append(f).append(".amc");
    rest.append(" ").append(sample(file));
  }
  const std::string db = quoted(t.dir / "rest.dsdb");
  CliResult r = run_cli("index --model " + t.model + rest + " -o " + db, t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("eval reconstruction --model " + t.model + " --db " + db + " " + sample("cmu/amc/16_15.amc") + " " +
                  sample("cmu/amc/16_05.amc") + " --json",
              t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(json_value(r.out, "clips"), 2.0) << r.out;
  const std::size_t arm = r.out.find("{\"channel\": \"left_arm\"");
  ASSERT_NE(arm, std::string::npos) << r.out;
  double removed = 0.0, best = 1e9;
  for (const char* m : {"denoiser", "reranked", "hamming", "features", "mean_pose", "removed"}) {
    const std::size_t at = r.out.find("{\"method\": \"" + std::string(m) + "\"", arm);
    ASSERT_NE(at, std::string::npos) << m << "\n" << r.out;
    const double e = json_value(r.out, "error_degrees", at);
    EXPECT_TRUE(std::isfinite(e) && e > 0.0 && e < 180.0) << m << " " << e;
    EXPECT_GT(json_value(r.out, "values", at), 0.0) << m;
    if (std::string(m) == "removed") {
      removed = e;
    } else {
      best = std::min(best, e);
    }
  }
  EXPECT_LT(best, removed) << "every repair is worse than leaving the arm at zero:\n" << r.out;
}

// Every baseline searches every database clip: a copy of the held-out clip, indexed as the
// LAST clip of the database (its first segment id is larger than its segment count), is its
// exact donor, so an exact search repairs the arm to within rounding. (Until session 8
// the Euclidean-features baseline searched only segment ids below each clip's segment count
// and missed the twin.)
TEST(ReconstructCli, EvaluationBaselinesSearchEveryDatabaseClip) {
  const TrainedSample& t = trained();
  const fs::path twin_dir = t.dir / "twin";
  fs::create_directories(twin_dir / "amc");
  fs::create_directories(twin_dir / "asf");
  fs::copy_file(kCmu / "amc" / "16_15.amc", twin_dir / "amc" / "16_99.amc", fs::copy_options::overwrite_existing);
  fs::copy_file(kCmu / "asf" / "16.asf", twin_dir / "asf" / "16.asf", fs::copy_options::overwrite_existing);
  std::string rest;
  for (const char* f : {"02_01", "02_03", "02_04", "09_06", "14_14", "49_06"}) {
    std::string file = "cmu/amc/";
    file.append(f).append(".amc");
    rest.append(" ").append(sample(file));
  }
  rest.append(" ").append(quoted(twin_dir / "amc" / "16_99.amc"));
  const std::string db = quoted(t.dir / "twin.dsdb");
  CliResult r = run_cli("index --model " + t.model + rest + " -o " + db, t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("eval reconstruction --model " + t.model + " --db " + db + " " + sample("cmu/amc/16_15.amc") +
                  " --channel left_arm --donors 1 --json",
              t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::size_t arm = r.out.find("{\"channel\": \"left_arm\"");
  ASSERT_NE(arm, std::string::npos) << r.out;
  // The Euclidean search is exact: the twin's healthy features are at distance 0. (The
  // signature methods of the small sample model tie the twin with other segments.)
  const double e = json_value(r.out, "error_degrees", r.out.find("{\"method\": \"features\"", arm));
  EXPECT_LT(e, 0.01) << "the features baseline did not find the twin clip:\n" << r.out;
  EXPECT_GT(json_value(r.out, "error_degrees", r.out.find("{\"method\": \"removed\"", arm)), 1.0) << r.out;
}

// The shared corpus: every 5th CMU clip (sorted by name) held out, a database of the first 20
// of the others, the left arm only. Skips plainly without DEEPSIG_DATA.
TEST(ReconstructCli, HeldOutCorpusClipsBeatRemovingTheArm) {
  const char* data = std::getenv("DEEPSIG_DATA");
  if (data == nullptr || *data == '\0') GTEST_SKIP() << "DEEPSIG_DATA is not set: the corpus evaluation is skipped";
  const fs::path amc = fs::path(data) / "cmu" / "amc";
  if (!fs::is_directory(amc)) GTEST_SKIP() << amc << " is missing: the corpus evaluation is skipped";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(amc))
    if (e.path().extension() == ".amc" && fs::exists(amc.parent_path() / "asf" / (e.path().stem().string().substr(0, 2) + ".asf")))
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::string held, rest;
  std::size_t n_held = 0, n_rest = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    if ((i + 1) % 5 == 0) {
      if (n_held < 4) {
        held += " " + quoted(files[i]);
        ++n_held;
      }
    } else if (n_rest < 20) {
      rest += " " + quoted(files[i]);
      ++n_rest;
    }
  }
  ASSERT_GE(n_held, 2u);
  const TrainedSample& t = trained();
  const std::string db = quoted(t.dir / "corpus.dsdb");
  CliResult r = run_cli("index --model " + t.model + rest + " -o " + db, t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("eval reconstruction --model " + t.model + " --db " + db + held + " --json", t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::size_t arm = r.out.find("{\"channel\": \"left_arm\"");
  ASSERT_NE(arm, std::string::npos) << r.out;
  const double rbm = json_value(r.out, "error_degrees", r.out.find("\"denoiser\"", arm));
  const double removed = json_value(r.out, "error_degrees", r.out.find("\"removed\"", arm));
  EXPECT_LT(rbm, removed) << r.out;
  std::printf("left arm on %zu held-out corpus clips, database of %zu: top RBM %.2f, removed %.2f degrees\n", n_held,
              n_rest, rbm, removed);
}
