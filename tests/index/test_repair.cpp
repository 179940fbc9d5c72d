// Tests for index/repair.hpp on a real CMU clip: pieces that cover the clip, a donor that is the
// clip itself restoring the channel exactly (borders included), a time-warped donor aligned by
// DTW, averaging of donors the short way round the circle, no jumps at borders, root DOFs left
// alone, donor search with and without the denoiser, and bad arguments.
#include "deepsig/index/repair.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "deepsig/io/amc.hpp"
#include "deepsig/io/asf.hpp"
#include "deepsig/io/bvh.hpp"
#include "deepsig/io/layout_file.hpp"
#include "deepsig/motion/cmu_layout.hpp"
#include "io/dummy_root.hpp"

using namespace deepsig;
namespace fs = std::filesystem;

namespace {

struct Sample {
  Skeleton skeleton;
  Motion motion;
  LayoutSpec spec;
  std::unique_ptr<BoundLayout> bound;
};

const Sample& sample() {
  static const Sample s = [] {
    Sample x;
    x.skeleton = read_asf(fs::path(DEEPSIG_SAMPLE_DIR) / "cmu" / "asf" / "02.asf");
    x.motion = read_amc(fs::path(DEEPSIG_SAMPLE_DIR) / "cmu" / "amc" / "02_01.amc", x.skeleton);
    x.spec = make_layout_spec<CmuLayout>();
    x.bound = std::make_unique<BoundLayout>(x.spec, x.skeleton, false);
    return x;
  }();
  return s;
}

constexpr std::size_t kLeftArm = 0, kTorso = 4;

// The channel's DOFs that repair fills (not the root's).
std::vector<std::uint32_t> filled_columns(std::size_t channel) {
  std::vector<std::uint32_t> cols;
  for (const std::uint32_t d : sample().bound->channel_dofs(channel))
    if (sample().skeleton.dof_joint(d) != sample().bound->root_joint()) cols.push_back(d);
  return cols;
}

Motion without_channel(const Motion& m, std::size_t channel) {
  Motion out = m;
  for (std::size_t f = 0; f < out.frames(); ++f)
    for (const std::uint32_t d : filled_columns(channel)) out(f, d) = 0.0;
  return out;
}

double angle_error(double a, double b) {
  double d = std::fmod(a - b + 180.0, 360.0);
  if (d < 0.0) d += 360.0;
  return std::abs(d - 180.0);
}

std::vector<std::vector<Donor>> single(const std::vector<FrameRange>& ranges, std::uint32_t clip = 0) {
  std::vector<std::vector<Donor>> d;
  for (const FrameRange& r : ranges) d.push_back({Donor{0, clip, r, 0.0}});
  return d;
}

TEST(CoverFrames, ClosesGapsSortsAndCoversEveryFrame) {
  const std::vector<FrameRange> cuts{{50, 80}, {10, 30}, {50, 60}, {90, 99}, {500, 600}};
  const auto pieces = cover_frames(cuts, 100);
  const std::vector<FrameRange> want{{0, 9}, {10, 49}, {50, 89}, {90, 99}};
  EXPECT_EQ(pieces, want);
  EXPECT_EQ(cover_frames({}, 7), (std::vector<FrameRange>{{0, 6}}));
  EXPECT_TRUE(cover_frames(cuts, 0).empty());
  EXPECT_EQ(cover_frames(std::vector<FrameRange>{{0, 3}}, 1), (std::vector<FrameRange>{{0, 0}}));
}

TEST(TransplantChannel, TheClipAsItsOwnDonorRestoresTheChannelExactly) {
  const Sample& s = sample();
  const auto pieces = cover_frames(std::vector<FrameRange>{{0, 99}, {100, 219}, {220, 299}}, s.motion.frames());
  Motion broken = without_channel(s.motion, kLeftArm);
  transplant_channel(broken, *s.bound, s.skeleton, kLeftArm, pieces, single(pieces),
                     [&](std::uint32_t) { return DonorClip{&s.motion, s.bound.get(), &s.skeleton}; });
  // Every value back, at the borders too (each donor continues in the same clip, so the
  // crossfade mixes equal values), and nothing else touched.
  for (std::size_t f = 0; f < s.motion.frames(); ++f)
    for (std::size_t d = 0; d < s.motion.dofs(); ++d) ASSERT_NEAR(broken(f, d), s.motion(f, d), 1e-9) << f << " " << d;
}

TEST(TransplantChannel, AlignsATimeWarpedDonor) {
  const Sample& s = sample();
  // The donor plays frames 0..299 at half speed after frame 100 (a pause-like stretch).
  Motion donor(0, s.motion.dofs(), s.motion.frame_time());
  for (std::size_t f = 0; f < 100; ++f) donor.push_frame(s.motion.frame(f));
  for (std::size_t f = 200; f < 400; ++f) donor.push_frame(s.motion.frame(100 + f / 2 - 100));
  const std::vector<std::vector<Donor>> donors{{Donor{0, 0, {0, 299}, 0.0}}};
  const auto run = [&]() {
    Motion broken = without_channel(s.motion, kLeftArm);
    TransplantOptions o;
    o.blend_frames = 0;
    transplant_channel(broken, *s.bound, s.skeleton, kLeftArm,
                       std::vector<FrameRange>{{0, 199}}, donors,
                       [&](std::uint32_t) { return DonorClip{&donor, s.bound.get(), &s.skeleton}; }, o);
    double err = 0.0;
    std::size_t n = 0;
    for (std::size_t f = 0; f < 200; ++f)
      for (const std::uint32_t d : filled_columns(kLeftArm)) {
        err += angle_error(broken(f, d), s.motion(f, d));
        ++n;
      }
    return err / static_cast<double>(n);
  };
  // DTW on the healthy channels finds the warp, so the arm comes back nearly exactly; a linear
  // stretch of the donor (what no alignment gives) is off where the speed changes.
  const double aligned = run();
  EXPECT_LT(aligned, 0.5);
  double stretched = 0.0;
  std::size_t n = 0;
  for (std::size_t f = 0; f < 200; ++f)
    for (const std::uint32_t d : filled_columns(kLeftArm)) {
      stretched += angle_error(donor(f * 299 / 199, d), s.motion(f, d));
      ++n;
    }
  EXPECT_GT(stretched / static_cast<double>(n), 4.0 * aligned + 0.5);
}

TEST(TransplantChannel, AveragesDonorsTheShortWayRound) {
  const Sample& s = sample();
  Motion a = s.motion, b = s.motion;
  const std::uint32_t dof = filled_columns(kLeftArm)[0];
  for (std::size_t f = 0; f < a.frames(); ++f) {
    a(f, dof) = 170.0;
    b(f, dof) = -170.0;
  }
  const std::vector<FrameRange> pieces{{0, static_cast<std::uint32_t>(s.motion.frames() - 1)}};
  const std::vector<std::vector<Donor>> donors{{Donor{0, 0, pieces[0], 0.0}, Donor{1, 1, pieces[0], 0.0}}};
  Motion broken = without_channel(s.motion, kLeftArm);
  transplant_channel(broken, *s.bound, s.skeleton, kLeftArm, pieces, donors, [&](std::uint32_t c) {
    return DonorClip{c == 0 ? &a : &b, s.bound.get(), &s.skeleton};
  });
  for (std::size_t f = 0; f < broken.frames(); f += 17) EXPECT_NEAR(angle_error(broken(f, dof), 180.0), 0.0, 1e-9) << f;
  // The other DOFs are the mean of two equal donors: the original.
  const std::uint32_t other = filled_columns(kLeftArm)[1];
  for (std::size_t f = 0; f < broken.frames(); f += 17) EXPECT_NEAR(broken(f, other), s.motion(f, other), 1e-9);
}

TEST(TransplantChannel, CrossfadesBordersInsteadOfJumping) {
  const Sample& s = sample();
  // Piece 1's donor is the clip with the arm turned 30 degrees further: the donors disagree by
  // 30 degrees at the border.
  Motion turned = s.motion;
  for (std::size_t f = 0; f < turned.frames(); ++f)
    for (const std::uint32_t d : filled_columns(kLeftArm)) turned(f, d) += 30.0;
  const std::vector<FrameRange> pieces{{0, 99}, {100, 199}};
  const std::vector<std::vector<Donor>> donors{{Donor{0, 0, {0, 99}, 0.0}}, {Donor{1, 1, {100, 199}, 0.0}}};
  const auto largest_step = [&](std::size_t blend) {
    Motion broken = without_channel(s.motion, kLeftArm);
    TransplantOptions o;
    o.blend_frames = blend;
    o.band = 10;
    transplant_channel(broken, *s.bound, s.skeleton, kLeftArm, pieces, donors, [&](std::uint32_t c) {
      return DonorClip{c == 0 ? &s.motion : &turned, s.bound.get(), &s.skeleton};
    }, o);
    double step = 0.0;
    for (std::size_t f = 90; f < 110; ++f)
      for (const std::uint32_t d : filled_columns(kLeftArm)) step = std::max(step, angle_error(broken(f + 1, d), broken(f, d)));
    return step;
  };
  // The clip's own steps there are at most about 2 degrees per frame.
  const double hard = largest_step(0), soft = largest_step(24);
  EXPECT_GT(hard, 25.0);
  EXPECT_LT(soft, 5.0);
}

TEST(TransplantChannel, LeavesTheRootAndOtherChannelsAlone) {
  const Sample& s = sample();
  Motion target = s.motion;
  for (std::size_t f = 0; f < target.frames(); ++f)
    for (std::size_t d = 0; d < 6; ++d) target(f, d) += 1000.0;  // the root's DOFs, distinctive
  Motion donor = s.motion;
  for (std::size_t f = 0; f < donor.frames(); ++f)
    for (std::size_t d = 0; d < donor.dofs(); ++d) donor(f, d) += 5.0;
  const std::vector<FrameRange> pieces{{0, static_cast<std::uint32_t>(target.frames() - 1)}};
  Motion out = target;
  transplant_channel(out, *s.bound, s.skeleton, kTorso, pieces, single(pieces),
                     [&](std::uint32_t) { return DonorClip{&donor, s.bound.get(), &s.skeleton}; });
  const auto torso = filled_columns(kTorso);
  for (std::size_t f = 0; f < out.frames(); f += 13) {
    for (std::size_t d = 0; d < out.dofs(); ++d) {
      const bool filled = std::find(torso.begin(), torso.end(), d) != torso.end();
      if (filled) {
        EXPECT_NEAR(angle_error(out(f, d), donor(f, d)), 0.0, 1e-6) << f << " " << d;
      } else {
        EXPECT_EQ(out(f, d), target(f, d)) << f << " " << d;  // the root among them
      }
    }
  }
}

// A rig with a motionless dummy root above the real one (Bandai-Namco's joint_Root above Hips):
// the root a repair keeps is the layout's (Hips, the joint of its first translation DOF), not
// skeleton joint 0. Repairing the torso used to copy the donor's Hips position and heading,
// moving the repaired clip to where the donor stood.
TEST(TransplantChannel, KeepsTheLayoutsRootBelowADummyRoot) {
  const Clip plain = read_bvh(fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/bvh/01_01.bvh");
  const std::string wrapped = deepsig_test::with_dummy_root(write_bvh(plain.skeleton, plain.motion));
  const Clip clip = parse_bvh(wrapped, "dummy.bvh");
  const LayoutSpec spec = parse_layout(
      "layout dummy\nchannel left_arm\n  rotations LeftArm LeftForeArm LeftHand\n"
      "channel torso\n  positions Hips\n  rotations Hips Spine\n",
      "dummy.layout");
  const BoundLayout bound(spec, clip.skeleton, false), plain_bound(spec, plain.skeleton, false);
  ASSERT_EQ(clip.skeleton.joint(1).name, "Hips");
  EXPECT_EQ(bound.root_joint(), 1u);
  EXPECT_EQ(plain_bound.root_joint(), 0u);
  const Joint& hips = clip.skeleton.joint(1);
  Motion donor = clip.motion;
  for (std::size_t f = 0; f < donor.frames(); ++f) {
    for (std::size_t d = 0; d < donor.dofs(); ++d) donor(f, d) += 5.0;
    for (std::size_t k = 0; k < 3; ++k) donor(f, hips.first_dof + k) += 1000.0;  // the donor stood elsewhere
  }
  const std::vector<FrameRange> pieces{{0, static_cast<std::uint32_t>(clip.motion.frames() - 1)}};
  Motion out = clip.motion;
  transplant_channel(out, bound, clip.skeleton, 1, pieces, single(pieces),
                     [&](std::uint32_t) { return DonorClip{&donor, &bound, &clip.skeleton}; });
  const std::size_t spine = clip.skeleton.joint(*clip.skeleton.find_joint("Spine")).first_dof;
  for (std::size_t f = 0; f < out.frames(); f += 17) {
    for (std::size_t k = 0; k < hips.dof_count; ++k) {
      EXPECT_EQ(out(f, hips.first_dof + k), clip.motion(f, hips.first_dof + k)) << "frame " << f << " Hips DOF " << k;
    }
    // The Spine is the donor's (5 degrees off the clip's; the warping path's smoothing moves the
    // last frames by a fraction of a degree).
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_NEAR(angle_error(out(f, spine + k), donor(f, spine + k)), 0.0, 0.5) << "frame " << f << " Spine DOF " << k;
    }
  }
}

TEST(TransplantChannel, RejectsBadArguments) {
  const Sample& s = sample();
  Motion m = s.motion;
  const auto lookup = [&](std::uint32_t) { return DonorClip{&s.motion, s.bound.get(), &s.skeleton}; };
  const std::vector<FrameRange> pieces{{0, 9}};
  EXPECT_THROW(transplant_channel(m, *s.bound, s.skeleton, 0, pieces, single({{0, 9}, {10, 19}}), lookup), shape_error);
  EXPECT_THROW(transplant_channel(m, *s.bound, s.skeleton, 9, pieces, single(pieces), lookup), shape_error);
  const std::vector<FrameRange> outside{{0, static_cast<std::uint32_t>(m.frames())}};
  EXPECT_THROW(transplant_channel(m, *s.bound, s.skeleton, 0, outside, single(pieces), lookup), shape_error);
  EXPECT_THROW(transplant_channel(m, *s.bound, s.skeleton, 0, pieces, single(outside), lookup), shape_error);
  const std::vector<std::vector<Donor>> none(1);
  EXPECT_THROW(transplant_channel(m, *s.bound, s.skeleton, 0, pieces, none, lookup), shape_error);
  EXPECT_THROW(transplant_channel(m, *s.bound, s.skeleton, 0, pieces, single(pieces),
                                  [](std::uint32_t) { return DonorClip{}; }),
               error);
  // Nothing was changed by the failed calls.
  for (std::size_t f = 0; f < m.frames(); f += 50)
    for (std::size_t d = 0; d < m.dofs(); ++d) EXPECT_EQ(m(f, d), s.motion(f, d));
}

// ---- find_donors ---------------------------------------------------------------------------

MotionDatabase random_database(std::size_t n, std::mt19937& rng, std::vector<std::uint32_t>& words) {
  MotionDatabase db(5, 32, {"a", "b", "c", "d", "e"});
  words.resize(n * 5);
  for (auto& w : words) w = static_cast<std::uint32_t>(rng());
  std::vector<FrameRange> ranges;
  for (std::size_t i = 0; i < n; ++i) ranges.push_back({static_cast<std::uint32_t>(i * 10), static_cast<std::uint32_t>(i * 10 + 9)});
  (void)db.add_clip(ClipInfo{"clip", 120.0, static_cast<std::uint32_t>(n * 10)}, ranges, words);
  return db;
}

TEST(RerankDonors, PutsTheDonorWhoseHealthyChannelsFitFirst) {
  const Sample& s = sample();
  // Candidates for the piece at frames 100-199, in the search's order: other frames of the same
  // clip, then the piece itself (a perfect fit on the healthy channels, whatever its left arm).
  const std::vector<FrameRange> pieces{{100, 199}};
  std::vector<std::vector<Donor>> donors{{Donor{0, 0, {0, 99}, 1.0}, Donor{1, 0, {200, 299}, 2.0},
                                          Donor{2, 0, {100, 199}, 3.0}, Donor{3, 0, {150, 249}, 4.0}}};
  const Motion broken = without_channel(s.motion, kLeftArm);
  rerank_donors(broken, *s.bound, s.skeleton, kLeftArm, pieces, donors,
                [&](std::uint32_t) { return DonorClip{&s.motion, s.bound.get(), &s.skeleton}; }, 2);
  ASSERT_EQ(donors.size(), 1u);
  ASSERT_EQ(donors[0].size(), 2u) << "keep 2";
  EXPECT_EQ(donors[0][0].segment, 2u) << "the piece itself fits best";
  EXPECT_NE(donors[0][1].segment, 2u);
  // Keeping more than there are keeps them all; no pieces is an error of shape.
  std::vector<std::vector<Donor>> one{{Donor{0, 0, {0, 99}, 1.0}}};
  rerank_donors(broken, *s.bound, s.skeleton, kLeftArm, pieces, one,
                [&](std::uint32_t) { return DonorClip{&s.motion, s.bound.get(), &s.skeleton}; }, 5);
  EXPECT_EQ(one[0].size(), 1u);
  EXPECT_THROW(rerank_donors(broken, *s.bound, s.skeleton, kLeftArm, {}, one,
                             [&](std::uint32_t) { return DonorClip{&s.motion, s.bound.get(), &s.skeleton}; }, 1),
               shape_error);
  std::vector<std::vector<Donor>> outside{{Donor{0, 0, {0, 100000}, 1.0}}};
  EXPECT_THROW(rerank_donors(broken, *s.bound, s.skeleton, kLeftArm, pieces, outside,
                             [&](std::uint32_t) { return DonorClip{&s.motion, s.bound.get(), &s.skeleton}; }, 1),
               shape_error);
}

TEST(FindDonors, MaskedSearchIgnoresTheBadChannelAndHonoursTheFilter) {
  std::mt19937 rng(3);
  std::vector<std::uint32_t> words;
  const MotionDatabase db = random_database(200, rng, words);
  std::vector<std::uint32_t> q(words.begin() + 37 * 5, words.begin() + 38 * 5);
  q[2] = ~q[2];  // channel 2 is garbage
  const auto d = find_donors(db, q, 2, nullptr);
  ASSERT_EQ(d.size(), 1u);
  ASSERT_EQ(d[0].size(), 1u);
  EXPECT_EQ(d[0][0].segment, 37u);
  EXPECT_EQ(d[0][0].distance, 0.0);
  EXPECT_EQ(d[0][0].range, (FrameRange{370, 379}));
  // Without the mask the garbage would count: segment 37 is 32 bits away on channel 2.
  const auto filtered = find_donors(db, q, 2, nullptr, {}, [](std::uint32_t s) { return s != 37; });
  EXPECT_NE(filtered[0][0].segment, 37u);
  DonorOptions three;
  three.count = 3;
  const auto d3 = find_donors(db, q, 2, nullptr, three);
  ASSERT_EQ(d3[0].size(), 3u);
  EXPECT_EQ(d3[0][0].segment, 37u);
  EXPECT_LE(d3[0][1].distance, d3[0][2].distance);
  // A filter that rejects nearly everything still finds the few it allows (the search widens).
  const auto rare = find_donors(db, q, 2, nullptr, three, [](std::uint32_t s) { return s == 5 || s == 150; });
  ASSERT_EQ(rare[0].size(), 2u);
  EXPECT_THROW((void)find_donors(db, q, 2, nullptr, {}, [](std::uint32_t) { return false; }), error);
  EXPECT_THROW((void)find_donors(db, q, 5, nullptr), shape_error);
  EXPECT_THROW((void)find_donors(db, std::span<const std::uint32_t>(q.data(), 4), 2, nullptr), shape_error);
  const SignatureDenoiser wrong(4, 32, 8);
  EXPECT_THROW((void)find_donors(db, q, 2, &wrong), shape_error);
}

TEST(FindDonors, TheDenoiserCompletesTheQuery) {
  // Class-structured signatures (as in test_denoiser.cpp): the class's codes plus 3% noise.
  std::mt19937 rng(11);
  std::array<std::array<std::uint32_t, 5>, 6> codes{};
  for (auto& c : codes)
    for (auto& w : c) w = static_cast<std::uint32_t>(rng());
  const auto draw = [&](std::size_t cls) {
    std::vector<std::uint32_t> s(5);
    for (std::size_t c = 0; c < 5; ++c) {
      s[c] = codes[cls][c];
      for (int b = 0; b < 32; ++b)
        if (rng() % 100 < 3) s[c] ^= 1u << b;
    }
    return s;
  };
  MotionDatabase db(5, 32, {"a", "b", "c", "d", "e"});
  std::vector<std::uint32_t> words, labels;
  for (std::size_t i = 0; i < 600; ++i) {
    const auto s = draw(i % 6);
    words.insert(words.end(), s.begin(), s.end());
    labels.push_back(static_cast<std::uint32_t>(i % 6));
  }
  std::vector<FrameRange> ranges;
  for (std::uint32_t i = 0; i < 600; ++i) ranges.push_back({i, i});
  (void)db.add_clip(ClipInfo{"clip", 120.0, 600}, ranges, words);
  SignatureDenoiser den(5, 32, 32);
  DenoiserTrainOptions o;
  o.epochs = 30;
  den.train(words, o);
  std::size_t right = 0;
  std::vector<std::uint32_t> queries;
  std::vector<std::size_t> want;
  for (std::size_t i = 0; i < 60; ++i) {
    auto q = draw(i % 6);
    q[0] = static_cast<std::uint32_t>(rng());  // the bad channel
    queries.insert(queries.end(), q.begin(), q.end());
    want.push_back(i % 6);
  }
  const auto donors = find_donors(db, queries, 0, &den);
  for (std::size_t i = 0; i < want.size(); ++i) right += labels[donors[i][0].segment] == want[i] ? 1 : 0;
  EXPECT_GE(right, 57u);
  // The completed query is what was searched: its distance includes the filled channel, so it
  // is at least the masked distance; the fill-in is the class's code, so the filled channel
  // adds only a few bits (a channel left at zero would add about 16).
  const auto masked = find_donors(db, queries, 0, nullptr);
  double filled_bits = 0.0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_GE(donors[i][0].distance, masked[i][0].distance);
    filled_bits += donors[i][0].distance - masked[i][0].distance;
  }
  filled_bits /= static_cast<double>(want.size());
  EXPECT_GT(filled_bits, 0.0);
  EXPECT_LT(filled_bits, 4.0);
}

}  // namespace
