// deepsig: implementation of index/mih.hpp (multi-index hashing). Included at the bottom of
// mih.hpp; not a public header.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "deepsig/index/mih.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

inline constexpr std::size_t kMihDigitBits = 11;
inline constexpr std::size_t kMihBlock = MotionDatabase::kBlock;
inline constexpr std::size_t kMihPrefetch = 16;  // candidates of look-ahead in a bucket

// Bits [begin, begin + bits) of a signature whose word w is at p[w * Stride] (Stride 1: packed
// words; Stride 16: the database's blocked storage). bits in 1..64, words = W.
template <std::size_t Stride>
[[nodiscard]] inline std::uint64_t mih_extract(const std::uint32_t* p, std::size_t words, std::size_t begin,
                                               std::size_t bits) noexcept {
  const std::size_t lo = begin / 32;
  const std::size_t off = begin % 32;
  std::uint64_t v = p[lo * Stride];
  if (lo + 1 < words) v |= static_cast<std::uint64_t>(p[(lo + 1) * Stride]) << 32;
  v >>= off;
  if (off + bits > 64) v |= static_cast<std::uint64_t>(p[(lo + 2) * Stride]) << (64 - off);
  return bits >= 64 ? v : (v & ((std::uint64_t{1} << bits) - 1));
}

// Stable LSD counting sort of (keys, ids) by the low `bits` bits of the keys, 11 bits per pass.
// Passes whose digit is the same for every key are skipped.
template <class Key>
inline void mih_radix_sort(std::vector<Key>& keys, std::vector<std::uint32_t>& ids, std::size_t bits) {
  const std::size_t n = keys.size();
  std::vector<Key> keys2(n);
  std::vector<std::uint32_t> ids2(n);
  std::vector<std::size_t> count(std::size_t{1} << kMihDigitBits);
  for (std::size_t shift = 0; shift < bits; shift += kMihDigitBits) {
    const Key digit_mask = static_cast<Key>((Key{1} << kMihDigitBits) - 1);
    std::fill(count.begin(), count.end(), std::size_t{0});
    for (std::size_t i = 0; i < n; ++i) ++count[static_cast<std::size_t>((keys[i] >> shift) & digit_mask)];
    if (std::find(count.begin(), count.end(), n) != count.end()) continue;  // one digit: order unchanged
    std::size_t sum = 0;
    for (auto& c : count) {
      const std::size_t here = c;
      c = sum;
      sum += here;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t pos = count[static_cast<std::size_t>((keys[i] >> shift) & digit_mask)]++;
      keys2[pos] = keys[i];
      ids2[pos] = ids[i];
    }
    keys.swap(keys2);
    ids.swap(ids2);
  }
}

// n choose r as a double (an estimate of the probes of one radius; exact for small values).
[[nodiscard]] inline double mih_choose(std::size_t n, std::size_t r) noexcept {
  if (r > n) return 0.0;
  double c = 1.0;
  for (std::size_t i = 0; i < r; ++i) c = c * static_cast<double>(n - i) / static_cast<double>(i + 1);
  return c;
}

}  // namespace detail

inline MultiIndexHash::MultiIndexHash(const MotionDatabase& db, const MihOptions& opts)
    : db_(&db), n_(db.size()), probe_budget_(opts.probe_budget) {
  const std::size_t total_bits = db.channels() * db.bits_per_channel();
  std::size_t m = opts.substrings == 0 ? db.channels() : opts.substrings;
  if (m > total_bits || (total_bits + m - 1) / m > 64) {
    throw database_error("MultiIndexHash: " + std::to_string(m) + " substrings of a " + std::to_string(total_bits) +
                         "-bit signature (need 1..L substrings of at most 64 bits)");
  }
  if (n_ > 1) id_bits_ = static_cast<std::size_t>(std::bit_width(n_ - 1));
  tables_.resize(m);
  const std::size_t base = total_bits / m;
  const std::size_t extra = total_bits % m;
  std::size_t begin = 0;
  for (std::size_t j = 0; j < m; ++j) {
    tables_[j].begin = begin;
    tables_[j].bits = base + (j < extra ? 1 : 0);
    begin += tables_[j].bits;
    build_table(tables_[j]);
  }
}

