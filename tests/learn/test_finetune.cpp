// Tests for deepsig/learn/finetune.hpp: back-propagation against finite differences (double and
// float), the forward pass against a hand-written unrolled network, lower reconstruction error
// on structured data, more binary and still cluster-preserving codes with code noise,
// determinism, early stop, and the errors.
#include <deepsig/learn/finetune.hpp>
#include <deepsig/learn/standardize.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace {

using deepsig::FinetuneOptions;
using deepsig::Matrix;
using deepsig::MatrixView;
using deepsig::RbmStack;
using deepsig::Rng;
using deepsig::detail::Autoencoder;

RbmStack random_stack(std::size_t input, std::vector<std::size_t> hidden, Rng& rng, float scale) {
  RbmStack s(input, hidden);
  auto fill = [&](auto& rbm) {
    const MatrixView<float> w = rbm.weights();
    for (std::size_t i = 0; i < w.rows(); ++i)
      for (float& x : w.row(i)) x = static_cast<float>(rng.normal() * scale);
    for (float& b : rbm.visible_bias()) b = static_cast<float>(rng.normal() * 0.3);
    for (float& b : rbm.hidden_bias()) b = static_cast<float>(rng.normal() * 0.3);
  };
  fill(s.bottom());
  for (std::size_t l = 1; l < s.layer_count(); ++l) fill(s.upper(l));
  return s;
}

template <class S>
Matrix<S> random_matrix(std::size_t rows, std::size_t cols, Rng& rng, double scale = 1.0) {
  Matrix<S> m(rows, cols);
  for (std::size_t r = 0; r < rows; ++r)
    for (S& x : m.row(r)) x = static_cast<S>(rng.normal() * scale);
  return m;
}

// Every parameter of `net` as a flat list of pointers, in a fixed order.
template <class S>
std::vector<S*> parameters(Autoencoder<S>& net) {
  std::vector<S*> p;
  net.for_each_block([&](std::span<S> block, bool) {
    for (S& x : block) p.push_back(&x);
  });
  return p;
}

// An unrolled 6-5-4-3 network whose decoder is no longer the transposed encoder (so that a
// mix-up of encoder and decoder weights in the back-propagation would show).
template <class S>
Autoencoder<S> untied_network(Rng& rng) {
  const RbmStack s = random_stack(6, {5, 4, 3}, rng, 0.8f);
  Autoencoder<S> net = deepsig::detail::unroll<S>(s);
  for (auto& layer : net.decoder) {
    for (std::size_t i = 0; i < layer.weights.rows(); ++i)
      for (S& w : layer.weights.row(i)) w += static_cast<S>(rng.normal() * 0.3);
  }
  return net;
}

// Largest relative difference between the analytic gradient and central differences.
double gradient_check_error(bool with_noise) {
  Rng rng(11);
  Autoencoder<double> net = untied_network<double>(rng);
  const Matrix<double> batch = random_matrix<double>(7, 6, rng);
  const Matrix<double> noise = with_noise ? random_matrix<double>(7, 3, rng, 2.0) : Matrix<double>();
  Autoencoder<double> grad = deepsig::detail::autoencoder_like<double>(RbmStack(6, std::vector<std::size_t>{5, 4, 3}));
  (void)deepsig::detail::autoencoder_loss_and_gradient<double>(net, batch, noise, grad);
  const std::vector<double*> p = parameters(net);
  const std::vector<double*> g = parameters(grad);
  EXPECT_EQ(p.size(), g.size());
  Autoencoder<double> scratch = grad;
  double worst = 0.0;
  const double h = 1e-6;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double saved = *p[k];
    *p[k] = saved + h;
    const double up = deepsig::detail::autoencoder_loss_and_gradient<double>(net, batch, noise, scratch);
    *p[k] = saved - h;
    const double down = deepsig::detail::autoencoder_loss_and_gradient<double>(net, batch, noise, scratch);
    *p[k] = saved;
    const double numeric = (up - down) / (2.0 * h);
    const double rel = std::abs(numeric - *g[k]) / (std::max)(std::abs(numeric) + std::abs(*g[k]), 1e-6);
    worst = (std::max)(worst, rel);
  }
  return worst;
}

TEST(FinetuneGradient, MatchesFiniteDifferencesInDouble) {
  EXPECT_LT(gradient_check_error(false), 1e-5);
}

TEST(FinetuneGradient, MatchesFiniteDifferencesWithFixedCodeNoise) {
  EXPECT_LT(gradient_check_error(true), 1e-5);
}

