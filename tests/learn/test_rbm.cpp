// Tests for deepsig/learn/rbm.hpp on models small enough to compute exactly: the partition
// function against brute force over (v, h), likelihood gains from CD training, the direction of
// the CD-1 gradient against the exact gradient, Gaussian RBMs separating clusters, divergence
// detection, early stopping and bit-identical determinism.
#include <deepsig/learn/rbm.hpp>
#include <deepsig/learn/standardize.hpp>

#include <gtest/gtest.h>

#include "isa/kernel_sets.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace {

using deepsig::BernoulliRbm;
using deepsig::GaussianRbm;
using deepsig::Matrix;
using deepsig::Rng;

// Every test runs once per kernel set the CPU supports (KernelSets/Rbm.*/avx512 etc.): the
// products, sampling and update passes of training are compiled per set.
class Rbm : public deepsig_test::KernelSetTest {};
DEEPSIG_TEST_ALL_KERNEL_SETS(Rbm);

template <class R>
void randomize(R& rbm, Rng& rng, double scale) {
  for (std::size_t i = 0; i < rbm.visible(); ++i) {
    for (float& w : rbm.weights().row(i)) w = static_cast<float>(rng.normal() * scale);
  }
  for (float& b : rbm.visible_bias()) b = static_cast<float>(rng.normal() * scale);
  for (float& b : rbm.hidden_bias()) b = static_cast<float>(rng.normal() * scale);
}

// log Z = log sum_{v,h} exp(a.v + b.h + v W h), by brute force over both layers.
double brute_log_z(const BernoulliRbm& r) {
  const std::size_t nv = r.visible(), nh = r.hidden();
  double z = 0.0;
  for (std::uint32_t v = 0; v < (1u << nv); ++v) {
    for (std::uint32_t h = 0; h < (1u << nh); ++h) {
      double e = 0.0;
      for (std::size_t i = 0; i < nv; ++i) {
        if ((v >> i) & 1u) e += r.visible_bias()[i];
      }
      for (std::size_t j = 0; j < nh; ++j) {
        if ((h >> j) & 1u) e += r.hidden_bias()[j];
      }
      for (std::size_t i = 0; i < nv; ++i) {
        for (std::size_t j = 0; j < nh; ++j) {
          if (((v >> i) & 1u) && ((h >> j) & 1u)) e += r.weights()(i, j);
        }
      }
      z += std::exp(e);
    }
  }
  return std::log(z);
}

TEST_P(Rbm, ExactPartitionFunctionMatchesBruteForce) {
  Rng rng(1);
  for (auto [nv, nh] : {std::pair{6u, 4u}, std::pair{4u, 6u}, std::pair{5u, 5u}, std::pair{1u, 3u}}) {
    BernoulliRbm r(nv, nh);
    randomize(r, rng, 1.0);
    EXPECT_NEAR(r.log_partition(), brute_log_z(r), 1e-9 * std::abs(brute_log_z(r)) + 1e-9) << nv << "x" << nh;
  }
  // Probabilities over all visible states sum to 1.
  BernoulliRbm r(6, 4);
  randomize(r, rng, 1.0);
  const double log_z = r.log_partition();
  double total = 0.0;
  std::vector<float> v(6);
  for (std::uint32_t s = 0; s < 64; ++s) {
    for (std::size_t i = 0; i < 6; ++i) v[i] = static_cast<float>((s >> i) & 1u);
    total += std::exp(-r.free_energy(v) - log_z);
  }
  EXPECT_NEAR(total, 1.0, 1e-9);
}

TEST_P(Rbm, PartitionFunctionRejectsLargeModels) {
  BernoulliRbm r(30, 30);
  EXPECT_THROW((void)r.log_partition(), deepsig::training_error);
}

// 6-bit data from three prototypes with 5% bit noise.
Matrix<float> prototype_data(std::size_t n, Rng& rng) {
  const std::uint32_t protos[3] = {0b111000, 0b000111, 0b101010};
  Matrix<float> d(n, 6);
  for (std::size_t r = 0; r < n; ++r) {
    const std::uint32_t p = protos[rng.below(3)];
    for (std::size_t i = 0; i < 6; ++i) {
      bool bit = ((p >> i) & 1u) != 0;
      if (rng.bernoulli(0.05f)) bit = !bit;
      d(r, i) = bit ? 1.0f : 0.0f;
    }
  }
  return d;
}

