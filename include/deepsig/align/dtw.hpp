// deepsig: dynamic time warping over any cost function.
//
// Wang & Neff (MIG 2015) use DTW twice: section 4.2 validates the Hamming distance of deep
// signatures against the "Euclidean distance with dynamic time warping" between segments, and
// section 4.3 aligns a corrupted segment with its retrieved match before copying a channel
// over. Section 4.2 also aligns sequences of signatures with Hamming costs. So the core here is
// generic: `dtw(n, m, cost)` calls `cost(i, j)` for the cells it needs and knows nothing about
// frames; `dtw_frames` is the frame-wise Euclidean convenience.
//
// Recurrence (the standard one, steps (1,0), (0,1), (1,1), all of weight 1):
//   D(0,0) = cost(0,0)
//   D(i,j) = cost(i,j) + min(D(i-1,j), D(i,j-1), D(i-1,j-1))
// and the result is D(n-1, m-1): the sum of the cell costs along the cheapest monotone path
// from (0,0) to (n-1,m-1). It is not normalized by the path length (divide by path.size() or
// by n+m if you want a per-step figure).
//
// Band (Sakoe-Chiba): row i may use the columns within `band` of the straight line from (0,0)
// to (n-1,m-1), c(i) = floor(i (m-1) / (n-1)); precisely [c(i) - band, max(c(i), c(i+1)-1) + band]
// clipped to [0, m-1] (the last row ends at m-1, a single row spans all columns). The extra
// max(...) term keeps the band connected when m > n, so (n-1,m-1) is always reachable, even for
// band 0; band 0 on equal lengths is the diagonal, i.e. the sum of cost(i,i).
//
// Memory: two band-wide rows when no path is wanted; the band's cells (n x m without a band)
// when it is. Time: one cost call per cell in the band.
//
// Subsequence DTW (`dtw_subsequence`, open begin and end): the short sequence (n rows) must be
// used whole, the long one (m columns) may start and end anywhere. Row 0 is not accumulated,
// D(0,j) = cost(0,j), and the result is min_j D(n-1, j) with the columns [begin, end] where the
// cheapest path starts and ends in the long sequence (Mueller, "Information Retrieval for Music
// and Motion", 2007, section 4.4). It finds "where in this long clip does the query happen".
//
// Lower bounds and a pruned nearest-neighbour search over frames live in align/dtw_bounds.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <concepts>
#include <optional>
#include <ranges>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "deepsig/config.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Options of dtw and dtw_frames.
struct DtwOptions {
  /// Sakoe-Chiba half-width in cells around the scaled diagonal (see the header comment);
  /// nullopt: no band, every cell.
  std::optional<std::size_t> band;
  /// Also return the warping path (costs memory for the band's cells).
  bool want_path = false;
  /// Early abandoning: as soon as every cell of a row exceeds this, the result is +inf; a
  /// final cost above it is also reported as +inf. Valid only for non-negative costs (then a
  /// row's minimum is a lower bound on the result), so a result <= abandon_above is exact.
  double abandon_above = std::numeric_limits<double>::infinity();
  /// Tighter abandoning (the UCR suite's cumulative bound): when not empty, it has n entries
  /// and remaining_rows[i] is a lower bound on what rows i+1..n-1 add to any path (for
  /// example the suffix sums of per-row LB_Keogh terms, align/dtw_bounds.hpp). Row i is then
  /// abandoned when its minimum plus remaining_rows[i] exceeds abandon_above. A wrong bound
  /// (too large) gives wrong +inf results; the caller vouches for it.
  std::span<const double> remaining_rows;
};

/// What dtw returns. `cost` is D(n-1, m-1), or +inf when abandoned (or n or m is 0).
/// `path` (only if want_path and not abandoned) lists the cells (i, j) from (0,0) to
/// (n-1, m-1); consecutive cells differ by (1,0), (0,1) or (1,1).
struct DtwResult {
  double cost = std::numeric_limits<double>::infinity();
  std::vector<std::pair<std::uint32_t, std::uint32_t>> path;
};

