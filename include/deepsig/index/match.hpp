// deepsig: clip and subsequence matching over sequences of signatures (Wang & Neff, MIG 2015,
// section 4.2 and figure 5).
//
// A long motion is the sequence of its segments' signatures. Two such sequences compare by DTW
// (align/dtw.hpp) whose cell cost is the (masked, weighted) Hamming distance of two segments'
// signatures, the distance `MotionDatabase::knn` ranks by (QueryOptions: channel mask, eq. 5
// weights). `match_clips` compares a query sequence with every clip of a database:
//
//  * subsequence (the default): the whole query against the best-matching run of consecutive
//    segments inside each clip (dtw_subsequence: open begin and end in the clip), answering
//    "where in my archive does this happen";
//  * whole clips: the query against each clip from its first segment to its last (dtw, with an
//    optional Sakoe-Chiba band).
//
// Clips are ranked by DTW cost (the sum of the per-pair distances along the path, not
// normalized), ties by clip id. A clip's segments are its database segments in id order, which
// is the order `add_clip` received them (frame order for everything deepsig indexes).
//
// Cost: one distance per (query segment, database segment) pair, i.e. O(n * database size)
// popcounts for a query of n segments, with O(longest clip) memory (O(n * clip) for the clip
// whose path is returned).
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "deepsig/align/dtw.hpp"
#include "deepsig/config.hpp"
#include "deepsig/index/database.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Options of match_clips.
struct MatchOptions {
  std::size_t k = 5;                          ///< clips returned (fewer if the database has fewer)
  QueryOptions distance;                      ///< channel mask and weights of the per-pair distance
  bool subsequence = true;                    ///< false: whole clips (first to last segment)
  std::optional<std::size_t> band;            ///< Sakoe-Chiba band, whole-clip mode only
  std::optional<std::uint32_t> exclude_clip;  ///< a clip never returned (e.g. the query's own)
};

/// One matched clip. `first_segment` and `last_segment` are the database segment ids where the
/// path starts and ends in the clip (the matched run); `pairs` is the warping path as
/// (query segment index, database segment id), from (0, first_segment) to
/// (n - 1, last_segment).
struct ClipMatch {
  std::uint32_t clip = 0;
  double cost = 0.0;
  std::uint32_t first_segment = 0;
  std::uint32_t last_segment = 0;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
};

/// The k clips of `db` that best match the query sequence (`query` holds n signatures of
/// db.words_per_signature() words each, row-major, n >= 1), best first (see the header
/// comment). Throws database_error if query.size() is not a positive multiple of the signature
/// size, the weights are invalid (as MotionDatabase::knn), k is 0, or bits_per_channel > 64.
[[nodiscard]] inline std::vector<ClipMatch> match_clips(const MotionDatabase& db, std::span<const std::uint32_t> query,
                                                        const MatchOptions& options = {});

// ---- implementation ------------------------------------------------------------------------

namespace detail {

/// Per-channel codes of a sequence of signatures, channel-major within each signature.
inline std::vector<std::uint64_t> match_codes_of_query(const MotionDatabase& db, std::span<const std::uint32_t> query) {
  const std::size_t w = db.words_per_signature(), channels = db.channels(), bits = db.bits_per_channel();
  const std::size_t n = query.size() / w;
  std::vector<std::uint64_t> codes(n * channels, 0);
  for (std::size_t s = 0; s < n; ++s) {
    for (std::size_t c = 0; c < channels; ++c) {
      std::uint64_t code = 0;
      for (std::size_t b = 0; b < bits; ++b) {
        const std::size_t bit = c * bits + b;
        if ((query[s * w + bit / 32] >> (bit % 32)) & 1u) code |= std::uint64_t{1} << b;
      }
      codes[s * channels + c] = code;
    }
  }
  return codes;
}

}  // namespace detail

