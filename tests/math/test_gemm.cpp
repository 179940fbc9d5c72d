// Tests for deepsig/math/gemm.hpp: the blocked products (vector and plain-loop kernels)
// against the reference triple loop on seeded random shapes, strided views, alpha/beta
// variants, every edge-tile variant, bit-identical results across thread counts, and
// PackedMatrix products bit-identical to the unpacked ones.
#include <deepsig/math/gemm.hpp>

#include <gtest/gtest.h>

#include "isa/kernel_sets.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace {

using deepsig::GemmOptions;
using deepsig::Matrix;
using deepsig::MatrixView;
namespace dg = deepsig::detail::gemm;

enum class Form { nn, tn, nt };

// Every test of the suite runs once per kernel set the CPU supports (KernelSets/Gemm.*/avx2).
class Gemm : public deepsig_test::KernelSetTest {};
DEEPSIG_TEST_ALL_KERNEL_SETS(Gemm);

const char* name(Form f) { return f == Form::nn ? "nn" : (f == Form::tn ? "tn" : "nt"); }

template <class S>
void fill_random(MatrixView<S> m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t r = 0; r < m.rows(); ++r)
    for (S& x : m.row(r)) x = static_cast<S>(u(rng));
}

// Operands of one product, stored inside larger parents (offset 1 row, 2 columns, 3 extra
// columns of stride) so every view is strided and the parents' borders can be checked.
template <class S>
struct Problem {
  Form form;
  std::size_t m, n, k;
  Matrix<S> pa, pb, pc;  // parents
  MatrixView<const S> a, b;
  MatrixView<S> c;

  Problem(Form f, std::size_t m_, std::size_t n_, std::size_t k_, std::mt19937& rng) : form(f), m(m_), n(n_), k(k_) {
    const std::size_t ar = f == Form::tn ? k : m, ac = f == Form::tn ? m : k;
    const std::size_t br = f == Form::nt ? n : k, bc = f == Form::nt ? k : n;
    pa = Matrix<S>(ar + 2, ac + 5);
    pb = Matrix<S>(br + 2, bc + 5);
    pc = Matrix<S>(m + 2, n + 5);
    fill_random(pa.view(), rng);
    fill_random(pb.view(), rng);
    fill_random(pc.view(), rng);
    a = pa.view().block(1, 2, ar, ac);
    b = pb.view().block(1, 2, br, bc);
    c = pc.view().block(1, 2, m, n);
  }
};

template <class S>
void run_fast(Form f, MatrixView<const S> a, MatrixView<const S> b, MatrixView<S> c, S alpha, S beta, GemmOptions o) {
  switch (f) {
    case Form::nn: deepsig::gemm_nn(a, b, c, alpha, beta, o); break;
    case Form::tn: deepsig::gemm_tn(a, b, c, alpha, beta, o); break;
    case Form::nt: deepsig::gemm_nt(a, b, c, alpha, beta, o); break;
  }
}

template <class S, bool Vector>
void run_kernel(Form f, MatrixView<const S> a, MatrixView<const S> b, MatrixView<S> c, S alpha, S beta, GemmOptions o) {
  const dg::Op ta = f == Form::tn ? dg::Op::t : dg::Op::n;
  const dg::Op tb = f == Form::nt ? dg::Op::t : dg::Op::n;
  dg::product_with<S, Vector>(deepsig::active_kernel_set(), a, ta, b, tb, c, alpha, beta, o);
}

template <class S>
void run_reference(Form f, MatrixView<const S> a, MatrixView<const S> b, MatrixView<S> c, S alpha, S beta) {
  switch (f) {
    case Form::nn: deepsig::gemm_reference_nn(a, b, c, alpha, beta); break;
    case Form::tn: deepsig::gemm_reference_tn(a, b, c, alpha, beta); break;
    case Form::nt: deepsig::gemm_reference_nt(a, b, c, alpha, beta); break;
  }
}