/// The columns [lo, hi] that row i may use for sequences of n and m (n, m >= 1, i < n), for
/// a band of half-width `band` (nullopt: [0, m-1]). Exposed for lower bounds that must visit
/// exactly the cells dtw visits.
struct DtwRowSpan {
  std::size_t lo = 0;
  std::size_t hi = 0;
};
inline DtwRowSpan dtw_row_span(std::size_t n, std::size_t m, std::optional<std::size_t> band,
                               std::size_t i) noexcept;

/// DTW of sequences of lengths n and m under `cost(i, j) -> double` (called at most once per
/// cell, rows in increasing order and, within a row, columns in increasing order).
/// Ties in the path prefer the diagonal step, then (i-1, j), then (i, j-1).
/// n == 0 or m == 0: cost +inf, empty path. Throws std::length_error if n or m exceeds 2^32-1,
/// and whatever `cost` throws. Allocates as described in the header comment.
template <class Cost>
DtwResult dtw(std::size_t n, std::size_t m, Cost&& cost, const DtwOptions& options = {});

/// DTW of two sequences of any element types under `cost(a[i], b[j]) -> double` (frames,
/// channel vectors, signatures...): the same recurrence, band, path and abandoning as the
/// index form above, which it calls with cost(i, j) = cost(a[i], b[j]).
template <std::ranges::random_access_range A, std::ranges::random_access_range B, class Cost>
  requires std::invocable<Cost&, std::ranges::range_reference_t<const A>, std::ranges::range_reference_t<const B>>
DtwResult dtw(const A& a, const B& b, Cost&& cost, const DtwOptions& options = {});

/// Options of dtw_subsequence.
struct SubsequenceOptions {
  /// Also return the warping path (costs n x m cells of memory instead of 2 m).
  bool want_path = false;
  /// Early abandoning as in DtwOptions: once every cell of a row exceeds it, the result is
  /// +inf. Valid for non-negative costs only.
  double abandon_above = std::numeric_limits<double>::infinity();
};

/// The best place of a short sequence inside a long one. `cost` is min_j D(n-1, j) (+inf if
/// abandoned or empty); `begin` and `end` are the first and last columns (inclusive) of the
/// long sequence on the cheapest path; `path` (on request) runs from (0, begin) to (n-1, end).
struct SubsequenceMatch {
  double cost = std::numeric_limits<double>::infinity();
  std::size_t begin = 0;
  std::size_t end = 0;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> path;
};

/// Subsequence DTW (see the header comment): every row of the short sequence (n) against any
/// run of columns of the long one (m). Ties: the smallest end column; along the path the same
/// step preference as dtw (diagonal, then (i-1, j), then (i, j-1)). cost(i, j) is called once
/// per cell, rows in increasing order. O(n m) time; O(m) memory (O(n m) with want_path).
/// n == 0 or m == 0: cost +inf. Throws std::length_error beyond 2^32-1 and what cost throws.
template <class Cost>
SubsequenceMatch dtw_subsequence(std::size_t n, std::size_t m, Cost&& cost, const SubsequenceOptions& options = {});

/// DTW of two sequences of frames of `dims` floats each (a: n x dims, b: m x dims, row-major)
/// with the Euclidean distance between frames as the cell cost, sqrt(sum_d (a_d - b_d)^2)
/// (not squared: the paper's "Euclidean distance with dynamic time warping"; accumulated in
/// float per frame pair, summed in double along the path).
/// Precondition: a and b point to n*dims and m*dims floats (may be null when that is 0).
/// The cost rows are computed for a whole band row at once from a transposed copy of b, so the
/// inner loop runs over contiguous memory and vectorizes (GCC -O3, Clang -O2; no -ffast-math
/// needed: there is no reduction across lanes). Allocates m x dims floats plus the
/// dtw buffers.
inline DtwResult dtw_frames(const float* a, std::size_t n, const float* b, std::size_t m, std::size_t dims,
                            const DtwOptions& options = {});