// The float instantiation (the one training uses) agrees with the double one.
TEST(FinetuneGradient, FloatAgreesWithDouble) {
  Rng rng(11);
  Autoencoder<double> netd = untied_network<double>(rng);
  Autoencoder<float> netf = deepsig::detail::autoencoder_like<float>(RbmStack(6, std::vector<std::size_t>{5, 4, 3}));
  {
    const std::vector<double*> from = parameters(netd);
    const std::vector<float*> to = parameters(netf);
    for (std::size_t k = 0; k < from.size(); ++k) *to[k] = static_cast<float>(*from[k]);
    for (std::size_t k = 0; k < from.size(); ++k) *from[k] = static_cast<double>(*to[k]);
  }
  const Matrix<double> batchd = random_matrix<double>(9, 6, rng);
  Matrix<float> batchf(9, 6);
  for (std::size_t r = 0; r < 9; ++r)
    for (std::size_t c = 0; c < 6; ++c) batchf(r, c) = static_cast<float>(batchd(r, c));
  Autoencoder<double> gd = deepsig::detail::autoencoder_like<double>(RbmStack(6, std::vector<std::size_t>{5, 4, 3}));
  Autoencoder<float> gf = deepsig::detail::autoencoder_like<float>(RbmStack(6, std::vector<std::size_t>{5, 4, 3}));
  const double ld = deepsig::detail::autoencoder_loss_and_gradient<double>(netd, batchd, {}, gd);
  const double lf = deepsig::detail::autoencoder_loss_and_gradient<float>(netf, batchf, {}, gf);
  EXPECT_NEAR(lf, ld, 1e-5 * ld);
  const std::vector<double*> a = parameters(gd);
  const std::vector<float*> b = parameters(gf);
  double norm = 0.0, diff = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    norm += *a[k] * *a[k];
    diff += (*a[k] - *b[k]) * (*a[k] - *b[k]);
  }
  EXPECT_LT(std::sqrt(diff / norm), 1e-4);
}

// Points on a few 2-D planes (one per cluster) in `dims` dimensions, standardized.
struct Clusters {
  Matrix<float> data;
  std::vector<int> label;
};

Clusters make_clusters(std::size_t per_cluster, std::size_t clusters, std::size_t dims, Rng& rng) {
  Clusters c;
  c.data.resize(per_cluster * clusters, dims);
  for (std::size_t k = 0; k < clusters; ++k) {
    const Matrix<float> centre = random_matrix<float>(1, dims, rng, 2.0);
    const Matrix<float> basis = random_matrix<float>(2, dims, rng, 1.0);
    for (std::size_t i = 0; i < per_cluster; ++i) {
      const float t0 = static_cast<float>(rng.uniform(-1.0, 1.0)), t1 = static_cast<float>(rng.uniform(-1.0, 1.0));
      const auto row = c.data.row(k * per_cluster + i);
      for (std::size_t d = 0; d < dims; ++d)
        row[d] = centre(0, d) + t0 * basis(0, d) + t1 * basis(1, d) + static_cast<float>(rng.normal() * 0.1);
      c.label.push_back(static_cast<int>(k));
    }
  }
  deepsig::Standardizer st;
  st.fit(c.data);
  st.apply(c.data.view());
  return c;
}

RbmStack pretrained(const Matrix<float>& data, std::vector<std::size_t> hidden, Rng& rng) {
  RbmStack s(data.cols(), hidden);
  deepsig::StackTrainOptions opt;
  opt.gaussian.epochs = 20;
  opt.bernoulli.epochs = 20;
  opt.gaussian.batch_size = opt.bernoulli.batch_size = 20;
  (void)s.train(data, opt, rng);
  return s;
}

Matrix<float> top(const RbmStack& s, const Matrix<float>& data) {
  Matrix<float> out(data.rows(), s.top_size());
  deepsig::StackWorkspace work;
  s.top_probabilities(data, out.view(), work);
  return out;
}

// The unrolled pre-trained network, written out element by element: initial_loss must be its
// mean squared error.
TEST(Finetune, InitialLossIsTheUnrolledStacksError) {
  Rng rng(3);
  const RbmStack s = random_stack(6, {5, 4, 3}, rng, 0.5f);
  const Matrix<float> data = random_matrix<float>(23, 6, rng);
  auto layer = [](const auto& rbm, std::vector<double> x, bool up, bool squash) {
    const std::size_t n = up ? rbm.hidden() : rbm.visible();
    std::vector<double> y(n);
    for (std::size_t o = 0; o < n; ++o) {
      double a = up ? rbm.hidden_bias()[o] : rbm.visible_bias()[o];
      for (std::size_t i = 0; i < x.size(); ++i) a += x[i] * (up ? rbm.weights()(i, o) : rbm.weights()(o, i));
      y[o] = squash ? 1.0 / (1.0 + std::exp(-a)) : a;
    }
    return y;
  };
  double sum = 0.0;
  for (std::size_t r = 0; r < data.rows(); ++r) {
    std::vector<double> x(data.row(r).begin(), data.row(r).end());
    std::vector<double> h = layer(s.bottom(), x, true, true);
    h = layer(s.upper(1), h, true, true);
    h = layer(s.upper(2), h, true, true);
    h = layer(s.upper(2), h, false, true);
    h = layer(s.upper(1), h, false, true);
    h = layer(s.bottom(), h, false, false);
    for (std::size_t i = 0; i < x.size(); ++i) sum += (h[i] - x[i]) * (h[i] - x[i]);
  }
  const double expected = sum / static_cast<double>(data.rows() * data.cols());
  RbmStack copy = s;
  FinetuneOptions opt;
  opt.epochs = 1;
  opt.batch_size = 10;  // the error is summed over three batches, the last one short
  Rng r2(1);
  const auto report = deepsig::finetune_autoencoder(copy, data, opt, r2);
  EXPECT_NEAR(report.initial_loss, expected, 1e-5 * expected);
}