// Element-wise comparison with a tolerance that grows with k: both sides sum k products of
// magnitude <= |alpha| in different orders.
template <class S>
void expect_close(const Matrix<S>& got, const Matrix<S>& want, std::size_t k, double scale, const std::string& what) {
  const double eps = static_cast<double>(std::numeric_limits<S>::epsilon());
  const double tol = 4.0 * eps * static_cast<double>(k + 2) * scale;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < got.size() && bad < 5; ++i) {
    const double d = std::fabs(static_cast<double>(got.data()[i]) - static_cast<double>(want.data()[i]));
    if (!(d <= tol)) {
      ++bad;
      ADD_FAILURE() << what << ": element " << i << " got " << got.data()[i] << " want " << want.data()[i]
                    << " (tol " << tol << ")";
    }
  }
}

// Runs one problem with the given runner and compares the whole parent of C (so elements
// outside C's block must be bit-identical to the reference's, i.e. untouched).
template <class S, class Runner>
void check_problem(Form f, std::size_t m, std::size_t n, std::size_t k, S alpha, S beta, std::mt19937& rng,
                   Runner run) {
  Problem<S> p(f, m, n, k, rng);
  Matrix<S> want = p.pc;
  const Matrix<S> before = p.pc;
  MatrixView<S> want_c = want.view().block(1, 2, m, n);
  run_reference<S>(f, p.a, p.b, want_c, alpha, beta);
  run(f, p.a, p.b, p.c, alpha, beta);
  const std::string what = std::string(name(f)) + " m=" + std::to_string(m) + " n=" + std::to_string(n) +
                           " k=" + std::to_string(k) + " alpha=" + std::to_string(alpha) +
                           " beta=" + std::to_string(beta);
  const double scale = std::fabs(static_cast<double>(alpha)) + std::fabs(static_cast<double>(beta));
  expect_close(p.pc, want, k, scale, what);
  for (std::size_t r = 0; r < m + 2; ++r)
    for (std::size_t c = 0; c < n + 5; ++c)
      if (r < 1 || r >= m + 1 || c < 2 || c >= n + 2) {
        EXPECT_EQ(p.pc(r, c), before(r, c)) << what << ": outside element " << r << "," << c << " changed";
      }
}

const std::size_t kSizes[] = {1, 7, 33, 750};

template <class S, class Runner>
void sweep_sizes(Runner run, unsigned seed) {
  std::mt19937 rng(seed);
  for (Form f : {Form::nn, Form::tn, Form::nt})
    for (std::size_t m : kSizes)
      for (std::size_t n : kSizes)
        for (std::size_t k : kSizes) {
          // 750^3 in the reference loop is slow under sanitizers; every other mix is run.
          if (m == 750 && n == 750 && k == 750) continue;
          check_problem<S>(f, m, n, k, S(1), S(1), rng, run);
        }
}

TEST_P(Gemm, AllSizeMixesFloat) {
  sweep_sizes<float>(
      [](Form f, MatrixView<const float> a, MatrixView<const float> b, MatrixView<float> c, float al, float be) {
        run_fast<float>(f, a, b, c, al, be, {});
      },
      1u);
}

TEST_P(Gemm, AllSizeMixesDouble) {
  sweep_sizes<double>(
      [](Form f, MatrixView<const double> a, MatrixView<const double> b, MatrixView<double> c, double al, double be) {
        run_fast<double>(f, a, b, c, al, be, {});
      },
      2u);
}

TEST_P(Gemm, PlainLoopKernelAllSizeMixes) {
  sweep_sizes<float>(
      [](Form f, MatrixView<const float> a, MatrixView<const float> b, MatrixView<float> c, float al, float be) {
        run_kernel<float, false>(f, a, b, c, al, be, {});
      },
      3u);
}

TEST_P(Gemm, PlainLoopKernelAllSizeMixesDouble) {
  sweep_sizes<double>(
      [](Form f, MatrixView<const double> a, MatrixView<const double> b, MatrixView<double> c, double al, double be) {
        run_kernel<double, false>(f, a, b, c, al, be, {});
      },
      6u);
}

