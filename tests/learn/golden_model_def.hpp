// The configuration of the golden model file tests/data/model_v1.dsm (format version 1), shared
// by the test that loads it (test_model_io.cpp) and the program that generated it once
// (make_golden_model.cpp.txt). Changing anything here invalidates the golden file: a new
// format version gets a new golden file, the old one stays and must keep loading.
#pragma once

#include <deepsig/learn/encoder.hpp>
#include <deepsig/motion/layout.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>

namespace golden {

/// Two channels: "arm" with 2 DOFs and "leg" with 1.
struct TinyLayout {
  static constexpr std::string_view name = "tiny3";
  static constexpr std::array<deepsig::DofRef, 3> dofs{{
      {"arm", deepsig::DofKind::rx}, {"arm", deepsig::DofKind::ry}, {"leg", deepsig::DofKind::rx}}};
  static constexpr std::array<std::uint16_t, 3> channel_dofs{0, 1, 2};
  static constexpr std::array<deepsig::ChannelDef, 2> channels{{{"arm", 0, 2}, {"leg", 2, 1}}};
};
static_assert(deepsig::SkeletonLayout<TinyLayout>);
static_assert(deepsig::layout_is_valid<TinyLayout>());

/// 3 frames, layers 8-4: inputs 6 (arm) and 3 (leg), 2 x 4-bit signatures.
using Encoder = deepsig::MultiChannelEncoder<TinyLayout, 3, deepsig::LayerSizes<8, 4>>;
inline constexpr std::uint64_t kSeed = 20150101;
inline constexpr std::size_t kSegments = 64;

/// Deterministic training data: segment s is one of four motions (s % 4) with a small ripple,
/// in degrees, so the channels have clearly different classes to encode.
inline std::array<deepsig::Matrix<float>, 2> training_data() {
  std::array<deepsig::Matrix<float>, 2> d{deepsig::Matrix<float>(kSegments, 6), deepsig::Matrix<float>(kSegments, 3)};
  for (std::size_t s = 0; s < kSegments; ++s) {
    const double cls = static_cast<double>(s % 4);
    const double ripple = static_cast<double>((s * 7) % 5) * 0.5;
    for (std::size_t f = 0; f < 3; ++f) {
      d[0](s, f * 2 + 0) = static_cast<float>(30.0 * cls + 5.0 * static_cast<double>(f) + ripple);
      d[0](s, f * 2 + 1) = static_cast<float>((s % 2 == 0 ? -20.0 : 40.0) + ripple);
      d[1](s, f) = static_cast<float>((cls < 2 ? 10.0 : -50.0) * static_cast<double>(f + 1) - ripple);
    }
  }
  return d;
}

inline deepsig::EncoderTrainOptions training_options() {
  deepsig::EncoderTrainOptions o;
  o.seed = kSeed;
  o.layers.gaussian.epochs = 30;
  o.layers.gaussian.batch_size = 16;
  o.layers.gaussian.learning_rate = 0.01f;
  o.layers.bernoulli.epochs = 30;
  o.layers.bernoulli.batch_size = 16;
  return o;
}

}  // namespace golden
