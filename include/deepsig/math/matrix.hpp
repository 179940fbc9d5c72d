// deepsig: small dense matrices for the RBM stack (row-major everywhere).
//
// Three types share one layout rule: element (r, c) lives at `data()[r * stride() + c]`.
//
//   MatrixView<Scalar>        non-owning window (pointer, rows, cols, stride in elements).
//                             `Scalar` may be const; a mutable view converts implicitly to a
//                             const one. Copying a view is cheap and never copies elements.
//   Matrix<Scalar>            owning, `std::vector`-backed, contiguous (stride == cols).
//   FixedMatrix<Scalar,R,C>   owning, `std::array`-backed, compile-time shape, usable in
//                             constant expressions. No over-alignment.
//
// The RBMs of Wang & Neff (MIG 2015, section 3) are batches of row vectors: a mini-batch of
// visible vectors is a `batch x visible` matrix, a weight matrix is `visible x hidden`, so the
// hidden pre-activations of a batch are one `gemm_nn` (see gemm.hpp).
//
// Index checks and shape checks use DEEPSIG_ASSERT (on in Debug builds and in the tests, off
// under NDEBUG): they are programming errors, never data errors.
//
// Template argument deduction: every function below deduces `S` from one parameter only (the
// output, or the single input of a reduction); the other matrix and scalar parameters are
// written with `std::type_identity_t` so that a mutable view, a `Matrix` or a `double`
// literal converts to them instead of breaking deduction. The parameter types are exactly
// the documented ones (`MatrixView<const S>`, `S`, ...). Where no mutable parameter exists
// (the reductions) an extra overload accepts a mutable view and forwards.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <type_traits>
#include <vector>

#include "deepsig/config.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Non-owning row-major view of `rows x cols` elements, rows `stride` elements apart.
/// The viewed storage must outlive the view. All accessors are O(1) and never allocate.
template <class Scalar>
class MatrixView {
 public:
  using element_type = Scalar;
  using value_type = std::remove_cv_t<Scalar>;

  /// An empty view (0 x 0, null data).
  MatrixView() = default;

  /// Views `rows x cols` elements starting at `data`, row r at `data + r * stride`.
  /// Precondition: stride >= cols; `data` is non-null unless the view is empty.
  constexpr MatrixView(Scalar* data, std::size_t rows, std::size_t cols, std::size_t stride) noexcept
      : data_(data), rows_(rows), cols_(cols), stride_(stride) {
    DEEPSIG_ASSERT(stride >= cols);
    // (GCC 12 cannot compare the address of a temporary's member with nullptr in a
    // constant expression, so the null check is a run-time check only.)
    if (!std::is_constant_evaluated()) DEEPSIG_ASSERT(data != nullptr || rows == 0 || cols == 0);
  }

  [[nodiscard]] constexpr std::size_t rows() const noexcept { return rows_; }
  [[nodiscard]] constexpr std::size_t cols() const noexcept { return cols_; }
  [[nodiscard]] constexpr std::size_t stride() const noexcept { return stride_; }
  [[nodiscard]] constexpr Scalar* data() const noexcept { return data_; }
  /// True when rows() * cols() == 0.
  [[nodiscard]] constexpr bool empty() const noexcept { return rows_ == 0 || cols_ == 0; }
  /// True when the rows are adjacent (stride == cols), so the elements form one span.
  [[nodiscard]] constexpr bool is_contiguous() const noexcept { return stride_ == cols_ || rows_ <= 1; }

  /// Element (r, c). Precondition (asserted): r < rows(), c < cols().
  constexpr Scalar& operator()(std::size_t r, std::size_t c) const noexcept {
    DEEPSIG_ASSERT(r < rows_ && c < cols_);
    return data_[r * stride_ + c];
  }

  /// Row r as a span of cols() elements. Precondition (asserted): r < rows().
  [[nodiscard]] constexpr std::span<Scalar> row(std::size_t r) const noexcept {
    DEEPSIG_ASSERT(r < rows_);
    return std::span<Scalar>(data_ + r * stride_, cols_);
  }

  /// The `nr x nc` sub-matrix whose top-left element is (r0, c0); same stride.
  /// Precondition (asserted): r0 + nr <= rows(), c0 + nc <= cols().
  [[nodiscard]] constexpr MatrixView block(std::size_t r0, std::size_t c0, std::size_t nr,
                                           std::size_t nc) const noexcept {
    DEEPSIG_ASSERT(r0 <= rows_ && nr <= rows_ - r0);
    DEEPSIG_ASSERT(c0 <= cols_ && nc <= cols_ - c0);
    // An empty block keeps the base pointer: `data_ + r0 * stride_` may point past the
    // storage of a strided view when r0 == rows().
    if (nr == 0 || nc == 0) return MatrixView(data_, nr, nc, stride_);
    return MatrixView(data_ + r0 * stride_ + c0, nr, nc, stride_);
  }

