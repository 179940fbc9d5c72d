// deepsig: the in-memory motion database (Wang & Neff 2015, sections 4.1 and 4.2) and its file.
//
// A MotionDatabase holds, for every segment of every indexed clip, its binary signature and its
// frame range, plus a clip table and the paper's "hash table from signature to segments" (exact
// duplicate lookup). Queries are exact Hamming k-NN and radius searches, optionally restricted to
// some channels or weighted per channel (eq. 5). Results equal those of the generic reference in
// index/knn.hpp exactly: same distances, same order (distance, then segment id).
//
// The shape is a run-time value, so one program (the deepsig command) can open databases of any
// model: `channels` codes of `bits_per_channel` bits, packed into W = ceil(channels * bits / 32)
// uint32 words. Bit i of a signature is bit i % 32 of word i / 32, the bit order of
// Signature<C, B>::words() (whose uint64 words are split low half first); unused high bits of the
// last word are zero. Limits: 1..64 channels, 1..64 bits per channel.
//
// Memory layout (at most 32 bytes per segment for the paper's 160-bit signatures, plus the clip
// table, plus one partially filled block, once shrink_to_fit() has released growth slack):
//   - signatures, 4W bytes per segment, in blocks of 16 segments, word-major inside a block:
//     word w of segment s is at [((s / 16) * W + w) * 16 + s % 16], so word w of one block is 16
//     consecutive uint32 (one 64-byte vector). The scan XORs and popcounts 16 lanes at a time;
//   - frame ranges, 8 bytes per segment (first, last);
//   - the exact-lookup table, 4 bytes per segment: segment ids sorted by (signature words, id),
//     as O(log n) sorted runs whose sizes at least halve from one to the next; a clip's new ids
//     form a run that is merged with its predecessor while that is at most twice as long
//     (geometric merging, O(log n) moves per id); shrink_to_fit() and loading leave one run;
//   - the clip of a segment is not stored per segment: a binary search over the clip table's
//     first-segment ids finds it.
//
// The file format, version 2 (written by save_database), all fields little-endian with fixed
// widths (io/binary.hpp). The per-segment sections are the in-memory arrays above, byte for
// byte, each at a 64-byte aligned offset named in a fixed header, so map_database() can point a
// MotionDatabase into a read-only mapping of the file without parsing anything per segment:
//
//   offset  field
//        0  magic "DSIGMTDB" (8 bytes)
//        8  u32 format version (2)
//       12  u64 total file size in bytes (a multiple of 64)
//       20  u32 CRC-32 (zlib polynomial) of every byte after this field, to the end of the file
//       24  u32 flags (0; reserved)
//       28  u32 C channels (1..64);  32  u32 B bits per channel (1..64)
//       36  u32 K clip count;        40  u32 N segment count (<= 2^32 - 1)
//       44  u32 section count (4)
//       48  4 x { u64 offset, u64 size }: the sections, in this order and at these offsets:
//             0 metadata     at 128
//             1 signatures   at align64(end of metadata),  size ceil(N / 16) * 16 * W * 4
//             2 frame ranges at align64(end of signatures), size N * 8
//             3 lookup       at align64(end of ranges),     size N * 4
//      112  zero padding to 128
//   metadata:     C x string channel names (u32 length + bytes, <= 255 bytes each), string model
//                 layout (<= 255), string features (<= 65535), u32 model checksum, then K x
//                 { string path (<= 4096 bytes), f64 fps (finite, > 0), u32 frames,
//                 u32 segment count } (the counts sum to N)
//   signatures:   the blocked, word-major storage, padding lanes of the last block zero
//   frame ranges: N x { u32 first, u32 last }  (first <= last < the clip's frames)
//   lookup:       N x u32, segment ids sorted by (signature words, id): one run
//   Every gap between sections, and the end of the file up to the next multiple of 64, is zero.
//
// Version 1 (still read, never written): the same header up to the flags, then C, B, the
// metadata as above, u32 N, N x { u32 first, u32 last }, N x W x u32 signature words segment
// after segment; no lookup table (it is rebuilt) and no alignment.
//
// Trust. load_database / parse_database read and check everything: size and checksum first (so
// truncation and corruption are reported before any other field is trusted), then every field
// as hostile (a crafted file can carry a valid checksum): every count against the remaining
// bytes before anything is allocated, every frame range, the unused signature bits, the
// padding, and that the lookup table is exactly the one the signatures imply; trailing bytes are
// an error. A parsed version-2 file re-serializes to the same bytes (a version-1 file
// re-serializes to version 2). map_database checks the whole header, the metadata and clip
// table (O(clips)) and every section's offset, size and bounds against the file size, and the
// zero padding, in O(clips + 64) work, and NOT the checksum nor the per-segment contents (that
// would read the file it exists not to read). The frame ranges are checked on use instead:
// segment(id) checks segment id's range against its clip, and the calls that copy or write
// every range (the copy-on-write of a mutation, serialize_database) check them all, each with
// the full load's format_error and message ("db.dsdb: error: at byte N: segment 4 has frames
// 5..15, outside clip 2's 15 frames"), so no MotionDatabase ever returns a segment whose frames
// lie outside its clip. (Checking them at open would cost O(n) and page in 8 bytes per
// segment: about 20 ms instead of 0.4 ms to open 10M segments, warm; docs/scale.md.) So a
// mapped open never reads out of bounds and never crashes on any file, but a corrupted or
// crafted file with a valid header can give wrong answers: signature bits beyond the
// signature, or an unsorted lookup (find_exact may then miss matches, and throws format_error
// for an id out of range instead of reading past the end). `deepsig info --verify`
// (verify_database) checks a file fully. Every problem throws deepsig::format_error
// (fuzz/fuzz_database.cpp runs both paths).
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/index/knn.hpp"
#include "deepsig/index/signature.hpp"
#include "deepsig/io/binary.hpp"
#include "deepsig/io/file.hpp"
#include "deepsig/io/mapped_file.hpp"
#include "deepsig/motion/frame_range.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Misuse of a MotionDatabase: a signature or query of another shape, frame ranges outside their
/// clip, inconsistent sizes, invalid weights. The message says what and where.
class database_error : public error {
 public:
  using error::error;
};

