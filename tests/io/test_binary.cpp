// Tests for deepsig/io/binary.hpp: byte-exact little-endian encoding, bounds-checked reading,
// and CRC-32 against the standard check values.
#include <deepsig/io/binary.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace {

using deepsig::BinaryReader;
using deepsig::BinaryWriter;

TEST(Crc32, StandardCheckValues) {
  EXPECT_EQ(deepsig::crc32(""), 0u);
  EXPECT_EQ(deepsig::crc32("123456789"), 0xCBF43926u);
  EXPECT_EQ(deepsig::crc32("The quick brown fox jumps over the lazy dog"), 0x414FA339u);
}

TEST(Crc32, IncrementalEqualsWhole) {
  const std::string s = "deep signatures for motion capture";
  for (std::size_t cut = 0; cut <= s.size(); ++cut) {
    const std::uint32_t part = deepsig::crc32_update(deepsig::crc32(s.substr(0, cut)), s.substr(cut));
    EXPECT_EQ(part, deepsig::crc32(s)) << "cut at " << cut;
  }
}

TEST(BinaryWriter, LittleEndianBytes) {
  BinaryWriter w;
  w.put_u8(0xAB);
  w.put_u16(0x1234);
  w.put_u32(0x01020304u);
  w.put_u64(0x1122334455667788ull);
  w.put_f32(1.0f);  // 0x3F800000
  w.put_i32(-2);
  const std::string expected("\xAB\x34\x12\x04\x03\x02\x01\x88\x77\x66\x55\x44\x33\x22\x11"
                             "\x00\x00\x80\x3F\xFE\xFF\xFF\xFF",
                             23);
  EXPECT_EQ(w.bytes(), expected);
}

TEST(BinaryReader, RoundTripsEveryType) {
  BinaryWriter w;
  w.put_u8(7);
  w.put_u16(65535);
  w.put_u32(4000000000u);
  w.put_u64(std::numeric_limits<std::uint64_t>::max() - 5);
  w.put_i32(-123456);
  w.put_i64(-9876543210LL);
  w.put_f32(-0.0f);
  w.put_f64(3.141592653589793);
  w.put_f32(std::numeric_limits<float>::denorm_min());
  w.put_string("cmu62");
  const std::vector<float> arr{1.5f, -2.25f, 1e-30f};
  w.put_f32_array(arr);
  w.put_crc32();
  const std::string bytes = w.take();
  EXPECT_EQ(w.size(), 0u);

  BinaryReader r(bytes, "mem");
  EXPECT_EQ(r.u8("a"), 7u);
  EXPECT_EQ(r.u16("b"), 65535u);
  EXPECT_EQ(r.u32("c"), 4000000000u);
  EXPECT_EQ(r.u64("d"), std::numeric_limits<std::uint64_t>::max() - 5);
  EXPECT_EQ(r.i32("e"), -123456);
  EXPECT_EQ(r.i64("f"), -9876543210LL);
  const float nz = r.f32("g");
  EXPECT_EQ(nz, 0.0f);
  EXPECT_TRUE(std::signbit(nz));
  EXPECT_EQ(r.f64("h"), 3.141592653589793);
  EXPECT_EQ(r.f32("i"), std::numeric_limits<float>::denorm_min());
  EXPECT_EQ(r.string(16, "name"), "cmu62");
  std::vector<float> back(3);
  r.f32_array(back, "arr");
  EXPECT_EQ(back, arr);
  const std::size_t crc_at = r.position();
  EXPECT_EQ(r.u32("crc"), deepsig::crc32(std::string_view(bytes).substr(0, crc_at)));
  EXPECT_TRUE(r.at_end());
  EXPECT_NO_THROW(r.expect_end("crc"));
}

TEST(BinaryReader, TruncationIsFormatErrorWithPosition) {
  const std::string bytes("\x01\x02\x03", 3);
  BinaryReader r(bytes, "model.dsm");
  EXPECT_EQ(r.u16("first"), 0x0201u);
  try {
    (void)r.u32("layer count");
    ADD_FAILURE() << "no throw";
  } catch (const deepsig::format_error& e) {
    EXPECT_STREQ(e.what(),
                 "model.dsm: error: at byte 2: truncated: layer count needs 4 bytes, only 1 remain");
  }
  // A failed read consumes nothing.
  EXPECT_EQ(r.position(), 2u);
  EXPECT_EQ(r.u8("last"), 3u);
}

TEST(BinaryReader, CountIsCheckedBeforeAllocation) {
  BinaryWriter w;
  w.put_u32(0xFFFFFFFFu);  // a count that would allocate 16 GiB of floats
  w.put_f32(1.0f);
  BinaryReader r(w.bytes(), "f");
  try {
    (void)r.count(4, std::numeric_limits<std::size_t>::max(), "weights");
    ADD_FAILURE() << "no throw";
  } catch (const deepsig::format_error& e) {
    EXPECT_EQ(e.message(),
              "at byte 0: truncated: weights says 4294967295 elements of 4 bytes, only 4 bytes remain");
  }
  BinaryReader r2(w.bytes(), "f");
  EXPECT_THROW((void)r2.count(4, 100, "weights"), deepsig::format_error);
  // Exactly enough bytes is fine.
  BinaryWriter ok;
  ok.put_u32(2);
  ok.put_f32(1.0f);
  ok.put_f32(2.0f);
  BinaryReader r3(ok.bytes(), "f");
  EXPECT_EQ(r3.count(4, 10, "n"), 2u);
  EXPECT_THROW(r3.require(3, 4, "x"), deepsig::format_error);
  EXPECT_NO_THROW(r3.require(2, 4, "x"));
}

TEST(BinaryReader, StringLengthIsBounded) {
  BinaryWriter w;
  w.put_string("a-very-long-layout-name");
  BinaryReader r(w.bytes(), "f");
  EXPECT_THROW((void)r.string(8, "layout name"), deepsig::format_error);
  BinaryWriter w2;
  w2.put_u32(100);  // says 100 bytes, has 2
  w2.put_bytes("ab");
  BinaryReader r2(w2.bytes(), "f");
  EXPECT_THROW((void)r2.string(1000, "layout name"), deepsig::format_error);
}

TEST(BinaryReader, ExpectEndReportsTrailingBytes) {
  const std::string bytes("\x01\x02", 2);
  BinaryReader r(bytes, "f");
  (void)r.u8("x");
  EXPECT_THROW(r.expect_end("checksum"), deepsig::format_error);
}

}  // namespace
