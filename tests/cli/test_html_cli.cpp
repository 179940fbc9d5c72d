// Drives `deepsig query --html/--stick` and `deepsig match --html` end to end on the sample data:
// the page has a section per query segment with the query and its k results as panels (captioned
// with rank, distance or cost, clip and 1-based frames), the strip a row per motion, and a
// database clip that cannot be read any more (deleted, damaged, or shorter than when indexed) is
// one "deepsig: error:" line, exit status 2, and no file written.
#include "cli/cli_fixtures.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

using namespace cli_test;

namespace {

const TrainedSample& trained() {
  static const TrainedSample t = train_sample("html");
  return t;
}

std::size_t lines(const std::string& s) { return count(s, "\n"); }

}  // namespace

TEST(HtmlCli, QueryPageAndStripShowTheQueryAndItsResults) {
  const TrainedSample& t = trained();
  const fs::path page = t.dir / "query.html", strip = t.dir / "query.svg";
  CliResult r = run_cli("query --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") +
                            " --frames 66:135 -k 3 --html " + quoted(page) + " --stick " + quoted(strip),
                        t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("rank"), std::string::npos) << "the results are printed as without --html";
  const std::string html = slurp(page);
  ASSERT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u) << html.substr(0, 200);
  EXPECT_EQ(count(html, "{\"heading\": \"query 16_15.amc frames 66-135 (segment 1 of 1)\""), 1u);
  EXPECT_EQ(count(html, "{\"caption\": "), 4u) << "the query and 3 results";
  EXPECT_NE(html.find("{\"caption\": \"query: 16_15.amc frames 66-135\", \"first\": 66, \"last\": 135"), std::string::npos);
  // Segment 66-135 is in the database (the sample was indexed with automatic segments): itself.
  EXPECT_NE(html.find("{\"caption\": \"rank 1, distance 0: 16_15.amc frames 66-135\""), std::string::npos) << r.out;
  EXPECT_NE(html.find("{\"caption\": \"rank 3, distance "), std::string::npos);
  EXPECT_EQ(html.find("http"), std::string::npos);
  EXPECT_NE(r.err.find("wrote " + page.string() + " (4 panels)"), std::string::npos) << r.err;

  const std::string svg = slurp(strip);
  ASSERT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_EQ(count(svg, "<g class=\"motion\">"), 4u);
  EXPECT_EQ(count(svg, "<g class=\"pose\">"), 20u) << "5 poses a row";
  EXPECT_NE(svg.find(">query: 16_15.amc frames 66-135</text>"), std::string::npos);
  EXPECT_EQ(count(svg, "</svg>"), 1u);
}

TEST(HtmlCli, QueryPageHasASectionPerSegment) {
  const TrainedSample& t = trained();
  const fs::path page = t.dir / "all.html";
  const CliResult r = run_cli("query --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") +
                                  " -k 2 --json --html " + quoted(page),
                              t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::size_t segments = count(r.out, "\"signature\": ");
  ASSERT_GE(segments, 2u) << r.out;
  const std::string html = slurp(page);
  EXPECT_EQ(count(html, "{\"heading\": "), segments);
  EXPECT_EQ(count(html, "{\"caption\": \"query: "), segments);
  EXPECT_EQ(count(html, "{\"caption\": "), 3 * segments);
  EXPECT_EQ(r.out.rfind("{\"file\": ", 0), 0u) << "stdout is still only the JSON";
}

TEST(HtmlCli, MatchPageShowsTheQueryClipAndTheMatchedRuns) {
  const TrainedSample& t = trained();
  const fs::path page = t.dir / "match.html";
  const CliResult r = run_cli("match --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") +
                                  " -k 3 --json --html " + quoted(page),
                              t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string html = slurp(page);
  ASSERT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_EQ(count(html, "{\"heading\": \"match 16_15.amc frames 1-471 ("), 1u);
  EXPECT_EQ(count(html, "{\"caption\": "), 1u + count(r.out, "{\"rank\": "));
  EXPECT_EQ(count(r.out, "{\"rank\": "), 3u);
  EXPECT_NE(html.find("{\"caption\": \"query: 16_15.amc frames 1-471\", \"first\": 1, \"last\": 471"), std::string::npos);
  EXPECT_NE(html.find("{\"caption\": \"rank 1, cost 0: 16_15.amc frames 1-471\""), std::string::npos);
  EXPECT_NE(r.err.find("(4 panels)"), std::string::npos) << r.err;
}

TEST(HtmlCli, ADatabaseClipThatCannotBeReadIsOneErrorLine) {
  const TrainedSample& t = trained();
  // A database of copies of two sample clips (the ASFs in a sibling asf/ folder, as shipped).
  const fs::path dir = tmp_dir("html-broken-" + std::to_string(::getpid()));
  fs::create_directories(dir / "amc");
  fs::create_directories(dir / "asf");
  const fs::path cmu = fs::path(DEEPSIG_SAMPLE_DIR) / "cmu";
  fs::copy_file(cmu / "amc" / "16_15.amc", dir / "amc" / "16_15.amc");
  fs::copy_file(cmu / "amc" / "02_01.amc", dir / "amc" / "02_01.amc");
  fs::copy_file(cmu / "asf" / "16.asf", dir / "asf" / "16.asf");
  fs::copy_file(cmu / "asf" / "02.asf", dir / "asf" / "02.asf");
  const std::string db = quoted(dir / "copies.dsdb");
  CliResult r = run_cli("index --model " + t.model + " " + quoted(dir / "amc") + " -o " + db, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const fs::path page = dir / "page.html", strip = dir / "strip.svg";
  const std::string query = "query --db " + db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") +
                            " --frames 66:135 -k 2 --html " + quoted(page) + " --stick " + quoted(strip);
  const std::string match = "match --db " + db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") + " -k 2 --html " +
                            quoted(page);
  r = run_cli(query, dir);
  ASSERT_EQ(r.status, 0) << r.err;  // readable: fine
  fs::remove(page);
  fs::remove(strip);

  auto expect_one_error = [&](const std::string& args, const std::string& what) {
    const CliResult e = run_cli(args, dir);
    EXPECT_EQ(e.status, 2) << what << ": " << e.err;
    EXPECT_EQ(e.err.rfind("deepsig: error: cannot draw the results: ", 0), 0u) << what << ": " << e.err;
    EXPECT_EQ(lines(e.err), 1u) << what << ": " << e.err;
    EXPECT_NE(e.err.find("16_15.amc"), std::string::npos) << what << ": " << e.err;
    EXPECT_TRUE(e.out.empty()) << what << ": nothing printed before the error, got " << e.out;
    EXPECT_FALSE(fs::exists(page)) << what;
    EXPECT_FALSE(fs::exists(strip)) << what;
  };
  // The query's best result is the copy of 16_15.amc; then it is deleted, damaged, shortened.
  fs::remove(dir / "amc" / "16_15.amc");
  expect_one_error(query, "deleted (query)");
  expect_one_error(match, "deleted (match)");
  {
    std::ofstream out(dir / "amc" / "16_15.amc", std::ios::binary);
    out << ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2 3 x\nnot a bone\n";
  }
  expect_one_error(query, "damaged (query)");
  expect_one_error(match, "damaged (match)");
  {
    const std::string full = slurp(cmu / "amc" / "16_15.amc");
    std::ofstream out(dir / "amc" / "16_15.amc", std::ios::binary);
    out << full.substr(0, full.find("\n200\n") + 1);  // frames 1-199 of 471
  }
  expect_one_error(query, "shortened (query)");
  expect_one_error(match, "shortened (match)");
}
