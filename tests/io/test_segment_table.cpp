// Tests for io/segment_table.hpp: rows and 1-based -> 0-based frames, column order and extra
// columns, real-file quirks (CRLF, CR, BOM, blank lines, blanks around fields), whole-clip
// tables, file-column mapping options, every parse_error with its exact message and position,
// check_range, the fixtures in tests/data/segments against the repo's sample clips, and the
// corpus tables (CMU mocap6 and HDM05, DEEPSIG_DATA) resolving to existing clips.
#include "deepsig/io/segment_table.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "deepsig/io/amc.hpp"
#include "deepsig/io/asf.hpp"
#include "io/io_fixtures.hpp"

namespace fs = std::filesystem;
using namespace deepsig;

namespace {

const fs::path kBase = "/clips";

/// The message parse_segment_table throws for `text`, or "" if it does not throw.
std::string table_error(const std::string& text, const SegmentTableOptions& o = {}) {
  try {
    (void)parse_segment_table(text, "t.tsv", kBase, o);
  } catch (const parse_error& e) {
    return e.what();
  }
  return "";
}

TEST(SegmentTable, RowsWithZeroBasedFrames) {
  const std::string text =
      "file\tstart_frame\tend_frame\tlabel\n"
      "a.amc\t1\t120\twalk\n"
      "sub/b.amc\t5\t5\tjump high\n";
  const std::vector<SegmentRow> rows = parse_segment_table(text, "t.tsv", kBase);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].file, fs::path("/clips/a.amc"));
  EXPECT_EQ(rows[0].first, 0u);
  EXPECT_EQ(rows[0].last, 119u);
  EXPECT_EQ(rows[0].label, "walk");
  EXPECT_EQ(rows[0].line, 2u);
  EXPECT_FALSE(rows[0].whole_clip);
  EXPECT_EQ(rows[1].file, fs::path("/clips/sub/b.amc"));
  EXPECT_EQ(rows[1].first, 4u);
  EXPECT_EQ(rows[1].last, 4u);
  EXPECT_EQ(rows[1].label, "jump high");
  EXPECT_EQ(rows[1].line, 3u);
  EXPECT_TRUE(parse_segment_table("file\tstart_frame\tend_frame\n", "t.tsv", kBase).empty());
}

TEST(SegmentTable, AnyColumnOrderExtraColumnsAndNoLabel) {
  const std::string text =
      "end_frame\tnotes\tfile\tstart_frame\n"
      "30\tanything here\t../x/a.amc\t10\n"
      "40\t\t/abs/b.amc\t31\n";
  const std::vector<SegmentRow> rows = parse_segment_table(text, "t.tsv", kBase);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].file, fs::path("/x/a.amc"));  // normalized
  EXPECT_EQ(rows[0].first, 9u);
  EXPECT_EQ(rows[0].last, 29u);
  EXPECT_EQ(rows[0].label, "");
  EXPECT_EQ(rows[1].file, fs::path("/abs/b.amc"));  // absolute: not joined to the base
}

TEST(SegmentTable, RealFileQuirks) {
  const std::string lf =
      "file\tstart_frame\tend_frame\tlabel\n"
      "\n"
      " a.amc \t 1\t10 \t walk \n"
      "  \t \n"
      "b.amc\t2\t3\t\n"
      "\n"
      "\n";
  for (const char* mode : {"lf", "crlf", "cr", "mixed"}) {
    for (const bool bom : {false, true}) {
      const std::string body = std::string(mode) == "lf" ? lf : io_test::with_line_ends(lf, mode);
      const std::string text = (bom ? "\xEF\xBB\xBF" : "") + body;
      const std::vector<SegmentRow> rows = parse_segment_table(text, "t.tsv", kBase);
      ASSERT_EQ(rows.size(), 2u) << mode;
      EXPECT_EQ(rows[0].file, fs::path("/clips/a.amc")) << mode;
      EXPECT_EQ(rows[0].label, "walk") << mode;
      EXPECT_EQ(rows[0].line, 3u) << mode;
      EXPECT_EQ(rows[1].first, 1u) << mode;
      EXPECT_EQ(rows[1].last, 2u) << mode;
      EXPECT_EQ(rows[1].label, "") << mode;
      EXPECT_EQ(rows[1].line, 5u) << mode;
    }
  }
  // Blank lines before the header are skipped too.
  EXPECT_EQ(parse_segment_table("\n\nfile\n/a.amc\n", "t.tsv", kBase).size(), 1u);
}

