// Tests for deepsig/io/bvh.hpp: the reader on real and malformed files (exact messages),
// line-ending and spelling tolerance, the writer's layout and preconditions, exact round
// trips, and the fast number path against std::from_chars.
#include <deepsig/io/bvh.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace {

namespace fs = std::filesystem;
using deepsig::Clip;
using deepsig::DofKind;

// A small file: a 6-channel root, a joint with an End Site and a ZXY order, and a leaf joint
// without an End Site (which the reader must accept).
constexpr std::string_view kSmall =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "\tOFFSET 0 0 0\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    "\tJOINT Chest\n"
    "\t{\n"
    "\t\tOFFSET 0 5 0\n"
    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
    "\t\tEnd Site\n"
    "\t\t{\n"
    "\t\t\tOFFSET 0 3 0\n"
    "\t\t}\n"
    "\t}\n"
    "\tJOINT Leg\n"
    "\t{\n"
    "\t\tOFFSET 1 -2 0\n"
    "\t\tCHANNELS 3 Zrotation Yrotation Xrotation\n"
    "\t}\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.0333333\n"
    "0 10 0 0 0 0 1 2 3 4 5 6\n"
    "0.5 10 -0.25 1.5 -2 3e-2 1 2 3 4 5 6\n";

std::string replace_all(std::string s, std::string_view from, std::string_view to) {
  std::size_t pos = 0;
  while ((pos = s.find(from, pos)) != std::string::npos) {
    s.replace(pos, from.size(), to);
    pos += to.size();
  }
  return s;
}

// what() of the deepsig::error that parsing `text` throws, or a marker when it does not.
std::string parse_message(std::string_view text, const std::string& file) {
  try {
    (void)deepsig::parse_bvh(text, file);
  } catch (const deepsig::parse_error& e) {
    return e.what();
  } catch (const deepsig::error& e) {
    return std::string("(not a parse_error) ") + e.what();
  }
  return "(no error)";
}

void expect_same_skeleton(const deepsig::Skeleton& a, const deepsig::Skeleton& b) {
  EXPECT_EQ(a.name(), b.name());
  EXPECT_EQ(a.format(), b.format());
  ASSERT_EQ(a.joint_count(), b.joint_count());
  ASSERT_EQ(a.dof_count(), b.dof_count());
  for (std::size_t i = 0; i < a.joint_count(); ++i) {
    const deepsig::Joint& x = a.joint(i);
    const deepsig::Joint& y = b.joint(i);
    EXPECT_EQ(x.name, y.name) << i;
    EXPECT_EQ(x.parent, y.parent) << x.name;
    EXPECT_EQ(x.end_site, y.end_site) << x.name;
    EXPECT_EQ(x.offset, y.offset) << x.name;
    EXPECT_EQ(x.first_dof, y.first_dof) << x.name;
    ASSERT_EQ(x.dof_count, y.dof_count) << x.name;
    for (std::uint8_t k = 0; k < x.dof_count; ++k) EXPECT_EQ(x.dofs[k], y.dofs[k]) << x.name;
    EXPECT_EQ(x.convention, y.convention) << x.name;
  }
}

void expect_same_motion(const deepsig::Motion& a, const deepsig::Motion& b) {
  EXPECT_EQ(a.frames(), b.frames());
  EXPECT_EQ(a.dofs(), b.dofs());
  EXPECT_EQ(a.frame_time(), b.frame_time());
  ASSERT_EQ(a.values().size(), b.values().size());
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < a.values().size(); ++i) mismatches += a.values()[i] != b.values()[i] ? 1 : 0;
  EXPECT_EQ(mismatches, 0u);
}

// The corpus folder, or empty when DEEPSIG_DATA is not set.
fs::path corpus_dir() {
  const char* env = std::getenv("DEEPSIG_DATA");
  if (env == nullptr || *env == '\0') return {};
  return fs::path(env) / "cmu" / "bvh";
}

