// The top RBM that fills in a missing channel (learn/denoiser.hpp) and its place in model files
// (format version 4, learn/model.hpp).
#include <deepsig/learn/denoiser.hpp>
#include <deepsig/learn/model.hpp>

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cstdint>
#include <string>
#include <vector>

#include "learn/golden_model_def.hpp"

namespace {

using deepsig::CompleteOptions;
using deepsig::DenoiserTrainOptions;
using deepsig::SignatureDenoiser;

constexpr std::size_t kChannels = 5, kBits = 32, kClasses = 8;

// Signatures of kClasses motion "classes": every class has one code per channel, and each sample
// is its class's codes with 3% of the bits flipped. So the four healthy channels name the class,
// and the class names the missing channel's code: what a good repair recovers.
struct Synthetic {
  std::vector<std::uint32_t> words;   // n x 5
  std::vector<std::size_t> labels;
  std::array<std::array<std::uint32_t, kChannels>, kClasses> codes{};
};

Synthetic synthetic(std::size_t n, std::uint64_t seed) {
  deepsig::Rng rng(12345);  // the class codes are the same for every call
  Synthetic s;
  for (auto& cls : s.codes)
    for (auto& c : cls) c = static_cast<std::uint32_t>(rng.next_u64());
  rng.reseed(seed);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t label = static_cast<std::size_t>(rng.below(kClasses));
    s.labels.push_back(label);
    for (std::size_t c = 0; c < kChannels; ++c) {
      std::uint32_t w = s.codes[label][c];
      for (std::size_t b = 0; b < kBits; ++b)
        if (rng.bernoulli(0.03f)) w ^= 1u << b;
      s.words.push_back(w);
    }
  }
  return s;
}

DenoiserTrainOptions quick_options() {
  DenoiserTrainOptions o;
  o.epochs = 30;
  o.seed = 7;
  return o;
}

const SignatureDenoiser& trained() {
  static const SignatureDenoiser d = [] {
    SignatureDenoiser x(kChannels, kBits, 64);
    const Synthetic train = synthetic(2000, 1);
    x.train(train.words, quick_options());
    return x;
  }();
  return d;
}

// Mean Hamming distance between the repaired channel and the class code, over held-out samples.
double repair_error(const SignatureDenoiser& d, std::size_t channel) {
  const Synthetic test = synthetic(300, 99);
  std::vector<std::uint32_t> out(test.words.size());
  d.complete(test.words, std::uint64_t{1} << channel, out);
  double sum = 0.0;
  for (std::size_t i = 0; i < test.labels.size(); ++i) {
    for (std::size_t c = 0; c < kChannels; ++c) {
      if (c == channel) {
        sum += std::popcount(out[i * kChannels + c] ^ test.codes[test.labels[i]][c]);
      } else {
        EXPECT_EQ(out[i * kChannels + c], test.words[i * kChannels + c]) << "healthy channel changed";
      }
    }
  }
  return sum / static_cast<double>(test.labels.size());
}

TEST(Denoiser, FillsAMissingChannelFromTheOthers) {
  const SignatureDenoiser& d = trained();
  EXPECT_TRUE(d.trained());
  for (std::size_t c = 0; c < kChannels; ++c) {
    // A guess (all zero, or a random code) is 16 bits off; the samples themselves differ from
    // their class code by about 1 bit.
    const double err = repair_error(d, c);
    EXPECT_LT(err, 3.0) << "channel " << c;
  }
}

TEST(Denoiser, UntrainedDoesNotRepair) {
  // Guards the test above: a denoiser with zero weights recovers nothing.
  const SignatureDenoiser zero(kChannels, kBits, 64);
  EXPECT_GT(repair_error(zero, 0), 10.0);
}

TEST(Denoiser, SameSeedSameModelAndRepairs) {
  SignatureDenoiser a(kChannels, kBits, 32), b(kChannels, kBits, 32);
  const Synthetic train = synthetic(400, 3);
  auto o = quick_options();
  o.epochs = 3;
  a.train(train.words, o);
  b.train(train.words, o);
  EXPECT_EQ(a, b);
  o.seed = 8;
  SignatureDenoiser c(kChannels, kBits, 32);
  c.train(train.words, o);
  EXPECT_FALSE(a == c);
  std::vector<std::uint32_t> x(train.words.size()), y(train.words.size());
  a.complete(train.words, 0b00101, x, CompleteOptions{10, 5});
  a.complete(train.words, 0b00101, y, CompleteOptions{10, 5});
  EXPECT_EQ(x, y);
  // In place gives the same.
  std::vector<std::uint32_t> z = train.words;
  a.complete(z, 0b00101, z, CompleteOptions{10, 5});
  EXPECT_EQ(z, x);
}

