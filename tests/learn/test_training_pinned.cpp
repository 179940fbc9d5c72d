// Pins the result of training: a small fixed configuration is trained through the public
// Model and MultiChannelEncoder APIs and the CRC-32 of the model file bytes and of the
// signatures are compared with recorded values, one set per kernel set. Any change to what
// training produces (the RNG, the GEMM kernels, CD-k, fine-tuning, standardization, the file
// format) then fails here, so that it is made deliberately and visibly.
//
// Updating the values. When a change is meant to alter training results, run this test for
// every kernel set (with run-time dispatch: DEEPSIG_MAX_ISA=baseline, avx2 and avx512 on an
// AVX-512 machine; without it: the default build and builds with -march=x86-64-v3 and
// -march=x86-64-v4; a failure prints the entry to paste) and replace the entries of kPinned below, in the same
// commit, with a note next to them saying why the results changed (which change, and that the
// new results were checked, e.g. the retrieval numbers of docs/evaluation.md). Never update them
// to make an unexplained failure go away: an unexplained change is the bug this test exists to
// catch.
#include <deepsig/io/binary.hpp>
#include <deepsig/learn/encoder.hpp>
#include <deepsig/learn/model.hpp>
#include <deepsig/learn/model_io.hpp>
#include <deepsig/math/gemm.hpp>
#include <deepsig/math/random.hpp>

#include <gtest/gtest.h>

#include "isa/kernel_sets.hpp"
#include "learn/golden_model_def.hpp"

#include <array>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace {

using Tiny = golden::Encoder;  // TinyLayout: channels of 2 and 1 DOFs, 3 frames, layers 8-4

// Which recorded values apply: the kernel set the products run with. With run-time dispatch
// (math/cpu.hpp) that is active_kernel_set(), so DEEPSIG_MAX_ISA=baseline|avx2 selects the
// others on one machine; without it, the set the compile flags select. The one place that
// decides the key.
std::string_view kernel_set_key() {
#if defined(DEEPSIG_DISPATCH) && DEEPSIG_DISPATCH
  return deepsig::kernel_set_name(deepsig::active_kernel_set());
#elif defined(__AVX512F__)
  return "avx512";
#elif defined(__AVX2__) && defined(__FMA__)
  return "avx2";
#else
  return "baseline";
#endif
}

// The build the values hold for: compiler, build type and sanitizers (tests/CMakeLists.txt
// defines DEEPSIG_TEST_BUILD_CONFIG, e.g. "GNU-Release"). FMA contraction and vectorization
// differ between compilers and optimization levels (GCC 12 at -O2 gave other bytes for the avx2
// set than at -O3), so values are recorded per configuration; a configuration without values
// checks that training is deterministic and prints the entry to record, instead of comparing.
#if defined(DEEPSIG_TEST_BUILD_CONFIG)
constexpr std::string_view kBuildConfig = DEEPSIG_TEST_BUILD_CONFIG;
#else
constexpr std::string_view kBuildConfig = "unknown";
#endif

struct Pinned {
  std::string_view config;
  std::string_view kernel_set;
  std::uint32_t model_bytes;       // CRC-32 of serialize_model(Model) without its kernel-set record (version 2)
  std::uint32_t model_signatures;  // CRC-32 of the Model's signature words (little-endian)
  std::uint32_t encoder_bytes;     // CRC-32 of serialize_model(MultiChannelEncoder) (version 3)
  std::uint32_t encoder_signatures;
};

// Recorded 2026-12-15 with GCC 12.2 in the suite's CMake Release build (-O3), x86-64, on an
// AVX-512 machine with DEEPSIG_MAX_ISA set to each set: the first recording. The signatures agree
// across sets; the model bytes differ in the last bits of the weights (math/cpu.hpp). Note: the
// same source compiled with -O2 gave {"avx2", 0x9a5c493eu, ..., 0xb3179b85u, ...} for the avx2
// set (FMA contraction differs with the optimization level), so the values hold for -O3 builds.
// Clang 14 Release (the CI's asserts-off run), GCC RelWithDebInfo with ASan+UBSan and the
// -march=native DEEPSIG_NO_DISPATCH builds (avx512 only) recorded the same values the same day,
// so every build CI runs compares here; a configuration not listed (Debug, -O1) only checks
// determinism.
constexpr std::array<Pinned, 11> kPinned{{
    {"GNU-Release", "baseline", 0x45bb5502u, 0x924602b0u, 0xb762f166u, 0x924602b0u},
    {"GNU-Release", "avx2", 0x31ab0b55u, 0x924602b0u, 0xd1be9c9au, 0x924602b0u},
    {"GNU-Release", "avx512", 0x31ab0b55u, 0x924602b0u, 0xd1be9c9au, 0x924602b0u},
    {"Clang-Release", "baseline", 0x45bb5502u, 0x924602b0u, 0xb762f166u, 0x924602b0u},
    {"Clang-Release", "avx2", 0x31ab0b55u, 0x924602b0u, 0xd1be9c9au, 0x924602b0u},
    {"Clang-Release", "avx512", 0x31ab0b55u, 0x924602b0u, 0xd1be9c9au, 0x924602b0u},
    {"GNU-RelWithDebInfo-sanitized", "baseline", 0x45bb5502u, 0x924602b0u, 0xb762f166u, 0x924602b0u},
    {"GNU-RelWithDebInfo-sanitized", "avx2", 0x31ab0b55u, 0x924602b0u, 0xd1be9c9au, 0x924602b0u},
    {"GNU-RelWithDebInfo-sanitized", "avx512", 0x31ab0b55u, 0x924602b0u, 0xd1be9c9au, 0x924602b0u},
    {"GNU-Release-native", "avx512", 0x31ab0b55u, 0x924602b0u, 0xd1be9c9au, 0x924602b0u},
    {"Clang-Release-native", "avx512", 0x31ab0b55u, 0x924602b0u, 0xd1be9c9au, 0x924602b0u},
}};

