// Tests for deepsig/learn/model_io.hpp: exact round trips, exact mismatch messages, and that
// truncated, corrupted, foreign and hostile (valid checksum, absurd counts) files are rejected
// with format_error; plus the golden version-1 file.
#include <deepsig/learn/model_io.hpp>
#include <deepsig/motion/cmu_layout.hpp>

#include <gtest/gtest.h>

#include "learn/golden_model_def.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace {

using deepsig::format_error;
using Tiny = golden::Encoder;

// A second layout with the same channel sizes but another name, and one with other sizes.
struct OtherNameLayout {
  static constexpr std::string_view name = "tiny3b";
  static constexpr std::array<deepsig::DofRef, 3> dofs = golden::TinyLayout::dofs;
  static constexpr std::array<std::uint16_t, 3> channel_dofs{0, 1, 2};
  static constexpr std::array<deepsig::ChannelDef, 2> channels{{{"arm", 0, 2}, {"leg", 2, 1}}};
};
struct OtherSizesLayout {
  static constexpr std::string_view name = "tiny3";
  static constexpr std::array<deepsig::DofRef, 3> dofs = golden::TinyLayout::dofs;
  static constexpr std::array<std::uint16_t, 3> channel_dofs{0, 1, 2};
  static constexpr std::array<deepsig::ChannelDef, 2> channels{{{"arm", 0, 1}, {"leg", 1, 2}}};
};

const Tiny& trained() {
  static const Tiny enc = [] {
    Tiny e;
    const auto data = golden::training_data();
    (void)e.train({data[0].view(), data[1].view()}, golden::training_options());
    return e;
  }();
  return enc;
}

std::string tmp_path(const std::string& name) {
  std::filesystem::create_directories(DEEPSIG_TEST_TMP_DIR);
  return std::string(DEEPSIG_TEST_TMP_DIR) + "/" + name;
}

std::string message_of(const std::string& bytes) {
  try {
    (void)deepsig::parse_model<Tiny>(bytes, "m.dsm");
  } catch (const format_error& e) {
    return e.what();
  }
  return "(no error)";
}

// Rewrites the size and checksum fields so a deliberately edited file passes those checks.
void reseal(std::string& bytes) {
  const auto size = static_cast<std::uint64_t>(bytes.size());
  for (std::size_t i = 0; i < 8; ++i) bytes[12 + i] = static_cast<char>(static_cast<std::uint8_t>(size >> (8 * i)));
  const std::uint32_t crc = deepsig::crc32(std::string_view(bytes).substr(24));
  for (std::size_t i = 0; i < 4; ++i) bytes[20 + i] = static_cast<char>(static_cast<std::uint8_t>(crc >> (8 * i)));
}

TEST(ModelIo, RoundTripIsExact) {
  const Tiny& a = trained();
  const std::string bytes = deepsig::serialize_model(a);
  const Tiny b = deepsig::parse_model<Tiny>(bytes);
  EXPECT_TRUE(a == b);
  EXPECT_EQ(deepsig::serialize_model(b), bytes);
  EXPECT_EQ(b.options(), golden::training_options());
  // Through a file.
  const std::string path = tmp_path("roundtrip.dsm");
  deepsig::save_model(a, path);
  const Tiny c = deepsig::load_model<Tiny>(path);
  EXPECT_TRUE(a == c);
  // Overwriting an existing file replaces it atomically and leaves no temporaries behind.
  deepsig::save_model(c, path);
  for (const auto& entry : std::filesystem::directory_iterator(DEEPSIG_TEST_TMP_DIR)) {
    EXPECT_EQ(entry.path().filename().string().find("roundtrip.dsm.tmp"), std::string::npos);
  }
}

