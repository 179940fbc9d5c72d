// Tests of io/faiss.hpp: FAISS IndexBinaryFlat and NumPy .npy files of a MotionDatabase's codes.
#include <deepsig/io/faiss.hpp>

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using deepsig::BinaryCodes;
using deepsig::MotionDatabase;

// A database of `clips` clips of `per_clip` segments with seeded random signatures.
MotionDatabase random_db(std::size_t channels, std::size_t bits, std::size_t clips, std::size_t per_clip,
                         std::uint32_t seed) {
  std::vector<std::string> names;
  for (std::size_t c = 0; c < channels; ++c) names.push_back("ch" + std::to_string(c));
  MotionDatabase db(channels, bits, names);
  db.set_model_info({"cmu31", "positions", 0x12345678u});
  std::mt19937 rng(seed);
  const std::size_t w = db.words_per_signature();
  const std::size_t total = channels * bits;
  const std::uint32_t last_mask = total % 32 == 0 ? 0xffffffffu : (1u << (total % 32)) - 1u;
  for (std::size_t c = 0; c < clips; ++c) {
    std::vector<deepsig::FrameRange> ranges;
    std::vector<std::uint32_t> words;
    for (std::size_t s = 0; s < per_clip; ++s) {
      ranges.push_back({static_cast<std::uint32_t>(2 * s), static_cast<std::uint32_t>(2 * s + 3)});
      for (std::size_t k = 0; k < w; ++k) {
        std::uint32_t v = static_cast<std::uint32_t>(rng());
        if (k + 1 == w) v &= last_mask;
        words.push_back(v);
      }
    }
    (void)db.add_clip({"clip" + std::to_string(c) + ".bvh", 30.0, static_cast<std::uint32_t>(2 * per_clip + 4)}, ranges,
                      words);
  }
  return db;
}

// The signature 0xABC then 0x123 in a 1 x 12-bit database.
MotionDatabase tiny_db() {
  MotionDatabase db(1, 12, {"all"});
  const deepsig::FrameRange ranges[2] = {{0, 1}, {2, 3}};
  const std::uint32_t words[2] = {0xABCu, 0x123u};
  (void)db.add_clip({"tiny.bvh", 30.0, 4}, ranges, words);
  return db;
}

std::string bytes_of(std::initializer_list<int> v) {
  std::string s;
  for (const int b : v) s.push_back(static_cast<char>(b));
  return s;
}

// The IndexBinaryFlat file of tiny_db(), worked out by hand from faiss/impl/index_write.cpp.
const std::string kTinyFaiss = "IBxF" + bytes_of({
                                            0x10, 0, 0, 0,              // d = 16 bits
                                            0x02, 0, 0, 0,              // code_size = 2 bytes
                                            0x02, 0, 0, 0, 0, 0, 0, 0,  // ntotal = 2
                                            0x01,                       // is_trained
                                            0x01, 0, 0, 0,              // metric_type = METRIC_L2
                                            0x04, 0, 0, 0, 0, 0, 0, 0,  // xb.size() = 4
                                            0xBC, 0x0A,                 // 0xABC, little-endian
                                            0x23, 0x01,                 // 0x123
                                        });

template <class F>
std::string format_message(F&& f) {
  try {
    f();
  } catch (const deepsig::format_error& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("wrong exception type: ") + e.what();
  }
  return "no exception";
}

