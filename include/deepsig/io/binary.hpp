// deepsig: little-endian binary writing and bounds-checked reading, plus CRC-32.
//
// Model and index files are built in memory with `BinaryWriter` and parsed from a
// `std::string_view` with `BinaryReader`. Every field has a fixed width and is stored
// little-endian whatever the host: integers as uint8/16/32/64, floating point as the IEEE-754
// bit pattern of float/double. `size_t`, `int` and `bool` are never written raw, so a file
// written on one platform reads identically on every other.
//
// The reader never reads past the end of its view. Every failed read (truncation, a count that
// asks for more bytes than remain, a string longer than its stated maximum) throws
// `deepsig::format_error` naming the file, the byte offset and what was being read. In
// particular `count()` checks `n * element_size` against the remaining bytes *before* the
// caller allocates anything, the defence against the crash in hnswlib issue #677.
//
// CRC-32 is the common reflected polynomial 0xEDB88320 (zlib, PNG, gzip), so a file's checksum
// can be verified with standard tools: crc32("123456789") == 0xCBF43926.
#pragma once

#include <array>
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"

static_assert(std::numeric_limits<float>::is_iec559 && sizeof(float) == 4,
              "deepsig binary files store IEEE-754 binary32 floats");
static_assert(std::numeric_limits<double>::is_iec559 && sizeof(double) == 8,
              "deepsig binary files store IEEE-754 binary64 doubles");

DEEPSIG_BEGIN_NAMESPACE

namespace detail {
consteval std::array<std::uint32_t, 256> make_crc32_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}
inline constexpr std::array<std::uint32_t, 256> kCrc32Table = make_crc32_table();
}  // namespace detail

/// Continues a CRC-32 over `bytes`. Start with `crc = 0`; feeding a buffer in pieces gives the
/// same result as feeding it at once. O(n), no allocation, constexpr.
constexpr std::uint32_t crc32_update(std::uint32_t crc, std::string_view bytes) noexcept {
  crc = ~crc;
  for (const char ch : bytes) {
    crc = detail::kCrc32Table[(crc ^ static_cast<std::uint8_t>(ch)) & 0xffu] ^ (crc >> 8);
  }
  return ~crc;
}

/// CRC-32 (zlib/PNG polynomial) of `bytes`.
constexpr std::uint32_t crc32(std::string_view bytes) noexcept { return crc32_update(0, bytes); }

static_assert(crc32("123456789") == 0xCBF43926u, "CRC-32 check value");

/// Appends fixed-width little-endian fields to an in-memory byte string.
/// Every put_* appends exactly the field's width; the writer never fails except on allocation.
class BinaryWriter {
 public:
  BinaryWriter() = default;

  void put_u8(std::uint8_t v) { bytes_.push_back(static_cast<char>(v)); }
  void put_u16(std::uint16_t v) { put_le(v); }
  void put_u32(std::uint32_t v) { put_le(v); }
  void put_u64(std::uint64_t v) { put_le(v); }
  void put_i32(std::int32_t v) { put_le(static_cast<std::uint32_t>(v)); }
  void put_i64(std::int64_t v) { put_le(static_cast<std::uint64_t>(v)); }
  void put_f32(float v) { put_le(std::bit_cast<std::uint32_t>(v)); }
  void put_f64(double v) { put_le(std::bit_cast<std::uint64_t>(v)); }

  /// Raw bytes, no length prefix (for magic tags).
  void put_bytes(std::string_view bytes) { bytes_.append(bytes); }

  /// A string as uint32 length + bytes.
  void put_string(std::string_view s) {
    DEEPSIG_ASSERT(s.size() <= std::numeric_limits<std::uint32_t>::max());
    put_u32(static_cast<std::uint32_t>(s.size()));
    bytes_.append(s);
  }

  /// An array of floats without a length prefix (the caller writes the count it checks).
  /// One memcpy on little-endian hosts, element by element otherwise.
  void put_f32_array(std::span<const float> values) {
    if constexpr (std::endian::native == std::endian::little) {
      const std::size_t old = bytes_.size();
      bytes_.resize(old + values.size() * 4);
      if (!values.empty()) std::memcpy(bytes_.data() + old, values.data(), values.size() * 4);
    } else {
      for (const float v : values) put_f32(v);
    }
  }

  /// Appends the CRC-32 of everything written so far (as uint32).
  void put_crc32() { put_u32(crc32(bytes_)); }

  [[nodiscard]] std::size_t size() const noexcept { return bytes_.size(); }
  [[nodiscard]] const std::string& bytes() const& noexcept { return bytes_; }
  /// Moves the bytes out; the writer is empty afterwards.
  [[nodiscard]] std::string take() noexcept { return std::exchange(bytes_, std::string{}); }

