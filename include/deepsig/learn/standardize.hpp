// deepsig: per-column standardization of training data (zero mean, unit variance).
//
// The Gaussian first layer of each channel encoder assumes unit-variance visible units
// (Wang & Neff section 3.2 with sigma = 1, see units.hpp), so every input column (one DOF at one
// frame of the unfolded segment, section 3.4) is shifted and scaled by statistics of the training
// set. The statistics are part of a trained model and saved with it.
//
// Constant columns are common in mocap: CMU DOFs that never move in a clip collection, or a root
// height that a relocation step pins. Their standard deviation is 0; such a column gets std 1, so it
// maps to 0 instead of NaN. A column counts as constant when its minimum equals its maximum exactly
// (not by a tolerance: a tiny but real spread is data and is kept).
#pragma once

#include <cmath>
#include <cstddef>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/learn/row_source.hpp"
#include "deepsig/math/matrix.hpp"

DEEPSIG_BEGIN_NAMESPACE

class Standardizer {
 public:
  Standardizer() = default;
  /// Identity statistics (mean 0, std 1) for `columns` columns.
  explicit Standardizer(std::size_t columns) : mean_(columns, 0.0f), stddev_(columns, 1.0f) {}
  /// Given statistics (for loading a model). Sizes must match; every std must be finite and > 0
  /// (throws training_error otherwise: a loaded model must be usable).
  Standardizer(std::vector<float> mean, std::vector<float> stddev);

  /// Computes column means and population standard deviations of `data` (rows are samples),
  /// in double precision. Throws training_error naming the row and column if a value is NaN or
  /// infinite, or if data has no rows. O(rows * cols); allocates the two statistic vectors.
  void fit(MatrixView<const float> data);
  /// The same reading `data` twice in chunks of kFitChunk rows, in order (the same sums: the
  /// same statistics as fitting the whole matrix). Memory: one chunk.
  void fit(RowSource& data);
  static constexpr std::size_t kFitChunk = 1024;

  /// In place: x = (x - mean) / std for every row. cols must equal size() (shape_error).
  void apply(MatrixView<float> data) const;
  /// Copies `from` into `to` standardized (same shapes, each size() wide, else shape_error).
  /// No allocation.
  void apply(MatrixView<const float> from, MatrixView<float> to) const;
  /// In place: x = x * std + mean (the inverse of apply; shape_error as apply).
  void invert(MatrixView<float> data) const;

  [[nodiscard]] std::size_t size() const noexcept { return mean_.size(); }
  [[nodiscard]] std::span<const float> mean() const noexcept { return mean_; }
  [[nodiscard]] std::span<const float> stddev() const noexcept { return stddev_; }
  /// Number of columns fit() found constant (given std 1).
  [[nodiscard]] std::size_t constant_columns() const noexcept { return constant_; }

  /// Same statistics (constant_columns() is informational and not compared).
  friend bool operator==(const Standardizer& a, const Standardizer& b) noexcept {
    return a.mean_ == b.mean_ && a.stddev_ == b.stddev_;
  }

 private:
  std::vector<float> mean_;
  std::vector<float> stddev_;
  std::size_t constant_ = 0;
};

// ---- implementation ---------------------------------------------------------------------

inline Standardizer::Standardizer(std::vector<float> mean, std::vector<float> stddev)
    : mean_(std::move(mean)), stddev_(std::move(stddev)) {
  if (mean_.size() != stddev_.size()) {
    throw training_error("standardizer: " + std::to_string(mean_.size()) + " means but " +
                         std::to_string(stddev_.size()) + " standard deviations");
  }
  for (std::size_t c = 0; c < mean_.size(); ++c) {
    if (!std::isfinite(mean_[c]) || !std::isfinite(stddev_[c]) || !(stddev_[c] > 0.0f)) {
      throw training_error("standardizer: column " + std::to_string(c) + " has mean " +
                           std::to_string(mean_[c]) + " and std " + std::to_string(stddev_[c]) +
                           " (std must be finite and positive)");
    }
  }
}

inline void Standardizer::fit(MatrixView<const float> data) {
  MatrixRowSource source(data);
  fit(source);
}

