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
//  * Threads: `GemmOptions::threads` is the number of threads the call may use (the calling
//    thread counts as one; 0 and 1 both mean "run on the caller"). There is no hidden pool:
//    without `GemmOptions::workers` threads are started and joined inside the call; with a
//    caller-owned GemmWorkers the same threads (and their scratch) serve every call.
//  * Kernels: chosen per call from the CPU (math/cpu.hpp: active_kernel_set(), read once at
//    the start of the call): baseline x86-64, AVX2 + FMA, or AVX-512, whatever the compile
//    flags. The compile flags no longer choose the kernel (unless DEEPSIG_NO_DISPATCH).
//  * Determinism: the result does not depend on the thread count, bit for bit. The
//    blocking (tile sizes over k, n and m) is fixed by the scalar type and the kernel set
//    only; threads merely divide the output tiles among themselves, and each output element
//    is computed by exactly one thread with the same summation order. So "same seed, same
//    model" holds for any `threads`. For one kernel set the bits are those of the build with
//    the matching -march without dispatch; the baseline set differs from the FMA sets in the
//    last bits (avx2 and avx512 agree with each other: same summation order, both FMA).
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

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/math/cpu.hpp"
#include "deepsig/math/matrix.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Reusable worker threads for threaded products, owned by the caller (there is no hidden
/// global pool). `GemmWorkers w(2)` starts one background thread (the calling thread is the
/// other); products given `GemmOptions{.workers = &w}` split over them, and the workers keep
/// their packing scratch between calls, so repeated products (an RBM training run) pay neither
/// the thread start nor the first-touch of a new scratch buffer per call, which is what made
/// GemmOptions::threads alone slower than one thread on small products.
/// Hand-off: after a task a worker polls for the next one for about `spin` (default 100
/// microseconds, on the CPU: a pause instruction per poll) before it sleeps on a condition
/// variable, and the caller polls for the workers' end the same way; back-to-back products (the
/// steps of a training batch) so hand over in well under a microsecond instead of the tens of
/// microseconds a futex wake-up takes. `spin = 0` always sleeps (the CPU stays free between
/// products, at that wake-up cost per product).
/// One product at a time: run() must not be called concurrently or from inside a task.
/// The destructor stops and joins the threads.
class GemmWorkers {
 public:
  /// `threads` threads in all, the caller included (0 and 1: no background thread).
  explicit GemmWorkers(unsigned threads, std::chrono::microseconds spin = std::chrono::microseconds(100));
  ~GemmWorkers();
  GemmWorkers(const GemmWorkers&) = delete;
  GemmWorkers& operator=(const GemmWorkers&) = delete;

  /// Threads in all, the caller included.
  [[nodiscard]] unsigned size() const noexcept { return static_cast<unsigned>(threads_.size()) + 1; }

  /// Runs task(i) for every i in [0, count) (count <= size()): i = 0 on the calling thread, the
  /// others on the workers; returns when all have finished. `task` must not throw.
  template <class F>
  void run(std::size_t count, F&& task);

 private:
  void run_erased(std::size_t count, void (*call)(void*, std::size_t), void* ctx);
  void loop(std::size_t index);
  // Polls `done()` for about spin_ (pausing between polls); true if it became true.
  template <class Done>
  bool spin_until(Done done) const noexcept;

  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::jthread> threads_;
  // Written under mutex_ (so a sleeper never misses a change) and polled without it.
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<std::size_t> pending_{0};
  std::size_t count_ = 0;
  void (*call_)(void*, std::size_t) = nullptr;
  void* ctx_ = nullptr;
  bool stop_ = false;
  std::chrono::microseconds spin_;
};

/// Options of one product call.
struct GemmOptions {
  /// Threads the call may use, the caller included; >1 splits C's row tiles (or column tiles
  /// when C has few rows) over std::jthread workers started for this call, or over `workers`
  /// when given. Products below 2^18 multiply-adds (with `workers`) or 2^25 (threads started
  /// per call) run on the caller: there the split costs more than it saves.
  unsigned threads = 1;
  /// Reusable workers (see GemmWorkers); when set, the product uses min(threads, size()) of
  /// them (threads <= 1: all of them) instead of starting threads.
  GemmWorkers* workers = nullptr;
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
/// kernel set active when it was packed (recorded: kernel_set()), so a PackedMatrix is for
/// products in the same program, not for storage. Used under another set (the cap changed
/// since), a product unpacks it into a temporary copy and computes the other set's bits
/// (correct, but it allocates and copies): repack after changing the cap.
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
  /// Columns per packed panel: the register tile width of the kernel set it was packed for
  /// (8 baseline, 16 avx2, 32 avx512 for float).
  [[nodiscard]] std::size_t panel_width() const noexcept;
  /// The kernel set whose layout the panels have (the active one at the last pack()).
  [[nodiscard]] KernelSet kernel_set() const noexcept { return set_; }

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
  KernelSet set_ = KernelSet::baseline;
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