fs::path tmp(const std::string& name) {
  fs::path p = fs::path(DEEPSIG_TEST_TMP_DIR) / ("faiss-" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void put_le(std::string& s, std::size_t at, std::uint64_t v, std::size_t width) {
  for (std::size_t i = 0; i < width; ++i) s[at + i] = static_cast<char>(static_cast<std::uint8_t>(v >> (8 * i)));
}

}  // namespace

TEST(Faiss, TinyFileHasTheExactBytesOfFaiss) {
  EXPECT_EQ(kTinyFaiss.size(), deepsig::kFaissBinaryFlatHeaderSize + 4);
  EXPECT_EQ(deepsig::serialize_faiss_binary_flat(tiny_db()), kTinyFaiss);
  const BinaryCodes c = deepsig::parse_faiss_binary_flat(kTinyFaiss, "tiny.index");
  EXPECT_EQ(c.code_size, 2u);
  EXPECT_EQ(c.count(), 2u);
  EXPECT_EQ(c.metric_type, 1);
  EXPECT_EQ(c.codes, (std::vector<std::uint8_t>{0xBC, 0x0A, 0x23, 0x01}));
}

TEST(Faiss, CodesAreTheLittleEndianBytesOfTheWords) {
  const MotionDatabase db = random_db(3, 13, 2, 5, 1);  // 39 bits: 5 bytes, 2 words
  const BinaryCodes c = deepsig::database_codes(db);
  ASSERT_EQ(c.code_size, 5u);
  ASSERT_EQ(c.count(), db.size());
  for (std::size_t s = 0; s < db.size(); ++s) {
    const auto w = db.signature_words(s);
    for (std::size_t bit = 0; bit < 40; ++bit) {
      const bool in_word = ((w[bit / 32] >> (bit % 32)) & 1u) != 0;
      const bool in_code = ((c.codes[s * 5 + bit / 8] >> (bit % 8)) & 1u) != 0;
      EXPECT_EQ(in_word, in_code) << "segment " << s << " bit " << bit;
    }
    EXPECT_EQ(c.codes[s * 5 + 4] & 0x80u, 0u) << "padding bit 39 must be zero";
  }
}

TEST(Faiss, RoundTripsEveryShape) {
  const std::size_t shapes[][2] = {{1, 1}, {1, 12}, {3, 13}, {5, 32}, {7, 9}, {2, 64}, {64, 64}, {64, 1}};
  std::uint32_t seed = 10;
  for (const auto& sh : shapes) {
    const MotionDatabase db = random_db(sh[0], sh[1], 3, 7, ++seed);
    const std::string file = deepsig::serialize_faiss_binary_flat(db);
    const std::size_t cs = (sh[0] * sh[1] + 7) / 8;
    EXPECT_EQ(file.size(), deepsig::kFaissBinaryFlatHeaderSize + db.size() * cs);
    const BinaryCodes c = deepsig::parse_faiss_binary_flat(file, "x.index");
    EXPECT_EQ(c, deepsig::database_codes(db));
    const MotionDatabase back = deepsig::database_with_codes(db, c, "x.index");
    EXPECT_TRUE(back == db) << sh[0] << " x " << sh[1];
    // Without --like: one synthetic clip of the same signatures.
    const MotionDatabase flat = deepsig::database_from_codes(c, sh[0], sh[1], "x.index", 120.0, "x.index");
    ASSERT_EQ(flat.size(), db.size());
    EXPECT_EQ(flat.clip_count(), 1u);
    for (std::size_t s = 0; s < db.size(); ++s) EXPECT_EQ(flat.signature_words(s), db.signature_words(s));
    EXPECT_EQ(flat.segment(4).first, 4u);
    EXPECT_EQ(flat.segment(4).last, 4u);
  }
}

TEST(Faiss, EmptyDatabaseRoundTrips) {
  const MotionDatabase db = random_db(5, 32, 0, 0, 1);
  const std::string file = deepsig::serialize_faiss_binary_flat(db);
  EXPECT_EQ(file.size(), deepsig::kFaissBinaryFlatHeaderSize);
  const BinaryCodes c = deepsig::parse_faiss_binary_flat(file);
  EXPECT_EQ(c.count(), 0u);
  EXPECT_EQ(c.code_size, 20u);
  EXPECT_TRUE(deepsig::database_with_codes(db, c, "x") == db);
  EXPECT_NE(format_message([&] { (void)deepsig::database_from_codes(c, 5, 32, "x", 120, "x"); }).find("no codes"),
            std::string::npos);
}

TEST(Faiss, SavesAtomicallyAndLoads) {
  const fs::path dir = tmp("save");
  const MotionDatabase db = random_db(5, 32, 2, 9, 4);
  deepsig::save_faiss_binary_flat(db, dir / "a.index");
  EXPECT_EQ(deepsig::read_file(dir / "a.index"), deepsig::serialize_faiss_binary_flat(db));
  EXPECT_EQ(deepsig::load_faiss_binary_flat(dir / "a.index"), deepsig::database_codes(db));
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1u) << "no temporary file is left behind";
}

TEST(Faiss, EveryTruncationIsAFormatError) {
  const std::string file = deepsig::serialize_faiss_binary_flat(random_db(3, 13, 1, 3, 2));
  for (std::size_t n = 0; n < file.size(); ++n) {
    const std::string m = format_message([&] { (void)deepsig::parse_faiss_binary_flat(file.substr(0, n), "t.index"); });
    EXPECT_EQ(m.rfind("t.index: error: at byte ", 0), 0u) << n << ": " << m;
    EXPECT_NE(m.find("truncated"), std::string::npos) << n << ": " << m;
  }
}

