// Tests for deepsig/eval/metrics.hpp: textbook values without ties, tie-aware expectations
// against brute force over all tie orders, leave-one-out bookkeeping (groups, unlabelled items,
// skipped queries), thread-count independence, matrix overloads and input validation.
#include <deepsig/eval/metrics.hpp>
#include <deepsig/math/random.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <numeric>
#include <set>
#include <stdexcept>
#include <thread>

namespace {

using deepsig::QueryScores;
using deepsig::RetrievalScores;

constexpr std::array<std::size_t, 5> kKs = {1, 2, 3, 5, 7};

// Textbook P@k (denominator k) and AP for relevance flags in ranked order.
void textbook(const std::vector<bool>& ranked, std::span<const std::size_t> ks, std::vector<double>& prec,
              double& ap) {
  prec.assign(ks.size(), 0.0);
  std::size_t total = 0;
  for (bool b : ranked) total += b ? 1u : 0u;
  for (std::size_t q = 0; q < ks.size(); ++q) {
    std::size_t hits = 0;
    for (std::size_t i = 0; i < (std::min)(ks[q], ranked.size()); ++i) hits += ranked[i] ? 1u : 0u;
    prec[q] = static_cast<double>(hits) / static_cast<double>(ks[q]);
  }
  double sum = 0.0;
  std::size_t hits = 0;
  for (std::size_t i = 0; i < ranked.size(); ++i) {
    if (!ranked[i]) continue;
    ++hits;
    sum += static_cast<double>(hits) / static_cast<double>(i + 1);
  }
  ap = total > 0 ? sum / static_cast<double>(total) : 0.0;
}

// The mean textbook scores over all n! tie-breaking orders (each order of every tie group is
// produced n! / prod(t_g!) times, so this is the uniform average over tie orders).
void brute_force(const std::vector<double>& dist, const std::vector<bool>& rel, std::vector<double>& prec,
                 double& ap) {
  const std::size_t n = dist.size();
  std::vector<std::size_t> tiebreak(n);
  std::iota(tiebreak.begin(), tiebreak.end(), std::size_t{0});
  prec.assign(kKs.size(), 0.0);
  ap = 0.0;
  std::size_t count = 0;
  do {
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return dist[a] != dist[b] ? dist[a] < dist[b] : tiebreak[a] < tiebreak[b];
    });
    std::vector<bool> ranked(n);
    for (std::size_t i = 0; i < n; ++i) ranked[i] = rel[order[i]];
    std::vector<double> p;
    double a = 0.0;
    textbook(ranked, kKs, p, a);
    for (std::size_t q = 0; q < p.size(); ++q) prec[q] += p[q];
    ap += a;
    ++count;
  } while (std::next_permutation(tiebreak.begin(), tiebreak.end()));
  for (double& p : prec) p /= static_cast<double>(count);
  ap /= static_cast<double>(count);
}

QueryScores score(const std::vector<double>& dist, const std::vector<bool>& rel) {
  std::unique_ptr<bool[]> flags(new bool[rel.size()]);
  for (std::size_t i = 0; i < rel.size(); ++i) flags[i] = rel[i];
  return deepsig::score_query(dist, std::span<const bool>(flags.get(), rel.size()), kKs);
}

TEST(ScoreQuery, NoTiesMatchesTextbook) {
  // Ranked relevance 1 0 1 0 0 1 (distances given out of order).
  const std::vector<double> dist = {0.6, 0.1, 0.5, 0.3, 0.2, 0.4};
  const std::vector<bool> rel = {true, true, false, true, false, false};
  const QueryScores s = score(dist, rel);
  EXPECT_EQ(s.relevant, 3u);
  EXPECT_DOUBLE_EQ(s.precision[0], 1.0);        // P@1
  EXPECT_DOUBLE_EQ(s.precision[1], 0.5);        // P@2
  EXPECT_DOUBLE_EQ(s.precision[2], 2.0 / 3.0);  // P@3
  EXPECT_DOUBLE_EQ(s.precision[3], 2.0 / 5.0);  // P@5
  EXPECT_DOUBLE_EQ(s.precision[4], 3.0 / 7.0);  // P@7: only 6 candidates, denominator 7
  EXPECT_DOUBLE_EQ(s.average_precision, (1.0 + 2.0 / 3.0 + 3.0 / 6.0) / 3.0);
}

