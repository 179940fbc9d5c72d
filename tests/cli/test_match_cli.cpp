// Drives `deepsig match` end to end on the sample data: a clip of the database finds itself first
// at cost 0 with the diagonal pairing of its own segments, --exclude-self finds other clips,
// whole-clip mode spans the whole clip, the JSON carries every key the README promises, and bad
// option combinations exit with the usage status.
#include "cli/cli_fixtures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <unistd.h>

using namespace cli_test;

namespace {

using Trained = TrainedSample;

const Trained& trained() {
  static const Trained t = train_sample("match");
  return t;
}


/// The text of the first results entry (from `{"rank": 1` to the end of its pairs).
std::string first_result(const std::string& json) {
  const std::size_t at = json.find("{\"rank\": 1,");
  if (at == std::string::npos) return {};
  return json.substr(at, json.find("]]}", at) + 3 - at);
}

}  // namespace

TEST(MatchCli, AClipOfTheDatabaseMatchesItselfAlongTheDiagonal) {
  const Trained& t = trained();
  const CliResult r = run_cli("match --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") +
                                  " -k 3 --json",
                              t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::size_t segments = count(r.out, "{\"start_frame\": ");
  ASSERT_GE(segments, 2u) << r.out;  // the query's segments, listed under "segments"
  const std::string best = first_result(r.out);
  EXPECT_NE(best.find("\"cost\": 0,"), std::string::npos) << best;
  EXPECT_NE(best.find("16_15.amc\""), std::string::npos) << best;
  // Its own segments, one to one: [0, f], [1, f+1], ...
  const std::size_t first = static_cast<std::size_t>(std::strtoul(best.c_str() + best.find("\"first_segment\": ") + 17, nullptr, 10));
  std::string diagonal = "\"pairs\": [";
  for (std::size_t i = 0; i < segments; ++i)
    diagonal += (i ? ", [" : "[") + std::to_string(i) + ", " + std::to_string(first + i) + "]";
  EXPECT_NE(best.find(diagonal + "]"), std::string::npos) << best << "\nwanted " << diagonal;
  EXPECT_EQ(count(r.out, "{\"rank\": "), 3u) << r.out;
  for (const char* key : {"\"file\": ", "\"mode\": \"subsequence\"", "\"results\": ", "\"cost\": ", "\"clip\": ",
                          "\"start_frame\": ", "\"end_frame\": ", "\"pairs\": "}) {
    EXPECT_NE(r.out.find(key), std::string::npos) << key;
  }
}

TEST(MatchCli, ExcludeSelfAndWholeClips) {
  const Trained& t = trained();
  const std::string base = "match --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc");
  CliResult r = run_cli(base + " -k 20 --exclude-self --json", t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.find("16_15.amc\", \"start_frame"), std::string::npos) << r.out;
  EXPECT_GE(count(r.out, "{\"rank\": "), 3u) << r.out;
  EXPECT_NE(first_result(r.out).find("\"cost\": "), std::string::npos);
  EXPECT_EQ(first_result(r.out).find("\"cost\": 0,"), std::string::npos) << "another clip at cost 0? " << r.out;

  r = run_cli(base + " --whole --band 2 --json", t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\"mode\": \"whole\""), std::string::npos);
  EXPECT_NE(first_result(r.out).find("\"cost\": 0,"), std::string::npos) << r.out;

  r = run_cli(base, t.dir);  // text
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("rank"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("16_15.amc"), std::string::npos) << r.out;

  r = run_cli(base + " --band 2", t.dir);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("--band applies to --whole"), std::string::npos) << r.err;
  r = run_cli("match --db " + t.db + " " + sample("cmu/amc/16_15.amc"), t.dir);
  EXPECT_EQ(r.status, 1) << r.err;
  r = run_cli(base + " --channels left_arm,nose", t.dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("no channel 'nose'"), std::string::npos) << r.err;
}

TEST(MatchCli, EvalMatchNeedsAnotherTrialWithTheLabel) {
  const Trained& t = trained();
  // The sample ships one labelled exercise trial: no query can be answered from another one.
  const CliResult r = run_cli("eval match --model " + t.model + " --labels " + sample("cmu/labels/mocap6/segments.tsv"), t.dir);
  EXPECT_EQ(r.status, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("found in another trial"), std::string::npos) << r.err;
}

TEST(MatchCli, EvalMatchOnTheSharedExerciseTrials) {
  const char* data = std::getenv("DEEPSIG_DATA");
  if (data == nullptr) GTEST_SKIP() << "DEEPSIG_DATA is not set: the exercise-trial evaluation is skipped";
  const Trained& t = trained();
  const fs::path cmu = fs::path(data) / "cmu";
  const CliResult r = run_cli("eval match --model " + t.model + " --labels " + quoted(cmu / "labels/mocap6/segments.tsv") +
                                  " --asf " + quoted(cmu / "asf/14.asf") + " --query-segments 3 --json",
                              t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  auto accuracy = [&](const std::string& name) {
    const std::string key = "\"name\": \"" + name + "\", \"accuracy\": ";
    const std::size_t at = r.out.find(key);
    return at == std::string::npos ? -1.0 : std::strtod(r.out.c_str() + at + key.size(), nullptr);
  };
  const double deep = accuracy("deep"), dtw = accuracy("dtw"), random = accuracy("random");
  EXPECT_GT(random, 0.0) << r.out;
  EXPECT_LT(random, 0.5) << r.out;
  // Even this 10-epoch model of eight sample clips matches far above chance; DTW too.
  EXPECT_GT(deep, 2 * random) << r.out;
  EXPECT_GT(dtw, 2 * random) << r.out;
  EXPECT_NE(r.out.find("\"queries\": "), std::string::npos) << r.out;
}

TEST(MatchCli, QueryAndCorrelationDrawSvg) {
  const Trained& t = trained();
  const fs::path q = t.dir / "query.svg";
  CliResult r = run_cli("query --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") + " -k 3 --json --svg " +
                            quoted(q),
                        t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::size_t queries = count(r.out, "\"signature\": ");
  const std::string svg = slurp(q);
  ASSERT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_EQ(count(svg, "<g class=\"signature\">"), queries * 4) << "each query and its 3 results";
  EXPECT_EQ(count(svg, "</svg>"), 1u);
  EXPECT_GT(count(svg, "class=\"bit\""), 0u);

  const fs::path m = t.dir / "corr.svg";
  r = run_cli("eval correlation --model " + t.model + " " + sample("cmu/amc") + " --svg " + quoted(m), t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const fs::path& p : {m, t.dir / "corr_dtw.svg"}) {
    const std::string doc = slurp(p);
    ASSERT_FALSE(doc.empty()) << p;
    const std::size_t at = doc.find("<g class=\"matrix\">");
    ASSERT_NE(at, std::string::npos) << p;
    const std::size_t cells = count(doc.substr(at), "<rect");
    const auto side = static_cast<std::size_t>(std::lround(std::sqrt(static_cast<double>(cells))));
    EXPECT_EQ(side * side, cells) << p;  // a square matrix
    EXPECT_GE(side, 20u) << p;           // the sample has 44 automatic segments
  }
}