#if defined(__GNUC__)
// The default kernel depends on the compiler; both kernels are checked explicitly.
TEST_P(Gemm, VectorKernelAllSizeMixes) {
  sweep_sizes<float>(
      [](Form f, MatrixView<const float> a, MatrixView<const float> b, MatrixView<float> c, float al, float be) {
        run_kernel<float, true>(f, a, b, c, al, be, {});
      },
      7u);
  sweep_sizes<double>(
      [](Form f, MatrixView<const double> a, MatrixView<const double> b, MatrixView<double> c, double al, double be) {
        run_kernel<double, true>(f, a, b, c, al, be, {});
      },
      4u);
}
#endif

TEST_P(Gemm, AlphaBetaVariants) {
  std::mt19937 rng(5);
  const float alphas[] = {1.0f, -0.5f, 0.0f, 2.0f};
  const float betas[] = {1.0f, 0.0f, 0.25f, -1.0f};
  for (Form f : {Form::nn, Form::tn, Form::nt})
    for (float al : alphas)
      for (float be : betas)
        for (std::size_t k : {std::size_t{0}, std::size_t{5}, std::size_t{300}, std::size_t{600}})  // 0, < kc, > kc
          check_problem<float>(f, 37, 45, k, al, be, rng,
                               [](Form ff, MatrixView<const float> a, MatrixView<const float> b, MatrixView<float> c,
                                  float a1, float b1) { run_fast<float>(ff, a, b, c, a1, b1, {}); });
}

TEST_P(Gemm, BetaZeroIgnoresNaNInC) {
  Matrix<float> a(9, 11, 1.0f), b(11, 35, 0.5f);
  Matrix<float> c(9, 35, std::numeric_limits<float>::quiet_NaN());
  deepsig::gemm_nn(a, b, c, 2.0f, 0.0f);
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_EQ(c.data()[i], 11.0f);
  Matrix<float> r(9, 35, std::numeric_limits<float>::quiet_NaN());
  deepsig::gemm_reference_nn(a, b, r, 2.0f, 0.0f);
  EXPECT_EQ(r, c);
}

TEST_P(Gemm, EmptyDimensions) {
  Matrix<float> a(0, 5), b(5, 3), c(0, 3);
  deepsig::gemm_nn(a, b, c);  // nothing to do
  EXPECT_TRUE(c.empty());
  Matrix<float> a2(4, 0), b2(0, 3), c2(4, 3, 2.0f);
  deepsig::gemm_nn(a2, b2, c2, 1.0f, 0.5f);  // k == 0: C = beta * C
  for (std::size_t i = 0; i < c2.size(); ++i) EXPECT_EQ(c2.data()[i], 1.0f);
  deepsig::gemm_nn(a2, b2, c2, 1.0f, 0.0f);
  for (std::size_t i = 0; i < c2.size(); ++i) EXPECT_EQ(c2.data()[i], 0.0f);
}

// Results must not depend on the thread count, bit for bit: same model for the same seed.
template <class S>
void check_threads_bit_identical(Form f, std::size_t m, std::size_t n, std::size_t k, unsigned seed) {
  std::mt19937 rng(seed);
  Problem<S> p(f, m, n, k, rng);
  Matrix<S> c1 = p.pc, c2 = p.pc, c3 = p.pc, c4 = p.pc, c5 = p.pc;
  run_fast<S>(f, p.a, p.b, c1.view().block(1, 2, m, n), S(0.75), S(-0.5), {1});
  run_fast<S>(f, p.a, p.b, c2.view().block(1, 2, m, n), S(0.75), S(-0.5), {2});
  run_fast<S>(f, p.a, p.b, c3.view().block(1, 2, m, n), S(0.75), S(-0.5), {3});
  // Reusable workers split from a lower size than per-call threads: these shapes split here
  // even where the per-call runs above stay on the caller.
  deepsig::GemmWorkers w2(2), w3(3);
  const auto splits = dg::parallel_products().load();
  run_fast<S>(f, p.a, p.b, c4.view().block(1, 2, m, n), S(0.75), S(-0.5), {2, &w2});
  run_fast<S>(f, p.a, p.b, c5.view().block(1, 2, m, n), S(0.75), S(-0.5), {3, &w3});
  EXPECT_EQ(dg::parallel_products().load(), splits + 2) << "the worker runs must split";
  EXPECT_TRUE(c1 == c2) << name(f) << " " << m << "x" << n << "x" << k << ": 1 vs 2 threads differ";
  EXPECT_TRUE(c1 == c3) << name(f) << " " << m << "x" << n << "x" << k << ": 1 vs 3 threads differ";
  EXPECT_TRUE(c1 == c4) << name(f) << " " << m << "x" << n << "x" << k << ": 1 thread vs 2 workers differ";
  EXPECT_TRUE(c1 == c5) << name(f) << " " << m << "x" << n << "x" << k << ": 1 thread vs 3 workers differ";
  // And the threaded result is still right.
  Matrix<S> want = p.pc;
  run_reference<S>(f, p.a, p.b, want.view().block(1, 2, m, n), S(0.75), S(-0.5));
  expect_close(c2, want, k, 1.25, std::string("threads=2 ") + name(f));
}