TEST(SegmentTable, WholeClipTables) {
  const std::string text =
      "file\tclass\tactor\n"
      "amc/HDM_bd_kick_001_120.amc\tkick\tbd\n";
  SegmentTableOptions o;
  o.label_column = "class";
  const std::vector<SegmentRow> rows = parse_segment_table(text, "labels.tsv", "/hdm05", o);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_TRUE(rows[0].whole_clip);
  EXPECT_EQ(rows[0].label, "kick");
  EXPECT_EQ(rows[0].file, fs::path("/hdm05/amc/HDM_bd_kick_001_120.amc"));
  EXPECT_EQ(check_range(rows[0], 250), (FrameRange{0, 249}));
}

TEST(SegmentTable, FileColumnMapping) {
  const std::string text =
      "trial\tsegment\tstart_frame\tend_frame\tnum_frames\tlabel_id\tlabel\n"
      "13_29\t1\t1\t468\t468\t1\tJumpJack\n";
  SegmentTableOptions o;
  o.file_column = "trial";
  o.file_prefix = "../../amc/";
  o.file_suffix = ".amc";
  const std::vector<SegmentRow> rows = parse_segment_table(text, "segments.tsv", "/cmu/labels/mocap6", o);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].file, fs::path("/cmu/amc/13_29.amc"));
  EXPECT_EQ(rows[0].last, 467u);
  EXPECT_EQ(rows[0].label, "JumpJack");
}

TEST(SegmentTable, ErrorMessages) {
  const std::string h = "file\tstart_frame\tend_frame\tlabel\n";
  EXPECT_EQ(table_error(""), "t.tsv:1:1: error: empty segment table: expected a header line");
  EXPECT_EQ(table_error("\n\n"), "t.tsv:2:1: error: empty segment table: expected a header line");
  EXPECT_EQ(table_error("trial\tstart_frame\tend_frame\n"),
            "t.tsv:1:1: error: missing column 'file' (the header has: trial, start_frame, end_frame)");
  EXPECT_EQ(table_error("file\tstart_frame\tlabel\n"), "t.tsv:1:6: error: column 'start_frame' without 'end_frame'");
  EXPECT_EQ(table_error("file\tend_frame\n"), "t.tsv:1:6: error: column 'end_frame' without 'start_frame'");
  EXPECT_EQ(table_error("file\tlabel\tfile\n"), "t.tsv:1:12: error: duplicate column 'file'");
  EXPECT_EQ(table_error("file\t\tlabel\n"), "t.tsv:1:6: error: empty column name (column 2)");
  EXPECT_EQ(table_error(h + "a.amc\t1\t10\n"),
            "t.tsv:2:1: error: expected 4 tab-separated fields (as in the header), found 3");
  EXPECT_EQ(table_error(h + "a.amc\t1\t10\tx\ty\n"),
            "t.tsv:2:1: error: expected 4 tab-separated fields (as in the header), found 5");
  EXPECT_EQ(table_error(h + "a.amc\t1\t10\tok\n\t1\t10\tx\n"), "t.tsv:3:1: error: empty file name in column 'file'");
  EXPECT_EQ(table_error(h + "a.amc\tone\t10\tx\n"), "t.tsv:2:7: error: expected an integer start_frame, found 'one'");
  EXPECT_EQ(table_error(h + "a.amc\t1.5\t10\tx\n"), "t.tsv:2:7: error: expected an integer start_frame, found '1.5'");
  EXPECT_EQ(table_error(h + "a.amc\t1\t\tx\n"), "t.tsv:2:9: error: expected an integer end_frame, found an empty field");
  EXPECT_EQ(table_error(h + "a.amc\t0\t10\tx\n"),
            "t.tsv:2:7: error: start_frame must be at least 1 (frames are 1-based), found '0'");
  EXPECT_EQ(table_error(h + "a.amc\t1\t-4\tx\n"),
            "t.tsv:2:9: error: end_frame must be at least 1 (frames are 1-based), found '-4'");
  EXPECT_EQ(table_error(h + "a.amc\t1\t4294967296\tx\n"),
            "t.tsv:2:9: error: end_frame '4294967296' is too large (at most 4294967295)");
  EXPECT_EQ(table_error(h + "a.amc\t1\t99999999999999999999999\tx\n"),
            "t.tsv:2:9: error: end_frame '99999999999999999999999' is too large (at most 4294967295)");
  EXPECT_EQ(table_error(h + "a.amc\t20\t10\tx\n"), "t.tsv:2:7: error: start_frame 20 is after end_frame 10");
  // Positions count bytes, after blanks, on CRLF files too.
  EXPECT_EQ(table_error("file\tstart_frame\tend_frame\r\na.amc\t  x\t1\r\n"),
            "t.tsv:2:9: error: expected an integer start_frame, found 'x'");
  SegmentTableOptions o;
  o.file_column = "trial";
  EXPECT_EQ(table_error("file\tlabel\n", o), "t.tsv:1:1: error: missing column 'trial' (the header has: file, label)");
}

