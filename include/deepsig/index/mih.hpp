// deepsig: exact Hamming k-NN and radius search over a MotionDatabase by multi-index hashing
// (Norouzi, Punjani & Fleet, "Fast exact search in Hamming space with multi-index hashing",
// TPAMI 2014, sections 3-4; the retrieval it accelerates is Wang & Neff 2015, section 4.2).
//
// Each signature of L = channels x bits bits is cut into m contiguous substrings; by default
// m = channels and substring j is channel j's code (the paper's five 32-bit channel codes). With
// another m the substrings have floor(L/m) or ceil(L/m) bits (the first L % m are one bit longer),
// at most 64 bits each. There is one table per substring. Pigeonhole (MIH section 3): a signature
// at distance d from the query has some substring within floor(d / m) of the query's substring.
// A query probes every table at substring radius r' = 0, 1, 2, ..., verifies every id it finds
// against the database's own codes, and stops once the k-th distance found is proven: after
// probing radius r' in the first i + 1 tables (in probe order) and r' - 1 in the others, every
// signature at distance <= m r' + i has been seen (section 4.2's stopping rule, refined per table).
// The tables are probed in ascending order of the size of the query's exact-key bucket, so the
// rare substrings (the query's flipped channels) go first; any order keeps the rule exact.
//
// Results are IDENTICAL to MotionDatabase::knn / radius: same distances (stored as doubles), same
// order (distance, then id), the same ids at a tie on the k-th distance (every candidate within
// the proven radius is kept and the final selection is by (distance, id), as in the scan).
//
// Channel masks: when the mask removes whole substrings (always the case for m = channels), the
// remaining substrings are searched and pigeonhole runs over them (m' = kept substrings). When it
// cuts through a substring, when weights are given (eq. 5), when it keeps no bit, for k = 0,
// k >= size(), negative or NaN radii, a query of the wrong size, or an empty database, the query
// is answered by the database's own scan (MotionDatabase::knn / radius), which also reports the
// errors. The scan is also used when the probes of the next radius would cost more than a scan
// (the probe budget, MihOptions::probe_budget); MihQueryStats says which path answered.
//
// Memory layout, per table (no copies of the keys: keys are read back from the database):
//   - ids: the n segment ids sorted by (substring key, id), bit-packed in ceil(log2 n) bits each
//     (27 bits at n = 100M) into uint64 words plus one padding word;
//   - directory: 2^b + 1 uint32 offsets into ids, bucket = the top b bits of the key, with
//     2^b about n / 16 (b <= substring bits); inside a bucket a key is found by binary search
//     over the keys read from the database (none when b equals the substring length).
// For 160-bit signatures, m = 5 and n = 100M that is 5 x (27 / 8 + 4 x 2^23 / 1e8) = 18.6 bytes
// per segment, less than the 20 bytes of the codes (memory_bytes() gives the exact figure).
//
// Build: one LSD counting (radix) sort per table over 11-bit digits of the key, O(m n L / 11),
// temporary memory 16 bytes per segment for keys up to 32 bits (24 for longer ones).
//
// Lifetime: a MultiIndexHash keeps a pointer to the database it was built over. The database
// must outlive the index and must not be modified (add_clip, shrink_to_fit, assignment) while
// the index is used; rebuild the index after any change. Queries are const and thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/index/database.hpp"
#include "deepsig/index/knn.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// How to build a MultiIndexHash.
struct MihOptions {
  /// Number of substrings m; 0 means one per channel. Otherwise 1..L with ceil(L / m) <= 64
  /// (database_error otherwise).
  std::size_t substrings = 0;
  /// A query falls back to the scan when the total number of probes (table look-ups) of the
  /// radii searched so far plus the next one would exceed probe_budget x size() (+ 64). A probe
  /// costs a binary search over keys read back from the database (a few cache misses, about
  /// 0.5-1 us), the scan about 0.8 ns per segment on the benchmark machine (docs/scale.md), so a
  /// probe is worth ~1000 segments of scan; 1/4096 gives up early on hopeless (uniform) queries.
  /// 0 or less disables the fallback (every query is answered by MIH).
  double probe_budget = 1.0 / 4096.0;
};