inline std::uint64_t MultiIndexHash::key_of(std::size_t id, const Table& t) const noexcept {
  const std::size_t W = db_->words_per_signature();
  const std::uint32_t* p =
      db_->blocked_signatures().data() + (id / detail::kMihBlock) * W * detail::kMihBlock + id % detail::kMihBlock;
  return detail::mih_extract<detail::kMihBlock>(p, W, t.begin, t.bits);
}

inline std::uint32_t MultiIndexHash::id_at(const Table& t, std::size_t pos) const noexcept {
  const std::size_t bit = pos * id_bits_;
  const std::size_t w = bit / 64;
  const std::size_t off = bit % 64;
  std::uint64_t v = t.ids[w] >> off;
  if (off + id_bits_ > 64) v |= t.ids[w + 1] << (64 - off);
  return static_cast<std::uint32_t>(v & ((std::uint64_t{1} << id_bits_) - 1));
}

inline void MultiIndexHash::build_table(Table& t) {
  if (n_ == 0) {
    t.dir.assign(2, 0);
    return;
  }
  const std::size_t W = db_->words_per_signature();
  const std::uint32_t* sigs = db_->blocked_signatures().data();
  const std::size_t log_n = static_cast<std::size_t>(std::bit_width(n_));
  t.dir_bits = (std::min)(t.bits, log_n > 4 ? log_n - 4 : std::size_t{0});
  const std::size_t shift = t.bits - t.dir_bits;
  std::vector<std::uint32_t> ids(n_);
  for (std::size_t i = 0; i < n_; ++i) ids[i] = static_cast<std::uint32_t>(i);
  t.dir.assign((std::size_t{1} << t.dir_bits) + 1, 0);
  const auto fill = [&](auto& keys) {
    using Key = typename std::remove_reference_t<decltype(keys)>::value_type;
    for (std::size_t i = 0; i < n_; ++i) {
      const std::uint32_t* p = sigs + (i / detail::kMihBlock) * W * detail::kMihBlock + i % detail::kMihBlock;
      keys[i] = static_cast<Key>(detail::mih_extract<detail::kMihBlock>(p, W, t.begin, t.bits));
    }
    detail::mih_radix_sort(keys, ids, t.bits);
    for (std::size_t i = 0; i < n_; ++i) {
      ++t.dir[static_cast<std::size_t>(static_cast<std::uint64_t>(keys[i]) >> shift) + 1];
    }
  };
  if (t.bits <= 32) {
    std::vector<std::uint32_t> keys(n_);
    fill(keys);
  } else {
    std::vector<std::uint64_t> keys(n_);
    fill(keys);
  }
  for (std::size_t b = 1; b < t.dir.size(); ++b) t.dir[b] += t.dir[b - 1];
  t.ids.assign((n_ * id_bits_ + 63) / 64 + 1, 0);
  for (std::size_t pos = 0; pos < n_; ++pos) {
    const std::uint64_t v = ids[pos];
    const std::size_t bit = pos * id_bits_;
    const std::size_t w = bit / 64;
    const std::size_t off = bit % 64;
    t.ids[w] |= v << off;
    if (off + id_bits_ > 64) t.ids[w + 1] |= v >> (64 - off);
  }
}

inline std::size_t MultiIndexHash::memory_bytes() const noexcept {
  std::size_t bytes = tables_.capacity() * sizeof(Table);
  for (const Table& t : tables_) {
    bytes += t.dir.capacity() * sizeof(std::uint32_t) + t.ids.capacity() * sizeof(std::uint64_t);
  }
  return bytes;
}

