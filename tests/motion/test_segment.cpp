// Tests for motion/segment.hpp: the trivial segmentations (covering_windows also against a
// plain reference), velocity weights from layouts (with and without a velocity_weights
// member), the weighted speed (hand-computed values, angle wrapping), and auto_segments on
// synthetic motions whose pauses are known (cuts at the pauses, threshold, discarded short
// segments, frame-rate independence, determinism, invariants on noise), plus frame-rate
// independence on a real clip of the repo's sample data.
#include "deepsig/motion/segment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "deepsig/io/amc.hpp"
#include "deepsig/io/asf.hpp"
#include "deepsig/motion/cmu_layout.hpp"
#include "deepsig/motion/layout.hpp"

namespace fs = std::filesystem;
using namespace deepsig;

namespace {

// ---- helpers ---------------------------------------------------------------------------------

/// A 4-DOF motion (root tx, rx, ry, and a second rotation) at `fps` whose DOF 1 moves in
/// strokes of the given durations: within a stroke of D seconds the angular speed is
/// A sin^2(pi tau / D), so the speed is exactly 0 at every junction between strokes (the
/// pauses the segmentation must find) and the angle is
/// A (tau/2 - D/(4 pi) sin(2 pi tau / D)). Strokes alternate direction. DOF 0 (a translation,
/// not in the weights) moves fast to check that it is ignored. `offset` is added to the angle
/// and the result wrapped to (-180, 180] when `wrap` is set.
Motion strokes(const std::vector<double>& durations, double fps, double offset = 0.0, bool wrap = false) {
  double total = 0.0;
  for (const double d : durations) total += d;
  const auto frames = static_cast<std::size_t>(std::llround(total * fps)) + 1;
  Motion m(frames, 4, 1.0 / fps);
  const double amplitude = 200.0;  // degrees per second at the peak of a stroke
  for (std::size_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / fps;
    double start = 0.0;
    double angle = 0.0;
    double sign = 1.0;
    for (const double d : durations) {
      const double tau = std::clamp(t - start, 0.0, d);
      angle += sign * amplitude * (tau / 2.0 - d / (4.0 * std::numbers::pi) * std::sin(2.0 * std::numbers::pi * tau / d));
      start += d;
      sign = -sign;
    }
    angle += offset;
    if (wrap) {
      angle = std::fmod(angle, 360.0);
      if (angle > 180.0) angle -= 360.0;
      if (angle <= -180.0) angle += 360.0;
    }
    m(f, 0) = 1000.0 * t;  // translation: ignored
    m(f, 1) = angle;
    m(f, 2) = 5.0;  // still
    m(f, 3) = 0.0;
  }
  return m;
}

VelocityWeights one_dof_at(std::uint32_t d) { return {{d}, {1.0f}}; }
VelocityWeights one_dof() { return one_dof_at(1); }

/// Every second frame of `m` (frames 0, 2, 4, ...) at half the frame rate.
Motion subsample2(const Motion& m) {
  Motion out(0, m.dofs(), 2.0 * m.frame_time());
  for (std::size_t f = 0; f < m.frames(); f += 2) out.push_frame(m.frame(f));
  return out;
}

std::vector<double> starts_in_seconds(const std::vector<FrameRange>& segs, double fps) {
  std::vector<double> out;
  for (const FrameRange& r : segs) out.push_back(static_cast<double>(r.first) / fps);
  return out;
}

void expect_valid_segments(const std::vector<FrameRange>& segs, std::size_t frames, std::size_t min_frames) {
  for (std::size_t k = 0; k < segs.size(); ++k) {
    EXPECT_LE(segs[k].first, segs[k].last);
    EXPECT_LT(segs[k].last, frames);
    EXPECT_GE(segs[k].frames(), min_frames);
    if (k > 0) {
      EXPECT_GT(segs[k].first, segs[k - 1].last);
    }
  }
}

// ---- whole_clip, fixed_windows ---------------------------------------------------------------

TEST(WholeClip, OneSegmentOrNone) {
  EXPECT_TRUE(whole_clip(0).empty());
  EXPECT_EQ(whole_clip(1), (std::vector<FrameRange>{{0, 0}}));
  EXPECT_EQ(whole_clip(343), (std::vector<FrameRange>{{0, 342}}));
}

TEST(FixedWindows, WindowsFullyInsideTheClip) {
  EXPECT_EQ(fixed_windows(10, 4, 3), (std::vector<FrameRange>{{0, 3}, {3, 6}, {6, 9}}));
  EXPECT_EQ(fixed_windows(10, 4, 4), (std::vector<FrameRange>{{0, 3}, {4, 7}}));
  EXPECT_EQ(fixed_windows(4, 4, 1), (std::vector<FrameRange>{{0, 3}}));
  EXPECT_EQ(fixed_windows(5, 1, 2), (std::vector<FrameRange>{{0, 0}, {2, 2}, {4, 4}}));
  EXPECT_TRUE(fixed_windows(3, 4, 1).empty());
  EXPECT_TRUE(fixed_windows(0, 4, 1).empty());
  EXPECT_EQ(fixed_windows(10, 4, std::numeric_limits<std::size_t>::max()), (std::vector<FrameRange>{{0, 3}}));
}

TEST(FixedWindows, RejectsZeroLengthOrHop) {
  EXPECT_THROW((void)fixed_windows(10, 0, 1), std::invalid_argument);
  EXPECT_THROW((void)fixed_windows(10, 4, 0), std::invalid_argument);
}

// covering_windows: fixed_windows plus a tail window ending on the last frame; a clip of at
// most one window is one part.
TEST(CoveringWindows, TailWindowEndsOnTheLastFrame) {
  // 10 frames, 4 every 4: fixed_windows stops at [4, 7]; the tail is [6, 9].
  EXPECT_EQ(covering_windows(10, 4, 4), (std::vector<FrameRange>{{0, 3}, {4, 7}, {6, 9}}));
  EXPECT_EQ(covering_windows(11, 4, 3), (std::vector<FrameRange>{{0, 3}, {3, 6}, {6, 9}, {7, 10}}));
  // The last window already ends on frame frames-1: no tail is added.
  EXPECT_EQ(covering_windows(10, 4, 3), fixed_windows(10, 4, 3));
  EXPECT_EQ(covering_windows(10, 4, 3), (std::vector<FrameRange>{{0, 3}, {3, 6}, {6, 9}}));
  // A hop longer than the window leaves gaps between windows, but the end is still covered.
  EXPECT_EQ(covering_windows(10, 2, 5), (std::vector<FrameRange>{{0, 1}, {5, 6}, {8, 9}}));
  EXPECT_EQ(covering_windows(10, 4, std::numeric_limits<std::size_t>::max()),
            (std::vector<FrameRange>{{0, 3}, {6, 9}}));
  // At 120 fps, windows:1s:0.25s (120 every 30) of the 343-frame sample clip 02_01: 8 + the tail.
  const std::vector<FrameRange> w = covering_windows(343, 120, 30);
  ASSERT_EQ(w.size(), 9u);
  EXPECT_EQ(w[7], (FrameRange{210, 329}));
  EXPECT_EQ(w[8], (FrameRange{223, 342}));
}

TEST(CoveringWindows, AShortClipIsOnePart) {
  EXPECT_EQ(covering_windows(3, 4, 1), (std::vector<FrameRange>{{0, 2}}));  // fixed_windows: none
  EXPECT_TRUE(fixed_windows(3, 4, 1).empty());
  EXPECT_EQ(covering_windows(4, 4, 1), (std::vector<FrameRange>{{0, 3}}));
  EXPECT_EQ(covering_windows(1, 120, 30), (std::vector<FrameRange>{{0, 0}}));
  EXPECT_TRUE(covering_windows(0, 4, 1).empty());
}

TEST(CoveringWindows, MatchesAPlainReference) {
  // The reference: windows at 0, hop, 2 hop, ... while they fit, then [frames-length,
  // frames-1] unless the last one already ends there; one part [0, frames-1] for a short clip.
  auto reference = [](std::size_t frames, std::size_t length, std::size_t hop) {
    std::vector<FrameRange> out;
    if (frames == 0) return out;
    if (frames <= length) return std::vector<FrameRange>{{0, static_cast<std::uint32_t>(frames - 1)}};
    for (std::size_t at = 0; at + length <= frames; at += hop)
      out.push_back({static_cast<std::uint32_t>(at), static_cast<std::uint32_t>(at + length - 1)});
    if (out.back().last != frames - 1)
      out.push_back({static_cast<std::uint32_t>(frames - length), static_cast<std::uint32_t>(frames - 1)});
    return out;
  };
  for (std::size_t frames = 0; frames <= 40; ++frames) {
    for (std::size_t length = 1; length <= 9; ++length) {
      for (std::size_t hop = 1; hop <= 11; ++hop) {
        const std::vector<FrameRange> w = covering_windows(frames, length, hop);
        EXPECT_EQ(w, reference(frames, length, hop)) << frames << " " << length << " " << hop;
        if (frames == 0) continue;
        // Every window lies inside the clip and the last one ends on the last frame.
        ASSERT_FALSE(w.empty());
        EXPECT_EQ(w.back().last, frames - 1);
        for (const FrameRange& r : w) EXPECT_LE(r.last, frames - 1);
      }
    }
  }
}

TEST(CoveringWindows, RejectsZeroLengthOrHop) {
  EXPECT_THROW((void)covering_windows(10, 0, 1), std::invalid_argument);
  EXPECT_THROW((void)covering_windows(10, 4, 0), std::invalid_argument);
}

// ---- velocity weights ------------------------------------------------------------------------

// CmuLayout without its velocity_weights member: unit weights for rotations.
struct UnweightedCmu {
  static constexpr std::string_view name = "cmu62-unweighted";
  static constexpr auto dofs = CmuLayout::dofs;
  static constexpr auto channel_dofs = CmuLayout::channel_dofs;
  static constexpr auto channels = CmuLayout::channels;
};
static_assert(SkeletonLayout<UnweightedCmu> && !HasVelocityWeights<UnweightedCmu>);
static_assert(HasVelocityWeights<CmuLayout>);

const Skeleton& sample_skeleton() {
  static const Skeleton s = read_asf(fs::path(DEEPSIG_SAMPLE_DIR) / "cmu" / "asf" / "02.asf");
  return s;
}

TEST(VelocityWeights, FromTheLayoutMember) {
  const LayoutMap<CmuLayout> map(sample_skeleton());
  const VelocityWeights w = velocity_weights(map);
  ASSERT_EQ(w.dofs.size(), w.weights.size());
  // Every channel DOF with a non-zero weight that is a rotation, in channel_dofs order.
  std::vector<std::uint32_t> dofs;
  std::vector<float> weights;
  for (std::size_t k = 0; k < CmuLayout::channel_dofs.size(); ++k) {
    if (!is_rotation(CmuLayout::dofs[CmuLayout::channel_dofs[k]].kind)) continue;
    if (CmuLayout::velocity_weights[k] == 0.0f) continue;
    dofs.push_back(static_cast<std::uint32_t>(map.frame_index(CmuLayout::channel_dofs[k])));
    weights.push_back(CmuLayout::velocity_weights[k]);
  }
  EXPECT_EQ(w.dofs, dofs);
  EXPECT_EQ(w.weights, weights);
  EXPECT_EQ(w.dofs.size(), 34u);  // 37 channel DOFs minus the root translation
  // The root's rotation (frame index 3, 4, 5 in CMU files) is in, its translation is not.
  for (const std::uint32_t d : w.dofs) EXPECT_GE(d, 3u);
}

TEST(VelocityWeights, UnitWeightsWithoutTheMember) {
  const LayoutMap<UnweightedCmu> map(sample_skeleton());
  const VelocityWeights w = velocity_weights(map);
  ASSERT_EQ(w.dofs.size(), 34u);
  for (const float x : w.weights) EXPECT_EQ(x, 1.0f);
  EXPECT_EQ(w.dofs.front(), map.channel_indices(0)[0]);  // lclavicle ry comes first
}

// ---- weighted_speed --------------------------------------------------------------------------

TEST(WeightedSpeed, HandComputedValues) {
  // 3 frames at 10 fps, DOFs: 0 (weight 2), 2 (weight 0.5); DOF 1 is not weighted.
  Motion m(0, 3, 0.1);
  m.push_frame(std::vector<double>{0.0, 100.0, 10.0});
  m.push_frame(std::vector<double>{1.0, -50.0, 14.0});   // |1| * 2 + |4| * 0.5 = 4 deg -> 40 deg/s
  m.push_frame(std::vector<double>{-2.0, 0.0, 14.0});    // |-3| * 2 + 0 = 6 -> 60
  const std::vector<float> s = weighted_speed(m, {{0, 2}, {2.0f, 0.5f}});
  ASSERT_EQ(s.size(), 3u);
  EXPECT_FLOAT_EQ(s[1], 40.0f);
  EXPECT_FLOAT_EQ(s[2], 60.0f);
  EXPECT_FLOAT_EQ(s[0], s[1]);  // frame 0 copies frame 1
}

TEST(WeightedSpeed, WrapsAngleDifferences) {
  Motion m(0, 1, 1.0);
  for (const double v : {179.0, -179.0, 181.0, -540.0, 0.0, 720.5}) m.push_frame(std::vector<double>{v});
  const std::vector<float> s = weighted_speed(m, one_dof_at(0));
  // 179 -> -179: 2; -179 -> 181: 0 (same angle); 181 -> -540: 721 = 1 turn... |-721| mod 360 = 1;
  // -540 -> 0: 540 = 180 (the wrap interval includes 180); 0 -> 720.5: 0.5.
  ASSERT_EQ(s.size(), 6u);
  EXPECT_FLOAT_EQ(s[1], 2.0f);
  EXPECT_FLOAT_EQ(s[2], 0.0f);
  EXPECT_FLOAT_EQ(s[3], 1.0f);
  EXPECT_FLOAT_EQ(s[4], 180.0f);
  EXPECT_FLOAT_EQ(s[5], 0.5f);
}

TEST(WeightedSpeed, ShortMotionsAndBadArguments) {
  EXPECT_TRUE(weighted_speed(Motion(0, 2, 0.01), {{1}, {1.0f}}).empty());
  EXPECT_EQ(weighted_speed(Motion(1, 2, 0.01), {{1}, {1.0f}}), std::vector<float>{0.0f});
  EXPECT_THROW((void)weighted_speed(Motion(5, 2, 0.01), {{2}, {1.0f}}), std::invalid_argument);
  EXPECT_THROW((void)weighted_speed(Motion(5, 2, 0.01), {{1}, {}}), std::invalid_argument);
  EXPECT_THROW((void)weighted_speed(Motion(5, 2, 0.0), {{1}, {1.0f}}), std::invalid_argument);
}

// ---- auto_segments on synthetic strokes ------------------------------------------------------

const std::vector<double> kStrokes{1.0, 1.25, 0.75, 1.5, 1.0};  // junctions at 1, 2.25, 3, 4.5 s

TEST(AutoSegments, CutsAtThePauses) {
  const Motion m = strokes(kStrokes, 120.0);
  const std::vector<FrameRange> segs = auto_segments(m, one_dof());
  ASSERT_EQ(segs.size(), 5u);
  const std::vector<double> expected{0.0, 1.0, 2.25, 3.0, 4.5};
  for (std::size_t k = 0; k < segs.size(); ++k) {
    // Within 4 frames: the speed is a backward difference (half a frame late) and smoothing
    // moves a minimum between strokes of different tempo towards the slower one.
    EXPECT_NEAR(static_cast<double>(segs[k].first) / 120.0, expected[k], 4.0 / 120.0) << k;
    if (k > 0) {
      EXPECT_EQ(segs[k].first, segs[k - 1].last + 1);  // a tiling: nothing was dropped
    }
  }
  EXPECT_EQ(segs.back().last, m.frames() - 1);
}

TEST(AutoSegments, AngleWrappingDoesNotCreateCuts) {
  // The same strokes around +-180 degrees, wrapped: the cuts must not move.
  const Motion plain = strokes(kStrokes, 120.0);
  const Motion wrapped = strokes(kStrokes, 120.0, 170.0, true);
  EXPECT_EQ(auto_segments(wrapped, one_dof()), auto_segments(plain, one_dof()));
}

TEST(AutoSegments, DiscardsShortSegmentsWithoutMerging) {
  // Junctions at 1.0 s and 1.1 s: the 12-frame piece between them is below 20 frames.
  const Motion m = strokes({1.0, 0.1, 1.0}, 120.0);
  AutoSegmentOptions o;
  o.smoothing_seconds = 0.0;
  o.min_gap_seconds = 0.05;
  const std::vector<FrameRange> segs = auto_segments(m, one_dof(), o);
  // The cuts land on the junctions (frames 120 and 132) or one frame after (the speed is a
  // backward difference).
  ASSERT_EQ(segs.size(), 2u);
  EXPECT_EQ(segs[0].first, 0u);
  EXPECT_GE(segs[0].last + 1, 120u);
  EXPECT_LE(segs[0].last + 1, 121u);
  EXPECT_GE(segs[1].first, 132u);
  EXPECT_LE(segs[1].first, 133u);
  EXPECT_EQ(segs[1].last, m.frames() - 1);
  // With a lower minimum the short piece is kept, and the three tile the clip: so the gap
  // above is the discarded piece, not merged into a neighbour.
  o.min_seconds = 0.05;
  const std::vector<FrameRange> all = auto_segments(m, one_dof(), o);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0], segs[0]);
  EXPECT_EQ(all[1], (FrameRange{segs[0].last + 1, segs[1].first - 1}));
  EXPECT_EQ(all[2], segs[1]);
  EXPECT_LT(all[1].frames(), 20u);
}