TEST(ModelIo, SameSeedGivesIdenticalModelBytes) {
  const auto data = golden::training_data();
  auto bytes_for = [&](std::uint64_t seed, unsigned threads) {
    Tiny e;
    auto opt = golden::training_options();
    opt.seed = seed;
    opt.threads = threads;
    (void)e.train({data[0].view(), data[1].view()}, opt);
    return deepsig::serialize_model(e);
  };
  const std::string a = bytes_for(5, 1);
  EXPECT_EQ(a, bytes_for(5, 1));
  std::string parallel = bytes_for(5, 2);
  // Only the recorded channel thread count (u32 at byte 169, after the shape, the two option
  // blocks and the seed) and hence the checksum (bytes 20-23) differ.
  ASSERT_EQ(parallel.size(), a.size());
  EXPECT_EQ(parallel.substr(0, 20), a.substr(0, 20));
  EXPECT_EQ(parallel.substr(24, 169 - 24), a.substr(24, 169 - 24));
  EXPECT_EQ(parallel[169], 2);
  EXPECT_EQ(parallel.substr(173), a.substr(173));
  EXPECT_NE(a, bytes_for(6, 1));
}

TEST(ModelIo, PaperConfigurationRoundTrips) {
  using Paper = deepsig::MultiChannelEncoder<deepsig::CmuLayout>;
  Paper p;
  deepsig::Rng rng(1);
  p.stack(2).upper(3).initialize(rng, 0.5f);
  p.stack(4).bottom().initialize(rng, 0.5f);
  const std::string bytes = deepsig::serialize_model(p);
  // 5 channels of (stats + 4 layers): every float is stored once.
  std::size_t floats = 0;
  for (std::size_t c = 0; c < 5; ++c) {
    const std::size_t in = Paper::input_size(c);
    floats += 2 * in + in * 200 + in + 200 + 200 * 128 + 200 + 128 + 128 * 64 + 128 + 64 + 64 * 32 + 64 + 32;
  }
  // Fixed overhead: header 24, flags 4, name 4 + 5, channels 4 + 5 x 4, frames 4, layers 4 + 4 x 4,
  // bits 4, two option blocks of 46, seed 8, threads 4; per channel 4 + 4 layers x 12.
  EXPECT_EQ(bytes.size(), floats * 4 + 24 + 4 + 9 + 24 + 4 + 20 + 4 + 92 + 12 + 5 * (4 + 4 * 12));
  EXPECT_TRUE(deepsig::parse_model<Paper>(bytes) == p);
  EXPECT_EQ(deepsig::describe_model_shape<Paper>(), "200-128-64-32 for layout 'cmu62' (7,7,4,4,15 DOFs x 50 frames)");
}