TEST(ScoreQuery, AllTiedIsTheExpectationNotTheIndexOrder) {
  // Four tied candidates, the first (by index) relevant: index tie-breaking would give P@1 = 1.
  const std::vector<double> dist = {2.0, 2.0, 2.0, 2.0};
  const std::vector<bool> rel = {true, false, false, false};
  const QueryScores s = score(dist, rel);
  EXPECT_DOUBLE_EQ(s.precision[0], 0.25);
  EXPECT_DOUBLE_EQ(s.precision[1], (1.0 * 2.0 / 4.0) / 2.0);  // half the group is in the top 2
  EXPECT_DOUBLE_EQ(s.average_precision, (1.0 + 1.0 / 2 + 1.0 / 3 + 1.0 / 4) / 4.0);
  // Two relevant among three tied after one non-relevant winner.
  const QueryScores t = score({0.0, 1.0, 1.0, 1.0}, {false, true, true, false});
  // P@2: rank 2 is the first tied slot, relevant with probability 2/3.
  EXPECT_DOUBLE_EQ(t.precision[1], (2.0 / 3.0) / 2.0);
  EXPECT_DOUBLE_EQ(t.precision[2], (2.0 * 2.0 / 3.0) / 3.0);
}

TEST(ScoreQuery, MatchesBruteForceOverTieOrders) {
  deepsig::Rng rng(42);
  for (int trial = 0; trial < 300; ++trial) {
    const std::size_t n = 1 + static_cast<std::size_t>(rng.below(7));  // up to 7! orders
    std::vector<double> dist(n);
    std::vector<bool> rel(n);
    const std::uint64_t levels = 1 + rng.below(4);  // few distinct values: many ties
    for (std::size_t i = 0; i < n; ++i) {
      dist[i] = static_cast<double>(rng.below(levels));
      rel[i] = rng.bernoulli(0.4f);
    }
    std::vector<double> want;
    double want_ap = 0.0;
    brute_force(dist, rel, want, want_ap);
    const QueryScores got = score(dist, rel);
    for (std::size_t q = 0; q < kKs.size(); ++q) {
      EXPECT_NEAR(got.precision[q], want[q], 1e-12) << "trial " << trial << " P@" << kKs[q];
    }
    EXPECT_NEAR(got.average_precision, want_ap, 1e-12) << "trial " << trial;
  }
}

TEST(ScoreQuery, NoRelevantAndValidation) {
  const QueryScores s = score({1.0, 2.0}, {false, false});
  EXPECT_EQ(s.relevant, 0u);
  EXPECT_EQ(s.average_precision, 0.0);
  const std::vector<double> d = {1.0, std::numeric_limits<double>::quiet_NaN()};
  const std::array<bool, 2> r = {true, false};
  const std::array<bool, 1> r1 = {true};
  EXPECT_THROW((void)deepsig::score_query(d, r, kKs), deepsig::error);
  const std::vector<double> ok = {1.0, 2.0};
  EXPECT_THROW((void)deepsig::score_query(ok, r1, kKs), deepsig::error);
  const std::array<std::size_t, 1> zero = {0};
  EXPECT_THROW((void)deepsig::score_query(ok, r, zero), deepsig::error);
}

