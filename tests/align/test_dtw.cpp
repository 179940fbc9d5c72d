// Tests for align/dtw.hpp: dtw and dtw_frames against a plain full-matrix reference on seeded
// random data (cost and path, with and without a band, equal and unequal lengths), the band's
// shape (band 0 on equal lengths is the diagonal; every band reaches the last cell; wider bands
// never cost more), length-1 sequences, empty input, and early abandoning (never changes a
// result at or below the bound, +inf above it).
#include "deepsig/align/dtw.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <utility>
#include <vector>

using namespace deepsig;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using Path = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

/// Row i's allowed columns, written independently of dtw_row_span from the documented rule:
/// [c(i) - band, max(c(i), c(i+1) - 1) + band], c(i) = floor(i (m-1) / (n-1)), clipped; all
/// columns without a band or with one row.
bool allowed(std::size_t n, std::size_t m, std::optional<std::size_t> band, std::size_t i, std::size_t j) {
  if (!band || n == 1) return true;
  const auto c = [&](std::size_t r) { return static_cast<long long>(r * (m - 1) / (n - 1)); };
  const long long b = static_cast<long long>(*band);
  const long long lo = c(i) - b;
  long long hi = i + 1 < n ? (std::max)(c(i), c(i + 1) - 1) + b : c(i) + b;
  hi = (std::min)(hi, static_cast<long long>(m) - 1);
  const auto jj = static_cast<long long>(j);
  return jj >= lo && jj <= hi;
}

/// Plain O(n m) DTW over the whole matrix, with the same tie rule for the path.
std::pair<double, Path> reference(const std::vector<std::vector<double>>& cost, std::optional<std::size_t> band) {
  const std::size_t n = cost.size();
  const std::size_t m = cost[0].size();
  std::vector<std::vector<double>> d(n, std::vector<double>(m, kInf));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < m; ++j) {
      if (!allowed(n, m, band, i, j)) continue;
      double best = (i == 0 && j == 0) ? 0.0 : kInf;
      if (i > 0) best = (std::min)(best, d[i - 1][j]);
      if (j > 0) best = (std::min)(best, d[i][j - 1]);
      if (i > 0 && j > 0) best = (std::min)(best, d[i - 1][j - 1]);
      d[i][j] = cost[i][j] + best;
    }
  }
  Path path;
  std::size_t i = n - 1;
  std::size_t j = m - 1;
  path.emplace_back(i, j);
  while (i > 0 || j > 0) {
    if (i == 0) {
      --j;
    } else if (j == 0) {
      --i;
    } else {
      const double diag = d[i - 1][j - 1];
      const double up = d[i - 1][j];
      const double left = d[i][j - 1];
      if (diag <= up && diag <= left) {
        --i;
        --j;
      } else if (up <= left) {
        --i;
      } else {
        --j;
      }
    }
    path.emplace_back(i, j);
  }
  std::reverse(path.begin(), path.end());
  return {d[n - 1][m - 1], path};
}

std::vector<std::vector<double>> random_costs(std::size_t n, std::size_t m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::vector<double>> c(n, std::vector<double>(m));
  for (auto& row : c)
    for (double& x : row) x = u(rng);
  return c;
}

DtwResult run(const std::vector<std::vector<double>>& c, DtwOptions o) {
  return dtw(c.size(), c[0].size(), [&](std::size_t i, std::size_t j) { return c[i][j]; }, o);
}

void expect_valid_path(const Path& p, std::size_t n, std::size_t m) {
  ASSERT_FALSE(p.empty());
  EXPECT_EQ(p.front(), (std::pair<std::uint32_t, std::uint32_t>{0, 0}));
  EXPECT_EQ(p.back(), (std::pair<std::uint32_t, std::uint32_t>(static_cast<std::uint32_t>(n - 1),
                                                               static_cast<std::uint32_t>(m - 1))));
  for (std::size_t k = 1; k < p.size(); ++k) {
    const std::uint32_t di = p[k].first - p[k - 1].first;
    const std::uint32_t dj = p[k].second - p[k - 1].second;
    EXPECT_TRUE((di == 1 && dj == 0) || (di == 0 && dj == 1) || (di == 1 && dj == 1)) << k;
  }
}

const std::vector<std::pair<std::size_t, std::size_t>> kShapes{
    {1, 1}, {1, 7}, {7, 1}, {2, 2}, {5, 5}, {13, 13}, {2, 10}, {10, 2}, {9, 31}, {31, 9}, {40, 41}, {64, 17}};