// ---- implementation ------------------------------------------------------------------------
// (Kept in this header: it is short, and align/ has no detail/ folder yet.)

#if defined(__GNUC__) || defined(__clang__) || defined(_MSC_VER)
#define DEEPSIG_DTW_RESTRICT __restrict
#else
#define DEEPSIG_DTW_RESTRICT
#endif

inline DtwRowSpan dtw_row_span(std::size_t n, std::size_t m, std::optional<std::size_t> band,
                               std::size_t i) noexcept {
  DEEPSIG_ASSERT(n >= 1 && m >= 1 && i < n);
  if (!band || n == 1) return {0, m - 1};
  // 64-bit products: i, m < 2^32, so i * (m - 1) fits.
  auto centre = [&](std::size_t r) {
    return static_cast<std::size_t>(static_cast<std::uint64_t>(r) * (m - 1) / (n - 1));
  };
  const std::size_t c = centre(i);
  std::size_t top = c;
  if (i + 1 < n) {
    const std::size_t next = centre(i + 1);
    if (next > 0 && next - 1 > top) top = next - 1;
  }
  const std::size_t w = *band;
  DtwRowSpan s;
  s.lo = c > w ? c - w : 0;
  s.hi = (w >= m - 1 - top) ? m - 1 : top + w;
  return s;
}

template <class Cost>
DtwResult dtw(std::size_t n, std::size_t m, Cost&& cost, const DtwOptions& options) {
  DtwResult result;
  if (n == 0 || m == 0) return result;
  constexpr std::size_t kMaxLen = std::numeric_limits<std::uint32_t>::max();
  if (n > kMaxLen || m > kMaxLen) throw std::length_error("dtw: sequences longer than 2^32-1");
  if (!options.remaining_rows.empty() && options.remaining_rows.size() != n)
    throw std::invalid_argument("dtw: remaining_rows has " + std::to_string(options.remaining_rows.size()) +
                                " entries for " + std::to_string(n) + " rows");
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double limit = options.abandon_above;

  // Storage: with a path, every band cell (row i at offset[i]); without, two rows as wide as
  // the widest band row, used alternately.
  std::vector<std::size_t> offset;
  std::size_t width = 0;
  if (options.want_path) offset.resize(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const DtwRowSpan s = dtw_row_span(n, m, options.band, i);
    const std::size_t w = s.hi - s.lo + 1;
    if (options.want_path) offset[i + 1] = offset[i] + w;
    if (w > width) width = w;
  }
  std::vector<double> cells(options.want_path ? offset[n] : 2 * width);

  DtwRowSpan prev{};
  const double* prow = nullptr;
  for (std::size_t i = 0; i < n; ++i) {
    const DtwRowSpan s = dtw_row_span(n, m, options.band, i);
    double* row = options.want_path ? cells.data() + offset[i] : cells.data() + (i % 2) * width;
    double row_min = kInf;
    for (std::size_t j = s.lo; j <= s.hi; ++j) {
      double best = kInf;
      if (i == 0) {
        best = j == 0 ? 0.0 : row[j - 1 - s.lo];
      } else {
        if (j >= prev.lo && j <= prev.hi) best = prow[j - prev.lo];
        if (j >= 1 && j - 1 >= prev.lo && j - 1 <= prev.hi) best = (std::min)(best, prow[j - 1 - prev.lo]);
        if (j > s.lo) best = (std::min)(best, row[j - 1 - s.lo]);
      }
      const double v = static_cast<double>(cost(i, j)) + best;
      row[j - s.lo] = v;
      row_min = (std::min)(row_min, v);
    }
    // Every cell of this row (plus what the rows below must add) exceeds the bound.
    if (row_min + (options.remaining_rows.empty() ? 0.0 : options.remaining_rows[i]) > limit) return result;
    prev = s;
    prow = row;
  }
  const double total = prow[m - 1 - prev.lo];
  if (total > limit) return result;
  result.cost = total;
  if (!options.want_path) return result;

  // Backtrack over the stored band: the cheapest predecessor, ties to the diagonal, then up.
  auto at = [&](std::size_t i, std::size_t j) {
    const DtwRowSpan s = dtw_row_span(n, m, options.band, i);
    return (j < s.lo || j > s.hi) ? kInf : cells[offset[i] + (j - s.lo)];
  };
  std::size_t i = n - 1;
  std::size_t j = m - 1;
  result.path.reserve(n + m - 1);
  result.path.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
  while (i > 0 || j > 0) {
    if (i == 0) {
      --j;
    } else if (j == 0) {
      --i;
    } else {
      const double diag = at(i - 1, j - 1);
      const double up = at(i - 1, j);
      const double left = at(i, j - 1);
      if (diag <= up && diag <= left) {
        --i;
        --j;
      } else if (up <= left) {
        --i;
      } else {
        --j;
      }
    }
    result.path.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
  }
  std::reverse(result.path.begin(), result.path.end());
  return result;
}