// UTF-16 tables (a spreadsheet's "Unicode text" export) are refused with a message that says
// so; before, the header became one column with NUL bytes in it ("missing column 'file' (the
// header has: \xff\xfef...)").
TEST(SegmentTable, Utf16IsRefused) {
  const std::string text = "file\tstart_frame\tend_frame\na.amc\t1\t10\n";
  std::string le;
  for (const char c : text) le.append(1, c).append(1, '\0');
  const std::string message = "t.tsv:1:1: error: UTF-16 is not supported (convert the file to UTF-8)";
  EXPECT_EQ(table_error("\xFF\xFE" + le), message);
  EXPECT_EQ(table_error(le), message);
  EXPECT_EQ(table_error("\xFE\xFF" + std::string(1, '\0') + le.substr(0, le.size() - 1)), message);
  // The UTF-8 mark is still skipped, and positions on line 1 count its bytes.
  EXPECT_EQ(parse_segment_table("\xEF\xBB\xBF" + text, "t.tsv", kBase).size(), 1u);
  EXPECT_EQ(table_error("\xEF\xBB\xBF" "file\tlabel\tfile\n"), "t.tsv:1:15: error: duplicate column 'file'");
}

TEST(SegmentTable, CheckRange) {
  const std::vector<SegmentRow> rows =
      parse_segment_table("file\tstart_frame\tend_frame\nclip.amc\t10\t343\n", "t.tsv", "/d");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(check_range(rows[0], 343), (FrameRange{9, 342}));
  try {
    (void)check_range(rows[0], 342);
    ADD_FAILURE() << "no parse_error";
  } catch (const parse_error& e) {
    EXPECT_STREQ(e.what(), "t.tsv:2:13: error: end_frame 343 is past the end of '/d/clip.amc' (342 frames)");
  }
  EXPECT_THROW((void)check_range(rows[0], 0), parse_error);
}

// ---- fixtures and files ----------------------------------------------------------------------

const fs::path kFixtures = fs::path(DEEPSIG_TEST_DATA_DIR) / "segments";

std::size_t frames_of(const fs::path& amc) {
  const std::optional<fs::path> asf = find_asf_for_amc(amc);
  EXPECT_TRUE(asf.has_value()) << amc;
  return asf ? read_amc(amc, read_asf(*asf)).frames() : 0;
}