TEST(AutoSegments, ThresholdRejectsShallowMinima) {
  // A slow half (100) with two deep minima (0) and a fast half (300) with a shallow minimum
  // (250): the median is (100 + 250) / 2 = 175, so the shallow minimum is above threshold 1.
  std::vector<float> speed(600, 100.0f);
  for (std::size_t i = 300; i < 600; ++i) speed[i] = 300.0f;
  auto dip = [&](std::size_t at, float depth) {
    const float base = speed[at];
    for (std::size_t i = at - 29; i < at + 30; ++i) {
      const double d = std::fabs(static_cast<double>(i) - static_cast<double>(at));
      speed[i] = static_cast<float>(depth + (base - depth) * d / 30.0);
    }
  };
  dip(100, 0.0f);
  dip(200, 0.0f);
  dip(450, 250.0f);
  AutoSegmentOptions o;
  o.smoothing_seconds = 0.0;
  EXPECT_EQ(speed_boundaries(speed, 120.0, o), (std::vector<std::uint32_t>{100, 200}));
  o.threshold = 2.0;
  EXPECT_EQ(speed_boundaries(speed, 120.0, o), (std::vector<std::uint32_t>{100, 200, 450}));
  o.threshold = 0.0;  // nothing is below 0
  EXPECT_TRUE(speed_boundaries(speed, 120.0, o).empty());
}

