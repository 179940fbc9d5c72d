// Messages of the `deepsig` command for inputs a user gets wrong: options without their value,
// frame rates that are not usable, file names that are not ASCII in --json output, and files
// with byte order marks. Each test runs the program as a user does (cli_fixtures.hpp).
#include "cli/cli_fixtures.hpp"

#include <string>

using namespace cli_test;

namespace {

// A small valid BVH (2 frames, 6 channels) with the given frame time.
std::string small_bvh(const std::string& frame_time) {
  std::string s =
      "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation "
      "Xrotation\n  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\nFrames: 2\nFrame Time: ";
  s.append(frame_time).append("\n0 0 0 0 0 0\n1 1 1 1 1 1\n");
  return s;
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// The first line of `s` (the error line before the usage text).
std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

// A value option as the last argument, or followed by another option, says that it needs a
// value (the last-argument case already did; the second took "--json" as the ASF's name).
TEST(CliMessages, OptionWithoutItsValue) {
  const auto dir = tmp_dir("msg-value");
  write(dir / "a.bvh", small_bvh("0.01"));
  const std::string bvh = quoted(dir / "a.bvh");
  CliResult r = run_cli("info " + bvh + " --fps", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(first_line(r.err), "deepsig: error: option '--fps' needs a value");
  r = run_cli("info " + bvh + " --asf", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(first_line(r.err), "deepsig: error: option '--asf' needs a value");
  r = run_cli("convert --asf --fps 30 " + bvh + " " + quoted(dir / "b.amc"), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(first_line(r.err), "deepsig: error: option '--asf' needs a value (found option '--fps' instead)");
  r = run_cli("info --asf --json " + bvh, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(first_line(r.err), "deepsig: error: option '--asf' needs a value (found option '--json' instead)");
  // A flag given a value says it takes none (it said "unknown option '--json=yes'").
  r = run_cli("info --json=yes " + bvh, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(first_line(r.err), "deepsig: error: option '--json' takes no value, got '--json=yes'");
  // A value that merely starts with '-' is still a value, and --opt=value passes anything.
  r = run_cli("info --fps -3 " + bvh, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(first_line(r.err), "deepsig: error: --fps needs a number from 1e-06 to 1e+06, got '-3'");
  r = run_cli("info --asf=--json " + bvh, dir);
  EXPECT_EQ(r.status, 0) << r.err;  // a BVH needs no ASF
}

// --fps must give a usable frame time: 4e-320 is below the range (and not a normal double),
// and the range is printed readably (it was "from 0.000001 to 1000000.000000").
TEST(CliMessages, FpsOutOfRange) {
  const auto dir = tmp_dir("msg-fps");
  for (const char* bad : {"4e-320", "0", "1e999", "inf", "nan", "1e7"}) {
    const CliResult r = run_cli(std::string("info --fps ") + bad + " " + sample("cmu/amc/02_01.amc"), dir);
    EXPECT_EQ(r.status, 1) << bad;
    EXPECT_EQ(first_line(r.err), std::string("deepsig: error: --fps needs a number from 1e-06 to 1e+06, got '") + bad + "'");
  }
  const CliResult r = run_cli("info --json --fps 1e-6 " + sample("cmu/amc/02_01.amc"), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\"fps\": 1e-06"), std::string::npos) << r.out;
}

// A BVH frame time that makes the rate or the duration infinite is an error in the file, so
// `info --json` never prints `inf` (it printed "fps": inf for 4e-320, "duration": inf for 1e308).
TEST(CliMessages, BvhFrameTimeThatOverflows) {
  const auto dir = tmp_dir("msg-frametime");
  write(dir / "tiny.bvh", small_bvh("4e-320"));
  write(dir / "huge.bvh", small_bvh("1e308"));
  const CliResult r = run_cli("info --json " + quoted(dir / "tiny.bvh") + " " + quoted(dir / "huge.bvh"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out.find("inf"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("tiny.bvh:13:13: error: frame time '4e-320' is too small (1 / frame time is not a finite "
                       "frame rate)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("huge.bvh:13:13: error: frame time '1e308' is too large (2 frames last longer than a double "
                       "can hold)"),
            std::string::npos)
      << r.err;
}

// File names in --json come out as themselves when they are valid UTF-8 (café.bvh was
// "caf\u00c3\u00a9.bvh", each byte escaped as a Latin-1 character), and a byte that is not
// UTF-8 becomes \ufffd.
TEST(CliMessages, JsonFileNamesAreUtf8) {
  const auto dir = tmp_dir("msg-utf8");
  const fs::path cafe = dir / "caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x8E\xAC.bvh";  // café € 🎬
  const fs::path latin1 = dir / "caf\xE9.bvh";                                  // é in Latin-1
  const fs::path quote = dir / "a\"b\\c.bvh";
  write(cafe, small_bvh("0.01"));
  write(latin1, small_bvh("0.01"));
  write(quote, small_bvh("0.01"));
  const CliResult r = run_cli("info --json " + quoted(cafe) + " " + quoted(latin1) + " '" + quote.string() + "'", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x8E\xAC.bvh\""), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("\\u00c3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("caf\\ufffd.bvh\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("a\\\"b\\\\c.bvh\""), std::string::npos) << r.out;
  // No raw byte that is not UTF-8 reaches the output.
  EXPECT_EQ(r.out.find('\xE9'), std::string::npos);
}

// A UTF-8 byte order mark is accepted by every reader; UTF-16 files are named as such.
TEST(CliMessages, ByteOrderMarksAndUtf16) {
  const auto dir = tmp_dir("msg-bom");
  const std::string amc = slurp(fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/amc/02_01.amc");
  const std::string asf = slurp(fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/asf/02.asf");
  write(dir / "02_01.amc", "\xEF\xBB\xBF" + amc);
  write(dir / "02.asf", "\xEF\xBB\xBF" + asf);
  write(dir / "a.bvh", "\xEF\xBB\xBF" + small_bvh("0.01"));
  CliResult r = run_cli("info " + quoted(dir / "02_01.amc") + " " + quoted(dir / "a.bvh"), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("02_01.amc: amc, 343 frames at 120 fps"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("a.bvh: bvh, 2 frames at 100 fps"), std::string::npos) << r.out;

  std::string utf16 = "\xFF\xFE";
  for (const char c : small_bvh("0.01")) utf16.append(1, c).append(1, '\0');
  write(dir / "u.bvh", utf16);
  r = run_cli("info " + quoted(dir / "u.bvh"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("u.bvh:1:1: error: UTF-16 is not supported (convert the file to UTF-8)"), std::string::npos)
      << r.err;
}
