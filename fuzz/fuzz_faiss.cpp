// libFuzzer target for the FAISS IndexBinaryFlat and NumPy .npy readers (deepsig/io/faiss.hpp).
//
// Feeds arbitrary bytes to parse_faiss_binary_flat and parse_npy. Any outcome but success or
// deepsig::format_error (a crash, a sanitizer report, another exception type, an allocation
// larger than the input justifies) is a bug. A parsed IndexBinaryFlat file re-serializes to
// the same bytes (deepsig always writes is_trained 1, so only for such inputs), and its codes
// import into a database of the default shape unless a code has padding bits set (format_error).
//
// Build and run (clang), or with -DDEEPSIG_BUILD_FUZZERS=ON and fuzz/run.sh, which seeds from
// fuzz/corpus/fuzz_faiss/ (a small IBxF file and a small .npy file):
//   clang++ -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -I include fuzz/fuzz_faiss.cpp -o /tmp/fuzz_faiss
//   /tmp/fuzz_faiss -max_total_time=60 -rss_limit_mb=1024 fuzz/corpus/fuzz_faiss
#include <deepsig/io/faiss.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const deepsig::BinaryCodes codes = deepsig::parse_faiss_binary_flat(bytes, "fuzz");
    if (bytes.size() > 20 && bytes[20] == 1 && deepsig::serialize_faiss_binary_flat(codes) != bytes) std::abort();
    if (codes.count() > 0 && codes.code_size <= 512) {
      const auto [c, b] = deepsig::default_shape(codes.code_size, "fuzz");
      const deepsig::MotionDatabase db = deepsig::database_from_codes(codes, c, b, "fuzz", 120.0, "fuzz");
      if (db.size() != codes.count()) std::abort();
      if (deepsig::database_codes(db) != deepsig::BinaryCodes{codes.code_size, codes.codes, deepsig::kFaissMetricL2}) {
        std::abort();
      }
    }
  } catch (const deepsig::format_error&) {
    // Expected for almost every input.
  }
  try {
    const deepsig::NpyArray a = deepsig::parse_npy(bytes, "fuzz");
    if (a.descr == "|u1" && a.shape.size() == 2) {
      try {
        (void)deepsig::npy_codes(a, "fuzz");
      } catch (const deepsig::format_error&) {
      }
    }
    if (a.descr == "<i8" && a.shape.size() == 1 && deepsig::npy_i64(a, "fuzz").size() != a.shape[0]) std::abort();
  } catch (const deepsig::format_error&) {
  }
  return 0;
}
