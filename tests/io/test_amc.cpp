// Tests for io/amc.hpp: values landing at the right DOF indices, tolerance of real-file quirks
// (line ends, bone order, Latin-1 comments, radians, hip joints), exact error messages, the
// writer, find_asf_for_amc, and the whole corpus (DEEPSIG_DATA) against the frame counts the
// data README lists, with exact write/parse round trips.
#include <deepsig/io/amc.hpp>

#include <gtest/gtest.h>

#include "io/io_fixtures.hpp"

#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace deepsig;

namespace {

using io_test::kTinyAsf;

const char* const kTinyAmc =
    "#!OML:ASF tiny.asf\n"
    ":FULLY-SPECIFIED\n"
    ":DEGREES\n"
    "1\n"
    "root 1 2 3 4 5 6\n"
    "lfemur 7 8 9\n"
    "lowerback 10 11 12\n"
    "lhumerus 13 14\n"
    "2\n"
    "root 1.5 2.5 3.5 4.5 5.5 6.5\n"
    "lfemur -7 -8 -9\n"
    "lowerback 1e-3 2E2 +3\n"
    "lhumerus 9.79946e-016 0\n";

const Skeleton& tiny() {
  static const Skeleton s = parse_asf(kTinyAsf, "tiny.asf");
  return s;
}

using io_test::corpus;

using io_test::replace;
using io_test::with_line_ends;

/// The message parse_amc throws for `text` with the tiny skeleton, or "" if it does not throw.
std::string amc_error(const std::string& text) {
  try {
    (void)parse_amc(text, "t.amc", tiny());
  } catch (const parse_error& e) {
    return e.what();
  }
  return "";
}

/// As amc_error, at `frame_time` seconds per frame.
std::string amc_error_at(const std::string& text, double frame_time) {
  try {
    (void)parse_amc(text, "t.amc", tiny(), frame_time);
  } catch (const parse_error& e) {
    return e.what();
  }
  return "";
}

void expect_same_motion(const Motion& a, const Motion& b) {
  EXPECT_EQ(a.frames(), b.frames());
  EXPECT_EQ(a.dofs(), b.dofs());
  EXPECT_EQ(a.frame_time(), b.frame_time());
  ASSERT_EQ(a.values().size(), b.values().size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.values().size(); ++i) differ += a.values()[i] != b.values()[i] ? 1 : 0;
  EXPECT_EQ(differ, 0u);
}

std::vector<double> frame_values(const Motion& m, std::size_t f) {
  const auto row = m.frame(f);
  return {row.begin(), row.end()};
}

}  // namespace

TEST(Amc, ValuesLandAtTheirDofs) {
  const Motion m = parse_amc(kTinyAmc, "t.amc", tiny());
  ASSERT_EQ(m.frames(), 2u);
  ASSERT_EQ(m.dofs(), 14u);
  EXPECT_EQ(m.frame_time(), kAmcDefaultFrameTime);
  EXPECT_EQ(frame_values(m, 0), (std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14}));
  EXPECT_EQ(frame_values(m, 1),
            (std::vector<double>{1.5, 2.5, 3.5, 4.5, 5.5, 6.5, -7, -8, -9, 1e-3, 2e2, 3, 9.79946e-16, 0}));
  EXPECT_EQ(m(1, *tiny().find_dof("lhumerus", DofKind::rx)), 9.79946e-16);
  EXPECT_EQ(m(0, *tiny().find_dof("root", DofKind::tz)), 3.0);
  EXPECT_EQ(parse_amc(kTinyAmc, "t.amc", tiny(), 1.0 / 60.0).frame_time(), 1.0 / 60.0);
}

TEST(Amc, LineEndingsGiveIdenticalMotions) {
  const Motion lf = parse_amc(kTinyAmc, "t.amc", tiny());
  for (const char* mode : {"crlf", "cr", "mixed"}) {
    SCOPED_TRACE(mode);
    expect_same_motion(lf, parse_amc(with_line_ends(kTinyAmc, mode), "t.amc", tiny()));
  }
  // Trailing blanks, blank lines, no final line end.
  std::string loose = replace(kTinyAmc, "lfemur 7 8 9\n", "  lfemur\t7 8 9  \n\n");
  loose.pop_back();
  expect_same_motion(lf, parse_amc(loose, "t.amc", tiny()));
}