  /// Rows [r0, r0 + nr), all columns. Precondition (asserted): r0 + nr <= rows().
  [[nodiscard]] constexpr MatrixView rows_range(std::size_t r0, std::size_t nr) const noexcept {
    return block(r0, 0, nr, cols_);
  }

  /// Implicit conversion of a mutable view to a read-only one.
  constexpr operator MatrixView<const Scalar>() const noexcept  // NOLINT(google-explicit-constructor)
    requires(!std::is_const_v<Scalar>)
  {
    return MatrixView<const Scalar>(data_, rows_, cols_, stride_);
  }

 private:
  Scalar* data_ = nullptr;
  std::size_t rows_ = 0;
  std::size_t cols_ = 0;
  std::size_t stride_ = 0;
};

/// Owning, contiguous row-major matrix backed by `std::vector<Scalar>` (stride == cols).
/// Copyable and movable like the vector; views taken from it are invalidated by resize()
/// and by destruction.
template <class Scalar>
class Matrix {
  static_assert(!std::is_const_v<Scalar> && !std::is_same_v<Scalar, bool>,
                "Matrix<Scalar>: Scalar must be a non-const arithmetic-like type (not bool)");

 public:
  using value_type = Scalar;

  Matrix() = default;
  /// rows x cols elements, all equal to `fill`. Allocates rows * cols elements.
  Matrix(std::size_t rows, std::size_t cols, Scalar fill = Scalar{}) : data_(rows * cols, fill), rows_(rows), cols_(cols) {}

  [[nodiscard]] std::size_t rows() const noexcept { return rows_; }
  [[nodiscard]] std::size_t cols() const noexcept { return cols_; }
  /// rows() * cols().
  [[nodiscard]] std::size_t size() const noexcept { return data_.size(); }
  [[nodiscard]] std::size_t stride() const noexcept { return cols_; }
  [[nodiscard]] bool empty() const noexcept { return data_.empty(); }
  [[nodiscard]] Scalar* data() noexcept { return data_.data(); }
  [[nodiscard]] const Scalar* data() const noexcept { return data_.data(); }

  /// Element (r, c). Precondition (asserted): r < rows(), c < cols().
  Scalar& operator()(std::size_t r, std::size_t c) noexcept {
    DEEPSIG_ASSERT(r < rows_ && c < cols_);
    return data_[r * cols_ + c];
  }
  const Scalar& operator()(std::size_t r, std::size_t c) const noexcept {
    DEEPSIG_ASSERT(r < rows_ && c < cols_);
    return data_[r * cols_ + c];
  }

  /// Row r. Precondition (asserted): r < rows().
  [[nodiscard]] std::span<Scalar> row(std::size_t r) noexcept { return view().row(r); }
  [[nodiscard]] std::span<const Scalar> row(std::size_t r) const noexcept { return view().row(r); }

  /// Changes the shape to rows x cols and sets EVERY element to `fill` (the old contents
  /// are discarded, not re-laid out). Reuses the capacity when it suffices, so a training
  /// loop that resizes to the same shape does not allocate.
  void resize(std::size_t rows, std::size_t cols, Scalar fill = Scalar{}) {
    data_.assign(rows * cols, fill);
    rows_ = rows;
    cols_ = cols;
  }

  /// Sets every element to v.
  void fill(Scalar v) noexcept {
    for (Scalar& x : data_) x = v;
  }

  [[nodiscard]] MatrixView<Scalar> view() noexcept { return MatrixView<Scalar>(data_.data(), rows_, cols_, cols_); }
  [[nodiscard]] MatrixView<const Scalar> view() const noexcept {
    return MatrixView<const Scalar>(data_.data(), rows_, cols_, cols_);
  }
  operator MatrixView<Scalar>() noexcept { return view(); }                    // NOLINT
  operator MatrixView<const Scalar>() const noexcept { return view(); }        // NOLINT

  /// Element-wise equality of shape and values.
  friend bool operator==(const Matrix&, const Matrix&) = default;

 private:
  std::vector<Scalar> data_;
  std::size_t rows_ = 0;
  std::size_t cols_ = 0;
};