inline void Standardizer::fit(RowSource& data) {
  const std::size_t n = data.rows(), d = data.cols();
  if (n == 0) throw training_error("standardizer: no training rows");
  std::vector<double> sum(d, 0.0), lo(d), hi(d);
  bool first_row = true;
  for_each_chunk(data, kFitChunk, [&](std::size_t first, MatrixView<const float> chunk) {
    if (first_row) {
      for (std::size_t c = 0; c < d; ++c) lo[c] = hi[c] = chunk(0, c);
      first_row = false;
    }
    for (std::size_t r = 0; r < chunk.rows(); ++r) {
      const auto row = chunk.row(r);
      for (std::size_t c = 0; c < d; ++c) {
        const float x = row[c];
        if (!std::isfinite(x)) {
          throw training_error("standardizer: value at row " + std::to_string(first + r) + ", column " +
                               std::to_string(c) + " is not finite");
        }
        sum[c] += x;
        lo[c] = x < lo[c] ? x : lo[c];
        hi[c] = x > hi[c] ? x : hi[c];
      }
    }
  });
  std::vector<double> mean(d), ss(d, 0.0);
  for (std::size_t c = 0; c < d; ++c) mean[c] = sum[c] / static_cast<double>(n);
  // Two passes: the sum of squared deviations is exact enough where E[x^2] - E[x]^2 is not.
  for_each_chunk(data, kFitChunk, [&](std::size_t, MatrixView<const float> chunk) {
    for (std::size_t r = 0; r < chunk.rows(); ++r) {
      const auto row = chunk.row(r);
      for (std::size_t c = 0; c < d; ++c) {
        const double dev = row[c] - mean[c];
        ss[c] += dev * dev;
      }
    }
  });
  mean_.assign(d, 0.0f);
  stddev_.assign(d, 1.0f);
  constant_ = 0;
  for (std::size_t c = 0; c < d; ++c) {
    const auto sd = static_cast<float>(std::sqrt(ss[c] / static_cast<double>(n)));
    if (lo[c] == hi[c]) {
      mean_[c] = static_cast<float>(lo[c]);  // exact, so the column maps to exactly 0
      ++constant_;
    } else {
      mean_[c] = static_cast<float>(mean[c]);
      if (sd > 0.0f && std::isfinite(sd)) stddev_[c] = sd;  // else 1 (underflow guard)
    }
  }
}

namespace detail {
inline void check_standardizer_width(std::size_t cols, std::size_t size, const char* what) {
  if (cols != size) {
    throw shape_error(std::string("Standardizer::") + what + ": data has " + std::to_string(cols) +
                      " columns, the standardizer has " + std::to_string(size));
  }
}
}  // namespace detail

inline void Standardizer::apply(MatrixView<float> data) const {
  detail::check_standardizer_width(data.cols(), size(), "apply");
  for (std::size_t r = 0; r < data.rows(); ++r) {
    const auto row = data.row(r);
    for (std::size_t c = 0; c < row.size(); ++c) row[c] = (row[c] - mean_[c]) / stddev_[c];
  }
}

inline void Standardizer::apply(MatrixView<const float> from, MatrixView<float> to) const {
  detail::check_standardizer_width(from.cols(), size(), "apply");
  detail::check_standardizer_width(to.cols(), size(), "apply (output)");
  if (from.rows() != to.rows()) {
    throw shape_error("Standardizer::apply: " + std::to_string(from.rows()) + " input rows, " +
                      std::to_string(to.rows()) + " output rows");
  }
  for (std::size_t r = 0; r < from.rows(); ++r) {
    const auto in = from.row(r);
    const auto out = to.row(r);
    for (std::size_t c = 0; c < in.size(); ++c) out[c] = (in[c] - mean_[c]) / stddev_[c];
  }
}

inline void Standardizer::invert(MatrixView<float> data) const {
  detail::check_standardizer_width(data.cols(), size(), "invert");
  for (std::size_t r = 0; r < data.rows(); ++r) {
    const auto row = data.row(r);
    for (std::size_t c = 0; c < row.size(); ++c) row[c] = row[c] * stddev_[c] + mean_[c];
  }
}

/// Another source's rows standardized as they are read: what the Gaussian bottom layer trains
/// on, without a standardized copy of the data. Both referents must outlive the source.
class StandardizedRowSource final : public RowSource {
 public:
  StandardizedRowSource(RowSource& base, const Standardizer& st) : base_(base), st_(st) {
    detail::check_standardizer_width(base.cols(), st.size(), "StandardizedRowSource");
  }
  [[nodiscard]] std::size_t rows() const noexcept override { return base_.rows(); }
  [[nodiscard]] std::size_t cols() const noexcept override { return base_.cols(); }
  void gather(std::span<const std::uint32_t> rows, MatrixView<float> out) override {
    base_.gather(rows, out);
    st_.apply(out);
  }
  void read(std::size_t first, MatrixView<float> out) override {
    base_.read(first, out);
    st_.apply(out);
  }

 private:
  RowSource& base_;
  const Standardizer& st_;
};

DEEPSIG_END_NAMESPACE
