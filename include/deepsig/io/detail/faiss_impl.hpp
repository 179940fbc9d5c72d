// deepsig: implementation of io/faiss.hpp (FAISS IndexBinaryFlat and NumPy .npy files).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

/// The npy magic: 0x93 then "NUMPY".
inline constexpr std::string_view kNpyMagic = "\x93NUMPY";

/// A four-character code as printable text for messages ("IBxF", or hex bytes).
inline std::string printable_fourcc(std::string_view four) {
  bool printable = true;
  for (const char ch : four) printable = printable && ch >= 0x20 && ch < 0x7f;
  if (printable) return "\"" + std::string(four) + "\"";
  std::string s;
  for (const char ch : four) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "%02x", static_cast<unsigned>(static_cast<unsigned char>(ch)));
    if (!s.empty()) s += ' ';
    s += buf;
  }
  return s;
}

/// A tiny reader of the Python literal that is an npy header: a dict of string keys whose
/// values are strings, True/False or tuples of non-negative integers.
class NpyDictReader {
 public:
  NpyDictReader(std::string_view text, std::size_t base, const BinaryReader& r) : s_(text), base_(base), r_(r) {}

  void skip_space() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r')) ++pos_;
  }
  [[nodiscard]] bool peek(char c) {
    skip_space();
    return pos_ < s_.size() && s_[pos_] == c;
  }
  void expect(char c, std::string_view what) {
    if (!peek(c)) fail(std::string("expected '") + c + "' " + std::string(what));
    ++pos_;
  }
  [[nodiscard]] std::string string_literal(std::string_view what) {
    skip_space();
    if (pos_ >= s_.size() || (s_[pos_] != '\'' && s_[pos_] != '"')) fail("expected a string " + std::string(what));
    const char quote = s_[pos_++];
    const std::size_t start = pos_;
    while (pos_ < s_.size() && s_[pos_] != quote) {
      if (s_[pos_] == '\\') fail("escapes in strings are not supported " + std::string(what));
      ++pos_;
    }
    if (pos_ >= s_.size()) fail("unterminated string " + std::string(what));
    return std::string(s_.substr(start, pos_++ - start));
  }
  [[nodiscard]] bool boolean(std::string_view what) {
    skip_space();
    if (s_.substr(pos_, 4) == "True") {
      pos_ += 4;
      return true;
    }
    if (s_.substr(pos_, 5) == "False") {
      pos_ += 5;
      return false;
    }
    fail("expected True or False " + std::string(what));
  }
  [[nodiscard]] std::vector<std::uint64_t> tuple(std::string_view what) {
    expect('(', what);
    std::vector<std::uint64_t> out;
    while (!peek(')')) {
      if (out.size() >= 32) fail("more than 32 dimensions " + std::string(what));  // numpy's limit
      skip_space();
      const std::size_t start = pos_;
      std::uint64_t v = 0;
      while (pos_ < s_.size() && s_[pos_] >= '0' && s_[pos_] <= '9') {
        const auto digit = static_cast<std::uint64_t>(s_[pos_] - '0');
        if (v > ((std::numeric_limits<std::uint64_t>::max)() - digit) / 10) fail("dimension too large " + std::string(what));
        v = v * 10 + digit;
        ++pos_;
      }
      if (pos_ == start) fail("expected a non-negative integer " + std::string(what));
      out.push_back(v);
      if (peek(',')) {
        ++pos_;
      } else if (!peek(')')) {
        fail("expected ',' or ')' " + std::string(what));
      }
    }
    ++pos_;
    return out;
  }
  [[nodiscard]] bool at_end() {
    skip_space();
    return pos_ == s_.size();
  }
  [[noreturn]] void fail(const std::string& message) const { r_.fail(base_ + pos_, "npy header: " + message); }

 private:
  std::string_view s_;
  std::size_t base_;
  const BinaryReader& r_;
  std::size_t pos_ = 0;
};

inline std::string shape_text(const std::vector<std::uint64_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

}  // namespace detail

