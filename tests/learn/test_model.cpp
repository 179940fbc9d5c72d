// Tests for deepsig/learn/model.hpp: the run-time Model trains exactly like the compile-time
// MultiChannelEncoder, encodes to the same bits, round-trips through version-2 files byte for
// byte, and rejects truncated, corrupted, foreign, old and hostile files with format_error.
#include <deepsig/learn/model.hpp>
#include <deepsig/learn/model_io.hpp>
#include <deepsig/motion/cmu_layout.hpp>

#include <gtest/gtest.h>

#include "learn/golden_model_def.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace {

using namespace deepsig;

// Golden tiny layout (2 channels of 2 and 1 DOFs) with joints, for positions-capable specs.
LayoutSpec tiny_spec() {
  LayoutSpec s = make_layout_spec<golden::TinyLayout>();
  s.channels[0].joints = {"arm"};
  s.channels[1].joints = {"leg"};
  return s;
}

std::vector<MatrixView<const float>> views(const std::array<Matrix<float>, 2>& d) {
  return {d[0].view(), d[1].view()};
}

const Model& trained_tiny() {
  static const Model m = [] {
    Model x(make_layout_spec<golden::TinyLayout>(), FeatureSpec{FeatureKind::angles, 3}, {8, 4});
    const auto data = golden::training_data();
    x.train(views(data), golden::training_options());
    return x;
  }();
  return m;
}

