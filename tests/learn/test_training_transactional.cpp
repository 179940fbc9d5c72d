// Training is transactional: a run stopped by the progress callback, or failing in an upper
// layer or in fine-tuning, leaves the model, encoder or stack exactly as it was (same file
// bytes, same options, same trained() flag), never new lower layers under old upper ones.
// Covers Model::train, MultiChannelEncoder::train and RbmStack / EncoderStack::train.
#include <deepsig/learn/encoder.hpp>
#include <deepsig/learn/model.hpp>
#include <deepsig/learn/model_io.hpp>
#include <deepsig/learn/stack.hpp>

#include <gtest/gtest.h>

#include "learn/golden_model_def.hpp"

#include <string>
#include <vector>

namespace {

using deepsig::EpochStats;
using deepsig::Model;
using deepsig::training_error;
using Tiny = golden::Encoder;

std::vector<deepsig::MatrixView<const float>> views(const std::array<deepsig::Matrix<float>, 2>& d) {
  return {d[0].view(), d[1].view()};
}

Model untrained_model() {
  return Model(deepsig::make_layout_spec<golden::TinyLayout>(), deepsig::FeatureSpec{deepsig::FeatureKind::angles, 3},
               {8, 4});
}

// A quick configuration (the golden data, few epochs) and a second seed for a run that must
// not leave a trace.
deepsig::EncoderTrainOptions quick(std::uint64_t seed) {
  auto o = golden::training_options();
  o.seed = seed;
  o.layers.gaussian.epochs = 4;
  o.layers.bernoulli.epochs = 4;
  return o;
}

// Stops at the first epoch of layer `layer` (of any channel).
deepsig::ProgressCallback stop_at_layer(std::size_t layer) {
  return [layer](const EpochStats& s) { return s.layer != layer; };
}

// A binary-layer learning rate that blows the weights up: the Gaussian bottom layer trains,
// layer 1 throws training_error.
deepsig::EncoderTrainOptions failing_upper_layer(std::uint64_t seed) {
  auto o = quick(seed);
  o.layers.bernoulli.learning_rate = 1e9f;
  return o;
}

TEST(TrainingTransaction, ModelStoppedAtTheSecondLayerIsUnchanged) {
  const auto data = golden::training_data();
  for (const bool pretrained : {false, true}) {
    Model m = untrained_model();
    if (pretrained) (void)m.train(views(data), quick(1));
    const std::string before = deepsig::serialize_model(m);
    const bool trained_before = m.trained();
    for (const unsigned threads : {1u, 2u}) {
      auto opt = quick(2);
      opt.threads = threads;
      const auto report = m.train(views(data), opt, stop_at_layer(1));
      EXPECT_TRUE(report.stopped);
      EXPECT_FALSE(report.epochs.empty());
      EXPECT_EQ(deepsig::serialize_model(m), before) << pretrained << " " << threads;
      EXPECT_EQ(m.trained(), trained_before);
      EXPECT_EQ(m.options(), pretrained ? quick(1) : deepsig::EncoderTrainOptions{});
    }
  }
}

TEST(TrainingTransaction, ModelFailingInAnUpperLayerIsUnchanged) {
  const auto data = golden::training_data();
  Model m = untrained_model();
  (void)m.train(views(data), quick(1));
  const std::string before = deepsig::serialize_model(m);
  try {
    (void)m.train(views(data), failing_upper_layer(2));
    ADD_FAILURE() << "expected training_error";
  } catch (const training_error& e) {
    EXPECT_NE(std::string(e.what()).find("layer 1"), std::string::npos) << e.what();
  }
  EXPECT_EQ(deepsig::serialize_model(m), before);
}

TEST(TrainingTransaction, ModelFineTuningStoppedOrFailingLeavesItUnchanged) {
  const auto data = golden::training_data();
  Model m = untrained_model();
  (void)m.train(views(data), quick(1));
  const std::string before = deepsig::serialize_model(m);
  auto opt = quick(2);
  opt.finetune.epochs = 3;
  opt.finetune.batch_size = 16;
  // Stopped in fine-tuning (reported as layer layers().size()), after pre-training finished.
  const auto report = m.train(views(data), opt, stop_at_layer(m.layers().size()));
  EXPECT_TRUE(report.stopped);
  EXPECT_EQ(deepsig::serialize_model(m), before);
  // Diverging in fine-tuning.
  opt.finetune.learning_rate = 1e30f;
  EXPECT_THROW((void)m.train(views(data), opt), training_error);
  EXPECT_EQ(deepsig::serialize_model(m), before);
  // A finished run does change it.
  opt.finetune.learning_rate = 0.001f;
  EXPECT_FALSE(m.train(views(data), opt).stopped);
  EXPECT_NE(deepsig::serialize_model(m), before);
}

TEST(TrainingTransaction, EncoderStoppedOrFailingIsUnchanged) {
  const auto data = golden::training_data();
  for (const unsigned threads : {1u, 2u}) {
    Tiny enc;
    (void)enc.train({data[0].view(), data[1].view()}, quick(1));
    const std::string before = deepsig::serialize_model(enc);
    auto opt = quick(2);
    opt.threads = threads;
    const auto report = enc.train({data[0].view(), data[1].view()}, opt, stop_at_layer(1));
    EXPECT_TRUE(report.stopped);
    EXPECT_EQ(deepsig::serialize_model(enc), before) << threads;
    EXPECT_EQ(enc.options(), quick(1));
    auto failing = failing_upper_layer(2);
    failing.threads = threads;
    EXPECT_THROW((void)enc.train({data[0].view(), data[1].view()}, failing), training_error);
    EXPECT_EQ(deepsig::serialize_model(enc), before) << threads;
  }
  // An untrained encoder stays untrained.
  Tiny fresh;
  const std::string untrained = deepsig::serialize_model(fresh);
  EXPECT_TRUE(fresh.train({data[0].view(), data[1].view()}, quick(2), stop_at_layer(1)).stopped);
  EXPECT_EQ(deepsig::serialize_model(fresh), untrained);
  EXPECT_FALSE(fresh.trained());
}

TEST(TrainingTransaction, StackStoppedOrFailingIsUnchanged) {
  const auto data = golden::training_data();
  deepsig::EncoderStack<deepsig::LayerSizes<8, 4, 2>> s(6);
  deepsig::Rng rng(1);
  (void)s.train(data[0].view(), quick(1).layers, rng);
  const auto before = s;
  const auto report = s.train(data[0].view(), quick(2).layers, rng, 0, "s", stop_at_layer(2));
  EXPECT_TRUE(report.stopped);
  EXPECT_TRUE(s == before);
  EXPECT_THROW((void)s.train(data[0].view(), failing_upper_layer(2).layers, rng), training_error);
  EXPECT_TRUE(s == before);
  EXPECT_FALSE(s.train(data[0].view(), quick(2).layers, rng).stopped);
  EXPECT_FALSE(s == before);
}

}  // namespace