TEST(Faiss, HostileHeadersAreRejectedWithClearMessages) {
  auto msg = [](const std::string& bytes) {
    return format_message([&] { (void)deepsig::parse_faiss_binary_flat(bytes, "h.index"); });
  };
  std::string f = kTinyFaiss;
  f.replace(0, 4, "IBHf");
  EXPECT_EQ(msg(f), "h.index: error: at byte 0: not a FAISS IndexBinaryFlat file (its fourcc is \"IBHf\", not \"IBxF\"; "
                    "deepsig reads flat binary indexes only)");
  EXPECT_NE(msg("DSIGMTDB").find("not a FAISS IndexBinaryFlat file"), std::string::npos);
  f = kTinyFaiss;
  put_le(f, 4, 15, 4);
  EXPECT_EQ(msg(f), "h.index: error: at byte 4: dimension d is 15 bits, not 8 x code_size (2)");
  f = kTinyFaiss;
  put_le(f, 4, 0, 4);
  put_le(f, 8, 0, 4);
  EXPECT_EQ(msg(f), "h.index: error: at byte 8: code_size is 0, it must be at least 1");
  f = kTinyFaiss;
  put_le(f, 8, 0xffffffffu, 4);
  EXPECT_NE(msg(f).find("code_size is -1"), std::string::npos);
  f = kTinyFaiss;
  put_le(f, 12, ~std::uint64_t{0}, 8);
  EXPECT_EQ(msg(f), "h.index: error: at byte 12: ntotal is -1, negative");
  f = kTinyFaiss;
  f[20] = 2;
  EXPECT_EQ(msg(f), "h.index: error: at byte 20: is_trained is 2, not a bool (0 or 1)");
  f = kTinyFaiss;
  put_le(f, 25, 5, 8);
  EXPECT_EQ(msg(f), "h.index: error: at byte 25: the code vector has 5 bytes, but ntotal x code_size is 2 x 2");
  // ntotal and the vector length agree but ask for far more than the file has: no allocation.
  f = kTinyFaiss;
  put_le(f, 12, std::uint64_t{1} << 39, 8);
  put_le(f, 25, std::uint64_t{1} << 40, 8);
  EXPECT_EQ(msg(f), "h.index: error: at byte 25: truncated: the code vector says 1099511627776 bytes, only 4 remain");
  // ntotal * code_size overflows 64 bits.
  f = kTinyFaiss;
  put_le(f, 12, std::uint64_t{1} << 62, 8);
  put_le(f, 25, 0, 8);
  EXPECT_NE(msg(f).find("ntotal x code_size is 4611686018427387904 x 2"), std::string::npos);
  EXPECT_EQ(msg(kTinyFaiss + "x"), "h.index: error: at byte 37: 1 unexpected bytes after the codes");
  // metric_type is returned as is (FAISS's binary indexes always use the Hamming distance).
  f = kTinyFaiss;
  put_le(f, 21, 0, 4);
  EXPECT_EQ(deepsig::parse_faiss_binary_flat(f).metric_type, 0);
}

TEST(Faiss, ImportChecksShapesAndPadding) {
  const MotionDatabase db = tiny_db();
  BinaryCodes c = deepsig::parse_faiss_binary_flat(kTinyFaiss);
  c.codes[1] = 0x1A;  // bit 12 set: beyond the 12-bit signature
  EXPECT_EQ(format_message([&] { (void)deepsig::database_with_codes(db, c, "p.index"); }),
            "p.index: error: code 0 has bits set beyond the 12 bits of a signature (its last byte is 26)");
  EXPECT_NE(format_message([&] { (void)deepsig::database_from_codes(c, 1, 12, "p", 30, "p.index"); })
                .find("code 0 has bits set beyond"),
            std::string::npos);
  c = deepsig::parse_faiss_binary_flat(kTinyFaiss);
  c.codes.resize(2);
  EXPECT_EQ(format_message([&] { (void)deepsig::database_with_codes(db, c, "p.index"); }),
            "p.index: error: 1 codes, the database has 2 segments");
  const MotionDatabase other = random_db(5, 32, 1, 2, 3);
  EXPECT_EQ(format_message([&] { (void)deepsig::database_with_codes(other, deepsig::parse_faiss_binary_flat(kTinyFaiss), "p.index"); }),
            "p.index: error: codes of 2 bytes, the database's 160-bit signatures (5 x 32) need 20");
  EXPECT_NE(format_message([&] { (void)deepsig::database_from_codes(deepsig::parse_faiss_binary_flat(kTinyFaiss), 1, 17, "p", 30, "p.index"); })
                .find("does not fit codes of 2 bytes"),
            std::string::npos);
}

