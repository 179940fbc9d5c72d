// Tests for deepsig/learn/model_io.hpp: exact round trips, exact mismatch messages, and that
// truncated, corrupted, foreign and hostile (valid checksum, absurd counts) files are rejected
// with format_error; plus the golden version-1 and version-3 files. The byte offsets below are
// those of version 1 (v1() writes an encoder in it); version 3 has the fields of version 2,
// whose offsets test_model.cpp covers.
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

// The version-1 bytes of an encoder (what serialize_model wrote before version 3).
template <class E>
std::string v1(const E& e) {
  E copy = e;
  copy.set_format_version(deepsig::kModelFormatVersion);
  return deepsig::serialize_model(copy);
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
    return v1(e);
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
  // Version 3 (the default) is as reproducible.
  Tiny x, y;
  (void)x.train({data[0].view(), data[1].view()}, golden::training_options());
  (void)y.train({data[0].view(), data[1].view()}, golden::training_options());
  EXPECT_EQ(deepsig::serialize_model(x), deepsig::serialize_model(y));
}

TEST(ModelIo, PaperConfigurationRoundTrips) {
  using Paper = deepsig::MultiChannelEncoder<deepsig::CmuLayout>;
  Paper p;
  deepsig::Rng rng(1);
  p.stack(2).upper(3).initialize(rng, 0.5f);
  p.stack(4).bottom().initialize(rng, 0.5f);
  const std::string bytes = v1(p);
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
  // Version 3: the same floats plus the layout description; exact round trip, and the file is a
  // run-time Model file as well.
  const std::string v3 = deepsig::serialize_model(p);
  EXPECT_EQ(v3[8], 3);
  EXPECT_GT(v3.size(), floats * 4);
  const Paper back = deepsig::parse_model<Paper>(v3);
  EXPECT_TRUE(back == p);
  EXPECT_EQ(deepsig::serialize_model(back), v3);
  const deepsig::Model m = deepsig::parse_model_bytes(v3);
  EXPECT_EQ(m.layout(), deepsig::make_layout_spec<deepsig::CmuLayout>());
  EXPECT_EQ(m.features(), (deepsig::FeatureSpec{deepsig::FeatureKind::angles, 50}));
  EXPECT_EQ(deepsig::serialize_model(m), v3);
}

TEST(ModelIo, ShapeMismatchMessagesAreExact) {
  const std::string bytes = v1(trained());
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
  std::string v4 = deepsig::serialize_model(trained());
  v4[8] = 4;
  EXPECT_EQ(message_of(v4), "m.dsm: error: at byte 8: unsupported model format version 4 (this build reads versions 1 to 3)");
}

TEST(ModelIo, EveryTruncationIsAFormatError) {
  for (const std::string& file : {v1(trained()), deepsig::serialize_model(trained())}) {
    for (std::size_t n = 0; n < file.size(); ++n) {
      EXPECT_THROW((void)deepsig::parse_model<Tiny>(file.substr(0, n)), format_error) << n;
    }
  }
  const std::string bytes = deepsig::serialize_model(trained());
  EXPECT_EQ(message_of(bytes.substr(0, 500)),
            "m.dsm: error: at byte 12: truncated: the file has 500 bytes, its header says " +
                std::to_string(bytes.size()));
  EXPECT_EQ(message_of(bytes + "x"), "m.dsm: error: at byte 12: trailing data: the file has " +
                                         std::to_string(bytes.size() + 1) + " bytes, its header says " +
                                         std::to_string(bytes.size()));
}

TEST(ModelIo, EverySingleByteCorruptionIsAFormatError) {
  for (const std::string& file : {v1(trained()), deepsig::serialize_model(trained())}) {
    for (std::size_t i = 0; i < file.size(); ++i) {
      std::string bad = file;
      bad[i] = static_cast<char>(bad[i] ^ 0x20);
      EXPECT_THROW((void)deepsig::parse_model<Tiny>(bad), format_error) << "byte " << i;
    }
  }
  const std::string bytes = deepsig::serialize_model(trained());
  std::string bad = bytes;
  bad[600] = static_cast<char>(bad[600] ^ 1);
  const std::string msg = message_of(bad);
  EXPECT_EQ(msg.rfind("m.dsm: error: at byte 20: checksum mismatch: stored 0x", 0), 0u) << msg;
  EXPECT_NE(msg.find("(the file is corrupted)"), std::string::npos) << msg;
}