inline constexpr std::string_view kDatabaseMagic = "DSIGMTDB";
/// The version save_database writes; version 1 is still read.
inline constexpr std::uint32_t kDatabaseFormatVersion = 2;

/// One indexed clip: its source file, frame rate and length in frames.
struct ClipInfo {
  std::string path;
  double fps = 0.0;
  std::uint32_t frames = 0;
  friend bool operator==(const ClipInfo&, const ClipInfo&) = default;
};

// A segment's frames within its clip (0-based, inclusive) are a FrameRange of
// motion/frame_range.hpp.

/// Where a segment comes from.
struct SegmentInfo {
  std::uint32_t clip = 0;
  std::uint32_t first = 0;
  std::uint32_t last = 0;
  friend bool operator==(const SegmentInfo&, const SegmentInfo&) = default;
};

/// Describes the model that produced the signatures, so a tool can refuse to query a database
/// with signatures of another model. Stored in the file; deepsig does not interpret it.
struct DatabaseModelInfo {
  std::string layout;
  std::string features;
  std::uint32_t model_checksum = 0;
  friend bool operator==(const DatabaseModelInfo&, const DatabaseModelInfo&) = default;
};

/// How to compare signatures.
struct QueryOptions {
  /// Bit c set: channel c counts (paper section 4.2). Bits at and above channels() are ignored.
  std::uint64_t channel_mask = ~std::uint64_t{0};
  /// Empty: plain (masked) Hamming distance. Otherwise one finite, non-negative weight per
  /// channel and the distance is eq. 5, sum of weights[c] * HD_c over the channels in the mask.
  std::vector<double> weights;
};

/// The weight eq. 5 gives each of the first `channels` channels (at most 64) under `opts`:
/// weights[c], or 1 when `weights` is empty, for a channel in the mask, and 0 for one outside
/// it. Throws database_error when `weights` is neither empty nor one per channel, or for more
/// than 64 channels; the weights' values are the searches' to check.
[[nodiscard]] inline std::vector<double> channel_weights(const QueryOptions& opts, std::size_t channels) {
  if (channels > 64) throw database_error("channel_weights: " + std::to_string(channels) + " channels (at most 64)");
  if (!opts.weights.empty() && opts.weights.size() != channels)
    throw database_error("channel_weights: " + std::to_string(opts.weights.size()) + " weights for " +
                         std::to_string(channels) + " channels");
  std::vector<double> out(channels, 0.0);
  for (std::size_t c = 0; c < channels; ++c)
    if ((opts.channel_mask >> c) & 1u) out[c] = opts.weights.empty() ? 1.0 : opts.weights[c];
  return out;
}

/// Filled by knn_batch for callers that want to know how the work was spread.
struct BatchStats {
  /// Number of distinct threads that answered at least one query.
  std::size_t threads_used = 0;
};

