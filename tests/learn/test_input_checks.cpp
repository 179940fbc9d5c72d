// Shape checks of the public entry points of learn/, features/ and index/ with DEEPSIG_ASSERT
// OFF, the way users build the library: data of the wrong shape must throw deepsig::shape_error
// (or the documented typed error) in every build, before anything is read or written, never
// read or write out of bounds. The test targets define DEEPSIG_ENABLE_ASSERTS=1 on the command
// line, so this file switches the asserts off itself before the first deepsig header
// (config.hpp reads the macro: defined and 0 means off). That is safe only because every test
// file is its own executable: no inline function is compiled both ways in one program.
// Under -DDEEPSIG_SANITIZE=address,undefined a missing check shows up as a heap overflow.
#undef DEEPSIG_ENABLE_ASSERTS
#define DEEPSIG_ENABLE_ASSERTS 0

#include <deepsig/features/features.hpp>
#include <deepsig/index/database.hpp>
#include <deepsig/io/amc.hpp>
#include <deepsig/io/asf.hpp>
#include <deepsig/learn/encoder.hpp>
#include <deepsig/learn/model.hpp>
#include <deepsig/learn/rbm.hpp>
#include <deepsig/learn/stack.hpp>
#include <deepsig/learn/standardize.hpp>
#include <deepsig/motion/cmu_layout.hpp>

#include <gtest/gtest.h>

#include "learn/golden_model_def.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#if DEEPSIG_ENABLE_ASSERTS
#error "this test must be compiled with DEEPSIG_ASSERT off"
#endif

