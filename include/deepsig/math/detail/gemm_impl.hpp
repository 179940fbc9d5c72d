// deepsig: implementation of gemm.hpp (include gemm.hpp, not this file).
//
// Structure (the GotoBLAS / BLIS loop nest, written as portable C++):
//
//   for each column panel jc of C, nc wide            (B panel kept in L2/L3)
//     for each depth block pc of k, kc deep
//       pack op(B)[pc, jc] into nr-wide micro-panels  (k-major, zero-padded)
//       for each row block ic of C, mc tall           (A block kept in L2)
//         pack op(A)[ic, pc] into mr-tall micro-panels
//         for each nr x mr micro-tile: micro-kernel    (accumulators in registers)
//
// Packing turns all three forms (nn, tn, nt) into the same unit-stride kernel input, so
// only the packing routines know about transposes. The micro-kernel keeps an mr x nr tile
// of accumulators in registers and performs kc rank-1 updates; on the first depth block it
// writes C = alpha * acc + beta * C, on later blocks C += alpha * acc.
//
// Two micro-kernels exist:
//  * the vector kernel (GCC and Clang): GCC vector extensions (`vector_size`), which the
//    compiler lowers to whatever the user's flags allow (SSE2 by default, AVX2 or AVX-512
//    with -march). These are not intrinsics and need no runtime dispatch; they make the
//    register allocation of the accumulators reliable, which plain loops do not (measured:
//    the plain-loop kernel swings between 3 and 220 GFLOP/s with tile shape and compiler).
//  * the plain-loop kernel: fixed-size arrays and loops, for other compilers and
//    everywhere when DEEPSIG_GEMM_SCALAR is defined to 1. The tests run both kernels.
//
// Determinism: tile sizes depend only on S and the compile-time vector width. Threads
// receive disjoint ranges of whole micro-tiles (row ranges start at multiples of mr, column
// ranges at multiples of nr) and run the single-threaded driver on sub-views, so each C
// element sees the same tile, the same depth blocks and the same summation order whatever
// the thread count.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <utility>
#include <thread>
#include <type_traits>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/math/matrix.hpp"

// DEEPSIG_RESTRICT: the packed panels never alias each other or C. Internal; undefined
// at the end of this header unless the user defined it first.
#if !defined(DEEPSIG_RESTRICT)
#define DEEPSIG_GEMM_OWNS_RESTRICT_ 1
#if defined(__GNUC__)
#define DEEPSIG_RESTRICT __restrict__
#elif defined(_MSC_VER)
#define DEEPSIG_RESTRICT __restrict
#else
#define DEEPSIG_RESTRICT
#endif
#endif

#if !defined(DEEPSIG_GEMM_SCALAR)
#define DEEPSIG_GEMM_SCALAR 0
#endif

// The vector kernel needs GCC-style vector extensions (GCC, Clang).
#if defined(__GNUC__) && !DEEPSIG_GEMM_SCALAR
#define DEEPSIG_GEMM_HAVE_VECTOR_KERNEL_ 1
#else
#define DEEPSIG_GEMM_HAVE_VECTOR_KERNEL_ 0
#endif

#if defined(__GNUC__)
#define DEEPSIG_GEMM_UNROLL_ _Pragma("GCC unroll 64")
#else
#define DEEPSIG_GEMM_UNROLL_
#endif

DEEPSIG_BEGIN_NAMESPACE

