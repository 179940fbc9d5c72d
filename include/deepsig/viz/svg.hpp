// deepsig: pictures of signatures and distance matrices as self-contained SVG text (no
// dependency, no fonts to install: any browser or image viewer shows them).
//
//  * signature_svg: a stack of signatures as bit images, one row of cells per channel (the
//    paper's figures 1 and 7): set bits dark, clear bits light, one labelled block per signature,
//    channels separated by a gap.
//  * distance_matrix_svg: an n x n matrix as a grey-scale heat map (figure 4), dark = near,
//    with an optional colour strip per row/column for labels.
//
// Both return the document as a string (write it with write_file_atomic, io/file.hpp). Text
// (titles, labels) is escaped for XML. Cost: O(number of cells) time and output size.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "deepsig/config.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// One signature to draw: its words (bit b of the signature is bit b % 32 of word b / 32) and a
/// caption (for example "query" or "rank 1, distance 12, 16_15.amc 66-135").
struct SignatureImage {
  std::span<const std::uint32_t> words;
  std::string caption;
};

/// Options of signature_svg.
struct SignatureSvgOptions {
  std::size_t cell = 8;                       ///< pixels per bit
  std::vector<std::string> channel_names;     ///< row labels (empty: "channel c")
  std::string title;                          ///< drawn above the images when not empty
};

/// The signatures (each of channels x bits_per_channel bits) as one SVG document: per signature
/// a caption line and `channels` rows of `bits_per_channel` cells. Throws std::invalid_argument
/// if a signature has fewer than ceil(channels * bits / 32) words or a size is 0.
inline std::string signature_svg(std::span<const SignatureImage> signatures, std::size_t channels,
                                 std::size_t bits_per_channel, const SignatureSvgOptions& options = {});

/// Options of distance_matrix_svg.
struct MatrixSvgOptions {
  std::size_t cell = 4;            ///< pixels per matrix entry
  std::string title;
  /// Optional label per row/column (size n): equal labels share a colour in a strip along the
  /// left and top edges, so blocks of one class are visible.
  std::vector<int> labels;
};

/// The n x n matrix `d` (row-major, finite values; +inf and NaN are drawn in red) as a heat
/// map scaled from its smallest to its largest finite value. Throws std::invalid_argument if
/// d.size() != n * n, n == 0, or labels has another size than n.
inline std::string distance_matrix_svg(std::span<const double> d, std::size_t n, const MatrixSvgOptions& options = {});

/// `s` with &, <, >, " and ' replaced by XML entities, and control characters dropped.
inline std::string xml_escape(std::string_view s);

// ---- implementation ------------------------------------------------------------------------

inline std::string xml_escape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char ch : s) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        if (static_cast<unsigned char>(ch) >= 0x20 || ch == '\t') out += ch;
    }
  }
  return out;
}

namespace detail {
inline std::string svg_header(std::size_t width, std::size_t height) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" +
         std::to_string(width) + "\" height=\"" + std::to_string(height) + "\" viewBox=\"0 0 " + std::to_string(width) +
         " " + std::to_string(height) + "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" " +
         "height=\"100%\" fill=\"#ffffff\"/>\n";
}
inline std::string svg_text(std::size_t x, std::size_t y, std::string_view text, const char* extra = "") {
  return "<text x=\"" + std::to_string(x) + "\" y=\"" + std::to_string(y) + "\"" + extra + ">" + xml_escape(text) +
         "</text>\n";
}
}  // namespace detail

inline std::string signature_svg(std::span<const SignatureImage> signatures, std::size_t channels,
                                 std::size_t bits_per_channel, const SignatureSvgOptions& options) {
  if (channels == 0 || bits_per_channel == 0 || options.cell == 0)
    throw std::invalid_argument("signature_svg: channels, bits and cell size must be positive");
  const std::size_t words = (channels * bits_per_channel + 31) / 32;
  for (const SignatureImage& s : signatures)
    if (s.words.size() < words)
      throw std::invalid_argument("signature_svg: a signature has " + std::to_string(s.words.size()) +
                                  " words, fewer than the " + std::to_string(words) + " of its bits");
  const std::size_t cell = options.cell, label_w = 90, pad = 10, line = 18;
  const std::size_t title_h = options.title.empty() ? 0 : line + 4;
  const std::size_t block_h = line + channels * (cell + 2) + pad;
  std::size_t width = pad + label_w + bits_per_channel * cell + pad;
  for (const SignatureImage& s : signatures) width = (std::max)(width, pad + 7 * s.caption.size() + pad);
  width = (std::max)(width, pad + 8 * options.title.size() + pad);
  const std::size_t height = pad + title_h + signatures.size() * block_h + pad;
  std::string out = detail::svg_header(width, height);
  if (!options.title.empty()) out += detail::svg_text(pad, pad + 14, options.title, " font-weight=\"bold\"");
  std::size_t y = pad + title_h;
  for (std::size_t s = 0; s < signatures.size(); ++s) {
    out += "<g class=\"signature\">\n";
    out += detail::svg_text(pad, y + 13, signatures[s].caption);
    y += line;
    for (std::size_t c = 0; c < channels; ++c) {
      const std::string name = c < options.channel_names.size() ? options.channel_names[c] : "channel " + std::to_string(c);
      out += detail::svg_text(pad, y + cell, name, " font-size=\"10\" fill=\"#555555\"");
      // One light background bar per channel, then a dark cell per set bit.
      out += "<rect x=\"" + std::to_string(pad + label_w) + "\" y=\"" + std::to_string(y) + "\" width=\"" +
             std::to_string(bits_per_channel * cell) + "\" height=\"" + std::to_string(cell) + "\" fill=\"#e8e8e8\"/>\n";
      for (std::size_t b = 0; b < bits_per_channel; ++b) {
        const std::size_t bit = c * bits_per_channel + b;
        if (((signatures[s].words[bit / 32] >> (bit % 32)) & 1u) == 0) continue;
        out += "<rect class=\"bit\" x=\"" + std::to_string(pad + label_w + b * cell) + "\" y=\"" + std::to_string(y) +
               "\" width=\"" + std::to_string(cell) + "\" height=\"" + std::to_string(cell) + "\" fill=\"#1f3a93\"/>\n";
      }
      y += cell + 2;
    }
    y += pad;
    out += "</g>\n";
  }
  out += "</svg>\n";
  return out;
}

