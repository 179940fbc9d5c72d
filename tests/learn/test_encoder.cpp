// Tests for deepsig/learn/encoder.hpp: the paper's shapes, training on separable synthetic
// segments, determinism across thread counts, batch vs single encoding, and input validation.
#include <deepsig/learn/encoder.hpp>
#include <deepsig/motion/cmu_layout.hpp>

#include <gtest/gtest.h>

#include "isa/kernel_sets.hpp"

#include "learn/golden_model_def.hpp"

#include <cmath>
#include <cstdint>
#include <set>
#include <string>
#include <vector>

namespace {

using deepsig::Matrix;
using deepsig::Rng;
using Paper = deepsig::MultiChannelEncoder<deepsig::CmuLayout>;

// Every test runs once per kernel set the CPU supports (KernelSets/MultiChannelEncoder.*/avx2).
class MultiChannelEncoder : public deepsig_test::KernelSetTest {};
DEEPSIG_TEST_ALL_KERNEL_SETS(MultiChannelEncoder);

static_assert(Paper::kChannels == 5);
static_assert(Paper::kBitsPerChannel == 32);
static_assert(std::is_same_v<Paper::SignatureType, deepsig::Signature160>);
static_assert(Paper::input_size(0) == 350 && Paper::input_size(2) == 200 && Paper::input_size(4) == 750);

TEST_P(MultiChannelEncoder, PaperShapes) {
  const Paper enc;
  EXPECT_EQ(enc.stack(4).input_size(), 750u);
  EXPECT_EQ(enc.stack(4).bottom().hidden(), 200u);
  EXPECT_EQ(enc.standardizer(1).size(), 350u);
  // Untrained: zero weights, every probability 0.5, every bit 0.
  std::vector<Matrix<float>> data;
  for (std::size_t c = 0; c < 5; ++c) data.emplace_back(3, Paper::input_size(c), 1.0f);
  std::vector<deepsig::Signature160> out(3);
  enc.encode({data[0].view(), data[1].view(), data[2].view(), data[3].view(), data[4].view()}, out);
  for (const auto& s : out) EXPECT_TRUE(s.none());
}

using Tiny = golden::Encoder;

std::array<Matrix<float>, 2> tiny_data() { return golden::training_data(); }

// The golden tiny encoder's products are far below the GEMM's parallel threshold (2^18
// multiply-adds), so this uses the tiny layout with 40 frames per segment (inputs 80 and 40),
// layers 64-16 and batches of 100: the bottom layer's products (100 x 80 x 64 and the 80 x 64
// weight statistics over 200 rows) are split. The test checks that the runs with GEMM threads
// really ran split products and that the others did not.
using Wide = deepsig::MultiChannelEncoder<golden::TinyLayout, 40, deepsig::LayerSizes<64, 16>>;

std::array<Matrix<float>, 2> wide_data() {
  constexpr std::size_t kRows = 300;
  std::array<Matrix<float>, 2> d{Matrix<float>(kRows, 80), Matrix<float>(kRows, 40)};
  for (std::size_t s = 0; s < kRows; ++s) {
    const double cls = static_cast<double>(s % 4);
    const double ripple = static_cast<double>((s * 7) % 5) * 0.5;
    for (std::size_t f = 0; f < 40; ++f) {
      const double t = static_cast<double>(f);
      d[0](s, f * 2 + 0) = static_cast<float>(30.0 * cls + 2.0 * t + ripple);
      d[0](s, f * 2 + 1) = static_cast<float>((s % 2 == 0 ? -20.0 : 40.0) + ripple - t);
      d[1](s, f) = static_cast<float>((cls < 2 ? 10.0 : -50.0) * std::sin(0.1 * t) - ripple);
    }
  }
  return d;
}

TEST_P(MultiChannelEncoder, SameSeedSameModelAndSignaturesForAnyThreadCount) {
  const auto data = wide_data();
  auto& split = deepsig::detail::gemm::parallel_products();
  auto run = [&](unsigned threads, unsigned gemm_threads, std::uint64_t& splits) {
    Wide enc;
    auto opt = golden::training_options();
    opt.threads = threads;
    opt.layers.gaussian.epochs = opt.layers.bernoulli.epochs = 3;
    opt.layers.gaussian.batch_size = opt.layers.bernoulli.batch_size = 100;
    opt.layers.gaussian.threads = gemm_threads;
    opt.layers.bernoulli.threads = gemm_threads;
    const std::uint64_t before = split.load();
    (void)enc.train({data[0].view(), data[1].view()}, opt);
    splits = split.load() - before;
    return enc;
  };
  std::uint64_t sa = 0, sb = 0, sc = 0, sd = 0, se = 0;
  const Wide a = run(1, 1, sa), b = run(1, 1, sb), c = run(2, 1, sc), d = run(2, 2, sd);
  EXPECT_EQ(sa + sb + sc, 0u) << "no GEMM threads, no split product";
  EXPECT_GT(sd, 0u) << "GEMM threads = 2 must split the bottom layer's products";
  auto strip = [](Wide t) {  // thread counts are recorded in the options; compare the rest
    auto o = t.options();
    o.threads = 1;
    o.layers.gaussian.threads = o.layers.bernoulli.threads = 1;
    t.set_options(o);
    return t;
  };
  EXPECT_TRUE(a == b);
  EXPECT_TRUE(strip(a) == strip(c));
  EXPECT_TRUE(strip(a) == strip(d));
  std::vector<Wide::SignatureType> sig_a(data[0].rows()), sig_d(data[0].rows());
  a.encode({data[0].view(), data[1].view()}, sig_a);
  d.encode({data[0].view(), data[1].view()}, sig_d);
  EXPECT_EQ(sig_a, sig_d);
  // Another seed gives another model.
  Wide e;
  auto opt = golden::training_options();
  opt.seed += 1;
  opt.layers.gaussian.epochs = opt.layers.bernoulli.epochs = 3;
  opt.layers.gaussian.batch_size = opt.layers.bernoulli.batch_size = 100;
  const std::uint64_t before = split.load();
  (void)e.train({data[0].view(), data[1].view()}, opt);
  se = split.load() - before;
  EXPECT_EQ(se, 0u);
  EXPECT_FALSE(strip(e) == strip(a));
}

TEST_P(MultiChannelEncoder, SeparatesClassesPerChannel) {
  const auto data = tiny_data();
  Tiny enc;
  (void)enc.train({data[0].view(), data[1].view()}, golden::training_options());
  std::vector<Tiny::SignatureType> sigs(golden::kSegments);
  enc.encode({data[0].view(), data[1].view()}, sigs);
  // Leg channel: classes {0,1} vs {2,3} move the leg differently; their codes must differ and
  // be constant within each group.
  std::set<std::uint64_t> low, high;
  for (std::size_t s = 0; s < golden::kSegments; ++s) (s % 4 < 2 ? low : high).insert(sigs[s].channel(1));
  EXPECT_EQ(low.size(), 1u);
  EXPECT_EQ(high.size(), 1u);
  EXPECT_NE(*low.begin(), *high.begin());
  // Arm channel: the second DOF (+40 vs -20 by parity) separates even and odd segments.
  std::set<std::uint64_t> even, odd;
  for (std::size_t s = 0; s < golden::kSegments; ++s) (s % 2 == 0 ? even : odd).insert(sigs[s].channel(0));
  EXPECT_EQ(even.size(), 1u);
  EXPECT_EQ(odd.size(), 1u);
  EXPECT_NE(*even.begin(), *odd.begin());
}

TEST_P(MultiChannelEncoder, BatchEqualsOneByOneAndChunking) {
  // More segments than one encode chunk, to cross chunk boundaries.
  Rng rng(3);
  const std::size_t n = Tiny::kEncodeChunk * 2 + 17;
  std::array<Matrix<float>, 2> data{Matrix<float>(n, 6), Matrix<float>(n, 3)};
  for (auto& m : data) {
    for (std::size_t r = 0; r < n; ++r) {
      for (float& x : m.row(r)) x = static_cast<float>(rng.normal() * 30.0);
    }
  }
  Tiny enc;
  (void)enc.train({data[0].view(), data[1].view()}, golden::training_options());
  std::vector<Tiny::SignatureType> batch(n);
  enc.encode({data[0].view(), data[1].view()}, batch);
  std::set<std::string> distinct;
  for (std::size_t r = 0; r < n; ++r) {
    const auto one = enc.encode_one({data[0].row(r), data[1].row(r)});
    EXPECT_EQ(one, batch[r]) << r;
    distinct.insert(one.to_string());
  }
  EXPECT_GT(distinct.size(), 4u);  // random inputs use many codes
}

TEST_P(MultiChannelEncoder, RejectsBadTrainingData) {
  Tiny enc;
  Matrix<float> arm(10, 6), leg_wrong_width(10, 4), leg_wrong_rows(9, 3), arm_empty(0, 6), leg_empty(0, 3);
  try {
    (void)enc.train({arm.view(), leg_wrong_width.view()}, {});
    ADD_FAILURE();
  } catch (const deepsig::training_error& e) {
    EXPECT_STREQ(e.what(), "channel 'leg': training data has 4 columns, expected 3 (3 frames x 1 DOFs)");
  }
  try {
    (void)enc.train({arm.view(), leg_wrong_rows.view()}, {});
    ADD_FAILURE();
  } catch (const deepsig::training_error& e) {
    EXPECT_STREQ(e.what(), "channel 'leg': 9 segments, channel 'arm' has 10");
  }
  EXPECT_THROW((void)enc.train({arm_empty.view(), leg_empty.view()}, {}), deepsig::training_error);
}

TEST_P(MultiChannelEncoder, ProgressStopsAllChannels) {
  const auto data = tiny_data();
  for (unsigned threads : {1u, 2u}) {
    Tiny enc;
    auto opt = golden::training_options();
    opt.threads = threads;
    int calls = 0;
    const auto report = enc.train({data[0].view(), data[1].view()}, opt, [&](const deepsig::EpochStats&) {
      ++calls;
      return calls < 3;
    });
    EXPECT_TRUE(report.stopped);
    EXPECT_EQ(calls, 3) << threads;
  }
}

TEST_P(MultiChannelEncoder, ConstantChannelColumnsStayFinite) {
  auto data = tiny_data();
  for (std::size_t r = 0; r < data[1].rows(); ++r) data[1](r, 1) = 7.0f;  // one frozen column
  Tiny enc;
  (void)enc.train({data[0].view(), data[1].view()}, golden::training_options());
  EXPECT_EQ(enc.standardizer(1).constant_columns(), 1u);
  EXPECT_TRUE(std::isfinite(enc.stack(1).bottom().max_abs_weight()));
  EXPECT_TRUE(std::isfinite(enc.stack(1).upper(1).max_abs_weight()));
}

}  // namespace
