// deepsig: channel weights learned from labels, measured honestly by nested leave-one-out.
//
// Eq. 5 of Wang & Neff weights each channel's Hamming distance; which weights serve a task
// depends on the task (travelling motions want the path, exercises in place do not), so
// learn_channel_weights picks them from a labelled set:
//   - the search: coordinate ascent over a grid of values (WeightSearch::grid). Starting from
//     `start`, each channel in turn takes the grid value that maximizes the mean leave-one-out
//     P@k of the set; sweeps repeat until one changes nothing (at most WeightSearch::passes).
//     A change must raise the score: ties keep the current value. Channels whose start weight
//     is 0 (masked out) stay 0.
//   - the honest score: choosing weights on the labels and scoring on the same labels would
//     report the fit, not what a new query gets. So every query q is ranked with weights chosen
//     by the same search on the other items only: q is neither a query nor a candidate of the
//     search that chooses its weights (nested leave-one-out). LearnedWeights::nested holds those
//     scores; LearnedWeights::weights are chosen with every item, for use on new queries.
//
// The distances come from the caller: matrix_for(weights) returns the n x n row-major distance
// matrix of those weights (for example clip matching with WeightedCodeDistance, or the sum of
// per-channel Hamming matrices). The search asks for one matrix per distinct weight vector it
// visits and caches its scores, so the searches of the n held-out queries share the vectors
// they have in common: 774 matrices for clip matching on the 77 Bandai clips of
// docs/evaluation.md (LearnedWeights::matrices; `eval retrieval --learn-weights --json` prints
// it), where each held-out search alone visits up to 1 + 3 x 6 x 5.
//
// Scores use the tie-aware P@k of eval/metrics.hpp; the nested scores are evaluate_leave_one_out
// on the distances of each query's own weights, so they compare directly with a fixed-weight row.
#pragma once

#include <cstddef>
#include <map>
#include <span>
#include <utility>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/eval/metrics.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// How learn_channel_weights searches.
struct WeightSearch {
  /// The values a weight may take (each finite and >= 0; at least one).
  std::vector<double> grid = {0.0, 0.5, 1.0, 2.0, 4.0, 8.0};
  /// At most this many sweeps over the channels (>= 1).
  std::size_t passes = 3;
  /// The cut-off whose mean P@k the search maximizes (>= 1).
  std::size_t k = 7;
};

/// What learn_channel_weights found.
struct LearnedWeights {
  /// Weights chosen with every labelled item (pass these to query or match).
  std::vector<double> weights;
  /// Leave-one-out scores of the set, every query ranked with weights chosen without it.
  RetrievalScores nested;
  /// The distinct weight vectors the held-out searches chose, with how many queries chose each,
  /// most chosen first (ties in vector order).
  std::vector<std::pair<std::vector<double>, std::size_t>> chosen;
  /// Distance matrices requested from matrix_for.
  std::size_t matrices = 0;
};

/// matrix_for(std::span<const double> weights) -> std::vector<double> of n * n distances
/// (row = query, the diagonal is never read).
template <class F>
concept WeightedMatrixFunction = requires(const F& f, std::span<const double> w) {
  { f(w) } -> std::convertible_to<std::vector<double>>;
};

/// Learns channel weights on n labelled items (labels and groups as for
/// evaluate_leave_one_out) starting from `start` (one weight per channel, finite, >= 0, not all
/// 0), and scores them by nested leave-one-out (header comment). `threads` is passed to the final
/// evaluate_leave_one_out; the search itself is sequential and deterministic, so the result does
/// not depend on it. Throws deepsig::error for an empty grid or start, a weight or grid value that
/// is negative or not finite, all-zero start weights, passes or k of 0, labels or groups of
/// another size, or a matrix of another size than n * n. Time: O(M n^2 log n) plus the M
/// matrices, M = LearnedWeights::matrices; memory O(M n) plus one matrix per distinct choice.
template <WeightedMatrixFunction MatrixFor>
[[nodiscard]] LearnedWeights learn_channel_weights(std::size_t n, std::span<const double> start,
                                                   const MatrixFor& matrix_for, std::span<const int> labels,
                                                   std::span<const int> groups, const WeightSearch& search = {},
                                                   unsigned threads = 1);

DEEPSIG_END_NAMESPACE

#include "deepsig/eval/detail/weights_impl.hpp"
