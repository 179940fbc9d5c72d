// deepsig: implementation of index/database.hpp. Included at the end of database.hpp; do not
// include directly.
#pragma once

#include <cstdio>
#include <cstring>
#include <exception>
#include <stdexcept>

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
#include <immintrin.h>  // _mm512_popcnt_epi32 in the VPOPCNTDQ copy of the scan (target region)
#endif

#include "deepsig/index/database.hpp"
#include "deepsig/math/cpu.hpp"
#include "deepsig/math/detail/ks_dispatch.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

inline constexpr std::size_t kDbMaxChannels = 64;
inline constexpr std::size_t kDbMaxBits = 64;
inline constexpr std::size_t kDbMaxName = 255;
inline constexpr std::size_t kDbMaxFeatures = 65535;
inline constexpr std::size_t kDbMaxPath = 4096;
// Up to this k the scan keeps the best results in a sorted array with a running bound (O(k) per
// accepted candidate, few after the first blocks on any but adversarial data); above it,
// it stores all distances and selects by counting (distances are small integers).
inline constexpr std::size_t kDbSmallK = 128;
inline constexpr std::uint32_t kNoBound = 0xffffffffu;

// ---- the scan kernels ---------------------------------------------------------------------
//
// Each kernel takes raw pointers and the word count so that a later change can compile copies
// per instruction set (target attributes) and select one at run time. `Words` is the signature
// word count when it is known at compile time (1..8) and 0 for the generic copy, which reads
// `words` instead. `sigs` is the blocked storage of `n` segments (see database.hpp), `q` the
// query and `m` the per-word mask (unused high bits of the last word already cleared). The lane
// loops are plain: GCC and clang vectorize them (vpopcntd with AVX-512 VPOPCNTDQ).

// Hamming distances of the 16 lanes of one block: two implementations with identical results.
//
// The portable one (Vector = false) is plain loops over the 16 lanes with std::popcount. GCC 12
// does not vectorize it the way it should: it vectorizes across the words instead of the lanes,
// with shuffles and 128-bit vectors, even with AVX-512 available. So with GCC and clang the
// default (Vector = true) writes the same lane loop with the compilers' vector extension, a
// 16 x uint32 value that compiles to one 64-byte register with AVX-512 (vpopcntd with VPOPCNTDQ)
// and to two or four narrower ones otherwise. Without a vector popcount instruction it counts
// with SWAR arithmetic: per word it reduces each lane to byte counts (each <= 8), adds the bytes
// of up to 31 words (<= 248, so no carry between bytes) and folds the four bytes into one count
// once per 31 words. Define DEEPSIG_PORTABLE_KERNELS to force the plain loops everywhere; the
// tests compare the two directly.
#if (defined(__GNUC__) || defined(__clang__)) && !defined(DEEPSIG_PORTABLE_KERNELS)
inline constexpr bool kDbVectorKernel = true;
using DbLanes = std::uint32_t __attribute__((vector_size(64)));
#else
inline constexpr bool kDbVectorKernel = false;
#endif

}  // namespace detail
DEEPSIG_END_NAMESPACE

// The scan kernels, once per kernel set, plus an AVX-512 copy with VPOPCNTDQ (see
// database_kernels.hpp); chosen per scan call from the active kernel set and the CPU.
#define DEEPSIG_KS_FILE_ "deepsig/index/detail/database_kernels.hpp"
#if DEEPSIG_DISPATCH
#define DEEPSIG_KS_VPOPCNT_ 0
#include "deepsig/math/detail/ks_each.hpp"
#undef DEEPSIG_KS_VPOPCNT_
#define DEEPSIG_KS_VPOPCNT_ 1
#define DEEPSIG_KS_ID_ 3
#include "deepsig/math/detail/target_begin.hpp"
#include DEEPSIG_KS_FILE_
#include "deepsig/math/detail/target_end.hpp"
#undef DEEPSIG_KS_ID_
#undef DEEPSIG_KS_VPOPCNT_
#else
#if defined(__AVX512VPOPCNTDQ__) && defined(__AVX512F__)
#define DEEPSIG_KS_VPOPCNT_ 1
#else
#define DEEPSIG_KS_VPOPCNT_ 0
#endif
#include "deepsig/math/detail/ks_each.hpp"
#undef DEEPSIG_KS_VPOPCNT_
#endif
#undef DEEPSIG_KS_FILE_