constexpr std::size_t kSegments = 300;

// Seeded synthetic data: four motion classes per channel with noise, in degrees.
std::array<deepsig::Matrix<float>, 2> synthetic_data() {
  deepsig::Rng rng(20261215);
  std::array<deepsig::Matrix<float>, 2> d{deepsig::Matrix<float>(kSegments, Tiny::input_size(0)),
                                          deepsig::Matrix<float>(kSegments, Tiny::input_size(1))};
  for (std::size_t c = 0; c < 2; ++c) {
    for (std::size_t s = 0; s < kSegments; ++s) {
      const double cls = static_cast<double>(s % 4);
      const auto row = d[c].row(s);
      for (std::size_t i = 0; i < row.size(); ++i) {
        row[i] = static_cast<float>(20.0 * cls * static_cast<double>(i % 3 + 1) - 30.0 + 5.0 * rng.normal());
      }
    }
  }
  return d;
}

deepsig::EncoderTrainOptions options() {
  deepsig::EncoderTrainOptions o;
  o.seed = 77;
  o.layers.gaussian.epochs = 2;
  o.layers.gaussian.batch_size = 32;
  o.layers.gaussian.learning_rate = 0.01f;
  o.layers.bernoulli.epochs = 2;
  o.layers.bernoulli.batch_size = 32;
  return o;
}

std::uint32_t crc_of_words(const std::vector<std::uint32_t>& words) {
  std::string bytes;
  for (const std::uint32_t w : words) {
    for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<char>(static_cast<std::uint8_t>(w >> (8 * i))));
  }
  return deepsig::crc32(bytes);
}

Pinned train_and_measure() {
  const auto data = synthetic_data();
  const std::vector<deepsig::MatrixView<const float>> views{data[0].view(), data[1].view()};
  Pinned p{kBuildConfig, kernel_set_key(), 0, 0, 0, 0};

  // The run-time Model, with two epochs of fine-tuning.
  deepsig::Model m(deepsig::make_layout_spec<golden::TinyLayout>(), deepsig::FeatureSpec{deepsig::FeatureKind::angles, 3},
                   {8, 4});
  auto mo = options();
  mo.finetune.epochs = 2;
  mo.finetune.batch_size = 32;
  EXPECT_FALSE(m.train(views, mo).stopped);
  // The kernel set training ran with is recorded (a version-4 section); without that record the
  // model writes the version-2 bytes the values below were recorded from.
  EXPECT_EQ(m.training_kernel_set(), deepsig::kernel_set_name(deepsig::active_kernel_set()));
  EXPECT_EQ(deepsig::serialize_model(m)[8], 4);
  deepsig::Model v2 = m;
  v2.set_training_kernel_set("");
  EXPECT_EQ(deepsig::model_fingerprint(v2), deepsig::model_fingerprint(m));
  p.model_bytes = deepsig::crc32(deepsig::serialize_model(v2));
  std::vector<std::uint32_t> words(kSegments * m.words_per_signature());
  m.encode(views, words);
  p.model_signatures = crc_of_words(words);

  // The compile-time encoder (pre-training only), two channels in parallel.
  Tiny e;
  auto eo = options();
  eo.threads = 2;
  EXPECT_FALSE(e.train({data[0].view(), data[1].view()}, eo).stopped);
  p.encoder_bytes = deepsig::crc32(deepsig::serialize_model(e));
  std::vector<Tiny::SignatureType> sigs(kSegments);
  e.encode({data[0].view(), data[1].view()}, sigs);
  std::vector<std::uint32_t> sig_words;
  for (const auto& s : sigs) {
    for (const std::uint64_t w : s.words()) sig_words.push_back(static_cast<std::uint32_t>(w));
  }
  p.encoder_signatures = crc_of_words(sig_words);
  return p;
}

// Once per kernel set the CPU supports (tests/isa/kernel_sets.hpp caps the dispatch).
class TrainingPinned : public deepsig_test::KernelSetTest {};

TEST_P(TrainingPinned, ModelAndSignaturesMatchTheRecordedValues) {
  const Pinned got = train_and_measure();
  char entry[200];
  std::snprintf(entry, sizeof entry, "{\"%s\", \"%s\", 0x%08xu, 0x%08xu, 0x%08xu, 0x%08xu},", std::string(kBuildConfig).c_str(),
                std::string(got.kernel_set).c_str(), got.model_bytes, got.model_signatures, got.encoder_bytes,
                got.encoder_signatures);
  // Training the same configuration again gives the same values (the run is deterministic).
  const Pinned first_again = train_and_measure();
  EXPECT_EQ(first_again.model_bytes, got.model_bytes);
  EXPECT_EQ(first_again.encoder_bytes, got.encoder_bytes);
  const Pinned* want = nullptr;
  for (const Pinned& p : kPinned)
    if (p.config == kBuildConfig && p.kernel_set == got.kernel_set) want = &p;
  if (want == nullptr) GTEST_SKIP() << "no recorded values for build " << kBuildConfig << ", kernel set " << got.kernel_set << "; measured " << entry;
  EXPECT_EQ(got.model_bytes, want->model_bytes) << "measured " << entry;
  EXPECT_EQ(got.model_signatures, want->model_signatures) << "measured " << entry;
  EXPECT_EQ(got.encoder_bytes, want->encoder_bytes) << "measured " << entry;
  EXPECT_EQ(got.encoder_signatures, want->encoder_signatures) << "measured " << entry;
}

DEEPSIG_TEST_ALL_KERNEL_SETS(TrainingPinned);

}  // namespace