TEST_P(Rbm, CdTrainingRaisesExactLogLikelihood) {
  Rng rng(2);
  const Matrix<float> data = prototype_data(600, rng);
  BernoulliRbm r(6, 4);
  r.initialize(rng, 0.01f);
  const double before = r.log_likelihood(data);
  EXPECT_NEAR(before, 6 * std::log(0.5), 0.05);  // near-uniform model
  deepsig::RbmTrainOptions opt;
  opt.epochs = 60;
  opt.batch_size = 20;
  opt.monitor_log_likelihood = true;
  const auto history = r.train(data, opt, rng);
  ASSERT_EQ(history.size(), 60u);
  const double after = r.log_likelihood(data);
  EXPECT_DOUBLE_EQ(history.back().log_likelihood, after);
  // Entropy of the data distribution is about log(3) + 6 * H(0.05) = 2.27 nats, so the best
  // achievable mean log-likelihood is about -2.3; the uniform model has -4.16.
  EXPECT_GT(after, before + 1.2) << "before " << before << " after " << after;
  EXPECT_LT(history.back().reconstruction_error, history.front().reconstruction_error);
}

// Exact gradient of the mean log-likelihood with respect to W:
// <v p(h|v)>_data - sum_v p(v) v p(h|v).
std::vector<double> exact_weight_gradient(const BernoulliRbm& r, const Matrix<float>& data) {
  const std::size_t nv = r.visible(), nh = r.hidden();
  std::vector<double> g(nv * nh, 0.0);
  auto add = [&](std::span<const float> v, double weight) {
    for (std::size_t j = 0; j < nh; ++j) {
      double x = r.hidden_bias()[j];
      for (std::size_t i = 0; i < nv; ++i) x += v[i] * r.weights()(i, j);
      const double p = 1.0 / (1.0 + std::exp(-x));
      for (std::size_t i = 0; i < nv; ++i) g[i * nh + j] += weight * v[i] * p;
    }
  };
  for (std::size_t s = 0; s < data.rows(); ++s) add(data.row(s), 1.0 / static_cast<double>(data.rows()));
  const double log_z = r.log_partition();
  std::vector<float> v(nv);
  for (std::uint32_t s = 0; s < (1u << nv); ++s) {
    for (std::size_t i = 0; i < nv; ++i) v[i] = static_cast<float>((s >> i) & 1u);
    add(v, -std::exp(-r.free_energy(v) - log_z));
  }
  return g;
}

TEST_P(Rbm, Cd1GradientPointsAlongExactGradient) {
  Rng rng(3);
  const Matrix<float> data = prototype_data(200, rng);
  double cos_sum = 0.0;
  const int models = 10;
  for (int m = 0; m < models; ++m) {
    BernoulliRbm r(6, 4);
    randomize(r, rng, 0.3);
    const auto exact = exact_weight_gradient(r, data);
    deepsig::RbmWorkspace work;
    work.resize(data.rows(), 6, 4);
    deepsig::RbmGradient g;
    g.resize(6, 4);
    std::vector<double> mean(24, 0.0);
    const int reps = 50;
    for (int t = 0; t < reps; ++t) {
      (void)r.cd_gradient(data, 1, rng, work, g);
      for (std::size_t k = 0; k < 24; ++k) mean[k] += g.weights.data()[k] / reps;
    }
    double dot = 0.0, na = 0.0, nb = 0.0;
    for (std::size_t k = 0; k < 24; ++k) {
      dot += mean[k] * exact[k];
      na += mean[k] * mean[k];
      nb += exact[k] * exact[k];
    }
    cos_sum += dot / std::sqrt(na * nb);
  }
  EXPECT_GT(cos_sum / models, 0.8);
}

TEST_P(Rbm, GaussianRbmSeparatesClusters) {
  Rng rng(4);
  const std::size_t n = 400, d = 20;
  Matrix<float> data(n, d);
  std::vector<int> label(n);
  for (std::size_t r = 0; r < n; ++r) {
    label[r] = static_cast<int>(r % 2);
    for (std::size_t c = 0; c < d; ++c) {
      const double center = (label[r] == 0 ? 3.0 : -3.0) * (c % 2 == 0 ? 1.0 : -1.0);
      data(r, c) = static_cast<float>(center + rng.normal() * 0.5);
    }
  }
  deepsig::Standardizer st;
  st.fit(data);
  st.apply(data.view());
  GaussianRbm g(d, 8);
  g.initialize(rng, 0.01f);
  deepsig::RbmTrainOptions opt;
  opt.epochs = 30;
  opt.batch_size = 20;
  opt.learning_rate = 0.01f;
  (void)g.train(data, opt, rng);
  Matrix<float> codes(n, 8);
  g.encode(data, codes.view());
  std::map<std::string, int> counts[2];
  for (std::size_t r = 0; r < n; ++r) {
    std::string key;
    for (std::size_t j = 0; j < 8; ++j) key += codes(r, j) > 0.5f ? '1' : '0';
    ++counts[label[r]][key];
  }
  // Within a cluster every segment gets the same code; the clusters' codes differ.
  ASSERT_EQ(counts[0].size(), 1u);
  ASSERT_EQ(counts[1].size(), 1u);
  EXPECT_NE(counts[0].begin()->first, counts[1].begin()->first);
  EXPECT_LT(g.reconstruction_error(data), 0.5);  // most of the unit variance is explained
}