TEST(Denoiser, StoppedTrainingLeavesItUnchanged) {
  SignatureDenoiser d(kChannels, kBits, 16);
  const SignatureDenoiser before = d;
  const Synthetic train = synthetic(200, 4);
  int calls = 0;
  const auto stats = d.train(train.words, quick_options(), [&](const deepsig::EpochStats& s) {
    ++calls;
    EXPECT_GE(s.reconstruction_error, 0.0);
    EXPECT_LE(s.reconstruction_error, 1.0);
    return calls < 2;
  });
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(stats.size(), 2u);
  EXPECT_EQ(d, before);
  EXPECT_FALSE(d.trained());
}

TEST(Denoiser, RejectsBadInput) {
  SignatureDenoiser d(kChannels, kBits, 16);
  std::vector<std::uint32_t> words(7), out(7);
  EXPECT_THROW(d.complete(words, 1, out), deepsig::shape_error);  // 7 is not a multiple of 5
  words.resize(10);
  out.resize(5);
  EXPECT_THROW(d.complete(words, 1, out), deepsig::shape_error);
  out.resize(10);
  EXPECT_THROW(d.complete(words, 1u << 5, out), deepsig::shape_error);  // no channel 5
  EXPECT_THROW(d.complete(words, 0b11111, out), deepsig::error);          // nothing left
  EXPECT_NO_THROW(d.complete(words, 0, out));
  EXPECT_EQ(out, words);
  EXPECT_THROW(d.train(std::span<const std::uint32_t>(words.data(), 7), quick_options()), deepsig::shape_error);
  EXPECT_THROW(d.train({}, quick_options()), deepsig::training_error);
  auto bad = quick_options();
  bad.corrupt_fraction = 1.5f;
  EXPECT_THROW(d.train(words, bad), deepsig::training_error);
  bad = quick_options();
  bad.learning_rate = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(d.train(words, bad), deepsig::training_error);
  EXPECT_THROW(SignatureDenoiser(0, 32, 8), deepsig::error);
  EXPECT_THROW(SignatureDenoiser(65, 32, 8), deepsig::error);
  EXPECT_THROW(SignatureDenoiser(5, 32, 0), deepsig::error);
  SignatureDenoiser empty;
  EXPECT_THROW(empty.complete(words, 1, out), deepsig::shape_error);
}

TEST(Denoiser, CompileTimeSizes) {
  deepsig::TopRbm<5, 32, 64> top;
  const Synthetic train = synthetic(2000, 1);
  std::vector<deepsig::Signature160> sigs;
  for (std::size_t i = 0; i < train.labels.size(); ++i) {
    std::array<std::uint64_t, 3> w{};
    for (std::size_t c = 0; c < kChannels; ++c) w[c / 2] |= std::uint64_t{train.words[i * kChannels + c]} << (32 * (c % 2));
    sigs.push_back(deepsig::Signature160::from_words(w));
  }
  top.train(sigs, quick_options());
  // Same data, same seed: the run-time denoiser's parameters.
  EXPECT_EQ(top.denoiser().rbm(), trained().rbm());
  const deepsig::Signature160 fixed = top.complete(sigs[0], 0b10);
  EXPECT_EQ(fixed.channel(0), sigs[0].channel(0));
  EXPECT_EQ(fixed.channel(2), sigs[0].channel(2));
  EXPECT_LE(std::popcount(static_cast<std::uint32_t>(fixed.channel(1)) ^ train.codes[train.labels[0]][1]), 4);
}

// ---- model files, version 4 ---------------------------------------------------------------

deepsig::Model golden_with_denoiser() {
  deepsig::Model m = deepsig::read_model(std::string(DEEPSIG_TEST_DATA_DIR) + "/model_v2.dsm");
  const auto data = golden::training_data();
  std::vector<std::uint32_t> words(golden::kSegments * m.words_per_signature());
  m.encode(std::vector<deepsig::MatrixView<const float>>{data[0].view(), data[1].view()}, words);
  SignatureDenoiser d(m.channels(), m.bits_per_channel(), 3);
  auto o = quick_options();
  o.epochs = 2;
  o.batch_size = 4;
  d.train(words, o);
  m.set_denoiser(std::move(d));
  m.set_training_kernel_set("avx2");
  return m;
}