namespace detail {
/// The storage of a mapped database: the mapping and the per-segment arrays inside it. Shared
/// (std::shared_ptr) by all copies of one mapped MotionDatabase.
struct DbMapping {
  MappedFile file;
  std::string name;           // the source, as map_database named it (for messages)
  std::size_t ranges_at = 0;  // byte offset of the frame ranges section in the file
  std::span<const std::uint32_t> sigs;
  std::span<const FrameRange> ranges;
  std::span<const std::uint32_t> lookup;
};
struct DbFileAccess;
}  // namespace detail

/// The motion database of paper sections 4.1-4.2. Move-only-cheap value type (copyable too).
/// Not thread-safe for writes; any number of threads may query a database nobody modifies.
///
/// Storage is owned (vectors) or, for a database from map_database(), points into a read-only
/// mapping of its file that all copies share (std::shared_ptr), so copies never dangle and the
/// mapping lives as long as its last copy. Every query works the same either way. The mutating
/// calls (add_clip, shrink_to_fit, reserve) are copy-on-write: on a mapped database they first
/// check every frame range against its clip (format_error as load_database, nothing changed),
/// copy the per-segment arrays into owned storage (O(n), allocates about segment bytes) and
/// drop this copy's reference to the mapping.
class MotionDatabase {
 public:
  /// Segments per block of the signature storage.
  static constexpr std::size_t kBlock = 16;

  /// An empty database for signatures of `channels` codes of `bits_per_channel` bits, whose
  /// channels are called `channel_names` (one per channel). Throws database_error if the shape is
  /// outside 1..64 x 1..64 or the names do not match (count, length > 255 bytes).
  MotionDatabase(std::size_t channels, std::size_t bits_per_channel, std::vector<std::string> channel_names);

  [[nodiscard]] std::size_t channels() const noexcept { return channels_; }
  [[nodiscard]] std::size_t bits_per_channel() const noexcept { return bits_; }
  /// ceil(channels * bits_per_channel / 32).
  [[nodiscard]] std::size_t words_per_signature() const noexcept { return words_; }
  [[nodiscard]] const std::vector<std::string>& channel_names() const noexcept { return channel_names_; }

  /// The model descriptor stored with the database (empty by default).
  [[nodiscard]] const DatabaseModelInfo& model_info() const noexcept { return model_; }
  /// Replaces the model descriptor. Throws database_error if a string exceeds the file limits
  /// (layout 255 bytes, features 65535 bytes).
  void set_model_info(DatabaseModelInfo info);

  /// Appends one clip and its segments; returns the clip id. Segment j of the clip gets id
  /// size() + j (consecutive). `words` holds the segments' signatures one after another,
  /// ranges.size() * words_per_signature() words. Throws database_error (and changes nothing)
  /// if fps is not finite and positive, the path is longer than 4096 bytes, a range is not
  /// first <= last < frames, the sizes disagree, a signature has bits set beyond its size, or
  /// the database would exceed 2^32 - 1 segments or clips. Amortized O(segments * W) plus the
  /// occasional merge of the lookup table; allocates.
  std::uint32_t add_clip(ClipInfo clip, std::span<const FrameRange> ranges, std::span<const std::uint32_t> words);

  /// As above with typed signatures; throws database_error if C x B is not this database's shape.
  template <std::size_t C, std::size_t B>
  std::uint32_t add_clip(ClipInfo clip, std::span<const FrameRange> ranges, std::span<const Signature<C, B>> sigs);

  /// Number of segments.
  [[nodiscard]] std::size_t size() const noexcept { return range_span().size(); }
  [[nodiscard]] bool empty() const noexcept { return size() == 0; }
  /// Number of clips.
  [[nodiscard]] std::size_t clip_count() const noexcept { return clips_.size(); }
  /// Clip `id` (< clip_count(), else std::out_of_range).
  [[nodiscard]] const ClipInfo& clip(std::size_t id) const;
  /// The id of the first segment of clip `id` and its segment count (std::out_of_range).
  [[nodiscard]] std::pair<std::uint32_t, std::uint32_t> clip_segments(std::size_t id) const;
  /// Clip and frames of segment `id` (< size(), else std::out_of_range). O(log clips). The
  /// frames are always inside the clip (first <= last < clip(c).frames): on a mapped database,
  /// whose ranges map_database does not read, a range outside its clip throws format_error
  /// with load_database's message for that segment.
  [[nodiscard]] SegmentInfo segment(std::size_t id) const;