TEST(Dtw, MatchesTheFullMatrixReference) {
  std::mt19937 rng(42);
  for (const auto& [n, m] : kShapes) {
    for (const std::optional<std::size_t> band : {std::optional<std::size_t>{}, std::optional<std::size_t>{0},
                                                  std::optional<std::size_t>{1}, std::optional<std::size_t>{3},
                                                  std::optional<std::size_t>{100}}) {
      const auto c = random_costs(n, m, rng);
      const auto [ref_cost, ref_path] = reference(c, band);
      DtwOptions o;
      o.band = band;
      const DtwResult plain = run(c, o);
      EXPECT_NEAR(plain.cost, ref_cost, 1e-12) << n << "x" << m << " band " << band.value_or(999);
      EXPECT_TRUE(plain.path.empty());
      o.want_path = true;
      const DtwResult with_path = run(c, o);
      EXPECT_EQ(with_path.cost, plain.cost) << "the path must not change the cost";
      EXPECT_EQ(with_path.path, ref_path) << n << "x" << m << " band " << band.value_or(999);
      expect_valid_path(with_path.path, n, m);
      double sum = 0.0;
      for (const auto& [i, j] : with_path.path) {
        sum += c[i][j];
        EXPECT_TRUE(allowed(n, m, band, i, j)) << "path leaves the band at " << i << "," << j;
      }
      EXPECT_NEAR(sum, with_path.cost, 1e-9) << "the cost is the sum along the path";
    }
  }
}

TEST(Dtw, TiesPreferTheDiagonalThenUp) {
  // All-zero costs: every predecessor ties, so the documented order decides the path.
  const std::vector<std::vector<double>> zeros(2, std::vector<double>(4, 0.0));
  DtwOptions o;
  o.want_path = true;
  EXPECT_EQ(run(zeros, o).path, (Path{{0, 0}, {0, 1}, {0, 2}, {1, 3}}));
  const std::vector<std::vector<double>> tall(4, std::vector<double>(2, 0.0));
  EXPECT_EQ(run(tall, o).path, (Path{{0, 0}, {1, 0}, {2, 0}, {3, 1}}));
  // Small integer costs tie often; the path must still match the reference.
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> u(0, 2);
  for (const auto& [n, m] : kShapes) {
    std::vector<std::vector<double>> c(n, std::vector<double>(m));
    for (auto& row : c)
      for (double& x : row) x = u(rng);
    for (const std::optional<std::size_t> band : {std::optional<std::size_t>{}, std::optional<std::size_t>{1}}) {
      o.band = band;
      const auto [ref_cost, ref_path] = reference(c, band);
      const DtwResult r = run(c, o);
      EXPECT_EQ(r.cost, ref_cost);
      EXPECT_EQ(r.path, ref_path) << n << "x" << m;
    }
  }
}

TEST(Dtw, BandZeroOnEqualLengthsIsTheDiagonal) {
  std::mt19937 rng(1);
  const auto c = random_costs(20, 20, rng);
  double diag = 0.0;
  for (std::size_t i = 0; i < 20; ++i) diag += c[i][i];
  DtwOptions o;
  o.band = 0;
  o.want_path = true;
  const DtwResult r = run(c, o);
  EXPECT_NEAR(r.cost, diag, 1e-12);
  ASSERT_EQ(r.path.size(), 20u);
  for (std::uint32_t i = 0; i < 20; ++i) EXPECT_EQ(r.path[i], (std::pair<std::uint32_t, std::uint32_t>{i, i}));
}

TEST(Dtw, BandsReachTheLastCellAndWiderIsNeverWorse) {
  std::mt19937 rng(3);
  for (const auto& [n, m] : kShapes) {
    const auto c = random_costs(n, m, rng);
    double previous = kInf;
    for (std::size_t band = 0; band <= 8; ++band) {
      DtwOptions o;
      o.band = band;
      const double cost = run(c, o).cost;
      EXPECT_TRUE(std::isfinite(cost)) << n << "x" << m << " band " << band;
      EXPECT_LE(cost, previous + 1e-12);
      previous = cost;
    }
    DtwOptions wide;
    wide.band = n + m;  // a band wider than the matrix is no band
    EXPECT_NEAR(run(c, {}).cost, run(c, wide).cost, 1e-12);
  }
}