template <std::ranges::random_access_range A, std::ranges::random_access_range B, class Cost>
  requires std::invocable<Cost&, std::ranges::range_reference_t<const A>, std::ranges::range_reference_t<const B>>
DtwResult dtw(const A& a, const B& b, Cost&& cost, const DtwOptions& options) {
  const auto first_a = std::ranges::begin(a);
  const auto first_b = std::ranges::begin(b);
  const auto n = static_cast<std::size_t>(std::ranges::size(a));
  const auto m = static_cast<std::size_t>(std::ranges::size(b));
  return dtw(
      n, m,
      [&](std::size_t i, std::size_t j) -> double {
        return static_cast<double>(cost(first_a[static_cast<std::ptrdiff_t>(i)], first_b[static_cast<std::ptrdiff_t>(j)]));
      },
      options);
}

template <class Cost>
SubsequenceMatch dtw_subsequence(std::size_t n, std::size_t m, Cost&& cost, const SubsequenceOptions& options) {
  SubsequenceMatch result;
  if (n == 0 || m == 0) return result;
  constexpr std::size_t kMaxLen = std::numeric_limits<std::uint32_t>::max();
  if (n > kMaxLen || m > kMaxLen) throw std::length_error("dtw_subsequence: sequences longer than 2^32-1");
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double limit = options.abandon_above;
  // Rows of D; with a path all n rows are kept, else two. Without a path the start column of
  // each cell's cheapest path travels along with it (same tie rule as the backtrack).
  std::vector<double> cells(options.want_path ? n * m : 2 * m);
  std::vector<std::size_t> starts(options.want_path ? 0 : 2 * m);
  for (std::size_t i = 0; i < n; ++i) {
    double* row = cells.data() + (options.want_path ? i * m : (i % 2) * m);
    const double* prow = i == 0 ? nullptr : cells.data() + (options.want_path ? (i - 1) * m : ((i - 1) % 2) * m);
    std::size_t* srow = options.want_path ? nullptr : starts.data() + (i % 2) * m;
    const std::size_t* psrow = (options.want_path || i == 0) ? nullptr : starts.data() + ((i - 1) % 2) * m;
    double row_min = kInf;
    for (std::size_t j = 0; j < m; ++j) {
      double best = 0.0;
      std::size_t start = j;
      if (i > 0) {
        // Preference order diagonal, up, left: a later candidate wins only if strictly cheaper.
        best = kInf;
        if (j > 0) {
          best = prow[j - 1];
          if (psrow) start = psrow[j - 1];
        }
        if (prow[j] < best) {
          best = prow[j];
          if (psrow) start = psrow[j];
        }
        if (j > 0 && row[j - 1] < best) {
          best = row[j - 1];
          if (srow) start = srow[j - 1];
        }
      }
      const double v = static_cast<double>(cost(i, j)) + best;
      row[j] = v;
      if (srow) srow[j] = start;
      row_min = (std::min)(row_min, v);
    }
    if (row_min > limit) return result;
  }
  const double* last = cells.data() + (options.want_path ? (n - 1) * m : ((n - 1) % 2) * m);
  std::size_t end = 0;
  for (std::size_t j = 1; j < m; ++j)
    if (last[j] < last[end]) end = j;
  if (last[end] > limit) return result;
  result.cost = last[end];
  result.end = end;
  if (!options.want_path) {
    result.begin = starts[((n - 1) % 2) * m + end];
    return result;
  }
  // Backtrack with the forward pass's preference; row 0 has no predecessor (open begin).
  std::size_t i = n - 1;
  std::size_t j = end;
  result.path.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
  while (i > 0) {
    const double* prow = cells.data() + (i - 1) * m;
    const double* row = cells.data() + i * m;
    double best = kInf;
    int step = 0;  // 0 diagonal, 1 up, 2 left
    if (j > 0) best = prow[j - 1];
    if (prow[j] < best) {
      best = prow[j];
      step = 1;
    }
    if (j > 0 && row[j - 1] < best) step = 2;
    if (step == 0) {
      --i;
      --j;
    } else if (step == 1) {
      --i;
    } else {
      --j;
    }
    result.path.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
  }
  result.begin = j;
  std::reverse(result.path.begin(), result.path.end());
  return result;
}