TEST_P(Gemm, ThreadCountDoesNotChangeBits) {
  unsigned seed = 10;
  for (Form f : {Form::nn, Form::tn, Form::nt}) {
    check_threads_bit_identical<float>(f, 750, 200, 300, seed++);  // splits rows
    check_threads_bit_identical<float>(f, 33, 750, 300, seed++);   // splits columns
    check_threads_bit_identical<float>(f, 101, 97, 601, seed++);   // ragged edges, k > kc
    check_threads_bit_identical<double>(f, 257, 129, 77, seed++);
  }
}

TEST_P(Gemm, OwningAndFixedMatricesAsOperands) {
  Matrix<double> a(2, 3), b(3, 2), c(2, 2);
  for (std::size_t i = 0; i < 6; ++i) {
    a.data()[i] = static_cast<double>(i + 1);  // [1 2 3; 4 5 6]
    b.data()[i] = static_cast<double>(i % 2);  // [0 1; 0 1; 0 1]
  }
  deepsig::gemm_nn(a, b, c, 1.0, 0.0);
  EXPECT_EQ(c(0, 0), 0.0);
  EXPECT_EQ(c(0, 1), 6.0);
  EXPECT_EQ(c(1, 1), 15.0);
  deepsig::FixedMatrix<double, 2, 2> f;
  deepsig::gemm_tn(a.view().block(0, 0, 2, 2), c, f, 1.0, 0.0);  // [1 4; 2 5]^T-ish check
  // A^T C with A[:, 0:2] = [1 2; 4 5], C = [0 6; 0 15]: row 0 = [0, 1*6 + 4*15]
  EXPECT_EQ(f(0, 1), 66.0);
  EXPECT_EQ(f(1, 1), 2.0 * 6 + 5.0 * 15);
  EXPECT_EQ(f(0, 0), 0.0);
}

// Every micro-tile variant (full, half height, half width, both; pre-broadcast A at SSE2)
// at every ISA: m and n around the multiples of the register tiles (4..8 rows, 8..32
// columns), k below and above kc.
TEST_P(Gemm, EdgeTileVariants) {
  std::mt19937 rng(21);
  const std::size_t ms[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 12, 13, 17};
  const std::size_t ns[] = {1, 4, 8, 9, 15, 16, 17, 24, 31, 32, 33, 48, 63};
  for (Form f : {Form::nn, Form::tn, Form::nt})
    for (std::size_t m : ms)
      for (std::size_t n : ns)
        for (std::size_t k : {std::size_t{19}, std::size_t{257}}) {
          check_problem<float>(f, m, n, k, 0.5f, 0.25f, rng,
                               [](Form ff, MatrixView<const float> a, MatrixView<const float> b, MatrixView<float> c,
                                  float a1, float b1) { run_fast<float>(ff, a, b, c, a1, b1, {}); });
          if (n % 3 == 0)
            check_problem<double>(f, m, n, k, 1.0, 1.0, rng,
                                  [](Form ff, MatrixView<const double> a, MatrixView<const double> b,
                                     MatrixView<double> c, double a1, double b1) {
                                    run_fast<double>(ff, a, b, c, a1, b1, {});
                                  });
        }
}