TEST(Finetune, LowersTheReconstructionErrorOfAPretrainedStack) {
  Rng rng(5);
  const Clusters c = make_clusters(100, 4, 24, rng);
  RbmStack s = pretrained(c.data, {16, 8}, rng);
  const RbmStack before = s;
  FinetuneOptions opt;
  opt.epochs = 40;
  opt.batch_size = 20;
  opt.learning_rate = 0.03f;
  opt.code_noise_stddev = 0.0f;
  const auto report = deepsig::finetune_autoencoder(s, c.data, opt, rng);
  ASSERT_EQ(report.epoch_loss.size(), 40u);
  EXPECT_FALSE(report.stopped);
  EXPECT_LT(report.epoch_loss.back(), 0.5 * report.initial_loss)
      << "initial " << report.initial_loss << " final " << report.epoch_loss.back();
  // The encoder went back into the stack; the visible biases stayed.
  EXPECT_NE(s, before);
  EXPECT_FALSE(deepsig::detail::unroll<float>(s).encoder[0].weights == deepsig::detail::unroll<float>(before).encoder[0].weights);
  EXPECT_TRUE(std::equal(s.bottom().visible_bias().begin(), s.bottom().visible_bias().end(),
                         before.bottom().visible_bias().begin()));
  EXPECT_TRUE(std::equal(s.upper(1).visible_bias().begin(), s.upper(1).visible_bias().end(),
                         before.upper(1).visible_bias().begin()));
}

double binary_fraction(const Matrix<float>& p) {
  std::size_t n = 0;
  for (std::size_t r = 0; r < p.rows(); ++r)
    for (const float x : p.row(r)) n += std::abs(x - 0.5f) > 0.4f ? 1 : 0;
  return static_cast<double>(n) / static_cast<double>(p.size());
}

// Mean Hamming distance of the thresholded codes within and between clusters.
std::pair<double, double> hamming_within_between(const Matrix<float>& p, const std::vector<int>& label) {
  double within = 0.0, between = 0.0;
  std::size_t nw = 0, nb = 0;
  for (std::size_t a = 0; a < p.rows(); ++a) {
    for (std::size_t b = a + 1; b < p.rows(); ++b) {
      int d = 0;
      for (std::size_t j = 0; j < p.cols(); ++j) d += (p(a, j) > 0.5f) != (p(b, j) > 0.5f) ? 1 : 0;
      if (label[a] == label[b]) {
        within += d;
        ++nw;
      } else {
        between += d;
        ++nb;
      }
    }
  }
  return {within / static_cast<double>(nw), between / static_cast<double>(nb)};
}

TEST(Finetune, CodeNoiseMakesCodesBinaryAndKeepsClustersApart) {
  Rng rng(7);
  const Clusters c = make_clusters(100, 4, 24, rng);
  const RbmStack base = pretrained(c.data, {16, 8}, rng);
  FinetuneOptions opt;
  opt.epochs = 40;
  opt.batch_size = 20;
  opt.learning_rate = 0.03f;
  RbmStack quiet = base, noisy = base;
  opt.code_noise_stddev = 0.0f;
  Rng r1(9);
  (void)deepsig::finetune_autoencoder(quiet, c.data, opt, r1);
  opt.code_noise_stddev = 8.0f;
  Rng r2(9);
  (void)deepsig::finetune_autoencoder(noisy, c.data, opt, r2);
  const double f_base = binary_fraction(top(base, c.data));
  const double f_quiet = binary_fraction(top(quiet, c.data));
  const double f_noisy = binary_fraction(top(noisy, c.data));
  EXPECT_GT(f_noisy, f_base + 0.08) << "pre-trained " << f_base << " noise 0 " << f_quiet << " noise 8 " << f_noisy;
  EXPECT_GT(f_noisy, f_quiet + 0.2) << "pre-trained " << f_base << " noise 0 " << f_quiet << " noise 8 " << f_noisy;
  const auto [within, between] = hamming_within_between(top(noisy, c.data), c.label);
  EXPECT_LT(within, 0.25 * between) << "within " << within << " between " << between;
}