inline std::vector<ClipMatch> match_clips(const MotionDatabase& db, std::span<const std::uint32_t> query,
                                          const MatchOptions& options) {
  const std::size_t w = db.words_per_signature();
  const std::size_t channels = db.channels();
  if (options.k == 0) throw database_error("match_clips: k must be at least 1");
  if (db.bits_per_channel() > 64)
    throw database_error("match_clips: channels of more than 64 bits are not supported (this database has " +
                         std::to_string(db.bits_per_channel()) + ")");
  if (query.empty() || query.size() % w != 0)
    throw database_error("match_clips: the query has " + std::to_string(query.size()) +
                         " words, not a positive multiple of the signature's " + std::to_string(w));
  const QueryOptions& dist = options.distance;
  if (!dist.weights.empty()) {
    if (dist.weights.size() != channels)
      throw database_error("match_clips: " + std::to_string(dist.weights.size()) + " weights for " +
                           std::to_string(channels) + " channels");
    for (const double x : dist.weights)
      if (!std::isfinite(x) || x < 0.0) throw database_error("match_clips: weights must be finite and non-negative");
  }
  const std::vector<double> weight = channel_weights(dist, channels);

  const std::size_t n = query.size() / w;
  const std::vector<std::uint64_t> qcodes = detail::match_codes_of_query(db, query);
  std::vector<std::uint64_t> codes;  // the current clip's segments, channel-major per segment
  auto distance_of = [&](std::size_t i, std::size_t j) {
    double d = 0.0;
    for (std::size_t c = 0; c < channels; ++c)
      if (weight[c] != 0.0) d += weight[c] * std::popcount(qcodes[i * channels + c] ^ codes[j * channels + c]);
    return d;
  };
  auto load_clip = [&](std::size_t clip) {
    const auto [first, count] = db.clip_segments(clip);
    const std::uint32_t end = first + count;
    codes.resize(static_cast<std::size_t>(end - first) * channels);
    for (std::uint32_t id = first; id < end; ++id)
      for (std::size_t c = 0; c < channels; ++c) codes[(id - first) * channels + c] = db.channel_code(id, c);
    return std::pair<std::uint32_t, std::uint32_t>{first, end};
  };

  // Pass 1: every clip's cost, without paths (abandoned once worse than the k-th best so far).
  struct Scored {
    double cost;
    std::uint32_t clip;
  };
  std::vector<Scored> best;  // sorted by (cost, clip), at most k
  auto before = [](const Scored& a, const Scored& b) { return a.cost < b.cost || (a.cost == b.cost && a.clip < b.clip); };
  for (std::size_t clip = 0; clip < db.clip_count(); ++clip) {
    if (options.exclude_clip && *options.exclude_clip == clip) continue;
    const auto [first, end] = load_clip(clip);
    if (first == end) continue;
    const std::size_t m = end - first;
    const double limit = best.size() < options.k ? std::numeric_limits<double>::infinity() : best.back().cost;
    double cost;
    if (options.subsequence) {
      SubsequenceOptions so;
      so.abandon_above = limit;
      cost = dtw_subsequence(n, m, distance_of, so).cost;
    } else {
      DtwOptions o;
      o.band = options.band;
      o.abandon_above = limit;
      cost = dtw(n, m, distance_of, o).cost;
    }
    if (cost == std::numeric_limits<double>::infinity()) continue;
    const Scored s{cost, static_cast<std::uint32_t>(clip)};
    if (best.size() == options.k && !before(s, best.back())) continue;
    best.insert(std::upper_bound(best.begin(), best.end(), s, before), s);
    if (best.size() > options.k) best.pop_back();
  }

  // Pass 2: the paths of the k winners.
  std::vector<ClipMatch> out;
  out.reserve(best.size());
  for (const Scored& s : best) {
    const auto [first, end] = load_clip(s.clip);
    const std::size_t m = end - first;
    ClipMatch r;
    r.clip = s.clip;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> path;
    if (options.subsequence) {
      SubsequenceOptions so;
      so.want_path = true;
      SubsequenceMatch sm = dtw_subsequence(n, m, distance_of, so);
      r.cost = sm.cost;
      path = std::move(sm.path);
    } else {
      DtwOptions o;
      o.band = options.band;
      o.want_path = true;
      DtwResult dr = dtw(n, m, distance_of, o);
      r.cost = dr.cost;
      path = std::move(dr.path);
    }
    r.pairs.reserve(path.size());
    for (const auto& [i, j] : path) r.pairs.emplace_back(i, static_cast<std::uint32_t>(first + j));
    r.first_segment = r.pairs.front().second;
    r.last_segment = r.pairs.back().second;
    out.push_back(std::move(r));
  }
  return out;
}

DEEPSIG_END_NAMESPACE