DEEPSIG_BEGIN_NAMESPACE
namespace detail {

// Runs `statement` with K naming the scan kernels for the active kernel set (the VPOPCNTDQ copy
// when the set is avx512 and the CPU has the instruction).
#if DEEPSIG_DISPATCH
#define DEEPSIG_DB_DISPATCH_(...)                                                       \
  do {                                                                                  \
    const ::deepsig::KernelSet ks_ = ::deepsig::active_kernel_set();                    \
    if (ks_ == ::deepsig::KernelSet::avx512 && ::deepsig::cpu_features().vpopcntdq) {   \
      namespace K = ::deepsig::detail::db::ks_avx512vp;                                 \
      __VA_ARGS__;                                                                      \
    } else {                                                                            \
      DEEPSIG_KS_DISPATCH_(ks_, ::deepsig::detail::db, __VA_ARGS__);                    \
    }                                                                                   \
  } while (0)
#else
#define DEEPSIG_DB_DISPATCH_(...) DEEPSIG_KS_DISPATCH_(::deepsig::active_kernel_set(), ::deepsig::detail::db, __VA_ARGS__)
#endif

// Hamming distances of the 16 lanes of one block (see database_kernels.hpp): two
// implementations with identical results, the plain loops (Vector = false) and the vector one.
template <std::size_t Words, bool Vector = kDbVectorKernel>
inline void block_distances(const std::uint32_t* block, std::size_t words, const std::uint32_t* q,
                            const std::uint32_t* m, std::uint32_t* d) noexcept {
  DEEPSIG_DB_DISPATCH_(K::template block_distances<Words, Vector>(block, words, q, m, d));
}

// k-NN with k <= kDbSmallK over n segments from `sigs` (see database_kernels.hpp).
template <std::size_t Words>
void scan_knn_small(const std::uint32_t* sigs, std::size_t n, std::size_t words, const std::uint32_t* q,
                    const std::uint32_t* m, std::size_t k, std::uint32_t* best_d, std::uint32_t* best_id,
                    std::size_t& count, std::size_t first_id = 0) noexcept {
  DEEPSIG_DB_DISPATCH_(K::template scan_knn_small<Words>(sigs, n, words, q, m, k, best_d, best_id, count, first_id));
}

// Distances of all n segments into out[0..n).
template <std::size_t Words>
void scan_all(const std::uint32_t* sigs, std::size_t n, std::size_t words, const std::uint32_t* q,
              const std::uint32_t* m, std::uint32_t* out) noexcept {
  DEEPSIG_DB_DISPATCH_(K::template scan_all<Words>(sigs, n, words, q, m, out));
}
#undef DEEPSIG_DB_DISPATCH_

// Calls f.template operator()<Words>() with the compile-time word count (1..8) or 0 (generic).
template <class F>
decltype(auto) dispatch_words(std::size_t words, F&& f) {
  switch (words) {
    case 1: return f.template operator()<1>();
    case 2: return f.template operator()<2>();
    case 3: return f.template operator()<3>();
    case 4: return f.template operator()<4>();
    case 5: return f.template operator()<5>();
    case 6: return f.template operator()<6>();
    case 7: return f.template operator()<7>();
    case 8: return f.template operator()<8>();
    default: return f.template operator()<0>();
  }
}

// Orders ids whose distances are all in [0, max_d] by (distance, id), given in id order: a
// stable counting sort.
inline std::vector<Neighbor> counting_order(const std::vector<std::uint32_t>& ids, const std::uint32_t* dist,
                                            std::size_t max_d) {
  std::vector<std::size_t> start(max_d + 2, 0);
  for (const std::uint32_t id : ids) ++start[dist[id] + 1];
  for (std::size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  std::vector<Neighbor> out(ids.size());
  for (const std::uint32_t id : ids) out[start[dist[id]]++] = {id, static_cast<double>(dist[id])};
  return out;
}

}  // namespace detail

// ---- construction and accessors -----------------------------------------------------------

inline MotionDatabase::MotionDatabase(std::size_t channels, std::size_t bits_per_channel,
                                      std::vector<std::string> channel_names)
    : channels_(channels), bits_(bits_per_channel), channel_names_(std::move(channel_names)) {
  if (channels == 0 || channels > detail::kDbMaxChannels) {
    throw database_error("MotionDatabase: " + std::to_string(channels) + " channels, expected 1 to 64");
  }
  if (bits_per_channel == 0 || bits_per_channel > detail::kDbMaxBits) {
    throw database_error("MotionDatabase: " + std::to_string(bits_per_channel) +
                         " bits per channel, expected 1 to 64");
  }
  if (channel_names_.size() != channels) {
    throw database_error("MotionDatabase: " + std::to_string(channel_names_.size()) + " channel names for " +
                         std::to_string(channels) + " channels");
  }
  for (const std::string& name : channel_names_) {
    if (name.size() > detail::kDbMaxName) {
      throw database_error("MotionDatabase: channel name longer than 255 bytes");
    }
  }
  channel_names_.shrink_to_fit();
  const std::size_t total = channels * bits_per_channel;
  words_ = (total + 31) / 32;
  last_word_mask_ = total % 32 == 0 ? 0xffffffffu : (std::uint32_t{1} << (total % 32)) - 1;
}

inline void MotionDatabase::set_model_info(DatabaseModelInfo info) {
  if (info.layout.size() > detail::kDbMaxName) throw database_error("set_model_info: layout longer than 255 bytes");
  if (info.features.size() > detail::kDbMaxFeatures) {
    throw database_error("set_model_info: features longer than 65535 bytes");
  }
  model_ = std::move(info);
}

inline void MotionDatabase::check_id(std::size_t id, const char* what) const {
  if (id >= size()) {
    throw std::out_of_range(std::string("MotionDatabase::") + what + ": segment " + std::to_string(id) +
                            " out of range (size " + std::to_string(size()) + ")");
  }
}

inline void MotionDatabase::check_query(std::span<const std::uint32_t> query, const char* what) const {
  if (query.size() != words_) {
    throw database_error(std::string("MotionDatabase::") + what + ": query has " + std::to_string(query.size()) +
                         " words, this database's signatures have " + std::to_string(words_));
  }
}

inline const ClipInfo& MotionDatabase::clip(std::size_t id) const {
  if (id >= clips_.size()) {
    throw std::out_of_range("MotionDatabase::clip: clip " + std::to_string(id) + " out of range (" +
                            std::to_string(clips_.size()) + " clips)");
  }
  return clips_[id];
}

inline std::pair<std::uint32_t, std::uint32_t> MotionDatabase::clip_segments(std::size_t id) const {
  (void)clip(id);
  const std::size_t end = id + 1 < clips_.size() ? clip_first_[id + 1] : size();
  return {clip_first_[id], static_cast<std::uint32_t>(end - clip_first_[id])};
}

inline SegmentInfo MotionDatabase::segment(std::size_t id) const {
  check_id(id, "segment");
  // The last clip whose first segment is <= id (empty clips before it share its first id).
  const auto it = std::upper_bound(clip_first_.begin(), clip_first_.end(), static_cast<std::uint32_t>(id));
  const auto clip_id = static_cast<std::uint32_t>(it - clip_first_.begin() - 1);
  const FrameRange fr = range_span()[id];
  // A mapped file's ranges are checked here, on use, not at open (see "Trust" in database.hpp).
  if (fr.first > fr.last || fr.last >= clips_[clip_id].frames) bad_range(id, clip_id, fr);
  return {clip_id, fr.first, fr.last};
}

inline std::vector<std::uint32_t> MotionDatabase::signature_words(std::size_t id) const {
  std::vector<std::uint32_t> out(words_);
  signature_words(id, out);
  return out;
}

inline void MotionDatabase::signature_words(std::size_t id, std::span<std::uint32_t> out) const {
  check_id(id, "signature_words");
  if (out.size() != words_) {
    throw database_error("MotionDatabase::signature_words: output has " + std::to_string(out.size()) +
                         " words, expected " + std::to_string(words_));
  }
  for (std::size_t w = 0; w < words_; ++w) out[w] = word(id, w);
}

inline std::uint64_t MotionDatabase::channel_code(std::size_t id, std::size_t c) const {
  check_id(id, "channel_code");
  if (c >= channels_) {
    throw std::out_of_range("MotionDatabase::channel_code: channel " + std::to_string(c) + " out of range");
  }
  std::uint64_t v = 0;
  for (std::size_t j = 0; j < bits_; ++j) {
    const std::size_t pos = c * bits_ + j;
    v |= static_cast<std::uint64_t>((word(id, pos / 32) >> (pos % 32)) & 1u) << j;
  }
  return v;
}

template <std::size_t C, std::size_t B>
void MotionDatabase::check_shape(const char* what) const {
  if (C != channels_ || B != bits_) {
    throw database_error(std::string("MotionDatabase::") + what + ": signature of " + std::to_string(C) + " x " +
                         std::to_string(B) + " bits, this database holds " + std::to_string(channels_) + " x " +
                         std::to_string(bits_) + " bits");
  }
}

template <std::size_t C, std::size_t B>
std::vector<std::uint32_t> MotionDatabase::to_words(const Signature<C, B>& sig) const {
  check_shape<C, B>("to_words");
  std::vector<std::uint32_t> out(words_);
  for (std::size_t w = 0; w < words_; ++w) out[w] = static_cast<std::uint32_t>(sig.words()[w / 2] >> (32 * (w % 2)));
  return out;
}

template <std::size_t C, std::size_t B>
Signature<C, B> MotionDatabase::from_words(std::span<const std::uint32_t> words) const {
  check_shape<C, B>("from_words");
  check_query(words, "from_words");
  std::array<std::uint64_t, Signature<C, B>::kWords> w64{};
  for (std::size_t w = 0; w < words_; ++w) w64[w / 2] |= static_cast<std::uint64_t>(words[w]) << (32 * (w % 2));
  return Signature<C, B>::from_words(w64);
}

template <std::size_t C, std::size_t B>
Signature<C, B> MotionDatabase::signature(std::size_t id) const {
  check_shape<C, B>("signature");
  return from_words<C, B>(signature_words(id));
}

template <std::size_t C, std::size_t B>
std::uint32_t MotionDatabase::add_clip(ClipInfo clip, std::span<const FrameRange> ranges,
                                       std::span<const Signature<C, B>> sigs) {
  check_shape<C, B>("add_clip");
  if (sigs.size() != ranges.size()) {
    throw database_error("MotionDatabase::add_clip: " + std::to_string(ranges.size()) + " frame ranges but " +
                         std::to_string(sigs.size()) + " signatures");
  }
  std::vector<std::uint32_t> words;
  words.reserve(sigs.size() * words_);
  for (const auto& s : sigs) {
    for (std::size_t w = 0; w < words_; ++w) words.push_back(static_cast<std::uint32_t>(s.words()[w / 2] >> (32 * (w % 2))));
  }
  return add_clip(std::move(clip), ranges, words);
}

// ---- adding segments ----------------------------------------------------------------------

inline std::uint32_t MotionDatabase::add_clip(ClipInfo clip, std::span<const FrameRange> ranges,
                                              std::span<const std::uint32_t> words) {
  const std::string where = "MotionDatabase::add_clip: clip '" + clip.path + "'";
  if (!std::isfinite(clip.fps) || !(clip.fps > 0.0)) {
    throw database_error(where + ": frame rate " + std::to_string(clip.fps) + " is not finite and positive");
  }
  if (clip.path.size() > detail::kDbMaxPath) throw database_error(where.substr(0, 40) + "...: path longer than 4096 bytes");
  if (words.size() != ranges.size() * words_) {
    throw database_error(where + ": " + std::to_string(ranges.size()) + " segments need " +
                         std::to_string(ranges.size() * words_) + " signature words, got " +
                         std::to_string(words.size()));
  }
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const FrameRange& r = ranges[i];
    if (r.first > r.last || r.last >= clip.frames) {
      throw database_error(where + ": segment " + std::to_string(i) + " has frames " + std::to_string(r.first) +
                           ".." + std::to_string(r.last) + ", outside the clip's " + std::to_string(clip.frames) +
                           " frames");
    }
    if ((words[i * words_ + words_ - 1] & ~last_word_mask_) != 0) {
      throw database_error(where + ": segment " + std::to_string(i) + " has signature bits set beyond bit " +
                           std::to_string(channels_ * bits_));
    }
  }
  constexpr std::size_t kMax = std::numeric_limits<std::uint32_t>::max();
  if (ranges.size() > kMax - size() || clips_.size() >= kMax) {
    throw database_error(where + ": the database would exceed 2^32 - 1 segments or clips");
  }
  unmap();  // copy-on-write (after validation: nothing changes when add_clip throws)
  const std::size_t from = size();
  const auto id = static_cast<std::uint32_t>(clips_.size());
  clip_first_.push_back(static_cast<std::uint32_t>(from));
  clips_.push_back(std::move(clip));
  ranges_.insert(ranges_.end(), ranges.begin(), ranges.end());
  append_signatures(words, ranges.size());
  index_new_segments(from);
  return id;
}

