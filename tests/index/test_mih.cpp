// Tests of deepsig/index/mih.hpp: MultiIndexHash::knn / radius against MotionDatabase::knn /
// radius (the blocked scan, itself tested against the brute-force reference) on seeded data:
// sizes 0, 1 and sizes that are not multiples of 16, k = 0, 1, 7, k >= n, several radii, several
// substring counts and shapes (5 x 32, 3 x 20, 1 x 64), clustered data with exact duplicates and
// ties, whole-channel masks (searched by MIH), partial masks and weights (answered by the scan),
// errors, the probe budget and the memory bound.
#include <deepsig/index/mih.hpp>
#include <deepsig/math/random.hpp>

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <string>
#include <vector>

namespace {

using deepsig::FrameRange;
using deepsig::MihOptions;
using deepsig::MihQueryStats;
using deepsig::MotionDatabase;
using deepsig::MultiIndexHash;
using deepsig::Neighbor;
using deepsig::QueryOptions;

std::size_t words_of(std::size_t c, std::size_t b) { return (c * b + 31) / 32; }

// Clears the bits beyond c * b of each signature (W words each).
void clear_tail(std::vector<std::uint32_t>& w, std::size_t c, std::size_t b) {
  const std::size_t W = words_of(c, b);
  const std::size_t used = c * b - (W - 1) * 32;
  const std::uint32_t last = used >= 32 ? ~std::uint32_t{0} : ((std::uint32_t{1} << used) - 1);
  for (std::size_t i = W - 1; i < w.size(); i += W) w[i] &= last;
}

void flip_bit(std::uint32_t* sig, std::size_t bit) { sig[bit / 32] ^= std::uint32_t{1} << (bit % 32); }

std::vector<std::uint32_t> random_words(std::size_t n, std::size_t c, std::size_t b, deepsig::Rng& rng) {
  std::vector<std::uint32_t> w(n * words_of(c, b));
  for (auto& x : w) x = static_cast<std::uint32_t>(rng.next_u64());
  clear_tail(w, c, b);
  return w;
}

// Copies of `centres` random signatures with 0..max_flips random bits flipped (so many exact
// duplicates and many ties).
std::vector<std::uint32_t> clustered_words(std::size_t n, std::size_t c, std::size_t b, std::size_t centres,
                                           std::size_t max_flips, deepsig::Rng& rng) {
  const std::size_t W = words_of(c, b);
  const std::vector<std::uint32_t> cw = random_words(centres, c, b, rng);
  std::vector<std::uint32_t> w(n * W);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t from = static_cast<std::size_t>(rng.next_u64() % centres);
    for (std::size_t x = 0; x < W; ++x) w[i * W + x] = cw[from * W + x];
    const std::size_t flips = static_cast<std::size_t>(rng.next_u64() % (max_flips + 1));
    for (std::size_t f = 0; f < flips; ++f) flip_bit(&w[i * W], static_cast<std::size_t>(rng.next_u64() % (c * b)));
  }
  return w;
}

MotionDatabase make_db(std::size_t c, std::size_t b, const std::vector<std::uint32_t>& w) {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < c; ++i) names.push_back("ch" + std::to_string(i));
  MotionDatabase db(c, b, names);
  const std::size_t n = w.size() / words_of(c, b);
  // Two clips, so ids run across a clip boundary.
  const std::size_t half = n / 2;
  const std::size_t W = words_of(c, b);
  if (half > 0) {
    std::vector<FrameRange> r(half, FrameRange{0, 0});
    db.add_clip({"a", 30.0, 1}, r, std::span<const std::uint32_t>(w).first(half * W));
  }
  if (n > half) {
    std::vector<FrameRange> r(n - half, FrameRange{0, 0});
    db.add_clip({"b", 30.0, 1}, r, std::span<const std::uint32_t>(w).subspan(half * W));
  }
  return db;
}

// Queries: signatures of the database with 0..3 bits flipped, plus fresh random ones.
// With near_only, only the flipped members (small substring radii for every split).
std::vector<std::vector<std::uint32_t>> make_queries(const MotionDatabase& db, std::size_t count, deepsig::Rng& rng,
                                                     bool near_only = false, std::size_t max_flips = 3) {
  const std::size_t c = db.channels();
  const std::size_t b = db.bits_per_channel();
  std::vector<std::vector<std::uint32_t>> q;
  for (std::size_t i = 0; i < count; ++i) {
    if (db.empty() || (!near_only && i % 4 == 3)) {
      q.push_back(random_words(1, c, b, rng));
      continue;
    }
    std::vector<std::uint32_t> s = db.signature_words(static_cast<std::size_t>(rng.next_u64() % db.size()));
    const std::size_t flips = static_cast<std::size_t>(rng.next_u64() % (max_flips + 1));
    for (std::size_t f = 0; f < flips; ++f) flip_bit(s.data(), static_cast<std::size_t>(rng.next_u64() % (c * b)));
    q.push_back(s);
  }
  return q;
}

