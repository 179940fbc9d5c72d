// deepsig: implementation of io/segment_table.hpp. Include io/segment_table.hpp instead.
#pragma once

#include <algorithm>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/io/file.hpp"
#include "deepsig/io/text.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

/// One tab-separated field: its text without surrounding blanks and its 1-based byte column.
struct TsvField {
  std::string_view text;
  std::size_t column = 1;
};

constexpr bool tsv_blank(char c) noexcept { return c == ' ' || c == '\f' || c == '\v'; }

inline std::string_view tsv_trim(std::string_view s) noexcept {
  while (!s.empty() && tsv_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && tsv_blank(s.back())) s.remove_suffix(1);
  return s;
}

/// Splits one line (no line end) at tabs into `out` (cleared first). `column0` is the column
/// of the line's first byte.
inline void split_tsv_line(std::string_view line, std::size_t column0, std::vector<TsvField>& out) {
  out.clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t tab = line.find('\t', start);
    const std::string_view raw = line.substr(start, tab == std::string_view::npos ? line.size() - start : tab - start);
    std::size_t lead = 0;
    while (lead < raw.size() && tsv_blank(raw[lead])) ++lead;
    out.push_back({tsv_trim(raw), column0 + start + (lead < raw.size() ? lead : 0)});
    if (tab == std::string_view::npos) break;
    start = tab + 1;
  }
}

inline bool tsv_line_is_blank(std::string_view line) noexcept {
  for (const char c : line)
    if (!tsv_blank(c) && c != '\t') return false;
  return true;
}

/// Parses a 1-based frame number; throws parse_error at the field.
inline std::uint32_t tsv_frame(const TsvField& f, std::string_view what, const std::string& file,
                               std::size_t line) {
  auto fail = [&](const std::string& message) { throw parse_error(file, line, f.column, message); };
  const std::string name(what);
  if (f.text.empty()) fail("expected an integer " + name + ", found an empty field");
  std::string_view digits = f.text;
  const bool negative = digits.front() == '-';
  if (negative || digits.front() == '+') digits.remove_prefix(1);
  bool all_digits = !digits.empty();
  for (const char c : digits) all_digits = all_digits && c >= '0' && c <= '9';
  if (!all_digits) fail("expected an integer " + name + ", found " + quote_token(f.text));
  std::uint64_t value = 0;
  const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  const bool too_large = ec == std::errc::result_out_of_range ||
                         value > std::numeric_limits<std::uint32_t>::max();
  if (negative || (!too_large && value == 0)) {
    fail(name + " must be at least 1 (frames are 1-based), found " + quote_token(f.text));
  }
  if (too_large) {
    fail(name + " " + quote_token(f.text) + " is too large (at most " +
         std::to_string(std::numeric_limits<std::uint32_t>::max()) + ")");
  }
  (void)ptr;
  return static_cast<std::uint32_t>(value);
}

}  // namespace detail

