// Tests for index/match.hpp: match_clips against a brute force (every clip, every run of its
// segments, full DTW), a planted run found exactly with its segment ids and path, whole-clip mode
// against dtw, channel masks and weights changing the ranking as eq. 5 says, the excluded clip,
// ranking ties by clip id, and bad arguments.
#include "deepsig/index/match.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

using namespace deepsig;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const std::vector<std::string> kNames{"a", "b", "c", "d", "e"};

std::vector<std::uint32_t> random_words(std::size_t n, std::mt19937& rng) {
  std::vector<std::uint32_t> w(n * 5);
  for (auto& x : w) x = static_cast<std::uint32_t>(rng());
  return w;
}

void add(MotionDatabase& db, const std::vector<std::uint32_t>& words) {
  const std::size_t n = words.size() / 5;
  std::vector<FrameRange> ranges;
  for (std::size_t i = 0; i < n; ++i) ranges.push_back(FrameRange{static_cast<std::uint32_t>(i * 10), static_cast<std::uint32_t>(i * 10 + 9)});
  (void)db.add_clip(ClipInfo{"clip" + std::to_string(db.clip_count()), 120.0, static_cast<std::uint32_t>(n * 10)}, ranges, words);
}

double hamming(const std::vector<std::uint32_t>& a, std::size_t i, const std::vector<std::uint32_t>& b, std::size_t j,
               const std::vector<double>& w) {
  double d = 0.0;
  for (std::size_t c = 0; c < 5; ++c) d += w[c] * std::popcount(a[i * 5 + c] ^ b[j * 5 + c]);
  return d;
}

TEST(MatchClips, SubsequenceMatchesTheBruteForceOverEveryRun) {
  std::mt19937 rng(5);
  MotionDatabase db(5, 32, kNames);
  std::vector<std::vector<std::uint32_t>> clips;
  for (int c = 0; c < 12; ++c) {
    clips.push_back(random_words(3 + static_cast<std::size_t>(c % 4) * 3, rng));
    add(db, clips.back());
  }
  const std::vector<std::uint32_t> q = random_words(4, rng);
  const std::vector<double> ones(5, 1.0);
  // Brute force: min over runs [b, e] of the full DTW of the query against the run.
  std::vector<std::pair<double, std::uint32_t>> ref;
  for (std::size_t c = 0; c < clips.size(); ++c) {
    const std::size_t m = clips[c].size() / 5;
    double best = kInf;
    for (std::size_t b = 0; b < m; ++b)
      for (std::size_t e = b; e < m; ++e)
        best = (std::min)(best, dtw(4, e - b + 1, [&](std::size_t i, std::size_t j) { return hamming(q, i, clips[c], b + j, ones); }).cost);
    ref.emplace_back(best, static_cast<std::uint32_t>(c));
  }
  std::sort(ref.begin(), ref.end());
  MatchOptions o;
  o.k = 5;
  const std::vector<ClipMatch> r = match_clips(db, q, o);
  ASSERT_EQ(r.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(r[i].clip, ref[i].second) << i;
    EXPECT_DOUBLE_EQ(r[i].cost, ref[i].first) << i;
    // The path's pairs sum to the cost and stay inside the clip.
    const auto [first, count] = db.clip_segments(r[i].clip);
    double sum = 0.0;
    for (const auto& [qi, id] : r[i].pairs) {
      EXPECT_GE(id, first);
      EXPECT_LT(id, first + count);
      sum += hamming(q, qi, clips[r[i].clip], id - first, ones);
    }
    EXPECT_DOUBLE_EQ(sum, r[i].cost);
    EXPECT_EQ(r[i].pairs.front().first, 0u);
    EXPECT_EQ(r[i].pairs.back().first, 3u);
    EXPECT_EQ(r[i].first_segment, r[i].pairs.front().second);
    EXPECT_EQ(r[i].last_segment, r[i].pairs.back().second);
  }
}

TEST(MatchClips, FindsAPlantedRunAndHonoursTheExcludedClip) {
  std::mt19937 rng(9);
  MotionDatabase db(5, 32, kNames);
  for (int c = 0; c < 6; ++c) add(db, random_words(10, rng));
  // Clip 6 carries the query as its segments 3..6; the query is those four signatures.
  std::vector<std::uint32_t> host = random_words(10, rng);
  const std::vector<std::uint32_t> q(host.begin() + 15, host.begin() + 35);
  add(db, host);
  const auto [first, count] = db.clip_segments(6);
  ASSERT_EQ(count, 10u);
  const std::vector<ClipMatch> r = match_clips(db, q);
  ASSERT_FALSE(r.empty());
  EXPECT_EQ(r[0].clip, 6u);
  EXPECT_EQ(r[0].cost, 0.0);
  EXPECT_EQ(r[0].first_segment, first + 3);
  EXPECT_EQ(r[0].last_segment, first + 6);
  ASSERT_EQ(r[0].pairs.size(), 4u);
  for (std::uint32_t i = 0; i < 4; ++i) EXPECT_EQ(r[0].pairs[i], (std::pair<std::uint32_t, std::uint32_t>(i, first + 3 + i)));
  EXPECT_GT(r[1].cost, 0.0);
  MatchOptions o;
  o.exclude_clip = 6;
  for (const ClipMatch& m : match_clips(db, q, o)) EXPECT_NE(m.clip, 6u);
  o.k = 100;
  EXPECT_EQ(match_clips(db, q, o).size(), 6u);
}

