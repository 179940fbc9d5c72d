// Tests of the motion database's Hamming scan kernels (index/detail/database_kernels.hpp) for
// every kernel set the CPU supports (with AVX-512, the VPOPCNTDQ copy where the CPU has it):
// distances and k-NN results against a brute-force std::popcount reference on seeded data, for
// every compile-time word count (1..8) and the generic one, with a partial last block.
#include <deepsig/index/database.hpp>

#include <gtest/gtest.h>

#include "isa/kernel_sets.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

namespace {

constexpr std::size_t kL = deepsig::MotionDatabase::kBlock;

class DatabaseScan : public deepsig_test::KernelSetTest {};
DEEPSIG_TEST_ALL_KERNEL_SETS(DatabaseScan);

struct Data {
  std::size_t n, words;
  std::vector<std::uint32_t> plain;    // n x words, row-major
  std::vector<std::uint32_t> blocked;  // the database layout: block b, word w, lane l
  std::vector<std::uint32_t> q, m;
};

Data make(std::size_t n, std::size_t words, std::mt19937& rng) {
  Data d{n, words, {}, {}, {}, {}};
  d.plain.resize(n * words);
  const std::size_t blocks = (n + kL - 1) / kL;
  d.blocked.assign(blocks * words * kL, 0u);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t w = 0; w < words; ++w) {
      // Few distinct values, so that many distances tie and the id order of ties is tested.
      const std::uint32_t x = static_cast<std::uint32_t>(rng()) & (rng() % 3 == 0 ? 0xffffffffu : 0x0f0f00ffu);
      d.plain[i * words + w] = x;
      d.blocked[(i / kL) * words * kL + w * kL + i % kL] = x;
    }
  for (std::size_t w = 0; w < words; ++w) {
    d.q.push_back(static_cast<std::uint32_t>(rng()));
    d.m.push_back(w + 1 == words ? 0x00ffffffu : 0xffffffffu);  // a partial last word
  }
  return d;
}

std::uint32_t reference_distance(const Data& d, std::size_t i) {
  std::uint32_t s = 0;
  for (std::size_t w = 0; w < d.words; ++w)
    s += static_cast<std::uint32_t>(std::popcount((d.plain[i * d.words + w] ^ d.q[w]) & d.m[w]));
  return s;
}

template <std::size_t Words>
void check(std::size_t words, std::mt19937& rng) {
  const Data d = make(16 * 37 + 5, words, rng);
  std::vector<std::uint32_t> dist(d.n);
  deepsig::detail::scan_all<Words>(d.blocked.data(), d.n, words, d.q.data(), d.m.data(), dist.data());
  std::vector<std::pair<std::uint32_t, std::uint32_t>> want;  // (distance, id)
  for (std::size_t i = 0; i < d.n; ++i) {
    ASSERT_EQ(dist[i], reference_distance(d, i)) << "words " << words << " segment " << i;
    want.emplace_back(reference_distance(d, i), static_cast<std::uint32_t>(i));
  }
  std::sort(want.begin(), want.end());
  for (const std::size_t k : {std::size_t{1}, std::size_t{7}, std::size_t{100}}) {
    // Fixed-size buffers as MotionDatabase::knn uses (GCC 12 reports a false -Warray-bounds
    // for vectors of size k here).
    std::array<std::uint32_t, deepsig::detail::kDbSmallK> best_d{}, best_id{};
    std::size_t count = 0;
    deepsig::detail::scan_knn_small<Words>(d.blocked.data(), d.n, words, d.q.data(), d.m.data(), k, best_d.data(),
                                           best_id.data(), count);
    ASSERT_EQ(count, k);
    for (std::size_t j = 0; j < k; ++j) {
      EXPECT_EQ(best_d[j], want[j].first) << "words " << words << " k " << k << " rank " << j;
      EXPECT_EQ(best_id[j], want[j].second) << "words " << words << " k " << k << " rank " << j;
    }
  }
  // One block, both kernels of block_distances.
  std::uint32_t vec[kL], loops[kL];
  deepsig::detail::block_distances<Words, deepsig::detail::kDbVectorKernel>(d.blocked.data(), words, d.q.data(),
                                                                           d.m.data(), vec);
  deepsig::detail::block_distances<Words, false>(d.blocked.data(), words, d.q.data(), d.m.data(), loops);
  for (std::size_t l = 0; l < kL; ++l) {
    EXPECT_EQ(vec[l], reference_distance(d, l));
    EXPECT_EQ(loops[l], reference_distance(d, l));
  }
}

TEST_P(DatabaseScan, DistancesAndNearestMatchBruteForce) {
  std::mt19937 rng(71);
  check<1>(1, rng);
  check<2>(2, rng);
  check<3>(3, rng);
  check<4>(4, rng);
  check<5>(5, rng);
  check<6>(6, rng);
  check<7>(7, rng);
  check<8>(8, rng);
  check<0>(9, rng);
  check<0>(40, rng);  // more than 31 words: the SWAR path folds its byte counts twice
}

}  // namespace
