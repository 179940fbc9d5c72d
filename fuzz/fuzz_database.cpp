// libFuzzer target for the motion database loader (deepsig/index/database.hpp).
//
// Feeds arbitrary bytes to parse_database. Any outcome but success or deepsig::format_error (a
// crash, a sanitizer report, another exception type, an allocation larger than the input
// justifies) is a bug. A successfully parsed database must re-serialize to exactly the same
// bytes, and answer a k-NN query, an exact lookup and a radius query without failing.
//
// Build and run (clang; about 60 s; seed the corpus with the golden file):
//   clang++ -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -I include
//       fuzz/fuzz_database.cpp -o /tmp/fuzz_database            (one line)
//   mkdir -p /tmp/fuzz_database_corpus && cp fuzz/corpus/fuzz_database/* /tmp/fuzz_database_corpus/
//   /tmp/fuzz_database -max_total_time=60 -rss_limit_mb=1024 /tmp/fuzz_database_corpus
// or with -DDEEPSIG_BUILD_FUZZERS=ON (CXX=clang++) and fuzz/run.sh, which seeds from
// fuzz/corpus/fuzz_database/ (the golden database file of tests/data/).
//
// Because the header carries a CRC-32, random mutations almost always stop at the checksum.
// Define DEEPSIG_FUZZ_RESEAL=1 (-DDEEPSIG_FUZZ_RESEAL=1) to have the target rewrite the size and
// checksum fields of every input first, so the fuzzer explores the parser behind them.
#include <deepsig/index/database.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
#if defined(DEEPSIG_FUZZ_RESEAL) && DEEPSIG_FUZZ_RESEAL
  if (bytes.size() >= deepsig::kFileHeaderSize) deepsig::seal_file(bytes);
#endif
  try {
    const deepsig::MotionDatabase db = deepsig::parse_database(bytes, "fuzz");
    if (deepsig::serialize_database(db) != bytes) std::abort();  // round trip must be exact
    std::vector<std::uint32_t> q(db.words_per_signature(), 0x5a5a5a5au);
    if (!db.empty()) q = db.signature_words(db.size() / 2);
    const auto near = db.knn(q, 3);
    if (!db.empty() && (near.empty() || near.front().distance != 0.0)) std::abort();
    if (!db.empty() && db.find_exact(q).empty()) std::abort();
    (void)db.radius(q, 4.0);
    if (!db.empty()) (void)db.segment(db.size() - 1);
  } catch (const deepsig::format_error&) {
    // Expected for almost every input.
  }
  return 0;
}