TEST(Model, TrainsAndEncodesLikeTheCompileTimeEncoder) {
  const auto data = golden::training_data();
  golden::Encoder typed;
  typed.train({data[0].view(), data[1].view()}, golden::training_options());
  const Model& m = trained_tiny();
  ASSERT_EQ(m.channels(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_TRUE(m.standardizer(c) == typed.standardizer(c)) << c;
    EXPECT_TRUE(m.stack(c) == static_cast<const RbmStack&>(typed.stack(c))) << c;
  }
  std::vector<golden::Encoder::SignatureType> sig(golden::kSegments);
  typed.encode({data[0].view(), data[1].view()}, sig);
  std::vector<std::uint32_t> words(golden::kSegments * m.words_per_signature());
  m.encode(views(data), words);
  ASSERT_EQ(m.words_per_signature(), 1u);
  for (std::size_t s = 0; s < golden::kSegments; ++s) {
    EXPECT_EQ(words[s], static_cast<std::uint32_t>(sig[s].words()[0])) << s;
  }
  EXPECT_TRUE(m.trained());
}

TEST(Model, SameSeedSameBytesAndRoundTrip) {
  Model again(make_layout_spec<golden::TinyLayout>(), FeatureSpec{FeatureKind::angles, 3}, {8, 4});
  const auto data = golden::training_data();
  again.train(views(data), golden::training_options());
  const std::string a = serialize_model(trained_tiny());
  EXPECT_EQ(a, serialize_model(again));
  const Model back = parse_model_bytes(a, "tiny.dsm");
  EXPECT_TRUE(back == trained_tiny());
  EXPECT_EQ(serialize_model(back), a);
  EXPECT_EQ(model_fingerprint(back), model_fingerprint(trained_tiny()));
  // Another seed: another model, another fingerprint.
  auto opt = golden::training_options();
  opt.seed += 1;
  again.train(views(data), opt);
  EXPECT_NE(model_fingerprint(again), model_fingerprint(trained_tiny()));

  const std::filesystem::path path = std::filesystem::path(DEEPSIG_TEST_TMP_DIR) / "model_v2.dsm";
  save_model(trained_tiny(), path);
  EXPECT_TRUE(read_model(path) == trained_tiny());
}

TEST(Model, EncodeChecksShapesInEveryBuild) {
  const Model& m = trained_tiny();
  const auto data = golden::training_data();
  std::vector<std::uint32_t> out(golden::kSegments);
  const std::vector<MatrixView<const float>> one{data[0].view()};
  EXPECT_THROW(m.encode(one, out), error);
  std::vector<std::uint32_t> small(3);
  EXPECT_THROW(m.encode(views(data), small), error);
  const std::vector<MatrixView<const float>> wrong{data[0].view(), data[0].view()};
  EXPECT_THROW(m.encode(wrong, out), error);
}

TEST(Model, ConstructionValidates) {
  EXPECT_THROW(Model(make_layout_spec<golden::TinyLayout>(), FeatureSpec{FeatureKind::positions, 3}, {8, 4}), error);
  EXPECT_NO_THROW(Model(tiny_spec(), FeatureSpec{FeatureKind::positions, 3}, {8, 4}));
  EXPECT_THROW(Model(tiny_spec(), FeatureSpec{FeatureKind::angles, 3}, {}), error);
  EXPECT_THROW(Model(tiny_spec(), FeatureSpec{FeatureKind::angles, 0}, {8}), error);
  const Model p(tiny_spec(), FeatureSpec{FeatureKind::positions, 3}, {8, 4});
  EXPECT_EQ(p.input_size(0), 9u);  // 3 frames x 1 joint x 3 coordinates
  EXPECT_EQ(p.layers_string(), "8-4");
}

TEST(Model, PaperShapeFromTheCmuLayout) {
  const Model m = make_model<CmuLayout>(FeatureSpec{FeatureKind::positions, 50});
  EXPECT_EQ(m.signature_bits(), 160u);
  EXPECT_EQ(m.words_per_signature(), 5u);
  EXPECT_EQ(m.input_sizes(), (std::vector<std::size_t>{600, 600, 600, 600, 750}));
  const Model back = parse_model_bytes(serialize_model(m), "paper.dsm");
  EXPECT_TRUE(back == m);
  EXPECT_FALSE(back.trained());
}

void expect_format_error(const std::string& bytes, const std::string& message) {
  try {
    (void)parse_model_bytes(bytes, "m.dsm");
    FAIL() << "expected format_error: " << message;
  } catch (const format_error& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

// Rewrites the size and checksum fields after an edit, as a hostile file would.
std::string reseal(std::string b) {
  const auto size = static_cast<std::uint64_t>(b.size());
  for (std::size_t i = 0; i < 8; ++i) b[12 + i] = static_cast<char>(static_cast<std::uint8_t>(size >> (8 * i)));
  const std::uint32_t crc = crc32(std::string_view(b).substr(24));
  for (std::size_t i = 0; i < 4; ++i) b[20 + i] = static_cast<char>(static_cast<std::uint8_t>(crc >> (8 * i)));
  return b;
}

TEST(Model, BadFilesAreFormatErrors) {
  const std::string good = serialize_model(trained_tiny());
  expect_format_error(good.substr(0, good.size() - 5),
                      "m.dsm: error: at byte 12: truncated: the file has " + std::to_string(good.size() - 5) +
                          " bytes, its header says " + std::to_string(good.size()));
  std::string flipped = good;
  flipped[200] = static_cast<char>(flipped[200] ^ 0x10);
  EXPECT_THROW((void)parse_model_bytes(flipped, "m.dsm"), format_error);
  expect_format_error("DSIGMODX" + good.substr(8),
                      "m.dsm: error: at byte 0: not a deepsig model file (the first 8 bytes are not \"DSIGMODL\")");
  expect_format_error(std::string("DSIG"), "m.dsm: error: at byte 0: truncated: magic needs 8 bytes, only 4 remain");
  // The golden version-1 file: a clear message, not garbage.
  const std::string v1 = read_file(std::filesystem::path(DEEPSIG_TEST_DATA_DIR) / "model_v1.dsm");
  try {
    (void)parse_model_bytes(v1, "v1.dsm");
    FAIL();
  } catch (const format_error& e) {
    EXPECT_NE(std::string(e.what()).find("format version 1 model"), std::string::npos) << e.what();
  }
  // Hostile: a valid checksum over absurd shapes must not allocate what the bytes cannot hold.
  std::string hostile = good;
  // The first layer size field: find "8" after the layers count. Layout: header 24, flags 4,
  // then strings; locate the layer count (2) followed by 8 and 4 as u32s.
  const std::string pattern("\x02\x00\x00\x00\x08\x00\x00\x00\x04\x00\x00\x00", 12);
  const std::size_t at = hostile.find(pattern);
  ASSERT_NE(at, std::string::npos);
  hostile[at + 4] = '\x00';
  hostile[at + 5] = '\x00';
  hostile[at + 6] = '\x01';  // layer size 65536
  expect_format_error(reseal(hostile), "m.dsm: error: at byte " + std::to_string(at + 12) +
                                           ": truncated: the model's shape needs " +
                                           std::to_string(4 * (2 * 6 + 6 * 65536 + 6 + 65536 + 65536 * 4 + 65536 + 4 +
                                                               2 * 3 + 3 * 65536 + 3 + 65536 + 65536 * 4 + 65536 + 4)) +
                                           " bytes of parameters, only " +
                                           std::to_string(good.size() - at - 12) + " remain");
  hostile = good;
  hostile[at + 4] = '\x00';  // layer size 0
  EXPECT_THROW((void)parse_model_bytes(reseal(hostile), "m.dsm"), format_error);
}

TEST(Model, TrainingFailureLeavesTheModelUnchanged) {
  Model m = trained_tiny();
  const Model before = m;
  auto data = golden::training_data();
  data[1](3, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(m.train(views(data), golden::training_options()), training_error);
  EXPECT_TRUE(m == before);
}

}  // namespace

namespace {

TEST(Model, GoldenVersion2FileLoads) {
  const std::string path = std::string(DEEPSIG_TEST_DATA_DIR) + "/model_v2.dsm";
  const Model m = read_model(path);
  EXPECT_EQ(m.layout().name, "tiny3");
  EXPECT_EQ(m.layout().channels[1].joints, std::vector<std::string>{"leg"});
  EXPECT_EQ(m.features(), (FeatureSpec{FeatureKind::angles, 3}));
  EXPECT_EQ(m.layers(), (std::vector<std::size_t>{8, 4}));
  EXPECT_EQ(m.options(), golden::training_options());
  EXPECT_TRUE(m.trained());
  // Printed by tests/learn/make_golden_model_v2.cpp.txt when the file was generated.
  EXPECT_EQ(model_fingerprint(m), 0xc7fd3109u);
  const auto data = golden::training_data();
  std::vector<std::uint32_t> words(golden::kSegments);
  m.encode(views(data), words);
  const std::uint32_t expected[8] = {0x75, 0x7a, 0x85, 0x8a, 0x75, 0x7a, 0x85, 0x8a};
  for (std::size_t s = 0; s < 8; ++s) EXPECT_EQ(words[s], expected[s]) << s;
  EXPECT_EQ(serialize_model(m), read_file(path));
}

}  // namespace

namespace {

TEST(Model, FineTuningRunsAfterPreTrainingAndIsReproducible) {
  const auto data = golden::training_data();
  auto opt = golden::training_options();
  opt.finetune.epochs = 3;
  opt.finetune.batch_size = 16;
  std::vector<EpochStats> seen;
  Model a(make_layout_spec<golden::TinyLayout>(), FeatureSpec{FeatureKind::angles, 3}, {8, 4});
  a.train(views(data), opt, [&](const EpochStats& s) {
    seen.push_back(s);
    return true;
  });
  // 2 channels x (30 + 30 pre-training epochs + 3 fine-tuning epochs, reported as layer 2).
  ASSERT_EQ(seen.size(), 2u * (30 + 30 + 3));
  std::size_t ft = 0;
  for (const EpochStats& s : seen) ft += s.layer == 2 ? 1 : 0;
  EXPECT_EQ(ft, 6u);
  // The fine-tuned encoder differs from the pre-trained one, and the same seed gives it again.
  EXPECT_FALSE(a.stack(0) == trained_tiny().stack(0));
  Model b(make_layout_spec<golden::TinyLayout>(), FeatureSpec{FeatureKind::angles, 3}, {8, 4});
  b.train(views(data), opt);
  EXPECT_EQ(serialize_model(a), serialize_model(b));
  EXPECT_EQ(parse_model_bytes(serialize_model(a), "ft.dsm").options().finetune, opt.finetune);
}

}  // namespace

namespace {

TEST(Model, OneSegmentAtATimeEqualsTheBatch) {
  // A query is encoded alone; the database was encoded in batches of kEncodeChunk: the bits
  // must agree, or a segment would not find itself at distance 0.
  const Model& m = trained_tiny();
  const auto data = golden::training_data();
  std::vector<std::uint32_t> batch(golden::kSegments);
  m.encode(views(data), batch);
  ModelWorkspace work;
  for (std::size_t s = 0; s < golden::kSegments; ++s) {
    const std::vector<MatrixView<const float>> one{data[0].view().rows_range(s, 1), data[1].view().rows_range(s, 1)};
    std::uint32_t w = 0;
    m.encode(one, std::span<std::uint32_t>(&w, 1), work);
    EXPECT_EQ(w, batch[s]) << s;
  }
}

}  // namespace
