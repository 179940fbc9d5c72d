// Tests for deepsig/eval/baselines.hpp: PCA directions against a reference covariance, PCA sign
// codes on separated clusters, SimHash angle statistics and seeding, the code layout and its
// conversion to Signature, shape validation, the Euclidean and random distances.
#include <deepsig/eval/baselines.hpp>
#include <deepsig/eval/metrics.hpp>
#include <deepsig/math/random.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

namespace {

using deepsig::Matrix;
using deepsig::MatrixView;
using deepsig::PcaSignCoder;
using deepsig::SimHashCoder;
using Views = std::vector<MatrixView<const float>>;

Matrix<float> gaussian(std::size_t rows, std::size_t cols, std::uint64_t seed, double mean = 0.0, double sd = 1.0) {
  deepsig::Rng rng(seed);
  Matrix<float> m(rows, cols);
  for (std::size_t i = 0; i < rows * cols; ++i) m.data()[i] = static_cast<float>(rng.normal(mean, sd));
  return m;
}

bool code_bit(const std::vector<std::uint32_t>& words, std::size_t per, std::size_t row, std::size_t bit) {
  return ((words[row * per + bit / 32] >> (bit % 32)) & 1u) != 0;
}

// The covariance of the standardized data, the plain way.
Matrix<double> reference_correlation(const Matrix<float>& x, const deepsig::Standardizer& s) {
  const std::size_t n = x.rows(), f = x.cols();
  Matrix<float> z(n, f);
  s.apply(x.view(), z.view());
  std::vector<double> mean(f, 0.0);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t k = 0; k < f; ++k) mean[k] += z(r, k) / static_cast<double>(n);
  Matrix<double> c(f, f, 0.0);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t i = 0; i < f; ++i)
      for (std::size_t k = 0; k < f; ++k) c(i, k) += (z(r, i) - mean[i]) * (z(r, k) - mean[k]) / static_cast<double>(n);
  return c;
}

TEST(PcaSignCoder, DirectionsAreEigenvectorsOfTheStandardizedCovariance) {
  // Correlated columns: x = z M with a random mixing matrix, plus per-column scales and offsets
  // (which the standardization removes).
  const std::size_t n = 700, f = 24, bits = 10;
  const Matrix<float> z = gaussian(n, f, 1);
  const Matrix<float> mix = gaussian(f, f, 2);
  Matrix<float> x(n, f, 0.0f);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t k = 0; k < f; ++k) {
      double acc = 0.0;
      for (std::size_t i = 0; i < f; ++i) acc += static_cast<double>(z(r, i)) * mix(i, k);
      x(r, k) = static_cast<float>(acc * static_cast<double>(k + 1) + 10.0 * static_cast<double>(k));
    }
  PcaSignCoder pca;
  const Views ch = {x.view()};
  pca.fit(ch, bits);
  ASSERT_EQ(pca.channels(), 1u);
  ASSERT_EQ(pca.bits_per_channel(), bits);
  const Matrix<double> c = reference_correlation(x, pca.standardizer(0));
  const deepsig::SymmetricEigen want = deepsig::symmetric_eigen(c.view(), bits);
  const auto dirs = pca.directions(0);
  const auto values = pca.eigenvalues(0);
  ASSERT_EQ(values.size(), bits);
  for (std::size_t j = 0; j < bits; ++j) {
    EXPECT_NEAR(values[j], want.values[j], 1e-9 * want.values[0]) << j;
    if (j > 0) {
      EXPECT_GE(values[j - 1], values[j]);
    }
    // Residual of the stored (float) direction and its orthonormality.
    double res = 0.0, norm = 0.0;
    for (std::size_t i = 0; i < f; ++i) {
      double cv = 0.0;
      for (std::size_t k = 0; k < f; ++k) cv += c(i, k) * dirs(j, k);
      res += (cv - values[j] * dirs(j, i)) * (cv - values[j] * dirs(j, i));
      norm += static_cast<double>(dirs(j, i)) * dirs(j, i);
    }
    EXPECT_LT(std::sqrt(res), 1e-5 * values[0]) << j;
    EXPECT_NEAR(norm, 1.0, 1e-6);
    // The deterministic sign: largest |component| positive.
    std::size_t best = 0;
    for (std::size_t k = 1; k < f; ++k)
      if (std::fabs(dirs(j, k)) > std::fabs(dirs(j, best))) best = k;
    EXPECT_GT(dirs(j, best), 0.0f) << j;
  }
}

