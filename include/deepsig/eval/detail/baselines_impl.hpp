// deepsig: implementation of eval/baselines.hpp. Included at the end of baselines.hpp; do not
// include directly.
#pragma once

#include <algorithm>
#include <array>
#include <utility>

#include "deepsig/eval/baselines.hpp"
#include "deepsig/math/eigen.hpp"
#include "deepsig/math/gemm.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

// Rows per block when standardizing and projecting: bounds the scratch memory.
inline constexpr std::size_t kBaselineBlockRows = 256;

// All channels must have the same number of rows; returns it. Throws training_error otherwise.
inline std::size_t common_rows(std::span<const MatrixView<const float>> channels, const char* where) {
  if (channels.empty()) throw training_error(std::string(where) + ": no channels");
  const std::size_t n = channels[0].rows();
  for (std::size_t c = 1; c < channels.size(); ++c) {
    if (channels[c].rows() != n) {
      throw training_error(std::string(where) + ": channel " + std::to_string(c) + " has " +
                           std::to_string(channels[c].rows()) + " segments, channel 0 has " + std::to_string(n));
    }
  }
  return n;
}

}  // namespace detail

inline void ProjectionCoder::fit_inputs(std::span<const MatrixView<const float>> channels, std::size_t bits,
                                        const char* where) {
  const std::size_t n = detail::common_rows(channels, where);
  if (n == 0) throw training_error(std::string(where) + ": no training segments");
  if (bits == 0) throw training_error(std::string(where) + ": bits_per_channel must be at least 1");
  std::vector<Standardizer> stats(channels.size());
  for (std::size_t c = 0; c < channels.size(); ++c) {
    if (channels[c].cols() == 0) {
      throw training_error(std::string(where) + ": channel " + std::to_string(c) + " has no features");
    }
    stats[c].fit(channels[c]);
  }
  standardizers_ = std::move(stats);
  directions_.assign(channels.size(), Matrix<float>());
  bits_ = bits;
}

inline void ProjectionCoder::encode(std::span<const MatrixView<const float>> channels,
                                    std::span<std::uint32_t> out_words) const {
  const char* where = "encode";
  if (this->channels() == 0) throw training_error("encode: the coder is not fitted");
  if (channels.size() != this->channels()) {
    throw training_error("encode: " + std::to_string(channels.size()) + " channels, the coder was fitted on " +
                         std::to_string(this->channels()));
  }
  const std::size_t n = detail::common_rows(channels, where);
  for (std::size_t c = 0; c < channels.size(); ++c) {
    if (channels[c].cols() != features(c)) {
      throw training_error("encode: channel " + std::to_string(c) + " has " + std::to_string(channels[c].cols()) +
                           " features, the coder was fitted on " + std::to_string(features(c)));
    }
  }
  const std::size_t words = words_per_code();
  if (out_words.size() != n * words) {
    throw training_error("encode: output has " + std::to_string(out_words.size()) + " words, " +
                         std::to_string(n) + " codes need " + std::to_string(n * words));
  }
  std::fill(out_words.begin(), out_words.end(), 0u);
  Matrix<float> x, p;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const std::size_t f = features(c);
    for (std::size_t r0 = 0; r0 < n; r0 += detail::kBaselineBlockRows) {
      const std::size_t nb = (std::min)(detail::kBaselineBlockRows, n - r0);
      x.resize(nb, f);
      standardizers_[c].apply(channels[c].rows_range(r0, nb), x.view());
      for (std::size_t r = 0; r < nb; ++r) {
        for (const float v : x.row(r)) {
          if (!std::isfinite(v)) {
            throw training_error("encode: channel " + std::to_string(c) + ", segment " + std::to_string(r0 + r) +
                                 " holds a value that is not finite");
          }
        }
      }
      p.resize(nb, bits_);
      gemm_nt<float>(x.view(), directions_[c].view(), p.view(), 1.0f, 0.0f);
      for (std::size_t r = 0; r < nb; ++r) {
        std::uint32_t* code = out_words.data() + (r0 + r) * words;
        const std::span<const float> proj = p.row(r);
        for (std::size_t j = 0; j < bits_; ++j) {
          if (proj[j] > 0.0f) {
            const std::size_t bit = c * bits_ + j;
            code[bit / 32] |= std::uint32_t{1} << (bit % 32);
          }
        }
      }
    }
  }
}