/// What one query did (optional out-parameter of knn / radius).
struct MihQueryStats {
  /// True when the database's scan answered (see the header comment for when).
  bool scanned = false;
  /// Table look-ups (one per substring key probed).
  std::size_t probes = 0;
  /// Ids read from the tables whose key matched a probe (before de-duplication).
  std::size_t candidates = 0;
  /// Candidates accepted (first discovery, within the running k-th distance).
  std::size_t accepted = 0;
  /// The last substring radius probed.
  std::size_t last_radius = 0;
};

/// Multi-index hash tables over the signatures of a MotionDatabase (see the header comment).
/// Move-only-cheap value type; holds a pointer to the database, which must outlive it.
class MultiIndexHash {
 public:
  /// Builds the tables over `db` (which must outlive this object and stay unchanged). Throws
  /// database_error for an invalid substring count. O(m n L / 11) time; allocates the tables
  /// and temporary sort buffers (see the header comment).
  explicit MultiIndexHash(const MotionDatabase& db, const MihOptions& opts = {});

  /// The database the tables index.
  [[nodiscard]] const MotionDatabase& database() const noexcept { return *db_; }
  /// Number of substrings m.
  [[nodiscard]] std::size_t substrings() const noexcept { return tables_.size(); }
  /// First bit of substring j (< substrings()) in the signature.
  [[nodiscard]] std::size_t substring_begin(std::size_t j) const { return tables_.at(j).begin; }
  /// Bit length of substring j (< substrings()).
  [[nodiscard]] std::size_t substring_bits(std::size_t j) const { return tables_.at(j).bits; }
  /// Number of indexed segments (the database's size at build time).
  [[nodiscard]] std::size_t size() const noexcept { return n_; }
  /// Bytes held by the tables (vector capacities).
  [[nodiscard]] std::size_t memory_bytes() const noexcept;

  /// The k segments nearest to `query` (words_per_signature() words) under `opts`, in result
  /// order; identical to database().knn(query, k, opts). Throws what the database throws.
  /// Allocates the candidates; `stats`, if given, is filled.
  [[nodiscard]] std::vector<Neighbor> knn(std::span<const std::uint32_t> query, std::size_t k,
                                          const QueryOptions& opts = {}, MihQueryStats* stats = nullptr) const;
  /// Every segment within distance `radius` (distance <= radius), in result order; identical to
  /// database().radius(query, radius, opts).
  [[nodiscard]] std::vector<Neighbor> radius(std::span<const std::uint32_t> query, double radius,
                                             const QueryOptions& opts = {}, MihQueryStats* stats = nullptr) const;

 private:
  struct Table {
    std::size_t begin = 0;               // first signature bit
    std::size_t bits = 0;                // substring length (1..64)
    std::size_t dir_bits = 0;            // b: directory over the top b key bits
    std::vector<std::uint32_t> dir;      // 2^b + 1 offsets into ids
    std::vector<std::uint64_t> ids;      // n ids of id_bits_ bits each, sorted by (key, id), + padding
  };

  [[nodiscard]] std::uint64_t key_of(std::size_t id, const Table& t) const noexcept;
  [[nodiscard]] std::uint32_t id_at(const Table& t, std::size_t pos) const noexcept;
  [[nodiscard]] std::pair<std::size_t, std::size_t> equal_range(const Table& t, std::uint64_t key) const noexcept;
  void build_table(Table& t);
  [[nodiscard]] std::vector<Neighbor> search(std::span<const std::uint32_t> query, std::size_t k, bool is_radius,
                                             double radius, const QueryOptions& opts, MihQueryStats* stats) const;

  const MotionDatabase* db_ = nullptr;
  std::size_t n_ = 0;
  std::size_t id_bits_ = 1;
  double probe_budget_ = 0.0;
  std::vector<Table> tables_;
};

DEEPSIG_END_NAMESPACE

#include "deepsig/index/detail/mih_impl.hpp"