TEST_P(Rbm, ConstantColumnsGiveNoNaN) {
  Rng rng(5);
  Matrix<float> data(300, 10);
  for (std::size_t r = 0; r < 300; ++r) {
    for (std::size_t c = 0; c < 10; ++c) data(r, c) = c < 4 ? 12.5f : static_cast<float>(rng.normal() * 40.0 + 90.0);
  }
  deepsig::Standardizer st;
  st.fit(data);
  EXPECT_EQ(st.constant_columns(), 4u);
  st.apply(data.view());
  GaussianRbm g(10, 6);
  g.initialize(rng, 0.01f);
  deepsig::RbmTrainOptions opt;
  opt.epochs = 5;
  (void)g.train(data, opt, rng);
  EXPECT_TRUE(std::isfinite(g.max_abs_weight()));
  Matrix<float> p(300, 6);
  g.hidden_probabilities(data, p.view());
  for (std::size_t r = 0; r < 300; ++r) {
    for (const float x : p.row(r)) EXPECT_TRUE(std::isfinite(x));
  }
}

TEST_P(Rbm, HugeLearningRateThrowsTrainingError) {
  Rng rng(6);
  Matrix<float> data(200, 12);
  for (std::size_t r = 0; r < 200; ++r) {
    for (float& x : data.row(r)) x = static_cast<float>(rng.normal() * 3.0);
  }
  GaussianRbm g(12, 8);
  g.initialize(rng, 0.01f);
  deepsig::RbmTrainOptions opt;
  opt.epochs = 20;
  opt.learning_rate = 50.0f;
  try {
    (void)g.train(data, opt, rng, {"channel 'torso' layer 0", 4, 0});
    ADD_FAILURE() << "no training_error";
  } catch (const deepsig::training_error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("channel 'torso' layer 0 diverged in epoch ", 0), 0u) << what;
    EXPECT_NE(what.find("learning rate 50 is too high?"), std::string::npos) << what;
  }
}

TEST_P(Rbm, BadShapesAndOptionsThrow) {
  Rng rng(7);
  Matrix<float> data(10, 5);
  BernoulliRbm r(6, 3);
  EXPECT_THROW((void)r.train(data, {}, rng), deepsig::training_error);
  BernoulliRbm ok(5, 3);
  deepsig::RbmTrainOptions opt;
  opt.batch_size = 0;
  EXPECT_THROW((void)ok.train(data, opt, rng), deepsig::training_error);
  opt.batch_size = 4;
  opt.cd_k = 0;
  EXPECT_THROW((void)ok.train(data, opt, rng), deepsig::training_error);
  Matrix<float> empty(0, 5);
  EXPECT_THROW((void)ok.train(empty, {}, rng), deepsig::training_error);
}

TEST_P(Rbm, ProgressCallbackCanStop) {
  Rng rng(8);
  const Matrix<float> data = prototype_data(100, rng);
  BernoulliRbm r(6, 4);
  r.initialize(rng, 0.01f);
  int calls = 0;
  deepsig::RbmTrainOptions opt;
  opt.epochs = 10;
  const auto history = r.train(data, opt, rng, {"l", 2, 1}, [&](const deepsig::EpochStats& s) {
    ++calls;
    EXPECT_EQ(s.channel, 2u);
    EXPECT_EQ(s.layer, 1u);
    EXPECT_EQ(s.epochs, 10u);
    EXPECT_EQ(s.epoch, static_cast<std::uint32_t>(calls));
    return calls < 3;
  });
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(history.size(), 3u);
}