TEST(ModelIo, ShapeMismatchMessagesAreExact) {
  const std::string bytes = deepsig::serialize_model(trained());
  auto message = [&](auto tag) {
    using E = typename decltype(tag)::type;
    try {
      (void)deepsig::parse_model<E>(bytes, "tiny.dsm");
    } catch (const format_error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  using Layers82 = deepsig::MultiChannelEncoder<golden::TinyLayout, 3, deepsig::LayerSizes<8, 2>>;
  using Layers3 = deepsig::MultiChannelEncoder<golden::TinyLayout, 3, deepsig::LayerSizes<10, 6, 4>>;
  using Frames5 = deepsig::MultiChannelEncoder<golden::TinyLayout, 5, deepsig::LayerSizes<8, 4>>;
  using Named = deepsig::MultiChannelEncoder<OtherNameLayout, 3, deepsig::LayerSizes<8, 4>>;
  using Sizes = deepsig::MultiChannelEncoder<OtherSizesLayout, 3, deepsig::LayerSizes<8, 4>>;
  using Cmu = deepsig::MultiChannelEncoder<deepsig::CmuLayout>;
  EXPECT_EQ(message(std::type_identity<Layers82>{}),
            "tiny.dsm: error: model has layers 8-4 for layout 'tiny3' (2,1 DOFs x 3 frames), "
            "this encoder expects 8-2 for layout 'tiny3' (2,1 DOFs x 3 frames)");
  EXPECT_EQ(message(std::type_identity<Layers3>{}),
            "tiny.dsm: error: model has layers 8-4 for layout 'tiny3' (2,1 DOFs x 3 frames), "
            "this encoder expects 10-6-4 for layout 'tiny3' (2,1 DOFs x 3 frames)");
  EXPECT_EQ(message(std::type_identity<Frames5>{}),
            "tiny.dsm: error: model has layers 8-4 for layout 'tiny3' (2,1 DOFs x 3 frames), "
            "this encoder expects 8-4 for layout 'tiny3' (2,1 DOFs x 5 frames)");
  EXPECT_EQ(message(std::type_identity<Named>{}),
            "tiny.dsm: error: model has layers 8-4 for layout 'tiny3' (2,1 DOFs x 3 frames), "
            "this encoder expects 8-4 for layout 'tiny3b' (2,1 DOFs x 3 frames)");
  EXPECT_EQ(message(std::type_identity<Sizes>{}),
            "tiny.dsm: error: model has layers 8-4 for layout 'tiny3' (2,1 DOFs x 3 frames), "
            "this encoder expects 8-4 for layout 'tiny3' (1,2 DOFs x 3 frames)");
  EXPECT_EQ(message(std::type_identity<Cmu>{}),
            "tiny.dsm: error: model has layers 8-4 for layout 'tiny3' (2,1 DOFs x 3 frames), "
            "this encoder expects 200-128-64-32 for layout 'cmu62' (7,7,4,4,15 DOFs x 50 frames)");
}

TEST(ModelIo, ForeignFilesAreRejected) {
  EXPECT_EQ(message_of(""), "m.dsm: error: at byte 0: truncated: magic needs 8 bytes, only 0 remain");
  EXPECT_EQ(message_of(std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16)),
            "m.dsm: error: at byte 0: not a deepsig model file (the first 8 bytes are not \"DSIGMODL\")");
  EXPECT_EQ(message_of("ASF file :version 1.10 ..."),
            "m.dsm: error: at byte 0: not a deepsig model file (the first 8 bytes are not \"DSIGMODL\")");
  std::string v2 = deepsig::serialize_model(trained());
  v2[8] = 2;
  EXPECT_EQ(message_of(v2),
            "m.dsm: error: at byte 8: a format version 2 model (a run-time deepsig::Model with its layout and "
            "features): load it with deepsig::read_model or deepsig::parse_model_bytes (learn/model.hpp)");
  v2[8] = 3;
  EXPECT_EQ(message_of(v2), "m.dsm: error: at byte 8: unsupported model format version 3 (this build reads version 1)");
}

TEST(ModelIo, EveryTruncationIsAFormatError) {
  const std::string bytes = deepsig::serialize_model(trained());
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_THROW((void)deepsig::parse_model<Tiny>(bytes.substr(0, n)), format_error) << n;
  }
  EXPECT_EQ(message_of(bytes.substr(0, 500)),
            "m.dsm: error: at byte 12: truncated: the file has 500 bytes, its header says " +
                std::to_string(bytes.size()));
  EXPECT_EQ(message_of(bytes + "x"), "m.dsm: error: at byte 12: trailing data: the file has " +
                                         std::to_string(bytes.size() + 1) + " bytes, its header says " +
                                         std::to_string(bytes.size()));
}

TEST(ModelIo, EverySingleByteCorruptionIsAFormatError) {
  const std::string bytes = deepsig::serialize_model(trained());
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    std::string bad = bytes;
    bad[i] = static_cast<char>(bad[i] ^ 0x20);
    EXPECT_THROW((void)deepsig::parse_model<Tiny>(bad), format_error) << "byte " << i;
  }
  std::string bad = bytes;
  bad[600] = static_cast<char>(bad[600] ^ 1);
  const std::string msg = message_of(bad);
  EXPECT_EQ(msg.rfind("m.dsm: error: at byte 20: checksum mismatch: stored 0x", 0), 0u) << msg;
  EXPECT_NE(msg.find("(the file is corrupted)"), std::string::npos) << msg;
}