// A product with op(B) packed must give exactly the bits of the unpacked call (RBM training
// relies on it: same seed, same model, whether or not W is packed), for nn (pack),
// nt (pack_transposed, then gemm_nn) and tn (pack, then gemm_tn), with strided views, ragged
// edges, k above kc, beta != 0 and any thread count. Elements outside C's block stay intact.
template <class S>
void check_packed(Form f, std::size_t m, std::size_t n, std::size_t k, unsigned threads, std::mt19937& rng) {
  Problem<S> p(f, m, n, k, rng);
  Matrix<S> want = p.pc;
  run_fast<S>(f, p.a, p.b, want.view().block(1, 2, m, n), S(0.75), S(-0.5), {threads});
  deepsig::PackedMatrix<S> packed;
  if (f == Form::nt)
    packed.pack_transposed(p.b);
  else
    packed.pack(p.b);
  EXPECT_EQ(packed.rows(), k);
  EXPECT_EQ(packed.cols(), n);
  if (f == Form::tn)
    deepsig::gemm_tn(p.a, packed, p.c, S(0.75), S(-0.5), GemmOptions{threads});
  else
    deepsig::gemm_nn(p.a, packed, p.c, S(0.75), S(-0.5), GemmOptions{threads});
  EXPECT_TRUE(p.pc == want) << "packed " << name(f) << " " << m << "x" << n << "x" << k << " threads " << threads
                            << " differs from the unpacked product";
}

TEST_P(Gemm, PackedMatrixMatchesUnpackedBits) {
  std::mt19937 rng(31);
  for (Form f : {Form::nn, Form::tn, Form::nt}) {
    for (std::size_t m : {std::size_t{1}, std::size_t{33}, std::size_t{100}})
      for (std::size_t n : {std::size_t{1}, std::size_t{17}, std::size_t{200}})
        for (std::size_t k : {std::size_t{0}, std::size_t{7}, std::size_t{600}}) check_packed<float>(f, m, n, k, 1, rng);
    check_packed<float>(f, 750, 200, 300, 2, rng);  // splits rows
    check_packed<float>(f, 33, 750, 300, 2, rng);   // splits columns: packed panel offsets
    check_packed<float>(f, 101, 97, 601, 3, rng);
    check_packed<double>(f, 57, 45, 300, 1, rng);
  }
}

TEST_P(Gemm, PackedMatrixRepackReusesBufferCorrectly) {
  std::mt19937 rng(41);
  Matrix<float> big(300, 70), small(9, 5), a(4, 9), c(4, 5), want(4, 5);
  fill_random(big.view(), rng);
  fill_random(small.view(), rng);
  fill_random(a.view(), rng);
  deepsig::PackedMatrix<float> packed;
  EXPECT_EQ(packed.rows(), 0u);
  EXPECT_EQ(packed.cols(), 0u);
  packed.pack(big);
  packed.pack(small);  // smaller than the buffer: must not read stale panels
  EXPECT_EQ(packed.rows(), 9u);
  EXPECT_EQ(packed.cols(), 5u);
  deepsig::gemm_nn(a, packed, c, 1.0f, 0.0f);
  deepsig::gemm_nn(a, small, want, 1.0f, 0.0f);
  EXPECT_EQ(c, want);
  // And after changing the source, the old packing is what is used until the next pack.
  small(0, 0) += 1.0f;
  deepsig::gemm_nn(a, packed, c, 1.0f, 0.0f);
  EXPECT_EQ(c, want);
  packed.pack(small);
  deepsig::gemm_nn(a, packed, c, 1.0f, 0.0f);
  deepsig::gemm_nn(a, small, want, 1.0f, 0.0f);
  EXPECT_EQ(c, want);
}

