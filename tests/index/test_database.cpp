// Tests of deepsig/index/database.hpp: MotionDatabase queries against the generic reference of
// index/knn.hpp on seeded random signatures (several shapes: whole-word channels, few bits with
// many ties, channels that straddle words, more than 8 words), incremental adds, exact lookup,
// batch queries on several threads, the memory bound, and the file format (round trip, golden
// files of versions 1 and 2, corrupted / truncated / foreign / hostile files with their exact
// messages). The mapped open and the version-2 sections: test_mapped_database.cpp.
#include <deepsig/index/database.hpp>
#include <deepsig/math/random.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace {

using deepsig::FrameRange;
using deepsig::MotionDatabase;
using deepsig::Neighbor;
using deepsig::QueryOptions;

template <class Sig>
Sig random_signature(deepsig::Rng& rng) {
  std::array<std::uint64_t, Sig::kWords> w{};
  for (auto& x : w) x = rng.next_u64();
  return Sig::from_words(w);
}

std::vector<std::string> names(std::size_t c) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < c; ++i) out.push_back("ch" + std::to_string(i));
  return out;
}

// A database of n segments in clips of random sizes (some empty), and the same signatures as a
// vector for the reference. ties: drawn from 3 base signatures with up to 2 flipped bits.
template <std::size_t C, std::size_t B>
struct Fixture {
  using Sig = deepsig::Signature<C, B>;
  MotionDatabase db{C, B, names(C)};
  std::vector<Sig> sigs;

  Fixture(deepsig::Rng& rng, std::size_t n, bool ties) {
    std::array<Sig, 3> base{random_signature<Sig>(rng), random_signature<Sig>(rng), random_signature<Sig>(rng)};
    for (std::size_t i = 0; i < n; ++i) {
      Sig s = ties ? base[rng.below(3)] : random_signature<Sig>(rng);
      if (ties) {
        for (std::uint64_t f = rng.below(3); f > 0; --f) s.flip(rng.below(Sig::kBits));
      }
      sigs.push_back(s);
    }
    std::size_t done = 0;
    while (done < n || db.clip_count() == 0) {
      const std::size_t count = (std::min)(n - done, static_cast<std::size_t>(rng.below(40)));
      std::vector<FrameRange> ranges;
      for (std::size_t j = 0; j < count; ++j) ranges.push_back({static_cast<std::uint32_t>(j), static_cast<std::uint32_t>(j + 9)});
      const std::span<const Sig> part(sigs.data() + done, count);
      db.add_clip<C, B>({"clip" + std::to_string(db.clip_count()), 30.0, static_cast<std::uint32_t>(count + 10)}, ranges,
                        part);
      done += count;
    }
  }
};

template <std::size_t C, std::size_t B>
deepsig::Signature<C, B> mask_of(std::uint64_t channel_mask) {
  deepsig::Signature<C, B> m;
  for (std::size_t c = 0; c < C; ++c) {
    if ((channel_mask >> c) & 1u) m |= deepsig::Signature<C, B>::channel_mask(c);
  }
  return m;
}