inline std::pair<std::size_t, std::size_t> MultiIndexHash::equal_range(const Table& t,
                                                                       std::uint64_t key) const noexcept {
  const std::size_t bucket = static_cast<std::size_t>(key >> (t.bits - t.dir_bits));
  std::size_t lo = t.dir[bucket];
  std::size_t hi = t.dir[bucket + 1];
  if (t.dir_bits == t.bits || lo == hi) return {lo, hi};
  // lower_bound, then upper_bound, over the keys read back from the database.
  std::size_t a = lo;
  std::size_t len = hi - lo;
  while (len > 0) {
    const std::size_t half = len / 2;
    if (key_of(id_at(t, a + half), t) < key) {
      a += half + 1;
      len -= half + 1;
    } else {
      len = half;
    }
  }
  std::size_t b = a;
  len = hi - a;
  while (len > 0) {
    const std::size_t half = len / 2;
    if (key_of(id_at(t, b + half), t) <= key) {
      b += half + 1;
      len -= half + 1;
    } else {
      len = half;
    }
  }
  return {a, b};
}

inline std::vector<Neighbor> MultiIndexHash::knn(std::span<const std::uint32_t> query, std::size_t k,
                                                 const QueryOptions& opts, MihQueryStats* stats) const {
  return search(query, k, false, 0.0, opts, stats);
}

inline std::vector<Neighbor> MultiIndexHash::radius(std::span<const std::uint32_t> query, double r,
                                                    const QueryOptions& opts, MihQueryStats* stats) const {
  return search(query, 0, true, r, opts, stats);
}

