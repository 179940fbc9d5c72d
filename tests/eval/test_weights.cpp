// Tests for deepsig/eval/weights.hpp: the nested leave-one-out scores and the chosen weights
// against a brute-force reference (each held-out query's search rerun on the set without it),
// the search dropping a noise channel, masked channels, thread-count independence, the matrix
// cache and input validation.
#include <deepsig/eval/weights.hpp>
#include <deepsig/math/random.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <vector>

namespace {

using deepsig::LearnedWeights;
using deepsig::WeightSearch;

// n items with `channels` integer features each: feature c of item i is
// signal[c] * label(i) + noise[c] * (a seeded integer in [0, 10)). Integer features make many
// equal distances, so tie groups are exercised.
struct Toy {
  std::size_t n = 0, channels = 0;
  std::vector<int> labels, groups;
  std::vector<int> x;  // n x channels
  std::vector<double> matrix(std::span<const double> w) const {
    std::vector<double> d(n * n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        for (std::size_t c = 0; c < channels; ++c)
          d[i * n + j] += w[c] * std::abs(x[i * channels + c] - x[j * channels + c]);
    return d;
  }
};

Toy toy(std::size_t n, std::vector<int> signal, std::vector<int> noise, std::uint64_t seed) {
  Toy t;
  t.n = n;
  t.channels = signal.size();
  deepsig::Rng rng(seed);
  for (std::size_t i = 0; i < n; ++i) {
    t.labels.push_back(static_cast<int>(i % 4));
    t.groups.push_back(static_cast<int>(i / 2));  // pairs of items share a group
    for (std::size_t c = 0; c < t.channels; ++c)
      t.x.push_back(signal[c] * t.labels.back() + noise[c] * static_cast<int>(rng.below(10)));
  }
  t.labels[5] = -1;  // an unlabelled item: a candidate, never a query
  return t;
}

// The search of eval/weights.hpp written out directly: coordinate ascent over the grid, a
// change only on a strictly higher score, channels starting at 0 left alone.
template <class Score>
std::vector<double> reference_search(std::vector<double> w, const WeightSearch& s, const Score& score) {
  std::vector<bool> searched(w.size());
  for (std::size_t c = 0; c < w.size(); ++c) searched[c] = w[c] > 0.0;
  double best = score(w);
  for (std::size_t pass = 0; pass < s.passes; ++pass) {
    bool changed = false;
    for (std::size_t c = 0; c < w.size(); ++c) {
      if (!searched[c]) continue;
      double pick = w[c];
      for (const double g : s.grid) {
        if (g == w[c]) continue;
        std::vector<double> v = w;
        v[c] = g;
        bool any = false;
        for (const double x : v) any = any || x > 0.0;
        if (!any) continue;
        const double sc = score(v);
        if (sc > best + 1e-12) {
          best = sc;
          pick = g;
        }
      }
      changed = changed || pick != w[c];
      w[c] = pick;
    }
    if (!changed) break;
  }
  return w;
}

// Mean P@7 of evaluate_leave_one_out on the items other than `drop` (n for none).
double mean_p7_without(const Toy& t, std::span<const double> w, std::size_t drop) {
  const std::vector<double> d = t.matrix(w);
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < t.n; ++i)
    if (i != drop) keep.push_back(i);
  const std::size_t m = keep.size();
  std::vector<double> sub(m * m);
  std::vector<int> labels, groups;
  for (std::size_t a = 0; a < m; ++a) {
    labels.push_back(t.labels[keep[a]]);
    groups.push_back(t.groups[keep[a]]);
    for (std::size_t b = 0; b < m; ++b) sub[a * m + b] = d[keep[a] * t.n + keep[b]];
  }
  const deepsig::RetrievalScores s = deepsig::evaluate_leave_one_out(m, std::span<const double>(sub), labels, groups);
  return s.p_at_7 * static_cast<double>(s.queries);
}

TEST(LearnChannelWeights, MatchesABruteForceNestedLeaveOneOut) {
  const Toy t = toy(36, {3, 1, 0}, {2, 4, 5}, 7);
  const WeightSearch search{{0.0, 1.0, 3.0}, 3, 7};
  const std::vector<double> start = {1.0, 1.0, 1.0};
  const LearnedWeights got = deepsig::learn_channel_weights(
      t.n, start, [&](std::span<const double> w) { return t.matrix(w); }, t.labels, t.groups, search);

  // Chosen on every item.
  EXPECT_EQ(got.weights,
            reference_search(start, search, [&](const std::vector<double>& w) { return mean_p7_without(t, w, t.n); }));
  // Each query's weights chosen on the set without it, then the query ranked with them.
  std::vector<std::vector<double>> per(t.n);
  std::vector<std::vector<double>> matrices(t.n);
  for (std::size_t q = 0; q < t.n; ++q) {
    if (t.labels[q] < 0) continue;
    per[q] = reference_search(start, search, [&](const std::vector<double>& w) { return mean_p7_without(t, w, q); });
    matrices[q] = t.matrix(per[q]);
  }
  const deepsig::RetrievalScores want = deepsig::evaluate_leave_one_out(
      t.n, [&](std::size_t q, std::size_t j) { return matrices[q][q * t.n + j]; }, t.labels, t.groups);
  EXPECT_DOUBLE_EQ(got.nested.p_at_7, want.p_at_7);
  EXPECT_DOUBLE_EQ(got.nested.p_at_1, want.p_at_1);
  EXPECT_DOUBLE_EQ(got.nested.map, want.map);
  EXPECT_EQ(got.nested.queries, want.queries);
  // The held-out choices, counted.
  std::size_t counted = 0;
  for (const auto& [w, count] : got.chosen) {
    std::size_t expected = 0;
    for (std::size_t q = 0; q < t.n; ++q) expected += (t.labels[q] >= 0 && per[q] == w) ? 1u : 0u;
    EXPECT_EQ(count, expected);
    counted += count;
  }
  EXPECT_EQ(counted, t.n - 1);  // every labelled item
  for (std::size_t i = 1; i < got.chosen.size(); ++i) EXPECT_GE(got.chosen[i - 1].second, got.chosen[i].second);
  // The held-out searches did not all choose the same weights, so the nesting mattered here.
  EXPECT_GT(got.chosen.size(), 1u);
}

TEST(LearnChannelWeights, DropsANoiseChannelAndBeatsTheStartWeights) {
  // Channel 0 carries the label (classes 20 apart, spread 0-9), channel 1 is noise (0-81).
  const Toy t = toy(48, {20, 0}, {1, 9}, 11);
  const std::vector<double> start = {1.0, 1.0};
  const LearnedWeights got = deepsig::learn_channel_weights(
      t.n, start, [&](std::span<const double> w) { return t.matrix(w); }, t.labels, t.groups);
  EXPECT_EQ(got.weights[1], 0.0);
  EXPECT_GT(got.weights[0], 0.0);
  const std::vector<double> fixed = t.matrix(start);
  const double before = deepsig::evaluate_leave_one_out(t.n, std::span<const double>(fixed), t.labels, t.groups).p_at_7;
  EXPECT_GT(got.nested.p_at_7, before + 0.2);
}

TEST(LearnChannelWeights, KeepsMaskedChannelsAtZeroAndCachesMatrices) {
  const Toy t = toy(30, {2, 0, 1}, {1, 9, 3}, 3);
  std::atomic<std::size_t> calls{0};
  bool masked_seen = false;
  const LearnedWeights got = deepsig::learn_channel_weights(
      t.n, std::vector<double>{1.0, 0.0, 1.0},
      [&](std::span<const double> w) {
        ++calls;
        masked_seen = masked_seen || w[1] != 0.0;
        return t.matrix(w);
      },
      t.labels, t.groups);
  EXPECT_FALSE(masked_seen);
  EXPECT_EQ(got.weights[1], 0.0);
  for (const auto& [w, count] : got.chosen) EXPECT_EQ(w[1], 0.0);
  EXPECT_EQ(calls.load(), got.matrices);
  // 29 held-out searches of up to 3 passes x 2 channels x 5 values, plus the full one: the cache
  // serves most of them.
  EXPECT_LT(got.matrices, 60u);
}

TEST(LearnChannelWeights, DoesNotDependOnTheThreadCount) {
  const Toy t = toy(40, {2, 1, 0}, {3, 3, 6}, 5);
  auto run = [&](unsigned threads) {
    return deepsig::learn_channel_weights(
        t.n, std::vector<double>{1.0, 1.0, 1.0}, [&](std::span<const double> w) { return t.matrix(w); }, t.labels,
        t.groups, WeightSearch{}, threads);
  };
  const LearnedWeights one = run(1), two = run(2);
  EXPECT_EQ(one.weights, two.weights);
  EXPECT_EQ(one.nested.p_at_7, two.nested.p_at_7);
  EXPECT_EQ(one.nested.map, two.nested.map);
  EXPECT_EQ(one.chosen, two.chosen);
}

TEST(LearnChannelWeights, RejectsBadInput) {
  const Toy t = toy(12, {1, 1}, {1, 1}, 1);
  auto matrix = [&](std::span<const double> w) { return t.matrix(w); };
  const std::vector<double> ones = {1.0, 1.0};
  auto expect_error = [](auto&& f, const char* fragment) {
    try {
      (void)f();
      ADD_FAILURE() << "no exception; expected one mentioning '" << fragment << "'";
    } catch (const deepsig::error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  const std::vector<int> short_labels(5, 0);
  expect_error([&] { return deepsig::learn_channel_weights(t.n, ones, matrix, short_labels, t.groups); }, "labels");
  expect_error([&] { return deepsig::learn_channel_weights(t.n, ones, matrix, t.labels, short_labels); }, "groups");
  expect_error([&] { return deepsig::learn_channel_weights(t.n, std::vector<double>{}, matrix, t.labels, {}); },
               "no channels");
  expect_error([&] { return deepsig::learn_channel_weights(t.n, std::vector<double>{0.0, 0.0}, matrix, t.labels, {}); },
               "every start weight is 0");
  expect_error([&] { return deepsig::learn_channel_weights(t.n, std::vector<double>{1.0, -1.0}, matrix, t.labels, {}); },
               "channel 1");
  expect_error(
      [&] {
        return deepsig::learn_channel_weights(t.n, std::vector<double>{1.0, std::nan("")}, matrix, t.labels, {});
      },
      "finite");
  expect_error([&] { return deepsig::learn_channel_weights(t.n, ones, matrix, t.labels, {}, WeightSearch{{}, 3, 7}); },
               "grid");
  expect_error(
      [&] { return deepsig::learn_channel_weights(t.n, ones, matrix, t.labels, {}, WeightSearch{{1.0, -2.0}, 3, 7}); },
      "grid value");
  expect_error([&] { return deepsig::learn_channel_weights(t.n, ones, matrix, t.labels, {}, WeightSearch{{1.0}, 0, 7}); },
               "passes");
  expect_error([&] { return deepsig::learn_channel_weights(t.n, ones, matrix, t.labels, {}, WeightSearch{{1.0}, 3, 0}); },
               "k must");
  expect_error(
      [&] {
        return deepsig::learn_channel_weights(
            t.n, ones, [&](std::span<const double>) { return std::vector<double>(7, 0.0); }, t.labels, {});
      },
      "7 distances");
  expect_error(
      [&] {
        return deepsig::learn_channel_weights(
            t.n, ones,
            [&](std::span<const double>) {
              return std::vector<double>(t.n * t.n, std::numeric_limits<double>::quiet_NaN());
            },
            t.labels, {});
      },
      "NaN");
}

}  // namespace