template <std::size_t C, std::size_t B>
void check_queries(std::uint64_t seed) {
  using Sig = deepsig::Signature<C, B>;
  deepsig::Rng rng(seed);
  for (const std::size_t n : {0u, 1u, 15u, 16u, 17u, 100u, 1203u}) {
    for (const bool ties : {false, true}) {
      Fixture<C, B> fx(rng, n, ties);
      ASSERT_EQ(fx.db.size(), n);
      for (int rep = 0; rep < 3; ++rep) {
        const Sig q = (ties || rep == 1) && n > 0 ? fx.sigs[rng.below(n)] : random_signature<Sig>(rng);
        const std::vector<std::uint32_t> qw = fx.db.to_words(q);
        const std::uint64_t cmask = C > 2 ? 0b101u : 0b1u;
        QueryOptions masked;
        masked.channel_mask = cmask;
        QueryOptions weighted;
        std::array<double, C> w{};
        for (std::size_t c = 0; c < C; ++c) {
          w[c] = std::array{0.5, 1.0, 2.0, 3.0, 0.0}[c % 5];
          weighted.weights.push_back(w[c]);
        }
        QueryOptions weighted_masked = weighted;
        weighted_masked.channel_mask = cmask;
        std::array<double, C> wm = w;
        for (std::size_t c = 0; c < C; ++c) {
          if (((cmask >> c) & 1u) == 0) wm[c] = 0.0;
        }
        for (const std::size_t k : {std::size_t{1}, std::size_t{7}, std::size_t{100}, std::size_t{128}, std::size_t{129},
                                    n + 5}) {
          SCOPED_TRACE(testing::Message() << C << "x" << B << " n=" << n << " k=" << k << " ties=" << ties);
          EXPECT_EQ(fx.db.knn(qw, k), deepsig::knn(fx.sigs, q, k));
          EXPECT_EQ(fx.db.knn(qw, k, masked), deepsig::knn(fx.sigs, q, k, mask_of<C, B>(cmask)));
          EXPECT_EQ(fx.db.knn(qw, k, weighted), deepsig::weighted_knn(fx.sigs, q, k, w));
          EXPECT_EQ(fx.db.knn(qw, k, weighted_masked), deepsig::weighted_knn(fx.sigs, q, k, wm));
        }
        for (const std::size_t r : {0u, 3u, 10u, 70u, 5000u}) {
          SCOPED_TRACE(testing::Message() << C << "x" << B << " n=" << n << " r=" << r << " ties=" << ties);
          EXPECT_EQ(fx.db.radius(qw, static_cast<double>(r)), deepsig::radius_search(fx.sigs, q, r));
          EXPECT_EQ(fx.db.radius(qw, static_cast<double>(r) + 0.5, masked),
                    deepsig::radius_search(fx.sigs, q, r, mask_of<C, B>(cmask)));
          // Weighted radius: everything of the weighted reference within r.
          std::vector<Neighbor> ref = deepsig::weighted_knn(fx.sigs, q, n, w);
          std::erase_if(ref, [&](const Neighbor& nb) { return nb.distance > static_cast<double>(r); });
          EXPECT_EQ(fx.db.radius(qw, static_cast<double>(r), weighted), ref);
        }
        EXPECT_TRUE(fx.db.knn(qw, 0).empty());
        EXPECT_TRUE(fx.db.radius(qw, -1.0).empty());
        if (n > 0) {
          const std::size_t id = rng.below(n);
          const std::vector<std::uint32_t> cd = fx.db.channel_distances(qw, id);
          ASSERT_EQ(cd.size(), C);
          for (std::size_t c = 0; c < C; ++c) EXPECT_EQ(cd[c], deepsig::channel_hamming(fx.sigs[id], q, c));
        }
      }
    }
  }
}

// channel_weights: what eq. 5 weighs each channel by, with the mask applied.
TEST(QueryOptions, ChannelWeightsApplyTheMaskToTheWeights) {
  QueryOptions q;
  EXPECT_EQ(deepsig::channel_weights(q, 3), (std::vector<double>{1.0, 1.0, 1.0}));  // plain Hamming
  q.channel_mask = 0b101;
  EXPECT_EQ(deepsig::channel_weights(q, 3), (std::vector<double>{1.0, 0.0, 1.0}));
  q.weights = {2.0, 3.0, 0.5};
  EXPECT_EQ(deepsig::channel_weights(q, 3), (std::vector<double>{2.0, 0.0, 0.5}));
  q.channel_mask = ~std::uint64_t{0};
  EXPECT_EQ(deepsig::channel_weights(q, 3), (std::vector<double>{2.0, 3.0, 0.5}));
  // The 64th channel is the mask's top bit.
  QueryOptions top;
  top.channel_mask = std::uint64_t{1} << 63;
  const std::vector<double> w = deepsig::channel_weights(top, 64);
  ASSERT_EQ(w.size(), 64u);
  EXPECT_EQ(w[63], 1.0);
  EXPECT_EQ(std::count(w.begin(), w.end(), 0.0), 63);
  // Weights of another count, and more channels than a mask holds, are errors, not reads past
  // the end or shifts past 63.
  QueryOptions two;
  two.weights = {1.0, 2.0};
  EXPECT_THROW((void)deepsig::channel_weights(two, 3), deepsig::database_error);
  EXPECT_THROW((void)deepsig::channel_weights(QueryOptions{}, 65), deepsig::database_error);
}