TEST(AutoSegments, MinGapKeepsOneCutPerPause) {
  // A flat pause of 40 frames at 0 gives one cut, at its first frame.
  std::vector<float> speed(400, 100.0f);
  for (std::size_t i = 180; i < 220; ++i) speed[i] = 0.0f;
  AutoSegmentOptions o;
  o.smoothing_seconds = 0.0;
  EXPECT_EQ(speed_boundaries(speed, 120.0, o), (std::vector<std::uint32_t>{180}));
  // Two minima 30 frames apart (0.25 s) under a 0.5 s gap: only the deeper one.
  std::vector<float> two(400, 100.0f);
  two[180] = 10.0f;
  two[210] = 5.0f;
  EXPECT_EQ(speed_boundaries(two, 120.0, o), (std::vector<std::uint32_t>{210}));
  o.min_gap_seconds = 0.1;
  EXPECT_EQ(speed_boundaries(two, 120.0, o), (std::vector<std::uint32_t>{180, 210}));
}

TEST(AutoSegments, SameCutsInSecondsAtHalfTheFrameRate) {
  const Motion m120 = strokes(kStrokes, 120.0);
  const Motion m60 = subsample2(m120);
  ASSERT_DOUBLE_EQ(m60.fps(), 60.0);
  const std::vector<double> a = starts_in_seconds(auto_segments(m120, one_dof()), 120.0);
  const std::vector<double> b = starts_in_seconds(auto_segments(m60, one_dof()), 60.0);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_NEAR(a[k], b[k], 1.5 / 60.0) << k;
}