TEST(Amc, BonesInAnyOrderAndHeaderQuirks) {
  const Motion ordered = parse_amc(kTinyAmc, "t.amc", tiny());
  // Frame 1 in a different order, frame 2 in yet another (the predicted order misses).
  const std::string shuffled =
      "#!OML:ASF X:\\f\xfcr Bonn\\HDM_bd.ASF\n"  // 0xFC, not UTF-8, as in HDM05
      ":FULLY-SPECIFIED\n:SAMPLES-PER-SECOND 120\n:DEGREES\n"
      "1\nlhumerus 13 14\nlowerback 10 11 12\nroot 1 2 3 4 5 6\nlhipjoint\nlfemur 7 8 9\n"
      "# a comment between frames\n"
      "2\nlfemur -7 -8 -9\nroot 1.5 2.5 3.5 4.5 5.5 6.5\nlhumerus 9.79946e-016 0\nlowerback 1e-3 2E2 +3\n";
  expect_same_motion(ordered, parse_amc(shuffled, "t.amc", tiny()));
  // Frame numbers may start anywhere (CMU starts at 1).
  const std::string from_zero = replace(replace(kTinyAmc, "\n1\n", "\n0\n"), "\n2\n", "\n1\n");
  expect_same_motion(ordered, parse_amc(from_zero, "t.amc", tiny()));
}

TEST(Amc, RadiansConvertRotationsOnly) {
  const std::string text = replace(replace(kTinyAmc, ":DEGREES", ":RADIANS"), "lfemur 7 8 9", "lfemur 0.5 -1 0");
  const Motion m = parse_amc(text, "t.amc", tiny());
  EXPECT_EQ(m(0, 0), 1.0);  // root tx: a translation
  EXPECT_DOUBLE_EQ(m(0, 3), 4.0 * kRadToDeg);
  EXPECT_DOUBLE_EQ(m(0, 6), 0.5 * kRadToDeg);
  EXPECT_DOUBLE_EQ(m(0, 7), -kRadToDeg);
}

TEST(Amc, WriteThenParseIsExact) {
  const Motion m = parse_amc(kTinyAmc, "t.amc", tiny());
  const std::string w = write_amc(tiny(), m);
  EXPECT_EQ(w,
            "#!OML:ASF tiny.asf\n:FULLY-SPECIFIED\n:DEGREES\n"
            "1\nroot 1 2 3 4 5 6\nlfemur 7 8 9\nlowerback 10 11 12\nlhumerus 13 14\n"
            "2\nroot 1.5 2.5 3.5 4.5 5.5 6.5\nlfemur -7 -8 -9\nlowerback 0.001 200 3\nlhumerus 9.79946e-16 0\n");
  expect_same_motion(m, parse_amc(w, "w.amc", tiny()));
  // Values that need all 17 digits survive.
  Motion odd(3, tiny().dof_count(), kAmcDefaultFrameTime);
  for (std::size_t i = 0; i < odd.values().size(); ++i) odd.values()[i] = 0.1 * static_cast<double>(i) / 3.0 - 1e-300;
  expect_same_motion(odd, parse_amc(write_amc(tiny(), odd), "w.amc", tiny()));

  const Motion wrong(2, 13, kAmcDefaultFrameTime);
  try {
    (void)write_amc(tiny(), wrong);
    ADD_FAILURE() << "no skeleton_error";
  } catch (const skeleton_error& e) {
    EXPECT_STREQ(e.what(), "skeleton 'tiny' has 14 DOFs but the motion has 13 values per frame");
  }
}

TEST(Amc, SaveAndReadFile) {
  const fs::path dir = fs::path(DEEPSIG_TEST_TMP_DIR) / "amc_save";
  fs::create_directories(dir);
  const Motion m = parse_amc(kTinyAmc, "t.amc", tiny());
  save_amc(dir / "tiny.amc", tiny(), m);
  expect_same_motion(m, read_amc(dir / "tiny.amc", tiny()));
}

