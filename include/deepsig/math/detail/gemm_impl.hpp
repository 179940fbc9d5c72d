// deepsig: implementation of gemm.hpp (include gemm.hpp, not this file).
//
// Structure (the GotoBLAS / BLIS loop nest, written as portable C++):
//
//   for each column panel jc of C, nc wide            (B panel kept in L2/L3)
//     for each depth block pc of k, kc deep
//       pack op(B)[pc, jc] into nr-wide micro-panels  (k-major, zero-padded)
//       for each row block ic of C, mc tall           (A block kept in L2)
//         pack op(A)[ic, pc] into mr-tall micro-panels (with AVX: only the edge tile, see AMode)
//         for each nr x mr micro-tile: micro-kernel    (accumulators in registers)
//
// Packing turns all three forms (nn, tn, nt) into the same unit-stride kernel input, so
// only the packing routines know about transposes. A PackedMatrix holds op(B) already
// packed, depth block after depth block, in exactly the layout of the "pack op(B)" step;
// products with it skip that step and are otherwise the same code (same bits). The micro-kernel keeps an mr x nr tile
// of accumulators in registers and performs kc rank-1 updates; on the first depth block it
// writes C = alpha * acc + beta * C, on later blocks C += alpha * acc.
//
// Kernel sets (math/cpu.hpp): everything from the packing to the threaded driver is in
// gemm_kernels.hpp, compiled once per kernel set (baseline: 16-byte vectors, 6 x 8 tile, A
// pre-broadcast; avx2: 32 bytes with FMA, 6 x 16, A read in place; avx512: 64 bytes, 10 x 32)
// inside that set's target region and namespace (ks_baseline, ks_avx2, ks_avx512). The entry
// points here read active_kernel_set() once per call and run that set's copy; a PackedMatrix
// records the set it was packed for (see packed_product for what happens on a mismatch).
//
// Two micro-kernels exist in every set:
//  * the vector kernel (GCC and Clang): GCC vector extensions (`vector_size`) of the set's
//    width, which the compiler lowers to the set's instructions. They make the register
//    allocation of the accumulators reliable, which plain loops do not (measured: the
//    plain-loop kernel swings between 3 and 220 GFLOP/s with tile shape and compiler).
//  * the plain-loop kernel: fixed-size arrays and loops, for other compilers and
//    everywhere when DEEPSIG_GEMM_SCALAR is defined to 1. The tests run both kernels.
//
// Determinism: tile sizes depend only on S and the kernel set. Threads
// receive disjoint ranges of whole micro-tiles (row ranges start at multiples of mr, column
// ranges at multiples of nr) and run the single-threaded driver on sub-views, so each C
// element sees the same tile, the same depth blocks and the same summation order whatever
// the thread count.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <utility>
#include <thread>
#include <type_traits>
#include <vector>
#if defined(_MSC_VER) && (defined(_M_X64) || defined(_M_IX86))
#include <intrin.h>  // _mm_pause
#endif

#include "deepsig/config.hpp"
#include "deepsig/math/cpu.hpp"
#include "deepsig/math/detail/ks_dispatch.hpp"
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

/// Whether gemm_nn/tn/nt use the vector kernel for S (false: the plain-loop kernel).
/// (A GCC-only switch to the 6 x 16 plain-loop kernel at SSE2 looked faster in isolation
/// but measured 0.4-0.9x Eigen inside bench_gemm, against 0.7-1.2x for the vector kernel.)
template <class S>
inline constexpr bool kUseVectorKernel = DEEPSIG_GEMM_HAVE_VECTOR_KERNEL_ != 0;


/// Where the vector kernel reads op(A) from (see kDirectA in gemm_kernels.hpp).
enum class AMode : unsigned char { packed, rows, cols };

template <class S>
constexpr bool direct_a_stride_ok(std::size_t lda) noexcept {
  return (lda * sizeof(S)) % 256 != 0;
}

template <class S>
inline constexpr std::size_t round_up(std::size_t x, std::size_t m) noexcept {
  return (x + m - 1) / m * m;
}

#if defined(__GNUC__) && defined(__has_builtin)
#if __has_builtin(__builtin_shufflevector)
#define DEEPSIG_GEMM_HAVE_SHUFFLE_ 1
#endif
#endif
#if !defined(DEEPSIG_GEMM_HAVE_SHUFFLE_)
#define DEEPSIG_GEMM_HAVE_SHUFFLE_ 0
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

