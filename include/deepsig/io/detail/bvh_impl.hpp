// deepsig: implementation of io/bvh.hpp. Include io/bvh.hpp, not this file.
//
// The hierarchy is small and parsed with TextCursor, one token at a time and without
// recursion (an explicit stack of open blocks), so a deeply nested file cannot overflow the
// call stack. The motion section is almost all of a file's bytes and has its own loop over
// raw pointers: skip whitespace, convert one number, store it. Numbers of at most 15-16
// significant digits and a small decimal exponent (every value real exporters write) take
// Clinger's exact fast path; anything else goes to std::from_chars, which also produces the
// error messages. Both give the correctly rounded double, so the two paths agree bit for bit
// (the tests check this against std::from_chars on random input).
#pragma once

#include <algorithm>
#include <array>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <utility>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/io/bvh.hpp"
#include "deepsig/io/file.hpp"
#include "deepsig/io/text.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

/// BVH channel names, indexed by DofKind (tx, ty, tz, rx, ry, rz).
inline constexpr std::array<std::string_view, 6> kBvhChannelNames{
    "Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};

/// Exact powers of ten: every 10^k with k <= 22 is representable in a double.
inline constexpr std::array<double, 23> kBvhPow10{
    1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/// Whitespace between BVH tokens: space, \t, \n, \v, \f, \r.
constexpr bool bvh_is_space(char c) noexcept {
  return c == ' ' || static_cast<unsigned>(static_cast<unsigned char>(c)) - 9u < 5u;
}

constexpr bool bvh_is_digit(char c) noexcept {
  return static_cast<unsigned>(static_cast<unsigned char>(c)) - unsigned{'0'} < 10u;
}

/// Converts the decimal number at [p, end) when it is simple enough for an exact fast path:
/// optional sign, digits with an optional '.', an optional exponent, mantissa <= 2^53 and a
/// resulting power of ten within 10^+-22, immediately followed by whitespace or `end`.
/// Then m * 10^e (or m / 10^-e) is one IEEE operation on two exact operands, hence correctly
/// rounded (Clinger 1990), equal to what std::from_chars returns. Returns the end of the
/// number, or nullptr (leaving `out` alone) when the caller must use the general path.
/// Needs FLT_EVAL_METHOD == 0 (no extended-precision intermediates); otherwise it always
/// declines.
inline const char* bvh_parse_decimal_fast(const char* p, const char* end, double& out) noexcept {
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
  constexpr std::uint64_t kMaxExact = std::uint64_t{1} << 53;
  bool negative = false;
  if (p != end && (*p == '-' || *p == '+')) {
    negative = *p == '-';
    ++p;
  }
  std::uint64_t mantissa = 0;
  bool any_digit = false;
  while (p != end && bvh_is_digit(*p)) {
    if (mantissa > kMaxExact) return nullptr;  // keeps mantissa * 10 + 9 far from overflow
    mantissa = mantissa * 10 + static_cast<std::uint64_t>(*p - '0');
    any_digit = true;
    ++p;
  }
  int exponent = 0;
  if (p != end && *p == '.') {
    ++p;
    while (p != end && bvh_is_digit(*p)) {
      if (mantissa > kMaxExact) return nullptr;
      mantissa = mantissa * 10 + static_cast<std::uint64_t>(*p - '0');
      --exponent;
      any_digit = true;
      ++p;
    }
  }
  if (!any_digit || mantissa > kMaxExact) return nullptr;
  if (p != end && (*p == 'e' || *p == 'E')) {
    ++p;
    bool exp_negative = false;
    if (p != end && (*p == '-' || *p == '+')) {
      exp_negative = *p == '-';
      ++p;
    }
    if (p == end || !bvh_is_digit(*p)) return nullptr;
    int e = 0;
    while (p != end && bvh_is_digit(*p)) {
      if (e > 1000) return nullptr;
      e = e * 10 + (*p - '0');
      ++p;
    }
    exponent += exp_negative ? -e : e;
  }
  if (p != end && !bvh_is_space(*p)) return nullptr;
  if (exponent < -22 || exponent > 22) return nullptr;
  double value = static_cast<double>(mantissa);
  value = exponent < 0 ? value / kBvhPow10[static_cast<std::size_t>(-exponent)]
                       : value * kBvhPow10[static_cast<std::size_t>(exponent)];
  out = negative ? -value : value;
  return p;
#else
  (void)p;
  (void)end;
  (void)out;
  return nullptr;
#endif
}

/// One open `{ ... }` block of the hierarchy while it is being parsed.
struct BvhOpenBlock {
  std::int32_t joint = -1;    ///< index into RawSkeleton::joints
  std::size_t name_pos = 0;   ///< byte offset of the joint's keyword, for messages
  bool has_offset = false;
  bool has_channels = false;
};

/// "joint 'X'" or "End Site of joint 'X'", for messages.
inline std::string bvh_block_name(const RawSkeleton& raw, const BvhOpenBlock& block) {
  const RawJoint& j = raw.joints[static_cast<std::size_t>(block.joint)];
  if (!j.end_site) return "joint " + quote_token(j.name);
  return "End Site of joint " + quote_token(raw.joints[static_cast<std::size_t>(j.parent)].name);
}

/// True if `name` ends in a "{" that stands alone (`Hips {`, `{`): the brace that opens a
/// joint's block when it follows the name on its line, so no joint name may end that way.
inline bool bvh_ends_in_brace(std::string_view name) noexcept {
  return !name.empty() && name.back() == '{' && (name.size() == 1 || TextCursor::is_blank(name[name.size() - 2]));
}

/// Reads a joint name: the rest of the line without surrounding blanks. A trailing "{" that
/// stands alone (`JOINT Hips {`) opens the block; returns true in `brace` then.
inline std::string_view bvh_read_name(TextCursor& cur, bool& brace) {
  std::string_view name = cur.rest_of_line();
  auto trim = [](std::string_view s) {
    while (!s.empty() && TextCursor::is_blank(s.front())) s.remove_prefix(1);
    while (!s.empty() && TextCursor::is_blank(s.back())) s.remove_suffix(1);
    return s;
  };
  name = trim(name);
  brace = false;
  if (bvh_ends_in_brace(name)) {
    brace = true;
    name = trim(name.substr(0, name.size() - 1));
  }
  return name;
}

/// Matches a case-insensitive label such as `Frames:` or `Frame Time:` whose words may be
/// separated by blanks (or not) and whose colon may be preceded by blanks or missing.
/// Throws "expected 'shown', found ..." at the first word otherwise.
inline void bvh_expect_label(TextCursor& cur, std::initializer_list<std::string_view> words,
                             std::string_view shown) {
  cur.skip_space();
  const std::size_t start = cur.pos();
  const std::string_view text = cur.text();
  for (const std::string_view w : words) {
    cur.skip_blanks();
    const std::size_t p = cur.pos();
    if (text.size() - p < w.size() || !iequals(text.substr(p, w.size()), w)) {
      cur.seek(start);
      cur.fail_here("expected '" + std::string(shown) + "', found " + cur.describe_here());
    }
    cur.seek(p + w.size());
  }
  cur.skip_blanks();
  if (!cur.at_end() && text[cur.pos()] == ':') cur.seek(cur.pos() + 1);
}

/// Reads one channel name (case-insensitive); false when it is not one.
inline bool bvh_channel_kind(std::string_view tok, DofKind& kind) noexcept {
  for (std::size_t k = 0; k < kBvhChannelNames.size(); ++k) {
    if (iequals(tok, kBvhChannelNames[k])) {
      kind = static_cast<DofKind>(k);
      return true;
    }
  }
  return false;
}

/// "Joint.Channel" for value `index` of a frame, for messages.
inline std::string bvh_channel_label(const RawSkeleton& raw, std::size_t index) {
  for (const RawJoint& j : raw.joints) {
    if (index < j.dofs.size()) {
      return j.name + "." + std::string(kBvhChannelNames[static_cast<std::size_t>(j.dofs[index])]);
    }
    index -= j.dofs.size();
  }
  return "?";
}

/// Parses the hierarchy from HIERARCHY through the root's closing brace into `raw`.
inline void bvh_parse_hierarchy(TextCursor& cur, RawSkeleton& raw) {
  const std::string_view text = cur.text();
  auto found = [](std::string_view tok) { return tok.empty() ? std::string("end of file") : quote_token(tok); };

  std::string_view tok = cur.token_any_line();
  if (tok.empty()) cur.fail_here("empty file (expected HIERARCHY)");
  if (!iequals(tok, "HIERARCHY")) cur.fail_at(cur.offset_of(tok), "expected HIERARCHY, found " + quote_token(tok));
  tok = cur.token_any_line();
  if (!iequals(tok, "ROOT")) {
    if (tok.empty()) cur.fail_here("expected ROOT, found end of file");
    cur.fail_at(cur.offset_of(tok), "expected ROOT, found " + quote_token(tok));
  }

  // First position of each joint name, to report duplicates where they happen.
  std::unordered_map<std::string_view, std::size_t> seen_names;
  std::vector<BvhOpenBlock> stack;

  // Opens a ROOT/JOINT (`keyword` is the token just read) or End Site block.
  auto open_block = [&](std::string_view keyword, bool end_site) {
    const std::size_t keyword_pos = cur.offset_of(keyword);
    if (raw.joints.size() >= kBvhMaxJoints) {
      cur.fail_at(keyword_pos, "more than " + std::to_string(kBvhMaxJoints) + " joints");
    }
    RawJoint j;
    j.parent = stack.empty() ? -1 : stack.back().joint;
    j.convention = RotationConvention::matrix_order;
    j.end_site = end_site;
    j.absolute_translation = true;  // position channels replace OFFSET (skeleton.hpp)
    bool brace = false;
    std::string what;
    if (end_site) {
      const std::string& parent = raw.joints[static_cast<std::size_t>(j.parent)].name;
      j.name = parent + "_end";
      what = "End Site of joint " + quote_token(parent);
      const std::string_view rest = cur.peek_token();
      if (rest == "{") {
        (void)cur.token();
        brace = true;
      }
    } else {
      const std::string_view name = bvh_read_name(cur, brace);
      if (name.empty()) {
        cur.fail_at(keyword_pos + keyword.size(),
                    "expected a joint name after " + quote_token(keyword) + ", found end of line");
      }
      if (bvh_ends_in_brace(name)) {
        // `JOINT L { {`: the name would end in a standalone "{", which no writer can tell
        // from the brace that opens the block.
        cur.fail_at(cur.offset_of(name) + name.size() - 1, "joint " + quote_token(name) + " has a second '{' after its name");
      }
      const auto [it, inserted] = seen_names.emplace(name, cur.offset_of(name));
      if (!inserted) {
        const TextPosition first = text_position(text, it->second);
        cur.fail_at(cur.offset_of(name), "joint " + quote_token(name) + " is defined twice (first at line " +
                                             std::to_string(first.line) + ")");
      }
      j.name = std::string(name);
      what = "joint " + quote_token(name);
    }
    if (!brace) {
      const std::string_view b = cur.token_any_line();
      if (b != "{") {
        if (b.empty()) cur.fail_here("expected '{' after " + what + ", found end of file");
        cur.fail_at(cur.offset_of(b), "expected '{' after " + what + ", found " + quote_token(b));
      }
    }
    raw.joints.push_back(std::move(j));
    stack.push_back({static_cast<std::int32_t>(raw.joints.size() - 1), keyword_pos, false, false});
  };

  open_block(tok, false);
  raw.name = raw.joints[0].name;

  // One statement per iteration. Keywords may sit on any line (tokens cross line ends), but
  // the numbers of OFFSET and the names of CHANNELS must be on the keyword's line: every
  // exporter writes them so, and it lets a short list report "end of line" at the right spot
  // instead of swallowing the next keyword. Blocks are validated when they close, which is
  // the first moment a missing OFFSET or CHANNELS is known.
  while (!stack.empty()) {
    tok = cur.token_any_line();
    BvhOpenBlock& top = stack.back();
    RawJoint& joint = raw.joints[static_cast<std::size_t>(top.joint)];
    if (tok.empty()) cur.fail_here("file ends inside " + bvh_block_name(raw, top) + " (missing '}')");
    if (tok == "}") {
      if (!top.has_offset) cur.fail_at(cur.offset_of(tok), bvh_block_name(raw, top) + " has no OFFSET");
      if (!joint.end_site && !top.has_channels) {
        cur.fail_at(top.name_pos, bvh_block_name(raw, top) + " has no CHANNELS; BVH joints have 3 or 6");
      }
      stack.pop_back();
    } else if (iequals(tok, "OFFSET")) {
      if (top.has_offset) cur.fail_at(cur.offset_of(tok), bvh_block_name(raw, top) + " has a second OFFSET");
      for (int k = 0; k < 3; ++k) {
        const std::string_view v = cur.token();
        if (v.empty()) {
          cur.fail_here("OFFSET of " + bvh_block_name(raw, top) + " needs 3 numbers, found " + cur.describe_here());
        }
        joint.offset[k] = cur.to_double(v, "OFFSET value");
      }
      top.has_offset = true;
    } else if (iequals(tok, "CHANNELS")) {
      if (joint.end_site) cur.fail_at(cur.offset_of(tok), bvh_block_name(raw, top) + " cannot have CHANNELS");
      if (top.has_channels) cur.fail_at(cur.offset_of(tok), bvh_block_name(raw, top) + " has a second CHANNELS");
      const std::string_view count_tok = cur.token();
      const std::uint64_t n =
          cur.to_count(count_tok, "channel count", std::numeric_limits<std::uint64_t>::max());
      if (n != 3 && n != 6) {
        cur.fail_at(cur.offset_of(count_tok), bvh_block_name(raw, top) + " has " + std::to_string(n) +
                                                  " channels; BVH joints have 3 or 6");
      }
      for (std::uint64_t k = 0; k < n; ++k) {
        const std::string_view c = cur.token();
        if (c.empty()) {
          cur.fail_here(bvh_block_name(raw, top) + " declares " + std::to_string(n) + " channels but lists " +
                        std::to_string(k) + "; found " + cur.describe_here());
        }
        DofKind kind{};
        if (!bvh_channel_kind(c, kind)) {
          cur.fail_at(cur.offset_of(c), "unknown channel " + quote_token(c) + " in " + bvh_block_name(raw, top) +
                                            " (expected Xposition, Yposition, Zposition, Xrotation, "
                                            "Yrotation or Zrotation)");
        }
        if (std::find(joint.dofs.begin(), joint.dofs.end(), kind) != joint.dofs.end()) {
          cur.fail_at(cur.offset_of(c), bvh_block_name(raw, top) + " lists channel " + quote_token(c) + " twice");
        }
        joint.dofs.push_back(kind);
      }
      // A further channel name on the line means the count is wrong; say so here rather
      // than as "unexpected 'Xposition'" on the next statement.
      DofKind extra{};
      const std::string_view next = cur.peek_token();
      if (bvh_channel_kind(next, extra)) {
        cur.fail_at(cur.offset_of(next), bvh_block_name(raw, top) + " declares " + std::to_string(n) +
                                             " channels but lists more (" + quote_token(next) + ")");
      }
      top.has_channels = true;
    } else if (iequals(tok, "JOINT")) {
      if (joint.end_site) cur.fail_at(cur.offset_of(tok), bvh_block_name(raw, top) + " cannot contain a JOINT");
      open_block(tok, false);
    } else if (iequals(tok, "End") || iequals(tok, "EndSite")) {
      if (joint.end_site) cur.fail_at(cur.offset_of(tok), bvh_block_name(raw, top) + " cannot contain an End Site");
      if (iequals(tok, "End")) {
        const std::string_view site = cur.token_any_line();
        if (!iequals(site, "Site")) {
          cur.fail_at(site.empty() ? text.size() : cur.offset_of(site),
                      "expected 'Site' after 'End', found " + found(site));
        }
      }
      open_block(tok, true);
    } else if (iequals(tok, "MOTION")) {
      cur.fail_at(cur.offset_of(tok), "missing '}' for " + bvh_block_name(raw, top) + " before MOTION");
    } else {
      cur.fail_at(cur.offset_of(tok), "unexpected " + quote_token(tok) + " in " + bvh_block_name(raw, top) +
                                          " (expected OFFSET, CHANNELS, JOINT, End Site or '}')");
    }
  }

  tok = cur.token_any_line();
  if (tok.empty()) cur.fail_here("missing MOTION section after the hierarchy");
  if (iequals(tok, "ROOT")) {
    bool brace = false;
    const std::string_view name = bvh_read_name(cur, brace);
    cur.fail_at(cur.offset_of(tok), "second ROOT " + quote_token(name) +
                                        "; files with more than one skeleton are not supported");
  }
  if (!iequals(tok, "MOTION")) {
    cur.fail_at(cur.offset_of(tok), "expected MOTION after the hierarchy, found " + quote_token(tok));
  }
}

/// Throws the error for the motion value token starting at `p` (called only off the fast
/// path), or returns its value when it is a valid finite number after all.
inline double bvh_slow_value(const TextCursor& cur, const RawSkeleton& raw, const char* p, const char* end,
                             std::size_t index, std::size_t channels, const char*& token_end) {
  const char* q = p;
  while (q != end && !bvh_is_space(*q)) ++q;
  token_end = q;
  const std::string_view tok(p, static_cast<std::size_t>(q - p));
  const char* first = p;
  if (first != q && *first == '+' && q - first > 1 && first[1] != '-' && first[1] != '+') ++first;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(first, q, value);
  const std::size_t pos = cur.offset_of(tok);
  auto where = [&] {
    return "frame " + std::to_string(index / channels + 1) + ": value " + quote_token(tok) + " for channel " +
           bvh_channel_label(raw, index % channels);
  };
  if (ec == std::errc::result_out_of_range && ptr == q) cur.fail_at(pos, where() + " is out of range");
  if (ec != std::errc() || ptr != q) {
    cur.fail_at(pos, "frame " + std::to_string(index / channels + 1) + ": expected a number for channel " +
                         bvh_channel_label(raw, index % channels) + ", found " + quote_token(tok));
  }
  if (!std::isfinite(value)) cur.fail_at(pos, where() + " is not finite");
  return value;
}

/// Error path of the frame values: throws at the first frame line (from `start`, one frame per
/// non-blank line; lines end at LF, CR or CRLF as in the reading loop) whose number of values
/// is not `channels`, unless that line is the last one of the file and short (a truncated
/// file: the caller reports how many frames it holds). Returns when every line is complete, so
/// the caller's own message applies.
inline void bvh_check_frame_lines(const TextCursor& cur, std::string_view text, std::size_t start,
                                  std::size_t channels) {
  std::size_t frame = 0;
  for (std::size_t pos = start; pos < text.size();) {
    std::size_t eol = pos;
    while (eol < text.size() && !TextCursor::is_eol(text[eol])) ++eol;
    std::size_t count = 0, extra = 0, extra_end = 0, last_end = pos;
    for (std::size_t q = pos; q < eol;) {
      while (q < eol && TextCursor::is_blank(text[q])) ++q;
      if (q == eol) break;
      const std::size_t token = q;
      while (q < eol && !TextCursor::is_blank(text[q])) ++q;
      if (count++ == channels) extra = token, extra_end = q;
      last_end = q;
    }
    pos = eol + 1;
    if (count == 0) continue;
    ++frame;
    if (count == channels) continue;
    if (count > channels) {
      cur.fail_at(extra, "frame " + std::to_string(frame) + " has more values than the " + std::to_string(channels) +
                             " channels of the hierarchy: " + quote_token(text.substr(extra, extra_end - extra)) +
                             " is value " + std::to_string(channels + 1));
    }
    const bool last = std::all_of(text.begin() + static_cast<std::ptrdiff_t>(eol), text.end(), bvh_is_space);
    if (last) return;  // a truncated file
    cur.fail_at(last_end, "frame " + std::to_string(frame) + " has " + std::to_string(count) + " values, the " +
                              "hierarchy has " + std::to_string(channels) + " channels");
  }
}

/// Parses `MOTION` (already consumed) to the end of the text: frame count, frame time, then
/// exactly frames x channels numbers and nothing but whitespace after them.
inline Motion bvh_parse_motion(TextCursor& cur, const RawSkeleton& raw) {
  std::size_t channels = 0;
  for (const RawJoint& j : raw.joints) channels += j.dofs.size();

  bvh_expect_label(cur, {"Frames"}, "Frames:");
  const std::string_view frames_tok = cur.token();
  const std::uint64_t frames = cur.to_count(frames_tok, "frame count", std::numeric_limits<std::uint64_t>::max());
  bvh_expect_label(cur, {"Frame", "Time"}, "Frame Time:");
  const std::string_view time_tok = cur.token();
  const double frame_time = cur.to_double(time_tok, "frame time");
  if (!(frame_time > 0.0)) {
    cur.fail_at(cur.offset_of(time_tok), "frame time " + quote_token(time_tok) + " must be positive");
  }
  // Frame rate and duration must be finite too: 1 / 4e-320 is infinite, and so is 3 x 1e308.
  if (!std::isfinite(1.0 / frame_time)) {
    cur.fail_at(cur.offset_of(time_tok), "frame time " + quote_token(time_tok) +
                                             " is too small (1 / frame time is not a finite frame rate)");
  }
  if (!std::isfinite(static_cast<double>(frames) * frame_time)) {
    cur.fail_at(cur.offset_of(time_tok), "frame time " + quote_token(time_tok) + " is too large (" +
                                             std::to_string(frames) + " frames last longer than a double can hold)");
  }

  // Every value needs at least one byte of digits and one of whitespace before it, so the
  // count is checked against what remains before the frames are allocated.
  const std::string_view text = cur.text();
  const std::size_t remaining = text.size() - cur.pos();
  if (channels > 0 && frames > (remaining / 2) / channels) {
    cur.fail_at(cur.offset_of(frames_tok),
                "frame count " + std::to_string(frames) + " is larger than the file can hold");
  }
  const std::size_t total = static_cast<std::size_t>(frames) * channels;
  std::vector<double> values(total);

  // Within a frame, values are separated by any whitespace (a file that wraps a frame over
  // lines still reads), which keeps the inner loop to a skip, a convert and a store. Each
  // frame's last value must end its line, though: a frame that ends in the middle of a line
  // means the lines hold another number of values than the hierarchy's channels (a value too
  // many here and one too few there would otherwise shift every later channel silently). On
  // any count error, bvh_check_frame_lines points at the first line with too few or too many
  // values.
  const std::size_t data_start = cur.pos();
  const char* p = text.data() + cur.pos();
  const char* const end = text.data() + text.size();
  double* out = values.data();
  for (std::size_t f = 0, i = 0; f < frames; ++f) {
    for (std::size_t c = 0; c < channels; ++c, ++i) {
      while (p != end && bvh_is_space(*p)) ++p;
      if (p == end) {
        bvh_check_frame_lines(cur, text, data_start, channels);
        cur.fail_at(text.size(), "file ends after " + std::to_string(f) + " of " + std::to_string(frames) +
                                     " frames");
      }
      const char* next = bvh_parse_decimal_fast(p, end, out[i]);
      if (next == nullptr) out[i] = bvh_slow_value(cur, raw, p, end, i, channels, next);
      p = next;
    }
    while (p != end && TextCursor::is_blank(*p)) ++p;
    if (p != end && !TextCursor::is_eol(*p)) {
      bvh_check_frame_lines(cur, text, data_start, channels);
      cur.fail_at(static_cast<std::size_t>(p - text.data()),
                  "frame " + std::to_string(f + 1) + " ends in the middle of a line (" + std::to_string(channels) +
                      " values per frame)");
    }
  }
  while (p != end && bvh_is_space(*p)) ++p;
  if (p != end) {
    const char* q = p;
    while (q != end && !bvh_is_space(*q)) ++q;
    const std::string_view tok(p, static_cast<std::size_t>(q - p));
    bvh_check_frame_lines(cur, text, data_start, channels);
    cur.fail_at(cur.offset_of(tok), "found " + quote_token(tok) + " after the last of " + std::to_string(frames) +
                                        " frames (" + std::to_string(channels) + " values each)");
  }
  return Motion(channels, frame_time, std::move(values));
}

/// True when parse_bvh reads `name` back unchanged after `JOINT ` (see write_bvh).
inline bool bvh_writable_name(std::string_view name) noexcept {
  if (name.empty()) return false;
  if (TextCursor::is_blank(name.front()) || TextCursor::is_blank(name.back())) return false;
  if (name.find_first_of("\r\n") != std::string_view::npos) return false;
  if (bvh_ends_in_brace(name)) return false;
  return true;
}

/// Appends the shortest round-trip form of `v`.
inline void bvh_append_number(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, static_cast<std::size_t>(r.ptr - buf));
}

}  // namespace detail

