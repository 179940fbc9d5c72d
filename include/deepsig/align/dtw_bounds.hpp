// deepsig: lower bounds of DTW over frames, and a nearest-neighbour search that uses them to
// skip most candidates while returning exactly what full DTW would.
//
// The cost is dtw_frames' one: the Euclidean distance between two frames of `dims` floats, summed
// along the warping path, under the same Sakoe-Chiba band (align/dtw.hpp). Two bounds, both
// never above that DTW (tests/align/test_dtw_bounds.cpp checks it on seeded random data and the
// search against brute force):
//
//  * LB_Kim (first and last frames): every path contains (0, 0) and (n-1, m-1), so
//    DTW >= d(a_0, b_0) + d(a_{n-1}, b_{m-1}) (one term when both sequences have one frame).
//    O(dims).
//  * LB_Keogh (Keogh and Ratanamahatana, "Exact indexing of dynamic time warping", KAIS 2005),
//    multivariate form: every row i of the path pairs a_i with some column j in the band's span
//    of row i, and per dimension |a_id - b_jd| >= the distance from a_id to the interval
//    [min, max] of b_.d over that span (the envelope). So
//        DTW >= sum_i sqrt(sum_d dist(a_id, [L_id, U_id])^2).
//    The same holds with the roles swapped (every column is visited too), using the rows that
//    the band lets each column meet. O((n + m) dims) with the envelope built by a sliding
//    window (Lemire, "Faster retrieval with a two-pass dynamic-time-warping lower bound", 2009).
//
// The search (`dtw_knn_frames`, or `DtwFrameIndex` when the same candidates are searched many
// times) is the UCR suite's cascade (Rakthanmanon et al., KDD 2012): LB_Kim and LB_Keogh with
// the query's envelope for every candidate; candidates then visited in increasing bound (so the
// k-th best cost falls fast); LB_Keogh with the candidate's envelope; DTW abandoned as soon as a
// row's minimum plus the LB_Keogh terms of the rows still to come exceeds the k-th best cost.
// A candidate is skipped only when a bound proves it cannot enter the top k, so the result is
// the one a full DTW of every candidate gives, ties included (by cost, then candidate index).
//
// Rounding: dtw_frames accumulates each cell in float; the bounds are computed in double and
// multiplied by (1 - kDtwBoundSlack) so that float rounding in the cells can never put a bound
// above the DTW that dtw_frames returns (per-cell float error is below 1e-5 relative for up to
// thousands of dimensions; the slack is 1e-4, which costs nothing measurable in pruning).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "deepsig/align/dtw.hpp"
#include "deepsig/config.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Relative slack taken off every bound (see the header comment).
inline constexpr double kDtwBoundSlack = 1e-4;

/// A sequence of `frames` frames stored row-major, `dims` floats each (dims is given to the
/// functions that take sequences). Non-owning; `data` may be null when frames == 0.
struct FrameSequence {
  const float* data = nullptr;
  std::size_t frames = 0;
};

/// The per-dimension minimum and maximum of a sequence `x` over the window of x's frames that
/// DTW lets each step of the other sequence meet: `lower` and `upper` are dims x steps,
/// row-major (one row per dimension, so bounds run over contiguous steps and vectorize).
struct DtwEnvelope {
  std::size_t steps = 0;
  std::size_t dims = 0;
  std::vector<float> lower;
  std::vector<float> upper;
};

/// Envelope of b (m frames) for the rows of a query with n frames: step i covers b's columns
/// dtw_row_span(n, m, band, i). n, m >= 1. O((n + m) dims) time, allocates 2 n dims floats.
inline DtwEnvelope dtw_row_envelope(FrameSequence b, std::size_t dims, std::size_t n, std::optional<std::size_t> band);

/// Envelope of a (n frames) for the columns of a sequence with m frames: step j covers the rows
/// i whose band span contains j. n, m >= 1. Same cost as dtw_row_envelope.
inline DtwEnvelope dtw_column_envelope(FrameSequence a, std::size_t dims, std::size_t m, std::optional<std::size_t> band);

