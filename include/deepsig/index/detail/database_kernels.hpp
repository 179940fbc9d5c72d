// deepsig: the Hamming scan kernels of the motion database for one kernel set (internal;
// included by database_impl.hpp once per set, inside the set's target region, hence no include
// guard): ks_baseline (the 16-lane vectors as four SSE2 registers, SWAR popcount), ks_avx2 (two
// 32-byte registers), ks_avx512 (one 64-byte register, SWAR popcount) and ks_avx512vp (with
// AVX512_VPOPCNTDQ: vpopcntd, chosen when the CPU has it). DEEPSIG_KS_VPOPCNT_ says whether the
// set has VPOPCNTDQ; no ISA macro is tested here (Clang does not define them in target regions).
// Every copy gives the same distances (integer arithmetic).

DEEPSIG_BEGIN_NAMESPACE
namespace detail::db::DEEPSIG_KS_NS_ {

template <std::size_t Words, bool Vector>
inline void block_distances(const std::uint32_t* block, std::size_t words, const std::uint32_t* q,
                            const std::uint32_t* m, std::uint32_t* d) noexcept {
  constexpr std::size_t L = MotionDatabase::kBlock;
  const std::size_t nw = Words != 0 ? Words : words;
  if constexpr (!Vector) {
    for (std::size_t l = 0; l < L; ++l) d[l] = 0;
    for (std::size_t w = 0; w < nw; ++w) {
      const std::uint32_t qw = q[w];
      const std::uint32_t mw = m[w];
      const std::uint32_t* b = block + w * L;
      for (std::size_t l = 0; l < L; ++l) d[l] += static_cast<std::uint32_t>(std::popcount((b[l] ^ qw) & mw));
    }
  } else {
#if (defined(__GNUC__) || defined(__clang__)) && !defined(DEEPSIG_PORTABLE_KERNELS)
    DbLanes total = {};
#if DEEPSIG_KS_VPOPCNT_
    for (std::size_t w = 0; w < nw; ++w) {
      DbLanes x;
      std::memcpy(&x, block + w * L, sizeof x);
      x = (x ^ q[w]) & m[w];
      total += reinterpret_cast<DbLanes>(_mm512_popcnt_epi32(reinterpret_cast<__m512i>(x)));
    }
#else
    for (std::size_t w0 = 0; w0 < nw; w0 += 31) {
      DbLanes acc = {};
      const std::size_t w1 = (std::min)(nw, w0 + 31);
      for (std::size_t w = w0; w < w1; ++w) {
        DbLanes x;
        std::memcpy(&x, block + w * L, sizeof x);
        x = (x ^ q[w]) & m[w];
        x = x - ((x >> 1) & 0x55555555u);
        x = (x & 0x33333333u) + ((x >> 2) & 0x33333333u);
        acc += (x + (x >> 4)) & 0x0f0f0f0fu;
      }
      const DbLanes t = (acc & 0x00ff00ffu) + ((acc >> 8) & 0x00ff00ffu);
      total += (t & 0xffffu) + (t >> 16);
    }
#endif
    std::memcpy(d, &total, sizeof total);
#endif
  }
}

// k-NN with k <= kDbSmallK: best_d / best_id (capacity k) hold the results found so far in result
// order, `count` of them. A block is skipped when no lane is below the bound (the k-th distance
// once k results are known): a later id with a distance equal to the k-th never displaces it.
// `sigs` may point at any block; ids are first_id + position (first_id a multiple of 16), so a
// batch can scan the database tile by tile and resume each query's state.
template <std::size_t Words>
void scan_knn_small(const std::uint32_t* sigs, std::size_t n, std::size_t words, const std::uint32_t* q,
                    const std::uint32_t* m, std::size_t k, std::uint32_t* best_d, std::uint32_t* best_id,
                    std::size_t& count, std::size_t first_id = 0) noexcept {
  constexpr std::size_t L = MotionDatabase::kBlock;
  const std::size_t nw = Words != 0 ? Words : words;
  std::uint32_t bound = count < k || count == 0 ? kNoBound : best_d[count - 1];  // (count == 0: k == 0)
  const std::size_t blocks = (n + L - 1) / L;
  alignas(64) std::uint32_t d[L];
  // Inserts (dist, id) after every kept entry with a distance <= dist (those have smaller ids).
  const auto insert = [&](std::uint32_t dist, std::size_t id) {
    std::size_t pos = count < k ? count++ : k - 1;
    while (pos > 0 && best_d[pos - 1] > dist) {
      best_d[pos] = best_d[pos - 1];
      best_id[pos] = best_id[pos - 1];
      --pos;
    }
    best_d[pos] = dist;
    best_id[pos] = static_cast<std::uint32_t>(id);
    if (count == k) bound = best_d[k - 1];
  };
  std::size_t b = 0;
#if DEEPSIG_KS_VPOPCNT_ && !defined(DEEPSIG_PORTABLE_KERNELS)
  // The same computation as block_distances<Words, true>, with the broadcast query and mask
  // kept in registers across blocks and the bound compared in one instruction; the generic
  // loop below finishes the last, partial block.
  if constexpr (Words != 0) {
    DbLanes qv[Words];
    DbLanes mv[Words];
    for (std::size_t w = 0; w < Words; ++w) {
      qv[w] = DbLanes{} + q[w];
      mv[w] = DbLanes{} + m[w];
    }
    const std::size_t full = n / L;
    for (; b < full; ++b) {
      const std::uint32_t* block = sigs + b * Words * L;
      DbLanes total = {};
      for (std::size_t w = 0; w < Words; ++w) {
        DbLanes x;
        std::memcpy(&x, block + w * L, sizeof x);
        total += reinterpret_cast<DbLanes>(_mm512_popcnt_epi32(reinterpret_cast<__m512i>((x ^ qv[w]) & mv[w])));
      }
      const __mmask16 hit =
          _mm512_cmplt_epu32_mask(reinterpret_cast<__m512i>(total), _mm512_set1_epi32(static_cast<int>(bound)));
      if (hit == 0) continue;
      std::memcpy(d, &total, sizeof total);
      for (std::size_t l = 0; l < L; ++l) {
        if (d[l] < bound) insert(d[l], first_id + b * L + l);
      }
    }
  }
#endif
  for (; b < blocks; ++b) {
    block_distances<Words, kDbVectorKernel>(sigs + b * nw * L, nw, q, m, d);
    const std::size_t lanes = (std::min)(L, n - b * L);
    for (std::size_t l = lanes; l < L; ++l) d[l] = kNoBound;
    std::uint32_t hit = 0;
    for (std::size_t l = 0; l < L; ++l) hit |= static_cast<std::uint32_t>(d[l] < bound);
    if (hit == 0) continue;
    for (std::size_t l = 0; l < lanes; ++l) {
      if (d[l] < bound) insert(d[l], first_id + b * L + l);
    }
  }
}

// Distances of all n segments into out[0..n).
template <std::size_t Words>
void scan_all(const std::uint32_t* sigs, std::size_t n, std::size_t words, const std::uint32_t* q,
              const std::uint32_t* m, std::uint32_t* out) noexcept {
  constexpr std::size_t L = MotionDatabase::kBlock;
  const std::size_t nw = Words != 0 ? Words : words;
  const std::size_t blocks = (n + L - 1) / L;
  alignas(64) std::uint32_t d[L];
  for (std::size_t b = 0; b < blocks; ++b) {
    block_distances<Words, kDbVectorKernel>(sigs + b * nw * L, nw, q, m, d);
    const std::size_t lanes = (std::min)(L, n - b * L);
    for (std::size_t l = 0; l < lanes; ++l) out[b * L + l] = d[l];
  }
}

}  // namespace detail::db::DEEPSIG_KS_NS_
DEEPSIG_END_NAMESPACE
