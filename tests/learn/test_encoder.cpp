// Tests for deepsig/learn/encoder.hpp: the paper's shapes, training on separable synthetic
// segments, determinism across thread counts, batch vs single encoding, and input validation.
#include <deepsig/learn/encoder.hpp>
#include <deepsig/motion/cmu_layout.hpp>

#include <gtest/gtest.h>

#include "learn/golden_model_def.hpp"

#include <set>
#include <string>
#include <vector>

namespace {

using deepsig::Matrix;
using deepsig::Rng;
using Paper = deepsig::MultiChannelEncoder<deepsig::CmuLayout>;

static_assert(Paper::kChannels == 5);
static_assert(Paper::kBitsPerChannel == 32);
static_assert(std::is_same_v<Paper::SignatureType, deepsig::Signature160>);
static_assert(Paper::input_size(0) == 350 && Paper::input_size(2) == 200 && Paper::input_size(4) == 750);

TEST(MultiChannelEncoder, PaperShapes) {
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

TEST(MultiChannelEncoder, SameSeedSameModelAndSignaturesForAnyThreadCount) {
  const auto data = tiny_data();
  auto run = [&](unsigned threads, unsigned gemm_threads) {
    Tiny enc;
    auto opt = golden::training_options();
    opt.threads = threads;
    opt.layers.gaussian.threads = gemm_threads;
    opt.layers.bernoulli.threads = gemm_threads;
    (void)enc.train({data[0].view(), data[1].view()}, opt);
    return enc;
  };
  const Tiny a = run(1, 1), b = run(1, 1), c = run(2, 1), d = run(2, 2);
  auto strip = [](Tiny t) {  // thread counts are recorded in the options; compare the rest
    auto o = t.options();
    o.threads = 1;
    o.layers.gaussian.threads = o.layers.bernoulli.threads = 1;
    t.set_options(o);
    return t;
  };
  EXPECT_TRUE(a == b);
  EXPECT_TRUE(strip(a) == strip(c));
  EXPECT_TRUE(strip(a) == strip(d));
  std::vector<Tiny::SignatureType> sa(golden::kSegments), sd(golden::kSegments);
  a.encode({data[0].view(), data[1].view()}, sa);
  d.encode({data[0].view(), data[1].view()}, sd);
  EXPECT_EQ(sa, sd);
  // Another seed gives another model.
  Tiny e;
  auto opt = golden::training_options();
  opt.seed += 1;
  (void)e.train({data[0].view(), data[1].view()}, opt);
  EXPECT_FALSE(strip(e) == strip(a));
}

TEST(MultiChannelEncoder, SeparatesClassesPerChannel) {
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

TEST(MultiChannelEncoder, BatchEqualsOneByOneAndChunking) {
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

TEST(MultiChannelEncoder, RejectsBadTrainingData) {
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

TEST(MultiChannelEncoder, ProgressStopsAllChannels) {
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

TEST(MultiChannelEncoder, ConstantChannelColumnsStayFinite) {
  auto data = tiny_data();
  for (std::size_t r = 0; r < data[1].rows(); ++r) data[1](r, 1) = 7.0f;  // one frozen column
  Tiny enc;
  (void)enc.train({data[0].view(), data[1].view()}, golden::training_options());
  EXPECT_EQ(enc.standardizer(1).constant_columns(), 1u);
  EXPECT_TRUE(std::isfinite(enc.stack(1).bottom().max_abs_weight()));
  EXPECT_TRUE(std::isfinite(enc.stack(1).upper(1).max_abs_weight()));
}

}  // namespace
