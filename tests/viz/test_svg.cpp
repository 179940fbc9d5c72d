// Tests for viz/svg.hpp: the documents are well-formed (balanced elements, one root, escaped
// text), a signature image has one dark cell per set bit in the right row and column, a distance
// matrix maps its smallest value to black and its largest to white with non-finite entries red,
// label strips have one cell per row and column, and bad sizes throw.
#include "deepsig/viz/svg.hpp"

#include "viz/markup_checks.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

using namespace deepsig;

namespace {

using viz_test::count;
using viz_test::expect_well_formed;

TEST(SignatureSvg, OneDarkCellPerSetBitInItsRowAndColumn) {
  // 5 channels of 32 bits: channel c of signature 0 has bit c set; signature 1 is random.
  std::vector<std::uint32_t> a{1u << 0, 1u << 1, 1u << 2, 1u << 3, 1u << 4};
  std::vector<std::uint32_t> b{0xdeadbeefu, 0x12345678u, 0u, 0xffffffffu, 0x0f0f0f0fu};
  const std::vector<SignatureImage> sigs{{a, "query <walk> & run"}, {b, "rank 1"}};
  SignatureSvgOptions o;
  o.channel_names = {"left_arm", "right_arm", "left_leg", "right_leg", "torso"};
  o.title = "signatures";
  const std::string svg = signature_svg(sigs, 5, 32, o);
  expect_well_formed(svg);
  std::size_t bits = 0;
  for (const auto w : a) bits += static_cast<std::size_t>(std::popcount(w));
  for (const auto w : b) bits += static_cast<std::size_t>(std::popcount(w));
  EXPECT_EQ(count(svg, "class=\"bit\""), bits);
  EXPECT_EQ(count(svg, "<g class=\"signature\">"), 2u);
  EXPECT_NE(svg.find("query &lt;walk&gt; &amp; run"), std::string::npos);
  EXPECT_NE(svg.find(">torso</text>"), std::string::npos);
  // Signature 0, channel 2, bit 2: column 2 (x = 10 + 90 + 2 * 8) in the third row of the first
  // block (y = 10 + 22 + 18 + 2 * 10).
  EXPECT_NE(svg.find("<rect class=\"bit\" x=\"116\" y=\"70\""), std::string::npos) << svg.substr(0, 2000);
  EXPECT_THROW((void)signature_svg(sigs, 6, 32), std::invalid_argument);  // 6 x 32 bits need 6 words
  EXPECT_THROW((void)signature_svg(sigs, 0, 32), std::invalid_argument);
}

TEST(DistanceMatrixSvg, ScalesFromBlackToWhiteAndMarksNonFiniteEntries) {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> d{0, 2, 4, 2, 0, inf, 4, inf, 0};
  MatrixSvgOptions o;
  o.labels = {0, 0, 1};
  o.title = "Hamming";
  const std::string svg = distance_matrix_svg(d, 3, o);
  expect_well_formed(svg);
  const std::string matrix = svg.substr(svg.find("<g class=\"matrix\">"));
  EXPECT_EQ(count(matrix, "<rect"), 9u);
  EXPECT_EQ(count(matrix, "fill=\"#000000\""), 3u);  // the zero diagonal
  EXPECT_EQ(count(matrix, "fill=\"#ffffff\""), 2u);  // the two 4s
  EXPECT_EQ(count(matrix, "fill=\"#808080\""), 2u);  // the two 2s, halfway
  EXPECT_EQ(count(matrix, "fill=\"#ff0000\""), 2u);  // +inf
  EXPECT_EQ(count(svg.substr(0, svg.find("<g class=\"matrix\">")), "<rect"), 1u + 2u * 3u);  // background + strips
  EXPECT_THROW((void)distance_matrix_svg(d, 4), std::invalid_argument);
  o.labels = {0, 1};
  EXPECT_THROW((void)distance_matrix_svg(d, 3, o), std::invalid_argument);
}

}  // namespace
