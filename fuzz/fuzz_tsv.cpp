// libFuzzer target for the segment-table (TSV) reader.
//
// Any input either parses or throws deepsig::error (anything else escaping, a crash, a hang,
// a leak or a sanitizer report is a bug). When it parses, every row must satisfy what the
// reader promises: a non-empty file path, first <= last (both 0 for whole-clip rows), a line
// after the header and within the text, and check_range must accept the row for a clip long
// enough and reject it (with parse_error) for one that is too short. The first input byte
// picks the column options, so the whole-clip and file-mapping paths are fuzzed too.
//
// Build: clang++ -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -I include fuzz/fuzz_tsv.cpp
#include <deepsig/io/segment_table.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

namespace {

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_tsv: broken promise: %s\n", what);
  std::abort();
}

std::size_t count_lines(std::string_view text) {
  std::size_t n = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\n') ++n;
    if (text[i] == '\r' && (i + 1 >= text.size() || text[i + 1] != '\n')) ++n;
  }
  return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  deepsig::SegmentTableOptions options;
  if (!text.empty()) {
    const auto mode = static_cast<unsigned char>(text.front());
    if (mode % 3 == 1) {  // mocap6-style: trial names mapped to files
      options.file_column = "trial";
      options.file_prefix = "../../amc/";
      options.file_suffix = ".amc";
    } else if (mode % 3 == 2) {  // HDM05-style: class labels
      options.label_column = "class";
    }
  }
  std::vector<deepsig::SegmentRow> rows;
  try {
    rows = deepsig::parse_segment_table(text, "fuzz.tsv", "base");
  } catch (const deepsig::error&) {
    return 0;
  }
  const std::size_t lines = count_lines(text);
  for (const deepsig::SegmentRow& r : rows) {
    if (r.file.empty()) fail("empty file path");
    if (r.first > r.last) fail("first > last");
    if (r.whole_clip && (r.first != 0 || r.last != 0)) fail("whole-clip row with frames");
    if (r.line < 2 || r.line > lines) fail("line out of range");
    // Outside a try: a long enough clip must be accepted.
    const deepsig::FrameRange range = deepsig::check_range(r, static_cast<std::size_t>(r.last) + 1);
    if (range.last != r.last) fail("check_range changed the frames");
    if (!r.whole_clip) {
      try {
        (void)deepsig::check_range(r, r.last);
        fail("check_range accepted a clip that is too short");
      } catch (const deepsig::parse_error&) {
      }
    }
  }
  return 0;
}