namespace detail::gemm {

enum class Op : unsigned char { n, t };


/// Widest vector register the compile flags allow, in bytes (compile time, no dispatch).
#if defined(__AVX512F__)
inline constexpr std::size_t kVectorBytes = 64;
#elif defined(__AVX__)
inline constexpr std::size_t kVectorBytes = 32;
#else
inline constexpr std::size_t kVectorBytes = 16;  // SSE2, NEON, or a scalar target
#endif

/// Whether gemm_nn/tn/nt use the vector kernel for S (false: the plain-loop kernel).
/// (A GCC-only switch to the 6 x 16 plain-loop kernel at SSE2 looked faster in isolation
/// but measured 0.4-0.9x Eigen inside bench_gemm, against 0.7-1.2x for the vector kernel.)
template <class S>
inline constexpr bool kUseVectorKernel = DEEPSIG_GEMM_HAVE_VECTOR_KERNEL_ != 0;

/// x86 without AVX has no broadcast load: splatting one element of A into a vector is a
/// scalar load plus a shuffle, and the shuffle competes with the multiplies and adds for
/// the same FP pipes. There the vector kernel's A panels are stored pre-broadcast (every
/// element `lanes` times, i.e. one whole vector), so the kernel reads each with a plain
/// vector load. With AVX the broadcast is a load-port operation (free) and A is packed once.
#if (defined(__SSE2__) || defined(_M_X64)) && !defined(__AVX__)
inline constexpr bool kPreBroadcastA = true;
#else
inline constexpr bool kPreBroadcastA = false;
#endif

/// Blocking of one kernel flavour for scalar type S. All sizes in elements.
template <class S, bool Vector>
struct Tiles {
  static constexpr std::size_t lanes = Vector ? kVectorBytes / sizeof(S) : 1;
  // Copies of each A element in a packed A panel (lanes when pre-broadcast, see above).
  static constexpr std::size_t a_lanes = Vector && kPreBroadcastA ? lanes : 1;
  // Register tile: mr rows x nr columns of accumulators. Two vectors per row; as many rows
  // as the register file holds (32 registers with AVX-512, 16 otherwise: 6 x 2
  // accumulators + 2 B vectors + 2 temporaries), measured on Zen 5. (SSE2 used 4 x 8 up to
  // 0.1; 6 x 8 with pre-broadcast A measured 1.3-1.6x faster.)
  static constexpr std::size_t mr = Vector ? (kVectorBytes == 64 ? 8 : 6) : 6;
  static constexpr std::size_t nr = Vector ? 2 * lanes : 16;
  // Depth of a packed panel: the kc x nr B micro-panel stays in L1 while A streams.
  // kc also fixes the summation order (see the determinism note at the top): changing it
  // changes the last bits of every product with k > kc, and so trained models.
  static constexpr std::size_t kc = 256;
  // Rows of A per packed block (mc x kc in L2), columns of B per packed panel.
  static constexpr std::size_t mc = mr * (96 / mr > 0 ? 96 / mr : 1);
  static constexpr std::size_t nc = nr * (1024 / nr > 0 ? 1024 / nr : 1);
  static_assert(mc % mr == 0 && nc % nr == 0);
};

template <class S>
inline constexpr std::size_t round_up(std::size_t x, std::size_t m) noexcept {
  return (x + m - 1) / m * m;
}

// ---- packing -------------------------------------------------------------------------

// Packs rows [0, mb) x depth [0, kb) of op(A) (a already offset to the block) into
// micro-panels of MR rows: panel q holds dst[q*MR*kb + p*MR + i] = op(A)(q*MR + i, p),
// rows past mb zero-filled.
template <class S, std::size_t MR>
void pack_a(const S* a, std::size_t lda, Op op, std::size_t mb, std::size_t kb, S* DEEPSIG_RESTRICT dst) noexcept {
  for (std::size_t i0 = 0; i0 < mb; i0 += MR) {
    const std::size_t rows = (std::min)(MR, mb - i0);
    if (op == Op::n) {
      // Read along rows (unit stride), write with stride MR.
      for (std::size_t i = 0; i < rows; ++i) {
        const S* src = a + (i0 + i) * lda;
        for (std::size_t p = 0; p < kb; ++p) dst[p * MR + i] = src[p];
      }
    } else {
      for (std::size_t p = 0; p < kb; ++p) {
        const S* src = a + p * lda + i0;
        for (std::size_t i = 0; i < rows; ++i) dst[p * MR + i] = src[i];
      }
    }
    if (rows < MR)
      for (std::size_t p = 0; p < kb; ++p)
        for (std::size_t i = rows; i < MR; ++i) dst[p * MR + i] = S(0);
    dst += MR * kb;
  }
}

// Packs depth [0, kb) x columns [0, nb) of op(B) into micro-panels of NR columns:
// dst[q*NR*kb + p*NR + j] = op(B)(p, q*NR + j), columns past nb zero-filled.
template <class S, std::size_t NR>
void pack_b(const S* b, std::size_t ldb, Op op, std::size_t kb, std::size_t nb, S* DEEPSIG_RESTRICT dst) noexcept {
  for (std::size_t j0 = 0; j0 < nb; j0 += NR) {
    const std::size_t cols = (std::min)(NR, nb - j0);
    if (op == Op::n) {
      for (std::size_t p = 0; p < kb; ++p) {
        const S* src = b + p * ldb + j0;
        S* out = dst + p * NR;
        if (cols == NR) {
          for (std::size_t j = 0; j < NR; ++j) out[j] = src[j];
        } else {
          for (std::size_t j = 0; j < cols; ++j) out[j] = src[j];
          for (std::size_t j = cols; j < NR; ++j) out[j] = S(0);
        }
      }
    } else {
      for (std::size_t j = 0; j < cols; ++j) {
        const S* src = b + (j0 + j) * ldb;
        for (std::size_t p = 0; p < kb; ++p) dst[p * NR + j] = src[p];
      }
      if (cols < NR)
        for (std::size_t p = 0; p < kb; ++p)
          for (std::size_t j = cols; j < NR; ++j) dst[p * NR + j] = S(0);
    }
    dst += NR * kb;
  }
}

// ---- micro-kernels -------------------------------------------------------------------

// Writes an MR x NR accumulator tile (row-major in `acc`) into the top-left rows x cols of
// C. first: C = alpha * acc + beta * C (beta == 0: C is not read); else C += alpha * acc.
template <class S, std::size_t NR>
void store_tile(const S* acc, std::size_t rows, std::size_t cols, S* c, std::size_t ldc, S alpha, S beta,
                bool first) noexcept {
  for (std::size_t i = 0; i < rows; ++i) {
    S* ci = c + i * ldc;
    const S* ai = acc + i * NR;
    if (!first) {
      for (std::size_t j = 0; j < cols; ++j) ci[j] += alpha * ai[j];
    } else if (beta == S(0)) {
      for (std::size_t j = 0; j < cols; ++j) ci[j] = alpha * ai[j];
    } else {
      for (std::size_t j = 0; j < cols; ++j) ci[j] = alpha * ai[j] + beta * ci[j];
    }
  }
}

// Plain-loop kernel: acc[i][j] += a[p][i] * b[p][j] for p < kb.
template <class S, std::size_t MR, std::size_t NR>
void kernel_loops(std::size_t kb, const S* DEEPSIG_RESTRICT ap, const S* DEEPSIG_RESTRICT bp, S* c, std::size_t ldc,
                  std::size_t rows, std::size_t cols, S alpha, S beta, bool first) noexcept {
  S acc[MR][NR] = {};
  for (std::size_t p = 0; p < kb; ++p) {
    const S* a = ap + p * MR;
    const S* b = bp + p * NR;
    DEEPSIG_GEMM_UNROLL_ for (std::size_t i = 0; i < MR; ++i) {
      DEEPSIG_GEMM_UNROLL_ for (std::size_t j = 0; j < NR; ++j) acc[i][j] += a[i] * b[j];
    }
  }
  store_tile<S, NR>(&acc[0][0], rows, cols, c, ldc, alpha, beta, first);
}

#if defined(__GNUC__)
// Vector kernel: the accumulators are an MR x (NR / lanes) array of compiler vectors.
// memcpy expresses unaligned loads and stores without aliasing questions; it compiles to
// single vector moves.
template <class S, std::size_t MR, std::size_t NR>
void kernel_vector(std::size_t kb, const S* DEEPSIG_RESTRICT ap, const S* DEEPSIG_RESTRICT bp, S* c, std::size_t ldc,
                   std::size_t rows, std::size_t cols, S alpha, S beta, bool first) noexcept {
  typedef S V __attribute__((vector_size(kVectorBytes)));  // NOLINT(modernize-use-using)
  constexpr std::size_t L = kVectorBytes / sizeof(S);
  constexpr std::size_t NV = NR / L;
  static_assert(NR % L == 0);
  V acc[MR][NV];
  for (std::size_t i = 0; i < MR; ++i)
    for (std::size_t j = 0; j < NV; ++j) acc[i][j] = V{};
  for (std::size_t p = 0; p < kb; ++p) {
    V b[NV];
    for (std::size_t j = 0; j < NV; ++j) std::memcpy(&b[j], bp + p * NR + j * L, sizeof(V));
    for (std::size_t i = 0; i < MR; ++i) {
      const V a = V{} + ap[p * MR + i];
      for (std::size_t j = 0; j < NV; ++j) acc[i][j] += a * b[j];
    }
  }
  if (rows == MR && cols == NR) {
    const V va = V{} + alpha;
    const V vb = V{} + beta;
    for (std::size_t i = 0; i < MR; ++i) {
      S* ci = c + i * ldc;
      for (std::size_t j = 0; j < NV; ++j) {
        V cv;
        if (!first) {
          std::memcpy(&cv, ci + j * L, sizeof(V));
          cv += va * acc[i][j];
        } else if (beta == S(0)) {
          cv = va * acc[i][j];
        } else {
          std::memcpy(&cv, ci + j * L, sizeof(V));
          cv = va * acc[i][j] + vb * cv;
        }
        std::memcpy(ci + j * L, &cv, sizeof(V));
      }
    }
  } else {
    // Edge tile (only at the bottom or right border of C): spill and store the valid part.
    alignas(kVectorBytes) S tile[MR * NR];
    for (std::size_t i = 0; i < MR; ++i)
      for (std::size_t j = 0; j < NV; ++j) std::memcpy(tile + i * NR + j * L, &acc[i][j], sizeof(V));
    store_tile<S, NR>(tile, rows, cols, c, ldc, alpha, beta, first);
  }
}
#endif

// ---- driver --------------------------------------------------------------------------

// Scratch for the packed panels: a stack buffer for small products, otherwise a
// per-thread buffer that grows to the largest request and is reused by later calls on the
// same thread (worker threads of a call start with an empty one).
inline constexpr std::size_t kStackScratchBytes = 16 * 1024;

inline unsigned char* thread_scratch(std::size_t bytes) {
  thread_local std::vector<unsigned char> buffer;
  if (buffer.size() < bytes + 64) buffer.resize(bytes + 64);
  auto addr = reinterpret_cast<std::uintptr_t>(buffer.data());
  return buffer.data() + ((64 - addr % 64) % 64);
}

// C (m x n) = beta * C + alpha * op(A) * op(B), on the calling thread. a, b, c point at
// element (0, 0) of op's operand; lda, ldb, ldc are row strides in elements.
template <class S, bool Vector>
void run_single(const S* a, std::size_t lda, Op ta, const S* b, std::size_t ldb, Op tb, S* c, std::size_t ldc,
                std::size_t m, std::size_t n, std::size_t k, S alpha, S beta) {
  using T = Tiles<S, Vector>;
  constexpr std::size_t MR = T::mr, NR = T::nr;
  if (m == 0 || n == 0) return;
  if (k == 0) {
    // Nothing to multiply: C = beta * C (beta == 0 clears without reading).
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t j = 0; j < n; ++j) c[i * ldc + j] = beta == S(0) ? S(0) : beta * c[i * ldc + j];
    return;
  }
  const std::size_t kcap = (std::min)(k, T::kc);
  const std::size_t a_elems = round_up<S>((std::min)(m, T::mc), MR) * kcap;
  const std::size_t b_elems = round_up<S>((std::min)(n, T::nc), NR) * kcap;
  const std::size_t bytes = (a_elems + b_elems) * sizeof(S);
  alignas(64) unsigned char stack[kStackScratchBytes];
  unsigned char* raw = bytes <= kStackScratchBytes ? stack : thread_scratch(bytes);
  S* pa = reinterpret_cast<S*>(raw);
  S* pb = pa + a_elems;
  // Element (i, p) of op(A) and (p, j) of op(B) as pointers.
  auto a_at = [&](std::size_t i, std::size_t p) { return ta == Op::n ? a + i * lda + p : a + p * lda + i; };
  auto b_at = [&](std::size_t p, std::size_t j) { return tb == Op::n ? b + p * ldb + j : b + j * ldb + p; };