inline BinaryCodes database_codes(const MotionDatabase& db) {
  BinaryCodes out;
  out.code_size = code_size_of(db);
  out.codes.resize(db.size() * out.code_size);
  std::vector<std::uint32_t> words(db.words_per_signature());
  for (std::size_t s = 0; s < db.size(); ++s) {
    db.signature_words(s, words);
    std::uint8_t* code = out.codes.data() + s * out.code_size;
    for (std::size_t b = 0; b < out.code_size; ++b) {
      code[b] = static_cast<std::uint8_t>(words[b / 4] >> (8 * (b % 4)));
    }
  }
  return out;
}

inline void code_to_words(std::span<const std::uint8_t> code, std::size_t signature_bits, std::span<std::uint32_t> words,
                          const std::string& file, std::size_t row) {
  const std::size_t code_size = (signature_bits + 7) / 8;
  if (code.size() != code_size) {
    throw format_error(file, "code " + std::to_string(row) + " has " + std::to_string(code.size()) +
                                 " bytes, a signature of " + std::to_string(signature_bits) + " bits needs " +
                                 std::to_string(code_size));
  }
  DEEPSIG_ASSERT(words.size() == (signature_bits + 31) / 32);
  std::fill(words.begin(), words.end(), 0u);
  for (std::size_t b = 0; b < code_size; ++b) words[b / 4] |= static_cast<std::uint32_t>(code[b]) << (8 * (b % 4));
  if (signature_bits % 8 != 0) {
    const auto pad = static_cast<std::uint8_t>(0xffu << (signature_bits % 8));
    if ((code[code_size - 1] & pad) != 0) {
      throw format_error(file, "code " + std::to_string(row) + " has bits set beyond the " +
                                   std::to_string(signature_bits) + " bits of a signature (its last byte is " +
                                   std::to_string(code[code_size - 1]) + ")");
    }
  }
}

// ---- FAISS --------------------------------------------------------------------------------

inline std::string serialize_faiss_binary_flat(const BinaryCodes& codes) {
  if (codes.code_size == 0 || codes.code_size > static_cast<std::size_t>((std::numeric_limits<std::int32_t>::max)() / 8)) {
    throw format_error("<faiss>", "code size " + std::to_string(codes.code_size) + " is not 1.." +
                                      std::to_string((std::numeric_limits<std::int32_t>::max)() / 8) + " bytes");
  }
  if (codes.codes.size() % codes.code_size != 0 || codes.codes.size() >= kFaissMaxVectorBytes) {
    throw format_error("<faiss>", "the codes are " + std::to_string(codes.codes.size()) +
                                      " bytes, not a multiple of the code size below 2^40");
  }
  BinaryWriter w;
  w.put_bytes(kFaissBinaryFlatFourcc);
  w.put_i32(static_cast<std::int32_t>(8 * codes.code_size));     // d
  w.put_i32(static_cast<std::int32_t>(codes.code_size));         // code_size
  w.put_i64(static_cast<std::int64_t>(codes.count()));           // ntotal
  w.put_u8(1);                                                   // is_trained
  w.put_i32(codes.metric_type);                                  // metric_type
  w.put_u64(static_cast<std::uint64_t>(codes.codes.size()));     // xb.size()
  std::string out = w.take();
  out.append(reinterpret_cast<const char*>(codes.codes.data()), codes.codes.size());
  return out;
}

inline std::string serialize_faiss_binary_flat(const MotionDatabase& db) {
  return serialize_faiss_binary_flat(database_codes(db));
}

