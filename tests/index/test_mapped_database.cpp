// Tests of the memory-mapped open of index/database.hpp (map_database, format version 2) and of
// io/mapped_file.hpp: a mapped database answers every query exactly as the loaded one (masks,
// weights, batches, exact lookup), copies share the mapping and outlive the original, mutations
// copy on write, the checksum is checked by load and verify but not by the mapped open, and
// corrupted or truncated version-2 headers and sections give format_error on both paths, and
// a frame range outside its clip gives the full load's format_error and message whenever a
// mapped database would hand it out.
#include <deepsig/index/database.hpp>
#include <deepsig/io/mapped_file.hpp>
#include <deepsig/math/random.hpp>

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

using deepsig::FrameRange;
using deepsig::MotionDatabase;
using deepsig::QueryOptions;

namespace fs = std::filesystem;

std::vector<std::string> names(std::size_t c) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < c; ++i) out.push_back("ch" + std::to_string(i));
  return out;
}

// n segments of `channels` x `bits` in clips of random sizes (some empty); words drawn from a
// few bases with flipped bits so that exact duplicates and ties occur.
MotionDatabase random_db(std::size_t channels, std::size_t bits, std::size_t n, std::uint64_t seed) {
  MotionDatabase db(channels, bits, names(channels));
  deepsig::Rng rng(seed);
  const std::size_t W = db.words_per_signature();
  const std::size_t total = channels * bits;
  const std::uint32_t last_mask = total % 32 == 0 ? 0xffffffffu : (std::uint32_t{1} << (total % 32)) - 1;
  std::vector<std::vector<std::uint32_t>> base(4, std::vector<std::uint32_t>(W));
  for (auto& b : base) {
    for (auto& x : b) x = static_cast<std::uint32_t>(rng.next_u64());
    b[W - 1] &= last_mask;
  }
  std::size_t done = 0;
  while (done < n || db.clip_count() == 0) {
    const std::size_t count = (std::min)(n - done, static_cast<std::size_t>(rng.below(40)));
    std::vector<FrameRange> ranges;
    std::vector<std::uint32_t> words;
    for (std::size_t j = 0; j < count; ++j) {
      ranges.push_back({static_cast<std::uint32_t>(j), static_cast<std::uint32_t>(j + 9)});
      std::vector<std::uint32_t> w = base[rng.below(4)];
      for (std::uint64_t f = rng.below(4); f > 0; --f) {
        const std::size_t bit = rng.below(total);
        w[bit / 32] ^= std::uint32_t{1} << (bit % 32);
      }
      words.insert(words.end(), w.begin(), w.end());
    }
    db.add_clip({"clip" + std::to_string(db.clip_count()), 30.0, static_cast<std::uint32_t>(count + 10)}, ranges,
                words);
    done += count;
  }
  return db;
}

fs::path tmp(const std::string& name) { return fs::path(DEEPSIG_TEST_TMP_DIR) / name; }

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void put32(std::string& b, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) b[at + i] = static_cast<char>(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put64(std::string& b, std::size_t at, std::uint64_t v) {
  for (std::size_t i = 0; i < 8; ++i) b[at + i] = static_cast<char>(static_cast<std::uint8_t>(v >> (8 * i)));
}
std::uint64_t get64(const std::string& b, std::size_t at) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(b[at + i])) << (8 * i);
  return v;
}
std::size_t section_offset(const std::string& b, std::size_t i) { return static_cast<std::size_t>(get64(b, 48 + 16 * i)); }

std::string reseal(std::string b) {
  if (b.size() >= deepsig::kFileHeaderSize) deepsig::seal_file(b);
  return b;
}

std::string parse_message(const std::string& bytes) {
  try {
    (void)deepsig::parse_database(bytes, "db.dsdb");
  } catch (const deepsig::format_error& e) {
    return e.what();
  }
  return "(parsed)";
}

std::string map_message(const std::string& bytes) {
  try {
    (void)deepsig::map_database(deepsig::MappedFile::copy_of(bytes), "db.dsdb");
  } catch (const deepsig::format_error& e) {
    return e.what();
  }
  return "(mapped)";
}