  for (std::size_t jc = 0; jc < n; jc += T::nc) {
    const std::size_t nb = (std::min)(T::nc, n - jc);
    for (std::size_t pc = 0; pc < k; pc += T::kc) {
      const std::size_t kb = (std::min)(T::kc, k - pc);
      const bool first = pc == 0;
      pack_b<S, NR>(b_at(pc, jc), ldb, tb, kb, nb, pb);
      for (std::size_t ic = 0; ic < m; ic += T::mc) {
        const std::size_t mb = (std::min)(T::mc, m - ic);
        pack_a<S, MR>(a_at(ic, pc), lda, ta, mb, kb, pa);
        for (std::size_t jr = 0; jr < nb; jr += NR) {
          const std::size_t cols = (std::min)(NR, nb - jr);
          const S* bpanel = pb + (jr / NR) * NR * kb;
          for (std::size_t ir = 0; ir < mb; ir += MR) {
            const std::size_t rows = (std::min)(MR, mb - ir);
            S* ctile = c + (ic + ir) * ldc + jc + jr;
            const S* apanel = pa + (ir / MR) * MR * kb;
            if constexpr (Vector) {
#if defined(__GNUC__)
              kernel_vector<S, MR, NR>(kb, apanel, bpanel, ctile, ldc, rows, cols, alpha, beta, first);
#else
              static_assert(!Vector, "the vector kernel needs GCC-style vector extensions");
#endif
            } else {
              kernel_loops<S, MR, NR>(kb, apanel, bpanel, ctile, ldc, rows, cols, alpha, beta, first);
            }
          }
        }
      }
    }
  }
}