TEST(MotionDatabase, QueriesMatchReferencePaperShape) { check_queries<5, 32>(11); }          // 5 words, aligned
TEST(MotionDatabase, QueriesMatchReferenceFewBits) { check_queries<3, 3>(12); }             // 1 word, heavy ties
TEST(MotionDatabase, QueriesMatchReferenceStraddling) { check_queries<7, 10>(13); }         // 3 words, unaligned
TEST(MotionDatabase, QueriesMatchReferenceWideChannels) { check_queries<2, 64>(14); }       // 4 words, 2 per channel
TEST(MotionDatabase, QueriesMatchReferenceGenericWords) { check_queries<10, 30>(15); }      // 10 words: generic kernel

// The vector-extension kernel and the plain-loop kernel give the same distances, for every
// compile-time word count and the generic one (including more than 31 words, where the SWAR
// byte counters are folded more than once).
template <std::size_t Words>
void check_kernels(deepsig::Rng& rng, std::size_t words) {
  std::vector<std::uint32_t> block(16 * words), q(words), m(words);
  for (int rep = 0; rep < 50; ++rep) {
    for (auto& x : block) x = static_cast<std::uint32_t>(rng.next_u64());
    for (auto& x : q) x = static_cast<std::uint32_t>(rng.next_u64());
    for (auto& x : m) x = rep % 2 == 0 ? 0xffffffffu : static_cast<std::uint32_t>(rng.next_u64());
    if (rep == 3) std::fill(block.begin(), block.end(), ~q[0]);  // maximal counts
    std::array<std::uint32_t, 16> fast{}, plain{};
    deepsig::detail::block_distances<Words, deepsig::detail::kDbVectorKernel>(block.data(), words, q.data(), m.data(),
                                                                              fast.data());
    deepsig::detail::block_distances<Words, false>(block.data(), words, q.data(), m.data(), plain.data());
    EXPECT_EQ(fast, plain) << "words " << words;
    std::uint32_t expect0 = 0;
    for (std::size_t w = 0; w < words; ++w) {
      expect0 += static_cast<std::uint32_t>(std::popcount((block[w * 16] ^ q[w]) & m[w]));
    }
    EXPECT_EQ(plain[0], expect0);
  }
}

TEST(MotionDatabase, VectorAndPortableKernelsAgree) {
  deepsig::Rng rng(7);
  check_kernels<1>(rng, 1);
  check_kernels<2>(rng, 2);
  check_kernels<3>(rng, 3);
  check_kernels<4>(rng, 4);
  check_kernels<5>(rng, 5);
  check_kernels<6>(rng, 6);
  check_kernels<7>(rng, 7);
  check_kernels<8>(rng, 8);
  for (const std::size_t w : {1u, 5u, 9u, 30u, 31u, 32u, 62u, 63u, 100u, 128u}) check_kernels<0>(rng, w);
}

TEST(MotionDatabase, SignatureConvertersAndAccessors) {
  deepsig::Rng rng(21);
  Fixture<7, 10> fx(rng, 50, false);
  for (std::size_t id = 0; id < 50; ++id) {
    EXPECT_EQ((fx.db.signature<7, 10>(id)), fx.sigs[id]);
    for (std::size_t c = 0; c < 7; ++c) EXPECT_EQ(fx.db.channel_code(id, c), fx.sigs[id].channel(c));
  }
  // Bit i of the packed words is bit i of the signature.
  deepsig::Signature<7, 10> s;
  s.set(0).set(33).set(69);
  const std::vector<std::uint32_t> w = fx.db.to_words(s);
  EXPECT_EQ(w, (std::vector<std::uint32_t>{1u, 2u, 1u << 5}));
  EXPECT_EQ((fx.db.from_words<7, 10>(w)), s);
  EXPECT_THROW((void)fx.db.to_words(deepsig::Signature160{}), deepsig::database_error);
  EXPECT_THROW((void)(fx.db.signature<5, 32>(0)), deepsig::database_error);
  EXPECT_THROW((void)fx.db.segment(50), std::out_of_range);
  EXPECT_THROW((void)fx.db.clip(fx.db.clip_count()), std::out_of_range);
  EXPECT_EQ(fx.db.words_per_signature(), 3u);
  // Every segment maps back to its clip and frames.
  std::size_t id = 0;
  for (std::size_t c = 0; c < fx.db.clip_count(); ++c) {
    const auto [first, count] = fx.db.clip_segments(c);
    EXPECT_EQ(first, id);
    for (std::uint32_t j = 0; j < count; ++j, ++id) {
      EXPECT_EQ(fx.db.segment(id), (deepsig::SegmentInfo{static_cast<std::uint32_t>(c), j, j + 9}));
    }
  }
  EXPECT_EQ(id, 50u);
}

