// libFuzzer target for the model loader (deepsig/learn/model_io.hpp).
//
// Feeds arbitrary bytes to parse_model for two encoder shapes (the tiny configuration of the
// golden file and the paper's CMU configuration) and to parse_model_bytes (version-2 files of
// any shape). Any outcome but success or deepsig::format_error
// (a crash, a sanitizer report, another exception type, an allocation larger than the input
// justifies) is a bug. A successfully parsed model must re-serialize to exactly the same bytes.
//
// Build and run (clang; about 60 s; seed the corpus with the golden file):
//   clang++ -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -I include
//       fuzz/fuzz_model.cpp -o /tmp/fuzz_model            (one line)
//   mkdir -p /tmp/fuzz_model_corpus && cp fuzz/corpus/fuzz_model/* /tmp/fuzz_model_corpus/
//   /tmp/fuzz_model -max_total_time=60 -rss_limit_mb=1024 /tmp/fuzz_model_corpus
// or with -DDEEPSIG_BUILD_FUZZERS=ON (CXX=clang++) and fuzz/run.sh, which seeds from
// fuzz/corpus/fuzz_model/ (the golden model file of tests/data/).
//
// Because the header carries a CRC-32, random mutations almost always stop at the checksum.
// Define DEEPSIG_FUZZ_RESEAL=1 (-DDEEPSIG_FUZZ_RESEAL=1) to have the target rewrite the size and
// checksum fields of every input first, so the fuzzer explores the parser behind them.
#include <deepsig/learn/model.hpp>
#include <deepsig/learn/model_io.hpp>
#include <deepsig/motion/cmu_layout.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

namespace {

// The golden file's configuration (tests/learn/golden_model_def.hpp), repeated here so the
// target builds without the test sources: 2 channels of 2 and 1 DOFs, 3 frames, layers 8-4.
struct TinyLayout {
  static constexpr std::string_view name = "tiny3";
  static constexpr std::array<deepsig::DofRef, 3> dofs{{
      {"arm", deepsig::DofKind::rx}, {"arm", deepsig::DofKind::ry}, {"leg", deepsig::DofKind::rx}}};
  static constexpr std::array<std::uint16_t, 3> channel_dofs{0, 1, 2};
  static constexpr std::array<deepsig::ChannelDef, 2> channels{{{"arm", 0, 2}, {"leg", 2, 1}}};
};
using TinyEncoder = deepsig::MultiChannelEncoder<TinyLayout, 3, deepsig::LayerSizes<8, 4>>;

template <class E>
void parse_as(std::string_view bytes) {
  try {
    const E model = deepsig::parse_model<E>(bytes, "fuzz");
    if (deepsig::serialize_model(model) != bytes) std::abort();  // round trip must be exact
  } catch (const deepsig::format_error&) {
    // Expected for almost every input.
  }
}

// The run-time Model (format version 2) of learn/model.hpp.
void parse_any(std::string_view bytes) {
  try {
    const deepsig::Model model = deepsig::parse_model_bytes(bytes, "fuzz");
    if (deepsig::serialize_model(model) != bytes) std::abort();  // round trip must be exact
  } catch (const deepsig::format_error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
#if defined(DEEPSIG_FUZZ_RESEAL) && DEEPSIG_FUZZ_RESEAL
  if (bytes.size() >= deepsig::kFileHeaderSize) deepsig::seal_file(bytes);
#endif
  parse_as<TinyEncoder>(bytes);
  parse_as<deepsig::MultiChannelEncoder<deepsig::CmuLayout>>(bytes);
  parse_any(bytes);
  return 0;
}