TEST(PcaSignCoder, TwoPerfectlyCorrelatedColumnsGiveTheDiagonal) {
  // Column 1 = 3 * column 0 + 5: correlation 1, eigenvalues 2 and 0, first direction (1, 1)/sqrt2.
  const Matrix<float> a = gaussian(500, 1, 4);
  Matrix<float> x(500, 2);
  for (std::size_t r = 0; r < 500; ++r) {
    x(r, 0) = a(r, 0);
    x(r, 1) = 3.0f * a(r, 0) + 5.0f;
  }
  PcaSignCoder pca;
  const Views ch = {x.view()};
  pca.fit(ch, 2);
  EXPECT_NEAR(pca.eigenvalues(0)[0], 2.0, 1e-5);
  EXPECT_NEAR(pca.eigenvalues(0)[1], 0.0, 1e-5);
  EXPECT_NEAR(pca.directions(0)(0, 0), std::sqrt(0.5), 1e-5);
  EXPECT_NEAR(pca.directions(0)(0, 1), std::sqrt(0.5), 1e-5);
  // Bit 0 is the sign of the (standardized) value.
  const std::vector<std::uint32_t> codes = pca.encode(ch);
  for (std::size_t r = 0; r < 500; ++r) {
    const float zr = (a(r, 0) - pca.standardizer(0).mean()[0]) / pca.standardizer(0).stddev()[0];
    if (std::fabs(zr) > 1e-3f) {
      EXPECT_EQ(code_bit(codes, 1, r, 0), zr > 0.0f) << r;
    }
  }
}

TEST(PcaSignCoder, SignCodesSeparateTwoClusters) {
  // Two clusters at +-4 along a random direction in 40 dimensions, unit noise; two channels.
  const std::size_t n = 400, f = 40, bits = 8;
  deepsig::Rng rng(8);
  std::vector<double> axis(f);
  double norm = 0.0;
  for (double& v : axis) {
    v = rng.normal();
    norm += v * v;
  }
  for (double& v : axis) v /= std::sqrt(norm);
  Matrix<float> x0(n, f), x1(n, f);
  std::vector<int> cluster(n);
  for (std::size_t r = 0; r < n; ++r) {
    cluster[r] = r % 2 == 0 ? 1 : -1;
    for (std::size_t k = 0; k < f; ++k) {
      x0(r, k) = static_cast<float>(4.0 * cluster[r] * axis[k] + rng.normal());
      x1(r, k) = static_cast<float>(rng.normal());  // a channel without structure
    }
  }
  PcaSignCoder pca;
  const Views ch = {x0.view(), x1.view()};
  pca.fit(ch, bits);
  const std::vector<std::uint32_t> codes = pca.encode(ch);
  ASSERT_EQ(pca.words_per_code(), 1u);
  // The leading direction is the cluster axis, so bit 0 of channel 0 is the cluster.
  const bool first = code_bit(codes, 1, 0, 0);
  for (std::size_t r = 0; r < n; ++r) {
    EXPECT_EQ(code_bit(codes, 1, r, 0), cluster[r] == cluster[0] ? first : !first) << r;
  }
  EXPECT_GT(pca.eigenvalues(0)[0], 5.0 * pca.eigenvalues(0)[1]);
  // Same data, same codes.
  PcaSignCoder again;
  again.fit(ch, bits);
  EXPECT_EQ(again.encode(ch), codes);
  // One PCA bit of channel 0 is a perfect retrieval code for the clusters: every same-cluster
  // segment at distance 0, every other at 1 (the cluster is the label).
  const std::vector<std::uint32_t> only0 = [&] {
    PcaSignCoder p0;
    const Views c0 = {x0.view()};
    p0.fit(c0, 1);
    return p0.encode(c0);
  }();
  const deepsig::RetrievalScores s =
      deepsig::evaluate_leave_one_out(n, deepsig::CodeHammingDistance{only0, 1}, cluster, {});
  EXPECT_EQ(s.p_at_1, 1.0);
  EXPECT_EQ(s.map, 1.0);
  // With all 8 bits (7 of them noise directions) same-cluster codes are still closer on average.
  const deepsig::CodeHammingDistance hd{codes, 1};
  double within = 0.0, between = 0.0;
  std::size_t nw = 0, nb = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < i; ++j) {
      if (cluster[i] == cluster[j]) {
        within += hd(i, j);
        ++nw;
      } else {
        between += hd(i, j);
        ++nb;
      }
    }
  EXPECT_GT(between / static_cast<double>(nb), within / static_cast<double>(nw) + 0.9);
}

