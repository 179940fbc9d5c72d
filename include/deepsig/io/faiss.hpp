// deepsig: a MotionDatabase's signatures as a FAISS IndexBinaryFlat file and as NumPy arrays,
// the formats vector databases and FAISS itself bulk-import binary codes from.
//
// Codes. A signature of S = channels * bits_per_channel bits becomes code_size = ceil(S / 8)
// bytes: bit i of the signature is bit i % 8 of byte i / 8, which is exactly the little-endian
// byte order of the database's uint32 words (MotionDatabase::signature_words), cut after
// code_size bytes. The d = 8 * code_size - S padding bits are zero. FAISS's Hamming distance
// over these bytes therefore equals the database's unmasked Hamming distance. Code r belongs to
// segment r (segment ids are positions, in order).
//
// FAISS IndexBinaryFlat file, the layout of faiss::write_index_binary (faiss/impl/index_write.cpp,
// write_index_binary_header and the IndexBinaryFlat branch; the widths are those of the fields of
// faiss::IndexBinary on every platform FAISS supports), all little-endian:
//
//   u32        fourcc "IBxF" (the bytes 'I' 'B' 'x' 'F')
//   i32  d            dimension in bits (= 8 * code_size)
//   i32  code_size    bytes per code
//   i64  ntotal       number of codes (faiss idx_t)
//   u8   is_trained   bool, 1 (an IndexBinaryFlat needs no training)
//   i32  metric_type  faiss::MetricType; 1 (METRIC_L2), the IndexBinary default, which FAISS
//                     writes for binary indexes although their distance is always Hamming
//   u64  size         the code vector's length in bytes (std::vector<uint8_t>, size_t) ...
//   size x u8         ... and its bytes, ntotal * code_size of them, code after code
//
// 33 bytes of header, then the codes. The file has no clip table, frame ranges, channel names or
// model; an import takes those from elsewhere (see deepsig import in README.md).
//
// NumPy .npy files, format version 1.0 (numpy/lib/format.py, NEP 1): the magic "\x93NUMPY", the
// bytes 1 and 0, a u16 header length, then an ASCII Python dict literal
// "{'descr': '|u1', 'fortran_order': False, 'shape': (n, code_size), }" padded with spaces and
// ended with '\n' so that the data starts at a multiple of 64 bytes, then the raw C-order data.
// deepsig writes the codes as '|u1' shape (n, code_size) and the segment ids as '<i8' shape (n,).
//
// Readers take the bytes as hostile: every field and count is checked against the remaining
// bytes before anything is allocated, trailing bytes are an error, and every problem throws
// deepsig::format_error ("file: error: at byte N: ..."); they never crash on any input
// (fuzz/fuzz_faiss.cpp). Writers replace files atomically (io/file.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/index/database.hpp"
#include "deepsig/io/binary.hpp"
#include "deepsig/io/file.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// The fourcc of faiss::IndexBinaryFlat files, as stored (the bytes of the little-endian u32).
inline constexpr std::string_view kFaissBinaryFlatFourcc = "IBxF";
/// Bytes before the codes in an IndexBinaryFlat file: fourcc, d, code_size, ntotal, is_trained,
/// metric_type and the code vector's u64 length.
inline constexpr std::size_t kFaissBinaryFlatHeaderSize = 4 + 4 + 4 + 8 + 1 + 4 + 8;
/// faiss::METRIC_L2, what FAISS writes as the metric of a binary index.
inline constexpr std::int32_t kFaissMetricL2 = 1;
/// FAISS refuses vectors of 2^40 bytes or more (READVECTOR in faiss/impl/io_macros.h).
inline constexpr std::uint64_t kFaissMaxVectorBytes = std::uint64_t{1} << 40;

/// Binary codes in row order: `count()` codes of `code_size` bytes each, code r at
/// codes[r * code_size ...]. The form every export and import goes through.
struct BinaryCodes {
  std::size_t code_size = 0;
  std::vector<std::uint8_t> codes;
  /// metric_type as read from a FAISS file (kFaissMetricL2 when written by deepsig).
  std::int32_t metric_type = kFaissMetricL2;

  [[nodiscard]] std::size_t count() const noexcept { return code_size == 0 ? 0 : codes.size() / code_size; }
  [[nodiscard]] std::span<const std::uint8_t> code(std::size_t r) const {
    return std::span<const std::uint8_t>(codes).subspan(r * code_size, code_size);
  }
  friend bool operator==(const BinaryCodes&, const BinaryCodes&) = default;
};

/// ceil(channels * bits_per_channel / 8): the bytes of one code of `db`.
[[nodiscard]] inline std::size_t code_size_of(const MotionDatabase& db) noexcept {
  return (db.channels() * db.bits_per_channel() + 7) / 8;
}

/// Every segment's signature as a code (see the header comment), segment order. O(n * W);
/// allocates n * code_size bytes.
[[nodiscard]] BinaryCodes database_codes(const MotionDatabase& db);

/// The signature words (W = words_per_signature) of code `code` for a database of
/// `signature_bits` bits. Throws format_error naming `file` and code `row` when the code's
/// size is not ceil(signature_bits / 8) or a bit at or beyond signature_bits is set.
void code_to_words(std::span<const std::uint8_t> code, std::size_t signature_bits, std::span<std::uint32_t> words,
                   const std::string& file, std::size_t row);

// ---- FAISS IndexBinaryFlat ------------------------------------------------------------------