  /// The signature words of segment `id` (std::out_of_range). Allocates W words.
  [[nodiscard]] std::vector<std::uint32_t> signature_words(std::size_t id) const;
  /// Copies the signature words of segment `id` into out (out.size() == W, else database_error).
  void signature_words(std::size_t id, std::span<std::uint32_t> out) const;
  /// Channel c's code of segment `id`: bit j is signature bit c * bits + j.
  [[nodiscard]] std::uint64_t channel_code(std::size_t id, std::size_t c) const;
  /// Segment `id` as a typed signature (database_error if the shape differs).
  template <std::size_t C, std::size_t B>
  [[nodiscard]] Signature<C, B> signature(std::size_t id) const;

  /// The packed words of a typed signature (database_error if C x B is not this shape).
  template <std::size_t C, std::size_t B>
  [[nodiscard]] std::vector<std::uint32_t> to_words(const Signature<C, B>& sig) const;
  /// The typed signature of packed words (database_error on a shape or size mismatch).
  template <std::size_t C, std::size_t B>
  [[nodiscard]] Signature<C, B> from_words(std::span<const std::uint32_t> words) const;

  /// Ids of the segments whose signature equals `words` exactly, ascending. Bits beyond the
  /// signature size are ignored. O(W log n + matches); allocates the result.
  [[nodiscard]] std::vector<std::uint32_t> find_exact(std::span<const std::uint32_t> words) const;

  /// The k segments nearest to `query` (W words) under `opts`, in result order. Throws
  /// database_error if the query has the wrong size or the weights are invalid. O(n * W) with a
  /// block skip once k results are known; allocates O(k), and O(n) distances for unweighted k > 128.
  [[nodiscard]] std::vector<Neighbor> knn(std::span<const std::uint32_t> query, std::size_t k,
                                          const QueryOptions& opts = {}) const;
  /// Every segment within distance `radius` (distance <= radius), in result order. O(n * W);
  /// allocates O(n) distances (unweighted) and the result.
  [[nodiscard]] std::vector<Neighbor> radius(std::span<const std::uint32_t> query, double radius,
                                             const QueryOptions& opts = {}) const;
  /// knn() for each of the queries.size() / W queries (row-major, W words each), answered by up
  /// to `threads` threads (0 = hardware concurrency), each taking a contiguous share of the
  /// queries; result i belongs to query i and equals knn(query i). Unweighted queries with
  /// k <= 128 scan the database in cache-sized tiles, all of a thread's queries per tile. Throws
  /// database_error if queries.size() is not a multiple of W or the options are invalid.
  /// `stats`, if given, is filled.
  [[nodiscard]] std::vector<std::vector<Neighbor>> knn_batch(std::span<const std::uint32_t> queries, std::size_t k,
                                                             const QueryOptions& opts = {}, unsigned threads = 1,
                                                             BatchStats* stats = nullptr) const;
  /// The Hamming distance of each channel between `query` and segment `id` (unmasked).
  [[nodiscard]] std::vector<std::uint32_t> channel_distances(std::span<const std::uint32_t> query,
                                                             std::size_t id) const;

  /// Bytes held by the owned segment storage (vector capacities, not sizes), excluding the clip
  /// table and a mapping (0 for a mapped database until a mutation copies it).
  [[nodiscard]] std::size_t segment_memory_bytes() const noexcept;
  /// Bytes held by the clip table (clip records, their path strings, first-segment ids).
  [[nodiscard]] std::size_t clip_table_bytes() const noexcept;
  /// segment_memory_bytes() + clip_table_bytes() + the channel names and model descriptor.
  [[nodiscard]] std::size_t memory_bytes() const noexcept;
  /// Releases growth slack (vector capacities beyond their sizes) and merges the lookup tail.
  void shrink_to_fit();
  /// Reserves room for `segments` more segments and `clips` more clips.
  void reserve(std::size_t segments, std::size_t clips = 0);

  /// True when the per-segment storage points into a file mapping (map_database).
  [[nodiscard]] bool is_mapped() const noexcept { return map_ != nullptr; }
  /// The size of the mapped file (0 when not mapped); its pages are shared, paged in on use.
  [[nodiscard]] std::size_t mapped_bytes() const noexcept { return map_ ? map_->file.size() : 0; }

  /// The raw blocked signature storage (see the header comment), for kernels and benchmarks.
  [[nodiscard]] std::span<const std::uint32_t> blocked_signatures() const noexcept { return sig_span(); }

  friend bool operator==(const MotionDatabase& a, const MotionDatabase& b) noexcept;

 private:
  friend MotionDatabase parse_database(std::string_view bytes, const std::string& file);
  friend struct detail::DbFileAccess;