inline BinaryCodes parse_faiss_binary_flat(std::string_view bytes, const std::string& file) {
  BinaryReader r(bytes, file);
  if (bytes.size() < 4 && kFaissBinaryFlatFourcc.substr(0, bytes.size()) == bytes) (void)r.bytes(4, "fourcc");
  const std::string_view four = r.bytes(4, "fourcc");
  if (four != kFaissBinaryFlatFourcc) {
    r.fail(0, "not a FAISS IndexBinaryFlat file (its fourcc is " + detail::printable_fourcc(four) +
                  ", not \"IBxF\"; deepsig reads flat binary indexes only)");
  }
  std::size_t at = r.position();
  const std::int32_t d = r.i32("dimension d");
  const std::size_t at_cs = r.position();
  const std::int32_t code_size = r.i32("code_size");
  if (code_size < 1) r.fail(at_cs, "code_size is " + std::to_string(code_size) + ", it must be at least 1");
  if (static_cast<std::int64_t>(d) != 8 * static_cast<std::int64_t>(code_size)) {
    r.fail(at, "dimension d is " + std::to_string(d) + " bits, not 8 x code_size (" + std::to_string(code_size) + ")");
  }
  at = r.position();
  const std::int64_t ntotal = r.i64("ntotal");
  if (ntotal < 0) r.fail(at, "ntotal is " + std::to_string(ntotal) + ", negative");
  at = r.position();
  const std::uint8_t trained = r.u8("is_trained");
  if (trained > 1) r.fail(at, "is_trained is " + std::to_string(trained) + ", not a bool (0 or 1)");
  BinaryCodes out;
  out.metric_type = r.i32("metric_type");
  at = r.position();
  const std::uint64_t size = r.u64("code vector length");
  const auto cs = static_cast<std::uint64_t>(code_size);
  const auto n = static_cast<std::uint64_t>(ntotal);
  // n * cs may overflow: compare by division first.
  if (n > (std::numeric_limits<std::uint64_t>::max)() / cs || size != n * cs) {
    r.fail(at, "the code vector has " + std::to_string(size) + " bytes, but ntotal x code_size is " +
                   std::to_string(ntotal) + " x " + std::to_string(code_size));
  }
  if (size > r.remaining()) {
    r.fail(at, "truncated: the code vector says " + std::to_string(size) + " bytes, only " +
                   std::to_string(r.remaining()) + " remain");
  }
  const std::string_view data = r.bytes(static_cast<std::size_t>(size), "codes");
  r.expect_end("the codes");
  out.code_size = static_cast<std::size_t>(code_size);
  out.codes.assign(reinterpret_cast<const std::uint8_t*>(data.data()),
                   reinterpret_cast<const std::uint8_t*>(data.data()) + data.size());
  return out;
}

inline void save_faiss_binary_flat(const MotionDatabase& db, const std::filesystem::path& path) {
  write_file_atomic(path, serialize_faiss_binary_flat(db));
}

inline BinaryCodes load_faiss_binary_flat(const std::filesystem::path& path) {
  const std::string bytes = read_file(path);
  return parse_faiss_binary_flat(bytes, path.string());
}

// ---- NumPy --------------------------------------------------------------------------------

inline std::uint64_t NpyArray::elements() const noexcept {
  std::uint64_t n = 1;
  for (const std::uint64_t s : shape) n *= s;
  return n;
}

inline std::string npy_header(std::string_view descr, std::span<const std::uint64_t> shape) {
  std::string dict = "{'descr': '";
  dict.append(descr).append("', 'fortran_order': False, 'shape': ");
  dict += detail::shape_text(std::vector<std::uint64_t>(shape.begin(), shape.end()));
  dict += ", }";
  // numpy's _wrap_header: magic (6) + version (2) + length (2) + dict + padding + '\n' is a
  // multiple of 64 (numpy adds a full 64 spaces when the rest is already aligned; we do not
  // need to, both are valid).
  const std::size_t unpadded = detail::kNpyMagic.size() + 2 + 2 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  if (dict.size() > 65535) throw format_error("<npy>", "the header would exceed 65535 bytes");
  std::string out(detail::kNpyMagic);
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(dict.size() & 0xffu);
  out += static_cast<char>(dict.size() >> 8);
  out += dict;
  return out;
}

