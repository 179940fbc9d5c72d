// Tests for align/dtw_bounds.hpp: the envelopes against a direct min/max over the band's cells,
// LB_Kim and LB_Keogh (both directions) never above dtw_frames on seeded random data (with and
// without a band, equal and unequal lengths, length 1), and the pruned k-NN search returning
// exactly the brute-force ranking (costs, indices, tie order) while really pruning.
#include "deepsig/align/dtw_bounds.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

using namespace deepsig;

namespace {

std::vector<float> random_walk(std::size_t n, std::size_t dims, std::mt19937& rng) {
  // Random walks look like motion (smooth, drifting), so the bounds are tested where they
  // matter, not only on white noise.
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<float> v(n * dims);
  for (std::size_t d = 0; d < dims; ++d) {
    float x = g(rng);
    for (std::size_t i = 0; i < n; ++i) {
      x += 0.3f * g(rng);
      v[i * dims + d] = x;
    }
  }
  return v;
}

const std::vector<std::pair<std::size_t, std::size_t>> kShapes{{1, 1}, {1, 6}, {6, 1}, {2, 2}, {7, 7},
                                                               {10, 23}, {23, 10}, {50, 50}, {50, 37}};
const std::vector<std::optional<std::size_t>> kBands{std::nullopt, 0, 1, 5};

TEST(DtwEnvelope, MatchesMinAndMaxOverTheBandCells) {
  std::mt19937 rng(3);
  const std::size_t dims = 4;
  for (const auto& [n, m] : kShapes) {
    const std::vector<float> a = random_walk(n, dims, rng);
    const std::vector<float> b = random_walk(m, dims, rng);
    for (const auto band : kBands) {
      const DtwEnvelope rows = dtw_row_envelope({b.data(), m}, dims, n, band);
      const DtwEnvelope cols = dtw_column_envelope({a.data(), n}, dims, m, band);
      ASSERT_EQ(rows.steps, n);
      ASSERT_EQ(cols.steps, m);
      for (std::size_t d = 0; d < dims; ++d) {
        std::vector<float> row_lo(n, std::numeric_limits<float>::infinity()), row_hi(n, -std::numeric_limits<float>::infinity());
        std::vector<float> col_lo(m, std::numeric_limits<float>::infinity()), col_hi(m, -std::numeric_limits<float>::infinity());
        for (std::size_t i = 0; i < n; ++i) {
          const DtwRowSpan s = dtw_row_span(n, m, band, i);
          for (std::size_t j = s.lo; j <= s.hi; ++j) {
            row_lo[i] = (std::min)(row_lo[i], b[j * dims + d]);
            row_hi[i] = (std::max)(row_hi[i], b[j * dims + d]);
            col_lo[j] = (std::min)(col_lo[j], a[i * dims + d]);
            col_hi[j] = (std::max)(col_hi[j], a[i * dims + d]);
          }
        }
        for (std::size_t i = 0; i < n; ++i) {
          EXPECT_EQ(rows.lower[d * n + i], row_lo[i]) << n << "x" << m << " row " << i;
          EXPECT_EQ(rows.upper[d * n + i], row_hi[i]) << n << "x" << m << " row " << i;
        }
        for (std::size_t j = 0; j < m; ++j) {
          EXPECT_EQ(cols.lower[d * m + j], col_lo[j]) << n << "x" << m << " column " << j;
          EXPECT_EQ(cols.upper[d * m + j], col_hi[j]) << n << "x" << m << " column " << j;
        }
      }
    }
  }
}

TEST(DtwBounds, NeverExceedTheDtwAndAreNotTrivial) {
  std::mt19937 rng(17);
  std::size_t tight = 0, total = 0;
  for (const std::size_t dims : {1u, 3u, 37u}) {
    for (const auto& [n, m] : kShapes) {
      for (int trial = 0; trial < 4; ++trial) {
        const std::vector<float> a = random_walk(n, dims, rng);
        const std::vector<float> b = random_walk(m, dims, rng);
        for (const auto band : kBands) {
          DtwOptions o;
          o.band = band;
          const double d = dtw_frames(a.data(), n, b.data(), m, dims, o).cost;
          const double kim = lb_kim_frames({a.data(), n}, {b.data(), m}, dims);
          const double keogh_a = lb_keogh_frames({a.data(), n}, dtw_row_envelope({b.data(), m}, dims, n, band));
          const double keogh_b = lb_keogh_frames({b.data(), m}, dtw_column_envelope({a.data(), n}, dims, m, band));
          EXPECT_LE(kim, d) << dims << " " << n << "x" << m;
          EXPECT_LE(keogh_a, d) << dims << " " << n << "x" << m;
          EXPECT_LE(keogh_b, d) << dims << " " << n << "x" << m;
          ++total;
          if ((std::max)(keogh_a, keogh_b) > 0.3 * d) ++tight;
        }
      }
    }
  }
  // A bound that returned 0 would pass the checks above; require that it carries information.
  EXPECT_GT(tight, total / 2) << tight << " of " << total;
}

TEST(DtwBounds, KeoghPerStepTermsSumToTheBoundAndShapesAreChecked) {
  std::mt19937 rng(2);
  const std::vector<float> a = random_walk(20, 3, rng);
  std::vector<float> b = a;
  for (float& x : b) x += 10.0f;
  const DtwEnvelope env = dtw_row_envelope({b.data(), 20}, 3, 20, 2);
  std::vector<double> terms(20, -1.0);
  const double lb = lb_keogh_frames({a.data(), 20}, env, terms);
  EXPECT_GT(lb, 100.0);  // every frame is about sqrt(300) away from the shifted copy's envelope
  double sum = 0.0;
  for (const double t : terms) {
    EXPECT_GT(t, 0.0);
    sum += t;
  }
  EXPECT_NEAR(sum, lb, 1e-9 * lb);
  EXPECT_EQ(lb_keogh_frames({b.data(), 20}, dtw_row_envelope({b.data(), 20}, 3, 20, 2)), 0.0);
  EXPECT_THROW((void)lb_keogh_frames({a.data(), 19}, env), std::invalid_argument);
  std::vector<double> short_terms(19);
  EXPECT_THROW((void)lb_keogh_frames({a.data(), 20}, env, short_terms), std::invalid_argument);
  EXPECT_THROW((void)dtw_row_envelope({b.data(), 0}, 3, 20, 2), std::invalid_argument);
}

/// Brute force: full DTW of every candidate, sorted by cost then index.
std::vector<DtwNeighbor> brute_knn(FrameSequence q, const std::vector<FrameSequence>& cands, std::size_t dims,
                                   std::size_t k, std::optional<std::size_t> band) {
  std::vector<DtwNeighbor> all;
  DtwOptions o;
  o.band = band;
  for (std::size_t c = 0; c < cands.size(); ++c) {
    if (cands[c].frames == 0) continue;
    all.push_back({c, dtw_frames(q.data, q.frames, cands[c].data, cands[c].frames, dims, o).cost});
  }
  std::stable_sort(all.begin(), all.end(), [](const DtwNeighbor& x, const DtwNeighbor& y) { return x.cost < y.cost; });
  if (all.size() > k) all.resize(k);
  return all;
}

TEST(DtwKnn, ReturnsExactlyTheBruteForceRankingAndPrunes) {
  std::mt19937 rng(31);
  const std::size_t dims = 6;
  // 300 candidates of varied lengths, a few exact duplicates (ties) and one empty.
  std::vector<std::vector<float>> store;
  for (int c = 0; c < 300; ++c) store.push_back(random_walk(30 + static_cast<std::size_t>(c % 5) * 5, dims, rng));
  store[120] = store[40];
  store[250] = store[40];
  store[77].clear();
  std::vector<FrameSequence> cands;
  for (const auto& s : store) cands.push_back({s.data(), s.size() / dims});
  std::size_t pruned = 0, searched = 0;
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<float> q = trial == 0 ? store[40] : random_walk(40, dims, rng);
    const FrameSequence query{q.data(), q.size() / dims};
    for (const std::size_t k : {1u, 3u, 7u}) {
      for (const auto band : {std::optional<std::size_t>{}, std::optional<std::size_t>{4}}) {
        DtwSearchOptions o;
        o.k = k;
        o.band = band;
        DtwSearchStats st;
        const auto fast = dtw_knn_frames(query, cands, dims, o, &st);
        const auto ref = brute_knn(query, cands, dims, k, band);
        ASSERT_EQ(fast, ref) << "trial " << trial << " k " << k;
        EXPECT_EQ(st.candidates, 299u);
        EXPECT_EQ(st.pruned_kim + st.pruned_keogh_query + st.pruned_keogh_candidate + st.abandoned + st.full, 299u);
        pruned += st.candidates - st.full;
        searched += st.candidates;
        o.use_lower_bounds = false;
        DtwSearchStats plain;
        EXPECT_EQ(dtw_knn_frames(query, cands, dims, o, &plain), ref);
        EXPECT_EQ(plain.full, 299u);
      }
    }
    if (trial == 0) {
      // The query is candidate 40, duplicated at 120 and 250: three zero-cost ties in index order.
      DtwSearchOptions o;
      o.k = 3;
      const auto r = dtw_knn_frames(query, cands, dims, o);
      ASSERT_EQ(r.size(), 3u);
      EXPECT_EQ(r[0], (DtwNeighbor{40, 0.0}));
      EXPECT_EQ(r[1], (DtwNeighbor{120, 0.0}));
      EXPECT_EQ(r[2], (DtwNeighbor{250, 0.0}));
    }
  }
  EXPECT_GT(pruned, searched / 2) << "the cascade should skip most random-walk candidates";
}

