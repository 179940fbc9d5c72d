// libFuzzer target for the motion database loader (deepsig/index/database.hpp).
//
// Feeds arbitrary bytes to both readers: parse_database (the full load, which checks
// everything) and map_database over an aligned copy of the bytes (MappedFile::copy_of: the
// mapped open, which checks the header, the clip table and every section bound against the size
// but not the checksum or the per-segment contents). Any outcome but success or
// deepsig::format_error (a crash, a sanitizer report, another exception type, an allocation
// larger than the input justifies) is a bug. A successfully parsed version-2 database must
// re-serialize to exactly the same bytes (a version-1 one to a version-2 file that parses to the
// same database), and answer a k-NN query, an exact lookup and a radius query without failing;
// the mapped database must then be equal to it. A mapped database of bytes the full load
// rejects must still answer every query without reading out of bounds (find_exact may throw
// format_error for a lookup id out of range, and segment() for a frame range outside its clip).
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

namespace {

// Queries that must not fail on a database that opened. A mapped database of a file the full
// load rejects can hold segment ids out of range in its lookup table: find_exact then throws
// format_error, and a nearest neighbour need not be an exact match of a stored signature.
void exercise(const deepsig::MotionDatabase& db) {
  std::vector<std::uint32_t> q(db.words_per_signature(), 0x5a5a5a5au);
  if (!db.empty()) q = db.signature_words(db.size() / 2);
  const auto near = db.knn(q, 3);
  if (!db.empty() && near.empty()) std::abort();
  (void)db.radius(q, 4.0);
  (void)db.knn_batch(q, 2);
  if (!db.empty()) {
    (void)db.segment(db.size() - 1);
    (void)db.channel_code(0, 0);
  }
  (void)db.find_exact(q);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
#if defined(DEEPSIG_FUZZ_RESEAL) && DEEPSIG_FUZZ_RESEAL
  if (bytes.size() >= deepsig::kFileHeaderSize) deepsig::seal_file(bytes);
#endif
  bool parsed = false;
  deepsig::MotionDatabase db(1, 1, {"x"});
  try {
    db = deepsig::parse_database(bytes, "fuzz");
    parsed = true;
    const std::string again = deepsig::serialize_database(db);
    const bool v2 = bytes.size() >= 12 && static_cast<unsigned char>(bytes[8]) == 2;
    if (v2 && again != bytes) std::abort();  // round trip must be exact
    if (!v2 && !(deepsig::parse_database(again, "again") == db)) std::abort();
    exercise(db);
  } catch (const deepsig::format_error&) {
    // Expected for almost every input.
  }
  try {
    const deepsig::MotionDatabase mapped = deepsig::map_database(deepsig::MappedFile::copy_of(bytes), "fuzz");
    if (parsed && !(mapped == db)) std::abort();
    try {
      exercise(mapped);
    } catch (const deepsig::format_error&) {
      if (parsed) std::abort();  // only a corrupt lookup table or frame range may throw, and parse rejects those
    }
  } catch (const deepsig::format_error&) {
    if (parsed) std::abort();  // the mapped open accepts everything the full load accepts
  }
  return 0;
}