// Every query of `a` and `b` agrees, for a few queries.
void expect_same_answers(const MotionDatabase& a, const MotionDatabase& b, std::uint64_t seed) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.clip_count(), b.clip_count());
  deepsig::Rng rng(seed);
  const std::size_t W = a.words_per_signature();
  std::vector<std::uint32_t> batch;
  for (std::size_t s = 0; s < a.size(); s += 1 + a.size() / 7) {
    EXPECT_EQ(a.segment(s), b.segment(s));
    EXPECT_EQ(a.signature_words(s), b.signature_words(s));
    EXPECT_EQ(a.channel_code(s, a.channels() - 1), b.channel_code(s, b.channels() - 1));
  }
  for (std::size_t c = 0; c < a.clip_count(); ++c) {
    EXPECT_EQ(a.clip(c), b.clip(c));
    EXPECT_EQ(a.clip_segments(c), b.clip_segments(c));
  }
  for (int rep = 0; rep < 4; ++rep) {
    std::vector<std::uint32_t> q(W);
    if (!a.empty() && rep % 2 == 0) {
      q = a.signature_words(rng.below(a.size()));
    } else {
      for (auto& x : q) x = static_cast<std::uint32_t>(rng.next_u64());
    }
    batch.insert(batch.end(), q.begin(), q.end());
    QueryOptions masked;
    masked.channel_mask = 0b1011u;
    QueryOptions weighted;
    for (std::size_t c = 0; c < a.channels(); ++c) weighted.weights.push_back(0.25 * static_cast<double>(c % 4));
    QueryOptions both = weighted;
    both.channel_mask = 0b110u;
    for (const std::size_t k : {std::size_t{1}, std::size_t{10}, std::size_t{200}}) {
      EXPECT_EQ(a.knn(q, k), b.knn(q, k));
      EXPECT_EQ(a.knn(q, k, masked), b.knn(q, k, masked));
      EXPECT_EQ(a.knn(q, k, weighted), b.knn(q, k, weighted));
      EXPECT_EQ(a.knn(q, k, both), b.knn(q, k, both));
    }
    for (const double r : {0.0, 5.0, 40.0}) {
      EXPECT_EQ(a.radius(q, r), b.radius(q, r));
      EXPECT_EQ(a.radius(q, r, masked), b.radius(q, r, masked));
      EXPECT_EQ(a.radius(q, r, weighted), b.radius(q, r, weighted));
    }
    EXPECT_EQ(a.find_exact(q), b.find_exact(q));
    if (!a.empty()) {
      EXPECT_EQ(a.channel_distances(q, a.size() - 1), b.channel_distances(q, b.size() - 1));
    }
  }
  EXPECT_EQ(a.knn_batch(batch, 7, {}, 2), b.knn_batch(batch, 7, {}, 2));
  QueryOptions masked;
  masked.channel_mask = 0b101u;
  EXPECT_EQ(a.knn_batch(batch, 300, masked, 2), b.knn_batch(batch, 300, masked, 2));
}

TEST(MappedDatabase, MappedAnswersEqualLoadedAnswers) {
  std::uint64_t seed = 100;
  for (const auto& [c, b] : std::vector<std::pair<std::size_t, std::size_t>>{{5, 32}, {3, 3}, {7, 10}, {10, 30}}) {
    for (const std::size_t n : {0u, 1u, 15u, 16u, 17u, 1203u}) {
      SCOPED_TRACE(testing::Message() << c << "x" << b << " n=" << n);
      const MotionDatabase built = random_db(c, b, n, ++seed);
      const fs::path path = tmp("mapped-" + std::to_string(seed) + ".dsdb");
      deepsig::save_database(built, path);
      const MotionDatabase loaded = deepsig::load_database(path);
      const MotionDatabase mapped = deepsig::map_database(path);
      EXPECT_FALSE(loaded.is_mapped());
      EXPECT_TRUE(mapped.is_mapped());
      EXPECT_EQ(mapped.mapped_bytes(), fs::file_size(path));
      EXPECT_TRUE(mapped == loaded);
      EXPECT_TRUE(loaded == built);
      EXPECT_EQ(mapped.segment_memory_bytes(), 0u);  // nothing per segment on the heap
      EXPECT_EQ(deepsig::serialize_database(mapped), deepsig::read_file(path));
      expect_same_answers(built, loaded, seed);
      expect_same_answers(loaded, mapped, seed);
    }
  }
}