inline Clip parse_bvh(std::string_view text, const std::string& file) {
  TextCursor cur(text, file);
  cur.seek(text_start(text, file));  // past a UTF-8 byte order mark; UTF-16 is refused
  RawSkeleton raw;
  raw.format = SourceFormat::bvh;
  raw.length_unit = 1.0;
  detail::bvh_parse_hierarchy(cur, raw);
  Motion motion = detail::bvh_parse_motion(cur, raw);
  Clip clip;
  try {
    clip.skeleton = build_skeleton(raw);
  } catch (const skeleton_error& e) {
    // The parser checks everything build_skeleton does; this is a safety net that keeps the
    // promise that malformed text raises parse_error.
    throw parse_error(file, 1, 1, e.what());
  }
  clip.motion = std::move(motion);
  return clip;
}

inline Clip read_bvh(const std::filesystem::path& path) {
  const std::string text = read_file(path);
  return parse_bvh(text, path.string());
}

inline std::string write_bvh(const Skeleton& skeleton, const Motion& motion) {
  const auto joints = skeleton.joints();
  const std::string who_skel = "write_bvh: skeleton " + quote_token(skeleton.name());
  if (joints.empty()) throw skeleton_error(who_skel + " has no joints");
  if (joints[0].end_site) throw skeleton_error(who_skel + ": root joint " + quote_token(joints[0].name) + " is an end site");
  for (const Joint& j : joints) {
    if (j.end_site) continue;
    const std::string who = who_skel + ": joint " + quote_token(j.name);
    if (j.dof_count != 3 && j.dof_count != 6) {
      throw skeleton_error(who + " has " + std::to_string(j.dof_count) + " DOFs; BVH joints have 3 or 6");
    }
    if (j.convention != RotationConvention::matrix_order) {
      throw skeleton_error(who + " uses the ASF rotation convention; BVH needs matrix_order");
    }
    if (j.axis_degrees.x != 0.0 || j.axis_degrees.y != 0.0 || j.axis_degrees.z != 0.0) {
      throw skeleton_error(who + " has a non-zero axis rotation, which BVH cannot express");
    }
    if (!detail::bvh_writable_name(j.name)) {
      throw skeleton_error(who + " has a name BVH cannot hold (empty, line ends, or surrounding blanks)");
    }
  }
  if (motion.dofs() != skeleton.dof_count()) {
    throw skeleton_error(who_skel + " has " + std::to_string(skeleton.dof_count()) + " DOFs but the motion has " +
                         std::to_string(motion.dofs()) + " values per frame");
  }
  if (!(motion.frame_time() > 0.0) || !std::isfinite(motion.frame_time())) {
    throw error("write_bvh: frame time " + std::to_string(motion.frame_time()) + " is not positive and finite");
  }

  // BVH nests children inside their parent's braces, so the file order is depth-first. The
  // skeleton only promises parents before children; children lists in index order (CSR) and
  // an explicit-stack walk (no recursion, so depth is unbounded) give that order, and
  // `column` records which DOF each written channel is, so frame values follow the joints.
  const std::size_t n = joints.size();
  std::vector<std::uint32_t> child_start(n + 1, 0);
  for (std::size_t i = 1; i < n; ++i) ++child_start[static_cast<std::size_t>(joints[i].parent) + 1];
  for (std::size_t i = 0; i < n; ++i) child_start[i + 1] += child_start[i];
  std::vector<std::uint32_t> children(n > 0 ? n - 1 : 0);
  {
    std::vector<std::uint32_t> fill(child_start.begin(), child_start.end() - 1);
    for (std::size_t i = 1; i < n; ++i) {
      children[fill[static_cast<std::size_t>(joints[i].parent)]++] = static_cast<std::uint32_t>(i);
    }
  }

  std::string out;
  out.reserve(64 * n + motion.frames() * (motion.dofs() * 10 + 1) + 64);
  auto indent = [&](std::size_t depth) { out.append((std::min)(depth, std::size_t{32}), '\t'); };
  std::vector<std::uint32_t> column;  // frame columns in written order
  column.reserve(skeleton.dof_count());
  // What each written column adds to its DOF's value: a BVH position channel replaces OFFSET,
  // so an ASF-style translation (added to the offset) is written as offset + value.
  std::vector<double> shift;
  shift.reserve(skeleton.dof_count());

  out += "HIERARCHY\n";
  struct Frame {
    std::uint32_t joint;
    std::uint32_t next_child;
  };
  std::vector<Frame> stack;
  auto open = [&](std::uint32_t ji) {
    const Joint& j = joints[ji];
    const std::size_t depth = stack.size();
    indent(depth);
    if (j.end_site) {
      out += "End Site\n";
    } else {
      out += depth == 0 ? "ROOT " : "JOINT ";
      out += j.name;
      out += '\n';
    }
    indent(depth);
    out += "{\n";
    indent(depth + 1);
    out += "OFFSET ";
    detail::bvh_append_number(out, j.offset.x);
    out += ' ';
    detail::bvh_append_number(out, j.offset.y);
    out += ' ';
    detail::bvh_append_number(out, j.offset.z);
    out += '\n';
    if (!j.end_site) {
      indent(depth + 1);
      out += "CHANNELS ";
      out += std::to_string(j.dof_count);
      for (std::uint8_t k = 0; k < j.dof_count; ++k) {
        out += ' ';
        out += detail::kBvhChannelNames[static_cast<std::size_t>(j.dofs[k])];
        column.push_back(j.first_dof + k);
        shift.push_back(j.absolute_translation || is_rotation(j.dofs[k]) ? 0.0
                                                                         : j.offset[static_cast<int>(dof_axis(j.dofs[k]))]);
      }
      out += '\n';
    }
    stack.push_back({ji, child_start[ji]});
  };
  open(0);
  while (!stack.empty()) {
    Frame& top = stack.back();
    if (top.next_child < child_start[top.joint + 1]) {
      open(children[top.next_child++]);
    } else {
      stack.pop_back();
      indent(stack.size());
      out += "}\n";
    }
  }

  out += "MOTION\nFrames: ";
  out += std::to_string(motion.frames());
  out += "\nFrame Time: ";
  detail::bvh_append_number(out, motion.frame_time());
  out += '\n';
  const std::size_t dofs = motion.dofs();
  // One frame is formatted into a buffer sized for the worst case (to_chars' shortest double
  // is at most 24 characters, plus a separator) and appended at once, which avoids a
  // capacity check per character.
  std::vector<char> line(dofs * 25 + 2);
  for (std::size_t f = 0; f < motion.frames(); ++f) {
    const std::span<const double> row = motion.frame(f);
    char* p = line.data();
    char* const line_end = line.data() + line.size();
    for (std::size_t c = 0; c < dofs; ++c) {
      const double v = shift[c] == 0.0 ? row[column[c]] : row[column[c]] + shift[c];
      if (!std::isfinite(v)) {
        throw error("write_bvh: frame " + std::to_string(f + 1) + ", DOF " + skeleton.dof_label(column[c]) +
                    " is not finite");
      }
      if (c > 0) *p++ = ' ';
      p = std::to_chars(p, line_end, v).ptr;
    }
    *p++ = '\n';
    out.append(line.data(), static_cast<std::size_t>(p - line.data()));
  }
  return out;
}

inline void save_bvh(const std::filesystem::path& path, const Skeleton& skeleton, const Motion& motion) {
  write_file_atomic(path, write_bvh(skeleton, motion));
}

DEEPSIG_END_NAMESPACE
