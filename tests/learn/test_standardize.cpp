// Tests for deepsig/learn/standardize.hpp: statistics, constant columns, inverse, validation.
#include <deepsig/learn/standardize.hpp>
#include <deepsig/math/random.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

using deepsig::Matrix;
using deepsig::Standardizer;

TEST(Standardizer, ZeroMeanUnitVariance) {
  deepsig::Rng rng(1);
  Matrix<float> d(1000, 3);
  for (std::size_t r = 0; r < 1000; ++r) {
    d(r, 0) = static_cast<float>(rng.normal(100.0, 20.0));
    d(r, 1) = static_cast<float>(rng.normal(-5.0, 0.001));
    d(r, 2) = static_cast<float>(rng.uniform(0.0, 1.0));
  }
  Standardizer s;
  s.fit(d);
  EXPECT_EQ(s.size(), 3u);
  EXPECT_EQ(s.constant_columns(), 0u);
  EXPECT_NEAR(s.mean()[0], 100.0, 2.0);
  EXPECT_NEAR(s.stddev()[0], 20.0, 1.5);
  EXPECT_NEAR(s.stddev()[1], 0.001, 1e-4);
  Matrix<float> x = d;
  s.apply(x.view());
  for (std::size_t c = 0; c < 3; ++c) {
    double m = 0, v = 0;
    for (std::size_t r = 0; r < 1000; ++r) m += x(r, c);
    m /= 1000;
    for (std::size_t r = 0; r < 1000; ++r) v += (x(r, c) - m) * (x(r, c) - m);
    EXPECT_NEAR(m, 0.0, 1e-3) << c;  // column 1: float ulp(5) is 5e-4 of its std
    EXPECT_NEAR(v / 1000, 1.0, 1e-3) << c;
  }
  s.invert(x.view());
  for (std::size_t r = 0; r < 1000; ++r) {
    for (std::size_t c = 0; c < 3; ++c) EXPECT_NEAR(x(r, c), d(r, c), 1e-4 * (1 + std::abs(d(r, c))));
  }
  Matrix<float> y(1000, 3);
  s.apply(d, y.view());
  s.apply(d.view());
  EXPECT_EQ(y, d);
}

TEST(Standardizer, ConstantColumnsMapToZeroNotNaN) {
  Matrix<float> d(16045, 2);
  for (std::size_t r = 0; r < d.rows(); ++r) {
    d(r, 0) = 0.1f;  // a sum of many 0.1f is not exactly 16045 * 0.1f: must still be constant
    d(r, 1) = static_cast<float>(r % 7);
  }
  Standardizer s;
  s.fit(d);
  EXPECT_EQ(s.constant_columns(), 1u);
  EXPECT_EQ(s.stddev()[0], 1.0f);
  s.apply(d.view());
  for (std::size_t r = 0; r < d.rows(); ++r) {
    EXPECT_EQ(d(r, 0), 0.0f);
    EXPECT_TRUE(std::isfinite(d(r, 1)));
  }
}

TEST(Standardizer, RejectsBadInput) {
  Matrix<float> empty(0, 3);
  Standardizer s;
  EXPECT_THROW(s.fit(empty), deepsig::training_error);
  Matrix<float> nan(3, 2, 1.0f);
  nan(2, 1) = std::numeric_limits<float>::quiet_NaN();
  try {
    s.fit(nan);
    ADD_FAILURE();
  } catch (const deepsig::training_error& e) {
    EXPECT_STREQ(e.what(), "standardizer: value at row 2, column 1 is not finite");
  }
  EXPECT_THROW(Standardizer({0.0f, 1.0f}, {1.0f}), deepsig::training_error);
  EXPECT_THROW(Standardizer({0.0f}, {0.0f}), deepsig::training_error);
  EXPECT_THROW(Standardizer({0.0f}, {std::numeric_limits<float>::infinity()}), deepsig::training_error);
  EXPECT_NO_THROW(Standardizer({0.0f}, {2.0f}));
}

TEST(Standardizer, IdentityByDefault) {
  Standardizer s(4);
  Matrix<float> d(2, 4, 3.0f);
  s.apply(d.view());
  EXPECT_EQ(d(1, 3), 3.0f);
}

}  // namespace