 private:
  template <class U>
  void put_le(U v) {
    char buf[sizeof(U)];
    for (std::size_t i = 0; i < sizeof(U); ++i) {
      buf[i] = static_cast<char>(static_cast<std::uint8_t>(v >> (8 * i)));
    }
    bytes_.append(buf, sizeof(U));
  }

  std::string bytes_;
};

/// Reads fixed-width little-endian fields from a byte view, checking every read against the
/// end. `file` names the source in error messages; `what` arguments say which field was being
/// read ("layer count", "channel 2 mean"). The view must outlive the reader.
class BinaryReader {
 public:
  BinaryReader(std::string_view bytes, std::string file) : bytes_(bytes), file_(std::move(file)) {}

  [[nodiscard]] std::uint8_t u8(std::string_view what) { return get_le<std::uint8_t>(what); }
  [[nodiscard]] std::uint16_t u16(std::string_view what) { return get_le<std::uint16_t>(what); }
  [[nodiscard]] std::uint32_t u32(std::string_view what) { return get_le<std::uint32_t>(what); }
  [[nodiscard]] std::uint64_t u64(std::string_view what) { return get_le<std::uint64_t>(what); }
  [[nodiscard]] std::int32_t i32(std::string_view what) {
    return static_cast<std::int32_t>(get_le<std::uint32_t>(what));
  }
  [[nodiscard]] std::int64_t i64(std::string_view what) {
    return static_cast<std::int64_t>(get_le<std::uint64_t>(what));
  }
  [[nodiscard]] float f32(std::string_view what) {
    return std::bit_cast<float>(get_le<std::uint32_t>(what));
  }
  [[nodiscard]] double f64(std::string_view what) {
    return std::bit_cast<double>(get_le<std::uint64_t>(what));
  }

  /// The next `n` raw bytes as a view into the source.
  [[nodiscard]] std::string_view bytes(std::size_t n, std::string_view what) {
    need(n, what);
    const std::string_view out = bytes_.substr(pos_, n);
    pos_ += n;
    return out;
  }

  /// A uint32-length-prefixed string of at most `max_size` bytes (checked before reading).
  [[nodiscard]] std::string_view string(std::size_t max_size, std::string_view what) {
    const std::size_t at = pos_;
    const std::uint32_t n = u32(what);
    if (n > max_size) {
      fail(at, std::string(what) + " has length " + std::to_string(n) + ", more than the maximum " +
                   std::to_string(max_size));
    }
    return bytes(n, what);
  }

  /// Reads a uint32 element count and checks that `count * element_size` bytes remain and that
  /// count <= max_count, before the caller allocates. Returns the count.
  [[nodiscard]] std::size_t count(std::size_t element_size, std::size_t max_count,
                                  std::string_view what) {
    const std::size_t at = pos_;
    const std::size_t n = u32(what);
    check_count(at, n, element_size, max_count, what);
    return n;
  }

  /// Checks that `n` elements of `element_size` bytes can still be read (for counts derived
  /// from other fields, such as rows * cols). Throws format_error otherwise.
  void require(std::size_t n, std::size_t element_size, std::string_view what) const {
    check_count(pos_, n, element_size, std::numeric_limits<std::size_t>::max(), what);
  }

  /// Reads `out.size()` floats (no prefix). Checks the size first.
  void f32_array(std::span<float> out, std::string_view what) {
    require(out.size(), 4, what);
    if constexpr (std::endian::native == std::endian::little) {
      if (!out.empty()) std::memcpy(out.data(), bytes_.data() + pos_, out.size() * 4);
      pos_ += out.size() * 4;
    } else {
      for (float& v : out) v = f32(what);
    }
  }

  [[nodiscard]] std::size_t position() const noexcept { return pos_; }
  [[nodiscard]] std::size_t remaining() const noexcept { return bytes_.size() - pos_; }
  [[nodiscard]] bool at_end() const noexcept { return pos_ == bytes_.size(); }
  [[nodiscard]] const std::string& file() const noexcept { return file_; }

  /// Throws format_error if bytes remain (a file longer than its content says).
  void expect_end(std::string_view what) const {
    if (!at_end()) {
      fail(pos_, std::to_string(remaining()) + " unexpected bytes after " + std::string(what));
    }
  }

  /// Throws format_error("file: error: at byte N: message").
  [[noreturn]] void fail(std::size_t at, const std::string& message) const {
    throw format_error(file_, "at byte " + std::to_string(at) + ": " + message);
  }

 private:
  void need(std::size_t n, std::string_view what) const {
    if (n > remaining()) {
      fail(pos_, "truncated: " + std::string(what) + " needs " + std::to_string(n) +
                     " bytes, only " + std::to_string(remaining()) + " remain");
    }
  }

