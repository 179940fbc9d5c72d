// Tests of deepsig/index/knn.hpp: the generic exact k-NN against a naive brute force written
// differently (all distances, stable sort by distance of the id-ordered list), on seeded random
// signatures with many ties.
#include <deepsig/index/knn.hpp>
#include <deepsig/math/random.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace {

using deepsig::Neighbor;

template <class Sig>
Sig random_signature(deepsig::Rng& rng) {
  std::array<std::uint64_t, Sig::kWords> w{};
  for (auto& x : w) x = rng.next_u64();
  return Sig::from_words(w);
}

// Signatures drawn from a few base signatures with up to two bits flipped: many exact ties.
template <class Sig>
std::vector<Sig> tied_signatures(deepsig::Rng& rng, std::size_t n, std::size_t bases) {
  std::vector<Sig> base(bases);
  for (auto& b : base) b = random_signature<Sig>(rng);
  std::vector<Sig> out(n);
  for (auto& s : out) {
    s = base[rng.below(bases)];
    for (std::uint64_t f = rng.below(3); f > 0; --f) s.flip(rng.below(Sig::kBits));
  }
  return out;
}

// Brute force: distance of every element, stable sort by distance (ids stay ascending in ties).
template <class Sig, class Dist>
std::vector<Neighbor> brute(const std::vector<Sig>& sigs, std::size_t k, Dist dist, double radius = -1.0) {
  std::vector<Neighbor> all;
  for (std::size_t i = 0; i < sigs.size(); ++i) {
    const double d = dist(sigs[i]);
    if (radius < 0.0 || d <= radius) all.push_back({static_cast<std::uint32_t>(i), d});
  }
  std::stable_sort(all.begin(), all.end(), [](const Neighbor& a, const Neighbor& b) { return a.distance < b.distance; });
  if (radius < 0.0 && all.size() > k) all.resize(k);
  return all;
}

TEST(Knn, HandCheckedExample) {
  using Sig = deepsig::Signature<2, 4>;
  std::vector<Sig> sigs(4);
  sigs[0].set(0);                       // distance 1 to the empty query
  sigs[1].set(0).set(5);                // 2
  sigs[3].set(7);                       // 1
  const Sig q;                          // sigs[2] == q: distance 0
  const std::vector<Neighbor> r = deepsig::knn(sigs, q, 3);
  const std::vector<Neighbor> expected{{2, 0.0}, {0, 1.0}, {3, 1.0}};
  EXPECT_EQ(r, expected);
  // Channel 1 only (bits 4..7): sigs[0] and sigs[2] at 0, then sigs[1] and sigs[3] at 1.
  const std::vector<Neighbor> masked = deepsig::knn(sigs, q, 4, Sig::channel_mask(1));
  const std::vector<Neighbor> expected_masked{{0, 0.0}, {2, 0.0}, {1, 1.0}, {3, 1.0}};
  EXPECT_EQ(masked, expected_masked);
  const std::vector<Neighbor> weighted = deepsig::weighted_knn(sigs, q, 4, {3.0, 0.5});
  const std::vector<Neighbor> expected_weighted{{2, 0.0}, {3, 0.5}, {0, 3.0}, {1, 3.5}};
  EXPECT_EQ(weighted, expected_weighted);
  const std::vector<Neighbor> within = deepsig::radius_search(sigs, q, 1);
  EXPECT_EQ(within, expected);
  EXPECT_TRUE(deepsig::knn(sigs, q, 0).empty());
  EXPECT_EQ(deepsig::knn(sigs, q, 100).size(), 4u);
}

template <class Sig>
void check_against_brute(std::uint64_t seed) {
  deepsig::Rng rng(seed);
  for (const std::size_t n : {0u, 1u, 15u, 16u, 17u, 250u, 1000u}) {
    for (const bool ties : {false, true}) {
      const std::vector<Sig> sigs =
          ties ? tied_signatures<Sig>(rng, n, 4) : [&] {
            std::vector<Sig> v(n);
            for (auto& s : v) s = random_signature<Sig>(rng);
            return v;
          }();
      const Sig q = ties && n > 0 ? sigs[rng.below(n)] : random_signature<Sig>(rng);
      Sig mask;
      mask |= Sig::channel_mask(0);
      if (Sig::kChannels > 2) mask |= Sig::channel_mask(2);
      std::array<double, Sig::kChannels> weights{};
      for (std::size_t c = 0; c < Sig::kChannels; ++c) weights[c] = std::array{0.5, 1.0, 2.0, 3.0, 0.0}[c % 5];
      for (const std::size_t k : {std::size_t{1}, std::size_t{7}, std::size_t{100}, n + 3}) {
        SCOPED_TRACE(testing::Message() << "n=" << n << " k=" << k << " ties=" << ties);
        EXPECT_EQ(deepsig::knn(sigs, q, k),
                  brute(sigs, k, [&](const Sig& s) { return static_cast<double>(deepsig::hamming(s, q)); }));
        EXPECT_EQ(deepsig::knn(sigs, q, k, mask),
                  brute(sigs, k, [&](const Sig& s) { return static_cast<double>(deepsig::hamming(s, q, mask)); }));
        EXPECT_EQ(deepsig::weighted_knn(sigs, q, k, weights),
                  brute(sigs, k, [&](const Sig& s) { return deepsig::weighted_hamming(s, q, weights); }));
      }
      for (const std::size_t r : {0u, 2u, 5u, 70u}) {
        EXPECT_EQ(deepsig::radius_search(sigs, q, r),
                  brute(sigs, 0, [&](const Sig& s) { return static_cast<double>(deepsig::hamming(s, q)); },
                        static_cast<double>(r)));
        EXPECT_EQ(deepsig::radius_search(sigs, q, r, mask),
                  brute(sigs, 0, [&](const Sig& s) { return static_cast<double>(deepsig::hamming(s, q, mask)); },
                        static_cast<double>(r)));
      }
    }
  }
}

TEST(Knn, MatchesBruteForce160) { check_against_brute<deepsig::Signature160>(1); }
TEST(Knn, MatchesBruteForceFewBits) { check_against_brute<deepsig::Signature<3, 3>>(2); }
TEST(Knn, MatchesBruteForceUnaligned) { check_against_brute<deepsig::Signature<7, 10>>(3); }

TEST(Knn, AcceptsSpansAndArrays) {
  deepsig::Rng rng(4);
  std::array<deepsig::Signature160, 20> arr{};
  for (auto& s : arr) s = random_signature<deepsig::Signature160>(rng);
  const std::span<const deepsig::Signature160> view(arr);
  EXPECT_EQ(deepsig::knn(view, arr[3], 5), deepsig::knn(arr, arr[3], 5));
  EXPECT_EQ(deepsig::knn(arr, arr[3], 1).front(), (Neighbor{3, 0.0}));
}

}  // namespace