void check_all(const MotionDatabase& db, const MultiIndexHash& mih, const std::vector<std::vector<std::uint32_t>>& qs,
               const std::vector<std::size_t>& ks, const std::vector<double>& radii, const QueryOptions& opts,
               bool expect_mih) {
  const std::size_t n = db.size();
  for (std::size_t qi = 0; qi < qs.size(); ++qi) {
    const auto& q = qs[qi];
    for (const std::size_t k : ks) {
      MihQueryStats st;
      const std::vector<Neighbor> got = mih.knn(q, k, opts, &st);
      EXPECT_EQ(got, db.knn(q, k, opts)) << "n " << n << " k " << k << " query " << qi;
      if (expect_mih && k > 0 && k < n) {
        EXPECT_FALSE(st.scanned) << "n " << n << " k " << k;
      }
    }
    for (const double r : radii) {
      MihQueryStats st;
      const std::vector<Neighbor> got = mih.radius(q, r, opts, &st);
      EXPECT_EQ(got, db.radius(q, r, opts)) << "n " << n << " radius " << r << " query " << qi;
      if (expect_mih && n > 0 && r >= 0.0) {
        EXPECT_FALSE(st.scanned) << "n " << n << " radius " << r;
      }
    }
  }
}

std::vector<std::size_t> ks_for(std::size_t n) { return {0, 1, 7, 40, n > 0 ? n - 1 : 0, n, n + 5}; }

MihOptions with_m(std::size_t m) {
  MihOptions o;
  o.substrings = m;
  return o;
}

MihOptions no_budget(std::size_t m) {
  MihOptions o;
  o.substrings = m;
  o.probe_budget = 0.0;
  return o;
}

TEST(Mih, EmptyAndSingleton) {
  deepsig::Rng rng(1);
  for (const std::size_t n : std::initializer_list<std::size_t>{0, 1, 2}) {
    const MotionDatabase db = make_db(5, 32, random_words(n, 5, 32, rng));
    EXPECT_EQ(MultiIndexHash(db).substrings(), 5U);
    const MultiIndexHash mih(db, no_budget(20));  // 8-bit substrings: any radius is cheap
    EXPECT_EQ(mih.size(), n);
    check_all(db, mih, make_queries(db, 6, rng), ks_for(n), {-1.0, 0.0, 3.0, 80.0, 160.0, 1e9}, {}, true);
  }
}

TEST(Mih, SubstringSplit) {
  deepsig::Rng rng(2);
  const MotionDatabase db = make_db(5, 32, random_words(20, 5, 32, rng));
  const MultiIndexHash by_channel(db);
  for (std::size_t j = 0; j < 5; ++j) {
    EXPECT_EQ(by_channel.substring_begin(j), 32 * j);
    EXPECT_EQ(by_channel.substring_bits(j), 32U);
  }
  const MultiIndexHash seven(db, with_m(7));  // 160 = 6 x 23 + 22: the first 6 get 23 bits
  EXPECT_EQ(seven.substring_bits(0), 23U);
  EXPECT_EQ(seven.substring_bits(5), 23U);
  EXPECT_EQ(seven.substring_bits(6), 22U);
  EXPECT_EQ(seven.substring_begin(6), 138U);
  EXPECT_THROW(MultiIndexHash(db, with_m(2)), deepsig::database_error);    // 80 bits > 64
  EXPECT_THROW(MultiIndexHash(db, with_m(161)), deepsig::database_error);  // more than L
  EXPECT_NO_THROW(MultiIndexHash(db, with_m(160)));
}

TEST(Mih, RandomSignaturesManySubstrings) {
  deepsig::Rng rng(3);
  for (const std::size_t n : std::initializer_list<std::size_t>{15, 17, 100, 1000}) {
    const MotionDatabase db = make_db(5, 32, random_words(n, 5, 32, rng));
    const auto qs = make_queries(db, 8, rng);
    for (const std::size_t m : std::initializer_list<std::size_t>{16, 20}) {
      const MultiIndexHash mih(db, no_budget(m));
      check_all(db, mih, qs, ks_for(n), {0.0, 30.0, 50.5, 62.0}, {}, true);
    }
  }
}