TEST(Amc, FindAsfForAmc) {
  const fs::path root = fs::path(DEEPSIG_TEST_TMP_DIR) / "find_asf";
  fs::remove_all(root);
  fs::create_directories(root / "cmu/amc");
  fs::create_directories(root / "cmu/asf");
  fs::create_directories(root / "flat");
  fs::create_directories(root / "hdm/amc");
  fs::create_directories(root / "hdm/asf");
  auto touch = [](const fs::path& p) { write_file_atomic(p, "x"); };
  touch(root / "cmu/asf/02.asf");
  touch(root / "flat/07.asf");
  touch(root / "flat/07_05.asf");  // the whole stem is the longest prefix
  touch(root / "flat/09.ASF");
  touch(root / "hdm/asf/HDM.asf");
  touch(root / "hdm/asf/HDM_bd.asf");
  touch(root / "hdm/amc/HDM.asf");  // shorter prefix in the same folder loses to HDM_bd

  EXPECT_EQ(find_asf_for_amc(root / "cmu/amc/02_01.amc"), root / "cmu/asf/02.asf");
  EXPECT_EQ(find_asf_for_amc(root / "flat/07_05.amc"), root / "flat/07_05.asf");
  EXPECT_EQ(find_asf_for_amc(root / "flat/07_06.amc"), root / "flat/07.asf");
  EXPECT_EQ(find_asf_for_amc(root / "flat/09_01.amc"), root / "flat/09.ASF");
  EXPECT_EQ(find_asf_for_amc(root / "hdm/amc/HDM_bd_kick_001_120.amc"), root / "hdm/asf/HDM_bd.asf");
  EXPECT_EQ(find_asf_for_amc(root / "hdm/amc/HDM_xx_kick_001_120.amc"), root / "hdm/amc/HDM.asf");
  EXPECT_EQ(find_asf_for_amc(root / "cmu/amc/13_29.amc"), std::nullopt);
  EXPECT_EQ(find_asf_for_amc(root / "nowhere/02_01.amc"), std::nullopt);
  // Same folder wins over the sibling for an equal prefix.
  touch(root / "cmu/amc/02.asf");
  EXPECT_EQ(find_asf_for_amc(root / "cmu/amc/02_01.amc"), root / "cmu/amc/02.asf");
}

// ---- exact error messages -------------------------------------------------------------------

TEST(AmcErrors, EmptyAndFrameless) {
  EXPECT_EQ(amc_error(""), "t.amc:1:1: error: file is empty");
  EXPECT_EQ(amc_error("\r\n  \n"), "t.amc:1:1: error: file is empty");
  EXPECT_EQ(amc_error("#!OML:ASF x\n:FULLY-SPECIFIED\n:DEGREES\n"),
            "t.amc:4:1: error: no frames (expected a line holding a frame number)");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "\n1\n", "\n")),
            "t.amc:4:1: error: values for bone 'root' before the first frame number");
}

TEST(AmcErrors, Bones) {
  EXPECT_EQ(amc_error(replace(kTinyAmc, "lfemur 7 8 9", "lfoot 7 8 9")), "t.amc:6:1: error: unknown bone 'lfoot'");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "lowerback 10 11 12", "lfemur 10 11 12")),
            "t.amc:7:1: error: bone 'lfemur' is listed twice in frame 1");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "lhumerus 13 14\n", "")),
            "t.amc:8:1: error: frame 1 has no values for bone 'lhumerus'");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "lhumerus 9.79946e-016 0\n", "")),
            "t.amc:13:1: error: frame 2 has no values for bone 'lhumerus'");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "lhumerus 13 14", "lhumerus 13")),
            "t.amc:8:1: error: bone 'lhumerus' has 2 DOFs but the line has 1 value");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "lfemur 7 8 9", "lfemur 7 8 9 10")),
            "t.amc:6:1: error: bone 'lfemur' has 3 DOFs but the line has 4 values");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "lfemur 7 8 9", "lhipjoint 1 2\nlfemur 7 8 9")),
            "t.amc:6:1: error: bone 'lhipjoint' has 0 DOFs but the line has 2 values");
}