// op(A) read in place (AVX builds: whole register tiles of Op::n and Op::t operands) and
// packed (edge tiles, strides that are multiples of 256 bytes, SSE2, the plain-loop kernel):
// row counts around the register tile (8 at AVX2 and SSE2, 10 at AVX-512) and the row block
// (mc: 96 or 90), and k chosen so that the parents' strides (k + 5 for nn and nt, m + 5 for tn)
// include multiples of 256 bytes.
TEST_P(Gemm, DirectAndPackedAAtTileAndBlockBorders) {
  std::mt19937 rng(51);
  for (Form f : {Form::nn, Form::tn, Form::nt})
    for (std::size_t m : {9u, 10u, 11u, 19u, 20u, 59u, 89u, 90u, 91u, 96u, 97u, 100u, 181u})
      for (std::size_t n : {16u, 33u, 200u})
        for (std::size_t k : {59u, 60u, 257u})
          check_problem<float>(f, m, n, k, 0.5f, 0.25f, rng,
                               [](Form ff, MatrixView<const float> a, MatrixView<const float> b, MatrixView<float> c,
                                  float a1, float b1) { run_fast<float>(ff, a, b, c, a1, b1, {}); });
}

// Reading A in place or from packed panels must not change a bit: the same A stored with a
// stride of 64 floats (256 bytes: always packed) and of 67 floats (read in place on AVX).
TEST_P(Gemm, ResultDoesNotDependOnAStride) {
  std::mt19937 rng(52);
  for (Form f : {Form::nn, Form::tn}) {
    // op(A) is m x k; A's row length (k for nn, m for tn) must fit the 64-float stride.
    const std::size_t m = f == Form::nn ? 100 : 60, n = 200, k = f == Form::nn ? 59 : 100;
    const std::size_t ar = f == Form::tn ? k : m, ac = f == Form::tn ? m : k;
    Matrix<float> a64(ar, 64), a67(ar, 67), b(k, n), c64(m, n), c67(m, n);
    fill_random(a64.view(), rng);
    fill_random(b.view(), rng);
    for (std::size_t r = 0; r < ar; ++r)
      for (std::size_t q = 0; q < ac; ++q) a67(r, q) = a64(r, q);
    const auto v64 = a64.view().block(0, 0, ar, ac);
    const auto v67 = a67.view().block(0, 0, ar, ac);
    if (f == Form::nn) {
      deepsig::gemm_nn<float>(v64, b.view(), c64.view(), 1.0f, 0.0f);
      deepsig::gemm_nn<float>(v67, b.view(), c67.view(), 1.0f, 0.0f);
    } else {
      deepsig::gemm_tn<float>(v64, b.view(), c64.view(), 1.0f, 0.0f);
      deepsig::gemm_tn<float>(v67, b.view(), c67.view(), 1.0f, 0.0f);
    }
    EXPECT_TRUE(c64 == c67) << name(f);
  }
}

// repack_rows after changing strips of the source gives the panels of a fresh pack, in both
// orientations: whole panel-wide strips, a ragged last strip, and (not transposed) strips that
// straddle a depth block (kc = 256).
TEST_P(Gemm, RepackRowsMatchesFreshPack) {
  std::mt19937 rng(53);
  Matrix<float> w(750, 200), x(37, 750), h(37, 200), got(37, 200), want(37, 200), gotv(37, 750), wantv(37, 750);
  fill_random(w.view(), rng);
  fill_random(x.view(), rng);
  fill_random(h.view(), rng);
  deepsig::PackedMatrix<float> pw, pwt;
  pw.pack(w);
  pwt.pack_transposed(w);
  const std::size_t strip = pw.panel_width();
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  auto change = [&](std::size_t first, std::size_t count) {
    for (std::size_t i = first; i < first + count; ++i)
      for (float& v : w.row(i)) v += u(rng);
  };
  for (std::size_t first = 0; first < 750; first += strip) {
    const std::size_t count = std::min(strip, 750 - first);
    if ((first / strip) % 3 == 1) continue;  // some strips stay as they were
    change(first, count);
    pw.repack_rows(w, first, count);
    pwt.repack_rows(w, first, count);
  }
  change(250, 20);  // straddles the depth block at 256
  pw.repack_rows(w, 250, 20);
  pwt.repack_rows(w, 224, 64);  // transposed: whole panels only
  deepsig::gemm_nn(x, pw, got, 1.0f, 0.0f);
  deepsig::gemm_nn(x, w, want, 1.0f, 0.0f);
  EXPECT_TRUE(got == want);
  deepsig::gemm_nn(h, pwt, gotv, 1.0f, 0.0f);
  deepsig::gemm_nt(h, w, wantv, 1.0f, 0.0f);
  EXPECT_TRUE(gotv == wantv);
}