// The products must be large enough to be split (above the GEMM's parallel threshold, 2^18
// multiply-adds: batch 100 x 120 visible x 64 hidden), and the test checks that the two-thread
// run really ran split products and the one-thread runs did not.
TEST_P(Rbm, SameSeedSameModelForAnyThreadCount) {
  Rng data_rng(9);
  Matrix<float> data(500, 120);
  for (std::size_t r = 0; r < 500; ++r) {
    for (float& x : data.row(r)) x = static_cast<float>(data_rng.normal());
  }
  auto& split = deepsig::detail::gemm::parallel_products();
  auto run = [&](unsigned threads, std::uint32_t k, std::uint64_t& splits) {
    Rng rng(1234);
    GaussianRbm g(120, 64);
    g.initialize(rng, 0.01f);
    deepsig::RbmTrainOptions opt;
    opt.epochs = 3;
    opt.threads = threads;
    opt.cd_k = k;
    const std::uint64_t before = split.load();
    (void)g.train(data, opt, rng);
    splits = split.load() - before;
    return g;
  };
  std::uint64_t sa = 0, sb = 0, sc = 0, sd = 0;
  const GaussianRbm a = run(1, 1, sa), b = run(1, 1, sb), c = run(2, 1, sc);
  EXPECT_EQ(sa, 0u);
  EXPECT_EQ(sb, 0u);
  EXPECT_GE(sc, 3u * 5u * 3u) << "the two-thread run must split its products (3 per batch, 5 batches, 3 epochs)";
  EXPECT_TRUE(a == b);
  EXPECT_TRUE(a == c);
  const GaussianRbm d = run(1, 3, sd);
  EXPECT_FALSE(a == d);  // CD-3 really runs more Gibbs steps
}

TEST_P(Rbm, VisibleMeansAndEncodeAreConsistent) {
  Rng rng(10);
  BernoulliRbm r(5, 3);
  randomize(r, rng, 1.0);
  Matrix<float> v(4, 5);
  for (std::size_t i = 0; i < 4; ++i) {
    for (float& x : v.row(i)) x = rng.bernoulli(0.5f) ? 1.0f : 0.0f;
  }
  Matrix<float> p(4, 3), bits(4, 3);
  r.hidden_probabilities(v, p.view());
  r.encode(v, bits.view());
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t j = 0; j < 3; ++j) {
      double x = r.hidden_bias()[j];
      for (std::size_t k = 0; k < 5; ++k) x += v(i, k) * r.weights()(k, j);
      EXPECT_NEAR(p(i, j), 1.0 / (1.0 + std::exp(-x)), 1e-6);
      EXPECT_EQ(bits(i, j), p(i, j) > 0.5f ? 1.0f : 0.0f);
    }
  }
  Matrix<float> back(4, 5);
  r.visible_means(p, back.view());
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t k = 0; k < 5; ++k) {
      double x = r.visible_bias()[k];
      for (std::size_t j = 0; j < 3; ++j) x += p(i, j) * r.weights()(k, j);
      EXPECT_NEAR(back(i, k), 1.0 / (1.0 + std::exp(-x)), 1e-6);
    }
  }
}