// Where run_single finds op(B): either a strided matrix that it packs itself, or panels
// packed beforehand by PackedMatrix (same layout as run_single's own packing, block after
// block: depth block pc starts at packed + pc * packed_width, panel q of it at
// q * NR * kb; `panel0` is the first panel of this call's column range).
template <class S>
struct BSource {
  const S* b = nullptr;
  std::size_t ldb = 0;
  Op op = Op::n;
  const S* packed = nullptr;
  std::size_t packed_width = 0;  // columns of the whole packed matrix, rounded up to NR
  std::size_t panel0 = 0;
};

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
/// GemmOptions says. With reusable GemmWorkers (a hand-off well under a microsecond when the
/// workers are spinning) a split pays from about 2^18 (100 x 128 x 64: 10.0 us on one thread,
/// 9.0 us on two; docs/benchmarks.md).
inline constexpr std::size_t kMinParallelMacs = std::size_t{1} << 18;
/// The same without workers, where each call starts and joins its threads (about 50 us on
/// Linux): below about 2^25 multiply-adds (100 x 750 x 200 is 2^23.8: 177 us on one thread,
/// 275 us with per-call threads) starting them costs more than they save.
inline constexpr std::size_t kMinParallelMacsPerCallThreads = std::size_t{1} << 25;


/// Counts the products that were split over more than one thread (tests read it to check
/// that a threaded code path really ran; relaxed increments, no other use).
inline std::atomic<std::uint64_t>& parallel_products() noexcept {
  static std::atomic<std::uint64_t> count{0};
  return count;
}

}  // namespace detail::gemm
DEEPSIG_END_NAMESPACE

// The kernels, once per kernel set.
#define DEEPSIG_KS_FILE_ "deepsig/math/detail/gemm_kernels.hpp"
#include "deepsig/math/detail/ks_each.hpp"
#undef DEEPSIG_KS_FILE_

DEEPSIG_BEGIN_NAMESPACE
namespace detail::gemm {

/// The blocked product with an explicit kernel set and flavour (the tests call every one).
template <class S, bool Vector>
void product_with(KernelSet ks, MatrixView<const S> a, Op ta, MatrixView<const S> b, Op tb, MatrixView<S> c, S alpha,
                  S beta, GemmOptions opt) {
  static_assert(std::is_floating_point_v<S>, "gemm: S must be a floating-point type");
  check_shapes(a, ta, b, tb, c);
  const std::size_t k = ta == Op::n ? a.cols() : a.rows();
  BSource<S> src;
  src.b = b.data();
  src.ldb = b.stride();
  src.op = tb;
  DEEPSIG_KS_DISPATCH_(ks, ::deepsig::detail::gemm, K::template drive<S, Vector>(a, ta, src, c, k, alpha, beta, opt));
}

/// The product with the default kernel of set `ks`.
template <class S>
void product(KernelSet ks, MatrixView<const S> a, Op ta, MatrixView<const S> b, Op tb, MatrixView<S> c, S alpha,
             S beta, GemmOptions opt) {
  product_with<S, kUseVectorKernel<S>>(ks, a, ta, b, tb, c, alpha, beta, opt);
}

/// Columns per packed panel of set `ks`.
template <class S>
std::size_t panel_width_for(KernelSet ks) noexcept {
  DEEPSIG_KS_DISPATCH_(ks, ::deepsig::detail::gemm, return K::template panel_width<S>());
  return 0;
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

namespace detail::gemm {
/// One polling pause: tells the CPU this is a spin-wait loop (x86 PAUSE, Arm YIELD).
inline void spin_pause() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(_M_X64) || defined(_M_IX86)
  _mm_pause();
#elif defined(__aarch64__) || defined(__arm__)
  __asm__ __volatile__("yield");
#endif
}
}  // namespace detail::gemm

inline GemmWorkers::GemmWorkers(unsigned threads, std::chrono::microseconds spin) : spin_(spin) {
  const unsigned extra = threads > 1 ? threads - 1 : 0;
  threads_.reserve(extra);
  for (unsigned i = 0; i < extra; ++i) threads_.emplace_back([this, i] { loop(i + 1); });
}

inline GemmWorkers::~GemmWorkers() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    generation_.fetch_add(1, std::memory_order_release);  // wakes spinning workers too
  }
  wake_.notify_all();
  threads_.clear();  // joins
}