namespace {

using deepsig::Matrix;
using deepsig::MatrixView;
using deepsig::shape_error;
using Tiny = golden::Encoder;  // channels "arm" (6 inputs) and "leg" (3 inputs), 4 bits each

// The message of the shape_error `f` throws, or a note that it threw none.
template <class F>
std::string shape_message(F&& f) {
  try {
    f();
  } catch (const shape_error& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("(another exception: ") + e.what() + ")";
  }
  return "(no exception)";
}

const Tiny& trained_encoder() {
  static const Tiny enc = [] {
    Tiny e;
    const auto data = golden::training_data();
    (void)e.train({data[0].view(), data[1].view()}, golden::training_options());
    return e;
  }();
  return enc;
}

TEST(InputChecks, AssertsAreOffInThisFile) {
  // DEEPSIG_ASSERT(false) compiles to nothing here: every check below is a real one.
  DEEPSIG_ASSERT(false);
  SUCCEED();
}

TEST(InputChecks, EncoderEncodeRejectsShortAndWrongWidthViews) {
  const Tiny& enc = trained_encoder();
  const auto data = golden::training_data();
  std::vector<Tiny::SignatureType> out(4);
  for (auto& s : out) s.set(0);  // sentinel: nothing may be written on a shape error
  // 2 rows for 4 signatures (a matrix of its own, so that reading past it is a heap overflow
  // under AddressSanitizer): read past the view's end before the check.
  Matrix<float> arm2(2, 6);
  deepsig::copy<float>(data[0].view().rows_range(0, 2), arm2.view());
  EXPECT_EQ(shape_message([&] { enc.encode({arm2.view(), data[1].view().rows_range(0, 4)}, out); }),
            "MultiChannelEncoder::encode: channel 'arm' input is 2 x 6, expected 4 x 6 (4 signatures, 3 frames x 2 DOFs)");
  // The right rows but 2 of the leg's 3 columns: stale buffer contents encoded before the check.
  EXPECT_EQ(shape_message([&] {
              enc.encode({data[0].view().rows_range(0, 4), data[1].view().block(0, 0, 4, 2)}, out);
            }),
            "MultiChannelEncoder::encode: channel 'leg' input is 4 x 2, expected 4 x 3 (4 signatures, 3 frames x 1 DOFs)");
  for (const auto& s : out) EXPECT_EQ(s.count(), 1u);
  // With caller-owned buffers too.
  deepsig::EncoderWorkspace work;
  EXPECT_THROW(enc.encode({data[0].view().rows_range(0, 3), data[1].view().rows_range(0, 4)}, out, work), shape_error);
  // One segment: spans of the wrong length.
  const std::vector<float> arm(6, 1.0f), leg(2, 1.0f);
  EXPECT_EQ(shape_message([&] { (void)enc.encode_one({std::span<const float>(arm), std::span<const float>(leg)}); }),
            "MultiChannelEncoder::encode_one: channel 'leg' has 2 values, expected 3");
  // The right shapes still work.
  EXPECT_NO_THROW(enc.encode({data[0].view().rows_range(0, 4), data[1].view().rows_range(0, 4)}, out));
}

deepsig::Model tiny_model() {
  deepsig::Model m(deepsig::make_layout_spec<golden::TinyLayout>(), deepsig::FeatureSpec{deepsig::FeatureKind::angles, 3},
                   {8, 4});
  const auto data = golden::training_data();
  const std::vector<MatrixView<const float>> views{data[0].view(), data[1].view()};
  (void)m.train(views, golden::training_options());
  return m;
}

TEST(InputChecks, ModelEncodeRejectsWrongShapes) {
  const deepsig::Model m = tiny_model();
  const auto data = golden::training_data();
  std::vector<std::uint32_t> out(4, 0xdeadbeefu);
  const std::vector<MatrixView<const float>> short_arm{data[0].view().rows_range(0, 2), data[1].view().rows_range(0, 4)};
  const std::vector<MatrixView<const float>> narrow_leg{data[0].view().rows_range(0, 4), data[1].view().block(0, 0, 4, 2)};
  const std::vector<MatrixView<const float>> one{data[0].view().rows_range(0, 4)};
  const std::vector<MatrixView<const float>> good{data[0].view().rows_range(0, 4), data[1].view().rows_range(0, 4)};
  EXPECT_EQ(shape_message([&] { m.encode(short_arm, out); }),
            "model: output has 4 words, 2 signatures need 2");
  EXPECT_EQ(shape_message([&] { m.encode(narrow_leg, out); }), "model: channel 'leg' input is 4 x 2, expected 4 x 3");
  EXPECT_EQ(shape_message([&] { m.encode(one, out); }), "model: 1 input channels, the model has 2");
  std::vector<std::uint32_t> small(3);
  EXPECT_THROW(m.encode(good, small), shape_error);
  for (const std::uint32_t w : out) EXPECT_EQ(w, 0xdeadbeefu);
  EXPECT_NO_THROW(m.encode(good, out));
}

TEST(InputChecks, StackAndStandardizerRejectWrongShapes) {
  const Tiny& enc = trained_encoder();
  const auto data = golden::training_data();
  Matrix<float> out(4, 4), wide(4, 5), x(4, 6);
  deepsig::StackWorkspace work;
  EXPECT_EQ(shape_message([&] { enc.stack(0).top_probabilities(data[1].view().rows_range(0, 4), out.view(), work); }),
            "RbmStack::top_probabilities: input 4 x 3 and output 4 x 4, expected n x 6 and n x 4");
  EXPECT_THROW(enc.stack(0).top_probabilities(data[0].view().rows_range(0, 4), wide.view(), work), shape_error);
  EXPECT_THROW(enc.stack(0).top_probabilities(data[0].view().rows_range(0, 3), out.view(), work), shape_error);
  const deepsig::Standardizer& st = enc.standardizer(0);
  EXPECT_EQ(shape_message([&] { st.apply(data[1].view().rows_range(0, 4), x.view()); }),
            "Standardizer::apply: data has 3 columns, the standardizer has 6");
  EXPECT_THROW(st.apply(data[0].view().rows_range(0, 3), x.view()), shape_error);
  EXPECT_THROW(st.apply(wide.view()), shape_error);
  EXPECT_THROW(st.invert(wide.view()), shape_error);
  EXPECT_NO_THROW(st.apply(data[0].view().rows_range(0, 4), x.view()));
}

TEST(InputChecks, RbmPublicFunctionsRejectWrongShapes) {
  deepsig::Rng rng(3);
  deepsig::BernoulliRbm rbm(5, 4);
  rbm.initialize(rng, 0.1f);
  Matrix<float> v(3, 5), v_narrow(3, 4), h(3, 4), h_short(2, 4), h_wide(3, 6);
  EXPECT_EQ(shape_message([&] { rbm.hidden_probabilities(v_narrow.view(), h.view()); }),
            "Rbm::hidden_probabilities: input is 3 x 4 and output 3 x 4, expected n x 5 and n x 4");
  EXPECT_THROW(rbm.hidden_probabilities(v.view(), h_short.view()), shape_error);
  EXPECT_THROW(rbm.hidden_probabilities(v.view(), h_wide.view()), shape_error);
  deepsig::PackedMatrix<float> packed;
  packed.pack(rbm.weights());
  EXPECT_THROW(rbm.hidden_probabilities(v_narrow.view(), packed, h.view()), shape_error);
  deepsig::PackedMatrix<float> other;
  other.pack(MatrixView<const float>(v.view()));  // 3 x 5: not this RBM's weights
  EXPECT_THROW(rbm.hidden_probabilities(v.view(), other, h.view()), shape_error);
  EXPECT_THROW(rbm.encode(v_narrow.view(), h.view()), shape_error);
  EXPECT_EQ(shape_message([&] { rbm.visible_means(h.view(), v_narrow.view()); }),
            "Rbm::visible_means: input is 3 x 4 and output 3 x 4, expected n x 4 and n x 5");
  EXPECT_THROW(rbm.visible_means(h_wide.view(), v.view()), shape_error);
  const std::vector<float> four(4, 0.0f);
  EXPECT_EQ(shape_message([&] { (void)rbm.free_energy(four); }),
            "Rbm::free_energy: input has 4 values per row, the RBM has 5 visible units");
  EXPECT_THROW((void)rbm.log_likelihood(v_narrow.view()), shape_error);
  EXPECT_THROW((void)rbm.reconstruction_error(v_narrow.view()), shape_error);
  // cd_gradient: a batch larger than the workspace, of the wrong width, or a gradient of
  // another shape.
  deepsig::RbmWorkspace work;
  work.resize(2, 5, 4);
  deepsig::RbmGradient grad;
  grad.resize(5, 4);
  EXPECT_EQ(shape_message([&] { (void)rbm.cd_gradient(v.view(), 1, rng, work, grad); }),
            "Rbm::cd_gradient: the workspace does not fit a batch of 3 rows of a 5 x 4 RBM (RbmWorkspace::resize)");
  EXPECT_THROW((void)rbm.cd_gradient(v_narrow.view().rows_range(0, 2), 1, rng, work, grad), shape_error);
  EXPECT_THROW((void)rbm.cd_gradient(v.view().rows_range(0, 0), 1, rng, work, grad), shape_error);
  EXPECT_THROW((void)rbm.cd_gradient(v.view().rows_range(0, 2), 0, rng, work, grad), shape_error);
  deepsig::RbmGradient small;
  small.resize(5, 3);
  EXPECT_EQ(shape_message([&] { (void)rbm.cd_gradient(v.view().rows_range(0, 2), 1, rng, work, small); }),
            "Rbm::cd_gradient: the gradient is not shaped like a 5 x 4 RBM (RbmGradient::resize)");
  EXPECT_NO_THROW((void)rbm.cd_gradient(v.view().rows_range(0, 2), 1, rng, work, grad));
  // Gaussian visible units go through the same checks.
  deepsig::GaussianRbm g(5, 4);
  EXPECT_THROW(g.hidden_probabilities(v_narrow.view(), h.view()), shape_error);
}

TEST(InputChecks, TrainingRejectsWrongShapesWithTrainingError) {
  // Training data of the wrong shape is documented as training_error (in every build).
  Tiny enc;
  const auto data = golden::training_data();
  EXPECT_THROW((void)enc.train({data[0].view(), data[0].view()}, golden::training_options()), deepsig::training_error);
  EXPECT_THROW((void)enc.train({data[0].view(), data[1].view().rows_range(0, 5)}, golden::training_options()),
               deepsig::training_error);
  deepsig::RbmStack stack(6, std::vector<std::size_t>{4, 2});
  deepsig::Rng rng(1);
  EXPECT_THROW((void)stack.train(data[1].view(), {}, rng), deepsig::training_error);
}

const std::filesystem::path kSample = DEEPSIG_SAMPLE_DIR;

TEST(InputChecks, FeatureExtractorRejectsWrongOutputBuffers) {
  const deepsig::Skeleton sk = deepsig::read_asf(kSample / "cmu/asf/02.asf");
  const deepsig::Motion m = deepsig::read_amc(kSample / "cmu/amc/02_01.amc", sk);
  const deepsig::LayoutSpec spec = deepsig::make_layout_spec<deepsig::CmuLayout>();
  deepsig::FeatureExtractor fx(spec, deepsig::FeatureSpec{deepsig::FeatureKind::angles, 5}, sk);
  std::vector<std::vector<float>> bufs(fx.channels());
  std::vector<std::span<float>> spans;
  for (std::size_t c = 0; c < fx.channels(); ++c) {
    bufs[c].assign(fx.input_size(c), 0.0f);
    spans.emplace_back(bufs[c]);
  }
  // Two spans for five channels: channels 2-4 would be written through spans that do not exist.
  EXPECT_EQ(shape_message([&] {
              fx.extract(m, deepsig::FrameRange{0, 20}, std::span<const std::span<float>>(spans.data(), 2));
            }),
            "features: 2 output buffers for 5 channels");
  std::vector<std::span<float>> short_one = spans;
  short_one[4] = short_one[4].first(10);
  EXPECT_EQ(shape_message([&] { fx.extract(m, deepsig::FrameRange{0, 20}, short_one); }),
            "features: output buffer of channel 4 has 10 floats, expected 75");
  EXPECT_NO_THROW(fx.extract(m, deepsig::FrameRange{0, 20}, spans));
  // A feature set of other widths, and a channel index the layout does not have.
  deepsig::FeatureSet wrong(std::vector<std::size_t>{35, 35});
  const std::array<deepsig::FrameRange, 1> ranges{deepsig::FrameRange{0, 20}};
  EXPECT_THROW(fx.extract_all(m, ranges, wrong), shape_error);
  EXPECT_EQ(wrong.rows(), 0u);
  EXPECT_EQ(shape_message([&] { (void)deepsig::channel_width(spec, deepsig::FeatureKind::angles, 5); }),
            "features: no channel 5 in layout 'cmu62' (5 channels)");
  EXPECT_THROW((void)deepsig::channel_input_size(spec, deepsig::FeatureSpec{}, 9), shape_error);
}

TEST(InputChecks, DatabaseRejectsQueriesOfAnotherShape) {
  deepsig::MotionDatabase db(2, 4, {"arm", "leg"});  // 8 bits: one word per signature
  const std::array<deepsig::FrameRange, 2> ranges{deepsig::FrameRange{0, 9}, deepsig::FrameRange{10, 19}};
  const std::array<std::uint32_t, 2> words{0x12u, 0x34u};
  (void)db.add_clip(deepsig::ClipInfo{"a.amc", 120.0, 20}, ranges, words);
  const std::array<std::uint32_t, 2> two{0u, 0u};
  const std::array<std::uint32_t, 0> none{};
  EXPECT_THROW((void)db.knn(two, 1), deepsig::database_error);
  EXPECT_THROW((void)db.knn(none, 1), deepsig::database_error);
  EXPECT_THROW((void)db.radius(two, 1.0), deepsig::database_error);
  EXPECT_THROW((void)db.find_exact(none), deepsig::database_error);
  EXPECT_THROW((void)db.channel_distances(two, 0), deepsig::database_error);
  const std::array<std::uint32_t, 3> three{0u, 0u, 0u};
  EXPECT_EQ(db.knn_batch(three, 1).size(), 3u);  // W = 1: three queries
  const std::array<std::uint32_t, 1> q{0x12u};
  deepsig::QueryOptions bad_weights;
  bad_weights.weights = {1.0};  // one weight for two channels
  EXPECT_THROW((void)db.knn(q, 1, bad_weights), deepsig::database_error);
  bad_weights.weights = {1.0, -1.0};
  EXPECT_THROW((void)db.knn(q, 1, bad_weights), deepsig::database_error);
  EXPECT_THROW((void)db.radius(q, 1.0, bad_weights), deepsig::database_error);
  const std::array<std::uint32_t, 3> too_many{1u, 2u, 3u};
  EXPECT_THROW((void)db.add_clip(deepsig::ClipInfo{"b.amc", 120.0, 20}, ranges, too_many), deepsig::database_error);
  EXPECT_THROW((void)db.channel_distances(q, 2), std::out_of_range);
  EXPECT_EQ(db.knn(q, 1).size(), 1u);
}

}  // namespace