inline std::vector<Neighbor> MultiIndexHash::search(std::span<const std::uint32_t> query, std::size_t k,
                                                    bool is_radius, double r, const QueryOptions& opts,
                                                    MihQueryStats* stats) const {
  MihQueryStats local;
  MihQueryStats& st = stats != nullptr ? *stats : local;
  st = {};
  const MotionDatabase& db = *db_;
  const auto scan = [&] {
    st.scanned = true;
    return is_radius ? db.radius(query, r, opts) : db.knn(query, k, opts);
  };
  const std::size_t W = db.words_per_signature();
  const std::uint32_t* sigs = db.blocked_signatures().data();
  if (n_ == 0 || db.size() != n_ || query.size() != W || !opts.weights.empty()) return scan();
  if (is_radius ? (std::isnan(r) || r < 0.0) : (k == 0 || k >= n_)) return scan();

  // The substrings the channel mask keeps whole; a substring cut by the mask means a scan.
  const std::size_t B = db.bits_per_channel();
  const auto channel_kept = [&](std::size_t c) { return ((opts.channel_mask >> c) & 1U) != 0; };
  std::vector<std::size_t> kept;
  kept.reserve(tables_.size());
  for (std::size_t j = 0; j < tables_.size(); ++j) {
    const Table& t = tables_[j];
    const std::size_t c0 = t.begin / B;
    const std::size_t c1 = (t.begin + t.bits - 1) / B;
    std::size_t on = 0;
    for (std::size_t c = c0; c <= c1; ++c) on += channel_kept(c) ? 1 : 0;
    if (on == c1 - c0 + 1) {
      kept.push_back(j);
    } else if (on != 0) {
      return scan();
    }
  }
  if (kept.empty()) return scan();

  // Probe order: ascending size of the exact-key bucket (any order keeps the stopping rule exact).
  const std::size_t mp = kept.size();
  std::vector<std::uint64_t> qkey(mp);
  {
    std::vector<std::pair<std::size_t, std::size_t>> order(mp);
    for (std::size_t i = 0; i < mp; ++i) {
      const Table& t = tables_[kept[i]];
      const std::uint64_t key = detail::mih_extract<1>(query.data(), W, t.begin, t.bits);
      const auto [a, b] = equal_range(t, key);
      order[i] = {b - a, kept[i]};
    }
    std::sort(order.begin(), order.end());
    for (std::size_t i = 0; i < mp; ++i) {
      kept[i] = order[i].second;
      const Table& t = tables_[kept[i]];
      qkey[i] = detail::mih_extract<1>(query.data(), W, t.begin, t.bits);
    }
  }
  std::size_t max_d = 0;
  std::size_t max_bits = 0;
  for (const std::size_t j : kept) {
    max_d += tables_[j].bits;
    max_bits = (std::max)(max_bits, tables_[j].bits);
  }
  // Accept candidates with distance <= bound. Radius: the radius. k-NN: the k-th smallest
  // accepted distance once k are known (hist counts the accepted ones at each distance <= bound).
  std::size_t bound = max_d;
  if (is_radius && r < static_cast<double>(max_d)) bound = static_cast<std::size_t>(std::floor(r));
  std::vector<std::size_t> hist(is_radius ? 0 : max_d + 1, 0);
  std::size_t total = 0;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> found;  // (distance, id)

  // Verifies a candidate met in probe-order table i at substring radius rr: accepted only at its
  // first discovery, the smallest (substring distance, probe position), so no set of seen ids.
  const auto visit = [&](std::uint32_t id, std::size_t i, std::size_t rr) {
    ++st.candidates;
    std::size_t d = 0;
    for (std::size_t t = 0; t < mp; ++t) {
      const std::size_t dt = t == i ? rr
                                    : static_cast<std::size_t>(std::popcount(key_of(id, tables_[kept[t]]) ^ qkey[t]));
      if ((t < i && dt <= rr) || (t > i && dt < rr)) return;  // seen before
      d += dt;
      if (d > bound) return;
    }
    ++st.accepted;
    found.emplace_back(static_cast<std::uint32_t>(d), id);
    if (!is_radius) {
      ++hist[d];
      ++total;
      while (total - hist[bound] >= k) {
        total -= hist[bound];
        hist[bound] = 0;
        --bound;
      }
    }
  };

  const double budget = probe_budget_ > 0.0 ? probe_budget_ * static_cast<double>(n_) + 64.0
                                            : std::numeric_limits<double>::infinity();
  double probes_planned = 0.0;
  bool done = false;
  for (std::size_t rr = 0; rr <= max_bits && !done; ++rr) {
    for (std::size_t i = 0; i < mp; ++i) probes_planned += detail::mih_choose(tables_[kept[i]].bits, rr);
    if (probes_planned > budget) return scan();
    st.last_radius = rr;
    for (std::size_t i = 0; i < mp && !done; ++i) {
      const Table& t = tables_[kept[i]];
      if (rr <= t.bits) {
        // Verification is memory-bound (a random cache line per candidate and word: the W lines
        // of a segment's block), so those lines are prefetched kPrefetch candidates ahead.
        const auto probe = [&](std::uint64_t key) {
          ++st.probes;
          const auto [a, b] = equal_range(t, key);
          for (std::size_t pos = a; pos < b; ++pos) {
#if defined(__GNUC__) || defined(__clang__)
            if (pos + detail::kMihPrefetch < b) {
              const std::size_t ahead = id_at(t, pos + detail::kMihPrefetch);
              const std::uint32_t* line =
                  sigs + (ahead / detail::kMihBlock) * W * detail::kMihBlock + ahead % detail::kMihBlock;
              for (std::size_t w = 0; w < W; ++w) __builtin_prefetch(line + w * detail::kMihBlock);
            }
#endif
            visit(id_at(t, pos), i, rr);
          }
        };
        if (rr == 0) {
          probe(qkey[i]);
        } else {
          // Every key at distance exactly rr: the rr-subsets p[0] < ... < p[rr-1] of the bits.
          std::size_t p[64];
          for (std::size_t u = 0; u < rr; ++u) p[u] = u;
          for (;;) {
            std::uint64_t flip = 0;
            for (std::size_t u = 0; u < rr; ++u) flip |= std::uint64_t{1} << p[u];
            probe(qkey[i] ^ flip);
            std::size_t u = rr;
            while (u > 0 && p[u - 1] == t.bits - rr + (u - 1)) --u;
            if (u == 0) break;
            ++p[u - 1];
            for (std::size_t v = u; v < rr; ++v) p[v] = p[v - 1] + 1;
          }
        }
      }
      // Every signature at distance <= mp * rr + i has now been seen.
      const std::size_t proven = mp * rr + i;
      if (is_radius ? proven >= bound : (total >= k && bound <= proven)) done = true;
    }
  }

  std::vector<Neighbor> out;
  out.reserve(found.size());
  for (const auto& [d, id] : found) {
    if (d <= bound) out.push_back({id, static_cast<double>(d)});
  }
  std::sort(out.begin(), out.end(), neighbor_less);
  if (!is_radius && out.size() > k) out.resize(k);
  return out;
}

DEEPSIG_END_NAMESPACE