template <class Done>
bool GemmWorkers::spin_until(Done done) const noexcept {
  if (spin_.count() <= 0) return done();
  const auto until = std::chrono::steady_clock::now() + spin_;
  for (;;) {
    // Poll 64 times between clock reads: a clock read costs about as much as the pauses.
    for (int i = 0; i < 64; ++i) {
      if (done()) return true;
      detail::gemm::spin_pause();
    }
    if (std::chrono::steady_clock::now() >= until) return done();
  }
}

template <class F>
void GemmWorkers::run(std::size_t count, F&& task) {
  using Task = std::remove_reference_t<F>;
  run_erased(count, [](void* ctx, std::size_t i) { (*static_cast<Task*>(ctx))(i); },
             const_cast<void*>(static_cast<const void*>(&task)));
}

inline void GemmWorkers::run_erased(std::size_t count, void (*call)(void*, std::size_t), void* ctx) {
  DEEPSIG_ASSERT(count >= 1 && count <= size());
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    call_ = call;
    ctx_ = ctx;
    count_ = count;
    pending_.store(count - 1, std::memory_order_relaxed);
    // Release: a worker that sees the new generation (spinning, without the lock) sees the task.
    generation_.fetch_add(1, std::memory_order_release);
  }
  if (count > 1) wake_.notify_all();
  call(ctx, 0);
  auto finished = [this] { return pending_.load(std::memory_order_acquire) == 0; };
  if (spin_until(finished)) return;
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, finished);
}

inline void GemmWorkers::loop(std::size_t index) {
  std::uint64_t seen = 0;
  for (;;) {
    void (*call)(void*, std::size_t) = nullptr;
    void* ctx = nullptr;
    auto changed = [&] { return generation_.load(std::memory_order_acquire) != seen; };
    {
      // Fields written under the lock before the generation moved are read under it here.
      std::unique_lock<std::mutex> lock(mutex_, std::defer_lock);
      if (spin_until(changed)) {
        lock.lock();
      } else {
        lock.lock();
        wake_.wait(lock, changed);
      }
      if (stop_) return;
      seen = generation_.load(std::memory_order_relaxed);
      if (index >= count_) continue;
      call = call_;
      ctx = ctx_;
    }
    call(ctx, index);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      // The caller may be asleep on done_: take the lock so the notify cannot slip in between
      // its check and its wait.
      { const std::lock_guard<std::mutex> lock(mutex_); }
      done_.notify_one();
    }
  }
}

template <class S>
void gemm_nn(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b, MatrixView<S> c,
             std::type_identity_t<S> alpha, std::type_identity_t<S> beta, GemmOptions opt) {
  detail::gemm::product<S>(active_kernel_set(), a, detail::gemm::Op::n, b, detail::gemm::Op::n, c, alpha, beta, opt);
}
template <class S>
void gemm_tn(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b, MatrixView<S> c,
             std::type_identity_t<S> alpha, std::type_identity_t<S> beta, GemmOptions opt) {
  detail::gemm::product<S>(active_kernel_set(), a, detail::gemm::Op::t, b, detail::gemm::Op::n, c, alpha, beta, opt);
}
template <class S>
void gemm_nt(MatrixView<const std::type_identity_t<S>> a, MatrixView<const std::type_identity_t<S>> b, MatrixView<S> c,
             std::type_identity_t<S> alpha, std::type_identity_t<S> beta, GemmOptions opt) {
  detail::gemm::product<S>(active_kernel_set(), a, detail::gemm::Op::n, b, detail::gemm::Op::t, c, alpha, beta, opt);
}
template <class S>
void PackedMatrix<S>::pack(MatrixView<const std::type_identity_t<S>> b) {
  pack_impl(b, false);
}
template <class S>
void PackedMatrix<S>::pack_transposed(MatrixView<const std::type_identity_t<S>> b) {
  pack_impl(b, true);
}
template <class S>
void PackedMatrix<S>::pack_impl(MatrixView<const S> b, bool transposed) {
  static_assert(std::is_floating_point_v<S>, "PackedMatrix: S must be a floating-point type");
  set_ = active_kernel_set();
  rows_ = transposed ? b.cols() : b.rows();
  cols_ = transposed ? b.rows() : b.cols();
  transposed_ = transposed;
  const std::size_t elems = detail::gemm::round_up<S>(cols_, panel_width()) * rows_;
  if (panels_.size() < elems) panels_.resize(elems);
  if (elems != 0) {
    const detail::gemm::Op op = transposed ? detail::gemm::Op::t : detail::gemm::Op::n;
    S* const out = panels_.data();
    DEEPSIG_KS_DISPATCH_(set_, ::deepsig::detail::gemm, K::template pack_all<S>(b.data(), b.stride(), op, rows_, cols_, out));
  }
}