TEST(AmcErrors, Numbers) {
  EXPECT_EQ(amc_error(replace(kTinyAmc, "lfemur 7 8 9", "lfemur 7 x 9")),
            "t.amc:6:10: error: expected lfemur.ry value, found 'x'");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "lfemur 7 8 9", "lfemur nan 8 9")),
            "t.amc:6:8: error: lfemur.rx value 'nan' is not finite");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "lfemur 7 8 9", "lfemur 7 8 -inf")),
            "t.amc:6:12: error: lfemur.rz value '-inf' is not finite");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "lfemur 7 8 9", "lfemur 1e999 8 9")),
            "t.amc:6:8: error: lfemur.rx value '1e999' is out of range");
  EXPECT_EQ(amc_error(replace(replace(kTinyAmc, ":DEGREES", ":RADIANS"), "lfemur 7 8 9", "lfemur 1e307 8 9")),
            "t.amc:6:8: error: value '1e307' is out of range when converted from radians to degrees");
}

TEST(AmcErrors, FrameNumbers) {
  EXPECT_EQ(amc_error(replace(kTinyAmc, "\n1\n", "\n99999999999\n")),
            "t.amc:4:1: error: frame number '99999999999' is too large (at most 4294967295)");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "\n2\n", "\n3\n")), "t.amc:9:1: error: frame number 3 follows frame 1 (expected 2)");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "\n2\n", "\n1\n")), "t.amc:9:1: error: frame number 1 follows frame 1 (expected 2)");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "\n2\n", "\n1.5\n")), "t.amc:9:1: error: expected frame number, found '1.5'");
}

// A negative frame number is called one (it was "values for bone '-1' before the first frame
// number", or "unknown bone '-1'" after the first frame).
TEST(AmcErrors, NegativeFrameNumbers) {
  EXPECT_EQ(amc_error(replace(kTinyAmc, "\n1\n", "\n-1\n")), "t.amc:4:1: error: frame numbers must not be negative, found '-1'");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "\n2\n", "\n-2  \r\n")),
            "t.amc:9:1: error: frame numbers must not be negative, found '-2'");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "\n1\n", "\n-0\n")), "t.amc:4:1: error: frame numbers must not be negative, found '-0'");
  // Other tokens starting with '-' are still bone names: a bone line, or an unknown bone.
  EXPECT_EQ(amc_error(replace(kTinyAmc, "\n2\n", "\n-x\n")), "t.amc:9:1: error: unknown bone '-x'");
  EXPECT_EQ(amc_error(replace(kTinyAmc, "\n2\n", "\n-1 2\n")), "t.amc:9:1: error: unknown bone '-1'");
}