TEST(Faiss, DefaultShape) {
  EXPECT_EQ(deepsig::default_shape(2, "x"), (std::pair<std::size_t, std::size_t>{1, 16}));
  EXPECT_EQ(deepsig::default_shape(8, "x"), (std::pair<std::size_t, std::size_t>{1, 64}));
  EXPECT_EQ(deepsig::default_shape(20, "x"), (std::pair<std::size_t, std::size_t>{4, 40}));
  EXPECT_EQ(deepsig::default_shape(512, "x"), (std::pair<std::size_t, std::size_t>{64, 64}));
  EXPECT_NE(format_message([] { (void)deepsig::default_shape(513, "x"); }).find("do not fit"), std::string::npos);
}

// ---- NumPy ---------------------------------------------------------------------------------

TEST(Npy, HeaderIsExactlyWhatNumpyWrites) {
  // numpy 1.24 np.save(np.zeros((2, 2), np.uint8)): 118 header bytes, data at byte 128.
  const std::uint64_t shape2[2] = {2, 2};
  std::string expected = std::string("\x93NUMPY\x01\x00\x76\x00", 10);
  expected += "{'descr': '|u1', 'fortran_order': False, 'shape': (2, 2), }";
  expected.append(58, ' ');
  expected += '\n';
  EXPECT_EQ(deepsig::npy_header("|u1", shape2), expected);
  const std::uint64_t shape1[1] = {3};
  expected = std::string("\x93NUMPY\x01\x00\x76\x00", 10);
  expected += "{'descr': '<i8', 'fortran_order': False, 'shape': (3,), }";
  expected.append(60, ' ');
  expected += '\n';
  EXPECT_EQ(deepsig::npy_header("<i8", shape1), expected);
}

TEST(Npy, HeadersAreAlignedTo64Bytes) {
  for (std::uint64_t rows = 0; rows < 2000000000000ull; rows = rows * 10 + 7) {
    for (std::uint64_t cols = 1; cols < 600; cols += 37) {
      const std::uint64_t shape[2] = {rows, cols};
      const std::string h = deepsig::npy_header("|u1", shape);
      EXPECT_EQ(h.size() % 64, 0u) << rows << " x " << cols;
      EXPECT_EQ(h.back(), '\n');
      EXPECT_EQ(static_cast<std::size_t>(static_cast<unsigned char>(h[8]) | (static_cast<unsigned char>(h[9]) << 8)),
                h.size() - 10);
    }
  }
}

TEST(Npy, RoundTrips) {
  const std::vector<std::uint8_t> bytes = {1, 2, 3, 4, 5, 6};
  const deepsig::NpyArray a = deepsig::parse_npy(deepsig::serialize_npy_u8(bytes, 3, 2), "a.npy");
  EXPECT_EQ(a.descr, "|u1");
  EXPECT_EQ(a.shape, (std::vector<std::uint64_t>{3, 2}));
  EXPECT_EQ(deepsig::npy_codes(a, "a.npy").codes, bytes);
  const std::vector<std::int64_t> ids = {0, -1, 1ll << 40, 5};
  const deepsig::NpyArray b = deepsig::parse_npy(deepsig::serialize_npy_i64(ids), "b.npy");
  EXPECT_EQ(b.descr, "<i8");
  EXPECT_EQ(b.shape, (std::vector<std::uint64_t>{4}));
  EXPECT_EQ(deepsig::npy_i64(b, "b.npy"), ids);
  EXPECT_EQ(deepsig::npy_i64(deepsig::parse_npy(deepsig::serialize_npy_i64({}), "c.npy"), "c.npy").size(), 0u);
  EXPECT_THROW((void)deepsig::serialize_npy_u8(bytes, 4, 2), deepsig::shape_error);
}

TEST(Npy, AcceptsWhatOtherWritersWrite) {
  // Keys in another order, double quotes, no trailing comma, version 2.0 (u32 header length).
  std::string dict = "{\"shape\": (2,3), \"fortran_order\": False, \"descr\": \"|u1\"}\n";
  std::string f = std::string("\x93NUMPY\x02\x00", 8);
  f += static_cast<char>(dict.size());
  f.append(3, '\0');
  f += dict + "abcdef";
  const deepsig::NpyArray a = deepsig::parse_npy(f, "v2.npy");
  EXPECT_EQ(a.shape, (std::vector<std::uint64_t>{2, 3}));
  EXPECT_EQ(a.data, "abcdef");
}