TEST(MotionDatabase, IncrementalAddsEqualOneShotAndFindExact) {
  using Sig = deepsig::Signature160;
  deepsig::Rng rng(31);
  std::vector<Sig> pool(20);
  for (auto& s : pool) s = random_signature<Sig>(rng);
  std::vector<Sig> all;
  MotionDatabase inc(5, 32, names(5));
  // Many small clips: the lookup table merges runs geometrically; check find_exact all along.
  for (int clip = 0; clip < 300; ++clip) {
    const std::size_t count = rng.below(12);
    std::vector<Sig> part;
    std::vector<FrameRange> ranges;
    for (std::size_t j = 0; j < count; ++j) {
      part.push_back(pool[rng.below(pool.size())]);
      ranges.push_back({0, 0});
    }
    inc.add_clip<5, 32>({"c", 25.0, 1}, ranges, part);
    all.insert(all.end(), part.begin(), part.end());
    if (clip % 50 == 49) {
      for (const Sig& p : pool) {
        std::vector<std::uint32_t> expected;
        for (std::size_t i = 0; i < all.size(); ++i) {
          if (all[i] == p) expected.push_back(static_cast<std::uint32_t>(i));
        }
        EXPECT_EQ(inc.find_exact(inc.to_words(p)), expected);
      }
    }
  }
  MotionDatabase once(5, 32, names(5));
  std::vector<FrameRange> ranges(all.size(), FrameRange{0, 0});
  once.add_clip<5, 32>({"c", 25.0, 1}, ranges, all);
  const std::vector<std::uint32_t> q = inc.to_words(pool[3]);
  EXPECT_EQ(inc.knn(q, 50), once.knn(q, 50));
  EXPECT_EQ(inc.knn(q, 50), deepsig::knn(all, pool[3], 50));
  EXPECT_EQ(inc.find_exact(q), once.find_exact(q));
  EXPECT_TRUE(inc.find_exact(inc.to_words(random_signature<Sig>(rng))).empty());
  inc.shrink_to_fit();
  EXPECT_EQ(inc.find_exact(q), once.find_exact(q));
  // Adding after shrink_to_fit keeps the lookup correct.
  inc.add_clip<5, 32>({"d", 25.0, 1}, std::vector<FrameRange>{{0, 0}}, std::vector<Sig>{pool[3]});
  std::vector<std::uint32_t> expected = once.find_exact(q);
  expected.push_back(static_cast<std::uint32_t>(all.size()));
  EXPECT_EQ(inc.find_exact(q), expected);
}

TEST(MotionDatabase, BatchUsesSeveralThreadsAndMatchesSingleQueries) {
  deepsig::Rng rng(41);
  // More segments than one batch tile (4096), so the tiled scan resumes queries across tiles.
  Fixture<5, 32> fx(rng, 10000, true);
  std::vector<std::uint32_t> queries;
  for (int i = 0; i < 37; ++i) {
    const auto w = fx.db.to_words(fx.sigs[rng.below(10000)]);
    queries.insert(queries.end(), w.begin(), w.end());
  }
  for (const unsigned threads : {1u, 2u, 4u}) {
    for (const std::size_t k : {std::size_t{7}, std::size_t{100}, std::size_t{200}}) {  // tiled, tiled, not
      deepsig::BatchStats stats;
      const auto results = fx.db.knn_batch(queries, k, {}, threads, &stats);
      EXPECT_EQ(stats.threads_used, threads);
      ASSERT_EQ(results.size(), 37u);
      for (std::size_t i = 0; i < 37; ++i) {
        const auto q = std::span<const std::uint32_t>(queries).subspan(i * 5, 5);
        EXPECT_EQ(results[i], fx.db.knn(q, k));
        EXPECT_EQ(results[i], deepsig::knn(fx.sigs, fx.db.from_words<5, 32>(q), k));
      }
    }
  }
  QueryOptions bad;
  bad.weights = {1.0};
  EXPECT_THROW((void)fx.db.knn_batch(queries, 7, bad, 2), deepsig::database_error);
  EXPECT_THROW((void)fx.db.knn_batch(std::span<const std::uint32_t>(queries).first(7), 7), deepsig::database_error);
  EXPECT_TRUE(fx.db.knn_batch({}, 7, {}, 2).empty());
}