TEST(SegmentTableFiles, FixturesResolveToTheSampleClips) {
  const std::vector<SegmentRow> rows = read_segment_table(kFixtures / "sample.tsv");
  ASSERT_EQ(rows.size(), 3u);
  for (const SegmentRow& r : rows) {
    EXPECT_TRUE(fs::exists(r.file)) << r.file;
    EXPECT_NO_THROW((void)check_range(r, frames_of(r.file))) << r.file;
  }
  EXPECT_EQ(rows[1].first, 120u);
  EXPECT_EQ(rows[1].last, 342u);
  EXPECT_EQ(rows[0].label, "walk start");

  const std::vector<SegmentRow> quirks = read_segment_table(kFixtures / "bom_crlf.tsv");
  ASSERT_EQ(quirks.size(), 2u);
  EXPECT_EQ(quirks[0].first, 9u);
  EXPECT_EQ(quirks[0].last, 199u);
  EXPECT_EQ(quirks[0].label, "jump");
  EXPECT_EQ(quirks[1].line, 4u);
  EXPECT_TRUE(fs::exists(quirks[1].file));
  EXPECT_NO_THROW((void)check_range(quirks[1], frames_of(quirks[1].file)));
}

TEST(SegmentTableFiles, PastTheEndIsReportedAtTheRow) {
  const fs::path path = kFixtures / "past_end.tsv";
  const std::vector<SegmentRow> rows = read_segment_table(path);
  ASSERT_EQ(rows.size(), 1u);
  try {
    (void)check_range(rows[0], frames_of(rows[0].file));
    ADD_FAILURE() << "no parse_error";
  } catch (const parse_error& e) {
    EXPECT_EQ(e.file(), path.string());
    EXPECT_EQ(e.line(), 2u);
    EXPECT_EQ(e.message(), "end_frame 344 is past the end of '" + rows[0].file.string() + "' (343 frames)");
  }
}

TEST(SegmentTableFiles, MissingFileIsAnIoError) {
  EXPECT_THROW((void)read_segment_table(kFixtures / "no_such_table.tsv"), io_error);
}

TEST(SegmentTableFiles, SampleMocap6Table) {
  // The repo's copy of mocap6 (14_14 only) names trials; map them to ../../amc/NN_MM.amc.
  SegmentTableOptions o;
  o.file_column = "trial";
  o.file_prefix = "../../amc/";
  o.file_suffix = ".amc";
  const std::vector<SegmentRow> rows =
      read_segment_table(fs::path(DEEPSIG_SAMPLE_DIR) / "cmu" / "labels" / "mocap6" / "segments.tsv", o);
  ASSERT_EQ(rows.size(), 6u);
  const std::size_t frames = frames_of(rows[0].file);
  EXPECT_EQ(frames, 4653u);
  for (const SegmentRow& r : rows) {
    EXPECT_EQ(r.file, fs::path(DEEPSIG_SAMPLE_DIR) / "cmu" / "amc" / "14_14.amc");
    EXPECT_NO_THROW((void)check_range(r, frames));
  }
  EXPECT_EQ(rows.back().label, "Twist");
  EXPECT_EQ(rows.back().last, 4652u);
}

TEST(SegmentTableCorpus, Mocap6AndHdm05) {
  const std::optional<fs::path> root = io_test::corpus();
  if (!root) GTEST_SKIP() << "DEEPSIG_DATA is not set; the corpus label tables need it";
  SegmentTableOptions o;
  o.file_column = "trial";
  o.file_prefix = "../../amc/";
  o.file_suffix = ".amc";
  const std::vector<SegmentRow> mocap6 = read_segment_table(*root / "cmu" / "labels" / "mocap6" / "segments.tsv", o);
  EXPECT_EQ(mocap6.size(), 30u);
  const Skeleton s14 = read_asf(*root / "cmu" / "asf" / "14.asf");  // subject 13 has no ASF; same DOFs
  for (const SegmentRow& r : mocap6) {
    ASSERT_TRUE(fs::exists(r.file)) << r.file;
    EXPECT_FALSE(r.label.empty());
    EXPECT_NO_THROW((void)check_range(r, read_amc(r.file, s14).frames())) << r.file << " line " << r.line;
  }

  SegmentTableOptions h;
  h.label_column = "class";
  const std::vector<SegmentRow> hdm = read_segment_table(*root / "hdm05" / "labels.tsv", h);
  EXPECT_EQ(hdm.size(), 110u);
  for (const SegmentRow& r : hdm) {
    EXPECT_TRUE(r.whole_clip);
    EXPECT_FALSE(r.label.empty());
    EXPECT_TRUE(fs::exists(r.file)) << r.file;
  }
}

}  // namespace