/// LB_Kim over first and last frames (see the header comment), with the slack applied.
/// 0 when either sequence is empty.
inline double lb_kim_frames(FrameSequence a, FrameSequence b, std::size_t dims) noexcept;

/// LB_Keogh of sequence x against an envelope with x.frames steps (built for x's length), with
/// the slack applied. When `per_step` is not empty (x.frames entries) it receives each step's
/// term (slack applied). Throws std::invalid_argument if the envelope or per_step has another
/// step count. Allocates a transposed copy of x (the search keeps its own).
inline double lb_keogh_frames(FrameSequence x, const DtwEnvelope& envelope, std::span<double> per_step = {});

/// Options of dtw_knn_frames.
struct DtwSearchOptions {
  std::size_t k = 1;                 ///< neighbours wanted
  std::optional<std::size_t> band;   ///< as DtwOptions::band
  bool use_lower_bounds = true;      ///< false: full DTW of every candidate (the baseline)
};

/// One neighbour: the candidate's index and its DTW cost.
struct DtwNeighbor {
  std::size_t index = 0;
  double cost = 0.0;
  friend bool operator==(const DtwNeighbor&, const DtwNeighbor&) = default;
};

/// What the cascade did: every candidate is counted once, in the stage that settled it.
struct DtwSearchStats {
  std::size_t candidates = 0;
  std::size_t pruned_kim = 0;             ///< skipped by LB_Kim
  std::size_t pruned_keogh_query = 0;     ///< skipped by LB_Keogh with the query's envelope
  std::size_t pruned_keogh_candidate = 0; ///< skipped by LB_Keogh with the candidate's envelope
  std::size_t abandoned = 0;              ///< DTW started and abandoned
  std::size_t full = 0;                   ///< DTW computed to the end

  /// Fraction of candidates never given a full DTW (pruned or abandoned).
  [[nodiscard]] double pruning_rate() const noexcept {
    return candidates == 0 ? 0.0 : 1.0 - static_cast<double>(full) / static_cast<double>(candidates);
  }
};

/// The search's candidates with their envelopes prepared once for queries of one length, for
/// searching the same candidates many times (a database of segments). Keeps pointers to the
/// candidates' frames, which must outlive it, and per candidate 2 * query_frames * dims floats
/// (its envelope for the query's rows) plus a transposed copy of its frames (what dtw_frames
/// would otherwise make on every call). Building costs one envelope and one copy per candidate.
class DtwFrameIndex {
 public:
  /// Throws std::invalid_argument if dims or query_frames is 0.
  DtwFrameIndex(std::span<const FrameSequence> candidates, std::size_t dims, std::size_t query_frames,
                std::optional<std::size_t> band = std::nullopt);

  [[nodiscard]] std::size_t size() const noexcept { return candidates_.size(); }
  [[nodiscard]] std::size_t dims() const noexcept { return dims_; }
  [[nodiscard]] std::size_t query_frames() const noexcept { return query_frames_; }

  /// As dtw_knn_frames over the indexed candidates with this index's band. Throws
  /// std::invalid_argument if k == 0 or the query has another frame count than query_frames().
  [[nodiscard]] std::vector<DtwNeighbor> knn(FrameSequence query, std::size_t k, DtwSearchStats* stats = nullptr,
                                             bool use_lower_bounds = true) const;

 private:
  std::vector<FrameSequence> candidates_;
  std::vector<DtwEnvelope> envelopes_;         // per candidate, for query_frames_ steps (empty: empty candidate)
  std::vector<std::vector<float>> transposed_; // per candidate, dims x frames (dtw_frames' layout)
  std::size_t dims_;
  std::size_t query_frames_;
  std::optional<std::size_t> band_;
};