template <class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const deepsig::error& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(MotionDatabase, ValidationMessages) {
  MotionDatabase db(5, 32, names(5));
  const std::vector<std::uint32_t> w(10, 0u);
  const std::vector<FrameRange> ranges{{0, 4}, {5, 10}};
  EXPECT_EQ(message_of([&] { db.add_clip({"a.amc", 30.0, 10}, ranges, w); }),
            "MotionDatabase::add_clip: clip 'a.amc': segment 1 has frames 5..10, outside the clip's 10 frames");
  const std::vector<FrameRange> reversed{{0, 4}, {6, 5}};
  EXPECT_EQ(message_of([&] { db.add_clip({"a.amc", 30.0, 10}, reversed, w); }),
            "MotionDatabase::add_clip: clip 'a.amc': segment 1 has frames 6..5, outside the clip's 10 frames");
  EXPECT_EQ(message_of([&] { db.add_clip({"a.amc", 30.0, 11}, ranges, std::span(w).first(9)); }),
            "MotionDatabase::add_clip: clip 'a.amc': 2 segments need 10 signature words, got 9");
  EXPECT_EQ(message_of([&] { db.add_clip({"a.amc", 0.0, 11}, ranges, w); }),
            "MotionDatabase::add_clip: clip 'a.amc': frame rate 0.000000 is not finite and positive");
  EXPECT_EQ(message_of([&] {
              db.add_clip<3, 4>({"b", 30.0, 11}, ranges, std::vector<deepsig::Signature<3, 4>>(2));
            }),
            "MotionDatabase::add_clip: signature of 3 x 4 bits, this database holds 5 x 32 bits");
  EXPECT_EQ(db.size(), 0u);  // failed adds change nothing
  EXPECT_EQ(db.clip_count(), 0u);
  EXPECT_EQ(message_of([&] { (void)db.knn(std::span(w).first(4), 3); }),
            "MotionDatabase::knn: query has 4 words, this database's signatures have 5");
  QueryOptions neg;
  neg.weights = {1.0, -1.0, 1.0, 1.0, 1.0};
  EXPECT_EQ(message_of([&] { (void)db.knn(std::span(w).first(5), 3, neg); }),
            "MotionDatabase: weight 1 is not finite and non-negative");
  MotionDatabase small(3, 5, names(3));  // 15 bits: bit 15 and above must be zero
  const std::vector<std::uint32_t> high{1u << 15};
  EXPECT_EQ(message_of([&] { small.add_clip({"c", 30.0, 1}, std::vector<FrameRange>{{0, 0}}, high); }),
            "MotionDatabase::add_clip: clip 'c': segment 0 has signature bits set beyond bit 15");
  EXPECT_EQ(message_of([] { MotionDatabase bad(65, 32, names(65)); }),
            "MotionDatabase: 65 channels, expected 1 to 64");
  EXPECT_EQ(message_of([] { MotionDatabase bad(5, 32, names(4)); }), "MotionDatabase: 4 channel names for 5 channels");
  // A query's bits beyond the signature size are ignored.
  small.add_clip({"c", 30.0, 1}, std::vector<FrameRange>{{0, 0}}, std::vector<std::uint32_t>{3u});
  EXPECT_EQ(small.knn(std::vector<std::uint32_t>{3u | 0xffff0000u}, 1), (std::vector<Neighbor>{{0, 0.0}}));
  EXPECT_EQ(small.find_exact(std::vector<std::uint32_t>{3u | 0xffff0000u}), (std::vector<std::uint32_t>{0}));
}

