// The paper's encoder (CmuLayout, 50 frames, 200-128-64-32) trained on real CMU and HDM05 clips
// from the sample data shipped in data/. Segmentation and the spatial relocation of section 3.4
// come in a later issue; here windows of 100 frames (stride 20) are subsampled to 50 and the
// root's horizontal position and heading are taken relative to the window's first frame.
#include <deepsig/io/amc.hpp>
#include <deepsig/io/asf.hpp>
#include <deepsig/learn/encoder.hpp>
#include <deepsig/motion/cmu_layout.hpp>
#include <deepsig/motion/layout.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace {

using namespace deepsig;
namespace fs = std::filesystem;
using Encoder = PaperEncoder;
constexpr std::size_t kChannels = Encoder::kChannels;

struct Windows {
  std::array<std::vector<float>, kChannels> rows;  // unfolded channel vectors, row-major
  std::vector<int> clip;                           // which clip each window came from
  std::size_t count = 0;
};

// Cuts `amc` into 100-frame windows every 20 frames, keeps every second frame (50), and
// appends each channel's unfolded values.
void add_clip(Windows& w, const fs::path& amc, int clip_id) {
  const auto asf = find_asf_for_amc(amc);
  ASSERT_TRUE(asf.has_value()) << amc;
  const Skeleton s = read_asf(*asf);
  const Motion m = read_amc(amc, s);
  const LayoutMap<CmuLayout> map(s);
  const std::size_t tx = *s.find_dof("root", DofKind::tx);
  const std::size_t tz = *s.find_dof("root", DofKind::tz);
  const std::size_t ry = *s.find_dof("root", DofKind::ry);
  std::vector<double> frame(m.dofs());
  std::vector<double> values(kMaxChannelSize<CmuLayout>);
  for (std::size_t start = 0; start + 100 <= m.frames(); start += 20) {
    const auto first = m.frame(start);
    for (std::size_t c = 0; c < kChannels; ++c) {
      for (std::size_t f = 0; f < 50; ++f) {
        const auto src = m.frame(start + 2 * f);
        frame.assign(src.begin(), src.end());
        frame[tx] -= first[tx];
        frame[tz] -= first[tz];
        frame[ry] -= first[ry];
        const std::size_t n = channel_size<CmuLayout>(c);
        map.channel_values(frame, c, std::span<double>(values.data(), n));
        for (std::size_t k = 0; k < n; ++k) w.rows[c].push_back(static_cast<float>(values[k]));
      }
    }
    w.clip.push_back(clip_id);
    ++w.count;
  }
}

Encoder::ChannelInputs views(const Windows& w) {
  Encoder::ChannelInputs in;
  for (std::size_t c = 0; c < kChannels; ++c) {
    in[c] = MatrixView<const float>(w.rows[c].data(), w.count, Encoder::input_size(c), Encoder::input_size(c));
  }
  return in;
}