TEST(PcaSignCoder, RankDeficientChannelStillGivesAllBits) {
  // 5 segments, 12 features: at most 4 non-degenerate directions, 8 bits asked for.
  const Matrix<float> x = gaussian(5, 12, 6);
  PcaSignCoder pca;
  const Views ch = {x.view()};
  pca.fit(ch, 8);
  const auto ev = pca.eigenvalues(0);
  for (std::size_t j = 4; j < 8; ++j) EXPECT_NEAR(ev[j], 0.0, 1e-9);
  EXPECT_GT(ev[3], 1e-3);
  PcaSignCoder again;
  again.fit(ch, 8);
  EXPECT_EQ(again.encode(ch), pca.encode(ch));
}

TEST(SimHashCoder, HammingDistanceApproximatesTheAngle) {
  // Standardized inputs are about N(0, 1); pairs at angles spread over (0, pi).
  const std::size_t f = 32, bits = 2048, pairs = 60;
  const Matrix<float> train = gaussian(4000, f, 10);
  SimHashCoder sh;
  const Views tr = {train.view()};
  sh.fit(tr, bits, 123);
  const Matrix<float> a = gaussian(pairs, f, 11), b = gaussian(pairs, f, 12);
  Matrix<float> x(2 * pairs, f);
  for (std::size_t p = 0; p < pairs; ++p) {
    const double t = std::numbers::pi * (static_cast<double>(p) + 0.5) / static_cast<double>(pairs);
    for (std::size_t k = 0; k < f; ++k) {
      x(2 * p, k) = a(p, k);
      x(2 * p + 1, k) = static_cast<float>(std::cos(t) * a(p, k) + std::sin(t) * b(p, k));
    }
  }
  const Views ch = {x.view()};
  const std::vector<std::uint32_t> codes = sh.encode(ch);
  const std::size_t per = sh.words_per_code();
  ASSERT_EQ(per, bits / 32);
  Matrix<float> z(2 * pairs, f);
  sh.standardizer(0).apply(x.view(), z.view());
  const deepsig::CodeHammingDistance hd{codes, per};
  double mean_error = 0.0;
  for (std::size_t p = 0; p < pairs; ++p) {
    double dot = 0.0, na = 0.0, nb = 0.0;
    for (std::size_t k = 0; k < f; ++k) {
      dot += static_cast<double>(z(2 * p, k)) * z(2 * p + 1, k);
      na += static_cast<double>(z(2 * p, k)) * z(2 * p, k);
      nb += static_cast<double>(z(2 * p + 1, k)) * z(2 * p + 1, k);
    }
    const double prob = std::acos(std::clamp(dot / std::sqrt(na * nb), -1.0, 1.0)) / std::numbers::pi;
    const double expected = prob * static_cast<double>(bits);
    const double sigma = std::sqrt(static_cast<double>(bits) * prob * (1.0 - prob));
    const double got = hd(2 * p, 2 * p + 1);
    EXPECT_NEAR(got, expected, 5.0 * sigma + 2.0) << "pair " << p << " angle/pi " << prob;
    mean_error += (got - expected) / static_cast<double>(bits) / static_cast<double>(pairs);
  }
  EXPECT_LT(std::fabs(mean_error), 0.01);
}

