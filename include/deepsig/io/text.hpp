// deepsig: a cursor over text for the ASF, AMC and BVH parsers.
//
// `TextCursor` walks a `std::string_view` and never reads past its end. It knows three kinds
// of byte: blanks (space, tab, form feed, vertical tab), line ends (`\n`, `\r\n`, or a lone
// `\r`, so LF, CRLF, old-Mac CR and files that mix them all work), and everything else.
// Bytes that are not valid UTF-8 are just bytes: they can appear in comments and names.
//
// Positions for error messages are computed only when an error is raised (by counting line
// ends from the start), so the hot loop pays nothing for line tracking.
//
// Numbers are parsed with `std::from_chars` (locale-independent, no allocation). A leading
// `+` is accepted, as real exporters write it; NaN and infinity are rejected, since no mocap
// value may be either.
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Line and column (1-based; the column counts bytes) of byte `pos` in `text`.
struct TextPosition {
  std::size_t line = 1;
  std::size_t column = 1;
};

inline TextPosition text_position(std::string_view text, std::size_t pos) noexcept {
  if (pos > text.size()) pos = text.size();
  TextPosition p;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < pos; ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++p.line;
      line_start = i + 1;
    } else if (c == '\r' && (i + 1 >= text.size() || text[i + 1] != '\n')) {
      ++p.line;
      line_start = i + 1;
    }
  }
  p.column = pos - line_start + 1;
  return p;
}

/// Quotes a token for an error message, with bytes outside printable ASCII escaped as \xNN
/// and long tokens shortened, so a message is always one readable line.
inline std::string quote_token(std::string_view token) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  const char* hex = "0123456789abcdef";
  for (std::size_t i = 0; i < token.size() && i < kMax; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  if (token.size() > kMax) out += "...";
  out += "'";
  return out;
}

class TextCursor {
 public:
  /// `file` is used only in error messages.
  TextCursor(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {}

  [[nodiscard]] std::string_view text() const noexcept { return text_; }
  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] std::size_t pos() const noexcept { return pos_; }
  void seek(std::size_t pos) noexcept { pos_ = pos < text_.size() ? pos : text_.size(); }
  [[nodiscard]] bool at_end() const noexcept { return pos_ >= text_.size(); }

  static constexpr bool is_blank(char c) noexcept {
    return c == ' ' || c == '\t' || c == '\f' || c == '\v';
  }
  static constexpr bool is_eol(char c) noexcept { return c == '\n' || c == '\r'; }
  static constexpr bool is_space(char c) noexcept { return is_blank(c) || is_eol(c); }

  /// Skips blanks on the current line (not line ends).
  void skip_blanks() noexcept {
    while (pos_ < text_.size() && is_blank(text_[pos_])) ++pos_;
  }
  /// Skips blanks and line ends.
  void skip_space() noexcept {
    while (pos_ < text_.size() && is_space(text_[pos_])) ++pos_;
  }
  /// True at a line end or the end of the text (after skipping blanks).
  [[nodiscard]] bool at_eol() noexcept {
    skip_blanks();
    return pos_ >= text_.size() || is_eol(text_[pos_]);
  }
  /// Moves past the current line's end (LF, CRLF or CR). Returns false at end of text.
  bool next_line() noexcept {
    while (pos_ < text_.size() && !is_eol(text_[pos_])) ++pos_;
    if (pos_ >= text_.size()) return false;
    if (text_[pos_] == '\r' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '\n') ++pos_;
    ++pos_;
    return true;
  }
  /// The rest of the current line without its line end; the cursor stays at the line end.
  std::string_view rest_of_line() noexcept {
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_eol(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }
  /// Next blank-separated token on the current line; empty at a line end.
  std::string_view token() noexcept {
    skip_blanks();
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return text_.substr(start, pos_ - start);
  }
  /// Next token, crossing line ends; empty only at the end of the text.
  std::string_view token_any_line() noexcept {
    skip_space();
    return token();
  }
  /// Looks at the next token on this line without consuming it.
  [[nodiscard]] std::string_view peek_token() noexcept {
    const std::size_t save = pos_;
    const std::string_view t = token();
    pos_ = save;
    return t;
  }

  /// Parses `token` (which must be a view into this cursor's text) as a finite double.
  /// Throws parse_error at the token: "expected <what>, found 'tok'" or "... is not finite".
  double to_double(std::string_view tok, std::string_view what) const {
    if (tok.empty()) fail_here(std::string("expected ") + std::string(what) + ", found " + describe_here());
    const char* first = tok.data();
    const char* last = tok.data() + tok.size();
    if (*first == '+') ++first;
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec == std::errc::result_out_of_range) {
      fail_at(offset_of(tok), std::string(what) + " " + quote_token(tok) + " is out of range");
    }
    if (ec != std::errc() || ptr != last) {
      fail_at(offset_of(tok), std::string("expected ") + std::string(what) + ", found " + quote_token(tok));
    }
    if (!std::isfinite(value)) {
      fail_at(offset_of(tok), std::string(what) + " " + quote_token(tok) + " is not finite");
    }
    return value;
  }
  /// Next token on this line as a finite double.
  double number(std::string_view what) { return to_double(token(), what); }