TEST(Npy, HostileFilesAreFormatErrors) {
  auto msg = [](const std::string& bytes) { return format_message([&] { (void)deepsig::parse_npy(bytes, "h.npy"); }); };
  const std::string good = deepsig::serialize_npy_u8(std::vector<std::uint8_t>{1, 2, 3, 4}, 2, 2);
  for (std::size_t n = 0; n < good.size(); ++n) {
    const std::string m = msg(good.substr(0, n));
    EXPECT_EQ(m.rfind("h.npy: error: at byte ", 0), 0u) << n << ": " << m;
  }
  EXPECT_EQ(msg("PK\x03\x04zipfile"), "h.npy: error: at byte 0: not a NumPy .npy file (it does not start with \"\\x93NUMPY\")");
  std::string f = good;
  f[6] = 4;
  EXPECT_EQ(msg(f), "h.npy: error: at byte 6: npy format version 4.0 (deepsig reads 1.0, 2.0 and 3.0)");
  f = good;
  f.replace(f.find("False"), 5, "True ");
  EXPECT_NE(msg(f).find("fortran_order True is not supported"), std::string::npos);
  f = good;
  f.replace(f.find("|u1"), 3, "<f4");
  EXPECT_EQ(msg(f), "h.npy: error: at byte 10: npy dtype '<f4' is not supported (deepsig reads '|u1' and '<i8')");
  f = good;
  f.replace(f.find("(2, 2)"), 6, "(2, x)");
  EXPECT_NE(msg(f).find("npy header: expected a non-negative integer for 'shape'"), std::string::npos);
  f = good;
  f.replace(f.find("(2, 2)"), 6, "(2, 3)");
  EXPECT_EQ(msg(f), "h.npy: error: at byte 128: the data has 4 bytes, shape (2, 3) of '|u1' needs 6");
  // A shape whose element count overflows 64 bits.
  EXPECT_NE(msg(deepsig::npy_header("|u1", std::vector<std::uint64_t>{1ull << 40, 1ull << 40}) + "ab")
                .find("needs more than 2^64"),
            std::string::npos);
  EXPECT_EQ(msg(good + "x"), "h.npy: error: at byte 128: the data has 5 bytes, shape (2, 2) of '|u1' needs 4");
  f = good;
  f.replace(f.find("'shape'"), 7, "'shapo'");
  EXPECT_NE(msg(f).find("unexpected or repeated key 'shapo'"), std::string::npos);
  f = good;
  f[8] = static_cast<char>(0xff);  // header length beyond the file
  EXPECT_NE(msg(f).find("truncated: header needs"), std::string::npos);
  // A 2-D '<i8' is not codes, a '|u1' is not ids.
  const deepsig::NpyArray ids = deepsig::parse_npy(deepsig::serialize_npy_i64(std::vector<std::int64_t>{1}), "i.npy");
  EXPECT_EQ(format_message([&] { (void)deepsig::npy_codes(ids, "i.npy"); }),
            "i.npy: error: codes must be a 2-D '|u1' array, this is '<i8' of shape (1,)");
  EXPECT_NE(format_message([&] { (void)deepsig::npy_i64(deepsig::parse_npy(good, "g.npy"), "g.npy"); }).find("ids must be"),
            std::string::npos);
}