/// The k candidates nearest to `query` under dtw_frames (same band), sorted by cost then index,
/// exactly as a full DTW of every candidate would rank them (fewer when there are fewer
/// candidates; empty candidates have cost +inf and are never returned). Throws
/// std::invalid_argument if k == 0, dims == 0 or the query is empty. O(candidates (n + m) dims)
/// for the bounds plus one DTW per surviving candidate; allocates the envelopes and k results.
inline std::vector<DtwNeighbor> dtw_knn_frames(FrameSequence query, std::span<const FrameSequence> candidates,
                                               std::size_t dims, const DtwSearchOptions& options = {},
                                               DtwSearchStats* stats = nullptr);

// ---- implementation ------------------------------------------------------------------------

namespace detail {

/// Sliding-window min and max of x's dimension d over the windows [lo_s, hi_s] (both
/// non-decreasing in s), by monotone index queues (Lemire 2009): each frame enters and leaves
/// each queue once.
inline void dtw_window_envelope(FrameSequence x, std::size_t dims, const std::vector<DtwRowSpan>& windows,
                                DtwEnvelope& env) {
  const std::size_t steps = windows.size();
  env.steps = steps;
  env.dims = dims;
  env.lower.assign(steps * dims, 0.0f);
  env.upper.assign(steps * dims, 0.0f);
  std::vector<std::size_t> qmin(x.frames), qmax(x.frames);
  for (std::size_t d = 0; d < dims; ++d) {
    std::size_t min_head = 0, min_tail = 0, max_head = 0, max_tail = 0;  // queues [head, tail)
    std::size_t next = 0;                                                // next frame to enter
    auto value = [&](std::size_t t) { return x.data[t * dims + d]; };
    for (std::size_t s = 0; s < steps; ++s) {
      const DtwRowSpan w = windows[s];
      for (; next <= w.hi; ++next) {
        const float v = value(next);
        while (min_tail > min_head && value(qmin[min_tail - 1]) >= v) --min_tail;
        qmin[min_tail++] = next;
        while (max_tail > max_head && value(qmax[max_tail - 1]) <= v) --max_tail;
        qmax[max_tail++] = next;
      }
      while (qmin[min_head] < w.lo) ++min_head;
      while (qmax[max_head] < w.lo) ++max_head;
      env.lower[d * steps + s] = value(qmin[min_head]);
      env.upper[d * steps + s] = value(qmax[max_head]);
    }
  }
}

/// For each column j < m of an n x m band, the rows whose span contains j (non-decreasing).
inline std::vector<DtwRowSpan> dtw_column_spans(std::size_t n, std::size_t m, std::optional<std::size_t> band) {
  std::vector<DtwRowSpan> rows(n);
  for (std::size_t i = 0; i < n; ++i) rows[i] = dtw_row_span(n, m, band, i);
  std::vector<DtwRowSpan> cols(m);
  // Both ends of the row spans are non-decreasing and the spans cover every column, so the
  // first row reaching j and the last row starting at or before j move forward with j.
  std::size_t first = 0, last = 0;
  for (std::size_t j = 0; j < m; ++j) {
    while (rows[first].hi < j) ++first;
    while (last + 1 < n && rows[last + 1].lo <= j) ++last;
    cols[j] = {first, last};
  }
  return cols;
}

inline double dtw_frame_distance(const float* a, const float* b, std::size_t dims) noexcept {
  double sum = 0.0;
  for (std::size_t d = 0; d < dims; ++d) {
    const double diff = static_cast<double>(a[d]) - static_cast<double>(b[d]);
    sum += diff * diff;
  }
  return std::sqrt(sum);
}

}  // namespace detail

inline DtwEnvelope dtw_row_envelope(FrameSequence b, std::size_t dims, std::size_t n, std::optional<std::size_t> band) {
  if (n == 0 || b.frames == 0) throw std::invalid_argument("dtw_row_envelope: empty sequence");
  std::vector<DtwRowSpan> windows(n);
  for (std::size_t i = 0; i < n; ++i) windows[i] = dtw_row_span(n, b.frames, band, i);
  DtwEnvelope env;
  detail::dtw_window_envelope(b, dims, windows, env);
  return env;
}

