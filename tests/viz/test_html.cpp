// Tests for viz/html.hpp on the sample data: the page is one self-contained HTML document (no
// URL, no external script, style or font), its elements are balanced, it holds one panel per
// motion with the poses of its range subsampled to about 30 fps and every joint of each pose, the
// captions cannot end the data's <script> element (a caption that tries is escaped), and empty or
// invalid input throws std::invalid_argument. HtmlPage.WritesTheBrowserCheckPage writes the page
// that tests/viz/chromium_check.py opens in a headless browser (to $DEEPSIG_HTML_OUT if set).
#include "deepsig/viz/html.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "deepsig/io/amc.hpp"
#include "deepsig/io/asf.hpp"
#include "deepsig/io/bvh.hpp"
#include "deepsig/io/file.hpp"
#include "viz/markup_checks.hpp"

using namespace deepsig;
namespace fs = std::filesystem;

namespace {

using viz_test::count;

/// Elements outside <script> and <style> are closed in order, void elements (meta) aside; one
/// root <html>; the script and style bodies hold no "</" that would end them early.
void expect_well_formed_html(const std::string& doc) {
  ASSERT_EQ(doc.rfind("<!DOCTYPE html>\n", 0), 0u);
  std::vector<std::string> stack;
  std::size_t roots = 0;
  for (std::size_t at = doc.find('<', 1); at != std::string::npos; at = doc.find('<', at + 1)) {
    const std::size_t end = doc.find('>', at);
    ASSERT_NE(end, std::string::npos);
    const std::string tag = doc.substr(at + 1, end - at - 1);
    if (tag[0] == '/') {
      ASSERT_FALSE(stack.empty()) << tag;
      EXPECT_EQ(stack.back(), tag.substr(1)) << "closing " << tag;
      stack.pop_back();
      continue;
    }
    const std::string name = tag.substr(0, tag.find_first_of(" \n"));
    if (name == "meta") continue;
    if (stack.empty()) ++roots;
    stack.push_back(name);
    if (name == "script" || name == "style") {  // raw text up to the first "</"
      const std::size_t close = doc.find("</", end);
      ASSERT_NE(close, std::string::npos);
      EXPECT_EQ(doc.compare(close, name.size() + 3, "</" + name + ">"), 0) << doc.substr(close, 40);
      at = close - 1;
    }
  }
  EXPECT_TRUE(stack.empty());
  EXPECT_EQ(roots, 1u);
}

/// The text between `"key": ` and the end of the value, for the occurrence after `from`.
std::string value_after(const std::string& doc, const std::string& key, std::size_t from = 0) {
  const std::size_t at = doc.find("\"" + key + "\": ", from);
  if (at == std::string::npos) return {};
  const std::size_t start = at + key.size() + 4;
  return doc.substr(start, doc.find_first_of(",}", start) - start);
}

const fs::path kCmu = fs::path(DEEPSIG_SAMPLE_DIR) / "cmu";

struct Sample {
  Skeleton walk_skeleton;
  Motion walk;
  Clip bvh;
};

const Sample& sample() {
  static const Sample s = [] {
    Sample x;
    x.walk_skeleton = read_asf(kCmu / "asf" / "16.asf");
    x.walk = read_amc(kCmu / "amc" / "16_15.amc", x.walk_skeleton, 1.0 / 120.0);
    x.bvh = read_bvh(kCmu / "bvh" / "01_01.bvh");
    return x;
  }();
  return s;
}

// "</SCRIPT x" ends a script element too (any case, any character that may follow a tag name).
constexpr const char* kEvilCaption = "rank 2 </script><script>throw new Error(\"a caption ran\")</script> </SCRIPT x & <b>";

/// Two sections: a query and two results; a BVH clip with a caption that tries to end the script.
std::vector<HtmlSection> sample_sections() {
  const Sample& s = sample();
  std::vector<HtmlSection> out(2);
  out[0].heading = "query 16_15.amc frames 66-185 <walk>";
  out[0].clips = {{&s.walk_skeleton, &s.walk, {65, 184}, "query: 16_15.amc frames 66-185"},
                  {&s.walk_skeleton, &s.walk, {344, 415}, "rank 1, distance 0: 16_15.amc frames 345-416"},
                  {&s.bvh.skeleton, &s.bvh.motion, {100, 400}, kEvilCaption}};
  out[1].heading = "the whole walk";
  out[1].clips = {{&s.walk_skeleton, &s.walk, {0, static_cast<std::uint32_t>(s.walk.frames() - 1)}, "16_15.amc frames 1-471"}};
  return out;
}

}  // namespace

TEST(HtmlPage, SelfContainedAndWellFormed) {
  HtmlPageOptions o;
  o.title = "deepsig query: 16_15.amc & <friends>";
  const std::string page = motion_html(sample_sections(), o);
  expect_well_formed_html(page);
  EXPECT_EQ(count(page, "<script"), 2u) << "the data and the code, both inline";
  EXPECT_EQ(count(page, "<script type=\"application/json\" id=\"deepsig-data\">"), 1u);
  for (const char* external : {"http:", "https:", "src=", "<link", "@import", "url("}) {
    EXPECT_EQ(page.find(external), std::string::npos) << external;
  }
  EXPECT_NE(page.find("<title>deepsig query: 16_15.amc &amp; &lt;friends&gt;</title>"), std::string::npos);
  EXPECT_NE(page.find("<meta charset=\"utf-8\">"), std::string::npos);
  EXPECT_NE(page.find("id=\"status\""), std::string::npos);
  EXPECT_LT(page.size(), 400000u) << "poses are subsampled and rounded";
}