TEST(MotionDatabase, MemoryAtMost32BytesPerSegment) {
  MotionDatabase db(5, 32, names(5));
  deepsig::Rng rng(51);
  constexpr std::size_t kClips = 100;
  constexpr std::size_t kPer = 1000;
  std::vector<std::uint32_t> words(kPer * 5);
  std::vector<FrameRange> ranges(kPer);
  for (std::size_t j = 0; j < kPer; ++j) ranges[j] = {static_cast<std::uint32_t>(j), static_cast<std::uint32_t>(j + 49)};
  for (std::size_t c = 0; c < kClips; ++c) {
    for (auto& x : words) x = static_cast<std::uint32_t>(rng.next_u64());
    db.add_clip({"subject/clip_" + std::to_string(c) + ".amc", 120.0, kPer + 50}, ranges, words);
  }
  db.shrink_to_fit();
  const std::size_t n = db.size();
  ASSERT_EQ(n, 100000u);
  std::printf("segments %zu: segment storage %zu bytes (%.2f per segment), clip table %zu bytes, total %zu\n", n,
              db.segment_memory_bytes(), static_cast<double>(db.segment_memory_bytes()) / static_cast<double>(n),
              db.clip_table_bytes(), db.memory_bytes());
  EXPECT_LE(db.segment_memory_bytes(), 32 * n);
  // Everything else is the clip table plus fixed overhead (the object, 5 channel names).
  EXPECT_LE(db.memory_bytes(), 32 * n + db.clip_table_bytes() + sizeof(MotionDatabase) + 5 * sizeof(std::string));
  // And a loaded database is exact from the start.
  const MotionDatabase loaded = deepsig::parse_database(deepsig::serialize_database(db));
  EXPECT_LE(loaded.segment_memory_bytes(), 32 * n);
}

// ---- files --------------------------------------------------------------------------------

std::uint32_t get32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(static_cast<std::uint8_t>(b[at + i])) << (8 * i);
  return v;
}

std::string golden_path() { return std::string(DEEPSIG_TEST_DATA_DIR) + "/database_v1.dsdb"; }

constexpr std::uint32_t golden_word(std::uint32_t s, std::uint32_t w) {
  return (0x9E3779B9u * (s * 5u + w + 1u)) ^ (0x01010101u << w);
}

TEST(MotionDatabaseFile, GoldenV1Loads) {
  const MotionDatabase db = deepsig::load_database(golden_path());
  EXPECT_EQ(db.channels(), 5u);
  EXPECT_EQ(db.bits_per_channel(), 32u);
  EXPECT_EQ(db.channel_names(), (std::vector<std::string>{"left_arm", "right_arm", "left_leg", "right_leg", "torso"}));
  EXPECT_EQ(db.model_info(), (deepsig::DatabaseModelInfo{"cmu62", "pos+vel", 0x5eed1234u}));
  ASSERT_EQ(db.clip_count(), 3u);
  EXPECT_EQ(db.clip(0), (deepsig::ClipInfo{"clips/01_01.amc", 120.0, 100}));
  EXPECT_EQ(db.clip(1), (deepsig::ClipInfo{"clips/empty.bvh", 60.0, 10}));
  EXPECT_EQ(db.clip(2), (deepsig::ClipInfo{"clips/02_01.bvh", 30.0, 60}));
  ASSERT_EQ(db.size(), 5u);
  const std::vector<deepsig::SegmentInfo> segs{{0, 0, 49}, {0, 25, 74}, {0, 50, 99}, {2, 0, 29}, {2, 30, 59}};
  for (std::uint32_t s = 0; s < 5; ++s) {
    EXPECT_EQ(db.segment(s), segs[s]);
    for (std::uint32_t w = 0; w < 5; ++w) EXPECT_EQ(db.signature_words(s)[w], golden_word(s == 4 ? 0 : s, w));
  }
  EXPECT_EQ(db.signature_words(0)[0], 0x9f3678b8u);  // as printed by the generator
  EXPECT_EQ(db.find_exact(db.signature_words(0)), (std::vector<std::uint32_t>{0, 4}));
  // A version-1 file re-serializes as version 2, which holds the same database and is stable.
  const std::string v2 = deepsig::serialize_database(db);
  EXPECT_EQ(get32(v2, 8), 2u);
  const MotionDatabase back = deepsig::parse_database(v2);
  EXPECT_TRUE(back == db);
  EXPECT_EQ(deepsig::serialize_database(back), v2);
}