inline DtwEnvelope dtw_column_envelope(FrameSequence a, std::size_t dims, std::size_t m, std::optional<std::size_t> band) {
  if (m == 0 || a.frames == 0) throw std::invalid_argument("dtw_column_envelope: empty sequence");
  DtwEnvelope env;
  detail::dtw_window_envelope(a, dims, detail::dtw_column_spans(a.frames, m, band), env);
  return env;
}

inline double lb_kim_frames(FrameSequence a, FrameSequence b, std::size_t dims) noexcept {
  if (a.frames == 0 || b.frames == 0) return 0.0;
  double lb = detail::dtw_frame_distance(a.data, b.data, dims);
  if (a.frames > 1 || b.frames > 1)
    lb += detail::dtw_frame_distance(a.data + (a.frames - 1) * dims, b.data + (b.frames - 1) * dims, dims);
  return lb * (1.0 - kDtwBoundSlack);
}

namespace detail {

#if defined(__GNUC__) || defined(__clang__) || defined(_MSC_VER)
#define DEEPSIG_DTW_RESTRICT __restrict
#else
#define DEEPSIG_DTW_RESTRICT
#endif

/// acc[s] += dist(x[s], [lo[s], hi[s]])^2 for s < w: one dimension of LB_Keogh over all steps.
/// No reduction across lanes, so it vectorizes without -ffast-math.
inline void dtw_add_envelope_squares(float* DEEPSIG_DTW_RESTRICT acc, const float* DEEPSIG_DTW_RESTRICT x,
                                     const float* DEEPSIG_DTW_RESTRICT lo, const float* DEEPSIG_DTW_RESTRICT hi,
                                     std::size_t w) noexcept {
  for (std::size_t s = 0; s < w; ++s) {
    const float e = (std::max)(x[s] - hi[s], 0.0f) + (std::max)(lo[s] - x[s], 0.0f);
    acc[s] += e * e;
  }
}

#undef DEEPSIG_DTW_RESTRICT

/// LB_Keogh of a sequence given transposed (xt: dims x steps) against an envelope of as many
/// steps; per-step terms into per_step when not empty; acc is scratch. Slack applied.
inline double lb_keogh_transposed(const float* xt, const DtwEnvelope& envelope, std::span<double> per_step,
                                  std::vector<float>& acc) {
  const std::size_t steps = envelope.steps;
  acc.assign(steps, 0.0f);
  for (std::size_t d = 0; d < envelope.dims; ++d)
    dtw_add_envelope_squares(acc.data(), xt + d * steps, envelope.lower.data() + d * steps,
                             envelope.upper.data() + d * steps, steps);
  constexpr double keep = 1.0 - kDtwBoundSlack;
  double lb = 0.0;
  for (std::size_t s = 0; s < steps; ++s) {
    const double term = std::sqrt(static_cast<double>(acc[s]));
    if (!per_step.empty()) per_step[s] = term * keep;
    lb += term;
  }
  return lb * keep;
}

}  // namespace detail

inline double lb_keogh_frames(FrameSequence x, const DtwEnvelope& envelope, std::span<double> per_step) {
  if (envelope.steps != x.frames)
    throw std::invalid_argument("lb_keogh_frames: envelope has " + std::to_string(envelope.steps) +
                                " steps for a sequence of " + std::to_string(x.frames) + " frames");
  if (!per_step.empty() && per_step.size() != x.frames)
    throw std::invalid_argument("lb_keogh_frames: per_step has " + std::to_string(per_step.size()) +
                                " entries for a sequence of " + std::to_string(x.frames) + " frames");
  std::vector<float> xt, acc;
  detail::dtw_transpose_frames(x.data, x.frames, envelope.dims, xt);
  return detail::lb_keogh_transposed(xt.data(), envelope, per_step, acc);
}

