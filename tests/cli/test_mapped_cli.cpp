// The commands that read a database (query, match, reconstruct, eval reconstruction, export,
// import --like) open it with map_database (issue 11: queries page in only what they touch).
// Their results on a mapped format-2 file are those of the loaded database (checked here
// against load_database and the library's own knn and match_clips); a truncated or malformed
// file is one line and exit status 2 from every one of them, never a crash; a damaged checksum
// is not seen by a mapped open (by design: `info --verify` checks it), and a damaged frame range
// stops a command that uses it with the library's error (MotionDatabase::segment checks each
// mapped range as it hands it out), before a clip is cut at it.
#include "cli/cli_fixtures.hpp"

#include <deepsig/deepsig.hpp>

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

using namespace cli_test;

namespace {

// One trained sample per test process (ctest runs each test in its own process).
const TrainedSample& trained() {
  static const TrainedSample t = train_sample("mapped");
  return t;
}

fs::path db_file() { return trained().dir / "m.dsdb"; }

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

std::uint64_t get_u64(const std::string& b, std::size_t at) {
  std::uint64_t v = 0;
  for (std::size_t i = 8; i-- > 0;) v = v << 8 | static_cast<unsigned char>(b[at + i]);
  return v;
}

void put_u32(std::string& b, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) b[at + i] = static_cast<char>((v >> (8 * i)) & 0xffu);
}

// The unsigned number after `"key": ` at `from` or later, and where it ends.
std::uint64_t json_uint(const std::string& s, const std::string& key, std::size_t& from) {
  const std::string k = "\"" + key + "\": ";
  const std::size_t at = s.find(k, from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "no " << key << " after " << from;
    from = s.size();
    return 0;
  }
  char* end = nullptr;
  const std::uint64_t v = std::strtoull(s.c_str() + at + k.size(), &end, 10);
  from = static_cast<std::size_t>(end - s.c_str());
  return v;
}

double json_double(const std::string& s, const std::string& key, std::size_t& from) {
  const std::string k = "\"" + key + "\": ";
  const std::size_t at = s.find(k, from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "no " << key << " after " << from;
    from = s.size();
    return 0.0;
  }
  char* end = nullptr;
  const double v = std::strtod(s.c_str() + at + k.size(), &end);
  from = static_cast<std::size_t>(end - s.c_str());
  return v;
}

// The query signatures of `query --json` output, W words each, row-major (the hex string
// prints the last word first).
std::vector<std::uint32_t> json_signatures(const std::string& out, std::size_t words) {
  std::vector<std::uint32_t> sigs;
  const std::string key = "\"signature\": \"";
  for (std::size_t at = out.find(key); at != std::string::npos; at = out.find(key, at + 1)) {
    const std::string hex = out.substr(at + key.size(), 8 * words);
    std::vector<std::uint32_t> row(words);
    for (std::size_t i = 0; i < words; ++i) {
      row[words - 1 - i] = static_cast<std::uint32_t>(std::strtoul(hex.substr(8 * i, 8).c_str(), nullptr, 16));
    }
    sigs.insert(sigs.end(), row.begin(), row.end());
  }
  return sigs;
}

}  // namespace

// The sample database is format 2, so the commands map it.
TEST(MappedCli, TheSampleDatabaseIsMapped) {
  const std::string bytes = slurp(db_file());
  ASSERT_GE(bytes.size(), 128u);
  EXPECT_EQ(bytes.substr(0, 8), "DSIGMTDB");
  EXPECT_EQ(static_cast<unsigned char>(bytes[8]), 2u) << "format version";
  const deepsig::MotionDatabase mapped = deepsig::map_database(db_file());
  EXPECT_TRUE(mapped.is_mapped());
  EXPECT_TRUE(mapped == deepsig::load_database(db_file()));
}

// query on the mapped file lists, for every query segment, exactly the neighbours (ids and
// distances, in order) that knn on the loaded database gives for the signature it printed.
TEST(MappedCli, QueryGivesTheLoadedDatabasesNeighbours) {
  const TrainedSample& t = trained();
  const std::size_t k = 12;
  const CliResult r = run_cli("query --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") + " -k " +
                                  std::to_string(k) + " --json",
                              t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const deepsig::MotionDatabase loaded = deepsig::load_database(db_file());
  const std::size_t w = loaded.words_per_signature();
  const std::vector<std::uint32_t> sigs = json_signatures(r.out, w);
  const std::size_t queries = sigs.size() / w;
  ASSERT_GE(queries, 2u) << r.out;
  // The flat list at the end: every entry ends with "segment": id, "query": q.
  const std::size_t flat = r.out.find("\"query\": ");
  ASSERT_NE(flat, std::string::npos) << r.out;
  std::size_t at = r.out.rfind("{\"rank\": 1,", flat);
  std::size_t checked = 0;
  for (std::size_t q = 0; q < queries; ++q) {
    const std::vector<deepsig::Neighbor> want =
        loaded.knn(std::span<const std::uint32_t>(sigs.data() + q * w, w), k);
    ASSERT_EQ(want.size(), k);
    for (std::size_t i = 0; i < want.size(); ++i) {
      const double distance = json_double(r.out, "distance", at);
      const std::uint64_t segment = json_uint(r.out, "segment", at);
      const std::uint64_t query = json_uint(r.out, "query", at);
      EXPECT_EQ(query, q);
      EXPECT_EQ(segment, want[i].id) << "query " << q << " rank " << i + 1;
      EXPECT_EQ(distance, want[i].distance) << "query " << q << " rank " << i + 1;
      ++checked;
    }
  }
  EXPECT_EQ(checked, queries * k);
  EXPECT_EQ(count(r.out, "\"query\": "), queries * k) << r.out;
}