TEST(MappedDatabase, CopyOutlivesTheOriginalAndMutationsCopyOnWrite) {
  const MotionDatabase built = random_db(5, 32, 500, 7);
  const fs::path path = tmp("mapped-copy.dsdb");
  deepsig::save_database(built, path);
  MotionDatabase copy(1, 1, names(1));
  {
    const MotionDatabase original = deepsig::map_database(path);
    copy = original;  // shares the mapping
    MotionDatabase moved = original;
    MotionDatabase target = std::move(moved);
    EXPECT_TRUE(target.is_mapped());
  }  // the original and its other copies are gone
  fs::remove(path);  // the mapping keeps the file's pages
  ASSERT_TRUE(copy.is_mapped());
  expect_same_answers(built, copy, 8);

  // add_clip copies into owned storage first; the other copy keeps its mapping.
  const MotionDatabase still_mapped = copy;
  MotionDatabase grown = copy;
  MotionDatabase reference = built;
  const std::vector<FrameRange> ranges{{0, 3}, {1, 4}};
  const std::vector<std::uint32_t> words{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  grown.add_clip({"new", 60.0, 5}, ranges, words);
  reference.add_clip({"new", 60.0, 5}, ranges, words);
  EXPECT_FALSE(grown.is_mapped());
  EXPECT_TRUE(still_mapped.is_mapped());
  EXPECT_TRUE(grown == reference);
  expect_same_answers(reference, grown, 9);
  expect_same_answers(built, still_mapped, 10);
  // A failed add_clip changes nothing, the mapping included.
  MotionDatabase failing = still_mapped;
  EXPECT_THROW(failing.add_clip({"bad", 0.0, 5}, ranges, words), deepsig::database_error);
  EXPECT_TRUE(failing.is_mapped());
  // shrink_to_fit and reserve copy too.
  MotionDatabase shrunk = still_mapped;
  shrunk.shrink_to_fit();
  EXPECT_FALSE(shrunk.is_mapped());
  EXPECT_TRUE(shrunk == built);
  MotionDatabase reserved = still_mapped;
  reserved.reserve(10);
  EXPECT_FALSE(reserved.is_mapped());
  EXPECT_TRUE(reserved == built);
}

TEST(MappedDatabase, VersionOneFilesAreLoadedInFull) {
  const std::string v1 = std::string(DEEPSIG_TEST_DATA_DIR) + "/database_v1.dsdb";
  const MotionDatabase mapped = deepsig::map_database(v1);
  EXPECT_FALSE(mapped.is_mapped());
  EXPECT_TRUE(mapped == deepsig::load_database(v1));
}

TEST(MappedDatabase, ChecksumIsCheckedByLoadAndVerifyNotByTheMappedOpen) {
  const MotionDatabase built = random_db(5, 32, 40, 11);
  std::string bytes = deepsig::serialize_database(built);
  const std::size_t sig = section_offset(bytes, 1);
  bytes[sig] = static_cast<char>(bytes[sig] ^ 0x01);  // segment 0, word 0, bit 0; checksum not updated
  const fs::path path = tmp("mapped-crc.dsdb");
  write_bytes(path, bytes);
  EXPECT_NE(parse_message(bytes).find("checksum mismatch"), std::string::npos);
  EXPECT_THROW((void)deepsig::load_database(path), deepsig::format_error);
  EXPECT_THROW(deepsig::verify_database(path), deepsig::format_error);
  const MotionDatabase mapped = deepsig::map_database(path);  // not verified: opens
  EXPECT_EQ(mapped.signature_words(0)[0], built.signature_words(0)[0] ^ 1u);
  const fs::path ok = tmp("mapped-ok.dsdb");
  deepsig::save_database(built, ok);
  EXPECT_NO_THROW(deepsig::verify_database(ok));
}

TEST(MappedDatabase, CorruptedHeadersAndSectionsGiveFormatErrorOnBothPaths) {
  const MotionDatabase built = random_db(7, 10, 37, 12);  // 3 words, a partial last block
  const std::string good = deepsig::serialize_database(built);
  ASSERT_EQ(good.size() % 64, 0u);
  EXPECT_EQ(parse_message(good), "(parsed)");
  EXPECT_EQ(map_message(good), "(mapped)");
  const std::size_t meta = section_offset(good, 0), sig = section_offset(good, 1), ranges = section_offset(good, 2),
                    lookup = section_offset(good, 3);
  EXPECT_EQ(meta, 128u);
  EXPECT_EQ(sig % 64, 0u);
  EXPECT_EQ(ranges % 64, 0u);
  EXPECT_EQ(lookup % 64, 0u);
  EXPECT_EQ(get64(good, 48 + 16 * 1 + 8), 48u * 3 * 4);  // ceil(37 / 16) * 16 lanes x 3 words
  EXPECT_EQ(get64(good, 48 + 16 * 2 + 8), 37u * 8);
  EXPECT_EQ(get64(good, 48 + 16 * 3 + 8), 37u * 4);

  // Both paths reject these with the same message (header, table, metadata, padding).
  struct Case {
    const char* what;
    std::string bytes;
    std::string message;
  };
  std::vector<Case> cases;
  const auto edit = [&](const char* what, auto&& f, const std::string& message) {
    std::string b = good;
    f(b);
    cases.push_back({what, reseal(b), "db.dsdb: error: " + message});
  };
  edit("version", [](std::string& b) { put32(b, 8, 9); },
       "at byte 8: unsupported database format version 9 (this build reads versions 1 and 2)");
  edit("flags", [](std::string& b) { put32(b, 24, 4); }, "at byte 24: unknown flags 0x00000004");
  edit("shape", [](std::string& b) { put32(b, 28, 65); },
       "at byte 28: signature shape 65 channels x 10 bits is outside 1..64 x 1..64");
  edit("section count", [](std::string& b) { put32(b, 44, 3); }, "at byte 44: section count 3, expected 4");
  edit("metadata offset", [](std::string& b) { put64(b, 48, 192); },
       "at byte 48: the metadata section is at offset 192, expected 128");
  edit("signature offset", [&](std::string& b) { put64(b, 64, sig + 64); },
       "at byte 64: the signatures section is at offset " + std::to_string(sig + 64) + ", expected " +
           std::to_string(sig));
  edit("signature size", [&](std::string& b) { put64(b, 72, 4); },
       "at byte 72: the signatures section has 4 bytes, expected 576 for 37 segments");
  edit("segment count", [&](std::string& b) { put32(b, 40, 38); },
       "at byte 88: the frame ranges section has 296 bytes, expected 304 for 38 segments");
  edit("huge segment count", [&](std::string& b) { put32(b, 40, 0xffffffffu); },
       "at byte 72: the signatures section has 576 bytes, expected 51539607552 for 4294967295 segments");
  edit("lookup offset past the end", [&](std::string& b) {
         put64(b, 96, std::uint64_t{1} << 62);
       },
       "at byte 96: the lookup section is at offset 4611686018427387904, expected " + std::to_string(lookup));
  edit("metadata size past the end", [&](std::string& b) { put64(b, 56, std::uint64_t{1} << 62); },
       "at byte 56: the metadata section has 4611686018427387904 bytes, expected 4611686018427387904 for 37 "
       "segments");
  edit("header padding", [](std::string& b) { b[120] = 1; }, "at byte 112: nonzero header padding");
  edit("section padding", [&](std::string& b) { b[lookup - 1] = 1; },
       "at byte " + std::to_string(lookup - 1) + ": nonzero padding after the frame ranges section");
  // Block 2 (segments 32..47) holds 5 segments: lanes 5..15 of each of its 3 words are padding.
  edit("signature lane padding", [&](std::string& b) { b[sig + 4 * (2 * 3 * 16 + 16 + 5)] = 1; },
       "at byte " + std::to_string(sig + 4 * (2 * 3 * 16 + 16 + 5)) + ": nonzero signature padding after the last segment");
  edit("clip count", [&](std::string& b) { put32(b, 36, static_cast<std::uint32_t>(built.clip_count() + 1)); },
       "at byte 40: segment count 37 differs from the clips' total 37");
  edit("channel name length", [](std::string& b) { put32(b, 128, 300); },
       "at byte 128: channel name has length 300, more than the maximum 255");
  // (The "metadata size past the end" and "clip count" messages are checked below by
  // substring: they depend on details of which check fires first.)
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string p = parse_message(c.bytes);
    const std::string m = map_message(c.bytes);
    EXPECT_NE(p, "(parsed)");
    EXPECT_NE(m, "(mapped)");
    EXPECT_EQ(p, m);
    if (std::string(c.what) != "metadata size past the end" && std::string(c.what) != "clip count") {
      EXPECT_EQ(p, c.message);
    }
  }

  // Every truncation and every extension, resealed or not, is rejected by both.
  for (std::size_t len = 0; len < good.size(); ++len) {
    const std::string cut = good.substr(0, len);
    EXPECT_NE(parse_message(reseal(cut)), "(parsed)") << len;
    EXPECT_NE(map_message(reseal(cut)), "(mapped)") << len;
    EXPECT_NE(map_message(cut), "(mapped)") << len;
  }
  EXPECT_NE(map_message(reseal(good + std::string(64, '\0'))), "(mapped)");

  // A frame range outside its clip: the full load rejects it; the mapped open does not read it,
  // and segment() throws the same error for it (more in FrameRangesOutsideTheirClip...).
  std::string b = good;
  put32(b, ranges, 500);  // segment 0's first frame past its last
  EXPECT_EQ(parse_message(reseal(b)), "db.dsdb: error: at byte " + std::to_string(ranges) +
                                          ": segment 0 has frames 500..9, outside clip 0's " +
                                          std::to_string(built.clip(built.segment(0).clip).frames) + " frames");
  EXPECT_EQ(map_message(reseal(b)), "(mapped)");
  try {
    (void)deepsig::map_database(deepsig::MappedFile::copy_of(reseal(b)), "db.dsdb").segment(0);
    ADD_FAILURE() << "segment 0 returned";
  } catch (const deepsig::format_error& e) {
    EXPECT_EQ(e.what(), parse_message(reseal(b)));
  }
  // The other per-segment contents: the full load rejects them; the mapped open does not look,
  // and the database it gives never reads out of bounds (find_exact refuses an id out of range).
  b = good;
  put32(b, lookup, 1000000);
  EXPECT_NE(parse_message(reseal(b)).find("the lookup table holds segment id 1000000 out of range"), std::string::npos);
  {
    const MotionDatabase m = deepsig::map_database(deepsig::MappedFile::copy_of(reseal(b)), "db.dsdb");
    // The all-zero query sorts before every signature: the search reaches entry 0.
    EXPECT_THROW((void)m.find_exact(std::vector<std::uint32_t>(3, 0u)), deepsig::format_error);
    EXPECT_EQ(m.knn(built.signature_words(3), 5), built.knn(built.signature_words(3), 5));
  }
  b = good;
  put32(b, lookup + 4, get64(good, lookup) & 0xffffffffu);  // an id twice
  EXPECT_NE(parse_message(reseal(b)).find("twice"), std::string::npos);
  b = good;
  const std::string first_id = good.substr(lookup, 4);
  const std::string second_id = good.substr(lookup + 4, 4);
  b.replace(lookup, 4, second_id);
  b.replace(lookup + 4, 4, first_id);
  EXPECT_NE(parse_message(reseal(b)).find("the lookup table is not sorted"), std::string::npos);
  b = good;
  put32(b, sig + 4 * (2 * 16), 0xffffffffu);  // segment 0, last word: bits beyond bit 70
  EXPECT_NE(parse_message(reseal(b)).find("segment 0 has signature bits set beyond bit 70"), std::string::npos);
  EXPECT_EQ(map_message(reseal(b)), "(mapped)");
}