TEST(Dtw, RowSpansCoverTheBand) {
  // Spans are monotone, connected, start at column 0 and end at m-1.
  for (const auto& [n, m] : kShapes) {
    for (const std::size_t band : {0u, 1u, 4u}) {
      DtwRowSpan prev{};
      for (std::size_t i = 0; i < n; ++i) {
        const DtwRowSpan s = dtw_row_span(n, m, band, i);
        EXPECT_LE(s.lo, s.hi);
        EXPECT_LT(s.hi, m);
        if (i == 0) {
          EXPECT_EQ(s.lo, 0u);
        } else {
          EXPECT_GE(s.lo, prev.lo);
          EXPECT_GE(s.hi, prev.hi);
          EXPECT_LE(s.lo, prev.hi + 1);
        }
        for (std::size_t j = 0; j < m; ++j) EXPECT_EQ(j >= s.lo && j <= s.hi, allowed(n, m, band, i, j));
        prev = s;
      }
      EXPECT_EQ(prev.hi, m - 1);
    }
  }
}

TEST(Dtw, LengthOneAndEmpty) {
  // One frame against m: the path is the whole row, the cost its sum.
  const std::vector<std::vector<double>> row{{1.0, 2.0, 3.0, 4.0}};
  DtwOptions o;
  o.want_path = true;
  o.band = 0;
  const DtwResult r = run(row, o);
  EXPECT_DOUBLE_EQ(r.cost, 10.0);
  EXPECT_EQ(r.path.size(), 4u);
  const std::vector<std::vector<double>> col{{1.0}, {2.0}, {5.0}};
  EXPECT_DOUBLE_EQ(run(col, o).cost, 8.0);
  const std::vector<std::vector<double>> one{{0.25}};
  EXPECT_DOUBLE_EQ(run(one, o).cost, 0.25);
  EXPECT_EQ(run(one, o).path, (Path{{0, 0}}));
  int calls = 0;
  const DtwResult empty = dtw(0, 5, [&](std::size_t, std::size_t) { return ++calls, 1.0; });
  EXPECT_EQ(empty.cost, kInf);
  EXPECT_EQ(calls, 0);
}

TEST(Dtw, AbandoningNeverChangesAResultBelowTheBound) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> frac(0.0, 2.0);
  for (const auto& [n, m] : kShapes) {
    for (int trial = 0; trial < 10; ++trial) {
      const auto c = random_costs(n, m, rng);
      for (const bool path : {false, true}) {
        DtwOptions o;
        o.want_path = path;
        o.band = trial % 2 == 0 ? std::optional<std::size_t>{} : std::optional<std::size_t>{2};
        const DtwResult exact = run(c, o);
        for (const double bound : {exact.cost, exact.cost * frac(rng), exact.cost * 0.999, 0.0, kInf}) {
          o.abandon_above = bound;
          const DtwResult r = run(c, o);
          if (exact.cost <= bound) {
            EXPECT_EQ(r.cost, exact.cost) << n << "x" << m << " bound " << bound;
            EXPECT_EQ(r.path, exact.path);
          } else {
            EXPECT_EQ(r.cost, kInf) << n << "x" << m << " bound " << bound;
            EXPECT_TRUE(r.path.empty());
          }
        }
      }
    }
  }
}

TEST(Dtw, RemainingRowBoundsAbandonEarlierAndNeverChangeAnExactResult) {
  std::mt19937 rng(6);
  const auto c = random_costs(30, 30, rng);
  const double exact = run(c, {}).cost;
  // A valid bound: every later row adds at least its cheapest cell.
  std::vector<double> remaining(30, 0.0);
  for (std::size_t i = 29; i-- > 0;) remaining[i] = remaining[i + 1] + *std::min_element(c[i + 1].begin(), c[i + 1].end());
  DtwOptions o;
  o.remaining_rows = remaining;
  o.abandon_above = exact;
  EXPECT_EQ(run(c, o).cost, exact);
  std::size_t calls_plain = 0, calls_bounded = 0;
  auto counting = [&](std::size_t& calls) {
    return [&c, &calls](std::size_t i, std::size_t j) {
      ++calls;
      return c[i][j];
    };
  };
  DtwOptions plain;
  plain.abandon_above = 0.5 * exact;
  EXPECT_EQ(dtw(30, 30, counting(calls_plain), plain).cost, kInf);
  o.abandon_above = 0.5 * exact;
  EXPECT_EQ(dtw(30, 30, counting(calls_bounded), o).cost, kInf);
  EXPECT_LT(calls_bounded, calls_plain);
  o.remaining_rows = std::span<const double>(remaining.data(), 29);
  EXPECT_THROW((void)run(c, o), std::invalid_argument);
}

TEST(Dtw, AbandoningStopsEarly) {
  // Costs of 1 everywhere: after row 2 every cell is >= 3 > 2.5, so rows 3.. are never
  // evaluated.
  std::size_t max_row = 0;
  DtwOptions o;
  o.abandon_above = 2.5;
  const DtwResult r = dtw(100, 100, [&](std::size_t i, std::size_t) {
    max_row = (std::max)(max_row, i);
    return 1.0;
  }, o);
  EXPECT_EQ(r.cost, kInf);
  EXPECT_EQ(max_row, 2u);
}

