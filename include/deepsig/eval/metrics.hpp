// deepsig: retrieval metrics for the evaluation (precision at k, mean average precision),
// computed honestly in the presence of tied distances.
//
// The evaluation protocol: every labelled segment queries all others; a candidate is relevant
// when it carries the query's label; P@1, P@7 (the paper's seven results, Wang & Neff section 5)
// and mAP are averaged over the queries. Hamming distances between 160-bit codes take at most
// 161 values, so most rankings are full of ties. Breaking them by index would reward a method
// whenever same-class segments have neighbouring indices (they do: segments of one clip are
// stored together), and breaking them by anything else is arbitrary. So every score here is the
// EXPECTED value of the textbook score when the items of each tie group (candidates at exactly
// the same distance) are put in a uniformly random order (McSherry & Najork, "Computing
// information retrieval performance measures efficiently in the presence of tied scores",
// ECIR 2008). Without ties this is the textbook value.
//
// For one query with candidates sorted by distance into tie groups, let a tie group hold t
// candidates of which r are relevant, with s candidates and R_before relevant ones strictly
// closer:
//   P@k = (relevant strictly before the group straddling rank k
//          + r * (k - s) / t for that group) / k                     (k - s of its t slots lie in the top k)
//   AP  = (1/R) * sum over groups, over positions i = s+1..s+t of
//         (r / t) * (R_before + 1 + (i - s - 1) * (r - 1) / (t - 1)) / i
// where R is the number of relevant candidates (the t == 1 term has no (r-1)/(t-1) part). The AP
// formula is the expectation of rel(i) * precision(i) at each position, which is exact because
// AP is linear in those terms. P@k with k larger than the number of candidates counts the
// missing ranks as non-relevant (denominator k).
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/math/matrix.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Scores of one query (tie-aware expectations, see the header comment).
struct QueryScores {
  /// Average precision; 0 when there is no relevant candidate.
  double average_precision = 0.0;
  /// precision[i] = P@ks[i] for the ks passed to score_query.
  std::vector<double> precision;
  /// Number of relevant candidates.
  std::size_t relevant = 0;
};

/// Scores one query. `distances[j]` is candidate j's distance (smaller is better; equal values
/// form a tie group, compared exactly), `relevant[j]` says whether it is relevant; `ks` are the
/// cut-offs (each >= 1). Throws deepsig::error if the sizes differ, if a distance is NaN or if a
/// k is 0. O(n log n) time; allocates O(n).
[[nodiscard]] inline QueryScores score_query(std::span<const double> distances, std::span<const bool> relevant,
                                             std::span<const std::size_t> ks);

/// Mean scores over the queries of one label (RetrievalScores::per_label): which classes a
/// method finds and which it misses.
struct LabelScores {
  /// The label (a value of `labels`, >= 0).
  int label = 0;
  /// Queries of this label that were scored.
  std::size_t queries = 0;
  /// Mean P@1, P@7 and average precision over those queries.
  double p_at_1 = 0.0;
  double p_at_7 = 0.0;
  double map = 0.0;
};

/// Mean scores over the queries of an evaluation.
struct RetrievalScores {
  /// Mean P@1.
  double p_at_1 = 0.0;
  /// Mean P@7 (the paper shows seven results).
  double p_at_7 = 0.0;
  /// Mean average precision.
  double map = 0.0;
  /// Number of queries averaged (labelled items with at least one relevant candidate).
  std::size_t queries = 0;
  /// Labelled items skipped because no candidate was relevant.
  std::size_t skipped = 0;
  /// (k, mean P@k) for 1, 7 and every extra k requested, ascending in k, without repeats.
  std::vector<std::pair<std::size_t, double>> p_at_k;
  /// The same means for each label with at least one scored query, ascending in label. Their
  /// query-weighted average is the overall mean.
  std::vector<LabelScores> per_label;

  /// Mean P@k for a k in p_at_k; throws std::out_of_range for a k that was not computed.
  [[nodiscard]] double precision_at(std::size_t k) const {
    for (const auto& [kk, v] : p_at_k) {
      if (kk == k) return v;
    }
    throw std::out_of_range("RetrievalScores::precision_at: P@" + std::to_string(k) + " was not computed");
  }
};

/// A distance between items i and j of an evaluation set (i != j), as a double. It is called
/// concurrently from several threads when threads > 1, so it must not modify shared state.
template <class F>
concept DistanceFunction = std::copy_constructible<F> && requires(const F& f, std::size_t i, std::size_t j) {
  { f(i, j) } -> std::convertible_to<double>;
};

/// Leave-one-out retrieval over n items. Every item q with labels[q] >= 0 queries all other
/// items j, except those with groups[j] == groups[q] when `groups` is non-empty (for example
/// the other segments of the query's own trial). Candidate j is relevant when labels[j] ==
/// labels[q]; unlabelled items (label -1, any negative label) are never queries and never
/// relevant but remain candidates (they push relevant items down). A query with no relevant
/// candidate is skipped (counted in `skipped`, not in the means). `dist(q, j)` is called once
/// for every query and candidate, never with q == j; it need not be symmetric.
/// `extra_ks` adds cut-offs to RetrievalScores::p_at_k (P@1 and P@7 are always computed).
/// `threads` (0 or 1 = the caller only) std::jthread workers split the queries into contiguous
/// blocks; per-query scores are summed in query order afterwards, so the result is identical
/// for every thread count. An exception thrown by `dist` is rethrown (the first in query order).
/// Throws deepsig::error if labels.size() != n, groups is neither empty nor of size n, a
/// distance is NaN, or a k is 0. O(n^2 log n) time; allocates O(n) per thread.
template <DistanceFunction Dist>
[[nodiscard]] RetrievalScores evaluate_leave_one_out(std::size_t n, const Dist& dist, std::span<const int> labels,
                                                     std::span<const int> groups, unsigned threads = 1,
                                                     std::span<const std::size_t> extra_ks = {});

/// The same on a precomputed n x n distance matrix: distance(q, j) = d(q, j) (row = query; the
/// diagonal is never read). Precondition: d is square (else throws deepsig::error).
[[nodiscard]] inline RetrievalScores evaluate_leave_one_out(MatrixView<const float> d, std::span<const int> labels,
                                                            std::span<const int> groups, unsigned threads = 1,
                                                            std::span<const std::size_t> extra_ks = {});

/// The same on a row-major n x n matrix of doubles (d.size() == n * n, else deepsig::error).
[[nodiscard]] inline RetrievalScores evaluate_leave_one_out(std::size_t n, std::span<const double> d,
                                                            std::span<const int> labels, std::span<const int> groups,
                                                            unsigned threads = 1,
                                                            std::span<const std::size_t> extra_ks = {});

DEEPSIG_END_NAMESPACE

#include "deepsig/eval/detail/metrics_impl.hpp"
