// Tests for deepsig/learn/units.hpp: the policies model the concept, their functions compute
// the paper's conditionals and free-energy terms, and sampling has the right statistics.
#include <deepsig/learn/units.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace {

using deepsig::Matrix;
using deepsig::Rng;

static_assert(deepsig::VisibleUnits<deepsig::BernoulliUnits>);
static_assert(deepsig::VisibleUnits<deepsig::GaussianUnits>);
static_assert(deepsig::VisibleUnits<deepsig::NoisyGaussianUnits>);
static_assert(!deepsig::VisibleUnits<int>);
struct MissingSample {
  static constexpr std::string_view name = "x";
  static constexpr std::uint32_t file_tag = 9;
  static constexpr float default_learning_rate = 0.1f;
  static constexpr bool binary = true;
  static void activate(deepsig::MatrixView<float>) {}
  static void reconstruct(deepsig::MatrixView<float>, Rng&) {}
  static double free_energy_term(std::span<const float>, std::span<const float>) { return 0; }
};
static_assert(!deepsig::VisibleUnits<MissingSample>);
static_assert(deepsig::GaussianUnits::default_learning_rate < deepsig::BernoulliUnits::default_learning_rate);
static_assert(deepsig::BernoulliUnits::file_tag != deepsig::GaussianUnits::file_tag &&
              deepsig::GaussianUnits::file_tag != deepsig::NoisyGaussianUnits::file_tag);

TEST(Units, PortableExpIsAccurate) {
  double worst = 0.0;
  for (float x = -87.0f; x <= 88.0f; x += 0.00731f) {
    const double ref = std::exp(static_cast<double>(x));
    worst = std::max(worst, std::abs(deepsig::portable_exp(x) - ref) / ref);
  }
  EXPECT_LT(worst, 3e-7);
  EXPECT_EQ(deepsig::portable_exp(0.0f), 1.0f);
  EXPECT_TRUE(std::isfinite(deepsig::portable_exp(1000.0f)));
  EXPECT_GT(deepsig::portable_exp(-1000.0f), 0.0f);
  EXPECT_TRUE(std::isnan(deepsig::portable_exp(std::nanf(""))));
}

TEST(Units, SigmoidAndSoftplusAreStable) {
  EXPECT_FLOAT_EQ(deepsig::sigmoid(0.0f), 0.5f);
  EXPECT_LT(deepsig::sigmoid(-1000.0f), 1e-37f);
  EXPECT_EQ(deepsig::sigmoid(1000.0f), 1.0f);
  double worst = 0.0;
  for (float x = -30.0f; x <= 30.0f; x += 0.001f) {
    const double ref = 1.0 / (1.0 + std::exp(-static_cast<double>(x)));
    worst = std::max(worst, std::abs(deepsig::sigmoid(x) - ref) / ref);
  }
  EXPECT_LT(worst, 4e-7);
  EXPECT_NEAR(deepsig::sigmoid(2.0f), 1.0 / (1.0 + std::exp(-2.0)), 1e-7);
  EXPECT_NEAR(deepsig::softplus(0.0), std::log(2.0), 1e-15);
  EXPECT_NEAR(deepsig::softplus(800.0), 800.0, 1e-12);
  EXPECT_NEAR(deepsig::softplus(-800.0), 0.0, 1e-300);
  EXPECT_NEAR(deepsig::softplus(-3.0), std::log1p(std::exp(-3.0)), 1e-15);
}

TEST(Units, BernoulliMeansAndSamples) {
  Matrix<float> m(1, 3);
  m(0, 0) = 0.0f;
  m(0, 1) = 3.0f;
  m(0, 2) = -3.0f;
  deepsig::BernoulliUnits::activate(m.view());
  EXPECT_FLOAT_EQ(m(0, 0), 0.5f);
  EXPECT_NEAR(m(0, 1), 1.0 / (1.0 + std::exp(-3.0)), 1e-7);
  Rng rng(1);
  Matrix<float> p(2000, 1, 0.25f);
  deepsig::BernoulliUnits::sample(p.view(), rng);
  double ones = 0;
  for (std::size_t r = 0; r < 2000; ++r) {
    EXPECT_TRUE(p(r, 0) == 0.0f || p(r, 0) == 1.0f);
    ones += p(r, 0);
  }
  EXPECT_NEAR(ones / 2000, 0.25, 0.04);
  const std::vector<float> v{1, 0, 1}, a{0.5f, 2.0f, -1.0f};
  EXPECT_DOUBLE_EQ(deepsig::BernoulliUnits::free_energy_term(v, a), -(0.5 - 1.0));
}

TEST(Units, GaussianMeanFieldAndNoisyReconstruction) {
  Rng rng(2);
  Matrix<float> m(1, 2);
  m(0, 0) = 1.5f;
  m(0, 1) = -2.0f;
  deepsig::GaussianUnits::activate(m.view());
  deepsig::GaussianUnits::reconstruct(m.view(), rng);
  EXPECT_EQ(m(0, 0), 1.5f);  // mean-field: unchanged
  EXPECT_EQ(m(0, 1), -2.0f);
  Matrix<float> noisy(20000, 1, 3.0f);
  deepsig::NoisyGaussianUnits::reconstruct(noisy.view(), rng);
  double s = 0, s2 = 0;
  for (std::size_t r = 0; r < 20000; ++r) {
    s += noisy(r, 0);
    s2 += (noisy(r, 0) - 3.0) * (noisy(r, 0) - 3.0);
  }
  EXPECT_NEAR(s / 20000, 3.0, 0.03);
  EXPECT_NEAR(s2 / 20000, 1.0, 0.04);  // unit variance (sigma = 1, eq. 4)
  const std::vector<float> v{1, 2}, a{0, 4};
  EXPECT_DOUBLE_EQ(deepsig::GaussianUnits::free_energy_term(v, a), 0.5 * (1 + 4));
}

}  // namespace