// ---- dtw_frames ------------------------------------------------------------------------------

std::vector<float> random_frames(std::size_t n, std::size_t dims, std::mt19937& rng) {
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<float> v(n * dims);
  for (float& x : v) x = g(rng);
  return v;
}

TEST(DtwFrames, EuclideanFrameCostAgainstTheReference) {
  std::mt19937 rng(5);
  for (const std::size_t dims : {1u, 3u, 15u, 37u}) {
    for (const auto& [n, m] : kShapes) {
      const std::vector<float> a = random_frames(n, dims, rng);
      const std::vector<float> b = random_frames(m, dims, rng);
      std::vector<std::vector<double>> c(n, std::vector<double>(m));
      for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t j = 0; j < m; ++j) {
          double s = 0.0;
          for (std::size_t d = 0; d < dims; ++d) {
            const double x = static_cast<double>(a[i * dims + d]) - static_cast<double>(b[j * dims + d]);
            s += x * x;
          }
          c[i][j] = std::sqrt(s);
        }
      }
      for (const std::optional<std::size_t> band : {std::optional<std::size_t>{}, std::optional<std::size_t>{2}}) {
        const auto [ref_cost, ref_path] = reference(c, band);
        DtwOptions o;
        o.band = band;
        o.want_path = true;
        const DtwResult r = dtw_frames(a.data(), n, b.data(), m, dims, o);
        EXPECT_NEAR(r.cost, ref_cost, 1e-4 * (1.0 + ref_cost)) << dims << " " << n << "x" << m;
        EXPECT_EQ(r.path.size(), ref_path.size());
        expect_valid_path(r.path, n, m);
      }
    }
  }
}

TEST(DtwFrames, IdenticalSequencesCostZeroAndAShiftIsAbsorbed) {
  std::mt19937 rng(8);
  const std::vector<float> a = random_frames(30, 4, rng);
  EXPECT_EQ(dtw_frames(a.data(), 30, a.data(), 30, 4).cost, 0.0);
  // b = a with its first frame repeated: the warp absorbs the repeat at no cost.
  std::vector<float> b(a.begin(), a.begin() + 4);
  b.insert(b.end(), a.begin(), a.end());
  EXPECT_EQ(dtw_frames(a.data(), 30, b.data(), 31, 4).cost, 0.0);
  EXPECT_EQ(dtw_frames(a.data(), 0, b.data(), 31, 4).cost, kInf);
}

TEST(Dtw, SequenceFormCallsTheCostOnElements) {
  // Signatures as plain integers: Hamming cost through the element form equals the index form.
  std::mt19937 rng(12);
  std::vector<std::uint32_t> a(17), b(23);
  for (auto& x : a) x = static_cast<std::uint32_t>(rng());
  for (auto& x : b) x = static_cast<std::uint32_t>(rng());
  auto hamming = [](std::uint32_t x, std::uint32_t y) { return static_cast<double>(std::popcount(x ^ y)); };
  DtwOptions o;
  o.want_path = true;
  o.band = 4;
  const DtwResult by_element = dtw(a, b, hamming, o);
  const DtwResult by_index = dtw(a.size(), b.size(), [&](std::size_t i, std::size_t j) { return hamming(a[i], b[j]); }, o);
  EXPECT_EQ(by_element.cost, by_index.cost);
  EXPECT_EQ(by_element.path, by_index.path);
  std::vector<std::vector<double>> c(a.size(), std::vector<double>(b.size()));
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) c[i][j] = hamming(a[i], b[j]);
  EXPECT_EQ(by_element.cost, reference(c, 4).first);
}

/// Brute force of subsequence DTW: the full DTW of the query against every column range.
struct BruteSubsequence {
  double cost = kInf;
  std::size_t end = 0;
};
BruteSubsequence brute_subsequence(const std::vector<std::vector<double>>& c) {
  const std::size_t n = c.size();
  const std::size_t m = c[0].size();
  BruteSubsequence best;
  for (std::size_t e = 0; e < m; ++e) {
    for (std::size_t b = 0; b <= e; ++b) {
      std::vector<std::vector<double>> sub(n);
      for (std::size_t i = 0; i < n; ++i) sub[i].assign(c[i].begin() + static_cast<std::ptrdiff_t>(b), c[i].begin() + static_cast<std::ptrdiff_t>(e + 1));
      const double v = reference(sub, std::nullopt).first;
      if (v < best.cost - 1e-12) best = {v, e};
    }
  }
  return best;
}