// The frame time is checked in every build (it was only a DEEPSIG_ASSERT): 1 / 4e-320 is an
// infinite frame rate.
TEST(AmcErrors, UnusableFrameTimes) {
  for (const double t : {0.0, -1.0, 4e-320, std::numeric_limits<double>::infinity(),
                         std::numeric_limits<double>::quiet_NaN()}) {
    try {
      (void)parse_amc(kTinyAmc, "t.amc", tiny(), t);
      ADD_FAILURE() << "frame time " << t << " was accepted";
    } catch (const parse_error& e) {
      ADD_FAILURE() << "a parse_error (the file is fine): " << e.what();
    } catch (const error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("t.amc: error: frame time ", 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find("must be positive and finite, with a finite frame rate"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_EQ(parse_amc(kTinyAmc, "t.amc", tiny(), 1e-300).frames(), 2u);
  // 2 frames of 1e308 s: the duration is not finite.
  EXPECT_EQ(amc_error_at(kTinyAmc, 1e308),
            "t.amc:9:1: error: 2 frames at the given frame time last longer than a double can hold");
  // One frame of 1e308 s is fine.
  const std::string one_frame = std::string(kTinyAmc).substr(0, std::string(kTinyAmc).find("\n2\n") + 1);
  EXPECT_EQ(parse_amc(one_frame, "t.amc", tiny(), 1e308).frames(), 1u);
}

// A UTF-8 byte order mark is skipped (it was "values for bone '\xef\xbb\xbf#!OML:ASF' before the
// first frame number"); UTF-16 is refused with a message that says so.
TEST(Amc, ByteOrderMarkAndUtf16) {
  const Motion plain = parse_amc(kTinyAmc, "t.amc", tiny());
  expect_same_motion(plain, parse_amc("\xEF\xBB\xBF" + std::string(kTinyAmc), "t.amc", tiny()));
  expect_same_motion(plain, parse_amc("\xEF\xBB\xBF" + with_line_ends(kTinyAmc, "crlf"), "t.amc", tiny()));
  // A file that starts with its first frame right after the mark.
  const std::string body = std::string(kTinyAmc).substr(std::string(kTinyAmc).find("1\n"));
  expect_same_motion(plain, parse_amc("\xEF\xBB\xBF" + body, "t.amc", tiny()));
  EXPECT_EQ(amc_error("\xEF\xBB\xBF"), "t.amc:1:1: error: file is empty");
  std::string le;
  for (const char c : std::string(kTinyAmc)) le.append(1, c).append(1, '\0');
  const std::string message = "t.amc:1:1: error: UTF-16 is not supported (convert the file to UTF-8)";
  EXPECT_EQ(amc_error("\xFF\xFE" + le), message);
  EXPECT_EQ(amc_error(le), message);
  EXPECT_EQ(amc_error("\xFE\xFF" + std::string(1, '\0') + le.substr(0, le.size() - 1)), message);
}

TEST(AmcErrors, FilesInTestData) {
  // Small malformed files kept in tests/data/bad (CRLF line ends, as CMU ships them).
  io_test::expect_bad_files(
      {
          {"missing_bone.amc", ":8:1: error: frame 1 has no values for bone 'lhumerus'"},
          {"nan_value.amc", ":6:8: error: lfemur.rx value 'nan' is not finite"},
          {"value_before_frame.amc", ":4:1: error: values for bone 'root' before the first frame number"},
          {"empty.amc", ":1:1: error: file is empty"},
          {"negative_frame.amc", ":4:1: error: frame numbers must not be negative, found '-1'"},
          {"utf16be_bom.amc", ":1:1: error: UTF-16 is not supported (convert the file to UTF-8)"},
      },
      [](const fs::path& path) { (void)read_amc(path, tiny()); });
}

// ---- the corpus -----------------------------------------------------------------------------

namespace {

/// trial -> frames, from the trial table in cmu/README.md ("| 01_01 | ... | 2751 | 22.9 | ...").
std::map<std::string, std::size_t> readme_frames(const fs::path& readme) {
  std::map<std::string, std::size_t> out;
  const std::string text = read_file(readme);
  std::size_t at = 0;
  while (at < text.size()) {
    std::size_t eol = text.find('\n', at);
    if (eol == std::string::npos) eol = text.size();
    const std::string line = text.substr(at, eol - at);
    at = eol + 1;
    std::vector<std::string> cells;
    std::size_t p = 0;
    while ((p = line.find('|', p)) != std::string::npos) {
      const std::size_t q = line.find('|', p + 1);
      if (q == std::string::npos) break;
      std::string cell = line.substr(p + 1, q - p - 1);
      cell.erase(0, cell.find_first_not_of(' '));
      cell.erase(cell.find_last_not_of(' ') + 1);
      cells.push_back(cell);
      p = q;
    }
    if (cells.size() < 4 || cells[0].size() < 4 || cells[0].find('_') == std::string::npos ||
        cells[0].find_first_not_of("0123456789_") != std::string::npos) {
      continue;  // not a trial row (the BVH table, headers, prose)
    }
    if (cells[2].empty() || cells[2].find_first_not_of("0123456789") != std::string::npos) continue;
    out[cells[0]] = std::stoul(cells[2]);
  }
  return out;
}

}  // namespace

TEST(AmcCorpus, EveryAmcParsesMatchesReadmeAndRoundTrips) {
  const auto root = corpus();
  if (!root) GTEST_SKIP() << "DEEPSIG_DATA not set; set it to the data folder (e.g. /work/shared/data) to run";
  const auto expected = readme_frames(*root / "cmu/README.md");
  EXPECT_EQ(expected.size(), 113u);
  std::size_t cmu_files = 0;
  std::size_t hdm_files = 0;
  std::size_t hdm_frames = 0;
  for (const char* sub : {"cmu/amc", "hdm05/amc"}) {
    for (const auto& entry : fs::directory_iterator(*root / sub)) {
      if (entry.path().extension() != ".amc") continue;
      SCOPED_TRACE(entry.path().string());
      const std::string stem = entry.path().stem().string();
      std::optional<fs::path> asf = find_asf_for_amc(entry.path());
      if (stem.rfind("13_", 0) == 0) {
        EXPECT_EQ(asf, std::nullopt);  // the data README: no 13.asf; 14.asf has the same layout
        asf = *root / "cmu/asf/14.asf";
      }
      ASSERT_TRUE(asf.has_value());
      const Skeleton s = read_asf(*asf);
      const Motion m = read_amc(entry.path(), s);
      EXPECT_EQ(m.dofs(), 62u);
      if (std::string(sub) == "cmu/amc") {
        ++cmu_files;
        const auto it = expected.find(stem);
        ASSERT_NE(it, expected.end());
        EXPECT_EQ(m.frames(), it->second);
      } else {
        ++hdm_files;
        hdm_frames += m.frames();
      }
      expect_same_motion(m, parse_amc(write_amc(s, m), "written", s));
    }
  }
  EXPECT_EQ(cmu_files, 113u);
  EXPECT_EQ(hdm_files, 110u);
  EXPECT_EQ(hdm_frames, 30077u);  // hdm05/README.md
}

TEST(AmcCorpus, KnownValuesOf02_01And01_01) {
  const auto root = corpus();
  if (!root) GTEST_SKIP() << "DEEPSIG_DATA not set; set it to the data folder (e.g. /work/shared/data) to run";
  const Skeleton s = read_asf(*root / "cmu/asf/02.asf");
  EXPECT_EQ(s.bone_count(), 31u);
  const Motion m = read_amc(*root / "cmu/amc/02_01.amc", s);
  EXPECT_EQ(m.frames(), 343u);
  EXPECT_EQ(m.dofs(), 62u);
  // Frame 1: "root 10.4194 16.7048 -30.1003 -2.48972 -9.82194 -3.00914".
  EXPECT_EQ(m(0, *s.find_dof("root", DofKind::tx)), 10.4194);
  EXPECT_EQ(m(0, *s.find_dof("root", DofKind::ty)), 16.7048);
  EXPECT_EQ(m(0, *s.find_dof("root", DofKind::tz)), -30.1003);
  EXPECT_EQ(m(0, *s.find_dof("root", DofKind::rx)), -2.48972);
  EXPECT_EQ(m(0, *s.find_dof("root", DofKind::ry)), -9.82194);
  EXPECT_EQ(m(0, *s.find_dof("root", DofKind::rz)), -3.00914);
  EXPECT_EQ(m(0, *s.find_dof("lowerback", DofKind::rz)), 6.3571);
  EXPECT_EQ(m(0, *s.find_dof("rclavicle", DofKind::ry)), -1.6201e-014);
  EXPECT_EQ(m(0, *s.find_dof("rradius", DofKind::rx)), 46.2257);
  EXPECT_EQ(m(0, *s.find_dof("lhumerus", DofKind::rz)), 64.939);
  // Last frame (343): "root 11.0237 17.502 29.4538 ...".
  EXPECT_EQ(m(342, *s.find_dof("root", DofKind::tz)), 29.4538);

  const Skeleton s01 = read_asf(*root / "cmu/asf/01.asf");
  EXPECT_EQ(read_amc(*root / "cmu/amc/01_01.amc", s01).frames(), 2751u);
}