TEST(AutoSegments, SameCutsInSecondsAtHalfTheFrameRateOnARealClip) {
  // 14_14 (stretching exercises, 4653 frames at 120 fps) from the repo's sample data, with
  // CmuLayout's weights. The speed of the subsampled clip is a coarser estimate, so minima
  // near the threshold can come and go; most cuts must agree within 3 frames of 60 fps.
  const Skeleton s = read_asf(fs::path(DEEPSIG_SAMPLE_DIR) / "cmu" / "asf" / "14.asf");
  const Motion m120 = read_amc(fs::path(DEEPSIG_SAMPLE_DIR) / "cmu" / "amc" / "14_14.amc", s);
  const Motion m60 = subsample2(m120);
  const VelocityWeights w = velocity_weights(LayoutMap<CmuLayout>(s));
  const std::vector<double> a = starts_in_seconds(auto_segments(m120, w), 120.0);
  const std::vector<double> b = starts_in_seconds(auto_segments(m60, w), 60.0);
  ASSERT_GE(a.size(), 15u);
  auto matched = [](const std::vector<double>& x, const std::vector<double>& y) {
    std::size_t n = 0;
    for (const double t : x) {
      for (const double u : y) {
        if (std::fabs(t - u) <= 3.0 / 60.0) {
          ++n;
          break;
        }
      }
    }
    return static_cast<double>(n) / static_cast<double>(x.size());
  };
  EXPECT_GE(matched(a, b), 0.9);
  EXPECT_GE(matched(b, a), 0.9);
  EXPECT_NEAR(static_cast<double>(a.size()), static_cast<double>(b.size()), 0.1 * static_cast<double>(a.size()));
}