/// Owning row-major matrix of compile-time shape, backed by `std::array` (no heap, no
/// over-alignment). Value-initialised (all zero) by default. Every member is constexpr, so
/// small constant matrices can be built and checked at compile time.
template <class Scalar, std::size_t Rows, std::size_t Cols>
class FixedMatrix {
  static_assert(!std::is_const_v<Scalar>, "FixedMatrix: Scalar must not be const");

 public:
  using value_type = Scalar;

  constexpr FixedMatrix() noexcept = default;
  /// From Rows * Cols elements in row-major order.
  constexpr explicit FixedMatrix(const std::array<Scalar, Rows * Cols>& values) noexcept : data_(values) {}

  [[nodiscard]] static constexpr std::size_t rows() noexcept { return Rows; }
  [[nodiscard]] static constexpr std::size_t cols() noexcept { return Cols; }
  [[nodiscard]] static constexpr std::size_t size() noexcept { return Rows * Cols; }
  [[nodiscard]] static constexpr std::size_t stride() noexcept { return Cols; }
  [[nodiscard]] constexpr Scalar* data() noexcept { return data_.data(); }
  [[nodiscard]] constexpr const Scalar* data() const noexcept { return data_.data(); }

  /// Element (r, c). Precondition (asserted): r < Rows, c < Cols.
  constexpr Scalar& operator()(std::size_t r, std::size_t c) noexcept {
    DEEPSIG_ASSERT(r < Rows && c < Cols);
    return data_[r * Cols + c];
  }
  constexpr const Scalar& operator()(std::size_t r, std::size_t c) const noexcept {
    DEEPSIG_ASSERT(r < Rows && c < Cols);
    return data_[r * Cols + c];
  }

  /// Row r as a fixed-extent span. Precondition (asserted): r < Rows.
  [[nodiscard]] constexpr std::span<Scalar, Cols> row(std::size_t r) noexcept {
    DEEPSIG_ASSERT(r < Rows);
    return std::span<Scalar, Cols>(data_.data() + r * Cols, Cols);
  }
  [[nodiscard]] constexpr std::span<const Scalar, Cols> row(std::size_t r) const noexcept {
    DEEPSIG_ASSERT(r < Rows);
    return std::span<const Scalar, Cols>(data_.data() + r * Cols, Cols);
  }

  constexpr void fill(Scalar v) noexcept {
    for (Scalar& x : data_) x = v;
  }

  [[nodiscard]] constexpr MatrixView<Scalar> view() noexcept { return MatrixView<Scalar>(data_.data(), Rows, Cols, Cols); }
  [[nodiscard]] constexpr MatrixView<const Scalar> view() const noexcept {
    return MatrixView<const Scalar>(data_.data(), Rows, Cols, Cols);
  }
  constexpr operator MatrixView<Scalar>() noexcept { return view(); }              // NOLINT
  constexpr operator MatrixView<const Scalar>() const noexcept { return view(); }  // NOLINT

  friend constexpr bool operator==(const FixedMatrix&, const FixedMatrix&) = default;

 private:
  std::array<Scalar, Rows * Cols> data_{};
};

// ---- what the convenience overloads accept -------------------------------------------------

namespace detail {
template <class T>
struct IsMatrixView : std::false_type {};
template <class S>
struct IsMatrixView<MatrixView<S>> : std::true_type {};
}  // namespace detail

/// Anything with a `value_type` that converts to a read-only view of it, except a read-only
/// view itself: a mutable MatrixView, a Matrix, a FixedMatrix. The reductions and products
/// accept these through forwarding overloads, so `squared_norm(m)` works for all of them.
template <class T>
concept ReadableMatrix = requires { typename std::remove_cvref_t<T>::value_type; } &&
    !std::is_same_v<std::remove_cvref_t<T>, MatrixView<const typename std::remove_cvref_t<T>::value_type>> &&
    std::is_convertible_v<const std::remove_cvref_t<T>&, MatrixView<const typename std::remove_cvref_t<T>::value_type>>;

/// A non-const owning matrix (Matrix, FixedMatrix, or a user type with the same
/// conversions) passed as an lvalue where a mutable view is expected. Views themselves are
/// excluded: they take the primary overloads.
template <class T>
concept WritableMatrix = std::is_lvalue_reference_v<T> && !std::is_const_v<std::remove_reference_t<T>> &&
    !detail::IsMatrixView<std::remove_cvref_t<T>>::value &&
    requires { typename std::remove_cvref_t<T>::value_type; } &&
    std::is_convertible_v<T, MatrixView<typename std::remove_cvref_t<T>::value_type>>;

