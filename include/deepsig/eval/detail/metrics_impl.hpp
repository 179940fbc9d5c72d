// deepsig: implementation of eval/metrics.hpp. Included at the end of metrics.hpp; do not include
// directly.
#pragma once

#include <algorithm>
#include <cmath>
#include <exception>
#include <thread>

#include "deepsig/eval/metrics.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

// 1, 7 and the extra cut-offs, ascending and unique; throws for k == 0.
inline std::vector<std::size_t> retrieval_cutoffs(std::span<const std::size_t> extra) {
  std::vector<std::size_t> ks = {1, 7};
  for (const std::size_t k : extra) {
    if (k == 0) throw error("retrieval metrics: a cut-off k must be at least 1");
    ks.push_back(k);
  }
  std::sort(ks.begin(), ks.end());
  ks.erase(std::unique(ks.begin(), ks.end()), ks.end());
  return ks;
}

// Throws deepsig::error, naming `who`, unless there is a label per item and groups are empty or
// one per item.
inline void check_label_sizes(std::size_t n, std::span<const int> labels, std::span<const int> groups,
                              const char* who) {
  if (labels.size() != n) {
    throw error(std::string(who) + ": " + std::to_string(labels.size()) + " labels for " + std::to_string(n) +
                " items");
  }
  if (!groups.empty() && groups.size() != n) {
    throw error(std::string(who) + ": " + std::to_string(groups.size()) + " groups for " + std::to_string(n) +
                " items (pass none or one per item)");
  }
}

// P@k when the tie group that straddles rank k holds t candidates, r of them relevant, after
// `before` candidates of which `relevant_before` are relevant (before < k <= before + t): the
// k - before slots of the group inside the top k hold r / t relevant items each, in expectation.
inline double straddling_precision(std::size_t before, std::size_t relevant_before, std::size_t t, std::size_t r,
                                   std::size_t k) {
  const double inside = static_cast<double>(r) * static_cast<double>(k - before) / static_cast<double>(t);
  return (static_cast<double>(relevant_before) + inside) / static_cast<double>(k);
}

// Scores one query from (distance, relevant) pairs; `items` is reordered (sorted by distance).
// precision must have ks.size() elements. Returns the number of relevant candidates. The order
// inside a tie group is irrelevant: only the group sizes and relevant counts enter the formulas.
inline std::size_t score_items(std::vector<std::pair<double, bool>>& items, std::span<const std::size_t> ks,
                               double& average_precision, std::span<double> precision) {
  for (const auto& it : items) {
    if (std::isnan(it.first)) throw error("retrieval metrics: a distance is NaN");
  }
  std::sort(items.begin(), items.end(),
            [](const std::pair<double, bool>& a, const std::pair<double, bool>& b) { return a.first < b.first; });
  const std::size_t n = items.size();
  std::size_t total_relevant = 0;
  for (const auto& it : items) total_relevant += it.second ? 1u : 0u;

  for (double& p : precision) p = -1.0;  // not yet set
  double ap_sum = 0.0;
  std::size_t before = 0;           // s: candidates strictly closer than the current group
  std::size_t relevant_before = 0;  // R_before
  for (std::size_t g = 0; g < n;) {
    // (The group always holds items[g] itself, so the walk advances even on values that
    // compare unequal to themselves.)
    std::size_t end = g + 1;
    std::size_t r = items[g].second ? 1u : 0u;
    while (end < n && items[end].first == items[g].first) {
      r += items[end].second ? 1u : 0u;
      ++end;
    }
    const std::size_t t = end - g;
    const double rd = static_cast<double>(r), td = static_cast<double>(t);
    const double rb = static_cast<double>(relevant_before);
    for (std::size_t q = 0; q < ks.size(); ++q) {
      const std::size_t k = ks[q];
      if (k > before && k <= before + t) {
        precision[q] = straddling_precision(before, relevant_before, t, r, k);
      }
    }
    if (r > 0) {
      const double share = rd / td;
      const double slope = t > 1 ? (rd - 1.0) / (td - 1.0) : 0.0;
      for (std::size_t i = before + 1; i <= before + t; ++i) {
        const double earlier_in_group = static_cast<double>(i - before - 1) * slope;
        ap_sum += share * (rb + 1.0 + earlier_in_group) / static_cast<double>(i);
      }
    }
    before += t;
    relevant_before += r;
    g = end;
  }
  for (std::size_t q = 0; q < ks.size(); ++q) {
    if (precision[q] < 0.0) precision[q] = static_cast<double>(total_relevant) / static_cast<double>(ks[q]);
  }
  average_precision = total_relevant > 0 ? ap_sum / static_cast<double>(total_relevant) : 0.0;
  return total_relevant;
}

}  // namespace detail

inline QueryScores score_query(std::span<const double> distances, std::span<const bool> relevant,
                               std::span<const std::size_t> ks) {
  if (distances.size() != relevant.size()) {
    throw error("score_query: " + std::to_string(distances.size()) + " distances but " +
                std::to_string(relevant.size()) + " relevance flags");
  }
  for (const std::size_t k : ks) {
    if (k == 0) throw error("score_query: a cut-off k must be at least 1");
  }
  std::vector<std::pair<double, bool>> items(distances.size());
  for (std::size_t j = 0; j < items.size(); ++j) items[j] = {distances[j], relevant[j]};
  QueryScores out;
  out.precision.resize(ks.size());
  out.relevant = detail::score_items(items, ks, out.average_precision, out.precision);
  return out;
}