inline void MotionDatabase::unmap() {
  if (!map_) return;
  // Owned storage holds only checked ranges: a mapped file's are checked before they are copied
  // (O(n), as the copy), and a bad one throws format_error and leaves this database mapped.
  check_mapped_ranges();
  const std::shared_ptr<const detail::DbMapping> m = std::move(map_);
  sigs_.assign(m->sigs.begin(), m->sigs.end());
  ranges_.assign(m->ranges.begin(), m->ranges.end());
  lookup_.assign(m->lookup.begin(), m->lookup.end());
  runs_.clear();  // a mapped lookup table is one run
}

inline void MotionDatabase::append_signatures(std::span<const std::uint32_t> words, std::size_t count) {
  constexpr std::size_t L = kBlock;
  const std::size_t from = size() - count;  // ranges_ already holds the new segments
  const std::size_t blocks = (size() + L - 1) / L;
  sigs_.resize(blocks * words_ * L, 0u);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t s = from + i;
    for (std::size_t w = 0; w < words_; ++w) sigs_[((s / L) * words_ + w) * L + s % L] = words[i * words_ + w];
  }
}

// The lookup table is a sequence of runs, each sorted by (words, id), with sizes that at least
// halve from one run to the next (a binary-counter / log-structured merge): new ids form a run,
// merged with its predecessor while that one is not more than twice as long. Each id is moved
// O(log n) times in total, and find_exact searches O(log n) runs.
inline void MotionDatabase::index_new_segments(std::size_t from) {
  const auto less = [this](std::uint32_t a, std::uint32_t b) {
    for (std::size_t w = 0; w < words_; ++w) {
      const std::uint32_t x = word(a, w);
      const std::uint32_t y = word(b, w);
      if (x != y) return x < y;
    }
    return a < b;
  };
  const std::size_t old = lookup_.size();
  if (size() == from) return;
  for (std::size_t s = from; s < size(); ++s) lookup_.push_back(static_cast<std::uint32_t>(s));
  std::sort(lookup_.begin() + static_cast<std::ptrdiff_t>(old), lookup_.end(), less);
  if (runs_.empty() && old > 0) runs_.push_back(0);  // an empty runs_ means one run, [0, n)
  runs_.push_back(static_cast<std::uint32_t>(old));
  // Merge while the previous run is at most twice as long as the last one.
  while (runs_.size() > 1) {
    const std::size_t last = runs_.back();
    const std::size_t prev = runs_[runs_.size() - 2];
    if (last - prev > 2 * (lookup_.size() - last)) break;
    std::inplace_merge(lookup_.begin() + static_cast<std::ptrdiff_t>(prev),
                       lookup_.begin() + static_cast<std::ptrdiff_t>(last), lookup_.end(), less);
    runs_.pop_back();
  }
}

inline void MotionDatabase::merge_lookup() {
  const auto less = [this](std::uint32_t a, std::uint32_t b) {
    for (std::size_t w = 0; w < words_; ++w) {
      const std::uint32_t x = word(a, w);
      const std::uint32_t y = word(b, w);
      if (x != y) return x < y;
    }
    return a < b;
  };
  while (runs_.size() > 1) {
    const std::size_t last = runs_.back();
    const std::size_t prev = runs_[runs_.size() - 2];
    std::inplace_merge(lookup_.begin() + static_cast<std::ptrdiff_t>(prev),
                       lookup_.begin() + static_cast<std::ptrdiff_t>(last), lookup_.end(), less);
    runs_.pop_back();
  }
  runs_.clear();  // one run: nothing to remember
}