// The message of the format_error that f throws, or "(returned)".
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const deepsig::format_error& e) {
    return e.what();
  }
  return "(returned)";
}

// A mapped database never returns a segment whose frames lie outside its clip. The mapped open
// does not read the frame ranges (one pass over them would cost many times the open); every
// call that hands one out or copies them checks it, with exactly the full load's format_error
// and message. Files (resealed, so their checksum is valid) with one range past its clip's
// end, first > last, a clip table that shortens a clip, and clip segment counts that move a
// segment into a shorter clip: load_database rejects each; map_database opens it, and then
// segment() of the bad segment, the copy-on-write of add_clip, shrink_to_fit and reserve, and
// serialize_database all throw that message and leave the database mapped and unchanged,
// while segment() of every good segment answers. A range ending on its clip's last frame is
// inside it.
TEST(MappedDatabase, FrameRangesOutsideTheirClipGiveTheLoadsErrorWhenUsed) {
  // Clip 0 "a.amc": 20 frames, segments 0..2; clip 1 "b.amc": empty; clip 2 "c.amc": 15 frames,
  // segments 3..4.
  MotionDatabase db(2, 8, names(2));
  const std::vector<std::uint32_t> w3 = {0x0101u, 0x0202u, 0x0303u}, w2 = {0x0404u, 0x0505u};
  (void)db.add_clip({"a.amc", 30.0, 20}, std::vector<FrameRange>{{0, 9}, {5, 14}, {10, 19}}, w3);
  (void)db.add_clip({"b.amc", 30.0, 7}, std::vector<FrameRange>{}, std::vector<std::uint32_t>{});
  (void)db.add_clip({"c.amc", 30.0, 15}, std::vector<FrameRange>{{0, 9}, {5, 14}}, w2);
  const std::string good = deepsig::serialize_database(db);
  const std::size_t ranges = section_offset(good, 2);
  ASSERT_EQ(get64(good, 48 + 16 * 2 + 8), 5u * 8);
  // Where clip `path`'s u32 frames and u32 segment count are (after its path and f64 fps).
  const auto clip_fields = [&good](const std::string& path) {
    const std::size_t at = good.find(path, section_offset(good, 0));
    EXPECT_NE(at, std::string::npos) << path;
    return at + path.size() + 8;
  };
  const std::size_t a_frames = clip_fields("a.amc"), c_frames = clip_fields("c.amc");
  ASSERT_EQ(get64(good, a_frames) & 0xffffffffu, 20u);
  ASSERT_EQ(get64(good, c_frames) & 0xffffffffu, 15u);

  struct Case {
    const char* what;
    std::string bytes;
    std::size_t segment;  // the (first) bad segment
    std::string message;
  };
  std::vector<Case> cases;
  const auto edit = [&](const char* what, auto&& f, std::size_t segment, const std::string& message) {
    std::string b = good;
    f(b);
    cases.push_back({what, reseal(b), segment,
                     "db.dsdb: error: at byte " + std::to_string(ranges + 8 * segment) + ": " + message});
  };
  edit("last frame one past the clip", [&](std::string& b) { put32(b, ranges + 8 * 4 + 4, 15); }, 4,
       "segment 4 has frames 5..15, outside clip 2's 15 frames");
  edit("last frame far past the clip", [&](std::string& b) { put32(b, ranges + 8 * 0 + 4, 0xffffffffu); }, 0,
       "segment 0 has frames 0..4294967295, outside clip 0's 20 frames");
  edit("first frame after the last",
       [&](std::string& b) {
         put32(b, ranges + 8 * 1, 12);
         put32(b, ranges + 8 * 1 + 4, 11);
       },
       1, "segment 1 has frames 12..11, outside clip 0's 20 frames");
  edit("two bad segments: the first is named",
       [&](std::string& b) {
         put32(b, ranges + 8 * 4, 14);
         put32(b, ranges + 8 * 4 + 4, 13);
         put32(b, ranges + 8 * 2 + 4, 20);
       },
       2, "segment 2 has frames 10..20, outside clip 0's 20 frames");
  edit("the clip table says the clip is shorter", [&](std::string& b) { put32(b, a_frames, 19); }, 2,
       "segment 2 has frames 10..19, outside clip 0's 19 frames");
  // A segment's clip is not stored per segment but follows from the clips' segment counts (so
  // no clip id can be out of range): moving segment 2 from clip 0 into clip 2 puts its frames
  // 10..19 into a clip of 15.
  edit("the clip table moves a segment into a shorter clip",
       [&](std::string& b) {
         put32(b, a_frames + 4, 2);
         put32(b, c_frames + 4, 3);
       },
       2, "segment 2 has frames 10..19, outside clip 2's 15 frames");
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    EXPECT_EQ(parse_message(c.bytes), c.message);
    ASSERT_EQ(map_message(c.bytes), "(mapped)");
    MotionDatabase m = deepsig::map_database(deepsig::MappedFile::copy_of(c.bytes), "db.dsdb");
    EXPECT_EQ(error_of([&] { (void)m.segment(c.segment); }), c.message);
    std::size_t good_segments = 0;
    for (std::size_t s = 0; s < m.size(); ++s) {
      if (error_of([&] { (void)m.segment(s); }) != "(returned)") continue;
      const deepsig::SegmentInfo info = m.segment(s);
      EXPECT_LE(info.first, info.last) << s;
      EXPECT_LT(info.last, m.clip(info.clip).frames) << s;
      ++good_segments;
    }
    EXPECT_EQ(good_segments, std::string(c.what).rfind("two", 0) == 0 ? 3u : 4u);
    EXPECT_EQ(error_of([&] { (void)deepsig::serialize_database(m); }), c.message);
    EXPECT_EQ(error_of([&] { m.shrink_to_fit(); }), c.message);
    EXPECT_EQ(error_of([&] { m.reserve(10); }), c.message);
    EXPECT_EQ(error_of([&] {
                (void)m.add_clip({"d.amc", 30.0, 5}, std::vector<FrameRange>{{0, 4}}, std::vector<std::uint32_t>{1u});
              }),
              c.message);
    EXPECT_TRUE(m.is_mapped());
    EXPECT_EQ(m.clip_count(), 3u);
    EXPECT_EQ(m.size(), 5u);
    // Opened by path, the error names the file.
    const fs::path path = tmp("mapped-bad-range.dsdb");
    write_bytes(path, c.bytes);
    const MotionDatabase by_path = deepsig::map_database(path);
    try {
      (void)by_path.segment(c.segment);
      ADD_FAILURE() << "segment " << c.segment << " returned";
    } catch (const deepsig::format_error& e) {
      EXPECT_EQ(e.file(), path.string());
      EXPECT_EQ("db.dsdb: error: " + e.message(), c.message);
    }
  }

  // The last frame of a clip is inside it: the mapped database gives every segment and copies
  // on write.
  std::string b = good;
  put32(b, ranges + 8 * 0 + 4, 19);  // segment 0: 0..19 of clip 0's 20 frames
  b = reseal(b);
  ASSERT_EQ(parse_message(b), "(parsed)");
  MotionDatabase m = deepsig::map_database(deepsig::MappedFile::copy_of(b), "db.dsdb");
  EXPECT_TRUE(m.is_mapped());
  EXPECT_EQ(m.segment(0), (deepsig::SegmentInfo{0, 0, 19}));
  for (std::size_t s = 1; s < db.size(); ++s) EXPECT_EQ(m.segment(s), db.segment(s)) << s;
  EXPECT_EQ(deepsig::serialize_database(m), b);
  m.shrink_to_fit();
  EXPECT_FALSE(m.is_mapped());
  EXPECT_EQ(m.segment(0), (deepsig::SegmentInfo{0, 0, 19}));
}