TEST(DtwSubsequence, MatchesTheBruteForceOverEveryRange) {
  std::mt19937 rng(21);
  const std::vector<std::pair<std::size_t, std::size_t>> shapes{{1, 1}, {1, 9}, {3, 3}, {4, 12}, {6, 25}, {10, 10}, {12, 5}};
  for (const auto& [n, m] : shapes) {
    for (int trial = 0; trial < 3; ++trial) {
      const auto c = random_costs(n, m, rng);
      auto cost = [&](std::size_t i, std::size_t j) { return c[i][j]; };
      const BruteSubsequence ref = brute_subsequence(c);
      const SubsequenceMatch fast = dtw_subsequence(n, m, cost);
      SubsequenceOptions po;
      po.want_path = true;
      const SubsequenceMatch with_path = dtw_subsequence(n, m, cost, po);
      EXPECT_NEAR(fast.cost, ref.cost, 1e-12) << n << "x" << m;
      EXPECT_EQ(fast.end, ref.end) << n << "x" << m;
      // The path and the carried start column agree, and the path's cells sum to the cost.
      EXPECT_EQ(with_path.cost, fast.cost);
      EXPECT_EQ(with_path.begin, fast.begin);
      EXPECT_EQ(with_path.end, fast.end);
      ASSERT_FALSE(with_path.path.empty());
      EXPECT_EQ(with_path.path.front(), (std::pair<std::uint32_t, std::uint32_t>(0, static_cast<std::uint32_t>(fast.begin))));
      EXPECT_EQ(with_path.path.back(), (std::pair<std::uint32_t, std::uint32_t>(static_cast<std::uint32_t>(n - 1),
                                                                               static_cast<std::uint32_t>(fast.end))));
      double sum = 0.0;
      for (std::size_t k = 0; k < with_path.path.size(); ++k) {
        sum += c[with_path.path[k].first][with_path.path[k].second];
        if (k == 0) continue;
        const std::uint32_t di = with_path.path[k].first - with_path.path[k - 1].first;
        const std::uint32_t dj = with_path.path[k].second - with_path.path[k - 1].second;
        EXPECT_TRUE((di == 1 && dj == 0) || (di == 0 && dj == 1) || (di == 1 && dj == 1));
      }
      EXPECT_NEAR(sum, fast.cost, 1e-12);
      // And the range found really costs that much as a whole-sequence DTW.
      std::vector<std::vector<double>> sub(n);
      for (std::size_t i = 0; i < n; ++i)
        sub[i].assign(c[i].begin() + static_cast<std::ptrdiff_t>(fast.begin), c[i].begin() + static_cast<std::ptrdiff_t>(fast.end + 1));
      EXPECT_NEAR(reference(sub, std::nullopt).first, fast.cost, 1e-12);
    }
  }
}

TEST(DtwSubsequence, FindsAPlantedQueryAndHonoursAbandoning) {
  std::mt19937 rng(4);
  const std::size_t dims = 3;
  std::vector<float> series = random_frames(60, dims, rng);
  const std::vector<float> query(series.begin() + 20 * dims, series.begin() + 32 * dims);  // frames 20..31
  auto cost = [&](std::size_t i, std::size_t j) {
    double s = 0.0;
    for (std::size_t d = 0; d < dims; ++d) {
      const double x = static_cast<double>(query[i * dims + d]) - static_cast<double>(series[j * dims + d]);
      s += x * x;
    }
    return std::sqrt(s);
  };
  const SubsequenceMatch r = dtw_subsequence(12, 60, cost);
  EXPECT_EQ(r.cost, 0.0);
  EXPECT_EQ(r.begin, 20u);
  EXPECT_EQ(r.end, 31u);
  SubsequenceOptions o;
  o.abandon_above = -1.0;
  EXPECT_EQ(dtw_subsequence(12, 60, cost, o).cost, kInf);
  o.abandon_above = 0.0;
  EXPECT_EQ(dtw_subsequence(12, 60, cost, o).cost, 0.0);
  // Planted twice: equal costs, and the documented tie rule picks the smaller end column.
  std::copy(query.begin(), query.end(), series.begin() + 40 * dims);  // frames 40..51
  const SubsequenceMatch twice = dtw_subsequence(12, 60, cost);
  EXPECT_EQ(twice.cost, 0.0);
  EXPECT_EQ(twice.begin, 20u);
  EXPECT_EQ(twice.end, 31u);
  EXPECT_EQ(dtw_subsequence(0, 60, cost).cost, kInf);
  EXPECT_EQ(dtw_subsequence(12, 0, cost).cost, kInf);
}

}  // namespace