TEST(Mih, ClusteredWithDuplicatesAndTies) {
  deepsig::Rng rng(4);
  for (const std::size_t n : std::initializer_list<std::size_t>{33, 1000, 5003}) {
    // About 50 copies per centre; k stays inside a cluster so the radii stay small.
    const MotionDatabase db = make_db(5, 32, clustered_words(n, 5, 32, 1 + n / 50, 3, rng));
    const auto qs = make_queries(db, 10, rng, true);
    for (const std::size_t m : std::initializer_list<std::size_t>{0, 3, 5, 8, 10}) {
      const MultiIndexHash mih(db, no_budget(m));
      check_all(db, mih, qs, {1, 2, 7, 20}, {0.0, 1.0, 2.0, 5.0, 9.0}, {}, true);
    }
  }
}

TEST(Mih, ExactDuplicatesStraddleTheKthDistance) {
  // 40 distinct signatures, 25 copies each, so every k-th distance is a tie between many ids.
  deepsig::Rng rng(5);
  const MotionDatabase db = make_db(5, 32, clustered_words(1000, 5, 32, 40, 0, rng));
  const auto qs = make_queries(db, 12, rng, true, 0);
  // 8-bit substrings reach the other clusters (distance ~80) cheaply; 32-bit ones stay inside.
  check_all(db, MultiIndexHash(db, no_budget(20)), qs, {1, 7, 24, 25, 26, 49, 51, 999}, {0.0, 3.0, 70.0}, {}, true);
  const MultiIndexHash mih(db, no_budget(0));
  check_all(db, mih, qs, {1, 7}, {0.0, 3.0}, {}, true);
  for (const auto& q : qs) {
    for (const std::size_t k : std::initializer_list<std::size_t>{1, 7}) {
      MihQueryStats st;
      (void)mih.knn(q, k, {}, &st);
      EXPECT_FALSE(st.scanned);
    }
  }
}