TEST(DtwKnn, TheIndexRanksLikeTheOneShotSearch) {
  std::mt19937 rng(8);
  const std::size_t dims = 5;
  std::vector<std::vector<float>> store;
  for (int c = 0; c < 200; ++c) store.push_back(random_walk(c % 9 == 0 ? 0 : 25 + static_cast<std::size_t>(c % 3) * 10, dims, rng));
  std::vector<FrameSequence> cands;
  for (const auto& s : store) cands.push_back({s.data(), s.size() / dims});
  for (const auto band : {std::optional<std::size_t>{}, std::optional<std::size_t>{3}}) {
    const DtwFrameIndex index(cands, dims, 30, band);
    EXPECT_EQ(index.size(), 200u);
    for (int trial = 0; trial < 5; ++trial) {
      const std::vector<float> q = random_walk(30, dims, rng);
      DtwSearchOptions o;
      o.k = 5;
      o.band = band;
      DtwSearchStats a, b;
      const auto ref = brute_knn({q.data(), 30}, cands, dims, 5, band);
      EXPECT_EQ(index.knn({q.data(), 30}, 5, &a), ref);
      EXPECT_EQ(dtw_knn_frames({q.data(), 30}, cands, dims, o, &b), ref);
      EXPECT_EQ(a.full, b.full);
      EXPECT_LT(a.full, a.candidates);
      EXPECT_EQ(index.knn({q.data(), 30}, 5, nullptr, false), ref);
    }
    const std::vector<float> q = random_walk(31, dims, rng);
    EXPECT_THROW((void)index.knn({q.data(), 31}, 5), std::invalid_argument);
    EXPECT_THROW((void)index.knn({q.data(), 30}, 0), std::invalid_argument);
  }
}

TEST(DtwKnn, BadArgumentsThrowAndFewCandidatesReturnFewer) {
  std::mt19937 rng(1);
  const std::vector<float> q = random_walk(5, 2, rng);
  const std::vector<float> c = random_walk(7, 2, rng);
  const std::vector<FrameSequence> cands{{c.data(), 7}};
  DtwSearchOptions o;
  o.k = 5;
  EXPECT_EQ(dtw_knn_frames({q.data(), 5}, cands, 2, o).size(), 1u);
  o.k = 0;
  EXPECT_THROW((void)dtw_knn_frames({q.data(), 5}, cands, 2, o), std::invalid_argument);
  o.k = 1;
  EXPECT_THROW((void)dtw_knn_frames({q.data(), 0}, cands, 2, o), std::invalid_argument);
  EXPECT_THROW((void)dtw_knn_frames({q.data(), 5}, cands, 0, o), std::invalid_argument);
  EXPECT_TRUE(dtw_knn_frames({q.data(), 5}, std::vector<FrameSequence>{}, 2, o).empty());
}

}  // namespace