// match on the mapped file gives match_clips on the loaded database, for the query clip's
// signatures as query prints them (both commands cut the file into the same automatic segments).
TEST(MappedCli, MatchGivesTheLoadedDatabasesMatches) {
  const TrainedSample& t = trained();
  const std::string clip = sample("cmu/amc/16_15.amc");
  const CliResult q = run_cli("query --db " + t.db + " --model " + t.model + " " + clip + " -k 1 --json", t.dir);
  ASSERT_EQ(q.status, 0) << q.err;
  const CliResult r = run_cli("match --db " + t.db + " --model " + t.model + " " + clip + " -k 4 --json", t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const deepsig::MotionDatabase loaded = deepsig::load_database(db_file());
  const std::vector<std::uint32_t> sigs = json_signatures(q.out, loaded.words_per_signature());
  ASSERT_FALSE(sigs.empty());
  deepsig::MatchOptions opt;
  opt.k = 4;
  const std::vector<deepsig::ClipMatch> want = deepsig::match_clips(loaded, sigs, opt);
  ASSERT_EQ(want.size(), 4u);
  EXPECT_EQ(count(r.out, "\"rank\": "), want.size()) << r.out;
  std::size_t at = r.out.find("\"results\": [");
  ASSERT_NE(at, std::string::npos) << r.out;
  for (const deepsig::ClipMatch& m : want) {
    const double cost = json_double(r.out, "cost", at);
    const std::size_t clip_at = r.out.find("\"clip\": ", at);
    ASSERT_NE(clip_at, std::string::npos);
    EXPECT_EQ(r.out.compare(clip_at + 9, loaded.clip(m.clip).path.size(), loaded.clip(m.clip).path), 0)
        << loaded.clip(m.clip).path << "\n" << r.out;
    EXPECT_EQ(json_uint(r.out, "start_frame", at), loaded.segment(m.first_segment).first + 1u);
    EXPECT_EQ(json_uint(r.out, "end_frame", at), loaded.segment(m.last_segment).last + 1u);
    EXPECT_EQ(json_uint(r.out, "first_segment", at), m.first_segment);
    EXPECT_EQ(json_uint(r.out, "last_segment", at), m.last_segment);
    EXPECT_EQ(cost, m.cost);
  }
}

// A truncated or malformed database: exit status 2 and one line naming the file, from every
// command that opens one, before any output file is written.
TEST(MappedCli, TruncatedOrMalformedDatabaseIsOneLine) {
  const TrainedSample& t = trained();
  const fs::path dir = tmp_dir("mapped-bad");
  const std::string bytes = slurp(db_file());
  ASSERT_GT(bytes.size(), 256u);
  struct Bad {
    std::string name, bytes, what;
  };
  std::string bad_magic = bytes;
  bad_magic[0] = 'X';
  std::string bad_section = bytes;
  put_u32(bad_section, 48 + 16 + 0, 0xfff0u);  // the signatures section's offset, past the end
  const std::vector<Bad> cases{
      {"cut.dsdb", bytes.substr(0, bytes.size() - 64), "truncated"},
      {"header.dsdb", bytes.substr(0, 40), "truncated"},
      {"empty.dsdb", std::string(), "error"},
      {"magic.dsdb", bad_magic, "not a deepsig database file"},
      {"section.dsdb", bad_section, "the signatures section is at offset"},
  };
  // Codes for import --like (from the good file).
  ASSERT_EQ(run_cli("export --npy " + quoted(dir / "codes") + " " + t.db, dir).status, 0);
  for (const Bad& b : cases) {
    const fs::path file = dir / b.name;
    write_bytes(file, b.bytes);
    const std::string db = quoted(file);
    const fs::path out = dir / "out.amc";
    for (const std::string& args :
         {"query --db " + db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc"),
          "match --db " + db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc"),
          "reconstruct --db " + db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") +
              " --channel left_arm -o " + quoted(out),
          "eval reconstruction --model " + t.model + " --db " + db + " " + sample("cmu/bvh/01_01.bvh"),
          "export --npy " + quoted(dir / "x") + " " + db,
          "import --npy " + quoted(dir / "codes") + " --like " + db + " -o " + quoted(dir / "y.dsdb"),
          "info " + db}) {
      // info tells a database by its magic, so a file without it is not one to info.
      if (b.name == "magic.dsdb" && args.rfind("info ", 0) == 0) continue;
      const CliResult r = run_cli(args, dir);
      EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
      EXPECT_EQ(count(r.err, "\n"), 1u) << args << "\n" << r.err;
      EXPECT_NE(r.err.find(file.string()), std::string::npos) << args << "\n" << r.err;
      EXPECT_NE(r.err.find(b.what), std::string::npos) << args << "\n" << r.err;
      EXPECT_EQ(r.out, "") << args;
    }
    EXPECT_FALSE(fs::exists(out)) << b.name;
    EXPECT_FALSE(fs::exists(dir / "x.codes.npy")) << b.name;
    EXPECT_FALSE(fs::exists(dir / "y.dsdb")) << b.name;
  }
}

// A damaged signature byte with the checksum not updated: a mapped open does not read the
// checksum, so query still answers (documented, README and docs/scale.md); `info --verify`
// reports the mismatch.
TEST(MappedCli, ChecksumIsLeftToInfoVerify) {
  const TrainedSample& t = trained();
  const fs::path dir = tmp_dir("mapped-crc");
  std::string bytes = slurp(db_file());
  const std::uint64_t sigs_at = get_u64(bytes, 48 + 16);
  bytes[sigs_at] = static_cast<char>(bytes[sigs_at] ^ 0x01);
  const fs::path bad = dir / "crc.dsdb";
  write_bytes(bad, bytes);
  CliResult r = run_cli("query --db " + quoted(bad) + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") + " --json", dir);
  EXPECT_EQ(r.status, 0) << r.err;
  r = run_cli("export --npy " + quoted(dir / "x") + " " + quoted(bad), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  r = run_cli("info --verify " + quoted(bad), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(bad.string() + ": error: at byte 20: checksum mismatch"), std::string::npos) << r.err;
}

// Frame ranges past the end of their clip, in a file resealed so that its checksum is valid. A
// mapped open does not read the ranges, but the library checks each one it hands out
// (MotionDatabase::segment), so the commands that cut database clips at them stop with one line,
// the full load's format_error for the segment they touched first (the file, the byte, the
// segment, its frames and its clip's frames), before any output file is written; `info
// --verify` (the full load) reports the first one in the same words.
TEST(MappedCli, DamagedFrameRangesStopTheCommandsWithTheLibrarysError) {
  const TrainedSample& t = trained();
  const fs::path dir = tmp_dir("mapped-ranges");
  std::string bytes = slurp(db_file());
  const deepsig::MotionDatabase good = deepsig::load_database(db_file());
  const std::uint64_t ranges_at = get_u64(bytes, 48 + 32), ranges_size = get_u64(bytes, 48 + 40);
  ASSERT_EQ(ranges_size % 8, 0u);
  ASSERT_EQ(ranges_size / 8, good.size());
  ASSERT_LE(ranges_at + ranges_size, bytes.size());
  for (std::uint64_t s = 0; s < ranges_size / 8; ++s) put_u32(bytes, static_cast<std::size_t>(ranges_at + 8 * s + 4), 0xffffffu);
  deepsig::seal_file(bytes);
  const fs::path bad = dir / "ranges.dsdb";
  write_bytes(bad, bytes);
  // The library's message for segment s of the damaged file.
  const auto message = [&](std::uint64_t s) {
    const deepsig::SegmentInfo seg = good.segment(s);
    std::string m = bad.string();
    m.append(": error: at byte ").append(std::to_string(ranges_at + 8 * s)).append(": segment ");
    m.append(std::to_string(s)).append(" has frames ").append(std::to_string(seg.first)).append("..16777215");
    m.append(", outside clip ").append(std::to_string(seg.clip)).append("'s ");
    m.append(std::to_string(good.clip(seg.clip).frames)).append(" frames\n");
    return m;
  };
  const std::string db = quoted(bad);
  for (const std::string& args :
       {"query --db " + db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") + " --html " + quoted(dir / "q.html"),
        "match --db " + db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") + " --html " + quoted(dir / "m.html"),
        "reconstruct --db " + db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") + " --channel left_arm -o " +
            quoted(dir / "out.amc")}) {
    const CliResult r = run_cli(args, dir);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    const std::string key = ": segment ";
    const std::size_t at = r.err.find(key);
    ASSERT_NE(at, std::string::npos) << args << "\n" << r.err;
    const std::uint64_t s = std::strtoull(r.err.c_str() + at + key.size(), nullptr, 10);
    ASSERT_LT(s, good.size()) << r.err;
    EXPECT_EQ(r.err, message(s)) << args;
  }
  EXPECT_FALSE(fs::exists(dir / "q.html"));
  EXPECT_FALSE(fs::exists(dir / "m.html"));
  EXPECT_FALSE(fs::exists(dir / "out.amc"));
  const CliResult r = run_cli("info --verify " + db, dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err, message(0));
}