inline std::string serialize_npy_u8(std::span<const std::uint8_t> bytes, std::uint64_t rows, std::uint64_t cols) {
  if (cols != 0 && rows > bytes.size() / cols) throw shape_error("serialize_npy_u8: shape larger than the data");
  if (rows * cols != bytes.size()) {
    throw shape_error("serialize_npy_u8: " + std::to_string(bytes.size()) + " bytes for shape (" +
                      std::to_string(rows) + ", " + std::to_string(cols) + ")");
  }
  const std::uint64_t shape[2] = {rows, cols};
  std::string out = npy_header("|u1", shape);
  out.append(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  return out;
}

inline std::string serialize_npy_i64(std::span<const std::int64_t> values) {
  const std::uint64_t shape[1] = {values.size()};
  BinaryWriter w;
  w.put_bytes(npy_header("<i8", shape));
  for (const std::int64_t v : values) w.put_i64(v);
  return w.take();
}

inline NpyArray parse_npy(std::string_view bytes, const std::string& file) {
  BinaryReader r(bytes, file);
  if (bytes.size() < 6 && detail::kNpyMagic.substr(0, bytes.size()) == bytes) (void)r.bytes(6, "magic");
  if (r.bytes((std::min)(bytes.size(), std::size_t{6}), "magic") != detail::kNpyMagic) {
    r.fail(0, "not a NumPy .npy file (it does not start with \"\\x93NUMPY\")");
  }
  const std::uint8_t major = r.u8("major version");
  const std::uint8_t minor = r.u8("minor version");
  if (major < 1 || major > 3 || minor != 0) {
    r.fail(6, "npy format version " + std::to_string(major) + "." + std::to_string(minor) +
                  " (deepsig reads 1.0, 2.0 and 3.0)");
  }
  const std::size_t header_len = major == 1 ? r.u16("header length") : r.u32("header length");
  const std::size_t base = r.position();
  const std::string_view text = r.bytes(header_len, "header");
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (static_cast<unsigned char>(text[i]) >= 0x80 || (text[i] < 0x20 && text[i] != '\n' && text[i] != '\t')) {
      r.fail(base + i, "npy header: a byte that is not printable ASCII");
    }
  }
  detail::NpyDictReader p(text, base, r);
  NpyArray out;
  bool have_descr = false, have_order = false, have_shape = false;
  p.expect('{', "at the start of the header");
  while (!p.peek('}')) {
    const std::string key = p.string_literal("as a key");
    p.expect(':', "after a key");
    if (key == "descr" && !have_descr) {
      out.descr = p.string_literal("for 'descr'");
      have_descr = true;
    } else if (key == "fortran_order" && !have_order) {
      if (p.boolean("for 'fortran_order'")) p.fail("fortran_order True is not supported (C order only)");
      have_order = true;
    } else if (key == "shape" && !have_shape) {
      out.shape = p.tuple("for 'shape'");
      have_shape = true;
    } else {
      p.fail("unexpected or repeated key '" + key + "'");
    }
    if (p.peek(',')) {
      p.expect(',', "");
    } else if (!p.peek('}')) {
      p.fail("expected ',' or '}'");
    }
  }
  p.expect('}', "at the end of the header");
  if (!p.at_end()) p.fail("text after the dict");
  if (!have_descr || !have_order || !have_shape) p.fail("the dict needs the keys 'descr', 'fortran_order' and 'shape'");
  std::size_t item = 0;
  if (out.descr == "|u1") item = 1;
  if (out.descr == "<i8") item = 8;
  if (item == 0) r.fail(base, "npy dtype '" + out.descr + "' is not supported (deepsig reads '|u1' and '<i8')");
  // The element count, checked against the remaining bytes without overflowing.
  // A zero dimension makes the array empty whatever the others are.
  std::uint64_t n = 1;
  bool fits = true;
  const bool empty = std::find(out.shape.begin(), out.shape.end(), std::uint64_t{0}) != out.shape.end();
  for (const std::uint64_t s : out.shape) {
    if (empty) break;
    if (n > (std::numeric_limits<std::uint64_t>::max)() / s) {
      fits = false;
      break;
    }
    n *= s;
  }
  if (empty) n = 0;
  if (!fits || n > r.remaining() / item || n * item != r.remaining()) {
    r.fail(r.position(), "the data has " + std::to_string(r.remaining()) + " bytes, shape " +
                             detail::shape_text(out.shape) + " of '" + out.descr + "' needs " +
                             (fits ? std::to_string(n * item) : std::string("more than 2^64")));
  }
  out.data.assign(r.bytes(static_cast<std::size_t>(n * item), "data"));
  return out;
}