// Five items: labels A A B A -1, groups 0 0 1 2 2.
TEST(EvaluateLeaveOneOut, GroupsAndUnlabelledItems) {
  const std::vector<int> labels = {0, 0, 1, 0, -1};
  const std::vector<int> groups = {0, 0, 1, 2, 2};
  // dist(i, j) = |i - j|, so item 1 would find item 0 first if groups were ignored.
  auto dist = [](std::size_t i, std::size_t j) { return i > j ? double(i - j) : double(j - i); };
  const RetrievalScores with_groups = deepsig::evaluate_leave_one_out(5, dist, labels, groups);
  // Query 0: candidates 2 (d2, B), 3 (d3, A), 4 (d4, unlabelled): AP = 1/2, P@1 = 0.
  // Query 1: candidates 2 (d1, B), 3 (d2, A), 4 (d3): AP = 1/2, P@1 = 0.
  // Query 2: candidates 0 (d2), 1 (d1), 3 (d1), 4 (d2): no B -> skipped.
  // Query 3: candidates 0 (d3, A), 1 (d2, A), 2 (d1, B): AP = (1/2 + 2/3) / 2, P@1 = 0.
  // Item 4 is unlabelled: never a query.
  EXPECT_EQ(with_groups.queries, 3u);
  EXPECT_EQ(with_groups.skipped, 1u);
  EXPECT_DOUBLE_EQ(with_groups.map, (0.5 + 0.5 + (0.5 + 2.0 / 3.0) / 2.0) / 3.0);
  EXPECT_DOUBLE_EQ(with_groups.p_at_1, 0.0);
  EXPECT_DOUBLE_EQ(with_groups.p_at_7, (1.0 / 7 + 1.0 / 7 + 2.0 / 7) / 3.0);

  const RetrievalScores no_groups = deepsig::evaluate_leave_one_out(5, dist, labels, {});
  // Query 0: 1 (d1, A), 2 (d2), 3 (d3, A), 4: AP = (1 + 2/3) / 2, P@1 = 1.
  // Query 1: 0 (d1, A) and 2 (d1, B) tied, 3 (d2, A), 4 (d3):
  //   AP = [E(rel@1 * 1) + E(rel@2 * prec@2) + 1 * 2/3] / 2 = [1/2 + (1/2)(1/2) + 2/3] / 2, P@1 = 1/2
  //   (when item 0 lands at rank 2, rank 1 holds the B item, so its precision is 1/2).
  // Query 2: no other B -> skipped.
  // Query 3: 2 (d1, B) and 4 (d1) tied, 1 (d2, A), 0 (d3, A): AP = (1/3 + 2/4) / 2, P@1 = 0.
  EXPECT_EQ(no_groups.queries, 3u);
  const double ap0 = (1.0 + 2.0 / 3.0) / 2.0, ap1 = (0.5 + 0.25 + 2.0 / 3.0) / 2.0, ap3 = (1.0 / 3 + 0.5) / 2.0;
  EXPECT_DOUBLE_EQ(no_groups.map, (ap0 + ap1 + ap3) / 3.0);
  EXPECT_DOUBLE_EQ(no_groups.p_at_1, (1.0 + 0.5 + 0.0) / 3.0);
}