// train() computes the momentum step inside the weight-gradient product and keeps packed
// copies of W current strip by strip; this replays the documented recipe (shuffle, batches,
// cd_gradient, inc = momentum * inc + rate * (grad - decay * W), W += inc) by hand with the same
// random stream and compares. Only rounding may differ (the fused step adds in another order),
// so the models agree to float precision, not to the bit. 330 rows x 40 -> 37: a ragged last
// batch, several register tiles and panels, momentum switching after epoch 1.
TEST_P(Rbm, TrainFollowsTheDocumentedUpdate) {
  Rng data_rng(19);
  Matrix<float> data(330, 40);
  for (std::size_t r = 0; r < data.rows(); ++r) {
    for (float& x : data.row(r)) x = static_cast<float>(data_rng.normal());
  }
  deepsig::RbmTrainOptions opt;
  opt.epochs = 3;
  opt.batch_size = 50;
  opt.momentum_switch_epoch = 1;
  opt.learning_rate = 0.01f;
  Rng rng_a(77);
  GaussianRbm a(40, 37);
  a.initialize(rng_a, 0.1f);
  GaussianRbm b = a;
  Rng rng_b = rng_a;
  const auto history = a.train(data, opt, rng_a);
  ASSERT_EQ(history.size(), 3u);

  deepsig::RbmWorkspace work;
  work.resize(opt.batch_size, 40, 37);
  deepsig::RbmGradient grad, inc;
  grad.resize(40, 37);
  inc.resize(40, 37);
  std::vector<std::uint32_t> order(data.rows());
  for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  Matrix<float> batch(opt.batch_size, 40);
  const float rate = *opt.learning_rate;
  for (std::uint32_t epoch = 0; epoch < opt.epochs; ++epoch) {
    deepsig::shuffle(std::span<std::uint32_t>(order), rng_b);
    const float momentum = epoch < opt.momentum_switch_epoch ? opt.momentum_initial : opt.momentum_final;
    double err = 0.0;
    for (std::size_t start = 0; start < data.rows(); start += opt.batch_size) {
      const std::size_t rows = std::min<std::size_t>(opt.batch_size, data.rows() - start);
      for (std::size_t r = 0; r < rows; ++r) {
        for (std::size_t i = 0; i < 40; ++i) batch(r, i) = data(order[start + r], i);
      }
      err += b.cd_gradient(batch.view().rows_range(0, rows), 1, rng_b, work, grad);
      for (std::size_t i = 0; i < 40; ++i) {
        for (std::size_t j = 0; j < 37; ++j) {
          float& d = inc.weights(i, j);
          d = momentum * d + rate * (grad.weights(i, j) - opt.weight_decay * b.weights()(i, j));
          b.weights()(i, j) += d;
        }
        inc.visible_bias[i] = momentum * inc.visible_bias[i] + rate * grad.visible_bias[i];
        b.visible_bias()[i] += inc.visible_bias[i];
      }
      for (std::size_t j = 0; j < 37; ++j) {
        inc.hidden_bias[j] = momentum * inc.hidden_bias[j] + rate * grad.hidden_bias[j];
        b.hidden_bias()[j] += inc.hidden_bias[j];
      }
    }
    EXPECT_NEAR(history[epoch].reconstruction_error, err / (330.0 * 40.0), 1e-4) << "epoch " << epoch + 1;
  }
  double max_diff = 0.0, max_w = 0.0;
  for (std::size_t i = 0; i < 40; ++i) {
    for (std::size_t j = 0; j < 37; ++j) {
      max_diff = std::max(max_diff, static_cast<double>(std::abs(a.weights()(i, j) - b.weights()(i, j))));
      max_w = std::max(max_w, static_cast<double>(std::abs(b.weights()(i, j))));
    }
  }
  EXPECT_GT(max_w, 0.05);  // the weights did move
  EXPECT_LT(max_diff, 1e-4 * max_w);
  for (std::size_t j = 0; j < 37; ++j) EXPECT_NEAR(a.hidden_bias()[j], b.hidden_bias()[j], 1e-5);
}

// Training under each kernel set: the two FMA sets (avx2, avx512) give the same model bit for
// bit (same summation order, same contractions), the baseline set a different one in the last
// bits (it rounds every multiply and add). A kernel region that lost its target attributes
// would make avx2 equal to baseline; one with the wrong tile or a mixed layout would make it
// differ from avx512.
TEST(RbmKernelSets, FmaSetsTrainTheSameModelBaselineDiffersInTheLastBits) {
  if (!deepsig::kernel_set_supported(deepsig::KernelSet::baseline) ||
      !deepsig::kernel_set_supported(deepsig::KernelSet::avx512))
    GTEST_SKIP() << "needs run-time dispatch and an AVX-512 CPU";
  Rng data_rng(29);
  Matrix<float> data(300, 75);
  for (std::size_t r = 0; r < data.rows(); ++r) {
    for (float& x : data.row(r)) x = static_cast<float>(data_rng.normal());
  }
  std::vector<GaussianRbm> models;
  for (const deepsig::KernelSet s :
       {deepsig::KernelSet::baseline, deepsig::KernelSet::avx2, deepsig::KernelSet::avx512}) {
    const deepsig_test::ScopedKernelSet cap(s);
    Rng rng(4321);
    GaussianRbm g(75, 33);
    g.initialize(rng, 0.01f);
    deepsig::RbmTrainOptions opt;
    opt.epochs = 2;
    opt.batch_size = 50;
    (void)g.train(data, opt, rng);
    models.push_back(g);
  }
  EXPECT_TRUE(models[1] == models[2]);
  // (GCC contracts only from -O2 on: in an -O0 or -O1 build every set gives the baseline bits.)
  if (deepsig::detail::random::contracts(deepsig::KernelSet::avx2)) {
    EXPECT_FALSE(models[0] == models[1]);
  }
  double max_diff = 0.0;
  for (std::size_t i = 0; i < 75; ++i)
    for (std::size_t j = 0; j < 33; ++j)
      max_diff = std::max(max_diff, static_cast<double>(std::abs(models[0].weights()(i, j) - models[1].weights()(i, j))));
  EXPECT_LT(max_diff, 1e-4);
}

}  // namespace