// A PackedMatrix records the kernel set it was packed for and its panel width (the register
// tile: 8, 16 or 32 floats). Used under another set (the cap changed after packing), the
// product must give exactly the other set's unpacked bits, never a mix of two layouts (before
// run-time dispatch, two translation units built with different -march flags computed wrong
// products this way).
TEST_P(Gemm, PackedMatrixUsedUnderAnotherKernelSet) {
  std::mt19937 rng(61);
  const std::size_t widths[] = {8, 16, 32};
  Matrix<float> a(37, 300), b(300, 61), bt(61, 300);
  fill_random(a.view(), rng);
  fill_random(b.view(), rng);
  for (std::size_t i = 0; i < 300; ++i)
    for (std::size_t j = 0; j < 61; ++j) bt(j, i) = b(i, j);
  deepsig::PackedMatrix<float> pb, pbt;
  pb.pack(b);
  pbt.pack_transposed(bt);
  EXPECT_EQ(pb.kernel_set(), GetParam());
  EXPECT_EQ(pb.panel_width(), widths[static_cast<int>(GetParam())]);
  for (const deepsig::KernelSet other :
       {deepsig::KernelSet::baseline, deepsig::KernelSet::avx2, deepsig::KernelSet::avx512}) {
    if (!deepsig::kernel_set_supported(other)) continue;
    const deepsig_test::ScopedKernelSet cap(other);
    if (deepsig::active_kernel_set() != other) continue;  // a lower DEEPSIG_MAX_ISA
    Matrix<float> want(37, 61), got(37, 61), got_t(37, 61), ref(37, 61);
    deepsig::gemm_nn(a, b, want, 1.0f, 0.0f);
    deepsig::gemm_nn(a, pb, got, 1.0f, 0.0f);
    deepsig::gemm_nn(a, pbt, got_t, 1.0f, 0.0f);
    EXPECT_TRUE(got == want) << "packed for " << deepsig::kernel_set_name(GetParam()) << ", used under "
                             << deepsig::kernel_set_name(other);
    EXPECT_TRUE(got_t == want) << "transposed, packed for " << deepsig::kernel_set_name(GetParam())
                               << ", used under " << deepsig::kernel_set_name(other);
    deepsig::gemm_reference_nn(a, b, ref, 1.0f, 0.0f);
    expect_close(got, ref, 300, 1.0, "packed under another set vs reference");
  }
}

// A threaded call (threads > 1, product above the parallel threshold) really splits, and a
// single-threaded or small one does not: the counter the RBM and encoder tests rely on to know
// that their "any thread count" checks ran threaded products.
TEST_P(Gemm, ParallelProductsAreCounted) {
  std::mt19937 rng(62);
  Matrix<float> a(100, 750), b(750, 200), c(100, 200);
  fill_random(a.view(), rng);
  fill_random(b.view(), rng);
  auto& counter = dg::parallel_products();
  deepsig::GemmWorkers workers(2);
  const auto before = counter.load();
  deepsig::gemm_nn(a, b, c, 1.0f, 0.0f, GemmOptions{1});
  EXPECT_EQ(counter.load(), before);
  deepsig::gemm_nn(a, b, c, 1.0f, 0.0f, GemmOptions{2, &workers});
  EXPECT_EQ(counter.load(), before + 1);
  // Without workers the same product stays on the caller (starting threads would cost more);
  // one above 2^25 multiply-adds splits.
  deepsig::gemm_nn(a, b, c, 1.0f, 0.0f, GemmOptions{2});
  EXPECT_EQ(counter.load(), before + 1);
  Matrix<float> la(240, 750), lc(240, 200);
  fill_random(la.view(), rng);
  deepsig::gemm_nn(la, b, lc, 1.0f, 0.0f, GemmOptions{2});
  EXPECT_EQ(counter.load(), before + 2);
  Matrix<float> sa(5, 7), sb(7, 3), sc(5, 3);
  deepsig::gemm_nn(sa, sb, sc, 1.0f, 0.0f, GemmOptions{2, &workers});  // too small to split
  EXPECT_EQ(counter.load(), before + 2);
}