  [[nodiscard]] std::span<const std::uint32_t> sig_span() const noexcept {
    return map_ ? map_->sigs : std::span<const std::uint32_t>(sigs_);
  }
  [[nodiscard]] std::span<const FrameRange> range_span() const noexcept {
    return map_ ? map_->ranges : std::span<const FrameRange>(ranges_);
  }
  [[nodiscard]] std::span<const std::uint32_t> lookup_span() const noexcept {
    return map_ ? map_->lookup : std::span<const std::uint32_t>(lookup_);
  }
  [[nodiscard]] std::uint32_t word(std::size_t id, std::size_t w) const noexcept {
    return sig_span()[((id / kBlock) * words_ + w) * kBlock + id % kBlock];
  }
  void unmap();  // copy-on-write: copies mapped storage into the vectors, drops the mapping
  // format_error for a mapped segment's frame range outside its clip (the full load's message).
  [[noreturn]] void bad_range(std::size_t id, std::size_t clip, FrameRange fr) const;
  // Checks every frame range of a mapped database as the full load does (no-op when owned).
  void check_mapped_ranges() const;
  void check_id(std::size_t id, const char* what) const;
  void check_query(std::span<const std::uint32_t> query, const char* what) const;
  void append_signatures(std::span<const std::uint32_t> words, std::size_t count);
  void index_new_segments(std::size_t from);
  void merge_lookup();
  [[nodiscard]] std::vector<std::uint32_t> word_mask(std::uint64_t channel_mask) const;
  [[nodiscard]] std::vector<Neighbor> query_impl(const std::uint32_t* query, std::size_t k, bool is_radius,
                                                 double radius, const QueryOptions& opts) const;
  template <std::size_t C, std::size_t B>
  void check_shape(const char* what) const;

  std::size_t channels_ = 0;
  std::size_t bits_ = 0;
  std::size_t words_ = 0;
  std::uint32_t last_word_mask_ = 0;  // valid bits of the last signature word
  std::vector<std::string> channel_names_;
  DatabaseModelInfo model_;

  std::vector<ClipInfo> clips_;
  std::vector<std::uint32_t> clip_first_;  // first segment id of each clip

  std::vector<std::uint32_t> sigs_;     // blocked, word-major (see the header comment)
  std::vector<FrameRange> ranges_;      // per segment
  std::vector<std::uint32_t> lookup_;   // ids in sorted runs by (words, id), see index_new_segments
  std::vector<std::uint32_t> runs_;     // start of each run in lookup_ (O(log n) runs)
  // Set for a mapped database: then sigs_, ranges_ and lookup_ are empty and runs_ is empty
  // (one run), and the storage is map_'s spans.
  std::shared_ptr<const detail::DbMapping> map_;
};

/// The database file bytes (format version 2, see the header comment). Allocates the file.
/// Throws format_error (load_database's message) if `db` is mapped from a file with a frame
/// range outside its clip, so it never writes a file the full load rejects for that.
[[nodiscard]] std::string serialize_database(const MotionDatabase& db);

/// Parses database bytes; `file` names the source in messages. Throws format_error for anything
/// but a complete, intact version-1 or version-2 database, e.g. "db.dsdb: error: at byte 20: checksum
/// mismatch: stored 0x..., computed 0x... (the file is corrupted)".
[[nodiscard]] MotionDatabase parse_database(std::string_view bytes, const std::string& file = "<memory>");

/// Writes the database atomically (io/file.hpp). Throws io_error if it cannot be written, and
/// format_error as serialize_database.
void save_database(const MotionDatabase& db, const std::filesystem::path& path);

/// Reads and parses a database file, checking everything (checksum included). Throws io_error
/// (cannot read) or format_error.
[[nodiscard]] MotionDatabase load_database(const std::filesystem::path& path);

/// Opens a database file without reading it: maps it read-only (io/mapped_file.hpp) and points
/// the returned database's per-segment storage into the mapping; queries page in what they
/// touch. Checks the header, clip table and section bounds (format_error), but not the
/// checksum or the per-segment contents (see "Trust" in the header comment; segment() checks
/// each frame range on use). O(clips), no per-segment work or allocation. A version-1 file, or
/// any file on a big-endian host, is loaded in full instead (as load_database; is_mapped() is
/// then false). Throws io_error if the file cannot be opened or mapped.
[[nodiscard]] MotionDatabase map_database(const std::filesystem::path& path);

/// As above over an existing mapping or copy (MappedFile::copy_of), which the database keeps;
/// `name` names the source in messages.
[[nodiscard]] MotionDatabase map_database(MappedFile file, const std::string& name = "<memory>");

/// Reads the file and checks it completely, checksum included, as load_database does; throws
/// io_error or format_error, returns normally if the file is intact.
void verify_database(const std::filesystem::path& path);

DEEPSIG_END_NAMESPACE

#include "deepsig/index/detail/database_impl.hpp"