TEST(Finetune, SameSeedSameResultAndDifferentSeedDifferentResult) {
  Rng rng(13);
  const Clusters c = make_clusters(40, 3, 12, rng);
  const RbmStack base = pretrained(c.data, {10, 6}, rng);
  FinetuneOptions opt;
  opt.epochs = 5;
  opt.batch_size = 16;
  opt.learning_rate = 0.01f;
  opt.weight_decay = 0.001f;
  opt.code_noise_stddev = 2.0f;  // the noise draws must be reproducible too
  RbmStack a = base, b = base, d = base;
  Rng ra(21), rb(21), rd(22);
  const auto report_a = deepsig::finetune_autoencoder(a, c.data, opt, ra);
  const auto report_b = deepsig::finetune_autoencoder(b, c.data, opt, rb);
  (void)deepsig::finetune_autoencoder(d, c.data, opt, rd);
  EXPECT_EQ(a, b);  // bit-identical weights and biases
  EXPECT_EQ(report_a.epoch_loss, report_b.epoch_loss);
  EXPECT_EQ(ra.next_u64(), rb.next_u64());
  EXPECT_NE(a, d);
}

TEST(Finetune, CallbackStopsAfterTheEpochItReturnsFalse) {
  Rng rng(17);
  const Clusters c = make_clusters(30, 2, 10, rng);
  const RbmStack base = pretrained(c.data, {8, 4}, rng);
  FinetuneOptions opt;
  opt.epochs = 10;
  opt.batch_size = 16;
  opt.code_noise_stddev = 2.0f;
  std::vector<std::uint32_t> seen;
  RbmStack stopped = base;
  Rng r1(3);
  const auto report = deepsig::finetune_autoencoder(stopped, c.data, opt, r1, [&](std::uint32_t e, double loss) {
    seen.push_back(e);
    EXPECT_TRUE(std::isfinite(loss));
    return e < 3;
  });
  EXPECT_TRUE(report.stopped);
  EXPECT_EQ(seen, (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(report.epoch_loss.size(), 3u);
  // Stopping after 3 epochs gives exactly the 3-epoch result.
  opt.epochs = 3;
  RbmStack three = base;
  Rng r2(3);
  const auto report3 = deepsig::finetune_autoencoder(three, c.data, opt, r2);
  EXPECT_FALSE(report3.stopped);
  EXPECT_EQ(stopped, three);
  EXPECT_EQ(report.epoch_loss, report3.epoch_loss);
}

TEST(Finetune, ZeroEpochsChangesNothing) {
  Rng rng(19);
  RbmStack s = random_stack(5, {4, 2}, rng, 0.5f);
  const RbmStack before = s;
  const Matrix<float> data = random_matrix<float>(10, 5, rng);
  const auto report = deepsig::finetune_autoencoder(s, data, FinetuneOptions{}, rng);
  EXPECT_TRUE(report.epoch_loss.empty());
  EXPECT_TRUE(std::isnan(report.initial_loss));
  EXPECT_EQ(s, before);
}

TEST(Finetune, RejectsBadArgumentsAndDivergenceLeavingTheStackUnchanged) {
  Rng rng(23);
  RbmStack s = random_stack(5, {4, 2}, rng, 0.5f);
  const RbmStack before = s;
  FinetuneOptions opt;
  opt.epochs = 3;
  const Matrix<float> wrong = random_matrix<float>(10, 4, rng);
  EXPECT_THROW((void)deepsig::finetune_autoencoder(s, wrong, opt, rng), deepsig::training_error);
  const Matrix<float> empty(0, 5);
  EXPECT_THROW((void)deepsig::finetune_autoencoder(s, empty, opt, rng), deepsig::training_error);
  const Matrix<float> data = random_matrix<float>(50, 5, rng, 3.0);
  FinetuneOptions zero_batch = opt;
  zero_batch.batch_size = 0;
  EXPECT_THROW((void)deepsig::finetune_autoencoder(s, data, zero_batch, rng), deepsig::training_error);
  RbmStack no_layers;
  EXPECT_THROW((void)deepsig::finetune_autoencoder(no_layers, empty, opt, rng), deepsig::training_error);
  FinetuneOptions wild = opt;
  wild.learning_rate = 1e6f;
  wild.epochs = 20;
  try {
    (void)deepsig::finetune_autoencoder(s, data, wild, rng);
    ADD_FAILURE() << "no divergence reported";
  } catch (const deepsig::training_error& e) {
    EXPECT_NE(std::string(e.what()).find("diverged in epoch"), std::string::npos) << e.what();
  }
  EXPECT_EQ(s, before);
}

}  // namespace