inline BinaryCodes npy_codes(const NpyArray& a, const std::string& file) {
  if (a.descr != "|u1" || a.shape.size() != 2) {
    throw format_error(file, "codes must be a 2-D '|u1' array, this is '" + a.descr + "' of shape " +
                                 detail::shape_text(a.shape));
  }
  if (a.shape[1] == 0 || a.shape[1] > 512) {
    throw format_error(file, "codes of " + std::to_string(a.shape[1]) + " bytes (deepsig signatures have 1..512)");
  }
  BinaryCodes out;
  out.code_size = static_cast<std::size_t>(a.shape[1]);
  out.codes.assign(reinterpret_cast<const std::uint8_t*>(a.data.data()),
                   reinterpret_cast<const std::uint8_t*>(a.data.data()) + a.data.size());
  return out;
}

inline std::vector<std::int64_t> npy_i64(const NpyArray& a, const std::string& file) {
  if (a.descr != "<i8" || a.shape.size() != 1) {
    throw format_error(file, "ids must be a 1-D '<i8' array, this is '" + a.descr + "' of shape " +
                                 detail::shape_text(a.shape));
  }
  BinaryReader r(a.data, file);
  std::vector<std::int64_t> out(a.data.size() / 8);
  for (std::int64_t& v : out) v = r.i64("id");
  return out;
}

inline NpyExportPaths npy_export_paths(const std::filesystem::path& prefix) {
  return {std::filesystem::path(prefix.string() + ".codes.npy"), std::filesystem::path(prefix.string() + ".ids.npy")};
}