inline std::vector<std::uint32_t> MotionDatabase::find_exact(std::span<const std::uint32_t> words) const {
  check_query(words, "find_exact");
  std::vector<std::uint32_t> q(words.begin(), words.end());
  q[words_ - 1] &= last_word_mask_;
  // -1, 0, 1: segment id compared with the query by words only.
  const std::size_t n = size();
  const auto cmp = [&](std::uint32_t id) {
    // A mapped lookup table is not checked at open (see "Trust" in database.hpp): refuse an id
    // out of range rather than read past the signatures. (Its order is not checked either: a
    // table that is not sorted can only make this search miss matches.) Never true otherwise.
    if (id >= n) {
      throw format_error("<mapped database>", "the lookup table holds segment id " + std::to_string(id) +
                                                  " but the database has " + std::to_string(n) +
                                                  " segments (the file is corrupted)");
    }
    for (std::size_t w = 0; w < words_; ++w) {
      const std::uint32_t x = word(id, w);
      if (x != q[w]) return x < q[w] ? -1 : 1;
    }
    return 0;
  };
  std::vector<std::uint32_t> out;
  const std::span<const std::uint32_t> lookup = lookup_span();
  const std::size_t run_count = runs_.empty() ? 1 : runs_.size();
  for (std::size_t r = 0; r < run_count; ++r) {
    const auto begin = lookup.begin() + static_cast<std::ptrdiff_t>(runs_.empty() ? 0 : runs_[r]);
    const auto end = r + 1 < run_count ? lookup.begin() + static_cast<std::ptrdiff_t>(runs_[r + 1]) : lookup.end();
    auto it = std::partition_point(begin, end, [&](std::uint32_t id) { return cmp(id) < 0; });
    for (; it != end && cmp(*it) == 0; ++it) out.push_back(*it);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// ---- memory -------------------------------------------------------------------------------

inline std::size_t MotionDatabase::segment_memory_bytes() const noexcept {
  return sigs_.capacity() * sizeof(std::uint32_t) + ranges_.capacity() * sizeof(FrameRange) +
         lookup_.capacity() * sizeof(std::uint32_t) + runs_.capacity() * sizeof(std::uint32_t);
}

inline std::size_t MotionDatabase::clip_table_bytes() const noexcept {
  std::size_t n = clips_.capacity() * sizeof(ClipInfo) + clip_first_.capacity() * sizeof(std::uint32_t);
  for (const ClipInfo& c : clips_) {
    // Short paths live inside the string object (small-string optimization).
    if (c.path.capacity() > 15) n += c.path.capacity() + 1;
  }
  return n;
}

inline std::size_t MotionDatabase::memory_bytes() const noexcept {
  std::size_t n = sizeof(*this) + segment_memory_bytes() + clip_table_bytes();
  n += channel_names_.capacity() * sizeof(std::string);
  for (const std::string& s : channel_names_) n += s.capacity() > 15 ? s.capacity() + 1 : 0;
  n += model_.layout.capacity() > 15 ? model_.layout.capacity() + 1 : 0;
  n += model_.features.capacity() > 15 ? model_.features.capacity() + 1 : 0;
  return n;
}

inline void MotionDatabase::shrink_to_fit() {
  unmap();
  merge_lookup();
  runs_.shrink_to_fit();
  sigs_.shrink_to_fit();
  ranges_.shrink_to_fit();
  lookup_.shrink_to_fit();
  clips_.shrink_to_fit();
  clip_first_.shrink_to_fit();
}

inline void MotionDatabase::reserve(std::size_t segments, std::size_t clips) {
  unmap();
  const std::size_t n = size() + segments;
  sigs_.reserve((n + kBlock - 1) / kBlock * kBlock * words_);
  ranges_.reserve(n);
  lookup_.reserve(n);
  clips_.reserve(clips_.size() + clips);
  clip_first_.reserve(clip_first_.size() + clips);
}

inline bool operator==(const MotionDatabase& a, const MotionDatabase& b) noexcept {
  return a.channels_ == b.channels_ && a.bits_ == b.bits_ && a.channel_names_ == b.channel_names_ &&
         a.model_ == b.model_ && a.clips_ == b.clips_ && a.clip_first_ == b.clip_first_ &&
         std::ranges::equal(a.range_span(), b.range_span()) && std::ranges::equal(a.sig_span(), b.sig_span());
}

// ---- queries ------------------------------------------------------------------------------

inline std::vector<std::uint32_t> MotionDatabase::word_mask(std::uint64_t channel_mask) const {
  std::vector<std::uint32_t> m(words_, 0u);
  for (std::size_t c = 0; c < channels_; ++c) {
    if (((channel_mask >> c) & 1u) == 0) continue;
    for (std::size_t j = 0; j < bits_; ++j) {
      const std::size_t pos = c * bits_ + j;
      m[pos / 32] |= std::uint32_t{1} << (pos % 32);
    }
  }
  return m;
}

inline std::vector<Neighbor> MotionDatabase::query_impl(const std::uint32_t* q, std::size_t k, bool is_radius,
                                                        double radius, const QueryOptions& opts) const {
  constexpr std::size_t L = kBlock;
  const std::size_t n = size();
  if (is_radius && std::isnan(radius)) throw database_error("MotionDatabase::radius: radius is NaN");
  if (!opts.weights.empty()) {
    if (opts.weights.size() != channels_) {
      throw database_error("MotionDatabase: " + std::to_string(opts.weights.size()) + " weights for " +
                           std::to_string(channels_) + " channels");
    }
    for (std::size_t c = 0; c < channels_; ++c) {
      if (!std::isfinite(opts.weights[c]) || opts.weights[c] < 0.0) {
        throw database_error("MotionDatabase: weight " + std::to_string(c) + " is not finite and non-negative");
      }
    }
  }
  if (n == 0 || (!is_radius && k == 0) || (is_radius && radius < 0.0)) return {};
  const std::vector<std::uint32_t> mask = word_mask(opts.channel_mask);
  const std::uint32_t* sigs = sig_span().data();
  const std::size_t W = words_;

  if (opts.weights.empty()) {
    const std::size_t max_d = channels_ * bits_;
    if (!is_radius && k <= detail::kDbSmallK) {
      std::array<std::uint32_t, detail::kDbSmallK> best_d{};
      std::array<std::uint32_t, detail::kDbSmallK> best_id{};
      std::size_t count = 0;
      detail::dispatch_words(W, [&]<std::size_t Words>() {
        detail::scan_knn_small<Words>(sigs, n, W, q, mask.data(), k, best_d.data(), best_id.data(), count);
      });
      std::vector<Neighbor> out(count);
      for (std::size_t i = 0; i < count; ++i) out[i] = {best_id[i], static_cast<double>(best_d[i])};
      return out;
    }
    // Counting selection over all distances.
    std::vector<std::uint32_t> dist(n);
    detail::dispatch_words(W, [&]<std::size_t Words>() {
      detail::scan_all<Words>(sigs, n, W, q, mask.data(), dist.data());
    });
    std::size_t threshold = 0;  // keep distances < threshold, plus the first ones == threshold
    std::size_t take_at_threshold = 0;
    if (is_radius) {
      threshold = radius >= static_cast<double>(max_d) ? max_d + 1 : static_cast<std::size_t>(std::floor(radius)) + 1;
    } else {
      std::vector<std::size_t> hist(max_d + 1, 0);
      for (const std::uint32_t d : dist) ++hist[d];
      std::size_t below = 0;
      threshold = max_d + 1;
      for (std::size_t d = 0; d <= max_d; ++d) {
        if (below + hist[d] >= k) {
          threshold = d;
          take_at_threshold = k - below;
          break;
        }
        below += hist[d];
      }
    }
    std::vector<std::uint32_t> ids;
    ids.reserve(is_radius ? 0 : (std::min)(k, n));
    for (std::size_t i = 0; i < n; ++i) {
      if (dist[i] < threshold) {
        ids.push_back(static_cast<std::uint32_t>(i));
      } else if (dist[i] == threshold && take_at_threshold > 0) {
        ids.push_back(static_cast<std::uint32_t>(i));
        --take_at_threshold;
      }
    }
    return detail::counting_order(ids, dist.data(), max_d);
  }

  // Weighted (eq. 5): per channel an integer Hamming distance, then weights[c] * HD_c summed in
  // channel order. When channels are whole 32-bit words (bits % 32 == 0) each channel is a run of
  // whole words; otherwise each channel reads the words it overlaps through per-word masks.
  struct ChannelPlan {
    std::size_t begin, end;  // words
    double weight;
    std::array<std::uint32_t, 3> masks;  // a channel of <= 64 bits overlaps at most 3 words
  };
  std::vector<ChannelPlan> plan;
  for (std::size_t c = 0; c < channels_; ++c) {
    if (((opts.channel_mask >> c) & 1u) == 0) continue;
    const std::size_t first = c * bits_;
    const std::size_t last = first + bits_ - 1;
    ChannelPlan p{first / 32, last / 32 + 1, opts.weights[c], {0u, 0u, 0u}};
    for (std::size_t pos = first; pos <= last; ++pos) p.masks[pos / 32 - p.begin] |= std::uint32_t{1} << (pos % 32);
    plan.push_back(p);
  }
  const bool aligned = bits_ % 32 == 0;
  alignas(64) double dd[L];
  alignas(64) std::uint32_t hd[L];
  const auto block_weighted = [&](std::size_t b) {
    const std::uint32_t* block = sigs + b * W * L;
    for (std::size_t l = 0; l < L; ++l) dd[l] = 0.0;
    for (const ChannelPlan& p : plan) {
      for (std::size_t l = 0; l < L; ++l) hd[l] = 0;
      for (std::size_t w = p.begin; w < p.end; ++w) {
        const std::uint32_t qw = q[w];
        const std::uint32_t mw = aligned ? 0xffffffffu : p.masks[w - p.begin];
        const std::uint32_t* x = block + w * L;
        for (std::size_t l = 0; l < L; ++l) hd[l] += static_cast<std::uint32_t>(std::popcount((x[l] ^ qw) & mw));
      }
      for (std::size_t l = 0; l < L; ++l) dd[l] += p.weight * static_cast<double>(hd[l]);
    }
  };
  const std::size_t blocks = (n + L - 1) / L;
  std::vector<Neighbor> out;
  if (is_radius) {
    for (std::size_t b = 0; b < blocks; ++b) {
      block_weighted(b);
      const std::size_t lanes = (std::min)(L, n - b * L);
      for (std::size_t l = 0; l < lanes; ++l) {
        if (dd[l] <= radius) out.push_back({static_cast<std::uint32_t>(b * L + l), dd[l]});
      }
    }
    std::sort(out.begin(), out.end(), neighbor_less);
    return out;
  }
  // A max-heap (by result order) of the best k so far; a candidate enters only with a distance
  // strictly below the worst kept one, because its id is larger than every kept id.
  const std::size_t keep = (std::min)(k, n);
  out.reserve(keep);
  for (std::size_t b = 0; b < blocks; ++b) {
    block_weighted(b);
    const std::size_t lanes = (std::min)(L, n - b * L);
    for (std::size_t l = 0; l < lanes; ++l) {
      const Neighbor nb{static_cast<std::uint32_t>(b * L + l), dd[l]};
      if (out.size() < keep) {
        out.push_back(nb);
        std::push_heap(out.begin(), out.end(), neighbor_less);
      } else if (nb.distance < out.front().distance) {
        std::pop_heap(out.begin(), out.end(), neighbor_less);
        out.back() = nb;
        std::push_heap(out.begin(), out.end(), neighbor_less);
      }
    }
  }
  std::sort_heap(out.begin(), out.end(), neighbor_less);
  return out;
}

inline std::vector<Neighbor> MotionDatabase::knn(std::span<const std::uint32_t> query, std::size_t k,
                                                 const QueryOptions& opts) const {
  check_query(query, "knn");
  std::array<std::uint32_t, 8> small{};
  std::vector<std::uint32_t> big;
  std::uint32_t* q = small.data();
  if (words_ > small.size()) {
    big.resize(words_);
    q = big.data();
  }
  std::copy(query.begin(), query.end(), q);
  q[words_ - 1] &= last_word_mask_;
  return query_impl(q, k, false, 0.0, opts);
}

inline std::vector<Neighbor> MotionDatabase::radius(std::span<const std::uint32_t> query, double r,
                                                    const QueryOptions& opts) const {
  check_query(query, "radius");
  std::vector<std::uint32_t> q(query.begin(), query.end());
  q[words_ - 1] &= last_word_mask_;
  return query_impl(q.data(), 0, true, r, opts);
}

inline std::vector<std::vector<Neighbor>> MotionDatabase::knn_batch(std::span<const std::uint32_t> queries,
                                                                    std::size_t k, const QueryOptions& opts,
                                                                    unsigned threads, BatchStats* stats) const {
  if (queries.size() % words_ != 0) {
    throw database_error("MotionDatabase::knn_batch: " + std::to_string(queries.size()) +
                         " query words is not a multiple of " + std::to_string(words_));
  }
  const std::size_t nq = queries.size() / words_;
  std::vector<std::vector<Neighbor>> out(nq);
  if (nq == 0) {
    if (stats != nullptr) stats->threads_used = 0;
    return out;
  }
  // Validate the options once, here, so that workers cannot throw for them.
  (void)knn(queries.first(words_), 0, opts);
  if (threads == 0) threads = (std::max)(1u, std::thread::hardware_concurrency());
  const std::size_t t_count = (std::min)(static_cast<std::size_t>(threads), nq);
  std::vector<std::thread::id> worker_ids(t_count);
  std::vector<std::exception_ptr> errors(t_count);
  const bool tiled = opts.weights.empty() && k > 0 && k <= detail::kDbSmallK;
  const std::vector<std::uint32_t> mask = word_mask(opts.channel_mask);
  const auto work = [&](std::size_t t) {
    try {
      worker_ids[t] = std::this_thread::get_id();
      const std::size_t begin = nq * t / t_count;
      const std::size_t end = nq * (t + 1) / t_count;
      if (!tiled) {
        for (std::size_t i = begin; i < end; ++i) out[i] = knn(queries.subspan(i * words_, words_), k, opts);
        return;
      }
      // Small unweighted k: scan the database in tiles that stay in cache and run every query of
      // this worker over a tile before moving on; each query keeps its best-k state across tiles.
      // Same results as knn(): the tiles are visited in id order.
      const std::size_t m = end - begin;
      std::vector<std::uint32_t> q(m * words_);
      for (std::size_t i = 0; i < m; ++i) {
        std::copy_n(queries.begin() + static_cast<std::ptrdiff_t>((begin + i) * words_), words_, q.begin() + static_cast<std::ptrdiff_t>(i * words_));
        q[i * words_ + words_ - 1] &= last_word_mask_;
      }
      std::vector<std::uint32_t> best_d(m * k), best_id(m * k);
      std::vector<std::size_t> count(m, 0);
      constexpr std::size_t kTileSegments = 4096;  // 80 KiB of 160-bit signatures
      const std::size_t n = size();
      detail::dispatch_words(words_, [&]<std::size_t Words>() {
        for (std::size_t tile = 0; tile < n; tile += kTileSegments) {
          const std::size_t tn = (std::min)(kTileSegments, n - tile);
          const std::uint32_t* base = sig_span().data() + tile * words_;  // tile is a multiple of 16
          for (std::size_t i = 0; i < m; ++i) {
            detail::scan_knn_small<Words>(base, tn, words_, q.data() + i * words_, mask.data(), k,
                                          best_d.data() + i * k, best_id.data() + i * k, count[i], tile);
          }
        }
      });
      for (std::size_t i = 0; i < m; ++i) {
        std::vector<Neighbor>& r = out[begin + i];
        r.resize(count[i]);
        for (std::size_t j = 0; j < count[i]; ++j) r[j] = {best_id[i * k + j], static_cast<double>(best_d[i * k + j])};
      }
    } catch (...) {
      errors[t] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(t_count - 1);
  for (std::size_t t = 1; t < t_count; ++t) pool.emplace_back(work, t);
  work(0);
  for (std::thread& th : pool) th.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  if (stats != nullptr) {
    std::sort(worker_ids.begin(), worker_ids.end());
    stats->threads_used =
        static_cast<std::size_t>(std::unique(worker_ids.begin(), worker_ids.end()) - worker_ids.begin());
  }
  return out;
}

inline std::vector<std::uint32_t> MotionDatabase::channel_distances(std::span<const std::uint32_t> query,
                                                                    std::size_t id) const {
  check_query(query, "channel_distances");
  check_id(id, "channel_distances");
  std::vector<std::uint32_t> out(channels_, 0u);
  for (std::size_t c = 0; c < channels_; ++c) {
    for (std::size_t j = 0; j < bits_; ++j) {
      const std::size_t pos = c * bits_ + j;
      out[c] += ((word(id, pos / 32) ^ query[pos / 32]) >> (pos % 32)) & 1u;
    }
  }
  return out;
}

// ---- files --------------------------------------------------------------------------------

namespace detail {

inline constexpr std::size_t kDbV2HeaderSize = 128;
inline constexpr std::size_t kDbV2SectionCount = 4;
inline constexpr std::size_t kDbAlign = 64;
inline constexpr std::array<const char*, kDbV2SectionCount> kDbV2SectionNames = {"metadata", "signatures",
                                                                                 "frame ranges", "lookup"};
static_assert(sizeof(FrameRange) == 8 && alignof(FrameRange) == 4, "frame ranges are stored as two u32");

inline constexpr std::uint64_t db_align(std::uint64_t x) noexcept { return (x + kDbAlign - 1) / kDbAlign * kDbAlign; }

// Appends u32 values little-endian (one copy on little-endian hosts).
inline void db_put_u32s(std::string& out, const std::uint32_t* v, std::size_t n) {
  if constexpr (std::endian::native == std::endian::little) {
    if (n != 0) out.append(reinterpret_cast<const char*>(v), n * 4);
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t b = 0; b < 4; ++b) out.push_back(static_cast<char>(static_cast<std::uint8_t>(v[i] >> (8 * b))));
    }
  }
}

inline std::uint32_t db_get_u32(const char* p) noexcept {
  std::uint32_t v = 0;
  for (std::size_t b = 0; b < 4; ++b) v |= static_cast<std::uint32_t>(static_cast<std::uint8_t>(p[b])) << (8 * b);
  return v;
}

// The checks of read_file_header (io/binary.hpp), with the checksum optional (a mapped open
// does not read the file to verify it). Returns the version (1 or 2).
inline std::uint32_t read_db_header(BinaryReader& r, std::string_view bytes, bool verify_checksum) {
  const std::string_view magic = kDatabaseMagic;
  if (bytes.size() < magic.size() && magic.substr(0, bytes.size()) == bytes) (void)r.bytes(magic.size(), "magic");
  if (bytes.substr(0, magic.size()) != magic) {
    r.fail(0, "not a deepsig database file (the first 8 bytes are not \"" + std::string(magic) + "\")");
  }
  (void)r.bytes(magic.size(), "magic");
  const std::uint32_t version = r.u32("format version");
  if (version != 1 && version != kDatabaseFormatVersion) {
    r.fail(8, "unsupported database format version " + std::to_string(version) +
                  " (this build reads versions 1 and " + std::to_string(kDatabaseFormatVersion) + ")");
  }
  const std::uint64_t stated_size = r.u64("file size");
  if (stated_size != bytes.size()) {
    r.fail(12, std::string(stated_size > bytes.size() ? "truncated: " : "trailing data: ") + "the file has " +
                   std::to_string(bytes.size()) + " bytes, its header says " + std::to_string(stated_size));
  }
  const std::uint32_t stored_crc = r.u32("checksum");
  if (verify_checksum) {
    const std::uint32_t actual_crc = crc32(bytes.substr(kFileHeaderSize));
    if (stored_crc != actual_crc) {
      r.fail(20, "checksum mismatch: stored " + hex32(stored_crc) + ", computed " + hex32(actual_crc) +
                     " (the file is corrupted)");
    }
  }
  const std::size_t at = r.position();
  const std::uint32_t flags = r.u32("flags");
  if (flags != 0) r.fail(at, "unknown flags " + hex32(flags));
  return version;
}

// Where the sections of a version-2 file are (validated against the file size).
struct DbV2Layout {
  std::array<std::uint64_t, kDbV2SectionCount> offset{};
  std::array<std::uint64_t, kDbV2SectionCount> size{};
};

// The parts of reading and writing that need the database's internals.
struct DbFileAccess {
  // Channel names, model descriptor and clip table, from r (shared by both versions). For
  // version 1 the clip count is read here (`clip_count` empty); version 2 gives it from the
  // header. Sets db.clips_, clip_first_ and returns the database; `total` gets the sum of the
  // clips' segment counts, `per_clip` each count.
  static MotionDatabase read_metadata(BinaryReader& r, std::size_t at, std::uint32_t channels, std::uint32_t bits,
                                      const std::uint32_t* clip_count_v2, std::uint64_t& total,
                                      std::vector<std::uint32_t>& per_clip) {
    if (channels == 0 || channels > kDbMaxChannels || bits == 0 || bits > kDbMaxBits) {
      r.fail(at, "signature shape " + std::to_string(channels) + " channels x " + std::to_string(bits) +
                     " bits is outside 1..64 x 1..64");
    }
    r.require(channels, 4, "channel names");
    std::vector<std::string> names;
    names.reserve(channels);
    for (std::uint32_t c = 0; c < channels; ++c) names.emplace_back(r.string(kDbMaxName, "channel name"));
    MotionDatabase db(channels, bits, std::move(names));
    DatabaseModelInfo model;
    model.layout = std::string(r.string(kDbMaxName, "model layout"));
    model.features = std::string(r.string(kDbMaxFeatures, "model features"));
    model.model_checksum = r.u32("model checksum");
    db.model_ = std::move(model);
    // A clip record is at least 20 bytes (empty path).
    std::size_t clip_count = 0;
    if (clip_count_v2 == nullptr) {
      clip_count = r.count(20, std::numeric_limits<std::uint32_t>::max(), "clip count");
    } else {
      clip_count = *clip_count_v2;
      r.require(clip_count, 20, "clips");
    }
    db.clips_.reserve(clip_count);
    db.clip_first_.reserve(clip_count);
    total = 0;
    per_clip.clear();
    per_clip.reserve(clip_count);
    for (std::size_t c = 0; c < clip_count; ++c) {
      ClipInfo clip;
      clip.path = std::string(r.string(kDbMaxPath, "clip path"));
      at = r.position();
      clip.fps = r.f64("clip frame rate");
      if (!std::isfinite(clip.fps) || !(clip.fps > 0.0)) {
        r.fail(at, "clip " + std::to_string(c) + " has a frame rate that is not finite and positive");
      }
      clip.frames = r.u32("clip frames");
      at = r.position();
      const std::uint32_t segs = r.u32("clip segment count");
      db.clip_first_.push_back(static_cast<std::uint32_t>(total));
      total += segs;
      if (total > std::numeric_limits<std::uint32_t>::max()) r.fail(at, "the clips hold more than 2^32 - 1 segments");
      per_clip.push_back(segs);
      db.clips_.push_back(std::move(clip));
    }
    return db;
  }

  // "segment 4 has frames 5..15, outside clip 2's 15 frames": the one message for a bad frame
  // range, from the full load, the mapped segment() and the mapped copy-on-write alike.
  static std::string range_message(const MotionDatabase& db, std::size_t s, std::size_t c, const FrameRange& fr) {
    std::string m = "segment ";
    m.append(std::to_string(s)).append(" has frames ").append(std::to_string(fr.first)).append("..");
    m.append(std::to_string(fr.last)).append(", outside clip ").append(std::to_string(c)).append("'s ");
    m.append(std::to_string(db.clips_[c].frames)).append(" frames");
    return m;
  }

  static void check_range(const BinaryReader& r, std::size_t at, const MotionDatabase& db, std::size_t s,
                          std::size_t c, const FrameRange& fr) {
    if (fr.first > fr.last || fr.last >= db.clips_[c].frames) r.fail(at, range_message(db, s, c, fr));
  }

  // The version-2 frame ranges section, n x { u32 first, u32 last } at byte `at` of the file
  // (`ranges` points there), against the clip table already in `db`: every segment's range is
  // first <= last < its clip's frames, else format_error naming the first bad segment (as
  // check_range). Shared by the full load and the checks of a mapped database, so all say the
  // same thing. A segment's clip is not stored per segment (it follows from the clip table's
  // counts, whose sum read_v2_frame has checked against n), so there is no clip id to check.
  // O(n), reads 8n bytes, allocates nothing; branch-free within a clip until a bad range shows.
  static void check_ranges(const BinaryReader& r, const char* ranges, std::size_t at, const MotionDatabase& db,
                           std::size_t n) {
    std::size_t s = 0;
    for (std::size_t c = 0; c < db.clips_.size(); ++c) {
      const std::size_t end = c + 1 < db.clips_.size() ? db.clip_first_[c + 1] : n;
      const std::uint32_t frames = db.clips_[c].frames;
      std::uint32_t bad = 0;
      for (std::size_t i = s; i < end; ++i) {
        const std::uint32_t first = db_get_u32(ranges + 8 * i);
        const std::uint32_t last = db_get_u32(ranges + 8 * i + 4);
        bad |= static_cast<std::uint32_t>(first > last) | static_cast<std::uint32_t>(last >= frames);
      }
      for (; bad != 0 && s < end; ++s) {
        check_range(r, at + 8 * s, db, s, c, {db_get_u32(ranges + 8 * s), db_get_u32(ranges + 8 * s + 4)});
      }
      s = end;
    }
  }

  static MotionDatabase parse_v1(BinaryReader& r) {
    const std::size_t at0 = r.position();
    const std::uint32_t channels = r.u32("channel count");
    const std::uint32_t bits = r.u32("bits per channel");
    std::uint64_t total = 0;
    std::vector<std::uint32_t> per_clip;
    MotionDatabase db = read_metadata(r, at0, channels, bits, nullptr, total, per_clip);
    const std::size_t W = db.words_;
    std::size_t at = r.position();
    const std::size_t n = r.u32("segment count");
    if (n != total) {
      r.fail(at, "segment count " + std::to_string(n) + " differs from the clips' total " + std::to_string(total));
    }
    r.require(n, 8 + 4 * W, "segments");
    db.ranges_.resize(n);
    std::size_t s = 0;
    for (std::size_t c = 0; c < per_clip.size(); ++c) {
      for (std::uint32_t j = 0; j < per_clip[c]; ++j, ++s) {
        FrameRange fr;
        fr.first = r.u32("first frame");
        fr.last = r.u32("last frame");
        check_range(r, r.position() - 8, db, s, c, fr);
        db.ranges_[s] = fr;
      }
    }
    constexpr std::size_t L = MotionDatabase::kBlock;
    db.sigs_.assign((n + L - 1) / L * L * W, 0u);
    for (s = 0; s < n; ++s) {
      for (std::size_t w = 0; w < W; ++w) {
        at = r.position();
        const std::uint32_t v = r.u32("signature word");
        if (w + 1 == W && (v & ~db.last_word_mask_) != 0) {
          r.fail(at, "segment " + std::to_string(s) + " has signature bits set beyond bit " +
                         std::to_string(std::size_t{channels} * bits));
        }
        db.sigs_[((s / L) * W + w) * L + s % L] = v;
      }
    }
    r.expect_end("the last signature");
    db.lookup_.reserve(n);
    db.index_new_segments(0);
    db.shrink_to_fit();
    return db;
  }

  // The version-2 header after the flags, the metadata section and every section bound and
  // padding byte: O(clips + W), nothing per segment. `bytes` is the whole file, `r` positioned
  // after the flags. Returns the database with its metadata and clip table; `layout` gets the
  // sections.
  static MotionDatabase read_v2_frame(BinaryReader& r, std::string_view bytes, DbV2Layout& layout) {
    const std::size_t at0 = r.position();
    const std::uint32_t channels = r.u32("channel count");
    const std::uint32_t bits = r.u32("bits per channel");
    const std::uint32_t clips = r.u32("clip count");
    const std::uint32_t n = r.u32("segment count");
    std::size_t at = r.position();
    const std::uint32_t sections = r.u32("section count");
    if (sections != kDbV2SectionCount) {
      r.fail(at, "section count " + std::to_string(sections) + ", expected " + std::to_string(kDbV2SectionCount));
    }
    for (std::size_t i = 0; i < kDbV2SectionCount; ++i) {
      layout.offset[i] = r.u64("section offset");
      layout.size[i] = r.u64("section size");
    }
    at = r.position();
    const std::string_view pad = r.bytes(kDbV2HeaderSize - r.position(), "header padding");
    if (pad.find_first_not_of('\0') != std::string_view::npos) r.fail(at, "nonzero header padding");
    if (channels == 0 || channels > kDbMaxChannels || bits == 0 || bits > kDbMaxBits) {
      r.fail(at0, "signature shape " + std::to_string(channels) + " channels x " + std::to_string(bits) +
                      " bits is outside 1..64 x 1..64");
    }
    // The section table: fixed order, each at the 64-byte aligned end of the previous one, of
    // the size the counts imply (the metadata's is its own), inside the file, and the file ends
    // at the aligned end of the last one. All arithmetic in u64 on values bounded by the file
    // size or by 2^32 * 16 * 128 * 4, so nothing overflows.
    const std::uint64_t file_size = bytes.size();
    const std::uint64_t W = (std::uint64_t{channels} * bits + 31) / 32;
    const std::uint64_t L = MotionDatabase::kBlock;
    const std::array<std::uint64_t, kDbV2SectionCount> expected_size = {
        layout.size[0], (std::uint64_t{n} + L - 1) / L * L * W * 4, std::uint64_t{n} * 8, std::uint64_t{n} * 4};
    std::uint64_t expected_offset = kDbV2HeaderSize;
    for (std::size_t i = 0; i < kDbV2SectionCount; ++i) {
      const std::size_t entry = 48 + 16 * i;
      const std::string name = std::string("the ") + kDbV2SectionNames[i] + " section";
      if (layout.offset[i] != expected_offset) {
        r.fail(entry, name + " is at offset " + std::to_string(layout.offset[i]) + ", expected " +
                          std::to_string(expected_offset));
      }
      if (layout.size[i] != expected_size[i]) {
        r.fail(entry + 8, name + " has " + std::to_string(layout.size[i]) + " bytes, expected " +
                              std::to_string(expected_size[i]) + " for " + std::to_string(n) + " segments");
      }
      if (layout.offset[i] > file_size || layout.size[i] > file_size - layout.offset[i]) {
        r.fail(entry, "truncated: " + name + " (" + std::to_string(layout.size[i]) + " bytes at offset " +
                          std::to_string(layout.offset[i]) + ") ends past the end of the file (" +
                          std::to_string(file_size) + " bytes)");
      }
      expected_offset = db_align(layout.offset[i] + layout.size[i]);
    }
    if (expected_offset != file_size) {
      r.fail(12, "the file has " + std::to_string(file_size) + " bytes, its sections end at " +
                     std::to_string(expected_offset));
    }
    // Zero padding between the sections and at the end (each gap < 64 bytes).
    for (std::size_t i = 0; i < kDbV2SectionCount; ++i) {
      const std::uint64_t end = layout.offset[i] + layout.size[i];
      const std::uint64_t next = i + 1 < kDbV2SectionCount ? layout.offset[i + 1] : file_size;
      const std::string_view gap = bytes.substr(static_cast<std::size_t>(end), static_cast<std::size_t>(next - end));
      const std::size_t bad = gap.find_first_not_of('\0');
      if (bad != std::string_view::npos) {
        r.fail(static_cast<std::size_t>(end) + bad,
               std::string("nonzero padding after the ") + kDbV2SectionNames[i] + " section");
      }
    }
    // The metadata section, read as hostile, must be consumed exactly.
    BinaryReader m(bytes.substr(0, static_cast<std::size_t>(layout.offset[0] + layout.size[0])), r.file());
    (void)m.bytes(kDbV2HeaderSize, "header");
    std::uint64_t total = 0;
    std::vector<std::uint32_t> per_clip;
    MotionDatabase db = read_metadata(m, at0, channels, bits, &clips, total, per_clip);
    if (total != n) {
      r.fail(40, "segment count " + std::to_string(n) + " differs from the clips' total " + std::to_string(total));
    }
    m.expect_end("the clip table (the metadata section is longer than its content)");
    // The padding lanes of the last signature block are zero (at most 16 x 128 words).
    if (n % L != 0) {
      const std::uint64_t block = layout.offset[1] + (std::uint64_t{n} / L) * L * W * 4;
      for (std::uint64_t w = 0; w < W; ++w) {
        for (std::uint64_t l = n % L; l < L; ++l) {
          const std::uint64_t pos = block + (w * L + l) * 4;
          if (db_get_u32(bytes.data() + pos) != 0) {
            r.fail(static_cast<std::size_t>(pos), "nonzero signature padding after the last segment");
          }
        }
      }
    }
    return db;
  }

  // A version-2 file read in full: every per-segment check, into owned storage.
  static MotionDatabase parse_v2(BinaryReader& r, std::string_view bytes) {
    DbV2Layout layout;
    MotionDatabase db = read_v2_frame(r, bytes, layout);
    const std::size_t W = db.words_;
    constexpr std::size_t L = MotionDatabase::kBlock;
    const auto n = static_cast<std::size_t>(layout.size[2] / 8);
    const char* sig_bytes = bytes.data() + layout.offset[1];
    const std::size_t sig_words = static_cast<std::size_t>(layout.size[1] / 4);
    db.sigs_.resize(sig_words);
    if constexpr (std::endian::native == std::endian::little) {
      if (sig_words != 0) std::memcpy(db.sigs_.data(), sig_bytes, sig_words * 4);
    } else {
      for (std::size_t i = 0; i < sig_words; ++i) db.sigs_[i] = db_get_u32(sig_bytes + 4 * i);
    }
    for (std::size_t s = 0; s < n; ++s) {
      const std::size_t i = ((s / L) * W + W - 1) * L + s % L;
      if ((db.sigs_[i] & ~db.last_word_mask_) != 0) {
        r.fail(static_cast<std::size_t>(layout.offset[1]) + 4 * i,
               "segment " + std::to_string(s) + " has signature bits set beyond bit " +
                   std::to_string(db.channels_ * db.bits_));
      }
    }
    const char* range_bytes = bytes.data() + layout.offset[2];
    check_ranges(r, range_bytes, static_cast<std::size_t>(layout.offset[2]), db, n);
    db.ranges_.resize(n);
    for (std::size_t s = 0; s < n; ++s) db.ranges_[s] = {db_get_u32(range_bytes + 8 * s), db_get_u32(range_bytes + 8 * s + 4)};
    // The lookup table must be exactly the one the signatures imply: a permutation of 0..n-1,
    // strictly increasing by (words, id). O(n W), cheaper than rebuilding it by sorting.
    db.lookup_.resize(n);
    const char* lookup_bytes = bytes.data() + layout.offset[3];
    std::vector<bool> seen(n, false);
    const auto less = [&db](std::uint32_t a, std::uint32_t b) {
      for (std::size_t w = 0; w < db.words_; ++w) {
        const std::uint32_t x = db.word(a, w);
        const std::uint32_t y = db.word(b, w);
        if (x != y) return x < y;
      }
      return a < b;
    };
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t id = db_get_u32(lookup_bytes + 4 * i);
      const std::size_t at = static_cast<std::size_t>(layout.offset[3]) + 4 * i;
      if (id >= n || seen[id]) {
        r.fail(at, "the lookup table holds segment id " + std::to_string(id) +
                       (id >= n ? " out of range" : std::string(" twice")));
      }
      seen[id] = true;
      if (i > 0 && !less(db.lookup_[i - 1], id)) {
        r.fail(at, "the lookup table is not sorted by signature (entry " + std::to_string(i) + ")");
      }
      db.lookup_[i] = id;
    }
    db.runs_.clear();
    return db;
  }

  static MotionDatabase map_v2(MappedFile file, const std::string& name) {
    const std::string_view bytes = file.bytes();
    BinaryReader r(bytes, name);
    (void)read_db_header(r, bytes, false);
    DbV2Layout layout;
    MotionDatabase db = read_v2_frame(r, bytes, layout);
    // MappedFile's data is 64-byte aligned, the sections at 64-byte offsets: the spans are
    // aligned arrays of u32 (FrameRange is two u32, checked above).
    DEEPSIG_ASSERT(reinterpret_cast<std::uintptr_t>(file.data()) % kDbAlign == 0);
    auto m = std::make_shared<DbMapping>();
    m->file = std::move(file);  // the bytes stay where they are
    // The frame ranges are not read here (that would page in 8 bytes per segment, many times
    // the cost of the rest of the open): segment() checks each one on use, and unmap() and
    // serialize() check them all, with the full load's message (range_message), so the name and
    // the section's offset are kept for it.
    m->name = name;
    m->ranges_at = static_cast<std::size_t>(layout.offset[2]);
    const char* base = m->file.data();
    const auto n = static_cast<std::size_t>(layout.size[2] / 8);
    if (n != 0) {
      m->sigs = {reinterpret_cast<const std::uint32_t*>(base + layout.offset[1]),
                 static_cast<std::size_t>(layout.size[1] / 4)};
      m->ranges = {reinterpret_cast<const FrameRange*>(base + layout.offset[2]), n};
      m->lookup = {reinterpret_cast<const std::uint32_t*>(base + layout.offset[3]), n};
    }
    db.map_ = std::move(m);
    return db;
  }

  static std::string serialize(const MotionDatabase& db) {
    db.check_mapped_ranges();  // never write a frame range the full load would reject
    const std::size_t n = db.size();
    const std::size_t W = db.words_;
    BinaryWriter meta;
    for (const std::string& name : db.channel_names_) meta.put_string(name);
    meta.put_string(db.model_.layout);
    meta.put_string(db.model_.features);
    meta.put_u32(db.model_.model_checksum);
    for (std::size_t c = 0; c < db.clips_.size(); ++c) {
      const ClipInfo& clip = db.clips_[c];
      meta.put_string(clip.path);
      meta.put_f64(clip.fps);
      meta.put_u32(clip.frames);
      meta.put_u32(db.clip_segments(c).second);
    }
    const std::string meta_bytes = meta.take();
    DbV2Layout layout;
    constexpr std::size_t L = MotionDatabase::kBlock;
    layout.size = {meta_bytes.size(), (n + L - 1) / L * L * W * 4, n * 8, n * 4};
    std::uint64_t at = kDbV2HeaderSize;
    for (std::size_t i = 0; i < kDbV2SectionCount; ++i) {
      layout.offset[i] = at;
      at = db_align(at + layout.size[i]);
    }
    BinaryWriter w;
    put_file_header(w, kDatabaseMagic, kDatabaseFormatVersion);
    w.put_u32(static_cast<std::uint32_t>(db.channels_));
    w.put_u32(static_cast<std::uint32_t>(db.bits_));
    w.put_u32(static_cast<std::uint32_t>(db.clips_.size()));
    w.put_u32(static_cast<std::uint32_t>(n));
    w.put_u32(static_cast<std::uint32_t>(kDbV2SectionCount));
    for (std::size_t i = 0; i < kDbV2SectionCount; ++i) {
      w.put_u64(layout.offset[i]);
      w.put_u64(layout.size[i]);
    }
    std::string bytes = w.take();
    bytes.reserve(static_cast<std::size_t>(at));
    const auto pad = [&bytes] { bytes.resize(static_cast<std::size_t>(db_align(bytes.size())), '\0'); };
    pad();
    bytes.append(meta_bytes);
    pad();
    const std::span<const std::uint32_t> sigs = db.sig_span();
    DEEPSIG_ASSERT(sigs.size() * 4 == layout.size[1]);
    db_put_u32s(bytes, sigs.data(), sigs.size());
    pad();
    for (const FrameRange& fr : db.range_span()) {
      const std::array<std::uint32_t, 2> v = {fr.first, fr.last};
      db_put_u32s(bytes, v.data(), 2);
    }
    pad();
    // One sorted run: merge the runs of an incrementally built table into a copy.
    if (db.runs_.size() <= 1) {
      const std::span<const std::uint32_t> lookup = db.lookup_span();
      db_put_u32s(bytes, lookup.data(), lookup.size());
    } else {
      std::vector<std::uint32_t> lookup(db.lookup_);
      const auto less = [&db](std::uint32_t a, std::uint32_t b) {
        for (std::size_t w2 = 0; w2 < db.words_; ++w2) {
          const std::uint32_t x = db.word(a, w2);
          const std::uint32_t y = db.word(b, w2);
          if (x != y) return x < y;
        }
        return a < b;
      };
      std::vector<std::uint32_t> runs(db.runs_);
      while (runs.size() > 1) {
        const std::size_t last = runs.back();
        const std::size_t prev = runs[runs.size() - 2];
        std::inplace_merge(lookup.begin() + static_cast<std::ptrdiff_t>(prev),
                           lookup.begin() + static_cast<std::ptrdiff_t>(last), lookup.end(), less);
        runs.pop_back();
      }
      db_put_u32s(bytes, lookup.data(), lookup.size());
    }
    pad();
    DEEPSIG_ASSERT(bytes.size() == at);
    seal_file(bytes);
    return bytes;
  }
};

}  // namespace detail

inline void MotionDatabase::bad_range(std::size_t id, std::size_t clip, FrameRange fr) const {
  // Owned storage holds only checked ranges (add_clip, the full load, unmap), so only a mapped
  // file's can be bad; the first branch is defensive.
  if (!map_) {
    std::string m = "MotionDatabase::segment: ";
    throw database_error(m.append(detail::DbFileAccess::range_message(*this, id, clip, fr)));
  }
  const BinaryReader r(map_->file.bytes(), map_->name);
  r.fail(map_->ranges_at + 8 * id, detail::DbFileAccess::range_message(*this, id, clip, fr));
}

inline void MotionDatabase::check_mapped_ranges() const {
  if (!map_) return;
  const BinaryReader r(map_->file.bytes(), map_->name);
  detail::DbFileAccess::check_ranges(r, map_->file.data() + map_->ranges_at, map_->ranges_at, *this, size());
}

inline std::string serialize_database(const MotionDatabase& db) { return detail::DbFileAccess::serialize(db); }

inline MotionDatabase parse_database(std::string_view bytes, const std::string& file) {
  BinaryReader r(bytes, file);
  const std::uint32_t version = detail::read_db_header(r, bytes, true);
  return version == 1 ? detail::DbFileAccess::parse_v1(r) : detail::DbFileAccess::parse_v2(r, bytes);
}

inline void save_database(const MotionDatabase& db, const std::filesystem::path& path) {
  write_file_atomic(path, serialize_database(db));
}

inline MotionDatabase load_database(const std::filesystem::path& path) {
  const std::string bytes = read_file(path);
  return parse_database(bytes, path.string());
}

inline MotionDatabase map_database(MappedFile file, const std::string& name) {
  const std::string_view bytes = file.bytes();
  // Version 1 has no sections to map, and a big-endian host cannot use the little-endian
  // arrays in place: both are read in full.
  const bool v2 = bytes.size() >= 12 && bytes.substr(0, 8) == kDatabaseMagic &&
                  detail::db_get_u32(bytes.data() + 8) == kDatabaseFormatVersion;
  if (!v2 || std::endian::native != std::endian::little) return parse_database(bytes, name);
  return detail::DbFileAccess::map_v2(std::move(file), name);
}

inline MotionDatabase map_database(const std::filesystem::path& path) {
  return map_database(MappedFile::open(path), path.string());
}

inline void verify_database(const std::filesystem::path& path) { (void)load_database(path); }

DEEPSIG_END_NAMESPACE