std::vector<fs::path> corpus_files() {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(corpus_dir())) {
    if (e.path().extension() == ".bvh") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

#define SKIP_WITHOUT_CORPUS()                                                                \
  do {                                                                                       \
    if (corpus_dir().empty()) GTEST_SKIP() << "DEEPSIG_DATA not set; set it to the folder " \
                                              "holding cmu/bvh (e.g. /work/shared/data)";    \
    if (!fs::is_directory(corpus_dir())) GTEST_SKIP() << corpus_dir() << " does not exist";  \
  } while (0)

// ---- the reader on a small file ------------------------------------------------------------

TEST(BvhRead, SmallFileMapsOntoTheJointModel) {
  const Clip c = deepsig::parse_bvh(kSmall, "small.bvh");
  const deepsig::Skeleton& s = c.skeleton;
  EXPECT_EQ(s.name(), "Hips");
  EXPECT_EQ(s.format(), deepsig::SourceFormat::bvh);
  EXPECT_EQ(s.length_unit(), 1.0);
  ASSERT_EQ(s.joint_count(), 4u);
  EXPECT_EQ(s.bone_count(), 3u);
  EXPECT_EQ(s.dof_count(), 12u);

  EXPECT_EQ(s.joint(0).name, "Hips");
  EXPECT_EQ(s.joint(0).parent, -1);
  EXPECT_EQ(s.joint(1).name, "Chest");
  EXPECT_EQ(s.joint(1).parent, 0);
  EXPECT_EQ(s.joint(1).offset, (deepsig::Vec3{0, 5, 0}));
  EXPECT_EQ(s.joint(2).name, "Chest_end");
  EXPECT_TRUE(s.joint(2).end_site);
  EXPECT_EQ(s.joint(2).parent, 1);
  EXPECT_EQ(s.joint(2).dof_count, 0);
  EXPECT_EQ(s.joint(2).offset, (deepsig::Vec3{0, 3, 0}));
  EXPECT_EQ(s.joint(3).name, "Leg");
  EXPECT_FALSE(s.joint(3).end_site);
  EXPECT_EQ(s.joint(3).parent, 0);
  EXPECT_EQ(s.joint(3).offset, (deepsig::Vec3{1, -2, 0}));

  // Channels in file order; every joint uses the BVH (matrix order) convention, no axis.
  const std::vector<DofKind> root(s.joint(0).dof_kinds().begin(), s.joint(0).dof_kinds().end());
  EXPECT_EQ(root, (std::vector<DofKind>{DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz, DofKind::ry,
                                         DofKind::rx}));
  const std::vector<DofKind> chest(s.joint(1).dof_kinds().begin(), s.joint(1).dof_kinds().end());
  EXPECT_EQ(chest, (std::vector<DofKind>{DofKind::rz, DofKind::rx, DofKind::ry}));
  for (const deepsig::Joint& j : s.joints()) {
    EXPECT_EQ(j.convention, deepsig::RotationConvention::matrix_order) << j.name;
    EXPECT_EQ(j.axis_degrees, deepsig::Vec3{}) << j.name;
  }
  // M = Rz Rx Ry for Chest: rotation_order lists DOF positions in matrix-product order.
  EXPECT_EQ(s.joint(1).rotation_order, (std::array<std::uint8_t, 3>{0, 1, 2}));
  EXPECT_EQ(s.find_dof("Chest", DofKind::rx), std::optional<std::size_t>(7));

  EXPECT_EQ(c.motion.frames(), 2u);
  EXPECT_EQ(c.motion.dofs(), 12u);
  EXPECT_EQ(c.motion.frame_time(), 0.0333333);
  EXPECT_EQ(c.motion(1, 0), 0.5);
  EXPECT_EQ(c.motion(1, 2), -0.25);
  EXPECT_EQ(c.motion(1, 5), 3e-2);
  EXPECT_EQ(c.motion(1, 11), 6.0);
}

TEST(BvhRead, LineEndingsAndSpellingsParseTheSame) {
  const Clip ref = deepsig::parse_bvh(kSmall, "lf");
  const std::string lf(kSmall);
  std::string mixed;  // alternate CRLF, LF and CR line ends
  int k = 0;
  for (char ch : lf) {
    if (ch != '\n') {
      mixed += ch;
      continue;
    }
    mixed += (k % 3 == 0) ? "\r\n" : (k % 3 == 1 ? "\n" : "\r");
    ++k;
  }
  std::string lower = lf;
  for (std::string_view kw : {"HIERARCHY", "ROOT", "JOINT", "OFFSET", "CHANNELS", "End Site", "MOTION",
                              "Frames:", "Frame Time:", "Xposition", "Zrotation"}) {
    std::string l(kw);
    for (char& ch : l) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    lower = replace_all(lower, kw, l);
  }
  const std::vector<std::pair<std::string, std::string>> variants = {
      {"crlf", replace_all(lf, "\n", "\r\n")},
      {"cr", replace_all(lf, "\n", "\r")},
      {"mixed", mixed},
      {"lower-case keywords", lower},
      {"upper-case keywords", replace_all(replace_all(lf, "Frames:", "FRAMES:"), "End Site", "END SITE")},
      {"spaced colons", replace_all(replace_all(lf, "Frames:", "Frames :"), "Frame Time:", "Frame Time :")},
      {"glued label", replace_all(lf, "Frame Time:", "FrameTime:")},
      {"spaces for tabs, trailing blanks", replace_all(replace_all(lf, "\t", "    "), "\n", " \t\n")},
      {"byte order mark", "\xEF\xBB\xBF" + lf},
      {"brace on the joint line", replace_all(lf, "JOINT Leg\n\t{", "JOINT Leg {")},
      {"values wrapped across lines", replace_all(lf, "0 0 0 1 2 3", "0 0 0\n1 2 3")},
      {"no final line end", lf.substr(0, lf.size() - 1)},
  };
  for (const auto& [label, text] : variants) {
    SCOPED_TRACE(label);
    Clip c;
    EXPECT_NO_THROW(c = deepsig::parse_bvh(text, label)) << parse_message(text, label);
    expect_same_skeleton(c.skeleton, ref.skeleton);
    expect_same_motion(c.motion, ref.motion);
  }
}

TEST(BvhRead, NamesKeepInnerBlanksAndNonUtf8Bytes) {
  std::string text = replace_all(std::string(kSmall), "JOINT Chest", "JOINT Upper \xFC" "Chest  ");
  const Clip c = deepsig::parse_bvh(text, "names.bvh");
  EXPECT_EQ(c.skeleton.joint(1).name, "Upper \xFC" "Chest");
  EXPECT_EQ(c.skeleton.joint(2).name, "Upper \xFC" "Chest_end");
  // Messages escape such bytes so they stay one readable line.
  text = replace_all(text, "Zrotation Xrotation Yrotation", "Zrotation Xrotation");
  EXPECT_EQ(parse_message(text, "names.bvh"),
            "names.bvh:9:33: error: joint 'Upper \\xfcChest' declares 3 channels but lists 2; found end of line");
}

// A name that would end in a standalone "{" after the block's brace is taken off: the writer
// could not tell it from the brace (found by fuzz_bvh: `JOINT L<tab>{<tab>{` read as 'L\t{').
TEST(BvhRead, ASecondBraceAfterAJointNameIsAnError) {
  const std::string tab = replace_all(std::string(kSmall), "\tJOINT Chest\n\t{\n", "\tJOINT L\t{\t{\n");
  EXPECT_EQ(parse_message(tab, "brace.bvh"), "brace.bvh:6:10: error: joint 'L\\x09{' has a second '{' after its name");
  const std::string spaces = replace_all(std::string(kSmall), "\tJOINT Chest\n\t{\n", "\tJOINT Chest { {\n");
  EXPECT_EQ(parse_message(spaces, "brace.bvh"), "brace.bvh:6:14: error: joint 'Chest {' has a second '{' after its name");
  // One brace on the name's line still opens the block.
  const std::string one = replace_all(std::string(kSmall), "\tJOINT Chest\n\t{\n", "\tJOINT Chest {\n");
  EXPECT_EQ(deepsig::parse_bvh(one, "one.bvh").skeleton.joint(1).name, "Chest");
}

// ---- exact messages for malformed files (tests/data/bad/) ----------------------------------

struct BadFile {
  const char* file;
  const char* message;
};

TEST(BvhRead, MalformedFilesGiveExactMessages) {
  const BadFile cases[] = {
      {"empty.bvh", "empty.bvh:1:1: error: empty file (expected HIERARCHY)"},
      {"not_bvh.bvh", "not_bvh.bvh:1:1: error: expected HIERARCHY, found 'P3'"},
      {"five_channels.bvh", "five_channels.bvh:9:12: error: joint 'Chest' has 5 channels; BVH joints have 3 or 6"},
      {"zero_channels.bvh", "zero_channels.bvh:9:12: error: joint 'Chest' has 0 channels; BVH joints have 3 or 6"},
      {"seven_channels.bvh", "seven_channels.bvh:5:11: error: joint 'Hips' has 7 channels; BVH joints have 3 or 6"},
      {"no_channels.bvh", "no_channels.bvh:15:2: error: joint 'Leg' has no CHANNELS; BVH joints have 3 or 6"},
      {"unknown_channel.bvh",
       "unknown_channel.bvh:18:24: error: unknown channel 'Wrotation' in joint 'Leg' (expected Xposition, "
       "Yposition, Zposition, Xrotation, Yrotation or Zrotation)"},
      {"repeated_channel.bvh", "repeated_channel.bvh:18:34: error: joint 'Leg' lists channel 'zrotation' twice"},
      {"missing_open_brace.bvh", "missing_open_brace.bvh:16:3: error: expected '{' after joint 'Leg', found 'OFFSET'"},
      {"missing_close_brace.bvh", "missing_close_brace.bvh:20:1: error: missing '}' for joint 'Hips' before MOTION"},
      {"truncated_hierarchy.bvh", "truncated_hierarchy.bvh:18:1: error: file ends inside joint 'Leg' (missing '}')"},
      {"duplicate_joint.bvh", "duplicate_joint.bvh:15:8: error: joint 'Chest' is defined twice (first at line 6)"},
      {"second_root.bvh",
       "second_root.bvh:21:1: error: second ROOT 'Hips2'; files with more than one skeleton are not supported"},
      {"missing_motion.bvh", "missing_motion.bvh:21:1: error: missing MOTION section after the hierarchy"},
      {"missing_frames.bvh", "missing_frames.bvh:22:1: error: expected 'Frames:', found 'Frame'"},
      {"huge_frame_count.bvh",
       "huge_frame_count.bvh:22:9: error: frame count 99999999999 is larger than the file can hold"},
      {"negative_frame_time.bvh", "negative_frame_time.bvh:23:13: error: frame time '-0.0333333' must be positive"},
      {"zero_frame_time.bvh", "zero_frame_time.bvh:23:13: error: frame time '0' must be positive"},
      {"truncated_motion.bvh", "truncated_motion.bvh:26:1: error: file ends after 1 of 3 frames"},
      {"not_a_number.bvh",
       "not_a_number.bvh:25:21: error: frame 2: expected a number for channel Hips.Xrotation, found '3e-2x'"},
      {"nan_value.bvh", "nan_value.bvh:25:5: error: frame 2: value 'NaN' for channel Hips.Yposition is not finite"},
      {"inf_value.bvh", "inf_value.bvh:25:8: error: frame 2: value '-inf' for channel Hips.Zposition is not finite"},
      {"out_of_range_value.bvh",
       "out_of_range_value.bvh:25:8: error: frame 2: value '1e999' for channel Hips.Zposition is out of range"},
      {"extra_values.bvh",
       "extra_values.bvh:24:26: error: frame 1 has more values than the 12 channels of the hierarchy: '7' is value 13"},
      {"tiny_frame_time.bvh",
       "tiny_frame_time.bvh:23:13: error: frame time '4e-320' is too small (1 / frame time is not a finite frame rate)"},
      {"huge_frame_time.bvh",
       "huge_frame_time.bvh:23:13: error: frame time '1e308' is too large (2 frames last longer than a double can "
       "hold)"},
      {"utf16le_bom.bvh", "utf16le_bom.bvh:1:1: error: UTF-16 is not supported (convert the file to UTF-8)"},
  };
  const fs::path dir = fs::path(DEEPSIG_TEST_DATA_DIR) / "bad";
  for (const BadFile& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string text = deepsig::read_file(dir / c.file);
    EXPECT_STREQ(parse_message(text, c.file).c_str(), c.message);
  }
  // Every file in bad/ is covered by the table above.
  std::size_t on_disk = 0;
  for (const auto& e : fs::directory_iterator(dir)) on_disk += e.path().extension() == ".bvh" ? 1 : 0;
  EXPECT_EQ(on_disk, std::size(cases));
}

// A frame time must give a finite frame rate and duration: before, 4e-320 read as an infinite
// rate and 1e308 as an infinite duration (which `deepsig info --json` printed as `inf`).
TEST(BvhRead, FrameTimeGivesAFiniteRateAndDuration) {
  const std::string s(kSmall);
  auto with_time = [&](const char* t) { return replace_all(s, "Frame Time: 0.0333333", std::string("Frame Time: ") + t); };
  EXPECT_EQ(parse_message(with_time("4e-320"), "t.bvh"),
            "t.bvh:23:13: error: frame time '4e-320' is too small (1 / frame time is not a finite frame rate)");
  EXPECT_EQ(parse_message(with_time("1e308"), "t.bvh"),
            "t.bvh:23:13: error: frame time '1e308' is too large (2 frames last longer than a double can hold)");
  // The smallest frame time with a finite rate, and a huge one with a finite duration, read.
  const Clip small = deepsig::parse_bvh(with_time("1e-300"), "t.bvh");
  EXPECT_TRUE(std::isfinite(small.motion.fps()));
  const Clip large = deepsig::parse_bvh(with_time("1e300"), "t.bvh");
  EXPECT_TRUE(std::isfinite(large.motion.duration()));
  EXPECT_GT(large.motion.fps(), 0.0);
  // With no frames, a huge frame time has a zero duration and a positive rate.
  std::string none = replace_all(with_time("1e308"), "Frames: 2", "Frames: 0");
  none = none.substr(0, none.find("Frame Time: 1e308") + std::string("Frame Time: 1e308\n").size());
  EXPECT_EQ(deepsig::parse_bvh(none, "t.bvh").motion.duration(), 0.0);
}

// A UTF-8 byte order mark is skipped; UTF-16 and UTF-32 files (with a mark, or UTF-16 without
// one) are refused with a message that says so, instead of "expected HIERARCHY, found '\xff...".
TEST(BvhRead, ByteOrderMarksAndUtf16) {
  const std::string s(kSmall);
  const Clip plain = deepsig::parse_bvh(s, "t.bvh");
  const Clip bom = deepsig::parse_bvh("\xEF\xBB\xBF" + s, "t.bvh");
  expect_same_skeleton(plain.skeleton, bom.skeleton);
  expect_same_motion(plain.motion, bom.motion);
  auto utf16 = [&](bool big_endian) {
    std::string out;
    for (const char c : s) {
      if (big_endian) out += '\0';
      out += c;
      if (!big_endian) out += '\0';
    }
    return out;
  };
  const std::string utf16_message = "t.bvh:1:1: error: UTF-16 is not supported (convert the file to UTF-8)";
  EXPECT_EQ(parse_message("\xFF\xFE" + utf16(false), "t.bvh"), utf16_message);
  EXPECT_EQ(parse_message("\xFE\xFF" + utf16(true), "t.bvh"), utf16_message);
  EXPECT_EQ(parse_message(utf16(false), "t.bvh"), utf16_message);
  EXPECT_EQ(parse_message(utf16(true), "t.bvh"), utf16_message);
  EXPECT_EQ(parse_message(std::string("\xFF\xFE\0\0H\0\0\0", 8), "t.bvh"),
            "t.bvh:1:1: error: UTF-32 is not supported (convert the file to UTF-8)");
  // A NUL later in the file is an unexpected byte where it stands, not "UTF-16".
  EXPECT_EQ(parse_message(std::string("HIERARCHY\nROOT\0", 15), "t.bvh").find("UTF-16"), std::string::npos);
}

TEST(BvhRead, MoreMalformedInputs) {
  const std::string s(kSmall);
  const std::pair<std::string, const char*> cases[] = {
      {replace_all(s, "OFFSET 0 5 0", "OFFSET 0 5"),
       "x.bvh:8:13: error: OFFSET of joint 'Chest' needs 3 numbers, found end of line"},
      {replace_all(s, "OFFSET 0 5 0", "OFFSET 0 five 0"), "x.bvh:8:12: error: expected OFFSET value, found 'five'"},
      {replace_all(s, "\t\tOFFSET 0 5 0\n", ""), "x.bvh:13:2: error: joint 'Chest' has no OFFSET"},
      {replace_all(s, "\t\t\tOFFSET 0 3 0\n", ""), "x.bvh:12:3: error: End Site of joint 'Chest' has no OFFSET"},
      {replace_all(s, "\t\t\tOFFSET 0 3 0\n", "\t\t\tOFFSET 0 3 0\n\t\t\tCHANNELS 3 Xrotation Yrotation Zrotation\n"),
       "x.bvh:13:4: error: End Site of joint 'Chest' cannot have CHANNELS"},
      {replace_all(s, "Zrotation Xrotation Yrotation", "Zrotation Xrotation Yrotation Xposition"),
       "x.bvh:9:44: error: joint 'Chest' declares 3 channels but lists more ('Xposition')"},
      {replace_all(s, "CHANNELS 3 Zrotation Xrotation", "CHANNELS three Zrotation Xrotation"),
       "x.bvh:9:12: error: expected channel count, found 'three'"},
      {replace_all(s, "JOINT Leg", "JOINT"), "x.bvh:15:7: error: expected a joint name after 'JOINT', found end of line"},
      {replace_all(s, "End Site", "End Point"), "x.bvh:10:7: error: expected 'Site' after 'End', found 'Point'"},
      {replace_all(s, "\tJOINT Leg", "\tBONE Leg"),
       "x.bvh:15:2: error: unexpected 'BONE' in joint 'Hips' (expected OFFSET, CHANNELS, JOINT, End Site or '}')"},
      {replace_all(s, "HIERARCHY\nROOT", "HIERARCHY\nJOINT"), "x.bvh:2:1: error: expected ROOT, found 'JOINT'"},
      {"HIERARCHY\n", "x.bvh:2:1: error: expected ROOT, found end of file"},
      {" \r\n\t\n", "x.bvh:3:1: error: empty file (expected HIERARCHY)"},
      {replace_all(s, "MOTION", "MOTIONS"), "x.bvh:21:1: error: expected MOTION after the hierarchy, found 'MOTIONS'"},
      {replace_all(s, "Frames: 2", "Frames: -2"), "x.bvh:22:9: error: expected frame count, found '-2'"},
      {replace_all(s, "Frames: 2", "Frames: 99999999999999999999999"),
       "x.bvh:22:9: error: frame count '99999999999999999999999' is too large (at most 18446744073709551615)"},
      {replace_all(s, "Frame Time: 0.0333333", "Frame Time: nan"), "x.bvh:23:13: error: frame time 'nan' is not finite"},
      {replace_all(s, "Frame Time: 0.0333333", "Frame Time:"),
       "x.bvh:23:12: error: expected frame time, found end of line"},
      {replace_all(s, "0.5 10", "0.5 +"), "x.bvh:25:5: error: frame 2: expected a number for channel Hips.Yposition, found '+'"},
      {replace_all(s, "0.5 10", "0.5 +-1"),
       "x.bvh:25:5: error: frame 2: expected a number for channel Hips.Yposition, found '+-1'"},
      {replace_all(s, "0.5 10", "0.5 0x10"),
       "x.bvh:25:5: error: frame 2: expected a number for channel Hips.Yposition, found '0x10'"},
      {replace_all(s, "\n0.5 10 -0.25 1.5 -2 3e-2 1 2 3 4 5 6\n", "\n0.5000000000 10.0000000000 -0.2500000000\n"),
       "x.bvh:26:1: error: file ends after 1 of 2 frames"},
      {replace_all(s, "\n0.5 10 -0.25 1.5 -2 3e-2 1 2 3 4 5 6\n", "\n"),
       "x.bvh:22:9: error: frame count 2 is larger than the file can hold"},
      // A short or long frame line before the end is reported at that line, not at the end.
      {replace_all(s, "0 10 0 0 0 0 1 2 3 4 5 6\n", "0 10 0 0 0 0 1 2 3 4 5\n"),
       "x.bvh:24:23: error: frame 1 has 11 values, the hierarchy has 12 channels"},
      {replace_all(s, "0 10 0 0 0 0 1 2 3 4 5 6\n", "0 10 0 0 0 0 1 2 3 4 5\r\n\r\n"),
       "x.bvh:24:23: error: frame 1 has 11 values, the hierarchy has 12 channels"},
      // One value too many on the first line and one too few on the second: the total is
      // right, but every channel after the first frame would be shifted.
      {replace_all(replace_all(s, "0 10 0 0 0 0 1 2 3 4 5 6\n", "0 10 0 0 0 0 1 2 3 4 5 6 7\n"), " 4 5 6\n", " 4 5\n"),
       "x.bvh:24:26: error: frame 1 has more values than the 12 channels of the hierarchy: '7' is value 13"},
      // The same with CR-only line ends: the lines are still told apart.
      {replace_all(replace_all(s, "0 10 0 0 0 0 1 2 3 4 5 6\n", "0 10 0 0 0 0 1 2 3 4 5\n"), "\n", "\r"),
       "x.bvh:24:23: error: frame 1 has 11 values, the hierarchy has 12 channels"},
      {replace_all(s, "-2 3e-2 1 2 3 4 5 6\n", "-2 3e-2 1 2 3 4 5 6 7 8\n"),
       "x.bvh:25:38: error: frame 2 has more values than the 12 channels of the hierarchy: '7' is value 13"},
  };
  for (const auto& [text, message] : cases) EXPECT_STREQ(parse_message(text, "x.bvh").c_str(), message);
}

// A frame may be wrapped over several lines, and lines may end in CR only: the values read the
// same as from the one-line-per-frame original.
TEST(BvhRead, WrappedFramesAndBareCarriageReturns) {
  const std::string s(kSmall);
  const Clip want = deepsig::parse_bvh(kSmall, "small.bvh");
  const std::string wrapped = replace_all(replace_all(s, "0 1 2 3 4 5 6\n", "0\n1 2 3\n4 5 6\n"), "-2 3e-2", "-2\t\n  3e-2");
  const std::string bare_cr = replace_all(s, "\n", "\r");
  for (const std::string* text : {&wrapped, &bare_cr}) {
    const Clip got = deepsig::parse_bvh(*text, "x.bvh");
    ASSERT_EQ(got.motion.frames(), 2u);
    for (std::size_t f = 0; f < 2; ++f) {
      for (std::size_t c = 0; c < 12; ++c) EXPECT_EQ(got.motion.frame(f)[c], want.motion.frame(f)[c]) << f << "," << c;
    }
  }
}

TEST(BvhRead, DeepNestingDoesNotRecurse) {
  // 5000 nested joints: an explicit stack, not the call stack, holds the open blocks.
  std::string text = "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n";
  constexpr int kDepth = 5000;
  for (int i = 1; i < kDepth; ++i) text += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n";
  for (int i = 0; i < kDepth; ++i) text += "}\n";
  text += "MOTION\nFrames: 0\nFrame Time: 0.01\n";
  const Clip c = deepsig::parse_bvh(text, "deep.bvh");
  EXPECT_EQ(c.skeleton.joint_count(), static_cast<std::size_t>(kDepth));
  EXPECT_EQ(c.skeleton.dof_count(), 3u * kDepth + 3u);
  EXPECT_EQ(c.motion.frames(), 0u);
  // The writer caps indentation at 32 tabs, so the output stays linear in the joint count
  // (uncapped, the average joint here would need about 5 lines x 2500 tabs).
  const std::string w = deepsig::write_bvh(c.skeleton, c.motion);
  EXPECT_LT(w.size(), 400u * kDepth);
  expect_same_skeleton(deepsig::parse_bvh(w, "w").skeleton, c.skeleton);
}

TEST(BvhRead, EveryPrefixEitherParsesOrThrowsParseError) {
  const std::string s(kSmall);
  std::size_t parsed = 0;
  for (std::size_t n = 0; n <= s.size(); ++n) {
    try {
      (void)deepsig::parse_bvh(std::string_view(s).substr(0, n), "p");
      ++parsed;
    } catch (const deepsig::parse_error&) {
    }
  }
  // Only the prefixes that end inside or after the last value's final digit, or in the
  // trailing line end, are complete files: the full text and the one without its '\n'.
  EXPECT_EQ(parsed, 2u);
}

TEST(BvhRead, ReadBvhNamesThePathAndReportsIoErrors) {
  const fs::path p = fs::path(DEEPSIG_TEST_DATA_DIR) / "bad" / "empty.bvh";
  try {
    (void)deepsig::read_bvh(p);
    ADD_FAILURE() << "no error";
  } catch (const deepsig::parse_error& e) {
    EXPECT_EQ(std::string(e.what()), p.string() + ":1:1: error: empty file (expected HIERARCHY)");
    EXPECT_EQ(e.file(), p.string());
  }
  EXPECT_THROW((void)deepsig::read_bvh(fs::path(DEEPSIG_TEST_DATA_DIR) / "no-such-file.bvh"), deepsig::io_error);
}

// ---- the fast number path agrees with std::from_chars ---------------------------------------

TEST(BvhRead, FastDecimalPathMatchesFromChars) {
  std::mt19937_64 rng(20150921);
  std::uniform_int_distribution<int> digits_dist(1, 19);
  std::uniform_int_distribution<int> digit(0, 9);
  std::uniform_int_distribution<int> exp_dist(-30, 30);
  std::uniform_int_distribution<int> shape(0, 5);
  std::size_t fast = 0;
  std::size_t mismatches = 0;
  for (int iter = 0; iter < 200000; ++iter) {
    std::string s;
    if (rng() & 1) s += '-';
    const int nd = digits_dist(rng);
    const int point = std::uniform_int_distribution<int>(0, nd)(rng);
    for (int i = 0; i < nd; ++i) {
      if (i == point && shape(rng) != 0) s += '.';
      s += static_cast<char>('0' + digit(rng));
    }
    if (shape(rng) == 0) s += "e" + std::to_string(exp_dist(rng));
    double expected = 0.0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), expected);
    ASSERT_EQ(r.ec, std::errc()) << s;
    double got = 0.0;
    const char* end = deepsig::detail::bvh_parse_decimal_fast(s.data(), s.data() + s.size(), got);
    if (end == nullptr) continue;
    ++fast;
    EXPECT_EQ(end, s.data() + s.size()) << s;
    if (std::bit_cast<std::uint64_t>(got) != std::bit_cast<std::uint64_t>(expected)) {
      ++mismatches;
      ADD_FAILURE() << s << ": fast " << got << " from_chars " << expected;
      if (mismatches > 5) break;
    }
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_GT(fast, 100000u);  // the fast path is taken for most of these inputs

  // Forms the fast path must decline (the general path handles or rejects them).
  for (std::string_view s : {"", "-", "+", ".", "-.", "1e", "1e+", "nan", "inf", "1x", "1e400", "1e-400",
                             "12345678901234567890", "9007199254740993", "1e23", "1.5e-23"}) {
    double v = 0.0;
    EXPECT_EQ(deepsig::detail::bvh_parse_decimal_fast(s.data(), s.data() + s.size(), v), nullptr) << s;
  }
  // Forms it takes, stopping at whitespace.
  for (std::string_view s : {"0", "-0", "+5", ".5", "5.", "-0.0000", "3e-2", "1E+22", "9007199254740992 "}) {
    double v = 0.0;
    double ref = 0.0;
    const std::string_view num = s.substr(0, s.find(' '));
    std::from_chars(num.data() + (num[0] == '+' ? 1 : 0), num.data() + num.size(), ref);
    const char* end = deepsig::detail::bvh_parse_decimal_fast(s.data(), s.data() + s.size(), v);
    ASSERT_NE(end, nullptr) << s;
    EXPECT_EQ(end, num.data() + num.size()) << s;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(v), std::bit_cast<std::uint64_t>(ref)) << s;
  }
}