TEST(ModelVersion4, DenoiserAndKernelSetRoundTripAndKeepTheFingerprint) {
  const deepsig::Model v2 = deepsig::read_model(std::string(DEEPSIG_TEST_DATA_DIR) + "/model_v2.dsm");
  const deepsig::Model m = golden_with_denoiser();
  const std::string bytes = deepsig::serialize_model(m);
  EXPECT_EQ(bytes[8], 4);
  // Databases built with the version-2 model stay valid.
  EXPECT_EQ(deepsig::model_fingerprint(m), deepsig::model_fingerprint(v2));
  EXPECT_EQ(deepsig::model_fingerprint(m), 0xc7fd3109u);
  const deepsig::Model back = deepsig::parse_model_bytes(bytes);
  EXPECT_EQ(back, m);
  EXPECT_FALSE(back == v2);
  EXPECT_EQ(back.training_kernel_set(), "avx2");
  EXPECT_TRUE(back.has_denoiser());
  EXPECT_EQ(back.denoiser().hidden(), 3u);
  EXPECT_EQ(back.denoiser().options(), m.denoiser().options());
  EXPECT_EQ(deepsig::serialize_model(back), bytes);
  // Removing both sections of a version-4 model still writes a readable version-4 file.
  deepsig::Model bare = back;
  bare.set_denoiser({});
  bare.set_training_kernel_set("");
  const deepsig::Model bare_back = deepsig::parse_model_bytes(deepsig::serialize_model(bare));
  EXPECT_EQ(bare_back, v2);
  EXPECT_EQ(bare_back.format_version(), 4u);
}

TEST(ModelVersion4, GoldenFileLoads) {
  // tests/data/model_v4.dsm was written by tests/learn/make_golden_model_v4.cpp.txt.
  const std::string path = std::string(DEEPSIG_TEST_DATA_DIR) + "/model_v4.dsm";
  const deepsig::Model m = deepsig::read_model(path);
  EXPECT_EQ(m.training_kernel_set(), "avx2");
  ASSERT_TRUE(m.has_denoiser());
  EXPECT_EQ(m.denoiser().visible(), 8u);
  EXPECT_EQ(m.denoiser().hidden(), 3u);
  EXPECT_TRUE(m.denoiser().trained());
  EXPECT_EQ(deepsig::model_fingerprint(m), 0xc7fd3109u);
  EXPECT_EQ(deepsig::serialize_model(m), deepsig::read_file(path));
}

// Re-seals edited bytes so that the loader gets past size and checksum to the field under test.
std::string resealed(std::string bytes) {
  deepsig::seal_file(bytes);
  return bytes;
}