// Per-label means: the queries of each label averaged on their own, labels that never score a
// query left out, and the query-weighted average of the labels equal to the overall mean.
TEST(EvaluateLeaveOneOut, PerLabelScoresAverageEachLabelsQueries) {
  // Labels 3 (items 0-2), 1 (items 3-4), 7 (item 5, alone: skipped), unlabelled item 6.
  const std::vector<int> labels = {3, 3, 3, 1, 1, 7, -1};
  // Items on a line; item 4 sits among the 3s, so label 1 finds its partner only late.
  const std::vector<double> at = {0.0, 1.0, 2.0, 10.0, 1.5, 5.0, 20.0};
  auto dist = [&](std::size_t i, std::size_t j) { return std::abs(at[i] - at[j]); };
  const RetrievalScores r = deepsig::evaluate_leave_one_out(7, dist, labels, {});
  ASSERT_EQ(r.per_label.size(), 2u);  // 7 is skipped, -1 is no label
  EXPECT_EQ(r.per_label[0].label, 1);
  EXPECT_EQ(r.per_label[1].label, 3);
  EXPECT_EQ(r.per_label[0].queries, 2u);
  EXPECT_EQ(r.per_label[1].queries, 3u);
  // Label 1. Query 3 (at 10): 5 (d5), 2 (d8), 4 (d8.5, relevant), 1 (d9), then 0 and 6 tied (d10):
  //   the one relevant item at rank 3: AP = 1/3, P@1 = 0, P@7 = 1/7.
  // Query 4 (at 1.5): 1 and 2 tied (d0.5), 0 (d1.5), 5 (d3.5), 3 (d8.5, relevant) at rank 5:
  //   AP = 1/5, P@1 = 0, P@7 = 1/7.
  EXPECT_DOUBLE_EQ(r.per_label[0].p_at_1, 0.0);
  EXPECT_DOUBLE_EQ(r.per_label[0].p_at_7, 1.0 / 7.0);
  EXPECT_DOUBLE_EQ(r.per_label[0].map, (1.0 / 3.0 + 1.0 / 5.0) / 2.0);
  // Label 3. Query 0: 1 (d1, A), 4 (d1.5), 2 (d2, A): AP = (1 + 2/3) / 2, P@1 = 1, P@7 = 2/7.
  // Query 1: 4 (d0.5), then 0 and 2 tied (d1, both A): AP = (1/2 + 2/3) / 2, P@1 = 0, P@7 = 2/7.
  // Query 2: 4 (d0.5), 1 (d1, A), 0 (d2, A): AP = (1/2 + 2/3) / 2, P@1 = 0, P@7 = 2/7.
  EXPECT_DOUBLE_EQ(r.per_label[1].p_at_1, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.per_label[1].p_at_7, 2.0 / 7.0);
  EXPECT_DOUBLE_EQ(r.per_label[1].map, ((1.0 + 2.0 / 3.0) / 2.0 + 2.0 * (0.5 + 2.0 / 3.0) / 2.0) / 3.0);
  double p7 = 0.0, ap = 0.0, p1 = 0.0;
  std::size_t queries = 0;
  for (const auto& l : r.per_label) {
    p7 += l.p_at_7 * static_cast<double>(l.queries);
    p1 += l.p_at_1 * static_cast<double>(l.queries);
    ap += l.map * static_cast<double>(l.queries);
    queries += l.queries;
  }
  EXPECT_EQ(queries, r.queries);
  EXPECT_NEAR(p7 / static_cast<double>(queries), r.p_at_7, 1e-15);
  EXPECT_NEAR(p1 / static_cast<double>(queries), r.p_at_1, 1e-15);
  EXPECT_NEAR(ap / static_cast<double>(queries), r.map, 1e-15);
  // The same with four threads.
  const RetrievalScores t = deepsig::evaluate_leave_one_out(7, dist, labels, {}, 4);
  ASSERT_EQ(t.per_label.size(), 2u);
  for (std::size_t l = 0; l < 2; ++l) {
    EXPECT_EQ(t.per_label[l].p_at_7, r.per_label[l].p_at_7);
    EXPECT_EQ(t.per_label[l].map, r.per_label[l].map);
  }
}

TEST(EvaluateLeaveOneOut, ThreadCountDoesNotChangeTheResultAndThreadsRun) {
  const std::size_t n = 240;
  deepsig::Rng rng(7);
  std::vector<int> labels(n), groups(n);
  std::vector<double> d(n * n);
  for (std::size_t i = 0; i < n; ++i) {
    labels[i] = rng.bernoulli(0.1f) ? -1 : static_cast<int>(rng.below(5));
    groups[i] = static_cast<int>(i / 6);
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j <= i; ++j) {
      const double v = static_cast<double>(rng.below(12));  // heavy ties
      d[i * n + j] = d[j * n + i] = v;
    }
  std::mutex m;
  std::set<std::thread::id> ids;
  auto dist = [&](std::size_t i, std::size_t j) {
    {
      std::lock_guard<std::mutex> lock(m);
      ids.insert(std::this_thread::get_id());
    }
    return d[i * n + j];
  };
  const std::array<std::size_t, 2> extra = {3, 20};
  const RetrievalScores one = deepsig::evaluate_leave_one_out(n, dist, labels, groups, 1, extra);
  EXPECT_EQ(ids.size(), 1u);
  EXPECT_GT(one.queries, 150u);
  EXPECT_GT(one.map, 0.0);
  for (unsigned t : {2u, 3u, 4u, 7u}) {
    ids.clear();
    const RetrievalScores many = deepsig::evaluate_leave_one_out(n, dist, labels, groups, t, extra);
    EXPECT_EQ(ids.size(), t) << "threads " << t;
    EXPECT_EQ(many.map, one.map);
    EXPECT_EQ(many.p_at_1, one.p_at_1);
    EXPECT_EQ(many.p_at_7, one.p_at_7);
    EXPECT_EQ(many.queries, one.queries);
    EXPECT_EQ(many.p_at_k, one.p_at_k);
  }
  // More threads than items, and 0 threads, are fine.
  EXPECT_EQ(deepsig::evaluate_leave_one_out(n, d, labels, groups, 1000, extra).map, one.map);
  EXPECT_EQ(deepsig::evaluate_leave_one_out(n, d, labels, groups, 0, extra).map, one.map);
  // p_at_k: 1, 3, 7, 20 ascending; precision_at finds them and rejects others.
  ASSERT_EQ(one.p_at_k.size(), 4u);
  EXPECT_EQ(one.p_at_k[1].first, 3u);
  EXPECT_EQ(one.precision_at(20), one.p_at_k[3].second);
  EXPECT_EQ(one.precision_at(1), one.p_at_1);
  EXPECT_THROW((void)one.precision_at(5), std::out_of_range);
  // The mean is over queries: recompute with score_query.
  double ap = 0.0;
  std::size_t queries = 0;
  for (std::size_t q = 0; q < n; ++q) {
    if (labels[q] < 0) continue;
    std::vector<double> dq;
    std::vector<bool> rq;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == q || groups[j] == groups[q]) continue;
      dq.push_back(d[q * n + j]);
      rq.push_back(labels[j] == labels[q]);
    }
    const QueryScores s = score(dq, rq);
    if (s.relevant == 0) continue;
    ap += s.average_precision;
    ++queries;
  }
  EXPECT_EQ(queries, one.queries);
  EXPECT_NEAR(ap / static_cast<double>(queries), one.map, 1e-12);
}