/// The element type of a matrix-like type.
template <class T>
using matrix_value_t = typename std::remove_cvref_t<T>::value_type;

// ---- element-wise operations and reductions ---------------------------------------------
// All are O(rows * cols), allocate nothing, and walk row by row with a unit-stride inner
// loop that compilers vectorize. Shape mismatches are asserted. Unless stated otherwise the
// output must not partially overlap an input (identical views are fine where noted).

/// Sets every element of m to value.
template <class S>
constexpr void fill(MatrixView<S> m, std::type_identity_t<S> value) noexcept;

/// to = from. Precondition (asserted): same shape. `from` and `to` may be the same view;
/// otherwise they must not overlap.
template <class S>
constexpr void copy(MatrixView<const std::type_identity_t<S>> from, MatrixView<S> to) noexcept;

/// m(r, c) = f(m(r, c)) for every element, row by row, left to right.
template <class S, class F>
constexpr void apply(MatrixView<S> m, F f);

/// Adds v to every row of m (the bias of a layer). Precondition (asserted): v.size() == m.cols().
template <class S>
constexpr void add_row_vector(MatrixView<S> m, std::span<const std::type_identity_t<S>> v) noexcept;

/// y += alpha * x. Precondition (asserted): same shape. x may be the same view as y.
template <class S>
constexpr void axpy(std::type_identity_t<S> alpha, MatrixView<const std::type_identity_t<S>> x, MatrixView<S> y) noexcept;

/// m *= alpha.
template <class S>
constexpr void scale(MatrixView<S> m, std::type_identity_t<S> alpha) noexcept;

/// Column sums: out[c] = sum over r of m(r, c), summed in increasing r (the bias gradient).
/// Precondition (asserted): out.size() == m.cols(). out is overwritten, not accumulated.
template <class S>
constexpr void sum_rows(MatrixView<const S> m, std::span<std::type_identity_t<S>> out) noexcept;
template <ReadableMatrix M>
constexpr void sum_rows(const M& m, std::span<matrix_value_t<M>> out) noexcept {
  sum_rows<matrix_value_t<M>>(MatrixView<const matrix_value_t<M>>(m), out);
}

/// Row sums: out[r] = sum over c of m(r, c), summed in increasing c.
/// Precondition (asserted): out.size() == m.rows(). out is overwritten, not accumulated.
template <class S>
constexpr void sum_cols(MatrixView<const S> m, std::span<std::type_identity_t<S>> out) noexcept;
template <ReadableMatrix M>
constexpr void sum_cols(const M& m, std::span<matrix_value_t<M>> out) noexcept {
  sum_cols<matrix_value_t<M>>(MatrixView<const matrix_value_t<M>>(m), out);
}

/// Sum of squares of all elements (squared Frobenius norm), accumulated in S.
template <class S>
constexpr S squared_norm(MatrixView<const S> m) noexcept;
template <ReadableMatrix M>
constexpr matrix_value_t<M> squared_norm(const M& m) noexcept {
  return squared_norm<matrix_value_t<M>>(MatrixView<const matrix_value_t<M>>(m));
}

/// Sum of squared element differences (a - b)^2 (the reconstruction error of an RBM).
/// Precondition (asserted): same shape.
template <class S>
constexpr S squared_distance(MatrixView<const S> a, MatrixView<const std::type_identity_t<S>> b) noexcept;
template <ReadableMatrix M>
constexpr matrix_value_t<M> squared_distance(const M& a, MatrixView<const matrix_value_t<M>> b) noexcept {
  return squared_distance<matrix_value_t<M>>(MatrixView<const matrix_value_t<M>>(a), b);
}

// Owning matrices passed where a mutable view is expected forward to the view overloads.
template <class M>
  requires WritableMatrix<M&>
constexpr void fill(M& m, matrix_value_t<M> value) noexcept {
  fill(MatrixView<matrix_value_t<M>>(m), value);
}
template <class M>
  requires WritableMatrix<M&>
constexpr void copy(MatrixView<const matrix_value_t<M>> from, M& to) noexcept {
  copy(from, MatrixView<matrix_value_t<M>>(to));
}
template <class M, class F>
  requires WritableMatrix<M&>
constexpr void apply(M& m, F f) {
  apply(MatrixView<matrix_value_t<M>>(m), f);
}
template <class M>
  requires WritableMatrix<M&>
constexpr void add_row_vector(M& m, std::span<const matrix_value_t<M>> v) noexcept {
  add_row_vector(MatrixView<matrix_value_t<M>>(m), v);
}
template <class M>
  requires WritableMatrix<M&>