namespace detail {

/// The cascade shared by dtw_knn_frames and DtwFrameIndex::knn. `candidate_envelope(c)` returns
/// candidate c's envelope for the query's rows and `candidate_transposed(c)` its frames as
/// dims x frames floats (built on demand or prepared).
template <class CandidateEnvelope, class CandidateTransposed>
std::vector<DtwNeighbor> dtw_cascade(FrameSequence query, std::span<const FrameSequence> candidates, std::size_t dims,
                                     std::size_t k, std::optional<std::size_t> band, bool use_lower_bounds,
                                     CandidateEnvelope&& candidate_envelope, CandidateTransposed&& candidate_transposed,
                                     DtwSearchStats* stats) {
  if (k == 0) throw std::invalid_argument("dtw_knn_frames: k must be at least 1");
  if (dims == 0) throw std::invalid_argument("dtw_knn_frames: dims must be at least 1");
  if (query.frames == 0) throw std::invalid_argument("dtw_knn_frames: empty query");
  DtwSearchStats local;
  DtwSearchStats& st = stats ? *stats : local;
  st = {};
  std::vector<DtwNeighbor> best;  // sorted by (cost, index), at most k
  best.reserve(k + 1);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  auto before = [](const DtwNeighbor& x, const DtwNeighbor& y) {
    return x.cost < y.cost || (x.cost == y.cost && x.index < y.index);
  };
  // Candidate c can still enter the top k if some cost >= lb would sort before the k-th entry:
  // lb < kth cost, or lb == kth cost and c's index is smaller.
  auto may_enter = [&](double lb, std::size_t c) {
    return best.size() < k || lb < best.back().cost || (lb == best.back().cost && c < best.back().index);
  };
  std::vector<double> rows(query.frames), remaining(query.frames);
  std::vector<float> dtw_row, query_t, acc;
  dtw_transpose_frames(query.data, query.frames, dims, query_t);
  DtwOptions dtw_opt;
  dtw_opt.band = band;
  auto full_dtw = [&](std::size_t c, double abandon, std::span<const double> rest) {
    dtw_opt.abandon_above = abandon;
    dtw_opt.remaining_rows = rest;
    const double cost =
        dtw_frames_transposed(query.data, query.frames, candidate_transposed(c), candidates[c].frames, dims, dtw_opt,
                              dtw_row)
            .cost;
    if (cost == kInf) {
      ++st.abandoned;
      return;
    }
    ++st.full;
    const DtwNeighbor nb{c, cost};
    if (best.size() == k && !before(nb, best.back())) return;
    best.insert(std::upper_bound(best.begin(), best.end(), nb, before), nb);
    if (best.size() > k) best.pop_back();
  };
  if (!use_lower_bounds) {
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (candidates[c].frames == 0) continue;
      ++st.candidates;
      full_dtw(c, kInf, {});
    }
    return best;
  }
  // Stage 1 for every candidate: the two cheap bounds (LB_Kim, LB_Keogh with the query's
  // envelope, built once per candidate length). Candidates are then visited in increasing
  // bound, so good matches come first, the k-th cost drops fast, and once a bound rules a
  // candidate out it rules out all that follow.
  struct Bound {
    double lb;
    std::size_t c;
    bool by_kim;
  };
  std::vector<Bound> order;
  order.reserve(candidates.size());
  DtwEnvelope query_env;
  std::size_t query_env_len = 0;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const FrameSequence cand = candidates[c];
    if (cand.frames == 0) continue;
    ++st.candidates;
    if (query_env_len != cand.frames) {
      query_env = dtw_column_envelope(query, dims, cand.frames, band);
      query_env_len = cand.frames;
    }
    const double kim = lb_kim_frames(query, cand, dims);
    const double keogh = lb_keogh_transposed(candidate_transposed(c), query_env, {}, acc);
    order.push_back({(std::max)(kim, keogh), c, kim >= keogh});
  }
  std::sort(order.begin(), order.end(), [](const Bound& x, const Bound& y) {
    return x.lb < y.lb || (x.lb == y.lb && x.c < y.c);
  });
  for (std::size_t o = 0; o < order.size(); ++o) {
    const Bound b = order[o];
    if (!may_enter(b.lb, b.c)) {
      // Sorted by bound: every later candidate has a bound at least as large; those of equal
      // bound and larger index are out too, those of equal bound and smaller index are checked.
      if (b.by_kim) ++st.pruned_kim; else ++st.pruned_keogh_query;
      continue;
    }
    if (best.size() < k) {
      full_dtw(b.c, kInf, {});
      continue;
    }
    // Stage 2: LB_Keogh with the candidate's envelope, whose per-row terms then bound what the
    // rows still to come add, so DTW abandons as early as the bounds allow.
    const double lb = lb_keogh_transposed(query_t.data(), candidate_envelope(b.c), rows, acc);
    if (!may_enter(lb, b.c)) {
      ++st.pruned_keogh_candidate;
      continue;
    }
    double suffix = 0.0;
    for (std::size_t i = query.frames; i-- > 0;) {
      remaining[i] = suffix;
      suffix += rows[i];
    }
    full_dtw(b.c, best.back().cost, remaining);
  }
  return best;
}

}  // namespace detail

