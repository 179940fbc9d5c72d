// Tests for deepsig/learn/stack.hpp: layer sizes as compile-time data, greedy training shapes and
// progress, mean-field encoding against a hand-written forward pass, early stop.
#include <deepsig/learn/stack.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace {

using deepsig::EncoderStack;
using deepsig::LayerSizes;
using deepsig::Matrix;
using deepsig::Rng;

static_assert(deepsig::PaperLayers::count == 4);
static_assert(deepsig::PaperLayers::top == 32);
static_assert(deepsig::PaperLayers::values[1] == 128);
static_assert(LayerSizes<7>::top == 7);
static_assert(deepsig::LayerSizeList<LayerSizes<3, 2>>);
static_assert(!deepsig::LayerSizeList<int>);

TEST(LayerSizes, ToString) {
  EXPECT_EQ(deepsig::PaperLayers::to_string(), "200-128-64-32");
  EXPECT_EQ(LayerSizes<8>::to_string(), "8");
}

Matrix<float> random_data(std::size_t n, std::size_t d, Rng& rng) {
  Matrix<float> m(n, d);
  for (std::size_t r = 0; r < n; ++r) {
    for (float& x : m.row(r)) x = static_cast<float>(rng.normal());
  }
  return m;
}

TEST(EncoderStack, ShapesOfAnUntrainedStack) {
  EncoderStack<deepsig::PaperLayers> s(350);
  EXPECT_EQ(s.input_size(), 350u);
  EXPECT_EQ(s.bottom().visible(), 350u);
  EXPECT_EQ(s.bottom().hidden(), 200u);
  EXPECT_EQ(s.upper(1).visible(), 200u);
  EXPECT_EQ(s.upper(1).hidden(), 128u);
  EXPECT_EQ(s.upper(3).visible(), 64u);
  EXPECT_EQ(s.upper(3).hidden(), 32u);
}

TEST(EncoderStack, GreedyTrainingVisitsEveryLayerInOrder) {
  Rng rng(1);
  const Matrix<float> data = random_data(120, 12, rng);
  EncoderStack<LayerSizes<10, 6, 3>> s(12);
  deepsig::StackTrainOptions opt;
  opt.gaussian.epochs = 4;
  opt.bernoulli.epochs = 2;
  std::vector<std::pair<std::size_t, std::uint32_t>> seen;
  const auto report = s.train(data, opt, rng, 3, "channel 'x'", [&](const deepsig::EpochStats& e) {
    EXPECT_EQ(e.channel, 3u);
    seen.emplace_back(e.layer, e.epoch);
    return true;
  });
  EXPECT_FALSE(report.stopped);
  const std::vector<std::pair<std::size_t, std::uint32_t>> expected{{0, 1}, {0, 2}, {0, 3}, {0, 4}, {1, 1},
                                                                    {1, 2}, {2, 1}, {2, 2}};
  EXPECT_EQ(seen, expected);
  EXPECT_EQ(report.epochs.size(), 8u);
  // Every layer was initialized and moved away from zero.
  EXPECT_GT(s.bottom().max_abs_weight(), 0.0);
  EXPECT_GT(s.upper(1).max_abs_weight(), 0.0);
  EXPECT_GT(s.upper(2).max_abs_weight(), 0.0);
}

TEST(EncoderStack, StopLeavesTheStackAsItWas) {
  Rng rng(2);
  const Matrix<float> data = random_data(50, 5, rng);
  EncoderStack<LayerSizes<4, 2>> s(5);
  const auto before = s;
  deepsig::StackTrainOptions opt;
  opt.gaussian.epochs = 5;
  int calls = 0;
  const auto report = s.train(data, opt, rng, 0, "s", [&](const deepsig::EpochStats&) { return ++calls < 2; });
  EXPECT_TRUE(report.stopped);
  EXPECT_EQ(calls, 2);
  // Transactional (stack.hpp): not a trained bottom under an untrained top, the old stack.
  EXPECT_TRUE(s == before);
  EXPECT_EQ(s.bottom().max_abs_weight(), 0.0);
  EXPECT_EQ(s.upper(1).max_abs_weight(), 0.0);
}

TEST(EncoderStack, TopProbabilitiesAreTheMeanFieldForwardPass) {
  Rng rng(3);
  const Matrix<float> data = random_data(300, 9, rng);
  EncoderStack<LayerSizes<7, 5, 3>> s(9);
  deepsig::StackTrainOptions opt;
  opt.gaussian.epochs = 2;
  opt.bernoulli.epochs = 2;
  (void)s.train(data, opt, rng);
  Matrix<float> top(300, 3);
  deepsig::StackWorkspace work;
  s.top_probabilities(data, top.view(), work);
  // Reference: plain loops, layer by layer.
  auto layer = [](const auto& rbm, const std::vector<double>& in) {
    std::vector<double> out(rbm.hidden());
    for (std::size_t j = 0; j < rbm.hidden(); ++j) {
      double x = rbm.hidden_bias()[j];
      for (std::size_t i = 0; i < rbm.visible(); ++i) x += in[i] * rbm.weights()(i, j);
      out[j] = 1.0 / (1.0 + std::exp(-x));
    }
    return out;
  };
  for (std::size_t r = 0; r < 300; ++r) {
    std::vector<double> v(data.row(r).begin(), data.row(r).end());
    v = layer(s.bottom(), v);
    v = layer(s.upper(1), v);
    v = layer(s.upper(2), v);
    for (std::size_t j = 0; j < 3; ++j) EXPECT_NEAR(top(r, j), v[j], 1e-5);
  }
  // Workspace reuse with fewer rows gives the same values.
  Matrix<float> top2(10, 3);
  s.top_probabilities(data.view().rows_range(5, 10), top2.view(), work);
  for (std::size_t r = 0; r < 10; ++r) {
    for (std::size_t j = 0; j < 3; ++j) EXPECT_EQ(top2(r, j), top(r + 5, j));
  }
}

TEST(EncoderStack, WrongInputWidthThrows) {
  Rng rng(4);
  const Matrix<float> data = random_data(10, 6, rng);
  EncoderStack<LayerSizes<4>> s(5);
  EXPECT_THROW((void)s.train(data, {}, rng), deepsig::training_error);
}

TEST(EncoderStack, DivergenceNamesTheLayer) {
  Rng rng(5);
  Matrix<float> data = random_data(100, 6, rng);
  EncoderStack<LayerSizes<5, 3>> s(6);
  deepsig::StackTrainOptions opt;
  opt.gaussian.epochs = 2;
  opt.bernoulli.learning_rate = 1e6f;
  opt.bernoulli.epochs = 50;
  try {
    (void)s.train(data, opt, rng, 1, "channel 'right_arm'");
    ADD_FAILURE() << "no training_error";
  } catch (const deepsig::training_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("channel 'right_arm' layer 1 (bernoulli 5-3) diverged in epoch ", 0), 0u)
        << e.what();
  }
}

}  // namespace