TEST(Mih, WholeChannelMasksSearchTheRemainingSubstrings) {
  deepsig::Rng rng(6);
  const MotionDatabase db = make_db(5, 32, clustered_words(3001, 5, 32, 60, 4, rng));
  const auto qs = make_queries(db, 8, rng, true);
  for (const std::size_t m : std::initializer_list<std::size_t>{0, 10}) {  // 10 substrings of 16 bits: every channel is two of them
    const MultiIndexHash mih(db, no_budget(m));
    for (const std::uint64_t mask : {0b10111ULL, 0b00001ULL, 0b11000ULL, 0b11111ULL, ~0ULL, 0xFFFF'FFFF'FFFF'FFE2ULL}) {
      QueryOptions o;
      o.channel_mask = mask;
      check_all(db, mih, qs, {1, 7, 20}, {0.0, 2.0, 6.0}, o, true);
    }
  }
}

TEST(Mih, PartialMasksWeightsAndEmptyMasksFallBackToTheScan) {
  deepsig::Rng rng(7);
  const MotionDatabase db = make_db(5, 32, clustered_words(700, 5, 32, 30, 4, rng));
  const auto qs = make_queries(db, 6, rng);
  const MultiIndexHash mih(db, no_budget(3));  // 54 + 53 + 53 bits: substrings straddle channels
  QueryOptions partial;
  partial.channel_mask = 0b11110;
  QueryOptions none;
  none.channel_mask = 0;
  QueryOptions weighted;
  weighted.weights = {1.0, 0.5, 0.0, 2.0, 1.0};
  for (const QueryOptions* o : {&partial, &none, &weighted}) {
    for (const auto& q : qs) {
      for (const std::size_t k : std::initializer_list<std::size_t>{1, 7, 100}) {
        MihQueryStats st;
        EXPECT_EQ(mih.knn(q, k, *o, &st), db.knn(q, k, *o));
        EXPECT_TRUE(st.scanned);
      }
      MihQueryStats st;
      EXPECT_EQ(mih.radius(q, 4.0, *o, &st), db.radius(q, 4.0, *o));
      EXPECT_TRUE(st.scanned);
    }
  }
  // A mask that keeps whole substrings of this split is searched: channels 0 and 1 plus
  // 32 + 32 = 64 bits ... none of 54/53/53 aligns, so only the full mask is.
  QueryOptions all;
  all.channel_mask = 0b11111;
  MihQueryStats st;
  EXPECT_EQ(mih.knn(qs[0], 7, all, &st), db.knn(qs[0], 7, all));
  EXPECT_FALSE(st.scanned);
}

TEST(Mih, ThreeChannelsOfTwentyBits) {
  deepsig::Rng rng(8);
  for (const std::size_t n : std::initializer_list<std::size_t>{1, 31, 500}) {
    const MotionDatabase db = make_db(3, 20, random_words(n, 3, 20, rng));
    const auto qs = make_queries(db, 8, rng);
    for (const std::size_t m : std::initializer_list<std::size_t>{6, 12}) {
      const MultiIndexHash mih(db, no_budget(m));
      check_all(db, mih, qs, ks_for(n), {0.0, 10.0, 20.0, 60.0}, {}, true);
    }
    // The channels themselves (20-bit tables): small k and radii keep the probes few.
    const MultiIndexHash mih(db, no_budget(0));
    check_all(db, mih, qs, {0, 1, 7, n, n + 5}, {0.0, 10.0}, {}, true);
    QueryOptions o;
    o.channel_mask = 0b101;
    check_all(db, mih, qs, {0, 1, 7, n, n + 5}, {0.0, 8.0}, o, true);
  }
}

TEST(Mih, OneChannelOfSixtyFourBits) {
  deepsig::Rng rng(9);
  {
    const MotionDatabase db = make_db(1, 64, clustered_words(2000, 1, 64, 40, 3, rng));
    const auto qs = make_queries(db, 8, rng, true);
    for (const std::size_t m : std::initializer_list<std::size_t>{4, 8}) {
      const MultiIndexHash mih(db, no_budget(m));
      check_all(db, mih, qs, {1, 7, 100}, {0.0, 3.0, 7.0}, {}, true);
    }
    // m = 1 (the channel): one 64-bit table, exact duplicates and small radii only.
    const MultiIndexHash one(db, no_budget(0));
    EXPECT_EQ(one.substring_bits(0), 64U);
    check_all(db, one, make_queries(db, 8, rng, true, 0), {1}, {0.0, 2.0}, {}, true);
  }
  {
    const MotionDatabase db = make_db(1, 64, random_words(300, 1, 64, rng));
    const MultiIndexHash mih(db, no_budget(8));
    check_all(db, mih, make_queries(db, 8, rng), ks_for(300), {0.0, 20.0, 64.0}, {}, true);
  }
}

TEST(Mih, ProbeBudgetFallsBackToTheScanWithTheSameResult) {
  deepsig::Rng rng(10);
  const MotionDatabase db = make_db(5, 32, random_words(400, 5, 32, rng));
  const MultiIndexHash mih(db);  // default budget: 32-bit substrings of uniform data are hopeless
  for (const auto& q : make_queries(db, 4, rng)) {
    MihQueryStats st;
    EXPECT_EQ(mih.knn(q, 7, {}, &st), db.knn(q, 7));
    MihQueryStats rs;
    EXPECT_EQ(mih.radius(q, 70.0, {}, &rs), db.radius(q, 70.0));
    EXPECT_TRUE(rs.scanned);
  }
  // An exact member is found at radius 0 within any budget.
  MihQueryStats st;
  const std::vector<std::uint32_t> member = db.signature_words(17);
  EXPECT_EQ(mih.radius(member, 0.0, {}, &st), db.radius(member, 0.0));
  EXPECT_FALSE(st.scanned);
}

TEST(Mih, ErrorsAreTheDatabases) {
  deepsig::Rng rng(11);
  const MotionDatabase db = make_db(5, 32, random_words(50, 5, 32, rng));
  const MultiIndexHash mih(db);
  const std::vector<std::uint32_t> short_query(4, 0);
  EXPECT_THROW((void)mih.knn(short_query, 3), deepsig::database_error);
  EXPECT_THROW((void)mih.radius(short_query, 3.0), deepsig::database_error);
  const std::vector<std::uint32_t> q = db.signature_words(0);
  EXPECT_THROW((void)mih.radius(q, std::numeric_limits<double>::quiet_NaN()), deepsig::database_error);
  QueryOptions bad;
  bad.weights = {1.0, 1.0};
  EXPECT_THROW((void)mih.knn(q, 3, bad), deepsig::database_error);
}

TEST(Mih, MemoryIsAtMostTheCodesAgain) {
  deepsig::Rng rng(12);
  const std::size_t n = 100'003;
  const MotionDatabase db = make_db(5, 32, clustered_words(n, 5, 32, 500, 4, rng));
  const MultiIndexHash mih(db, no_budget(0));
  EXPECT_LE(mih.memory_bytes(), 20 * n);
  EXPECT_GT(mih.memory_bytes(), 5 * n * 17 / 8);  // 17-bit ids in 5 tables at least
  const auto qs = make_queries(db, 6, rng, true);
  check_all(db, mih, qs, {1, 7}, {2.0}, {}, true);
}

}  // namespace