inline std::vector<std::uint32_t> ProjectionCoder::encode(std::span<const MatrixView<const float>> channels) const {
  const std::size_t n = channels.empty() ? 0 : channels[0].rows();
  std::vector<std::uint32_t> out(n * words_per_code());
  encode(channels, out);
  return out;
}

inline void SimHashCoder::fit(std::span<const MatrixView<const float>> channels, std::size_t bits_per_channel,
                              std::uint64_t seed) {
  fit_inputs(channels, bits_per_channel, "SimHashCoder::fit");
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const std::size_t f = channels[c].cols();
    Rng rng(derive_seed(seed, c));
    Matrix<float> w(bits_per_channel, f);
    for (std::size_t j = 0; j < bits_per_channel; ++j) {
      for (float& v : w.row(j)) v = static_cast<float>(rng.normal());
    }
    directions_[c] = std::move(w);
  }
}

inline void PcaSignCoder::fit(std::span<const MatrixView<const float>> channels, std::size_t bits_per_channel) {
  for (std::size_t c = 0; c < channels.size(); ++c) {
    if (bits_per_channel > channels[c].cols()) {
      throw training_error("PcaSignCoder::fit: channel " + std::to_string(c) + " has " +
                           std::to_string(channels[c].cols()) + " features, fewer than the " +
                           std::to_string(bits_per_channel) + " bits asked for");
    }
  }
  fit_inputs(channels, bits_per_channel, "PcaSignCoder::fit");
  eigenvalues_.assign(channels.size(), {});
  try {
    fit_directions(channels, bits_per_channel);
  } catch (...) {
    // symmetric_eigen failed (it cannot meet non-finite values here: fit_inputs rejected
    // them): leave the coder unfitted rather than half fitted.
    *this = PcaSignCoder();
    throw;
  }
}

inline void PcaSignCoder::fit_directions(std::span<const MatrixView<const float>> channels,
                                         std::size_t bits_per_channel) {
  const std::size_t n = channels[0].rows();
  Matrix<float> xf;
  Matrix<double> xd;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const std::size_t f = channels[c].cols();
    // Covariance of the standardized data, in double, block by block: C = X^T X / n - m m^T
    // (m, the column means of the standardized data, is zero up to the float rounding of the
    // stored means).
    Matrix<double> cov(f, f, 0.0);
    std::vector<double> mean(f, 0.0);
    for (std::size_t r0 = 0; r0 < n; r0 += detail::kBaselineBlockRows) {
      const std::size_t nb = (std::min)(detail::kBaselineBlockRows, n - r0);
      xf.resize(nb, f);
      standardizers_[c].apply(channels[c].rows_range(r0, nb), xf.view());
      xd.resize(nb, f);
      for (std::size_t r = 0; r < nb; ++r) {
        for (std::size_t k = 0; k < f; ++k) {
          xd(r, k) = static_cast<double>(xf(r, k));
          mean[k] += xd(r, k);
        }
      }
      gemm_tn<double>(xd.view(), xd.view(), cov.view(), 1.0 / static_cast<double>(n), 1.0);
    }
    for (double& m : mean) m /= static_cast<double>(n);
    for (std::size_t i = 0; i < f; ++i)
      for (std::size_t k = 0; k < f; ++k) cov(i, k) -= mean[i] * mean[k];
    const SymmetricEigen eig = symmetric_eigen(cov.view(), bits_per_channel);
    Matrix<float> dirs(bits_per_channel, f);
    for (std::size_t j = 0; j < bits_per_channel; ++j)
      for (std::size_t k = 0; k < f; ++k) dirs(j, k) = static_cast<float>(eig.vectors(j, k));
    directions_[c] = std::move(dirs);
    eigenvalues_[c] = eig.values;
  }
}