template <DistanceFunction Dist>
RetrievalScores evaluate_leave_one_out(std::size_t n, const Dist& dist, std::span<const int> labels,
                                       std::span<const int> groups, unsigned threads,
                                       std::span<const std::size_t> extra_ks) {
  detail::check_label_sizes(n, labels, groups, "evaluate_leave_one_out");
  const std::vector<std::size_t> ks = detail::retrieval_cutoffs(extra_ks);
  const std::size_t nk = ks.size();

  // Per-query results, written by exactly one worker each and summed in query order below.
  enum : unsigned char { kNotQuery = 0, kScored = 1, kSkipped = 2 };
  std::vector<unsigned char> status(n, kNotQuery);
  std::vector<double> ap(n, 0.0), prec(n * nk, 0.0);

  auto run_block = [&](std::size_t first, std::size_t last) {
    std::vector<std::pair<double, bool>> items;
    items.reserve(n);
    for (std::size_t q = first; q < last; ++q) {
      if (labels[q] < 0) continue;
      items.clear();
      for (std::size_t j = 0; j < n; ++j) {
        if (j == q) continue;
        if (!groups.empty() && groups[j] == groups[q]) continue;
        items.emplace_back(static_cast<double>(dist(q, j)), labels[j] == labels[q]);
      }
      const std::size_t rel = detail::score_items(items, ks, ap[q], std::span<double>(prec).subspan(q * nk, nk));
      status[q] = rel > 0 ? kScored : kSkipped;
    }
  };

  const std::size_t workers = (std::max)(std::size_t{1}, (std::min)(static_cast<std::size_t>(threads), n));
  if (workers == 1) {
    run_block(0, n);
  } else {
    std::vector<std::exception_ptr> errors(workers);
    auto guarded = [&](std::size_t w) {
      try {
        run_block(w * n / workers, (w + 1) * n / workers);
      } catch (...) {
        errors[w] = std::current_exception();
      }
    };
    {
      std::vector<std::jthread> pool;
      pool.reserve(workers - 1);
      for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(guarded, w);
      guarded(0);
    }  // joined here
    for (const std::exception_ptr& e : errors) {
      if (e) std::rethrow_exception(e);
    }
  }

  RetrievalScores out;
  std::vector<double> sums(nk, 0.0);
  double ap_sum = 0.0;
  for (std::size_t q = 0; q < n; ++q) {
    if (status[q] == kSkipped) ++out.skipped;
    if (status[q] != kScored) continue;
    ++out.queries;
    ap_sum += ap[q];
    for (std::size_t i = 0; i < nk; ++i) sums[i] += prec[q * nk + i];
  }
  const double denom = out.queries > 0 ? static_cast<double>(out.queries) : 1.0;
  out.map = ap_sum / denom;
  out.p_at_k.reserve(nk);
  for (std::size_t i = 0; i < nk; ++i) out.p_at_k.emplace_back(ks[i], sums[i] / denom);
  out.p_at_1 = out.precision_at(1);
  out.p_at_7 = out.precision_at(7);

  // Per label, in query order as above (so identical for every thread count).
  const auto at = [&](std::size_t k) {
    return static_cast<std::size_t>(std::find(ks.begin(), ks.end(), k) - ks.begin());
  };
  const std::size_t i1 = at(1), i7 = at(7);
  std::vector<int> seen;
  for (std::size_t q = 0; q < n; ++q) {
    if (status[q] == kScored) seen.push_back(labels[q]);
  }
  std::sort(seen.begin(), seen.end());
  seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
  out.per_label.resize(seen.size());
  for (std::size_t l = 0; l < seen.size(); ++l) out.per_label[l].label = seen[l];
  for (std::size_t q = 0; q < n; ++q) {
    if (status[q] != kScored) continue;
    LabelScores& ls = out.per_label[static_cast<std::size_t>(std::lower_bound(seen.begin(), seen.end(), labels[q]) -
                                                            seen.begin())];
    ++ls.queries;
    ls.p_at_1 += prec[q * nk + i1];
    ls.p_at_7 += prec[q * nk + i7];
    ls.map += ap[q];
  }
  for (LabelScores& s : out.per_label) {
    const double count = static_cast<double>(s.queries);
    s.p_at_1 /= count;
    s.p_at_7 /= count;
    s.map /= count;
  }
  return out;
}

inline RetrievalScores evaluate_leave_one_out(MatrixView<const float> d, std::span<const int> labels,
                                              std::span<const int> groups, unsigned threads,
                                              std::span<const std::size_t> extra_ks) {
  if (d.rows() != d.cols()) {
    throw error("evaluate_leave_one_out: the distance matrix is " + std::to_string(d.rows()) + " x " +
                std::to_string(d.cols()) + ", not square");
  }
  return evaluate_leave_one_out(
      d.rows(), [d](std::size_t i, std::size_t j) { return static_cast<double>(d(i, j)); }, labels, groups, threads,
      extra_ks);
}

inline RetrievalScores evaluate_leave_one_out(std::size_t n, std::span<const double> d, std::span<const int> labels,
                                              std::span<const int> groups, unsigned threads,
                                              std::span<const std::size_t> extra_ks) {
  if (d.size() != n * n) {
    throw error("evaluate_leave_one_out: " + std::to_string(d.size()) + " distances for " + std::to_string(n) +
                " x " + std::to_string(n) + " items");
  }
  return evaluate_leave_one_out(
      n, [d, n](std::size_t i, std::size_t j) { return d[i * n + j]; }, labels, groups, threads, extra_ks);
}

DEEPSIG_END_NAMESPACE