template <class S>
void check_shapes([[maybe_unused]] MatrixView<const S> a, [[maybe_unused]] Op ta, [[maybe_unused]] MatrixView<const S> b,
                  [[maybe_unused]] Op tb, [[maybe_unused]] MatrixView<S> c) noexcept {
  [[maybe_unused]] const std::size_t m = ta == Op::n ? a.rows() : a.cols();
  [[maybe_unused]] const std::size_t ka = ta == Op::n ? a.cols() : a.rows();
  [[maybe_unused]] const std::size_t kb = tb == Op::n ? b.rows() : b.cols();
  [[maybe_unused]] const std::size_t n = tb == Op::n ? b.cols() : b.rows();
  DEEPSIG_ASSERT(ka == kb);
  DEEPSIG_ASSERT(c.rows() == m && c.cols() == n);
}

/// Products smaller than this many multiply-adds run on the calling thread whatever
/// GemmOptions::threads says: starting a thread costs more than they take.
inline constexpr std::size_t kMinParallelMacs = std::size_t{1} << 18;

/// The blocked product with an explicit kernel flavour (the tests call both).
template <class S, bool Vector>
void product_with(MatrixView<const S> a, Op ta, MatrixView<const S> b, Op tb, MatrixView<S> c, S alpha, S beta,
                  GemmOptions opt) {
  static_assert(std::is_floating_point_v<S>, "gemm: S must be a floating-point type");
  check_shapes(a, ta, b, tb, c);
  using T = Tiles<S, Vector>;
  const std::size_t m = c.rows(), n = c.cols();
  const std::size_t k = ta == Op::n ? a.cols() : a.rows();
  auto run = [&](std::size_t i0, std::size_t mi, std::size_t j0, std::size_t nj) {
    const S* pa = mi == 0 ? a.data() : (ta == Op::n ? a.data() + i0 * a.stride() : a.data() + i0);
    const S* pb = nj == 0 ? b.data() : (tb == Op::n ? b.data() + j0 : b.data() + j0 * b.stride());
    run_single<S, Vector>(pa, a.stride(), ta, pb, b.stride(), tb, c.data() + i0 * c.stride() + j0, c.stride(), mi,
                          nj, k, alpha, beta);
  };
  const std::size_t tiles_m = (m + T::mr - 1) / T::mr;
  const std::size_t tiles_n = (n + T::nr - 1) / T::nr;
  const bool split_rows = tiles_m >= tiles_n;
  const std::size_t tiles = split_rows ? tiles_m : tiles_n;
  std::size_t workers = (std::min)(static_cast<std::size_t>(opt.threads), tiles);
  if (m * n * k < kMinParallelMacs) workers = 1;
  if (workers <= 1) {
    run(0, m, 0, n);
    return;
  }
  // Whole micro-tiles per worker, as even as possible; worker 0 is the calling thread.
  auto range = [&](std::size_t w) {
    const std::size_t t0 = tiles * w / workers, t1 = tiles * (w + 1) / workers;
    const std::size_t unit = split_rows ? T::mr : T::nr;
    const std::size_t extent = split_rows ? m : n;
    const std::size_t begin = t0 * unit;
    return std::pair<std::size_t, std::size_t>{begin, (std::min)(t1 * unit, extent) - begin};
  };
  {
    std::vector<std::jthread> pool;
    pool.reserve(workers - 1);
    for (std::size_t w = 1; w < workers; ++w) {
      // (Plain variables: Clang 14 cannot capture structured bindings.)
      const std::pair<std::size_t, std::size_t> r = range(w);
      const std::size_t begin = r.first, count = r.second;
      if (split_rows)
        pool.emplace_back([=] { run(begin, count, 0, n); });
      else
        pool.emplace_back([=] { run(0, m, begin, count); });
    }
    const auto [begin, count] = range(0);
    if (split_rows)
      run(begin, count, 0, n);
    else
      run(0, m, begin, count);
  }  // jthreads join here
}