TEST(MatchClips, WholeClipModeIsDtwOverTheWholeClip) {
  std::mt19937 rng(3);
  MotionDatabase db(5, 32, kNames);
  std::vector<std::vector<std::uint32_t>> clips;
  for (int c = 0; c < 8; ++c) {
    clips.push_back(random_words(5 + static_cast<std::size_t>(c), rng));
    add(db, clips.back());
  }
  const std::vector<std::uint32_t> q = random_words(6, rng);
  const std::vector<double> ones(5, 1.0);
  MatchOptions o;
  o.subsequence = false;
  o.k = 8;
  o.band = 2;
  const auto r = match_clips(db, q, o);
  ASSERT_EQ(r.size(), 8u);
  for (const ClipMatch& m : r) {
    DtwOptions d;
    d.band = 2;
    const double ref = dtw(6, clips[m.clip].size() / 5, [&](std::size_t i, std::size_t j) { return hamming(q, i, clips[m.clip], j, ones); }, d).cost;
    EXPECT_DOUBLE_EQ(m.cost, ref);
    const auto [first, count] = db.clip_segments(m.clip);
    EXPECT_EQ(m.first_segment, first);
    EXPECT_EQ(m.last_segment, first + count - 1);
  }
  for (std::size_t i = 1; i < r.size(); ++i) EXPECT_LE(r[i - 1].cost, r[i].cost);
}

TEST(MatchClips, MasksAndWeightsFollowEquationFive) {
  std::mt19937 rng(4);
  MotionDatabase db(5, 32, kNames);
  std::vector<std::uint32_t> q = random_words(3, rng);
  // Clip 0: the query with channel 0 (left arm) scrambled; clip 1: with channel 4 scrambled.
  std::vector<std::uint32_t> a = q, b = q;
  for (std::size_t s = 0; s < 3; ++s) {
    a[s * 5 + 0] = ~a[s * 5 + 0];
    b[s * 5 + 4] ^= 0x0000ffffu;
  }
  add(db, a);
  add(db, b);
  MatchOptions o;
  o.k = 2;
  EXPECT_EQ(match_clips(db, q, o)[0].clip, 1u);  // 16 bits off per segment beats 32
  o.distance.channel_mask = ~std::uint64_t{1};   // left arm ignored: clip 0 is exact
  auto r = match_clips(db, q, o);
  EXPECT_EQ(r[0].clip, 0u);
  EXPECT_EQ(r[0].cost, 0.0);
  o.distance.channel_mask = ~std::uint64_t{0};
  o.distance.weights = {0.1, 1.0, 1.0, 1.0, 1.0};  // 0.1 * 32 * 3 < 16 * 3
  r = match_clips(db, q, o);
  EXPECT_EQ(r[0].clip, 0u);
  EXPECT_NEAR(r[0].cost, 0.1 * 32 * 3, 1e-9);
  EXPECT_NEAR(r[1].cost, 16.0 * 3, 1e-9);
}

TEST(MatchClips, EqualCostsRankByClipIdAndBadArgumentsThrow) {
  std::mt19937 rng(6);
  MotionDatabase db(5, 32, kNames);
  const std::vector<std::uint32_t> clip = random_words(4, rng);
  for (int c = 0; c < 4; ++c) add(db, clip);
  const auto r = match_clips(db, clip);
  ASSERT_EQ(r.size(), 4u);
  for (std::uint32_t i = 0; i < 4; ++i) {
    EXPECT_EQ(r[i].clip, i);
    EXPECT_EQ(r[i].cost, 0.0);
  }
  MatchOptions o;
  o.k = 0;
  EXPECT_THROW((void)match_clips(db, clip, o), database_error);
  EXPECT_THROW((void)match_clips(db, std::span<const std::uint32_t>(clip.data(), 7)), database_error);
  EXPECT_THROW((void)match_clips(db, std::span<const std::uint32_t>()), database_error);
  o.k = 1;
  o.distance.weights = {1.0, 1.0};
  EXPECT_THROW((void)match_clips(db, clip, o), database_error);
  o.distance.weights = {1.0, 1.0, -1.0, 1.0, 1.0};
  EXPECT_THROW((void)match_clips(db, clip, o), database_error);
}

}  // namespace