// GemmWorkers hands out every task index exactly once per run, back to back (the workers
// catch the next run while spinning) and after pauses longer than the spin (they are asleep
// on the condition variable and must be woken), with spinning off, and with fewer tasks than
// workers; products through the same workers stay bit-identical to one thread.
TEST(GemmWorkers, EveryTaskRunsOncePerCallAwakeOrAsleep) {
  using namespace std::chrono_literals;
  for (const auto spin : {0us, 100us}) {
    deepsig::GemmWorkers w(3, spin);
    ASSERT_EQ(w.size(), 3u);
    std::array<std::atomic<int>, 3> hits{};
    std::atomic<int> off_caller{0};
    const auto caller = std::this_thread::get_id();
    int want[3] = {0, 0, 0};
    for (int call = 0; call < 600; ++call) {
      const std::size_t count = 1 + static_cast<std::size_t>(call % 3);
      w.run(count, [&](std::size_t i) {
        hits[i].fetch_add(1);
        if (std::this_thread::get_id() != caller) off_caller.fetch_add(1);
      });
      for (std::size_t i = 0; i < count; ++i) ++want[i];
      if (call % 50 == 49) std::this_thread::sleep_for(2ms);  // let the workers fall asleep
      for (std::size_t i = 0; i < 3; ++i) ASSERT_EQ(hits[i].load(), want[i]) << "call " << call << " task " << i;
    }
    EXPECT_EQ(off_caller.load(), want[1] + want[2]) << "tasks 1 and 2 run on the worker threads";
  }
}

TEST(GemmWorkers, BackToBackProductsMatchOneThread) {
  std::mt19937 rng(64);
  Matrix<float> a(100, 128), b(128, 64), one(100, 64), many(100, 64);
  fill_random(a.view(), rng);
  fill_random(b.view(), rng);
  deepsig::gemm_nn(a, b, one, 1.0f, 0.0f, GemmOptions{1});
  deepsig::GemmWorkers w(2);
  const auto splits = dg::parallel_products().load();
  for (int i = 0; i < 200; ++i) {
    deepsig::gemm_nn(a, b, many, 1.0f, 0.0f, GemmOptions{2, &w});
    ASSERT_TRUE(many == one) << "product " << i;
  }
  EXPECT_EQ(dg::parallel_products().load(), splits + 200);
}

// The two FMA sets sum every element in the same order (kc blocks, one FMA per k), so they
// agree bit for bit although their tiles differ (6 x 16 and 10 x 32); the baseline set rounds
// each multiply and add separately and is only close.
TEST(GemmKernelSets, FmaSetsAgreeBaselineIsClose) {
  if (!deepsig::kernel_set_supported(deepsig::KernelSet::baseline) ||
      !deepsig::kernel_set_supported(deepsig::KernelSet::avx512))
    GTEST_SKIP() << "needs run-time dispatch and an AVX-512 CPU";
  std::mt19937 rng(63);
  for (Form f : {Form::nn, Form::tn, Form::nt}) {
    Problem<float> p(f, 101, 97, 601, rng);
    Matrix<float> c[3] = {p.pc, p.pc, p.pc};
    for (int s = 0; s < 3; ++s) {
      const deepsig_test::ScopedKernelSet cap(static_cast<deepsig::KernelSet>(s));
      run_fast<float>(f, p.a, p.b, c[s].view().block(1, 2, 101, 97), 1.0f, 0.5f, {});
    }
    EXPECT_TRUE(c[1] == c[2]) << name(f);
    expect_close(c[0], c[2], 601, 1.5, std::string("baseline vs avx512 ") + name(f));
  }
}

}  // namespace
