// deepsig: general matrix products C = beta * C + alpha * op(A) * op(B) on row-major views.
//
// These are the products of RBM training and inference (Wang & Neff, MIG 2015, section 3):
//   gemm_nn  hidden pre-activations   H = V W        (batch x visible) * (visible x hidden)
//   gemm_nt  reconstructions          V' = H W^T     (batch x hidden) * (visible x hidden)^T
//   gemm_tn  weight gradients         dW = V^T H     (batch x visible)^T * (batch x hidden)
//
// Contract shared by every function here:
//  * Shapes are asserted (DEEPSIG_ASSERT): op(A) is m x k, op(B) is k x n, C is m x n.
//    Any of m, n, k may be 0 (k == 0 leaves C = beta * C).
//  * C is updated in place, without temporaries of C's size. When beta == 0 the old
//    contents of C are not read (they may be uninitialised or NaN), as in BLAS.
//  * C must not overlap A or B. Views with any stride (blocks of larger matrices) are
//    fine; elements of the parent outside C's block are never written.
//  * Threads: `GemmOptions::threads` is the number of std::jthread workers the call may
//    use (the calling thread counts as one; 0 and 1 both mean "run on the caller"). There
//    is no hidden pool: threads are started and joined inside the call, so use >1 only
//    for products that take at least a few hundred microseconds.
//  * Determinism: the result does not depend on the thread count, bit for bit. The
//    blocking (tile sizes over k, n and m) is fixed by the scalar type and the
//    compile-time ISA only; threads merely divide the output tiles among themselves, and
//    each output element is computed by exactly one thread with the same summation order.
//    So "same seed, same model" holds for any `threads`. (Different compilers or -march
//    flags may change the last bits: FMA contraction and vector width differ.)
//  * Allocation: products whose packed panels fit in a small stack buffer do not touch
//    the heap; larger ones use a per-thread scratch buffer that grows to the largest
//    request and is reused by later calls on the same thread (worker threads of a call
//    start with an empty one).
//
// PackedMatrix: when several products share the right operand (RBM training multiplies
// two batches by the same W per step), pack op(B) once and pass the PackedMatrix instead
// of the view. The result is bit-identical to the unpacked call; only B's packing (about
// one copy of B per product) is saved.
//
// The gemm_reference_* functions are the plain triple loop (one dot product per element,
// summed in increasing k): slow, obviously correct, for tests and benchmarks.
#pragma once

#include <cstddef>
#include <type_traits>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/math/matrix.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Options of one product call.
struct GemmOptions {
  /// Worker threads the call may use; >1 splits C's row tiles (or column tiles when C has
  /// few rows) over std::jthread workers started for this call. Never a hidden pool.
  unsigned threads = 1;
};

/// C = beta * C + alpha * A * B. A: m x k, B: k x n, C: m x n.
template <class S>
void gemm_nn(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b, MatrixView<S> c,
             std::type_identity_t<S> alpha = S(1), std::type_identity_t<S> beta = S(1), GemmOptions opt = {});

/// C = beta * C + alpha * A^T * B. A: k x m, B: k x n, C: m x n.
template <class S>
void gemm_tn(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b, MatrixView<S> c,
             std::type_identity_t<S> alpha = S(1), std::type_identity_t<S> beta = S(1), GemmOptions opt = {});

/// C = beta * C + alpha * A * B^T. A: m x k, B: n x k, C: m x n.
template <class S>
void gemm_nt(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b, MatrixView<S> c,
             std::type_identity_t<S> alpha = S(1), std::type_identity_t<S> beta = S(1), GemmOptions opt = {});

/// The right operand op(B) (k x n) of products, packed once into the GEMM kernel's panel
/// layout (about k * n elements, n rounded up to the register tile). Owns a copy: later
/// changes to the source matrix are not seen until the next pack. The layout depends on the
/// compile flags, so a PackedMatrix is for products in the same program, not for storage.
template <class S>
class PackedMatrix {
 public:
  PackedMatrix() = default;

  /// Packs op(B) = b (k = b.rows(), n = b.cols()). Reuses the buffer when large enough,
  /// so repacking a same-sized matrix does not allocate.
  void pack(MatrixView<const std::type_identity_t<S>> b);
  /// Packs op(B) = b^T (k = b.cols(), n = b.rows()), for products A * b^T.
  void pack_transposed(MatrixView<const std::type_identity_t<S>> b);