TEST(SimHashCoder, SeedsAndChannels) {
  const Matrix<float> x = gaussian(200, 16, 20);
  const Views two = {x.view(), x.view()};  // the same data in two channels
  SimHashCoder a, b, c;
  a.fit(two, 32, 5);
  b.fit(two, 32, 5);
  c.fit(two, 32, 6);
  const std::vector<std::uint32_t> ca = a.encode(two), cb = b.encode(two), cc = c.encode(two);
  ASSERT_EQ(a.words_per_code(), 2u);
  EXPECT_EQ(ca, cb);
  EXPECT_NE(ca, cc);
  // The hyperplanes come from Rng(derive_seed(seed, channel)), hyperplane after hyperplane.
  deepsig::Rng rng(deepsig::derive_seed(5, 1));
  for (std::size_t j = 0; j < 32; ++j)
    for (std::size_t k = 0; k < 16; ++k) ASSERT_EQ(a.directions(1)(j, k), static_cast<float>(rng.normal()));
  // Channels draw different hyperplanes: identical inputs give different channel codes.
  std::size_t differ = 0;
  for (std::size_t r = 0; r < 200; ++r) differ += ca[r * 2] != ca[r * 2 + 1] ? 1u : 0u;
  EXPECT_GT(differ, 190u);
  // Different seeds differ in about half the bits.
  std::size_t diff_bits = 0;
  for (std::size_t i = 0; i < ca.size(); ++i) diff_bits += static_cast<std::size_t>(std::popcount(ca[i] ^ cc[i]));
  EXPECT_GT(diff_bits, ca.size() * 32 / 3);
}