inline std::vector<SegmentRow> parse_segment_table(std::string_view text, const std::string& file,
                                                   const std::filesystem::path& base_dir,
                                                   const SegmentTableOptions& options) {
  std::vector<SegmentRow> rows;
  std::size_t pos = text_start(text, file);  // past a UTF-8 byte order mark; UTF-16 is refused
  std::size_t line_no = 0;
  const std::size_t column0 = pos + 1;  // column of a line's first byte (after a BOM, 4 on line 1)
  // Next line [start, end) without its line end; false at the end of the text.
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    const std::size_t start = pos;
    while (pos < text.size() && text[pos] != '\n' && text[pos] != '\r') ++pos;
    line = text.substr(start, pos - start);
    if (pos < text.size()) {
      if (text[pos] == '\r' && pos + 1 < text.size() && text[pos + 1] == '\n') ++pos;
      ++pos;
    }
    ++line_no;
    return true;
  };

  // ---- header: the first line that is not blank ---------------------------------------------
  std::vector<detail::TsvField> fields;
  std::string_view line;
  bool have_header = false;
  while (next_line(line)) {
    const std::size_t c0 = line_no == 1 ? column0 : 1;
    if (detail::tsv_line_is_blank(line)) continue;
    detail::split_tsv_line(line, c0, fields);
    have_header = true;
    break;
  }
  if (!have_header) throw parse_error(file, line_no == 0 ? 1 : line_no, 1, "empty segment table: expected a header line");
  const std::size_t header_line = line_no;
  const std::vector<detail::TsvField> header = fields;
  std::string names;
  for (std::size_t k = 0; k < header.size(); ++k) {
    if (header[k].text.empty()) {
      throw parse_error(file, header_line, header[k].column, "empty column name (column " + std::to_string(k + 1) + ")");
    }
    for (std::size_t p = 0; p < k; ++p) {
      if (header[p].text == header[k].text) {
        throw parse_error(file, header_line, header[k].column, "duplicate column " + quote_token(header[k].text));
      }
    }
    names += (k ? ", " : "") + std::string(header[k].text);
  }
  auto find = [&](const std::string& name) -> std::optional<std::size_t> {
    for (std::size_t k = 0; k < header.size(); ++k)
      if (header[k].text == name) return k;
    return std::nullopt;
  };
  const std::optional<std::size_t> file_col = find(options.file_column);
  const std::optional<std::size_t> start_col = find(options.start_column);
  const std::optional<std::size_t> end_col = find(options.end_column);
  const std::optional<std::size_t> label_col = find(options.label_column);
  if (!file_col) {
    throw parse_error(file, header_line, 1,
                      "missing column '" + options.file_column + "' (the header has: " + names + ")");
  }
  if (start_col.has_value() != end_col.has_value()) {
    const std::string& have = start_col ? options.start_column : options.end_column;
    const std::string& miss = start_col ? options.end_column : options.start_column;
    throw parse_error(file, header_line, header[start_col ? *start_col : *end_col].column,
                      "column '" + have + "' without '" + miss + "'");
  }

  // ---- rows ---------------------------------------------------------------------------------
  while (next_line(line)) {
    if (detail::tsv_line_is_blank(line)) continue;
    detail::split_tsv_line(line, line_no == 1 ? column0 : 1, fields);
    if (fields.size() != header.size()) {
      throw parse_error(file, line_no, 1,
                        "expected " + std::to_string(header.size()) + " tab-separated fields (as in the header), found " +
                            std::to_string(fields.size()));
    }
    SegmentRow row;
    row.line = line_no;
    row.table = file;
    const detail::TsvField& f = fields[*file_col];
    if (f.text.empty()) {
      throw parse_error(file, line_no, f.column, "empty file name in column '" + options.file_column + "'");
    }
    std::filesystem::path p(options.file_prefix + std::string(f.text) + options.file_suffix);
    if (!p.is_absolute()) p = base_dir / p;
    row.file = p.lexically_normal();
    if (start_col) {
      const std::uint32_t start = detail::tsv_frame(fields[*start_col], options.start_column, file, line_no);
      const std::uint32_t end = detail::tsv_frame(fields[*end_col], options.end_column, file, line_no);
      if (start > end) {
        throw parse_error(file, line_no, fields[*start_col].column,
                          options.start_column + " " + std::to_string(start) + " is after " + options.end_column + " " +
                              std::to_string(end));
      }
      row.first = start - 1;
      row.last = end - 1;
      row.column = fields[*end_col].column;
    } else {
      row.whole_clip = true;
      row.column = f.column;
    }
    if (label_col) row.label = std::string(fields[*label_col].text);
    rows.push_back(std::move(row));
  }
  return rows;
}

inline std::vector<SegmentRow> read_segment_table(const std::filesystem::path& path,
                                                  const SegmentTableOptions& options) {
  const std::string text = read_file(path);
  return parse_segment_table(text, path.string(), path.parent_path(), options);
}

inline FrameRange check_range(const SegmentRow& row, std::size_t frames) {
  if (frames == 0) {
    throw parse_error(row.table, row.line, row.column, "'" + row.file.string() + "' has no frames");
  }
  if (row.whole_clip) {
    const std::size_t last = (std::min)(frames - 1, static_cast<std::size_t>(std::numeric_limits<std::uint32_t>::max()));
    return {0, static_cast<std::uint32_t>(last)};
  }
  if (row.last >= frames) {
    throw parse_error(row.table, row.line, row.column,
                      "end_frame " + std::to_string(static_cast<std::uint64_t>(row.last) + 1) + " is past the end of '" +
                          row.file.string() + "' (" + std::to_string(frames) + " frames)");
  }
  return {row.first, row.last};
}

DEEPSIG_END_NAMESPACE
