// libFuzzer target for the layout-file reader (io/layout_file.hpp).
//
// Any input either parses or throws deepsig::error (anything else escaping, a crash, a hang,
// a leak or a sanitizer report is a bug). When it parses, the layout must be valid
// (LayoutSpec::validate), format_layout must write it, and reading that text back must give
// the same layout: the writer and the reader agree on every layout the reader accepts.
//
// Build: clang++ -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -I include fuzz/fuzz_layout.cpp
#include <deepsig/io/layout_file.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace {

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_layout: broken promise: %s\n", what);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  deepsig::LayoutSpec spec;
  try {
    spec = deepsig::parse_layout(text, "fuzz.layout");
  } catch (const deepsig::error&) {
    return 0;
  }
  try {
    spec.validate();
  } catch (const deepsig::error&) {
    fail("parse_layout returned an invalid layout");
  }
  std::string written;
  try {
    written = deepsig::format_layout(spec);
  } catch (const deepsig::error&) {
    fail("format_layout refused a layout parse_layout accepted");
  }
  deepsig::LayoutSpec again;
  try {
    again = deepsig::parse_layout(written, "again.layout");
  } catch (const deepsig::error&) {
    fail("the written layout does not parse");
  }
  if (!(again == spec)) fail("the written layout reads back differently");
  return 0;
}
