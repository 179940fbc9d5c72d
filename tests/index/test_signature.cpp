// Tests for deepsig/index/signature.hpp: std::bitset semantics (checked against std::bitset
// itself on seeded random data), channel access, constexpr masks, Hamming distances against a
// naive bit loop, and serialization.
#include <deepsig/index/signature.hpp>
#include <deepsig/math/random.hpp>

#include <gtest/gtest.h>

#include <array>
#include <bitset>
#include <cstdint>
#include <stdexcept>
#include <unordered_set>

namespace {

using deepsig::Signature;
using deepsig::Signature160;

// Compile-time checks: masks are constants, disjoint, and tile the signature.
constexpr Signature160 kArms = Signature160::channel_mask(0) | Signature160::channel_mask(1);
static_assert(kArms.count() == 64);
static_assert(Signature160::channel_mask(4).test(159) && !Signature160::channel_mask(4).test(127));
static_assert((Signature160::channel_mask(2) & Signature160::channel_mask(3)).none());
static_assert((Signature160::channel_mask(0) | Signature160::channel_mask(1) | Signature160::channel_mask(2) |
               Signature160::channel_mask(3) | Signature160::channel_mask(4))
                  .all());
static_assert(Signature160::size() == 160);
static_assert(sizeof(Signature160) <= 24);
static_assert(Signature<3, 7>::channel_mask(1).channel(1) == 0x7f);
static_assert(deepsig::hamming(Signature160{}, Signature160::channel_mask(3)) == 32);

template <std::size_t C, std::size_t B>
Signature<C, B> random_signature(deepsig::Rng& rng, std::bitset<C * B>& ref) {
  Signature<C, B> s;
  ref.reset();
  for (std::size_t i = 0; i < C * B; ++i) {
    const bool b = rng.bernoulli(0.5f);
    s.set(i, b);
    ref.set(i, b);
  }
  return s;
}

template <std::size_t C, std::size_t B>
void check_against_bitset() {
  using Sig = Signature<C, B>;
  using Ref = std::bitset<C * B>;
  deepsig::Rng rng(C * 100 + B);
  for (int t = 0; t < 50; ++t) {
    std::bitset<C * B> ra, rb;
    auto a = random_signature<C, B>(rng, ra);
    auto b = random_signature<C, B>(rng, rb);
    EXPECT_EQ(a.count(), ra.count());
    EXPECT_EQ(a.to_string(), ra.to_string());
    EXPECT_EQ((a ^ b).to_string(), (ra ^ rb).to_string());
    EXPECT_EQ((a & b).to_string(), (ra & rb).to_string());
    EXPECT_EQ((a | b).to_string(), (ra | rb).to_string());
    EXPECT_EQ((~a).to_string(), (~ra).to_string());
    EXPECT_EQ((~a).count(), (~ra).count());
    EXPECT_EQ(Sig(a).flip().to_string(), Ref(ra).flip().to_string());
    EXPECT_EQ(Sig(a).set().count(), C * B);
    EXPECT_EQ(Sig(a).reset().count(), 0u);
    EXPECT_EQ(a == b, ra == rb);
    EXPECT_TRUE(a == a);
    const std::size_t pos = static_cast<std::size_t>(rng.below(C * B));
    EXPECT_EQ(a.test(pos), ra.test(pos));
    EXPECT_EQ(a[pos], ra[pos]);
    EXPECT_EQ(Sig(a).flip(pos).to_string(), Ref(ra).flip(pos).to_string());
    EXPECT_EQ(Sig(a).reset(pos).to_string(), Ref(ra).reset(pos).to_string());

    // Hamming distances against a naive loop over bits.
    std::size_t naive = 0, naive_masked = 0;
    const auto mask = Signature<C, B>::channel_mask(C - 1) | Signature<C, B>::channel_mask(0);
    std::array<double, C> w{};
    double naive_weighted = 0.0;
    for (std::size_t c = 0; c < C; ++c) w[c] = 0.5 + static_cast<double>(c);
    for (std::size_t i = 0; i < C * B; ++i) {
      const bool d = ra[i] != rb[i];
      naive += d ? 1 : 0;
      naive_masked += (d && mask[i]) ? 1 : 0;
      naive_weighted += d ? w[i / B] : 0.0;
    }
    EXPECT_EQ(deepsig::hamming(a, b), naive);
    EXPECT_EQ(deepsig::hamming(a, b, mask), naive_masked);
    EXPECT_DOUBLE_EQ(deepsig::weighted_hamming(a, b, w), naive_weighted);

    // Channel get/set round trip, and channel bits are the right signature bits.
    for (std::size_t c = 0; c < C; ++c) {
      const auto code = a.channel(c);
      for (std::size_t j = 0; j < B; ++j) {
        bool bit;
        if constexpr (B <= 64) {
          bit = ((code >> j) & 1u) != 0;
        } else {
          bit = code.test(j);
        }
        EXPECT_EQ(bit, ra[c * B + j]);
      }
      Sig copy;
      copy.set_channel(c, code);
      EXPECT_EQ(copy, a & Sig::channel_mask(c));
    }
  }
}

TEST(Signature, MatchesBitsetPaperShape) { check_against_bitset<5, 32>(); }
TEST(Signature, MatchesBitsetOddShapes) {
  check_against_bitset<3, 7>();    // channels straddle nothing, 21 bits
  check_against_bitset<5, 13>();   // channels straddle word boundaries, 65 bits
  check_against_bitset<2, 64>();   // full words
  check_against_bitset<2, 100>();  // bitset channel codes
  check_against_bitset<1, 1>();
}

TEST(Signature, OutOfRangeThrowsLikeBitset) {
  Signature160 s;
  EXPECT_THROW((void)s.test(160), std::out_of_range);
  EXPECT_THROW(s.set(160), std::out_of_range);
  EXPECT_THROW(s.reset(1000), std::out_of_range);
  EXPECT_THROW(s.flip(160), std::out_of_range);
  EXPECT_NO_THROW(s.set(159));
}

TEST(Signature, ChannelValueSetsTheDocumentedBits) {
  Signature160 s;
  s.set_channel(1, 0x80000001u);
  EXPECT_TRUE(s.test(32));
  EXPECT_TRUE(s.test(63));
  EXPECT_EQ(s.count(), 2u);
  EXPECT_EQ(s.channel(1), 0x80000001u);
  EXPECT_EQ(s.channel(0), 0u);
  // Bits above Bits are ignored.
  s.set_channel(4, 0xFFFFFFFFFFull);
  EXPECT_EQ(s.channel(4), 0xFFFFFFFFu);
  EXPECT_EQ(s.count(), 34u);
}

TEST(Signature, HexAndBytes) {
  Signature160 s;
  s.set(0);
  s.set(9);
  s.set(159);
  const std::string hex = s.to_hex();
  EXPECT_EQ(hex.size(), 40u);
  EXPECT_EQ(hex, "8000000000000000000000000000000000000201");
  const auto b = s.bytes();
  EXPECT_EQ(b.size(), 20u);
  EXPECT_EQ(b[0], 0x01);
  EXPECT_EQ(b[1], 0x02);
  EXPECT_EQ(b[19], 0x80);
  EXPECT_EQ(Signature160::from_bytes(b), s);
  deepsig::Rng rng(77);
  for (int t = 0; t < 20; ++t) {
    std::bitset<160> ref;
    const auto r = random_signature<5, 32>(rng, ref);
    EXPECT_EQ(Signature160::from_bytes(r.bytes()), r);
    EXPECT_EQ(Signature160::from_words(r.words()), r);
  }
  // Odd widths: to_hex pads the top digit.
  Signature<3, 7> small;
  small.set(20);
  EXPECT_EQ(small.to_hex(), "100000");
}

TEST(Signature, FromWordsClearsUnusedBits) {
  const auto s = Signature<5, 13>::from_words({~0ull, ~0ull});
  EXPECT_EQ(s.count(), 65u);
  EXPECT_TRUE(s.all());
}

TEST(Signature, HashableInUnorderedSet) {
  std::unordered_set<Signature160> set;
  deepsig::Rng rng(5);
  for (int t = 0; t < 1000; ++t) {
    std::bitset<160> ref;
    set.insert(random_signature<5, 32>(rng, ref));
  }
  EXPECT_EQ(set.size(), 1000u);
  Signature160 s;
  s.set(3);
  EXPECT_EQ(std::hash<Signature160>{}(s), std::hash<Signature160>{}(Signature160(s)));
}

// The set above holds 1,000 signatures whatever hash() returns (equality resolves collisions),
// so it cannot see a constant hash. These check the hash itself: distinct signatures hash apart,
// every single-bit change moves it, and its low bits (the bucket index of std::unordered_*)
// spread.
template <std::size_t C, std::size_t B>
void check_hash_spreads(std::uint64_t seed) {
  using Sig = Signature<C, B>;
  deepsig::Rng rng(seed);
  std::unordered_set<Sig> sigs;
  std::unordered_set<std::uint64_t> hashes;
  std::unordered_set<std::uint64_t> low_bits;  // hash % 1024
  while (sigs.size() < 1000) {
    std::bitset<C * B> ref;
    const Sig s = random_signature<C, B>(rng, ref);
    if (!sigs.insert(s).second) continue;
    hashes.insert(s.hash());
    low_bits.insert(std::hash<Sig>{}(s) % 1024);
  }
  EXPECT_GE(hashes.size(), 990u) << C << "x" << B;
  // 1,000 uniform draws from 1,024 buckets fill about 640 of them.
  EXPECT_GE(low_bits.size(), 500u) << C << "x" << B;
  // Single-bit flips of a random, the empty and the full signature each change the hash.
  std::bitset<C * B> ref;
  const std::array<Sig, 3> bases{random_signature<C, B>(rng, ref), Sig{}, Sig{}.set()};
  for (const Sig& base : bases) {
    for (std::size_t i = 0; i < C * B; ++i) {
      EXPECT_NE(Sig(base).flip(i).hash(), base.hash()) << C << "x" << B << " bit " << i;
    }
  }
}

// The C * B signatures with one bit set should all hash apart; they do not today: in
// Signature160, bits 62 and 124 alone give the same hash (0x1f4c189f0a19555d), and so do two
// of the 256 one-bit Signature<4, 64>s. The boost-style combine h ^= w + c + (h << 6) + (h >> 2)
// of index/signature.hpp cancels between words. Enable this test once hash() mixes each word
// fully (for example h = splitmix64(h ^ splitmix64(w)) per word).
template <std::size_t C, std::size_t B>
void check_one_bit_signatures_hash_apart() {
  using Sig = Signature<C, B>;
  std::unordered_set<std::uint64_t> hashes;
  for (std::size_t i = 0; i < C * B; ++i) hashes.insert(Sig{}.set(i).hash());
  EXPECT_EQ(hashes.size(), C * B) << C << "x" << B;
}

TEST(Signature, DistinctSignaturesHashApart) {
  check_hash_spreads<5, 32>(11);   // Signature160: three 64-bit words, the last one partial
  check_hash_spreads<3, 7>(12);    // one partial word
  check_hash_spreads<4, 64>(13);   // four whole words
  check_hash_spreads<1, 16>(14);   // 16 bits: 65,536 values, so 1,000 distinct ones still fit
}

TEST(Signature, OneBitSignaturesHashApart) {
  check_one_bit_signatures_hash_apart<5, 32>();
  check_one_bit_signatures_hash_apart<4, 64>();
  check_one_bit_signatures_hash_apart<3, 7>();
}

}  // namespace