inline std::vector<DtwNeighbor> dtw_knn_frames(FrameSequence query, std::span<const FrameSequence> candidates,
                                               std::size_t dims, const DtwSearchOptions& options,
                                               DtwSearchStats* stats) {
  DtwEnvelope env;
  auto envelope = [&](std::size_t c) -> const DtwEnvelope& {
    env = dtw_row_envelope(candidates[c], dims, query.frames, options.band);
    return env;
  };
  std::vector<float> bt;
  auto transposed = [&](std::size_t c) -> const float* {
    detail::dtw_transpose_frames(candidates[c].data, candidates[c].frames, dims, bt);
    return bt.data();
  };
  return detail::dtw_cascade(query, candidates, dims, options.k, options.band, options.use_lower_bounds, envelope,
                             transposed, stats);
}

inline DtwFrameIndex::DtwFrameIndex(std::span<const FrameSequence> candidates, std::size_t dims,
                                    std::size_t query_frames, std::optional<std::size_t> band)
    : candidates_(candidates.begin(), candidates.end()), dims_(dims), query_frames_(query_frames), band_(band) {
  if (dims == 0) throw std::invalid_argument("DtwFrameIndex: dims must be at least 1");
  if (query_frames == 0) throw std::invalid_argument("DtwFrameIndex: query_frames must be at least 1");
  envelopes_.resize(candidates_.size());
  transposed_.resize(candidates_.size());
  for (std::size_t c = 0; c < candidates_.size(); ++c) {
    if (candidates_[c].frames == 0) continue;
    envelopes_[c] = dtw_row_envelope(candidates_[c], dims, query_frames, band);
    detail::dtw_transpose_frames(candidates_[c].data, candidates_[c].frames, dims, transposed_[c]);
  }
}

inline std::vector<DtwNeighbor> DtwFrameIndex::knn(FrameSequence query, std::size_t k, DtwSearchStats* stats,
                                                   bool use_lower_bounds) const {
  if (query.frames != query_frames_)
    throw std::invalid_argument("DtwFrameIndex::knn: the index was built for queries of " +
                                std::to_string(query_frames_) + " frames, got " + std::to_string(query.frames));
  auto envelope = [&](std::size_t c) -> const DtwEnvelope& { return envelopes_[c]; };
  auto transposed = [&](std::size_t c) -> const float* { return transposed_[c].data(); };
  return detail::dtw_cascade(query, candidates_, dims_, k, band_, use_lower_bounds, envelope, transposed, stats);
}

DEEPSIG_END_NAMESPACE
