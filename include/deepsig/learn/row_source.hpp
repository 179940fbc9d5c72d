// deepsig: where training reads its rows from, one mini-batch at a time.
//
// Training (Rbm::train, RbmStack::train, finetune_autoencoder, Model::train,
// MultiChannelEncoder::train) never needs the whole data set as one matrix: every step reads a
// shuffled mini-batch of rows, and every statistic over the whole set (the standardizer's
// means and deviations, the fine-tuning loss) is a sum over consecutive chunks. A RowSource is
// that access, and nothing more:
//
//   rows(), cols()           the shape of the data set;
//   gather(rows, out)        out.row(i) = row rows[i] (a shuffled mini-batch);
//   read(first, out)         out.row(i) = row first + i (a chunk, in order).
//
// So the data can live anywhere: in memory (MatrixRowSource, what the MatrixView overloads
// use), in a memory-mapped file, or nowhere at all (rows computed on demand from the motion
// they come from). Training itself then holds O(batch + model) memory, whatever rows() is:
// the Gaussian layer standardizes each batch as it is read (StandardizedRowSource,
// learn/standardize.hpp) and the upper layers read their inputs through the trained layers
// below (RbmStack::train, learn/stack.hpp) unless caching them fits the memory budget.
//
// Contract for implementations:
//  * The same row index gives the same values every time it is read (training reads every row
//    once per epoch and per layer; a source that changes under it trains on noise).
//  * gather() and read() are called with out.cols() == cols(), out.rows() equal to the number
//    of rows asked for, and indices < rows(). They may throw (a file source's io_error); the
//    training call propagates the exception and leaves its model unchanged (it is
//    transactional).
//  * A source is used by one thread at a time. Model::train with threads > 1 trains channels
//    in parallel, each from its own source: give every channel its own object.
//
// Why an abstract class rather than a concept: Model is configured at run time (its layout
// comes from a file), so its train() cannot be a template over the source type, and one
// virtual call per mini-batch of 100 rows costs nothing next to the batch's GEMMs. The
// training code is compiled once instead of once per source type.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <span>
#include <string>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/math/matrix.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Rows of training data (see the header comment for the contract).
class RowSource {
 public:
  virtual ~RowSource() = default;
  /// Number of rows (segments).
  [[nodiscard]] virtual std::size_t rows() const noexcept = 0;
  /// Values per row.
  [[nodiscard]] virtual std::size_t cols() const noexcept = 0;
  /// out.row(i) = row rows[i] for every i (out is rows.size() x cols()).
  virtual void gather(std::span<const std::uint32_t> rows, MatrixView<float> out) = 0;
  /// out.row(i) = row first + i for every i (out is count x cols()). The default gathers the
  /// rows by index; sources that can copy a run of rows at once override it.
  virtual void read(std::size_t first, MatrixView<float> out) {
    std::vector<std::uint32_t> idx(out.rows());
    std::iota(idx.begin(), idx.end(), static_cast<std::uint32_t>(first));
    gather(idx, out);
  }

 protected:
  RowSource() = default;
  RowSource(const RowSource&) = default;
  RowSource& operator=(const RowSource&) = default;
};

namespace detail {

// dst.row(r) = src.row(rows[r]). The rows of a shuffled epoch are scattered over a data set
// larger than the caches, so each copy waits for memory; prefetching the rows a few copies
// ahead keeps several rows in flight instead of one.
inline void gather_rows(MatrixView<const float> src, std::span<const std::uint32_t> rows, MatrixView<float> dst) {
  constexpr std::size_t kAhead = 4;
  constexpr std::size_t kLine = 64 / sizeof(float);
  auto prefetch = [&](std::size_t r) {
#if defined(__GNUC__)
    const float* const p = src.row(rows[r]).data();
    for (std::size_t i = 0; i < src.cols(); i += kLine) __builtin_prefetch(p + i, 0, 3);
#else
    (void)r;
#endif
  };
  for (std::size_t r = 0; r < (std::min)(kAhead, rows.size()); ++r) prefetch(r);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    if (r + kAhead < rows.size()) prefetch(r + kAhead);
    const auto from = src.row(rows[r]);
    std::copy(from.begin(), from.end(), dst.row(r).begin());
  }
}

// Channels trained in parallel read their sources from different threads: one object given
// for two channels would be used by two threads at once.
inline void check_distinct_sources(std::span<RowSource* const> sources) {
  for (std::size_t a = 0; a < sources.size(); ++a) {
    for (std::size_t b = a + 1; b < sources.size(); ++b) {
      if (sources[a] == sources[b]) {
        throw training_error("channels " + std::to_string(a) + " and " + std::to_string(b) +
                             " were given the same RowSource object, and threads > 1 would read it from two "
                             "threads at once: give each channel its own source");
      }
    }
  }
}

}  // namespace detail

/// The rows of a matrix in memory (not copied: the matrix must outlive the source).
class MatrixRowSource final : public RowSource {
 public:
  explicit MatrixRowSource(MatrixView<const float> m) noexcept : m_(m) {}
  [[nodiscard]] std::size_t rows() const noexcept override { return m_.rows(); }
  [[nodiscard]] std::size_t cols() const noexcept override { return m_.cols(); }
  void gather(std::span<const std::uint32_t> rows, MatrixView<float> out) override {
    detail::gather_rows(m_, rows, out);
  }
  void read(std::size_t first, MatrixView<float> out) override {
    for (std::size_t r = 0; r < out.rows(); ++r) {
      const auto from = m_.row(first + r);
      std::copy(from.begin(), from.end(), out.row(r).begin());
    }
  }
  [[nodiscard]] MatrixView<const float> matrix() const noexcept { return m_; }

 private:
  MatrixView<const float> m_;
};

/// Calls f(first, chunk) for consecutive chunks of at most `chunk_rows` rows of `source`, in
/// order, with `chunk` holding those rows (a buffer of chunk_rows x cols() allocated once).
template <class F>
void for_each_chunk(RowSource& source, std::size_t chunk_rows, F&& f) {
  const std::size_t n = source.rows();
  if (n == 0) return;
  chunk_rows = (std::max)(std::size_t{1}, (std::min)(chunk_rows, n));
  Matrix<float> buf(chunk_rows, source.cols());
  for (std::size_t first = 0; first < n; first += chunk_rows) {
    const std::size_t count = (std::min)(chunk_rows, n - first);
    const MatrixView<float> chunk = buf.view().rows_range(0, count);
    source.read(first, chunk);
    f(first, MatrixView<const float>(chunk));
  }
}

DEEPSIG_END_NAMESPACE