TEST(ModelIo, HostileFilesWithValidChecksumAreRejected) {
  const std::string bytes = deepsig::serialize_model(trained());
  // Channel count (after magic 8, version 4, size 8, crc 4, flags 4, name 4 + 5) = offset 37.
  {
    std::string bad = bytes;
    bad[37] = '\xff';
    bad[38] = '\xff';
    bad[39] = '\xff';
    bad[40] = '\x7f';
    reseal(bad);
    EXPECT_EQ(message_of(bad), "m.dsm: error: at byte 37: channel count is 2147483647, more than the maximum 64");
  }
  {
    std::string bad = bytes;  // layout name length 4 GB
    bad[28] = '\xff';
    bad[29] = '\xff';
    bad[30] = '\xff';
    bad[31] = '\xff';
    reseal(bad);
    EXPECT_EQ(message_of(bad), "m.dsm: error: at byte 28: layout name has length 4294967295, more than the maximum 255");
  }
  {
    // A NaN weight: the last 4 bytes are the leg channel's top hidden bias.
    std::string bad = bytes;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(bad.data() + bad.size() - 4, &nan, 4);
    reseal(bad);
    const std::string msg = message_of(bad);
    EXPECT_NE(msg.find("channel 1 ('leg') layer 1 hidden bias value 3 is not finite"), std::string::npos) << msg;
  }
  {
    // A zero standard deviation (first std of channel 0).
    std::string bad = bytes;
    const std::size_t header = 24 + 4 + 4 + 5 + 4 + 8 + 4 + 4 + 4 * 2 + 4 + 2 * 46 + 8 + 4;
    const std::size_t first_std = header + 4 + 6 * 4;
    std::memset(bad.data() + first_std, 0, 4);
    reseal(bad);
    const std::string msg = message_of(bad);
    EXPECT_NE(msg.find("channel 0 ('arm') standardizer: column 0 has mean"), std::string::npos) << msg;
  }
  {
    // Learning rate flag "default" (offset 77 in the first option block) with a stored value:
    // a second encoding of the same model would break byte-exact round trips (found by
    // fuzz/fuzz_model.cpp with DEEPSIG_FUZZ_RESEAL).
    std::string bad = bytes;
    ASSERT_EQ(bad[77], 1);
    bad[77] = 0;
    reseal(bad);
    EXPECT_EQ(message_of(bad), "m.dsm: error: at byte 78: learning rate is set although its flag says default");
  }
  {
    std::string bad = bytes;  // a NaN momentum
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(bad.data() + 82, &nan, 4);
    reseal(bad);
    EXPECT_EQ(message_of(bad), "m.dsm: error: at byte 82: initial momentum is not finite");
  }
  {
    std::string bad = bytes;  // flags
    bad[24] = 1;
    reseal(bad);
    EXPECT_EQ(message_of(bad), "m.dsm: error: at byte 24: unknown flags 0x00000001");
  }
}

TEST(ModelIo, MissingFileIsIoError) {
  EXPECT_THROW((void)deepsig::load_model<Tiny>(tmp_path("does-not-exist.dsm")), deepsig::io_error);
}

TEST(ModelIo, GoldenVersion1FileLoads) {
  const std::string path = std::string(DEEPSIG_TEST_DATA_DIR) + "/model_v1.dsm";
  const Tiny enc = deepsig::load_model<Tiny>(path);
  EXPECT_EQ(enc.options(), golden::training_options());
  const auto data = golden::training_data();
  std::vector<Tiny::SignatureType> sigs(golden::kSegments);
  enc.encode({data[0].view(), data[1].view()}, sigs);
  // Printed by tests/learn/make_golden_model.cpp.txt when the file was generated.
  const char* expected[8] = {"00111110", "00110001", "11001110", "11000001",
                             "00111110", "00110001", "11001110", "11000001"};
  for (std::size_t s = 0; s < 8; ++s) EXPECT_EQ(sigs[s].to_string(), expected[s]) << s;
  // The expectations are robust to last-bit differences between compilers: no top probability
  // of these inputs is near the 0.5 threshold.
  for (std::size_t c = 0; c < 2; ++c) {
    deepsig::Matrix<float> x(8, Tiny::input_size(c)), p(8, 4);
    enc.standardizer(c).apply(data[c].view().rows_range(0, 8), x.view());
    deepsig::StackWorkspace work;
    enc.stack(c).top_probabilities(x, p.view(), work);
    for (std::size_t r = 0; r < 8; ++r) {
      for (const float v : p.row(r)) EXPECT_GT(std::abs(v - 0.5f), 0.05f);
    }
  }
  // The golden bytes re-serialize to themselves.
  EXPECT_EQ(deepsig::serialize_model(enc), deepsig::read_file(path));
}

}  // namespace