  /// Refreshes the packed copy of rows [first, first + count) of `b` after they changed; b is
  /// the matrix of the last pack() or pack_transposed() (same shape, asserted) and the other
  /// rows must be unchanged. For a caller that updates b strip by strip (RBM training does,
  /// after every mini-batch): each strip is repacked while it is still in cache, instead of
  /// reading all of b again. After pack_transposed, `first` must be a multiple of
  /// panel_width() and `count` too unless the strip ends at the last row (asserted).
  void repack_rows(MatrixView<const std::type_identity_t<S>> b, std::size_t first, std::size_t count);
  /// Columns per packed panel (the kernel's register tile width; depends on the compile flags).
  [[nodiscard]] static constexpr std::size_t panel_width() noexcept;

  /// k: rows of op(B).
  [[nodiscard]] std::size_t rows() const noexcept { return rows_; }
  /// n: columns of op(B).
  [[nodiscard]] std::size_t cols() const noexcept { return cols_; }
  /// The packed panels (internal layout; for the gemm functions below).
  [[nodiscard]] const S* panels() const noexcept { return panels_.data(); }

 private:
  void pack_impl(MatrixView<const S> b, bool transposed);
  std::vector<S> panels_;
  std::size_t rows_ = 0, cols_ = 0;
  bool transposed_ = false;
};

/// C = beta * C + alpha * A * op(B) with op(B) packed. A: m x k, C: m x n (asserted
/// against b.rows() and b.cols()). Same contract and bits as the unpacked gemm_nn / gemm_nt.
template <class S>
void gemm_nn(MatrixView<const std::type_identity_t<S>> a, const PackedMatrix<S>& b,
             MatrixView<std::type_identity_t<S>> c, std::type_identity_t<S> alpha = S(1),
             std::type_identity_t<S> beta = S(1), GemmOptions opt = {});

/// C = beta * C + alpha * A^T * op(B) with op(B) packed. A: k x m, C: m x n. Same bits as
/// the unpacked gemm_tn.
template <class S>
void gemm_tn(MatrixView<const std::type_identity_t<S>> a, const PackedMatrix<S>& b,
             MatrixView<std::type_identity_t<S>> c, std::type_identity_t<S> alpha = S(1),
             std::type_identity_t<S> beta = S(1), GemmOptions opt = {});

/// Plain triple loops with the same contract (threads are ignored): for each (i, j),
/// acc = sum over p in increasing order of op(A)(i, p) * op(B)(p, j), then
/// C(i, j) = alpha * acc + beta * C(i, j) (or alpha * acc when beta == 0).
template <class S>
void gemm_reference_nn(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b,
                       MatrixView<S> c, std::type_identity_t<S> alpha = S(1), std::type_identity_t<S> beta = S(1),
                       GemmOptions opt = {});
template <class S>
void gemm_reference_tn(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b,
                       MatrixView<S> c, std::type_identity_t<S> alpha = S(1), std::type_identity_t<S> beta = S(1),
                       GemmOptions opt = {});
template <class S>
void gemm_reference_nt(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b,
                       MatrixView<S> c, std::type_identity_t<S> alpha = S(1), std::type_identity_t<S> beta = S(1),
                       GemmOptions opt = {});

// Owning matrices (Matrix, FixedMatrix) as the output forward to the view overloads, so
// `gemm_nn(x, w, h)` works with three Matrix<float> objects.
#define DEEPSIG_GEMM_FORWARD_(name)                                                                       \
  template <class M>                                                                                      \
    requires WritableMatrix<M&>                                                                           \
  void name(MatrixView<const matrix_value_t<M>> a, MatrixView<const matrix_value_t<M>> b, M& c,           \
            matrix_value_t<M> alpha = matrix_value_t<M>(1), matrix_value_t<M> beta = matrix_value_t<M>(1), \
            GemmOptions opt = {}) {                                                                       \
    name<matrix_value_t<M>>(a, b, MatrixView<matrix_value_t<M>>(c), alpha, beta, opt);                   \
  }
DEEPSIG_GEMM_FORWARD_(gemm_nn)
DEEPSIG_GEMM_FORWARD_(gemm_tn)
DEEPSIG_GEMM_FORWARD_(gemm_nt)
DEEPSIG_GEMM_FORWARD_(gemm_reference_nn)
DEEPSIG_GEMM_FORWARD_(gemm_reference_tn)
DEEPSIG_GEMM_FORWARD_(gemm_reference_nt)
#undef DEEPSIG_GEMM_FORWARD_

DEEPSIG_END_NAMESPACE

#include "deepsig/math/detail/gemm_impl.hpp"