TEST(AutoSegments, DeterministicAndEqualToItsParts) {
  const Motion m = strokes(kStrokes, 120.0);
  const std::vector<FrameRange> a = auto_segments(m, one_dof());
  EXPECT_EQ(auto_segments(m, one_dof()), a);
  const std::vector<std::uint32_t> cuts = speed_boundaries(weighted_speed(m, one_dof()), 120.0);
  EXPECT_EQ(segments_from_boundaries(m.frames(), cuts, 20), a);
}

TEST(AutoSegments, InvariantsOnNoise) {
  std::mt19937 rng(7);
  std::normal_distribution<double> step(0.0, 2.0);
  for (const std::size_t frames : {0u, 1u, 2u, 3u, 19u, 20u, 21u, 500u, 5000u}) {
    Motion m(frames, 2, 1.0 / 120.0);
    for (std::size_t f = 1; f < frames; ++f) m(f, 1) = m(f - 1, 1) + step(rng);
    for (const double gap : {0.0, 0.1, 0.5}) {
      AutoSegmentOptions o;
      o.min_gap_seconds = gap;
      const std::vector<FrameRange> segs = auto_segments(m, one_dof(), o);
      expect_valid_segments(segs, frames, 20);
      if (frames < 20) {
        EXPECT_TRUE(segs.empty()) << frames;
      }
    }
  }
}