TEST(Npy, ExportWritesBothFilesAndReadsThemBack) {
  const fs::path dir = tmp("npy");
  const MotionDatabase db = random_db(7, 9, 3, 5, 8);  // 63 bits: 8 bytes
  deepsig::save_npy_export(db, dir / "sig");
  const auto paths = deepsig::npy_export_paths(dir / "sig");
  EXPECT_EQ(paths.codes, dir / "sig.codes.npy");
  EXPECT_EQ(paths.ids, dir / "sig.ids.npy");
  const deepsig::NpyArray codes = deepsig::parse_npy(deepsig::read_file(paths.codes), "c");
  EXPECT_EQ(codes.shape, (std::vector<std::uint64_t>{15, 8}));
  const deepsig::NpyArray ids = deepsig::parse_npy(deepsig::read_file(paths.ids), "i");
  EXPECT_EQ(ids.shape, (std::vector<std::uint64_t>{15}));
  EXPECT_EQ(deepsig::npy_i64(ids, "i")[14], 14);
  const BinaryCodes back = deepsig::load_npy_export(dir / "sig");
  EXPECT_EQ(back, deepsig::database_codes(db));
  EXPECT_TRUE(deepsig::database_with_codes(db, back, "c") == db);

  // Rows in another order with their ids: put back in segment order.
  const BinaryCodes c = deepsig::database_codes(db);
  std::vector<std::uint8_t> rev(c.codes.size());
  std::vector<std::int64_t> rid;
  for (std::size_t r = 0; r < c.count(); ++r) {
    const std::size_t s = c.count() - 1 - r;
    std::copy_n(c.codes.begin() + static_cast<std::ptrdiff_t>(s * 8), 8, rev.begin() + static_cast<std::ptrdiff_t>(r * 8));
    rid.push_back(static_cast<std::int64_t>(s));
  }
  deepsig::write_file_atomic(paths.codes, deepsig::serialize_npy_u8(rev, c.count(), 8));
  deepsig::write_file_atomic(paths.ids, deepsig::serialize_npy_i64(rid));
  EXPECT_EQ(deepsig::load_npy_export(dir / "sig"), c);
  rid[3] = rid[4];
  deepsig::write_file_atomic(paths.ids, deepsig::serialize_npy_i64(rid));
  EXPECT_NE(format_message([&] { (void)deepsig::load_npy_export(dir / "sig"); }).find("id 10 at row 4 is repeated"),
            std::string::npos);
  rid.pop_back();
  deepsig::write_file_atomic(paths.ids, deepsig::serialize_npy_i64(rid));
  EXPECT_NE(format_message([&] { (void)deepsig::load_npy_export(dir / "sig"); }).find("14 ids for the 15 codes"),
            std::string::npos);
}

namespace {

// A Python 3 with numpy: `python3` on the PATH, else the system one (a pyenv python3 may lack
// numpy while Debian's python3-numpy is installed for /usr/bin/python3). Empty if none.
std::string python_with_numpy() {
  for (const char* py : {"python3", "/usr/bin/python3"}) {
    const std::string cmd = std::string(py) + " -c \"import numpy\" >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return py;
  }
  return {};
}

}  // namespace

TEST(Npy, NumpyLoadsTheExportWithTheRightShapesDtypesAndBytes) {
  const std::string py = python_with_numpy();
  if (py.empty()) GTEST_SKIP() << "python3 with numpy not found (apt-get install python3-numpy); not checked";
  const fs::path dir = tmp("numpy");
  const MotionDatabase db = random_db(5, 32, 2, 6, 9);
  deepsig::save_npy_export(db, dir / "x");
  const BinaryCodes c = deepsig::database_codes(db);
  {
    std::ofstream raw(dir / "codes.raw", std::ios::binary);
    raw.write(reinterpret_cast<const char*>(c.codes.data()), static_cast<std::streamsize>(c.codes.size()));
  }
  {
    std::ofstream script(dir / "check.py");
    script << "import sys, numpy as np\n"
              "d = sys.argv[1]\n"
              "c = np.load(d + '/x.codes.npy')\n"
              "i = np.load(d + '/x.ids.npy')\n"
              "assert c.dtype == np.uint8 and c.shape == (12, 20), (c.dtype, c.shape)\n"
              "assert i.dtype == np.int64 and i.shape == (12,), (i.dtype, i.shape)\n"
              "assert (i == np.arange(12)).all(), i\n"
              "assert c.tobytes() == open(d + '/codes.raw', 'rb').read()\n"
              "assert c.flags['C_CONTIGUOUS']\n"
              "np.save(d + '/np.codes.npy', c)\n"
              "print('ok')\n";
  }
  const std::string cmd = py + " \"" + (dir / "check.py").string() + "\" \"" + dir.string() + "\" > \"" +
                          (dir / "out.txt").string() + "\" 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream out(dir / "out.txt");
  const std::string text((std::istreambuf_iterator<char>(out)), std::istreambuf_iterator<char>());
  EXPECT_EQ(rc, 0) << text;
  EXPECT_EQ(text, "ok\n");
  // What numpy writes for the same array is what deepsig writes, and deepsig reads it.
  EXPECT_EQ(deepsig::read_file(dir / "np.codes.npy"), deepsig::read_file(dir / "x.codes.npy"));
  EXPECT_EQ(deepsig::npy_codes(deepsig::parse_npy(deepsig::read_file(dir / "np.codes.npy"), "np"), "np"), c);
}
