// deepsig: implementation of eval/weights.hpp. Included at the end of weights.hpp; do not include
// directly.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include "deepsig/eval/weights.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

// One candidate of a query in the search: its distance, whether it is relevant, and its item.
struct SearchCandidate {
  double distance = 0.0;
  bool relevant = false;
  std::size_t item = 0;
};

// Tie-aware P@k (eval/metrics.hpp, straddling_precision) of candidates sorted by distance,
// without candidate `skip` (an index into `sorted`; sorted.size() for none). It stops at the
// tie group that reaches rank k.
inline double sorted_precision_at(const std::vector<SearchCandidate>& sorted, std::size_t k, std::size_t skip) {
  std::size_t before = 0, relevant_before = 0;
  for (std::size_t g = 0; g < sorted.size();) {
    std::size_t end = g, t = 0, r = 0;
    for (; end < sorted.size() && sorted[end].distance == sorted[g].distance; ++end) {
      if (end == skip) continue;
      ++t;
      r += sorted[end].relevant ? 1u : 0u;
    }
    if (t > 0 && k <= before + t) return straddling_precision(before, relevant_before, t, r, k);
    before += t;
    relevant_before += r;
    g = end;
  }
  return static_cast<double>(relevant_before) / static_cast<double>(k);  // fewer than k candidates
}

// The search's view of one distance matrix: the summed P@k of all queries (all), and for each
// item q the summed P@k of the other queries with q removed from every candidate list
// (without[q]).
struct WeightScores {
  double all = 0.0;
  std::vector<double> without;
};

inline WeightScores weight_scores(std::size_t n, const std::vector<double>& d, std::span<const int> labels,
                                  std::span<const int> groups, std::size_t k) {
  WeightScores out;
  out.without.assign(n, 0.0);
  std::vector<double> own(n, 0.0);
  std::vector<SearchCandidate> sorted;
  for (std::size_t r = 0; r < n; ++r) {
    if (labels[r] < 0) continue;
    sorted.clear();
    for (std::size_t j = 0; j < n; ++j) {
      if (j == r || (!groups.empty() && groups[j] == groups[r])) continue;
      const double v = d[r * n + j];
      if (std::isnan(v)) throw error("learn_channel_weights: a distance is NaN");
      sorted.push_back({v, labels[j] == labels[r], j});
    }
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const SearchCandidate& a, const SearchCandidate& b) { return a.distance < b.distance; });
    const double base = sorted_precision_at(sorted, k, sorted.size());
    own[r] = base;
    out.all += base;
    // Removing a candidate changes this query's P@k only if it lies in a tie group that reaches
    // into the top k: at a distance no larger than the k-th candidate's.
    if (sorted.empty()) continue;
    const double edge = sorted[(std::min)(k, sorted.size()) - 1].distance;
    for (std::size_t i = 0; i < sorted.size() && sorted[i].distance <= edge; ++i) {
      out.without[sorted[i].item] += sorted_precision_at(sorted, k, i) - base;
    }
  }
  for (std::size_t q = 0; q < n; ++q) out.without[q] += out.all - own[q];
  return out;
}

// Coordinate ascent from `w` over the grid (eval/weights.hpp), maximizing score(weights); the
// channels that start at 0 are not searched.
template <class Score>
std::vector<double> coordinate_search(std::vector<double> w, const WeightSearch& search, const Score& score) {
  std::vector<bool> searched(w.size());
  for (std::size_t c = 0; c < w.size(); ++c) searched[c] = w[c] > 0.0;
  double best = score(w);
  for (std::size_t pass = 0; pass < search.passes; ++pass) {
    bool changed = false;
    for (std::size_t c = 0; c < w.size(); ++c) {
      if (!searched[c]) continue;
      const double current = w[c];
      double pick = current;
      for (const double g : search.grid) {
        if (g == current) continue;
        w[c] = g;
        bool any = false;
        for (const double x : w) any = any || x > 0.0;
        if (any) {
          const double s = score(w);
          if (s > best + 1e-12) {
            best = s;
            pick = g;
          }
        }
        w[c] = current;
      }
      if (pick != current) changed = true;
      w[c] = pick;
    }
    if (!changed) break;
  }
  return w;
}

}  // namespace detail

template <WeightedMatrixFunction MatrixFor>
LearnedWeights learn_channel_weights(std::size_t n, std::span<const double> start, const MatrixFor& matrix_for,
                                     std::span<const int> labels, std::span<const int> groups,
                                     const WeightSearch& search, unsigned threads) {
  detail::check_label_sizes(n, labels, groups, "learn_channel_weights");
  if (start.empty()) throw error("learn_channel_weights: no channels (the start weights are empty)");
  if (search.grid.empty()) throw error("learn_channel_weights: the grid of weight values is empty");
  if (search.passes == 0) throw error("learn_channel_weights: passes must be at least 1");
  if (search.k == 0) throw error("learn_channel_weights: k must be at least 1");
  auto check = [](double v, const std::string& what) {
    if (!std::isfinite(v) || v < 0.0) {
      throw error("learn_channel_weights: " + what + " is " + std::to_string(v) + " (must be finite and >= 0)");
    }
  };
  bool any = false;
  for (std::size_t c = 0; c < start.size(); ++c) {
    check(start[c], "the start weight of channel " + std::to_string(c));
    any = any || start[c] > 0.0;
  }
  if (!any) throw error("learn_channel_weights: every start weight is 0");
  for (const double g : search.grid) check(g, "a grid value");

  LearnedWeights out;
  std::map<std::vector<double>, detail::WeightScores> cache;
  auto scores = [&](const std::vector<double>& w) -> const detail::WeightScores& {
    auto it = cache.find(w);
    if (it != cache.end()) return it->second;
    const std::vector<double> d = matrix_for(std::span<const double>(w));
    ++out.matrices;
    if (d.size() != n * n) {
      throw error("learn_channel_weights: matrix_for returned " + std::to_string(d.size()) + " distances for " +
                  std::to_string(n) + " x " + std::to_string(n) + " items");
    }
    return cache.emplace(w, detail::weight_scores(n, d, labels, groups, search.k)).first->second;
  };
  const std::vector<double> from(start.begin(), start.end());
  out.weights = detail::coordinate_search(from, search, [&](const std::vector<double>& w) { return scores(w).all; });

  // Each query's weights, chosen without it.
  std::vector<std::vector<double>> distinct;
  std::vector<std::size_t> pick(n, 0), count;
  for (std::size_t q = 0; q < n; ++q) {
    if (labels[q] < 0) continue;
    const std::vector<double> w =
        detail::coordinate_search(from, search, [&](const std::vector<double>& x) { return scores(x).without[q]; });
    const auto it = std::find(distinct.begin(), distinct.end(), w);
    pick[q] = static_cast<std::size_t>(it - distinct.begin());
    if (it == distinct.end()) {
      distinct.push_back(w);
      count.push_back(0);
    }
    ++count[pick[q]];
  }
  std::vector<std::vector<double>> matrices;
  for (const std::vector<double>& w : distinct) {
    matrices.push_back(matrix_for(std::span<const double>(w)));
    ++out.matrices;
  }
  out.nested = evaluate_leave_one_out(
      n, [&](std::size_t q, std::size_t j) { return matrices[pick[q]][q * n + j]; }, labels, groups, threads);
  for (std::size_t i = 0; i < distinct.size(); ++i) out.chosen.emplace_back(distinct[i], count[i]);
  std::stable_sort(out.chosen.begin(), out.chosen.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
  return out;
}

DEEPSIG_END_NAMESPACE