TEST(EvaluateLeaveOneOut, MatrixOverloadsAgreeWithTheFunction) {
  const std::size_t n = 30;
  deepsig::Rng rng(3);
  std::vector<int> labels(n);
  for (int& l : labels) l = static_cast<int>(rng.below(3));
  deepsig::Matrix<float> df(n, n, 0.0f);
  std::vector<double> dd(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      df(i, j) = static_cast<float>(rng.below(6)) * 0.5f;  // not symmetric: row = query
      dd[i * n + j] = static_cast<double>(df(i, j));
    }
  auto fn = [&](std::size_t i, std::size_t j) { return dd[i * n + j]; };
  const RetrievalScores a = deepsig::evaluate_leave_one_out(n, fn, labels, {});
  const RetrievalScores b = deepsig::evaluate_leave_one_out(df.view(), labels, {});
  const RetrievalScores c = deepsig::evaluate_leave_one_out(n, dd, labels, {});
  EXPECT_EQ(a.map, b.map);
  EXPECT_EQ(a.map, c.map);
  EXPECT_EQ(a.p_at_7, b.p_at_7);
  EXPECT_EQ(a.p_at_1, c.p_at_1);
}

TEST(EvaluateLeaveOneOut, Validation) {
  const std::vector<int> labels = {0, 0, 1};
  auto dist = [](std::size_t, std::size_t) { return 1.0; };
  EXPECT_THROW((void)deepsig::evaluate_leave_one_out(4, dist, labels, {}), deepsig::error);
  const std::vector<int> bad_groups = {0, 1};
  EXPECT_THROW((void)deepsig::evaluate_leave_one_out(3, dist, labels, bad_groups), deepsig::error);
  const std::array<std::size_t, 1> zero = {0};
  EXPECT_THROW((void)deepsig::evaluate_leave_one_out(3, dist, labels, {}, 1, zero), deepsig::error);
  auto nan = [](std::size_t, std::size_t) { return std::numeric_limits<double>::quiet_NaN(); };
  EXPECT_THROW((void)deepsig::evaluate_leave_one_out(3, nan, labels, {}, 2), deepsig::error);
  auto throws = [](std::size_t i, std::size_t) -> double {
    if (i == 2) throw std::runtime_error("from dist");
    return 1.0;
  };
  EXPECT_THROW((void)deepsig::evaluate_leave_one_out(3, throws, labels, {}, 3), std::runtime_error);
  deepsig::Matrix<float> rect(3, 2);
  EXPECT_THROW((void)deepsig::evaluate_leave_one_out(rect.view(), labels, {}), deepsig::error);
  const std::vector<double> short_d(8, 1.0);
  EXPECT_THROW((void)deepsig::evaluate_leave_one_out(3, short_d, labels, {}), deepsig::error);
  // Nothing labelled: zero queries, zero scores.
  const std::vector<int> none = {-1, -1, -1};
  const RetrievalScores empty = deepsig::evaluate_leave_one_out(3, dist, none, {});
  EXPECT_EQ(empty.queries, 0u);
  EXPECT_EQ(empty.map, 0.0);
}

}  // namespace