inline std::string distance_matrix_svg(std::span<const double> d, std::size_t n, const MatrixSvgOptions& options) {
  if (n == 0 || d.size() != n * n)
    throw std::invalid_argument("distance_matrix_svg: " + std::to_string(d.size()) + " values for a " +
                                std::to_string(n) + " x " + std::to_string(n) + " matrix");
  if (!options.labels.empty() && options.labels.size() != n)
    throw std::invalid_argument("distance_matrix_svg: " + std::to_string(options.labels.size()) + " labels for " +
                                std::to_string(n) + " rows");
  if (options.cell == 0) throw std::invalid_argument("distance_matrix_svg: cell size must be positive");
  double lo = 0.0, hi = 0.0;
  bool any = false;
  for (const double v : d) {
    if (!std::isfinite(v)) continue;
    lo = any ? (std::min)(lo, v) : v;
    hi = any ? (std::max)(hi, v) : v;
    any = true;
  }
  const std::size_t cell = options.cell, pad = 10, strip = options.labels.empty() ? 0 : 8;
  const std::size_t title_h = options.title.empty() ? 0 : 22;
  const std::size_t x0 = pad + strip, y0 = pad + title_h + strip;
  // Wide enough for the title too (about 7 pixels per character at 12 px sans-serif).
  const std::size_t width = (std::max)(x0 + n * cell + pad, pad + 7 * options.title.size() + pad);
  const std::size_t height = y0 + n * cell + pad;
  std::string out = detail::svg_header(width, height);
  if (!options.title.empty()) out += detail::svg_text(pad, pad + 14, options.title, " font-weight=\"bold\"");
  auto colour_of_label = [](int label) {
    // A fixed palette, repeated: labels are told apart, not ranked.
    static constexpr const char* kPalette[] = {"#e6194b", "#3cb44b", "#ffe119", "#4363d8", "#f58231", "#911eb4",
                                               "#46f0f0", "#f032e6", "#bcf60c", "#008080", "#9a6324", "#800000"};
    return label < 0 ? "#cccccc" : kPalette[static_cast<std::size_t>(label) % 12];
  };
  for (std::size_t i = 0; i < options.labels.size(); ++i) {
    const std::string fill = colour_of_label(options.labels[i]);
    out += "<rect x=\"" + std::to_string(pad) + "\" y=\"" + std::to_string(y0 + i * cell) + "\" width=\"" +
           std::to_string(strip - 2) + "\" height=\"" + std::to_string(cell) + "\" fill=\"" + fill + "\"/>\n";
    out += "<rect x=\"" + std::to_string(x0 + i * cell) + "\" y=\"" + std::to_string(pad + title_h) + "\" width=\"" +
           std::to_string(cell) + "\" height=\"" + std::to_string(strip - 2) + "\" fill=\"" + fill + "\"/>\n";
  }
  out += "<g class=\"matrix\">\n";
  char colour[8];
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const double v = d[i * n + j];
      if (std::isfinite(v)) {
        const double t = hi > lo ? (v - lo) / (hi - lo) : 0.0;
        const int g = static_cast<int>(std::lround(255.0 * t));
        std::snprintf(colour, sizeof colour, "#%02x%02x%02x", g, g, g);
      } else {
        std::snprintf(colour, sizeof colour, "#ff0000");
      }
      out += "<rect x=\"" + std::to_string(x0 + j * cell) + "\" y=\"" + std::to_string(y0 + i * cell) + "\" width=\"" +
             std::to_string(cell) + "\" height=\"" + std::to_string(cell) + "\" fill=\"" + colour + "\"/>\n";
    }
  }
  out += "</g>\n</svg>\n";
  return out;
}

DEEPSIG_END_NAMESPACE