TEST(AutoSegments, AStillClipIsOneSegment) {
  const Motion m(300, 2, 1.0 / 120.0);
  EXPECT_EQ(auto_segments(m, one_dof()), (std::vector<FrameRange>{{0, 299}}));
}

TEST(AutoSegments, RejectsBadOptions) {
  const Motion m = strokes(kStrokes, 120.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  AutoSegmentOptions o;
  o.smoothing_seconds = -1.0;
  EXPECT_THROW((void)auto_segments(m, one_dof(), o), std::invalid_argument);
  o = {};
  o.threshold = nan;
  EXPECT_THROW((void)auto_segments(m, one_dof(), o), std::invalid_argument);
  o = {};
  o.min_gap_seconds = std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)auto_segments(m, one_dof(), o), std::invalid_argument);
  o = {};
  o.min_seconds = -0.5;
  EXPECT_THROW((void)auto_segments(m, one_dof(), o), std::invalid_argument);
  o = {};
  o.threshold = std::numeric_limits<double>::infinity();  // allowed: every minimum
  EXPECT_NO_THROW((void)auto_segments(m, one_dof(), o));
  EXPECT_THROW((void)speed_boundaries({1.0f, 0.0f, 1.0f}, 0.0), std::invalid_argument);
}

TEST(SegmentsFromBoundaries, TilesAndIgnoresBadCuts) {
  EXPECT_EQ(segments_from_boundaries(100, {30, 60}, 1), (std::vector<FrameRange>{{0, 29}, {30, 59}, {60, 99}}));
  EXPECT_EQ(segments_from_boundaries(100, {0, 30, 30, 20, 100, 250}, 1), (std::vector<FrameRange>{{0, 29}, {30, 99}}));
  EXPECT_EQ(segments_from_boundaries(100, {10, 90}, 20), (std::vector<FrameRange>{{10, 89}}));
  EXPECT_EQ(segments_from_boundaries(5, {}, 0), (std::vector<FrameRange>{{0, 4}}));
  EXPECT_TRUE(segments_from_boundaries(0, {}, 1).empty());
}

}  // namespace
