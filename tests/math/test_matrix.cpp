// Tests for deepsig/math/matrix.hpp: views, owning matrices, FixedMatrix in constant
// expressions, element-wise operations and reductions (checked against hand-computed values
// and against plain loops on strided blocks).
#include <deepsig/math/matrix.hpp>

#include <gtest/gtest.h>

#include <cstddef>
#include <numeric>
#include <type_traits>
#include <vector>

namespace {

using deepsig::FixedMatrix;
using deepsig::Matrix;
using deepsig::MatrixView;

// A 4 x 5 matrix with m(r, c) = 10 r + c.
Matrix<double> numbered(std::size_t rows = 4, std::size_t cols = 5) {
  Matrix<double> m(rows, cols);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) m(r, c) = static_cast<double>(10 * r + c);
  return m;
}

// ---- compile-time checks ------------------------------------------------------------

static_assert(std::is_convertible_v<MatrixView<float>, MatrixView<const float>>);
static_assert(!std::is_convertible_v<MatrixView<const float>, MatrixView<float>>);
static_assert(std::is_convertible_v<Matrix<float>&, MatrixView<float>>);
static_assert(std::is_convertible_v<const Matrix<float>&, MatrixView<const float>>);
static_assert(!std::is_convertible_v<const Matrix<float>&, MatrixView<float>>);
static_assert(std::is_trivially_copyable_v<MatrixView<float>>);
static_assert(sizeof(FixedMatrix<float, 3, 4>) == 12 * sizeof(float), "FixedMatrix must not be over-aligned or padded");
static_assert(alignof(FixedMatrix<float, 3, 4>) == alignof(float));
static_assert(deepsig::ReadableMatrix<Matrix<float>> && deepsig::ReadableMatrix<MatrixView<float>> &&
              !deepsig::ReadableMatrix<MatrixView<const float>>);

constexpr FixedMatrix<int, 2, 3> make_fixed() {
  FixedMatrix<int, 2, 3> m;
  for (std::size_t r = 0; r < 2; ++r)
    for (std::size_t c = 0; c < 3; ++c) m(r, c) = static_cast<int>(r * 3 + c + 1);  // 1..6
  return m;
}

constexpr int fixed_checks() {
  FixedMatrix<int, 2, 3> m = make_fixed();
  int s = 0;
  for (int x : m.row(1)) s += x;  // 4 + 5 + 6
  MatrixView<int> v = m.view();
  v(0, 0) = 100;  // writes through to m
  deepsig::scale(v, 2);
  return s * 1000 + m(0, 0);  // 15 * 1000 + 200
}

static_assert(make_fixed()(1, 2) == 6);
static_assert(make_fixed().rows() == 2 && make_fixed().cols() == 3 && make_fixed().size() == 6);
static_assert(fixed_checks() == 15200);
static_assert(deepsig::squared_norm(make_fixed()) == 1 + 4 + 9 + 16 + 25 + 36);
static_assert(FixedMatrix<int, 2, 2>(std::array<int, 4>{1, 2, 3, 4}) == FixedMatrix<int, 2, 2>(std::array<int, 4>{1, 2, 3, 4}));
static_assert(FixedMatrix<int, 2, 2>() == FixedMatrix<int, 2, 2>(std::array<int, 4>{0, 0, 0, 0}));

// ---- views --------------------------------------------------------------------------

TEST(MatrixView, DefaultIsEmpty) {
  MatrixView<float> v;
  EXPECT_EQ(v.rows(), 0u);
  EXPECT_EQ(v.cols(), 0u);
  EXPECT_EQ(v.data(), nullptr);
  EXPECT_TRUE(v.empty());
}

TEST(MatrixView, StridedAccessAndRows) {
  std::vector<int> buf(3 * 7);
  std::iota(buf.begin(), buf.end(), 0);
  MatrixView<int> v(buf.data(), 3, 5, 7);
  EXPECT_EQ(v(0, 0), 0);
  EXPECT_EQ(v(1, 0), 7);
  EXPECT_EQ(v(2, 4), 18);
  EXPECT_EQ(v.row(2).size(), 5u);
  EXPECT_EQ(v.row(2)[1], 15);
  EXPECT_FALSE(v.is_contiguous());
  v(1, 1) = -1;
  EXPECT_EQ(buf[8], -1);
}

TEST(MatrixView, BlockAndRowsRange) {
  Matrix<double> m = numbered();
  MatrixView<double> b = m.view().block(1, 2, 2, 3);
  EXPECT_EQ(b.rows(), 2u);
  EXPECT_EQ(b.cols(), 3u);
  EXPECT_EQ(b.stride(), 5u);
  EXPECT_EQ(b(0, 0), 12.0);
  EXPECT_EQ(b(1, 2), 24.0);
  MatrixView<double> bb = b.block(1, 1, 1, 2);
  EXPECT_EQ(bb(0, 0), 23.0);
  EXPECT_EQ(bb(0, 1), 24.0);
  MatrixView<const double> rr = m.view().rows_range(2, 2);
  EXPECT_EQ(rr.rows(), 2u);
  EXPECT_EQ(rr.cols(), 5u);
  EXPECT_EQ(rr(0, 0), 20.0);
  EXPECT_EQ(rr(1, 4), 34.0);
  // Empty blocks at the far edge are allowed.
  EXPECT_TRUE(m.view().block(4, 5, 0, 0).empty());
  EXPECT_TRUE(b.rows_range(2, 0).empty());
}