template <std::size_t C, std::size_t B>
std::vector<Signature<C, B>> to_signatures(const ProjectionCoder& coder, std::span<const std::uint32_t> words) {
  using Sig = Signature<C, B>;
  if (coder.channels() != C || coder.bits_per_channel() != B) {
    throw training_error("to_signatures: the coder has " + std::to_string(coder.channels()) + " channels of " +
                         std::to_string(coder.bits_per_channel()) + " bits, the signature " + std::to_string(C) +
                         " of " + std::to_string(B));
  }
  const std::size_t per = coder.words_per_code();
  if (words.size() % per != 0) {
    throw training_error("to_signatures: " + std::to_string(words.size()) + " words is not a whole number of " +
                         std::to_string(per) + "-word codes");
  }
  std::vector<Sig> out(words.size() / per);
  for (std::size_t i = 0; i < out.size(); ++i) {
    std::array<std::uint64_t, Sig::kWords> w{};
    for (std::size_t k = 0; k < per; ++k) {
      w[k / 2] |= static_cast<std::uint64_t>(words[i * per + k]) << (32 * (k % 2));
    }
    out[i] = Sig::from_words(w);
  }
  return out;
}

inline std::vector<Standardizer> fit_standardizers(std::span<const MatrixView<const float>> channels) {
  (void)detail::common_rows(channels, "fit_standardizers");
  std::vector<Standardizer> out(channels.size());
  for (std::size_t c = 0; c < channels.size(); ++c) out[c].fit(channels[c]);
  return out;
}

inline WeightedCodeDistance::WeightedCodeDistance(std::span<const std::uint32_t> words, std::size_t words_per_code,
                                                  std::size_t bits_per_channel, std::span<const double> weights)
    : words_(words), words_per_code_(words_per_code) {
  if (bits_per_channel == 0) throw error("WeightedCodeDistance: channels of 0 bits");
  if (weights.size() * bits_per_channel > words_per_code * 32) {
    throw error("WeightedCodeDistance: " + std::to_string(weights.size()) + " channels of " +
                std::to_string(bits_per_channel) + " bits do not fit in " + std::to_string(words_per_code) +
                " words per code");
  }
  for (std::size_t c = 0; c < weights.size(); ++c) {
    if (!std::isfinite(weights[c]) || weights[c] < 0.0) {
      throw error("WeightedCodeDistance: the weight of channel " + std::to_string(c) + " is " +
                  std::to_string(weights[c]) + " (weights must be finite and non-negative)");
    }
    if (weights[c] == 0.0) continue;
    for (std::size_t pos = c * bits_per_channel; pos < (c + 1) * bits_per_channel; ++pos) {
      const std::size_t w = pos / 32;
      if (parts_.empty() || parts_.back().word != w || parts_.back().weight != weights[c]) {
        parts_.push_back({w, 0u, weights[c]});
      }
      parts_.back().mask |= std::uint32_t{1} << (pos % 32);
    }
  }
}

inline Matrix<float> concatenate_channels(std::span<const MatrixView<const float>> channels,
                                          std::span<const Standardizer> standardizers) {
  const std::size_t n = detail::common_rows(channels, "concatenate_channels");
  if (!standardizers.empty() && standardizers.size() != channels.size()) {
    throw training_error("concatenate_channels: " + std::to_string(standardizers.size()) + " standardizers for " +
                         std::to_string(channels.size()) + " channels");
  }
  std::size_t total = 0;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    if (!standardizers.empty() && standardizers[c].size() != channels[c].cols()) {
      throw training_error("concatenate_channels: channel " + std::to_string(c) + " has " +
                           std::to_string(channels[c].cols()) + " features, its standardizer " +
                           std::to_string(standardizers[c].size()));
    }
    total += channels[c].cols();
  }
  Matrix<float> out(n, total);
  std::size_t offset = 0;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const std::size_t f = channels[c].cols();
    const MatrixView<float> dst = out.view().block(0, offset, n, f);
    if (standardizers.empty()) {
      copy<float>(channels[c], dst);
    } else {
      standardizers[c].apply(channels[c], dst);
    }
    offset += f;
  }
  return out;
}

DEEPSIG_END_NAMESPACE