/// The bytes of an IndexBinaryFlat file holding `codes` (code_size >= 1; d = 8 * code_size must
/// fit an i32). Throws format_error("<faiss>") if it does not. Allocates the file.
[[nodiscard]] std::string serialize_faiss_binary_flat(const BinaryCodes& codes);
/// serialize_faiss_binary_flat(database_codes(db)).
[[nodiscard]] std::string serialize_faiss_binary_flat(const MotionDatabase& db);

/// Parses an IndexBinaryFlat file. Throws format_error for anything else: another fourcc (the
/// message names it, e.g. another FAISS index type), d != 8 * code_size, code_size < 1,
/// ntotal < 0, is_trained not 0 or 1, a vector length other than ntotal * code_size or beyond
/// what remains, trailing bytes. Any metric_type is accepted (FAISS's binary indexes always use
/// the Hamming distance) and returned. Allocates the codes once, after the checks.
[[nodiscard]] BinaryCodes parse_faiss_binary_flat(std::string_view bytes, const std::string& file = "<memory>");

/// Writes `db` as an IndexBinaryFlat file, atomically. Throws io_error.
void save_faiss_binary_flat(const MotionDatabase& db, const std::filesystem::path& path);
/// Reads and parses an IndexBinaryFlat file. Throws io_error or format_error.
[[nodiscard]] BinaryCodes load_faiss_binary_flat(const std::filesystem::path& path);

// ---- NumPy .npy -----------------------------------------------------------------------------

/// A parsed .npy array: its dtype descriptor ("|u1", "<i8", ...), shape and raw C-order bytes.
struct NpyArray {
  std::string descr;
  std::vector<std::uint64_t> shape;
  std::string data;
  /// Product of the shape (1 for shape ()).
  [[nodiscard]] std::uint64_t elements() const noexcept;
};

/// The .npy header (magic, version 1.0, length, dict, padding, '\n') for `descr` and `shape`;
/// its size is a multiple of 64. Throws format_error("<npy>") if it would exceed 65535 bytes.
[[nodiscard]] std::string npy_header(std::string_view descr, std::span<const std::uint64_t> shape);
/// A '|u1' array of shape (rows, cols) of `bytes` (rows * cols bytes, else shape_error).
[[nodiscard]] std::string serialize_npy_u8(std::span<const std::uint8_t> bytes, std::uint64_t rows, std::uint64_t cols);
/// A '<i8' array of shape (values.size(),).
[[nodiscard]] std::string serialize_npy_i64(std::span<const std::int64_t> values);

/// Parses a .npy file of format version 1.0, 2.0 or 3.0 whose dtype is '|u1' or '<i8' and
/// whose fortran_order is False (the dict's keys in any order, spaces anywhere, as numpy
/// accepts). Throws format_error for anything else: bad magic or version, a header that is not
/// such a dict, a data size that is not the shape's (truncation, trailing bytes).
[[nodiscard]] NpyArray parse_npy(std::string_view bytes, const std::string& file = "<memory>");

/// The codes of a parsed '|u1' 2-D array (format_error otherwise, naming `file`).
[[nodiscard]] BinaryCodes npy_codes(const NpyArray& a, const std::string& file);
/// The values of a parsed '<i8' 1-D array (format_error otherwise).
[[nodiscard]] std::vector<std::int64_t> npy_i64(const NpyArray& a, const std::string& file);

/// The two files of an npy export: PREFIX.codes.npy and PREFIX.ids.npy.
struct NpyExportPaths {
  std::filesystem::path codes;
  std::filesystem::path ids;
};
[[nodiscard]] NpyExportPaths npy_export_paths(const std::filesystem::path& prefix);

/// Writes `db`'s codes ('|u1', (n, code_size)) and segment ids ('<i8', 0..n-1) to
/// PREFIX.codes.npy and PREFIX.ids.npy, both or neither (write_files_atomic). Throws io_error.
void save_npy_export(const MotionDatabase& db, const std::filesystem::path& prefix);

/// Reads PREFIX.codes.npy and PREFIX.ids.npy back: the codes in segment order, code r being
/// the row whose id is r. Throws io_error, or format_error when a file is malformed, the shapes
/// disagree or the ids are not a permutation of 0..n-1.
[[nodiscard]] BinaryCodes load_npy_export(const std::filesystem::path& prefix);

/// `like` with every segment's signature replaced by code r of `codes` (same clips, frame
/// ranges, channels and model descriptor). Throws format_error naming `file` when the number of
/// codes is not like.size(), the code size is not code_size_of(like), or a code has padding
/// bits set.
[[nodiscard]] MotionDatabase database_with_codes(const MotionDatabase& like, const BinaryCodes& codes,
                                                 const std::string& file);

/// A database of one synthetic clip holding `codes`: channels x bits_per_channel must make
/// 8 * code_size - 7 .. 8 * code_size bits (shape format_error otherwise); the clip is `path`
/// at `fps` with one frame per code, segment r covering frame r alone; channels are named
/// c0, c1, ... Throws format_error when codes are empty or a code has padding bits set.
[[nodiscard]] MotionDatabase database_from_codes(const BinaryCodes& codes, std::size_t channels,
                                                 std::size_t bits_per_channel, const std::string& path, double fps,
                                                 const std::string& file);

/// The default shape for database_from_codes: the fewest channels C, dividing 8 * code_size,
/// with 8 * code_size / C <= 64 bits each. Throws format_error when code_size > 512.
[[nodiscard]] std::pair<std::size_t, std::size_t> default_shape(std::size_t code_size, const std::string& file);

DEEPSIG_END_NAMESPACE

#include "deepsig/io/detail/faiss_impl.hpp"