TEST(MatrixView, ConstConversion) {
  Matrix<float> m(2, 2, 3.0f);
  MatrixView<float> v = m;
  MatrixView<const float> cv = v;
  EXPECT_EQ(cv.data(), m.data());
  EXPECT_EQ(cv(1, 1), 3.0f);
  const Matrix<float>& cm = m;
  MatrixView<const float> cv2 = cm;
  EXPECT_EQ(cv2.data(), m.data());
  EXPECT_EQ(cm.view().stride(), 2u);
}

// ---- owning matrices ---------------------------------------------------------------

TEST(Matrix, ConstructFillResize) {
  Matrix<float> m(3, 4, 1.5f);
  EXPECT_EQ(m.rows(), 3u);
  EXPECT_EQ(m.cols(), 4u);
  EXPECT_EQ(m.size(), 12u);
  EXPECT_EQ(m.stride(), 4u);
  for (std::size_t r = 0; r < 3; ++r)
    for (float x : m.row(r)) EXPECT_EQ(x, 1.5f);
  m(2, 3) = 7.0f;
  EXPECT_EQ(m.data()[11], 7.0f);
  m.fill(-2.0f);
  EXPECT_EQ(m(2, 3), -2.0f);
  const float* before = m.data();
  m.resize(2, 6, 9.0f);  // same element count: no reallocation, every element reset
  EXPECT_EQ(m.data(), before);
  EXPECT_EQ(m.rows(), 2u);
  EXPECT_EQ(m.cols(), 6u);
  for (std::size_t r = 0; r < 2; ++r)
    for (float x : m.row(r)) EXPECT_EQ(x, 9.0f);
  m.resize(0, 3);
  EXPECT_TRUE(m.empty());
  EXPECT_EQ(m.cols(), 3u);
  Matrix<float> d;
  EXPECT_TRUE(d.empty());
  EXPECT_EQ(d.rows(), 0u);
}

TEST(Matrix, CopyAndEquality) {
  Matrix<double> a = numbered();
  Matrix<double> b = a;
  EXPECT_EQ(a, b);
  b(3, 4) = 0.0;
  EXPECT_NE(a, b);
  EXPECT_NE(Matrix<double>(2, 3), Matrix<double>(3, 2));
}

// ---- element-wise operations --------------------------------------------------------

// Checks that every element of parent outside the block [r0, r0+nr) x [c0, c0+nc) still
// equals the corresponding element of original.
void expect_outside_untouched(const Matrix<double>& parent, const Matrix<double>& original, std::size_t r0,
                              std::size_t c0, std::size_t nr, std::size_t nc) {
  for (std::size_t r = 0; r < parent.rows(); ++r)
    for (std::size_t c = 0; c < parent.cols(); ++c) {
      const bool inside = r >= r0 && r < r0 + nr && c >= c0 && c < c0 + nc;
      if (!inside) {
        EXPECT_EQ(parent(r, c), original(r, c)) << "at " << r << "," << c;
      }
    }
}

TEST(Elementwise, FillScaleApplyOnBlock) {
  Matrix<double> m = numbered();
  const Matrix<double> original = m;
  MatrixView<double> b = m.view().block(1, 1, 2, 3);
  deepsig::fill(b, 2.0);
  deepsig::scale(b, 3.0);
  deepsig::apply(b, [](double x) { return x + 1.0; });
  for (std::size_t r = 0; r < 2; ++r)
    for (std::size_t c = 0; c < 3; ++c) EXPECT_EQ(b(r, c), 7.0);
  expect_outside_untouched(m, original, 1, 1, 2, 3);
  deepsig::fill(m, 0.5);  // Matrix overload
  EXPECT_EQ(m(0, 0), 0.5);
  deepsig::scale(m, 4.0);
  EXPECT_EQ(m(3, 4), 2.0);
}