TEST(ModelIo, HostileFilesWithValidChecksumAreRejected) {
  const std::string bytes = v1(trained());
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

// CmuLayout with two DOFs of the left arm swapped: the same name and channel sizes, other
// inputs. A model trained on CmuLayout must not load into it.
struct SwappedCmuLayout {
  static constexpr std::string_view name = deepsig::CmuLayout::name;
  static constexpr std::array<deepsig::DofRef, 62> dofs = deepsig::CmuLayout::dofs;
  static constexpr std::array<std::uint16_t, 37> channel_dofs = [] {
    auto a = deepsig::CmuLayout::channel_dofs;
    std::swap(a[1], a[2]);
    return a;
  }();
  static constexpr std::array<deepsig::ChannelDef, 5> channels = deepsig::CmuLayout::channels;
};
static_assert(deepsig::layout_is_valid<SwappedCmuLayout>());

template <class L>
using SmallCmu = deepsig::MultiChannelEncoder<L, 2, deepsig::LayerSizes<4, 2>>;

SmallCmu<deepsig::CmuLayout> trained_small_cmu() {
  SmallCmu<deepsig::CmuLayout> e;
  std::array<deepsig::Matrix<float>, 5> data;
  deepsig::Rng rng(7);
  for (std::size_t c = 0; c < 5; ++c) {
    data[c] = deepsig::Matrix<float>(40, SmallCmu<deepsig::CmuLayout>::input_size(c));
    for (std::size_t r = 0; r < 40; ++r)
      for (float& v : data[c].row(r)) v = static_cast<float>(rng.normal() * 30.0);
  }
  deepsig::EncoderTrainOptions opt;
  opt.layers.gaussian.epochs = 2;
  opt.layers.bernoulli.epochs = 2;
  (void)e.train({data[0].view(), data[1].view(), data[2].view(), data[3].view(), data[4].view()}, opt);
  return e;
}

TEST(ModelIo, ReorderedDofListIsRefusedNamingBothLists) {
  const auto cmu = trained_small_cmu();
  const std::string bytes = deepsig::serialize_model(cmu);
  // The channel sizes are the same, so a version-1 file cannot tell (documented).
  EXPECT_NO_THROW((void)deepsig::parse_model<SmallCmu<SwappedCmuLayout>>(v1(cmu)));
  try {
    (void)deepsig::parse_model<SmallCmu<SwappedCmuLayout>>(bytes, "cmu.dsm");
    ADD_FAILURE() << "expected format_error";
  } catch (const format_error& e) {
    EXPECT_STREQ(e.what(),
                 "cmu.dsm: error: channel 'left_arm': the model's DOFs are lclavicle.ry lclavicle.rz lhumerus.rx "
                 "lhumerus.ry lhumerus.rz lradius.rx lwrist.ry, this encoder's layout 'cmu62' has lclavicle.ry "
                 "lhumerus.rx lclavicle.rz lhumerus.ry lhumerus.rz lradius.rx lwrist.ry (DOF 1 differs)");
  }
  // Its own layout loads it, exactly.
  const auto back = deepsig::parse_model<SmallCmu<deepsig::CmuLayout>>(bytes);
  EXPECT_TRUE(back == cmu);
  EXPECT_TRUE(back.trained());
  EXPECT_EQ(deepsig::serialize_model(back), bytes);
  // The fingerprint covers the DOF list: the same parameters under the swapped layout differ.
  SmallCmu<SwappedCmuLayout> swapped;
  for (std::size_t c = 0; c < 5; ++c) {
    swapped.standardizer(c) = cmu.standardizer(c);
    static_cast<deepsig::RbmStack&>(swapped.stack(c)) = cmu.stack(c);
  }
  swapped.set_options(cmu.options());
  swapped.set_trained(true);
  EXPECT_NE(deepsig::model_fingerprint(deepsig::parse_model_bytes(deepsig::serialize_model(swapped))),
            deepsig::model_fingerprint(deepsig::parse_model_bytes(bytes)));
}

TEST(ModelIo, Version3MismatchMessagesNameBothSides) {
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
  using Frames5 = deepsig::MultiChannelEncoder<golden::TinyLayout, 5, deepsig::LayerSizes<8, 4>>;
  using Named = deepsig::MultiChannelEncoder<OtherNameLayout, 3, deepsig::LayerSizes<8, 4>>;
  using Sizes = deepsig::MultiChannelEncoder<OtherSizesLayout, 3, deepsig::LayerSizes<8, 4>>;
  EXPECT_EQ(message(std::type_identity<Layers82>{}),
            "tiny.dsm: error: model has layers 8-4, this encoder expects 8-2 (for layout 'tiny3')");
  EXPECT_EQ(message(std::type_identity<Frames5>{}),
            "tiny.dsm: error: the model takes angles features x 3 frames, this encoder angles x 5 frames");
  EXPECT_EQ(message(std::type_identity<Named>{}),
            "tiny.dsm: error: the model is for layout 'tiny3', this encoder's is 'tiny3b'");
  EXPECT_EQ(message(std::type_identity<Sizes>{}),
            "tiny.dsm: error: channel 'arm': the model's DOFs are arm.rx arm.ry, this encoder's layout 'tiny3' has "
            "arm.rx (DOF 1 differs)");
  // A run-time Model of positions features is not an encoder's.
  deepsig::LayoutSpec lay = deepsig::make_layout_spec<golden::TinyLayout>();
  lay.channels[0].joints = {"arm"};
  lay.channels[1].joints = {"leg"};
  const deepsig::Model pos(lay, deepsig::FeatureSpec{deepsig::FeatureKind::positions, 3}, {8, 4});
  EXPECT_EQ(message_of(deepsig::serialize_model(pos)),
            "m.dsm: error: the model takes positions features x 3 frames, this encoder angles x 3 frames");
}

TEST(ModelIo, GoldenVersion3FileLoads) {
  const std::string path = std::string(DEEPSIG_TEST_DATA_DIR) + "/model_v3.dsm";
  const std::string file = deepsig::read_file(path);
  const Tiny enc = deepsig::load_model<Tiny>(path);
  EXPECT_EQ(enc.format_version(), 3u);
  EXPECT_TRUE(enc.trained());
  EXPECT_EQ(enc.options(), golden::training_options());
  const auto data = golden::training_data();
  std::vector<Tiny::SignatureType> sigs(golden::kSegments);
  enc.encode({data[0].view(), data[1].view()}, sigs);
  // Printed by tests/learn/make_golden_model_v3.cpp.txt when the file was generated.
  const char* expected[8] = {"00111110", "00110001", "11001110", "11000001",
                             "00111110", "00110001", "11001110", "11000001"};
  for (std::size_t s = 0; s < 8; ++s) EXPECT_EQ(sigs[s].to_string(), expected[s]) << s;
  // Byte-exact re-serialization, as an encoder and as a run-time Model, and the fingerprint.
  EXPECT_EQ(deepsig::serialize_model(enc), file);
  const deepsig::Model m = deepsig::read_model(path);
  EXPECT_EQ(m.format_version(), 3u);
  EXPECT_EQ(m.layout(), deepsig::make_layout_spec<golden::TinyLayout>());
  EXPECT_EQ(deepsig::serialize_model(m), file);
  EXPECT_EQ(deepsig::model_fingerprint(m), 0x138a6fc1u);
  // It is the golden version-1 model converted (make_golden_model_v3.cpp.txt): the same
  // parameters, options and signatures.
  const Tiny old = deepsig::load_model<Tiny>(std::string(DEEPSIG_TEST_DATA_DIR) + "/model_v1.dsm");
  EXPECT_TRUE(old == enc);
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