TEST(ProjectionCoder, CodeLayoutMatchesSignature) {
  // 3 channels of 7 bits (21 bits, one word) and the paper's 5 x 32.
  const Matrix<float> c0 = gaussian(50, 9, 30), c1 = gaussian(50, 4, 31), c2 = gaussian(50, 11, 32);
  const Views ch = {c0.view(), c1.view(), c2.view()};
  SimHashCoder sh;
  sh.fit(ch, 7, 99);
  const std::vector<std::uint32_t> words = sh.encode(ch);
  ASSERT_EQ(sh.words_per_code(), 1u);
  const auto sigs = deepsig::to_signatures<3, 7>(sh, words);
  ASSERT_EQ(sigs.size(), 50u);
  const std::array<const Matrix<float>*, 3> raw = {&c0, &c1, &c2};
  std::size_t checked = 0;
  for (std::size_t r = 0; r < 50; ++r) {
    EXPECT_EQ(words[r] >> 21, 0u);  // unused high bits are zero
    for (std::size_t c = 0; c < 3; ++c) {
      const auto& st = sh.standardizer(c);
      const auto dirs = sh.directions(c);
      for (std::size_t j = 0; j < 7; ++j) {
        double proj = 0.0;
        for (std::size_t k = 0; k < dirs.cols(); ++k) {
          const double zk = (static_cast<double>((*raw[c])(r, k)) - st.mean()[k]) / st.stddev()[k];
          proj += zk * dirs(j, k);
        }
        EXPECT_EQ(sigs[r][c * 7 + j], code_bit(words, 1, r, c * 7 + j));
        if (std::fabs(proj) > 1e-3) {
          EXPECT_EQ(sigs[r][c * 7 + j], proj > 0.0) << r << " " << c << " " << j;
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 1000u);
  EXPECT_THROW(((void)deepsig::to_signatures<3, 8>(sh, words)), deepsig::training_error);
  EXPECT_THROW(((void)deepsig::to_signatures<2, 7>(sh, words)), deepsig::training_error);

  const Matrix<float> big = gaussian(40, 45, 33);
  const Views five = {big.view(), big.view(), big.view(), big.view(), big.view()};
  PcaSignCoder pca;
  pca.fit(five, 32);
  ASSERT_EQ(pca.words_per_code(), 5u);
  const std::vector<std::uint32_t> w5 = pca.encode(five);
  const auto sig160 = deepsig::encode_signatures<5, 32>(pca, five);
  ASSERT_EQ(sig160.size(), 40u);
  const deepsig::CodeHammingDistance hd{w5, 5};
  for (std::size_t r = 0; r < 40; ++r) {
    for (std::size_t i = 0; i < 160; ++i) EXPECT_EQ(sig160[r][i], code_bit(w5, 5, r, i));
    // Identical channels give identical channel codes.
    EXPECT_EQ(sig160[r].channel(0), sig160[r].channel(4));
    EXPECT_EQ(hd(r, (r + 1) % 40), static_cast<double>(deepsig::hamming(sig160[r], sig160[(r + 1) % 40])));
  }
}

// Eq. 5 over packed codes against a bit-by-bit count, for channels that fill whole words (32),
// share a word (12) and straddle words (20 bits: channel 1 is bits 20-39), with one weight 0.
TEST(WeightedCodeDistance, WeighsEachChannelsBitsAgainstABitCount) {
  deepsig::Rng rng(7);
  for (const std::size_t bits : {std::size_t{32}, std::size_t{12}, std::size_t{20}}) {
    const std::vector<double> weights = {1.0, 2.5, 0.0, 0.25, 3.0};
    const std::size_t words = (5 * bits + 31) / 32, n = 9;
    std::vector<std::uint32_t> codes(n * words);
    for (auto& w : codes) w = static_cast<std::uint32_t>(rng.next_u64());
    for (std::size_t r = 0; r < n; ++r) {  // unused high bits are zero, as encoders leave them
      const std::size_t used = 5 * bits - (words - 1) * 32;
      if (used < 32) codes[r * words + words - 1] &= (std::uint32_t{1} << used) - 1;
    }
    const deepsig::WeightedCodeDistance wd(codes, words, bits, weights);
    const std::vector<double> ones(5, 1.0);
    const deepsig::WeightedCodeDistance plain(codes, words, bits, ones);
    const deepsig::CodeHammingDistance hd{codes, words};
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) {
        double expect = 0.0;
        for (std::size_t c = 0; c < 5; ++c) {
          int differ = 0;
          for (std::size_t b = c * bits; b < (c + 1) * bits; ++b) differ += code_bit(codes, words, i, b) != code_bit(codes, words, j, b);
          expect += weights[c] * differ;
        }
        EXPECT_DOUBLE_EQ(wd(i, j), expect) << bits << " bits, codes " << i << ", " << j;
        EXPECT_DOUBLE_EQ(plain(i, j), hd(i, j)) << bits << " bits";
      }
    }
  }
  const std::vector<std::uint32_t> one(5, 0u);
  const std::vector<double> bad = {1.0, -1.0}, nan = {std::numeric_limits<double>::quiet_NaN()}, five(5, 1.0);
  EXPECT_THROW(deepsig::WeightedCodeDistance(one, 5, 32, bad), deepsig::error);
  EXPECT_THROW(deepsig::WeightedCodeDistance(one, 5, 32, nan), deepsig::error);
  EXPECT_THROW(deepsig::WeightedCodeDistance(one, 4, 32, five), deepsig::error);  // 160 bits in 4 words
  EXPECT_THROW(deepsig::WeightedCodeDistance(one, 5, 0, five), deepsig::error);
}

TEST(ProjectionCoder, ShapesAreValidated) {
  const Matrix<float> a = gaussian(30, 8, 40), b = gaussian(30, 5, 41), short_rows = gaussian(29, 5, 42);
  const Views ok = {a.view(), b.view()};
  const Views rows_differ = {a.view(), short_rows.view()};
  const Views one = {a.view()};
  const Views swapped = {b.view(), a.view()};
  SimHashCoder sh;
  EXPECT_THROW((void)sh.encode(ok), deepsig::training_error);  // not fitted
  EXPECT_THROW(sh.fit(rows_differ, 16, 1), deepsig::training_error);
  EXPECT_THROW(sh.fit(ok, 0, 1), deepsig::training_error);
  EXPECT_THROW(sh.fit(Views{}, 16, 1), deepsig::training_error);
  const Matrix<float> none(0, 8);
  const Views empty_rows = {none.view()};
  EXPECT_THROW(sh.fit(empty_rows, 16, 1), deepsig::training_error);
  sh.fit(ok, 16, 1);
  EXPECT_THROW((void)sh.encode(one), deepsig::training_error);          // channel count
  EXPECT_THROW((void)sh.encode(rows_differ), deepsig::training_error);  // rows differ
  EXPECT_THROW((void)sh.encode(swapped), deepsig::training_error);      // feature counts
  std::vector<std::uint32_t> out(30 * sh.words_per_code() - 1);
  EXPECT_THROW(sh.encode(ok, out), deepsig::training_error);  // output size
  out.resize(30 * sh.words_per_code());
  EXPECT_NO_THROW(sh.encode(ok, out));
  Matrix<float> bad = a;
  bad(3, 2) = std::numeric_limits<float>::quiet_NaN();
  const Views with_nan = {bad.view(), b.view()};
  EXPECT_THROW((void)sh.encode(with_nan), deepsig::training_error);
  EXPECT_THROW(sh.fit(with_nan, 16, 1), deepsig::training_error);
  PcaSignCoder pca;
  EXPECT_THROW(pca.fit(ok, 6), deepsig::training_error);  // channel 1 has only 5 features
  EXPECT_NO_THROW(pca.fit(ok, 5));
  EXPECT_THROW((void)pca.encode(one), deepsig::training_error);
}

TEST(PcaSignCoder, Fits750Features) {
  // The paper's largest channel input: 750 features; 2000 training segments. Unit tests assert
  // no times.
  const Matrix<float> x = gaussian(2000, 750, 50);
  PcaSignCoder pca;
  const Views ch = {x.view()};
  pca.fit(ch, 32);
  for (std::size_t i = 1; i < pca.eigenvalues(0).size(); ++i) EXPECT_LE(pca.eigenvalues(0)[i], pca.eigenvalues(0)[i - 1]);
  EXPECT_EQ(pca.eigenvalues(0).size(), 32u);
}

TEST(Euclidean, DistancesAndConcatenation) {
  const std::array<float, 2> p = {0.0f, 0.0f}, q = {3.0f, 4.0f};
  EXPECT_DOUBLE_EQ(deepsig::euclidean_distance(p, q), 5.0);
  Matrix<float> c0(3, 2), c1(3, 1);
  for (std::size_t r = 0; r < 3; ++r) {
    c0(r, 0) = static_cast<float>(r);
    c0(r, 1) = 10.0f * static_cast<float>(r);
    c1(r, 0) = 7.0f;  // constant: standardizes to 0
  }
  const Views ch = {c0.view(), c1.view()};
  const Matrix<float> raw = deepsig::concatenate_channels(ch);
  ASSERT_EQ(raw.cols(), 3u);
  EXPECT_EQ(raw(2, 1), 20.0f);
  EXPECT_EQ(raw(1, 2), 7.0f);
  const auto stats = deepsig::fit_standardizers(ch);
  const Matrix<float> z = deepsig::concatenate_channels(ch, stats);
  const float s = std::sqrt(2.0f / 3.0f);
  EXPECT_NEAR(z(0, 0), -1.0f / s, 1e-6f);
  EXPECT_NEAR(z(2, 1), 1.0f / s, 1e-6f);
  EXPECT_EQ(z(1, 2), 0.0f);
  const deepsig::EuclideanDistance d{z.view()};
  EXPECT_NEAR(d(0, 2), std::sqrt(2.0) * 2.0 / std::sqrt(2.0 / 3.0), 1e-5);
  EXPECT_EQ(d(1, 2), d(2, 1));
  const Matrix<float> bad_rows(2, 1);
  const Views mismatched = {c0.view(), bad_rows.view()};
  EXPECT_THROW((void)deepsig::concatenate_channels(mismatched), deepsig::training_error);
  const std::vector<deepsig::Standardizer> one_stat(1, stats[0]);
  EXPECT_THROW((void)deepsig::concatenate_channels(ch, one_stat), deepsig::training_error);
  const std::vector<deepsig::Standardizer> swapped = {stats[1], stats[0]};
  EXPECT_THROW((void)deepsig::concatenate_channels(ch, swapped), deepsig::training_error);
}

TEST(RandomDistance, SymmetricDeterministicUniform) {
  const auto d = deepsig::random_distance(17);
  const auto e = deepsig::random_distance(18);
  double sum = 0.0;
  std::size_t same = 0, count = 0;
  for (std::size_t i = 0; i < 100; ++i)
    for (std::size_t j = 0; j < i; ++j) {
      const double v = d(i, j);
      EXPECT_EQ(v, d(j, i));
      EXPECT_EQ(v, deepsig::random_distance(17)(i, j));
      EXPECT_GE(v, 0.0);
      EXPECT_LT(v, 1.0);
      same += v == e(i, j) ? 1u : 0u;
      sum += v;
      ++count;
    }
  EXPECT_EQ(same, 0u);
  EXPECT_NEAR(sum / static_cast<double>(count), 0.5, 0.02);
  // As a ranking it scores at chance: 4 balanced classes, mAP and P@1 near 1/4.
  const std::size_t n = 400;
  std::vector<int> labels(n);
  for (std::size_t i = 0; i < n; ++i) labels[i] = static_cast<int>(i % 4);
  const deepsig::RetrievalScores s = deepsig::evaluate_leave_one_out(n, d, labels, {}, 2);
  EXPECT_NEAR(s.p_at_1, 0.25, 0.06);
  EXPECT_NEAR(s.map, 0.25, 0.03);
}

}  // namespace