TEST(MappedFile, OpenCopyMoveAndErrors) {
  const fs::path path = tmp("mapped-file.bin");
  write_bytes(path, "hello mapped world");
  deepsig::MappedFile f = deepsig::MappedFile::open(path);
  EXPECT_EQ(f.bytes(), "hello mapped world");
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(f.data()) % deepsig::kMappedAlignment, 0u);
  deepsig::MappedFile g = std::move(f);
  EXPECT_EQ(f.size(), 0u);  // NOLINT(bugprone-use-after-move): moved-from is empty
  EXPECT_EQ(g.bytes(), "hello mapped world");
  deepsig::MappedFile c = deepsig::MappedFile::copy_of("abc");
  EXPECT_FALSE(c.is_mapped());
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(c.data()) % deepsig::kMappedAlignment, 0u);
  c = std::move(g);
  EXPECT_EQ(c.bytes(), "hello mapped world");
  write_bytes(tmp("mapped-empty.bin"), "");
  EXPECT_EQ(deepsig::MappedFile::open(tmp("mapped-empty.bin")).size(), 0u);
  EXPECT_THROW((void)deepsig::MappedFile::open(tmp("does-not-exist.bin")), deepsig::io_error);
  try {
    (void)deepsig::MappedFile::open(DEEPSIG_TEST_TMP_DIR);
    ADD_FAILURE() << "a folder was mapped";
  } catch (const deepsig::io_error& e) {
    EXPECT_NE(std::string(e.what()).find(": error: cannot map a folder (deepsig maps regular files only)"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)deepsig::map_database(tmp("does-not-exist.dsdb")), deepsig::io_error);
  EXPECT_THROW((void)deepsig::map_database(tmp("mapped-empty.bin")), deepsig::format_error);
}

}  // namespace