TEST(Elementwise, CopyAxpyAddRowVector) {
  Matrix<double> src = numbered();
  Matrix<double> dst(4, 5, -1.0);
  const Matrix<double> original = dst;
  MatrixView<double> b = dst.view().block(2, 1, 2, 4);
  deepsig::copy(src.view().block(0, 0, 2, 4), b);
  EXPECT_EQ(b(0, 0), 0.0);
  EXPECT_EQ(b(1, 3), 13.0);
  expect_outside_untouched(dst, original, 2, 1, 2, 4);

  deepsig::axpy(2.0, src.view().block(1, 0, 2, 4), b);  // b += 2 * src[1..2, 0..3]
  EXPECT_EQ(b(0, 0), 0.0 + 2.0 * 10.0);
  EXPECT_EQ(b(1, 3), 13.0 + 2.0 * 23.0);
  expect_outside_untouched(dst, original, 2, 1, 2, 4);

  const std::vector<double> bias{1.0, 2.0, 3.0, 4.0};
  deepsig::add_row_vector(b, bias);
  EXPECT_EQ(b(0, 0), 21.0);
  EXPECT_EQ(b(1, 3), 13.0 + 46.0 + 4.0);
  expect_outside_untouched(dst, original, 2, 1, 2, 4);

  Matrix<double> whole = numbered();
  deepsig::copy(src, whole.view());
  EXPECT_EQ(whole, src);
  deepsig::copy(whole, whole.view());  // identical views: no-op
  EXPECT_EQ(whole, src);
  deepsig::axpy(-1.0, src, whole);  // Matrix overload
  EXPECT_EQ(deepsig::squared_norm(whole), 0.0);
}

// ---- reductions ---------------------------------------------------------------------

TEST(Reductions, SumsOnStridedBlock) {
  Matrix<double> m = numbered();
  MatrixView<const double> b = m.view().block(1, 1, 3, 2);  // rows 1..3, cols 1..2
  std::vector<double> col_sums(2, 99.0);
  deepsig::sum_rows(b, col_sums);  // overwritten, not accumulated
  EXPECT_EQ(col_sums[0], 11.0 + 21.0 + 31.0);
  EXPECT_EQ(col_sums[1], 12.0 + 22.0 + 32.0);
  std::vector<double> row_sums(3, 99.0);
  deepsig::sum_cols(b, row_sums);
  EXPECT_EQ(row_sums[0], 11.0 + 12.0);
  EXPECT_EQ(row_sums[2], 31.0 + 32.0);
  std::vector<double> all(5);
  deepsig::sum_rows(m, all);  // Matrix overload
  EXPECT_EQ(all[4], 4.0 + 14.0 + 24.0 + 34.0);
  MatrixView<double> mv = m.view();
  std::vector<double> rs(4);
  deepsig::sum_cols(mv, rs);  // mutable-view overload
  EXPECT_EQ(rs[0], 0.0 + 1 + 2 + 3 + 4);
}

TEST(Reductions, NormsAndDistances) {
  Matrix<float> a(2, 3);
  Matrix<float> b(2, 3);
  for (std::size_t i = 0; i < 6; ++i) {
    a.data()[i] = static_cast<float>(i);
    b.data()[i] = static_cast<float>(i) + (i % 2 == 0 ? 1.0f : -2.0f);
  }
  EXPECT_EQ(deepsig::squared_norm(a), 0.0f + 1 + 4 + 9 + 16 + 25);
  EXPECT_EQ(deepsig::squared_norm(a.view()), 55.0f);
  EXPECT_EQ(deepsig::squared_norm(MatrixView<const float>(a)), 55.0f);
  EXPECT_EQ(deepsig::squared_distance(a, b), 3 * 1.0f + 3 * 4.0f);
  EXPECT_EQ(deepsig::squared_distance(a.view(), b), 15.0f);
  EXPECT_EQ(deepsig::squared_distance(MatrixView<const float>(b), a), 15.0f);
  EXPECT_EQ(deepsig::squared_distance(a, a), 0.0f);
  // Strided: the block's elements only.
  EXPECT_EQ(deepsig::squared_norm(a.view().block(1, 1, 1, 2)), 16.0f + 25.0f);
  EXPECT_EQ(deepsig::squared_norm(MatrixView<const float>()), 0.0f);
}

TEST(Reductions, MatchPlainLoopsOnLargerBlock) {
  Matrix<double> m(33, 47);
  for (std::size_t i = 0; i < m.size(); ++i) m.data()[i] = static_cast<double>((i * 37) % 101) - 50.0;
  MatrixView<const double> b = m.view().block(3, 5, 29, 40);
  std::vector<double> cs(40), rs(29);
  deepsig::sum_rows(b, cs);
  deepsig::sum_cols(b, rs);
  double norm = 0.0;
  for (std::size_t c = 0; c < 40; ++c) {
    double s = 0.0;
    for (std::size_t r = 0; r < 29; ++r) s += b(r, c);
    EXPECT_EQ(cs[c], s);
  }
  for (std::size_t r = 0; r < 29; ++r) {
    double s = 0.0;
    for (std::size_t c = 0; c < 40; ++c) {
      s += b(r, c);
      norm += b(r, c) * b(r, c);
    }
    EXPECT_EQ(rs[r], s);
  }
  EXPECT_EQ(deepsig::squared_norm(b), norm);
}

}  // namespace