  void check_count(std::size_t at, std::size_t n, std::size_t element_size, std::size_t max_count,
                   std::string_view what) const {
    if (n > max_count) {
      fail(at, std::string(what) + " is " + std::to_string(n) + ", more than the maximum " +
                   std::to_string(max_count));
    }
    // Division instead of multiplication: n * element_size may overflow.
    if (element_size != 0 && n > remaining() / element_size) {
      fail(at, "truncated: " + std::string(what) + " says " + std::to_string(n) +
                   " elements of " + std::to_string(element_size) + " bytes, only " +
                   std::to_string(remaining()) + " bytes remain");
    }
  }

  template <class U>
  U get_le(std::string_view what) {
    need(sizeof(U), what);
    U v = 0;
    for (std::size_t i = 0; i < sizeof(U); ++i) {
      v = static_cast<U>(v | static_cast<U>(static_cast<U>(static_cast<std::uint8_t>(bytes_[pos_ + i]))
                                            << (8 * i)));
    }
    pos_ += sizeof(U);
    return v;
  }

  std::string_view bytes_;
  std::string file_;
  std::size_t pos_ = 0;
};

// ---- the header every file deepsig writes starts with ------------------------------------

/// Files deepsig writes (models, databases) start with a 24-byte header: an 8-byte magic tag,
/// a u32 format version, the u64 size of the whole file and the u32 CRC-32 of every byte after
/// the header; then a u32 of flags (0) and the format's own fields.
inline constexpr std::size_t kFileHeaderSize = 24;

/// Writes magic, version, placeholders for size and checksum (see seal_file) and flags 0.
inline void put_file_header(BinaryWriter& w, std::string_view magic, std::uint32_t version) {
  DEEPSIG_ASSERT(magic.size() == 8);
  w.put_bytes(magic);
  w.put_u32(version);
  w.put_u64(0);
  w.put_u32(0);
  w.put_u32(0);
}

/// Fills in the size and checksum fields of a complete file written after put_file_header.
inline void seal_file(std::string& bytes) noexcept {
  DEEPSIG_ASSERT(bytes.size() >= kFileHeaderSize);
  const auto size = static_cast<std::uint64_t>(bytes.size());
  for (std::size_t i = 0; i < 8; ++i) bytes[12 + i] = static_cast<char>(static_cast<std::uint8_t>(size >> (8 * i)));
  const std::uint32_t crc = crc32(std::string_view(bytes).substr(kFileHeaderSize));
  for (std::size_t i = 0; i < 4; ++i) bytes[20 + i] = static_cast<char>(static_cast<std::uint8_t>(crc >> (8 * i)));
}

namespace detail {
inline std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", static_cast<unsigned>(v));
  return buf;
}
}  // namespace detail

/// Reads and checks the header of a file of `kind` ("model", "database") from `r`, positioned
/// at the start of `bytes`, in this order: the magic ("not a deepsig model file ...", or
/// "truncated" for a file shorter than a magic it starts like), the
/// version (passed to check_version(version), which throws through r.fail for versions it does
/// not read), the size ("truncated" / "trailing data") and the checksum ("checksum mismatch"),
/// then the flags, which must be 0. Returns the version. Throws format_error.
template <class CheckVersion>
std::uint32_t read_file_header(BinaryReader& r, std::string_view bytes, std::string_view magic, std::string_view kind,
                               CheckVersion&& check_version) {
  // A cut-off magic is a truncated file; any other mismatch a foreign one.
  if (bytes.size() < magic.size() && magic.substr(0, bytes.size()) == bytes) (void)r.bytes(magic.size(), "magic");
  if (bytes.substr(0, magic.size()) != magic) {
    r.fail(0, "not a deepsig " + std::string(kind) + " file (the first 8 bytes are not \"" + std::string(magic) + "\")");
  }
  (void)r.bytes(magic.size(), "magic");
  const std::uint32_t version = r.u32("format version");
  check_version(version);
  const std::uint64_t stated_size = r.u64("file size");
  if (stated_size != bytes.size()) {
    r.fail(12, std::string(stated_size > bytes.size() ? "truncated: " : "trailing data: ") + "the file has " +
                   std::to_string(bytes.size()) + " bytes, its header says " + std::to_string(stated_size));
  }
  const std::uint32_t stored_crc = r.u32("checksum");
  const std::uint32_t actual_crc = crc32(bytes.substr(kFileHeaderSize));
  if (stored_crc != actual_crc) {
    r.fail(20, "checksum mismatch: stored " + detail::hex32(stored_crc) + ", computed " + detail::hex32(actual_crc) +
                   " (the file is corrupted)");
  }
  const std::size_t at = r.position();
  const std::uint32_t flags = r.u32("flags");
  if (flags != 0) r.fail(at, "unknown flags " + detail::hex32(flags));
  return version;
}

DEEPSIG_END_NAMESPACE