// Loading `bytes` fails with a format_error whose message contains `needle`.
void expect_error(const std::string& bytes, const std::string& needle) {
  try {
    (void)deepsig::parse_model_bytes(bytes, "m.dsm");
    ADD_FAILURE() << "accepted; expected " << needle;
  } catch (const deepsig::format_error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(ModelVersion4, BadSectionsAreFormatErrors) {
  const deepsig::Model m = golden_with_denoiser();
  const std::string good = deepsig::serialize_model(m);
  const std::size_t sections = good.find("KSET") - 4;  // the section count
  std::string b = good;
  b[sections] = 17;
  expect_error(resealed(b), "17 sections");
  b = good;
  b[sections + 4] = 'X';  // XSET
  expect_error(resealed(b), "unknown section 'XSET'");
  b = good;
  b.replace(b.find("TRBM"), 4, "KSET");
  expect_error(resealed(b), "appears twice");
  b = good;
  b[sections + 15] = 0x7f;  // KSET size far too large
  expect_error(resealed(b), "claims");
  b = good;
  b[sections + 8] = static_cast<char>(b[sections + 8] + 1);  // one byte the string does not use
  expect_error(resealed(b), "does not account for");
  // The denoiser's channel count is checked against the model.
  b = good;
  const std::size_t trbm = b.find("TRBM") + 12;
  b[trbm] = 3;
  expect_error(resealed(b), "the denoiser is for 3 channels");
  // Truncation anywhere in the sections.
  for (std::size_t cut = sections; cut < good.size(); cut += 7) {
    std::string t = good.substr(0, cut);
    EXPECT_THROW((void)deepsig::parse_model_bytes(resealed(t)), deepsig::format_error) << cut;
  }
  // A NaN weight in the denoiser.
  b = good;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&b[b.size() - 4], &nan, 4);
  expect_error(resealed(b), "not finite");
}

// The layout's size_joints live in a SIZE section of their own (version 4), outside the
// fingerprint's range: the encoder's bytes are those of the file without them.
TEST(ModelVersion4, SizeJointsRoundTripInTheirSection) {
  deepsig::Model m = golden_with_denoiser();
  EXPECT_THROW(m.set_size_joints({"Head"}), deepsig::error);
  EXPECT_THROW(m.set_size_joints({"Head", "Head"}), deepsig::error);
  EXPECT_TRUE(m.layout().size_joints.empty());
  m.set_size_joints({"Head", "Foot_L"});
  const std::string bytes = deepsig::serialize_model(m);
  ASSERT_NE(bytes.find("SIZE"), std::string::npos);
  const deepsig::Model back = deepsig::parse_model_bytes(bytes);
  EXPECT_EQ(back.layout().size_joints, (std::vector<std::string>{"Head", "Foot_L"}));
  EXPECT_EQ(back, m);
  EXPECT_EQ(deepsig::serialize_model(back), bytes);
  EXPECT_EQ(deepsig::model_fingerprint(back), 0xc7fd3109u);
  // A version-2 model with size joints is written as version 4.
  deepsig::Model v2 = deepsig::read_model(std::string(DEEPSIG_TEST_DATA_DIR) + "/model_v2.dsm");
  v2.set_size_joints({"Head", "Foot_L"});
  const std::string v4 = deepsig::serialize_model(v2);
  EXPECT_EQ(v4[8], 4);
  EXPECT_EQ(deepsig::parse_model_bytes(v4).layout().size_joints, v2.layout().size_joints);
  const std::size_t count = bytes.find("SIZE") + 12;  // after the tag and the u64 size
  std::string b = bytes;
  b[count] = 3;
  expect_error(resealed(b), "the size section names 3 joints, not 2");
  b = bytes;
  b.replace(b.find("Foot_L"), 6, "Head_L");
  EXPECT_EQ(deepsig::parse_model_bytes(resealed(b)).layout().size_joints[1], "Head_L");  // the names are read as written
  b[b.find("Head_L") - 4] = 4;  // the name's length 6 -> 4: "Head" twice
  expect_error(resealed(b), "invalid size joints: layout 'tiny3': size_joints names 'Head' twice");
  b = bytes;
  b[b.find("Foot_L") - 4] = 4;  // "Foot", and two of the section's bytes left over
  expect_error(resealed(b), "section 'SIZE' has 2 bytes its content does not account for");
  b = bytes;
  b.replace(b.find("SIZE"), 4, "KSET");
  expect_error(resealed(b), "appears twice");
}

// model_file_version is the version byte serialize_model writes, for each reason a model has.
TEST(ModelVersion4, FileVersionIsTheVersionSerializeWrites) {
  const auto written = [](const deepsig::Model& m) { return static_cast<std::uint32_t>(deepsig::serialize_model(m)[8]); };
  const deepsig::Model v2 = deepsig::read_model(std::string(DEEPSIG_TEST_DATA_DIR) + "/model_v2.dsm");
  EXPECT_EQ(deepsig::model_file_version(v2), 2u);
  deepsig::Model v3 = v2;
  v3.set_format_version(3);
  EXPECT_EQ(deepsig::model_file_version(v3), 3u);
  deepsig::Model kernels = v2;
  kernels.set_training_kernel_set("avx512");
  deepsig::Model sized = v2;
  sized.set_size_joints({"Head", "Foot_L"});
  const deepsig::Model denoised = golden_with_denoiser();
  // A version-4 file without sections stays version 4.
  deepsig::Model bare = deepsig::parse_model_bytes(deepsig::serialize_model(kernels));
  bare.set_training_kernel_set("");
  const std::array<const deepsig::Model*, 6> all{&v2, &v3, &kernels, &sized, &denoised, &bare};
  for (const deepsig::Model* m : all) EXPECT_EQ(deepsig::model_file_version(*m), written(*m));
  EXPECT_EQ(deepsig::model_file_version(kernels), 4u);
  EXPECT_EQ(deepsig::model_file_version(sized), 4u);
  EXPECT_EQ(deepsig::model_file_version(denoised), 4u);
  EXPECT_EQ(deepsig::model_file_version(bare), 4u);
}

TEST(ModelVersion4, DenoiserMustFitTheSignatures) {
  deepsig::Model m = deepsig::read_model(std::string(DEEPSIG_TEST_DATA_DIR) + "/model_v2.dsm");
  EXPECT_THROW(m.set_denoiser(SignatureDenoiser(3, 4, 8)), deepsig::shape_error);
  EXPECT_THROW(m.set_denoiser(SignatureDenoiser(2, 5, 8)), deepsig::shape_error);
  EXPECT_NO_THROW(m.set_denoiser(SignatureDenoiser(2, 4, 8)));
  // Retraining the encoder drops the denoiser (its codes changed).
  const auto data = golden::training_data();
  m.train(std::vector<deepsig::MatrixView<const float>>{data[0].view(), data[1].view()}, golden::training_options());
  EXPECT_FALSE(m.has_denoiser());
  EXPECT_FALSE(m.training_kernel_set().empty());
}

}  // namespace