  /// Parses `tok` as a non-negative integer no larger than `max`.
  std::uint64_t to_count(std::string_view tok, std::string_view what,
                         std::uint64_t max = std::numeric_limits<std::uint32_t>::max()) const {
    if (tok.empty()) fail_here(std::string("expected ") + std::string(what) + ", found " + describe_here());
    std::uint64_t value = 0;
    const char* first = tok.data();
    const char* last = tok.data() + tok.size();
    if (*first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec == std::errc::result_out_of_range || (ec == std::errc() && ptr == last && value > max)) {
      fail_at(offset_of(tok), std::string(what) + " " + quote_token(tok) + " is too large (at most " +
                                  std::to_string(max) + ")");
    }
    if (ec != std::errc() || ptr != last) {
      fail_at(offset_of(tok), std::string("expected ") + std::string(what) + ", found " + quote_token(tok));
    }
    return value;
  }
  std::uint64_t count(std::string_view what,
                      std::uint64_t max = std::numeric_limits<std::uint32_t>::max()) {
    return to_count(token(), what, max);
  }

  /// Byte offset of a view into this cursor's text.
  [[nodiscard]] std::size_t offset_of(std::string_view tok) const noexcept {
    return static_cast<std::size_t>(tok.data() - text_.data());
  }

  /// What stands at the cursor, for "found ..." in messages: a quoted token, "end of line"
  /// or "end of file".
  [[nodiscard]] std::string describe_here() const {
    std::size_t p = pos_;
    while (p < text_.size() && is_blank(text_[p])) ++p;
    if (p >= text_.size()) return "end of file";
    if (is_eol(text_[p])) return "end of line";
    std::size_t e = p;
    while (e < text_.size() && !is_space(text_[e])) ++e;
    return quote_token(text_.substr(p, e - p));
  }

  /// Throws parse_error at byte offset `pos`.
  [[noreturn]] void fail_at(std::size_t pos, std::string message) const {
    const TextPosition p = text_position(text_, pos);
    throw parse_error(file_, p.line, p.column, std::move(message));
  }
  /// Throws parse_error at the cursor (after blanks).
  [[noreturn]] void fail_here(std::string message) const {
    std::size_t p = pos_;
    while (p < text_.size() && is_blank(text_[p])) ++p;
    fail_at(p, std::move(message));
  }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::string file_;
};

/// Where a text file's content starts: after a UTF-8 byte order mark (EF BB BF), else at 0.
/// Every text reader (BVH, ASF, AMC, segment tables) calls this first, so all of them accept
/// the mark. Column numbers in messages still count the mark's three bytes.
/// Throws parse_error at 1:1, "UTF-16 is not supported (convert the file to UTF-8)" (or
/// UTF-32), for a UTF-16 or UTF-32 byte order mark (FF FE, FE FF, FF FE 00 00, 00 00 FE FF),
/// and when the first or second byte is NUL (UTF-16 without a mark: its first character, if
/// it is below U+0100 as every character of a mocap header is, has a NUL byte before or after
/// it). A NUL further on is left to the reader, which reports it where it stands as a byte
/// that does not belong there (binary junk is not called UTF-16).
inline std::size_t text_start(std::string_view text, const std::string& file) {
  auto starts = [&](std::string_view prefix) { return text.substr(0, prefix.size()) == prefix; };
  using namespace std::string_view_literals;
  if (starts("\xEF\xBB\xBF"sv)) return 3;
  if (starts("\xFF\xFE\0\0"sv) || starts("\0\0\xFE\xFF"sv)) {
    throw parse_error(file, 1, 1, "UTF-32 is not supported (convert the file to UTF-8)");
  }
  const bool utf16_mark = starts("\xFF\xFE"sv) || starts("\xFE\xFF"sv);
  const bool utf16_nul = text.size() >= 2 && (text[0] == '\0' || text[1] == '\0');
  if (utf16_mark || utf16_nul) {
    throw parse_error(file, 1, 1, "UTF-16 is not supported (convert the file to UTF-8)");
  }
  return 0;
}

/// ASCII case-insensitive comparison (keywords in BVH and ASF are matched this way).
constexpr bool iequals(std::string_view a, std::string_view b) noexcept {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i];
    char y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

DEEPSIG_END_NAMESPACE