TEST(MotionDatabaseFile, GoldenV2LoadsAndReserializesToTheSameBytes) {
  const std::string path = std::string(DEEPSIG_TEST_DATA_DIR) + "/database_v2.dsdb";
  const std::string bytes = deepsig::read_file(path);
  const MotionDatabase db = deepsig::load_database(path);
  EXPECT_TRUE(db == deepsig::load_database(golden_path()));  // written from the v1 golden file
  EXPECT_EQ(db.model_info(), (deepsig::DatabaseModelInfo{"cmu62", "pos+vel", 0x5eed1234u}));
  ASSERT_EQ(db.size(), 5u);
  EXPECT_EQ(db.signature_words(0)[0], 0x9f3678b8u);
  EXPECT_EQ(db.find_exact(db.signature_words(0)), (std::vector<std::uint32_t>{0, 4}));
  // Serializing again reproduces the file byte for byte (the format is stable).
  EXPECT_EQ(deepsig::serialize_database(db), bytes);
  const MotionDatabase mapped = deepsig::map_database(path);
  EXPECT_TRUE(mapped.is_mapped());
  EXPECT_TRUE(mapped == db);
  EXPECT_EQ(deepsig::serialize_database(mapped), bytes);
}

TEST(MotionDatabaseFile, SaveLoadRoundTrip) {
  deepsig::Rng rng(61);
  Fixture<7, 10> fx(rng, 333, true);
  fx.db.set_model_info({"custom", std::string(300, 'f'), 77u});
  const std::filesystem::path path = std::filesystem::path(DEEPSIG_TEST_TMP_DIR) / "roundtrip.dsdb";
  deepsig::save_database(fx.db, path);
  const MotionDatabase back = deepsig::load_database(path);
  EXPECT_TRUE(back == fx.db);
  EXPECT_EQ(back.model_info(), fx.db.model_info());
  const auto q = fx.db.to_words(fx.sigs[5]);
  EXPECT_EQ(back.knn(q, 20), fx.db.knn(q, 20));
  EXPECT_EQ(back.find_exact(q), fx.db.find_exact(q));
  EXPECT_EQ(deepsig::serialize_database(back), deepsig::serialize_database(fx.db));
  const MotionDatabase empty(1, 1, names(1));
  EXPECT_TRUE(deepsig::parse_database(deepsig::serialize_database(empty)) == empty);
}

// Rewrites the size and checksum of a modified file, as a hostile writer would.
std::string reseal(std::string b) {
  const auto n = static_cast<std::uint64_t>(b.size());
  for (std::size_t i = 0; i < 8; ++i) b[12 + i] = static_cast<char>(static_cast<std::uint8_t>(n >> (8 * i)));
  const std::uint32_t crc = deepsig::crc32(std::string_view(b).substr(24));
  for (std::size_t i = 0; i < 4; ++i) b[20 + i] = static_cast<char>(static_cast<std::uint8_t>(crc >> (8 * i)));
  return b;
}

void put32(std::string& b, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) b[at + i] = static_cast<char>(static_cast<std::uint8_t>(v >> (8 * i)));
}

std::string parse_message(const std::string& bytes) {
  try {
    (void)deepsig::parse_database(bytes, "db.dsdb");
  } catch (const deepsig::format_error& e) {
    return e.what();
  }
  return "(parsed)";
}