template <class S>
void product(MatrixView<const S> a, Op ta, MatrixView<const S> b, Op tb, MatrixView<S> c, S alpha, S beta,
             GemmOptions opt) {
  product_with<S, kUseVectorKernel<S>>(a, ta, b, tb, c, alpha, beta, opt);
}

template <class S>
void reference(MatrixView<const S> a, Op ta, MatrixView<const S> b, Op tb, MatrixView<S> c, S alpha, S beta) noexcept {
  check_shapes(a, ta, b, tb, c);
  const std::size_t k = ta == Op::n ? a.cols() : a.rows();
  for (std::size_t i = 0; i < c.rows(); ++i) {
    for (std::size_t j = 0; j < c.cols(); ++j) {
      S acc{};
      for (std::size_t p = 0; p < k; ++p) {
        const S x = ta == Op::n ? a.data()[i * a.stride() + p] : a.data()[p * a.stride() + i];
        const S y = tb == Op::n ? b.data()[p * b.stride() + j] : b.data()[j * b.stride() + p];
        acc += x * y;
      }
      S& out = c.data()[i * c.stride() + j];
      out = beta == S(0) ? alpha * acc : alpha * acc + beta * out;
    }
  }
}

}  // namespace detail::gemm

template <class S>
void gemm_nn(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b, MatrixView<S> c,
             std::type_identity_t<S> alpha, std::type_identity_t<S> beta, GemmOptions opt) {
  detail::gemm::product<S>(a, detail::gemm::Op::n, b, detail::gemm::Op::n, c, alpha, beta, opt);
}
template <class S>
void gemm_tn(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b, MatrixView<S> c,
             std::type_identity_t<S> alpha, std::type_identity_t<S> beta, GemmOptions opt) {
  detail::gemm::product<S>(a, detail::gemm::Op::t, b, detail::gemm::Op::n, c, alpha, beta, opt);
}
template <class S>
void gemm_nt(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b, MatrixView<S> c,
             std::type_identity_t<S> alpha, std::type_identity_t<S> beta, GemmOptions opt) {
  detail::gemm::product<S>(a, detail::gemm::Op::n, b, detail::gemm::Op::t, c, alpha, beta, opt);
}
template <class S>
void gemm_reference_nn(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b,
                       MatrixView<S> c, std::type_identity_t<S> alpha, std::type_identity_t<S> beta, GemmOptions) {
  detail::gemm::reference<S>(a, detail::gemm::Op::n, b, detail::gemm::Op::n, c, alpha, beta);
}
template <class S>
void gemm_reference_tn(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b,
                       MatrixView<S> c, std::type_identity_t<S> alpha, std::type_identity_t<S> beta, GemmOptions) {
  detail::gemm::reference<S>(a, detail::gemm::Op::t, b, detail::gemm::Op::n, c, alpha, beta);
}
template <class S>
void gemm_reference_nt(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b,
                       MatrixView<S> c, std::type_identity_t<S> alpha, std::type_identity_t<S> beta, GemmOptions) {
  detail::gemm::reference<S>(a, detail::gemm::Op::n, b, detail::gemm::Op::t, c, alpha, beta);
}

DEEPSIG_END_NAMESPACE

#undef DEEPSIG_GEMM_HAVE_VECTOR_KERNEL_
#undef DEEPSIG_GEMM_UNROLL_
#if defined(DEEPSIG_GEMM_OWNS_RESTRICT_)
#undef DEEPSIG_RESTRICT
#undef DEEPSIG_GEMM_OWNS_RESTRICT_
#endif