// ---- the writer -------------------------------------------------------------------------------

TEST(BvhWrite, StandardLayout) {
  const Clip c = deepsig::parse_bvh(kSmall, "small.bvh");
  const std::string expected =
      "HIERARCHY\n"
      "ROOT Hips\n"
      "{\n"
      "\tOFFSET 0 0 0\n"
      "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
      "\tJOINT Chest\n"
      "\t{\n"
      "\t\tOFFSET 0 5 0\n"
      "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
      "\t\tEnd Site\n"
      "\t\t{\n"
      "\t\t\tOFFSET 0 3 0\n"
      "\t\t}\n"
      "\t}\n"
      "\tJOINT Leg\n"
      "\t{\n"
      "\t\tOFFSET 1 -2 0\n"
      "\t\tCHANNELS 3 Zrotation Yrotation Xrotation\n"
      "\t}\n"
      "}\n"
      "MOTION\n"
      "Frames: 2\n"
      "Frame Time: 0.0333333\n"
      "0 10 0 0 0 0 1 2 3 4 5 6\n"
      "0.5 10 -0.25 1.5 -2 0.03 1 2 3 4 5 6\n";
  EXPECT_EQ(deepsig::write_bvh(c.skeleton, c.motion), expected);
}

TEST(BvhWrite, ShortestRoundTripNumbersAreExact) {
  const Clip c = deepsig::parse_bvh(kSmall, "small.bvh");
  deepsig::Motion m = c.motion;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  for (double& v : m.values()) v = u(rng);
  m.values()[0] = 5e-324;      // smallest subnormal
  m.values()[1] = -0.0;
  m.values()[2] = 1.7976931348623157e308;
  m.set_frame_time(1.0 / 120.0);
  const Clip back = deepsig::parse_bvh(deepsig::write_bvh(c.skeleton, m), "w");
  expect_same_skeleton(back.skeleton, c.skeleton);
  expect_same_motion(back.motion, m);
  EXPECT_TRUE(std::signbit(back.motion.values()[1]));
}