TEST(MotionDatabaseFile, CorruptedTruncatedForeignHostile) {
  const std::string good = deepsig::read_file(golden_path());
  ASSERT_EQ(good.size(), 372u);
  EXPECT_EQ(parse_message(good), "(parsed)");
  EXPECT_EQ(parse_message("DSIGMODL" + good.substr(8)),
            "db.dsdb: error: at byte 0: not a deepsig database file (the first 8 bytes are not \"DSIGMTDB\")");
  EXPECT_EQ(parse_message(""), "db.dsdb: error: at byte 0: truncated: magic needs 8 bytes, only 0 remain");
  EXPECT_EQ(parse_message("DSIGM"), "db.dsdb: error: at byte 0: truncated: magic needs 8 bytes, only 5 remain");
  EXPECT_EQ(parse_message("DSIGX"),
            "db.dsdb: error: at byte 0: not a deepsig database file (the first 8 bytes are not \"DSIGMTDB\")");
  EXPECT_EQ(parse_message("DSIGMTDB"), "db.dsdb: error: at byte 8: truncated: format version needs 4 bytes, only 0 remain");
  std::string v3 = good;
  put32(v3, 8, 3);
  EXPECT_EQ(parse_message(v3),
            "db.dsdb: error: at byte 8: unsupported database format version 3 (this build reads versions 1 and 2)");
  EXPECT_EQ(parse_message(good.substr(0, 371)),
            "db.dsdb: error: at byte 12: truncated: the file has 371 bytes, its header says 372");
  EXPECT_EQ(parse_message(good + "x"), "db.dsdb: error: at byte 12: trailing data: the file has 373 bytes, its header says 372");
  std::string flipped = good;
  flipped[300] = static_cast<char>(flipped[300] ^ 0x10);
  const std::string m = parse_message(flipped);
  EXPECT_EQ(m.substr(0, 64), "db.dsdb: error: at byte 20: checksum mismatch: stored 0xeb161b95");
  EXPECT_NE(m.find("(the file is corrupted)"), std::string::npos);

  // Valid checksums, hostile contents.
  std::string b = good;
  put32(b, 24, 1);
  EXPECT_EQ(parse_message(reseal(b)), "db.dsdb: error: at byte 24: unknown flags 0x00000001");
  b = good;
  put32(b, 28, 0);
  EXPECT_EQ(parse_message(reseal(b)), "db.dsdb: error: at byte 28: signature shape 0 channels x 32 bits is outside 1..64 x 1..64");
  b = good;
  put32(b, 36, 0xfffffff0u);  // first channel name length
  EXPECT_EQ(parse_message(reseal(b)), "db.dsdb: error: at byte 36: channel name has length 4294967280, more than the maximum 255");
  b = good;
  put32(b, 119, 0xffffffffu);  // clip count
  EXPECT_EQ(parse_message(reseal(b)),
            "db.dsdb: error: at byte 119: truncated: clip count says 4294967295 elements of 20 bytes, only 249 bytes remain");
  b = good;
  put32(b, 228, 6);  // segment count disagrees with the clips
  EXPECT_EQ(parse_message(reseal(b)), "db.dsdb: error: at byte 228: segment count 6 differs from the clips' total 5");
  b = good;
  put32(b, 154, 1000000);  // clip 0 claims a million segments
  put32(b, 228, 1000002);
  EXPECT_EQ(parse_message(reseal(b)),
            "db.dsdb: error: at byte 232: truncated: segments says 1000002 elements of 28 bytes, only 140 bytes remain");
  b = good;
  put32(b, 154, 0xffffffffu);  // the clips' total overflows 32 bits
  EXPECT_EQ(parse_message(reseal(b)), "db.dsdb: error: at byte 224: the clips hold more than 2^32 - 1 segments");
  b = good;
  put32(b, 236, 100);  // segment 0 ends past its clip
  EXPECT_EQ(parse_message(reseal(b)), "db.dsdb: error: at byte 232: segment 0 has frames 0..100, outside clip 0's 100 frames");
  b = good;
  b[149] = static_cast<char>(0x7f);  // clip 0 fps (bytes 142..149) becomes NaN
  b[148] = static_cast<char>(0xf8);
  EXPECT_EQ(parse_message(reseal(b)), "db.dsdb: error: at byte 142: clip 0 has a frame rate that is not finite and positive");
  EXPECT_EQ(parse_message(reseal(good + "x")), "db.dsdb: error: at byte 372: 1 unexpected bytes after the last signature");
  // Every truncation of a resealed file is rejected with format_error, never a crash.
  for (std::size_t len = 24; len < good.size(); ++len) {
    EXPECT_NE(parse_message(reseal(good.substr(0, len))), "(parsed)") << len;
  }
  // High bits beyond the signature size in a file.
  MotionDatabase small(3, 5, names(3));
  small.add_clip({"c", 30.0, 1}, std::vector<FrameRange>{{0, 0}}, std::vector<std::uint32_t>{7u});
  std::string s = deepsig::serialize_database(small);
  const std::uint32_t sig_at = get32(s, 64);  // section 1's offset (low half)
  put32(s, sig_at, 7u | (1u << 20));
  EXPECT_EQ(parse_message(reseal(s)), "db.dsdb: error: at byte " + std::to_string(sig_at) +
                                          ": segment 0 has signature bits set beyond bit 15");
  EXPECT_THROW((void)deepsig::load_database(std::string(DEEPSIG_TEST_TMP_DIR) + "/does-not-exist.dsdb"),
               deepsig::io_error);
}

}  // namespace
