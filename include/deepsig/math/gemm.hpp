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
//    the heap; larger ones allocate one scratch buffer per worker per call.
//
// The gemm_reference_* functions are the plain triple loop (one dot product per element,
// summed in increasing k): slow, obviously correct, for tests and benchmarks.
#pragma once

#include <cstddef>
#include <type_traits>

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