deepsig::RawJoint raw_joint(std::string name, std::int32_t parent, std::vector<DofKind> dofs) {
  deepsig::RawJoint j;
  j.name = std::move(name);
  j.parent = parent;
  j.dofs = std::move(dofs);
  j.convention = deepsig::RotationConvention::matrix_order;
  return j;
}

const std::vector<DofKind> kRot{DofKind::rz, DofKind::ry, DofKind::rx};
const std::vector<DofKind> kRoot{DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz, DofKind::ry, DofKind::rx};

TEST(BvhWrite, NonDepthFirstSkeletonsAreWrittenDepthFirst) {
  // Breadth-first order: root, A, B, A1. The file lists root, A, A1, B, and the frame
  // columns follow, so every value lands on the same joint and channel.
  deepsig::RawSkeleton raw;
  raw.name = "root";
  raw.format = deepsig::SourceFormat::bvh;
  raw.joints = {raw_joint("root", -1, kRoot), raw_joint("A", 0, kRot), raw_joint("B", 0, kRot),
                raw_joint("A1", 1, kRot)};
  raw.joints[3].offset = {0, 1, 2};
  const deepsig::Skeleton s = deepsig::build_skeleton(raw);
  deepsig::Motion m(3, s.dof_count(), 0.01);
  for (std::size_t i = 0; i < m.values().size(); ++i) m.values()[i] = static_cast<double>(i);
  const Clip back = deepsig::parse_bvh(deepsig::write_bvh(s, m), "w");
  ASSERT_EQ(back.skeleton.joint_count(), 4u);
  EXPECT_EQ(back.skeleton.joint(2).name, "A1");
  EXPECT_EQ(back.skeleton.joint(2).parent, 1);
  EXPECT_EQ(back.skeleton.joint(2).offset, (deepsig::Vec3{0, 1, 2}));
  EXPECT_EQ(back.skeleton.joint(3).name, "B");
  EXPECT_EQ(back.skeleton.joint(3).parent, 0);
  for (std::size_t f = 0; f < m.frames(); ++f) {
    for (std::size_t d = 0; d < s.dof_count(); ++d) {
      const auto bd = back.skeleton.find_dof(s.joint(s.dof_joint(d)).name, s.dof_kind(d));
      ASSERT_TRUE(bd.has_value());
      EXPECT_EQ(back.motion(f, *bd), m(f, d)) << s.dof_label(d);
    }
  }
}