namespace detail {
/// acc[k] += (a - b[k])^2 for k < w. Non-aliasing pointers as parameters, so the loop
/// vectorizes without a run-time overlap check (GCC -O3, Clang -O2).
inline void dtw_add_squares(float* DEEPSIG_DTW_RESTRICT acc, const float* DEEPSIG_DTW_RESTRICT b, float a,
                            std::size_t w) noexcept {
  for (std::size_t k = 0; k < w; ++k) {
    const float diff = a - b[k];
    acc[k] += diff * diff;
  }
}
}  // namespace detail

namespace detail {
/// dtw_frames with b already transposed (bt: dims x m) and a reusable row buffer (m floats):
/// the form a search over many candidates uses to pay the transpose once per candidate.
inline DtwResult dtw_frames_transposed(const float* a, std::size_t n, const float* bt, std::size_t m, std::size_t dims,
                                       const DtwOptions& options, std::vector<float>& row) {
  if (n == 0 || m == 0) return {};
  row.assign(m, 0.0f);
  std::size_t cached = static_cast<std::size_t>(-1);
  auto cost = [&](std::size_t i, std::size_t j) -> double {
    if (i != cached) {
      const DtwRowSpan s = dtw_row_span(n, m, options.band, i);
      float* acc = row.data() + s.lo;
      const std::size_t w = s.hi - s.lo + 1;
      for (std::size_t k = 0; k < w; ++k) acc[k] = 0.0f;
      for (std::size_t d = 0; d < dims; ++d) dtw_add_squares(acc, bt + d * m + s.lo, a[i * dims + d], w);
      cached = i;
    }
    return std::sqrt(static_cast<double>(row[j]));
  };
  return dtw(n, m, cost, options);
}

/// b (m x dims) transposed to dims x m.
inline void dtw_transpose_frames(const float* b, std::size_t m, std::size_t dims, std::vector<float>& bt) {
  bt.resize(dims * m);
  for (std::size_t j = 0; j < m; ++j)
    for (std::size_t d = 0; d < dims; ++d) bt[d * m + j] = b[j * dims + d];
}
}  // namespace detail

inline DtwResult dtw_frames(const float* a, std::size_t n, const float* b, std::size_t m, std::size_t dims,
                            const DtwOptions& options) {
  if (n == 0 || m == 0) return {};
  // b transposed to dims x m, so one band row's costs are `dims` passes over contiguous floats.
  std::vector<float> bt, row;
  detail::dtw_transpose_frames(b, m, dims, bt);
  return detail::dtw_frames_transposed(a, n, bt.data(), m, dims, options, row);
}

#undef DEEPSIG_DTW_RESTRICT

DEEPSIG_END_NAMESPACE