constexpr void axpy(matrix_value_t<M> alpha, MatrixView<const matrix_value_t<M>> x, M& y) noexcept {
  axpy(alpha, x, MatrixView<matrix_value_t<M>>(y));
}
template <class M>
  requires WritableMatrix<M&>
constexpr void scale(M& m, matrix_value_t<M> alpha) noexcept {
  scale(MatrixView<matrix_value_t<M>>(m), alpha);
}

// ---- definitions ------------------------------------------------------------------------

template <class S>
constexpr void fill(MatrixView<S> m, std::type_identity_t<S> value) noexcept {
  for (std::size_t r = 0; r < m.rows(); ++r)
    for (S& x : m.row(r)) x = value;
}

template <class S>
constexpr void copy(MatrixView<const std::type_identity_t<S>> from, MatrixView<S> to) noexcept {
  DEEPSIG_ASSERT(from.rows() == to.rows() && from.cols() == to.cols());
  if (from.data() == to.data()) return;
  for (std::size_t r = 0; r < to.rows(); ++r) {
    const S* src = from.data() + r * from.stride();
    S* dst = to.data() + r * to.stride();
    for (std::size_t c = 0; c < to.cols(); ++c) dst[c] = src[c];
  }
}

template <class S, class F>
constexpr void apply(MatrixView<S> m, F f) {
  for (std::size_t r = 0; r < m.rows(); ++r)
    for (S& x : m.row(r)) x = f(x);
}

template <class S>
constexpr void add_row_vector(MatrixView<S> m, std::span<const std::type_identity_t<S>> v) noexcept {
  DEEPSIG_ASSERT(v.size() == m.cols());
  for (std::size_t r = 0; r < m.rows(); ++r) {
    S* dst = m.data() + r * m.stride();
    for (std::size_t c = 0; c < m.cols(); ++c) dst[c] += v[c];
  }
}

template <class S>
constexpr void axpy(std::type_identity_t<S> alpha, MatrixView<const std::type_identity_t<S>> x, MatrixView<S> y) noexcept {
  DEEPSIG_ASSERT(x.rows() == y.rows() && x.cols() == y.cols());
  for (std::size_t r = 0; r < y.rows(); ++r) {
    const S* src = x.data() + r * x.stride();
    S* dst = y.data() + r * y.stride();
    for (std::size_t c = 0; c < y.cols(); ++c) dst[c] += alpha * src[c];
  }
}

template <class S>
constexpr void scale(MatrixView<S> m, std::type_identity_t<S> alpha) noexcept {
  for (std::size_t r = 0; r < m.rows(); ++r)
    for (S& x : m.row(r)) x *= alpha;
}

template <class S>
constexpr void sum_rows(MatrixView<const S> m, std::span<std::type_identity_t<S>> out) noexcept {
  DEEPSIG_ASSERT(out.size() == m.cols());
  for (S& x : out) x = S{};
  // Row-wise accumulation keeps the inner loop unit-stride (vectorizable) while each
  // out[c] is still summed in increasing r.
  for (std::size_t r = 0; r < m.rows(); ++r) {
    const S* src = m.data() + r * m.stride();
    for (std::size_t c = 0; c < m.cols(); ++c) out[c] += src[c];
  }
}

template <class S>
constexpr void sum_cols(MatrixView<const S> m, std::span<std::type_identity_t<S>> out) noexcept {
  DEEPSIG_ASSERT(out.size() == m.rows());
  for (std::size_t r = 0; r < m.rows(); ++r) {
    S acc{};
    for (const S& x : m.row(r)) acc += x;
    out[r] = acc;
  }
}

template <class S>
constexpr S squared_norm(MatrixView<const S> m) noexcept {
  S acc{};
  for (std::size_t r = 0; r < m.rows(); ++r)
    for (const S& x : m.row(r)) acc += x * x;
  return acc;
}

template <class S>
constexpr S squared_distance(MatrixView<const S> a, MatrixView<const std::type_identity_t<S>> b) noexcept {
  DEEPSIG_ASSERT(a.rows() == b.rows() && a.cols() == b.cols());
  S acc{};
  for (std::size_t r = 0; r < a.rows(); ++r) {
    const S* pa = a.data() + r * a.stride();
    const S* pb = b.data() + r * b.stride();
    for (std::size_t c = 0; c < a.cols(); ++c) {
      const S d = pa[c] - pb[c];
      acc += d * d;
    }
  }
  return acc;
}

DEEPSIG_END_NAMESPACE