TEST(HtmlPage, OnePanelPerMotionWithSubsampledPosesOfEveryJoint) {
  const Sample& s = sample();
  const std::string page = motion_html(sample_sections());
  EXPECT_EQ(count(page, "{\"heading\": "), 2u);
  EXPECT_EQ(count(page, "{\"caption\": "), 4u);
  // Panel 1: frames 66-185 of a 120 fps clip, shown at 30 fps: every 4th frame, 30 poses.
  const std::size_t p1 = page.find("{\"caption\": \"query: 16_15.amc frames 66-185\"");
  ASSERT_NE(p1, std::string::npos);
  EXPECT_EQ(value_after(page, "first", p1), "66");
  EXPECT_EQ(value_after(page, "last", p1), "185");
  EXPECT_EQ(value_after(page, "step", p1), "4");
  EXPECT_EQ(value_after(page, "fps", p1), "30");
  const std::size_t poses = page.find("\"poses\": [", p1);
  const std::size_t poses_end = page.find("]]}", poses);
  ASSERT_NE(poses_end, std::string::npos);
  const std::string block = page.substr(poses, poses_end - poses);
  EXPECT_EQ(count(block, "["), 1u + 30u);
  const std::string first_pose = block.substr(block.find("[[") + 2, block.find(']') - block.find("[[") - 2);
  EXPECT_EQ(count(first_pose, ",") + 1, 2 * s.walk_skeleton.joint_count());
  const std::string bones = page.substr(page.find("\"bones\": [", p1) + 10);
  EXPECT_EQ(count(bones.substr(0, bones.find(']')), ",") + 1, 2 * skeleton_bones(s.walk_skeleton).size());
  // The BVH clip (01_01 states its own frame time, 0.008333 s) and the whole 471-frame walk.
  EXPECT_NEAR(std::stod(value_after(page, "fps", page.find("{\"caption\": \"rank 2 "))), 30.0, 0.01);
  const std::size_t p4 = page.find("{\"caption\": \"16_15.amc frames 1-471\"");
  ASSERT_NE(p4, std::string::npos);
  const std::string whole = page.substr(page.find("\"poses\": [", p4), page.find("]]}", p4) - page.find("\"poses\": [", p4));
  EXPECT_EQ(count(whole, "["), 1u + 118u) << "frames 1, 5, ..., 469";
  // Heights are above the ground: the lowest joint of the walk is near 0, the head near 900.
  EXPECT_GT(std::stoi(value_after(page, "height", p4)), 800);
  EXPECT_LT(std::stoi(value_after(page, "height", p4)), 1200);
}

TEST(HtmlPage, CaptionsCannotEndTheScript) {
  const std::string page = motion_html(sample_sections());
  EXPECT_EQ(count(page, "</script>"), 2u);
  EXPECT_EQ(page.find("a caption ran\\\")</script>"), std::string::npos);
  EXPECT_NE(page.find("rank 2 \\u003c/script\\u003e\\u003cscript\\u003ethrow new Error(\\\"a caption ran\\\")"
                      "\\u003c/script\\u003e \\u003c/SCRIPT x \\u0026 \\u003cb\\u003e"),
            std::string::npos);
  EXPECT_NE(page.find("\"heading\": \"query 16_15.amc frames 66-185 \\u003cwalk\\u003e\""), std::string::npos);
  EXPECT_EQ(json_escape_for_html("a\"b\\c\n\x01<>&\x7f caf\xc3\xa9"), "a\\\"b\\\\c\\u000a\\u0001\\u003c\\u003e\\u0026\\u007f caf\xc3\xa9");
}

TEST(HtmlPage, EmptyAndInvalidInputThrow) {
  EXPECT_THROW((void)motion_html({}), std::invalid_argument);
  const std::vector<HtmlSection> no_clips(2);
  EXPECT_THROW((void)motion_html(no_clips), std::invalid_argument);
  const Sample& s = sample();
  std::vector<HtmlSection> one(1);
  one[0].clips = {{&s.walk_skeleton, &s.walk, {0, 10}, "a"}};
  HtmlPageOptions o;
  o.sample_fps = 0.0;
  EXPECT_THROW((void)motion_html(one, o), std::invalid_argument);
  one[0].clips[0].range = {0, static_cast<std::uint32_t>(s.walk.frames())};
  EXPECT_THROW((void)motion_html(one), std::invalid_argument);
  one[0].clips[0] = {nullptr, &s.walk, {0, 10}, "a"};
  EXPECT_THROW((void)motion_html(one), std::invalid_argument);
}

TEST(HtmlPage, WritesTheBrowserCheckPage) {
  const char* env = std::getenv("DEEPSIG_HTML_OUT");
  const fs::path out = env != nullptr ? fs::path(env) : fs::path(DEEPSIG_TEST_TMP_DIR) / "html" / "sample.html";
  fs::create_directories(out.parent_path());
  HtmlPageOptions o;
  o.title = "deepsig html test page";
  write_file_atomic(out, motion_html(sample_sections(), o));
  EXPECT_TRUE(fs::exists(out));
}