inline void save_npy_export(const MotionDatabase& db, const std::filesystem::path& prefix) {
  const BinaryCodes codes = database_codes(db);
  std::vector<std::int64_t> ids(db.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<std::int64_t>(i);
  const std::string code_bytes = serialize_npy_u8(codes.codes, codes.count(), codes.code_size);
  const std::string id_bytes = serialize_npy_i64(ids);
  const NpyExportPaths paths = npy_export_paths(prefix);
  const FileWrite files[2] = {{paths.codes, code_bytes}, {paths.ids, id_bytes}};
  write_files_atomic(files);
}

inline BinaryCodes load_npy_export(const std::filesystem::path& prefix) {
  const NpyExportPaths paths = npy_export_paths(prefix);
  const std::string cname = paths.codes.string(), iname = paths.ids.string();
  BinaryCodes rows = npy_codes(parse_npy(read_file(paths.codes), cname), cname);
  const std::vector<std::int64_t> ids = npy_i64(parse_npy(read_file(paths.ids), iname), iname);
  if (ids.size() != rows.count()) {
    throw format_error(iname, std::to_string(ids.size()) + " ids for the " + std::to_string(rows.count()) + " codes of " +
                                  cname);
  }
  BinaryCodes out;
  out.code_size = rows.code_size;
  out.codes.resize(rows.codes.size());
  std::vector<bool> seen(ids.size(), false);
  for (std::size_t r = 0; r < ids.size(); ++r) {
    const std::int64_t id = ids[r];
    if (id < 0 || static_cast<std::uint64_t>(id) >= ids.size() || seen[static_cast<std::size_t>(id)]) {
      throw format_error(iname, "id " + std::to_string(id) + " at row " + std::to_string(r) +
                                    (id >= 0 && static_cast<std::uint64_t>(id) < ids.size() ? " is repeated"
                                                                                             : " is outside 0.." +
                                                                                                   std::to_string(ids.size()) +
                                                                                                   " - 1") +
                                    " (the ids must be the segment ids 0..n-1, in any order)");
    }
    const auto s = static_cast<std::size_t>(id);
    seen[s] = true;
    std::copy_n(rows.codes.begin() + static_cast<std::ptrdiff_t>(r * rows.code_size), rows.code_size,
                out.codes.begin() + static_cast<std::ptrdiff_t>(s * rows.code_size));
  }
  return out;
}

inline MotionDatabase database_with_codes(const MotionDatabase& like, const BinaryCodes& codes, const std::string& file) {
  const std::size_t bits = like.channels() * like.bits_per_channel();
  if (codes.code_size != code_size_of(like)) {
    throw format_error(file, "codes of " + std::to_string(codes.code_size) + " bytes, the database's " +
                                 std::to_string(bits) + "-bit signatures (" + std::to_string(like.channels()) + " x " +
                                 std::to_string(like.bits_per_channel()) + ") need " +
                                 std::to_string(code_size_of(like)));
  }
  if (codes.count() != like.size()) {
    throw format_error(file, std::to_string(codes.count()) + " codes, the database has " + std::to_string(like.size()) +
                                 " segments");
  }
  MotionDatabase out(like.channels(), like.bits_per_channel(), like.channel_names());
  out.set_model_info(like.model_info());
  out.reserve(like.size(), like.clip_count());
  const std::size_t w = like.words_per_signature();
  std::vector<std::uint32_t> words;
  std::vector<FrameRange> ranges;
  for (std::size_t c = 0; c < like.clip_count(); ++c) {
    const auto [first, count] = like.clip_segments(c);
    words.assign(std::size_t{count} * w, 0u);
    ranges.clear();
    for (std::uint32_t j = 0; j < count; ++j) {
      const SegmentInfo s = like.segment(first + j);
      ranges.push_back(FrameRange{s.first, s.last});
      code_to_words(codes.code(first + j), bits, std::span<std::uint32_t>(words).subspan(std::size_t{j} * w, w), file,
                    first + j);
    }
    (void)out.add_clip(like.clip(c), ranges, words);
  }
  out.shrink_to_fit();
  return out;
}

inline std::pair<std::size_t, std::size_t> default_shape(std::size_t code_size, const std::string& file) {
  const std::size_t d = 8 * code_size;
  for (std::size_t c = 1; c <= 64 && code_size > 0; ++c) {
    if (d % c == 0 && d / c <= 64) return {c, d / c};
  }
  throw format_error(file, "codes of " + std::to_string(code_size) +
                               " bytes do not fit a deepsig signature (at most 64 channels of 64 bits, 512 bytes)");
}

inline MotionDatabase database_from_codes(const BinaryCodes& codes, std::size_t channels, std::size_t bits_per_channel,
                                          const std::string& path, double fps, const std::string& file) {
  const std::size_t bits = channels * bits_per_channel;
  if (channels < 1 || channels > 64 || bits_per_channel < 1 || bits_per_channel > 64 ||
      (bits + 7) / 8 != codes.code_size) {
    throw format_error(file, "a shape of " + std::to_string(channels) + " x " + std::to_string(bits_per_channel) +
                                 " bits does not fit codes of " + std::to_string(codes.code_size) +
                                 " bytes (it needs 1..64 channels of 1..64 bits, " +
                                 std::to_string(8 * codes.code_size - 7) + ".." + std::to_string(8 * codes.code_size) +
                                 " bits in all)");
  }
  const std::size_t n = codes.count();
  if (n == 0) throw format_error(file, "no codes to import");
  if (n > 0xffffffffu - 1) throw format_error(file, std::to_string(n) + " codes, more than a database holds");
  std::vector<std::string> names;
  for (std::size_t c = 0; c < channels; ++c) names.push_back(std::string(1, 'c').append(std::to_string(c)));
  MotionDatabase out(channels, bits_per_channel, std::move(names));
  const std::size_t w = out.words_per_signature();
  std::vector<std::uint32_t> words(n * w, 0u);
  std::vector<FrameRange> ranges(n);
  for (std::size_t r = 0; r < n; ++r) {
    ranges[r] = FrameRange{static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(r)};
    code_to_words(codes.code(r), bits, std::span<std::uint32_t>(words).subspan(r * w, w), file, r);
  }
  (void)out.add_clip(ClipInfo{path, fps, static_cast<std::uint32_t>(n)}, ranges, words);
  out.shrink_to_fit();
  return out;
}

DEEPSIG_END_NAMESPACE