template <class S>
std::size_t PackedMatrix<S>::panel_width() const noexcept {
  return detail::gemm::panel_width_for<S>(set_);
}

template <class S>
void PackedMatrix<S>::repack_rows(MatrixView<const std::type_identity_t<S>> b, std::size_t first, std::size_t count) {
  DEEPSIG_ASSERT(b.rows() == (transposed_ ? cols_ : rows_) && b.cols() == (transposed_ ? rows_ : cols_));
  DEEPSIG_ASSERT(first + count <= b.rows());
  if (count == 0 || b.cols() == 0) return;
  S* const out = panels_.data();
  DEEPSIG_KS_DISPATCH_(set_, ::deepsig::detail::gemm, K::template repack_rows<S>(b.data(), b.stride(), transposed_, rows_, cols_, first,
                                                             count, out));
}

namespace detail::gemm {
/// The product with a packed op(B). When `b` was packed for kernel set `ks` (the usual case:
/// packed and used under the same set) its panels are used directly; when it was packed under
/// another set (set_max_kernel_set changed in between, or it was packed under another cap),
/// its panels are unpacked into a scratch copy of op(B) and the product runs as an unpacked
/// one under `ks`: the result is then the bits of set `ks`, never a mix of two layouts.
template <class S>
void packed_product(KernelSet ks, MatrixView<const S> a, Op ta, const PackedMatrix<S>& b, MatrixView<S> c, S alpha,
                    S beta, GemmOptions opt) {
  static_assert(std::is_floating_point_v<S>, "gemm: S must be a floating-point type");
  [[maybe_unused]] const std::size_t m = ta == Op::n ? a.rows() : a.cols();
  const std::size_t k = ta == Op::n ? a.cols() : a.rows();
  DEEPSIG_ASSERT(k == b.rows());
  DEEPSIG_ASSERT(c.rows() == m && c.cols() == b.cols());
  BSource<S> src;
  if (b.kernel_set() == ks) {
    src.packed = b.panels();
    src.packed_width = round_up<S>(b.cols(), b.panel_width());
    DEEPSIG_KS_DISPATCH_(ks, ::deepsig::detail::gemm, K::template drive<S, kUseVectorKernel<S>>(a, ta, src, c, k, alpha, beta, opt));
    return;
  }
  std::vector<S> plain(b.rows() * b.cols());
  const S* const panels = b.panels();
  S* const out = plain.data();
  DEEPSIG_KS_DISPATCH_(b.kernel_set(), ::deepsig::detail::gemm, K::template unpack_all<S>(panels, b.rows(), b.cols(), out));
  src.b = plain.data();
  src.ldb = b.cols();
  src.op = Op::n;
  DEEPSIG_KS_DISPATCH_(ks, ::deepsig::detail::gemm, K::template drive<S, kUseVectorKernel<S>>(a, ta, src, c, k, alpha, beta, opt));
}
}  // namespace detail::gemm

template <class S>
void gemm_nn(MatrixView<const std::type_identity_t<S>> a, const PackedMatrix<S>& b,
             MatrixView<std::type_identity_t<S>> c, std::type_identity_t<S> alpha, std::type_identity_t<S> beta,
             GemmOptions opt) {
  detail::gemm::packed_product<S>(active_kernel_set(), a, detail::gemm::Op::n, b, c, alpha, beta, opt);
}
template <class S>
void gemm_tn(MatrixView<const std::type_identity_t<S>> a, const PackedMatrix<S>& b,
             MatrixView<std::type_identity_t<S>> c, std::type_identity_t<S> alpha, std::type_identity_t<S> beta,
             GemmOptions opt) {
  detail::gemm::packed_product<S>(active_kernel_set(), a, detail::gemm::Op::t, b, c, alpha, beta, opt);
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
#undef DEEPSIG_GEMM_HAVE_SHUFFLE_
#undef DEEPSIG_GEMM_UNROLL_
#if defined(DEEPSIG_GEMM_OWNS_RESTRICT_)
#undef DEEPSIG_RESTRICT
#undef DEEPSIG_GEMM_OWNS_RESTRICT_
#endif