TEST(EncoderOnRealData, SignaturesSeparateClipsAndAreReproducible) {
  const fs::path data = DEEPSIG_SAMPLE_DIR;
  const std::vector<std::string> clips = {
      "cmu/amc/02_01.amc", "cmu/amc/16_15.amc", "cmu/amc/02_03.amc", "cmu/amc/09_06.amc",
      "cmu/amc/49_06.amc", "cmu/amc/16_05.amc", "cmu/amc/02_04.amc", "cmu/amc/14_14.amc",
      "hdm05/amc/HDM_bd_lieDownFloor_001_120.amc", "hdm05/amc/HDM_bd_throwBasketball_001_120.amc",
      "hdm05/amc/HDM_bd_depositFloorR_001_120.amc", "hdm05/amc/HDM_bd_grabHighR_001_120.amc"};
  Windows w;
  for (std::size_t i = 0; i < clips.size(); ++i) add_clip(w, data / clips[i], static_cast<int>(i));
  ASSERT_GT(w.count, 350u);

  EncoderTrainOptions opt;
  opt.seed = 7;
  opt.layers.gaussian.epochs = 15;
  opt.layers.bernoulli.epochs = 15;
  Encoder enc;
  enc.train(views(w), opt);
  std::vector<Encoder::SignatureType> sig(w.count);
  enc.encode(views(w), sig);

  // Every channel uses its code space: many distinct 32-bit codes over the windows.
  for (std::size_t c = 0; c < kChannels; ++c) {
    std::set<std::uint64_t> codes;
    for (const auto& s : sig) codes.insert(static_cast<std::uint64_t>(s.channel(c)));
    EXPECT_GE(codes.size(), 20u) << "channel " << c;
  }

  // Overlapping windows of one clip (80% shared frames) are much closer than windows of
  // different clips.
  double near = 0.0;
  double far = 0.0;
  std::size_t n_near = 0;
  std::size_t n_far = 0;
  for (std::size_t i = 0; i < w.count; ++i) {
    if (i + 1 < w.count && w.clip[i] == w.clip[i + 1]) {
      near += static_cast<double>(hamming(sig[i], sig[i + 1]));
      ++n_near;
    }
    for (std::size_t j = i + 1; j < w.count; j += 7) {
      if (w.clip[i] == w.clip[j]) continue;
      far += static_cast<double>(hamming(sig[i], sig[j]));
      ++n_far;
    }
  }
  near /= static_cast<double>(n_near);
  far /= static_cast<double>(n_far);
  std::printf("mean Hamming distance: neighbouring windows %.1f, different clips %.1f (of 160)\n", near, far);
  EXPECT_LT(near * 2.0, far);

  // Per-clip mean distances (printed for people reading the log).
  const std::size_t k = clips.size();
  std::vector<double> sum(k * k, 0.0);
  std::vector<double> cnt(k * k, 0.0);
  for (std::size_t i = 0; i < w.count; ++i)
    for (std::size_t j = 0; j < w.count; ++j) {
      if (i == j) continue;
      const auto a = static_cast<std::size_t>(w.clip[i]);
      const auto b = static_cast<std::size_t>(w.clip[j]);
      sum[a * k + b] += static_cast<double>(hamming(sig[i], sig[j]));
      cnt[a * k + b] += 1.0;
    }
  for (std::size_t a = 0; a < k; ++a) {
    std::printf("%-45s", clips[a].c_str());
    for (std::size_t b = 0; b < k; ++b) std::printf(" %5.1f", sum[a * k + b] / (cnt[a * k + b] > 0 ? cnt[a * k + b] : 1.0));
    std::printf("\n");
  }
  // Across subjects, the nearest other clip is one of the same action: the two walks
  // (subjects 02 and 16) find each other, and so do the two runs (subjects 02 and 09).
  auto mean = [&](std::size_t a, std::size_t b) { return sum[a * k + b] / cnt[a * k + b]; };
  auto nearest_other = [&](std::size_t a) {
    std::size_t best = a == 0 ? 1 : 0;
    for (std::size_t b = 0; b < k; ++b)
      if (b != a && mean(a, b) < mean(a, best)) best = b;
    return best;
  };
  EXPECT_EQ(clips[nearest_other(0)], clips[1]);  // walk 02_01 -> walk 16_15
  EXPECT_EQ(clips[nearest_other(1)], clips[0]);  // walk 16_15 -> walk 02_01
  EXPECT_EQ(clips[nearest_other(2)], clips[3]);  // run 02_03 -> run 09_06
  EXPECT_EQ(clips[nearest_other(3)], clips[2]);  // run 09_06 -> run 02_03

  // Same seed, same data: the same signatures.
  Encoder again;
  again.train(views(w), opt);
  std::vector<Encoder::SignatureType> sig2(w.count);
  again.encode(views(w), sig2);
  EXPECT_EQ(sig, sig2);
}

}  // namespace