std::string write_message(const deepsig::Skeleton& s, const deepsig::Motion& m) {
  try {
    (void)deepsig::write_bvh(s, m);
  } catch (const deepsig::skeleton_error& e) {
    return std::string("skeleton_error: ") + e.what();
  } catch (const deepsig::error& e) {
    return std::string("error: ") + e.what();
  }
  return "(no error)";
}

TEST(BvhWrite, PreconditionsNameTheJoint) {
  auto build = [](auto edit) {
    deepsig::RawSkeleton raw;
    raw.name = "S";
    raw.joints = {raw_joint("root", -1, kRoot), raw_joint("arm", 0, kRot)};
    edit(raw);
    return deepsig::build_skeleton(raw);
  };
  auto motion_for = [](const deepsig::Skeleton& s) { return deepsig::Motion(1, s.dof_count(), 0.01); };

  const auto two = build([](deepsig::RawSkeleton& r) { r.joints[1].dofs = {DofKind::rx, DofKind::rz}; });
  EXPECT_EQ(write_message(two, motion_for(two)),
            "skeleton_error: write_bvh: skeleton 'S': joint 'arm' has 2 DOFs; BVH joints have 3 or 6");
  const auto none = build([](deepsig::RawSkeleton& r) { r.joints[1].dofs.clear(); });
  EXPECT_EQ(write_message(none, motion_for(none)),
            "skeleton_error: write_bvh: skeleton 'S': joint 'arm' has 0 DOFs; BVH joints have 3 or 6");
  const auto asf = build([](deepsig::RawSkeleton& r) {
    r.joints[1].convention = deepsig::RotationConvention::first_applied_first;
  });
  EXPECT_EQ(write_message(asf, motion_for(asf)),
            "skeleton_error: write_bvh: skeleton 'S': joint 'arm' uses the ASF rotation convention; BVH needs "
            "matrix_order");
  const auto axis = build([](deepsig::RawSkeleton& r) { r.joints[1].axis_degrees = {0, 0, 20}; });
  EXPECT_EQ(write_message(axis, motion_for(axis)),
            "skeleton_error: write_bvh: skeleton 'S': joint 'arm' has a non-zero axis rotation, which BVH cannot "
            "express");
  const auto blank = build([](deepsig::RawSkeleton& r) { r.joints[1].name = "arm "; });
  EXPECT_EQ(write_message(blank, motion_for(blank)),
            "skeleton_error: write_bvh: skeleton 'S': joint 'arm ' has a name BVH cannot hold (empty, line ends, "
            "or surrounding blanks)");
  const auto eol = build([](deepsig::RawSkeleton& r) { r.joints[1].name = "a\nrm"; });
  EXPECT_NE(write_message(eol, motion_for(eol)).find("has a name BVH cannot hold"), std::string::npos);

  const auto ok = build([](deepsig::RawSkeleton&) {});
  EXPECT_EQ(write_message(ok, deepsig::Motion(1, 5, 0.01)),
            "skeleton_error: write_bvh: skeleton 'S' has 9 DOFs but the motion has 5 values per frame");
  EXPECT_EQ(write_message(ok, deepsig::Motion(1, 9, 0.0)),
            "error: write_bvh: frame time 0.000000 is not positive and finite");
  deepsig::Motion bad(2, 9, 0.01);
  bad(1, 4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(write_message(ok, bad), "error: write_bvh: frame 2, DOF root.ry is not finite");
  EXPECT_EQ(write_message(ok, deepsig::Motion(2, 9, 0.01)), "(no error)");
  EXPECT_EQ(write_message(deepsig::Skeleton{}, deepsig::Motion{}),
            "skeleton_error: write_bvh: skeleton '' has no joints");
}

TEST(BvhWrite, SaveBvhWritesAtomically) {
  const fs::path dir = fs::path(DEEPSIG_TEST_TMP_DIR) / "bvh_save";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path p = dir / "small.bvh";
  const Clip c = deepsig::parse_bvh(kSmall, "small.bvh");
  deepsig::save_bvh(p, c.skeleton, c.motion);
  const Clip back = deepsig::read_bvh(p);
  expect_same_skeleton(back.skeleton, c.skeleton);
  expect_same_motion(back.motion, c.motion);
  // A failing write leaves the existing file alone and no temporary behind.
  deepsig::Motion bad = c.motion;
  bad(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(deepsig::save_bvh(p, c.skeleton, bad), deepsig::error);
  EXPECT_EQ(deepsig::read_file(p), deepsig::write_bvh(c.skeleton, c.motion));
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1u);
  EXPECT_THROW(deepsig::save_bvh(dir / "no-such-dir" / "x.bvh", c.skeleton, c.motion), deepsig::io_error);
}

// ---- the corpus ($DEEPSIG_DATA/cmu/bvh) -------------------------------------------------------

TEST(BvhCorpus, EveryFileParses) {
  SKIP_WITHOUT_CORPUS();
  const auto files = corpus_files();
  EXPECT_GE(files.size(), 4u);
  for (const fs::path& p : files) {
    SCOPED_TRACE(p.string());
    Clip c;
    EXPECT_NO_THROW(c = deepsig::read_bvh(p));
    EXPECT_GT(c.motion.frames(), 0u);
    EXPECT_EQ(c.motion.dofs(), c.skeleton.dof_count());
  }
}

// Sum of the CHANNELS counts and number of CHANNELS lines, read straight from the text.
std::pair<std::size_t, std::size_t> count_channels(const std::string& text) {
  std::size_t lines = 0;
  std::size_t total = 0;
  for (std::size_t pos = text.find("CHANNELS"); pos != std::string::npos; pos = text.find("CHANNELS", pos + 1)) {
    ++lines;
    total += static_cast<std::size_t>(std::strtoul(text.c_str() + pos + 8, nullptr, 10));
  }
  return {lines, total};
}

TEST(BvhCorpus, Cmu01_01) {
  SKIP_WITHOUT_CORPUS();
  const fs::path p = corpus_dir() / "01_01.bvh";
  const std::string text = deepsig::read_file(p);
  const auto [channel_lines, channel_total] = count_channels(text);
  EXPECT_EQ(channel_lines, 31u);
  EXPECT_EQ(channel_total, 96u);  // 6 + 30 * 3

  const Clip c = deepsig::parse_bvh(text, p.string());
  EXPECT_EQ(c.skeleton.name(), "Hips");
  EXPECT_EQ(c.skeleton.bone_count(), 31u);
  EXPECT_EQ(c.skeleton.joint_count() - c.skeleton.bone_count(), 7u);  // End Sites
  EXPECT_EQ(c.skeleton.dof_count(), 96u);
  EXPECT_EQ(c.motion.frames(), 2752u);  // the added T-pose + the 2751 frames of 01_01.amc
  EXPECT_EQ(c.motion.frame_time(), 0.0083333);
  EXPECT_EQ(c.skeleton.joint(2).name, "LeftUpLeg");
  EXPECT_EQ(c.skeleton.joint(2).offset, (deepsig::Vec3{1.36306, -1.79463, 0.83929}));
  // Frame 1 is the T-pose (upper legs -17 / +17 degrees), frame 2 starts the capture.
  EXPECT_EQ(c.motion(0, 9), -17.0);
  EXPECT_EQ(c.motion(0, 24), 17.0);
  EXPECT_EQ(c.motion(1, 0), 9.3722);
  EXPECT_EQ(c.motion(1, 3), -3.2316);
  EXPECT_EQ(c.motion(1, 95), -1.4054);
  // The last value is the file's last number.
  std::size_t last = text.find_last_not_of(" \t\r\n");
  last = text.find_last_of(" \t\r\n", last) + 1;
  EXPECT_EQ(c.motion(2751, 95), std::strtod(text.c_str() + last, nullptr));
}

TEST(BvhCorpus, Cmu131MixedLineEnds) {
  SKIP_WITHOUT_CORPUS();
  for (const char* name : {"131_01.bvh", "131_02.bvh", "131_03.bvh"}) {
    SCOPED_TRACE(name);
    const std::string text = deepsig::read_file(corpus_dir() / name);
    // The file really mixes CRLF and bare LF, so this test cannot pass vacuously.
    std::size_t crlf = 0;
    std::size_t lf = 0;
    for (std::size_t i = 0; i < text.size(); ++i) {
      if (text[i] == '\n') (i > 0 && text[i - 1] == '\r' ? crlf : lf) += 1;
    }
    EXPECT_GT(crlf, 0u);
    EXPECT_GT(lf, 0u);
    const Clip c = deepsig::parse_bvh(text, name);
    const std::size_t at = text.find("Frames:");
    ASSERT_NE(at, std::string::npos);
    EXPECT_EQ(c.motion.frames(), std::strtoul(text.c_str() + at + 7, nullptr, 10));
    EXPECT_EQ(c.skeleton.dof_count(), count_channels(text).second);
    // The mixed ends in the hierarchy do not disturb it: the same file with LF only parses the same.
    const Clip lf_only = deepsig::parse_bvh(replace_all(text, "\r\n", "\n"), name);
    expect_same_skeleton(c.skeleton, lf_only.skeleton);
    expect_same_motion(c.motion, lf_only.motion);
  }
}

TEST(BvhCorpus, RoundTripIsExact) {
  SKIP_WITHOUT_CORPUS();
  for (const fs::path& p : corpus_files()) {
    SCOPED_TRACE(p.string());
    const Clip a = deepsig::read_bvh(p);
    const std::string written = deepsig::write_bvh(a.skeleton, a.motion);
    const Clip b = deepsig::parse_bvh(written, "written");
    expect_same_skeleton(a.skeleton, b.skeleton);
    expect_same_motion(a.motion, b.motion);
    // Writing is a fixed point after one round.
    EXPECT_EQ(deepsig::write_bvh(b.skeleton, b.motion), written);
  }
}

TEST(BvhCorpus, TruncatedFileReportsCompleteFrames) {
  SKIP_WITHOUT_CORPUS();
  std::string text = deepsig::read_file(corpus_dir() / "01_01.bvh");
  text = replace_all(text, "Frames: 2752", "Frames: 100");
  // Keep the header and the first 41 frame lines, then half of the 42nd.
  std::size_t pos = text.find("Frame Time:");
  pos = text.find('\n', pos) + 1;
  for (int i = 0; i < 41; ++i) pos = text.find('\n', pos) + 1;
  text.resize(pos + 100);
  const std::string msg = parse_message(text, "cut.bvh");
  const auto end = deepsig::text_position(text, text.size());
  EXPECT_EQ(msg, "cut.bvh:" + std::to_string(end.line) + ":" + std::to_string(end.column) +
                     ": error: file ends after 41 of 100 frames");
}

}  // namespace
