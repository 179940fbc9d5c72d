// deepsig: the top RBM over whole signatures that fills in a missing channel (Wang & Neff 2015,
// section 4.3 and figure 6).
//
// A SignatureDenoiser is a binary RBM whose visible units are the C x B bits of a signature (160
// for the paper's five 32-bit channel codes) and whose `hidden` binary units (128 in the paper)
// model how the channels' codes go together. It is trained "in a denoising fashion": in a share
// of each mini-batch's rows (options.corrupt_fraction) one channel, drawn at random, has its bits
// set to zero before they reach the hidden units, and the visible side of the gradient is the
// intact signature:
//   p0 = P(h | v~)                with v~ the corrupted row, v the intact one
//   h0 ~ p0,  v1 = E[v | h0],  p1 = P(h | v1)
//   dW = mean(v^T p0 - v1^T p1),  da = mean(v - v1),  db = mean(p0 - p1)
// (CD-1 whose positive phase sees the corrupted input; the update is applied with momentum and L2
// decay as in learn/rbm.hpp). So the hidden units learn to infer the whole signature from four
// channels, which is what a repair asks of them. Plain CD on the corrupted rows would instead
// teach the model that a zero code is a likely channel.
//
// complete() repairs signatures: the missing channels' bits start at zero and the others stay
// clamped; each Gibbs sweep samples h ~ P(h | v) and the missing bits ~ P(v | h); the missing
// bits' probabilities are averaged over the second half of the sweeps and thresholded at 0.5.
// Deterministic for a given seed (and kernel set).
//
// TopRbm<C, B, H> is the same with compile-time sizes and Signature<C, B> in and out.
// Model (learn/model.hpp) stores a SignatureDenoiser in its file (format version 4).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/index/signature.hpp"
#include "deepsig/learn/rbm.hpp"
#include "deepsig/math/gemm.hpp"
#include "deepsig/math/matrix.hpp"
#include "deepsig/math/random.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Hyper-parameters of SignatureDenoiser::train (docs/reconstruction.md explains the defaults).
struct DenoiserTrainOptions {
  std::uint32_t epochs = 100;
  std::uint32_t batch_size = 100;
  float learning_rate = 0.05f;
  float momentum_initial = 0.5f;
  float momentum_final = 0.9f;
  std::uint32_t momentum_switch_epoch = 5;
  float weight_decay = 0.0002f;
  float init_stddev = 0.01f;
  /// Share of each batch's rows that get one random channel zeroed, in [0, 1].
  float corrupt_fraction = 0.75f;
  std::uint64_t seed = 0x70B5EED5ull;
  friend bool operator==(const DenoiserTrainOptions&, const DenoiserTrainOptions&) = default;
};

/// Options of SignatureDenoiser::complete.
struct CompleteOptions {
  std::uint32_t sweeps = 40;      ///< Gibbs sweeps; the second half is averaged
  std::uint64_t seed = 1;         ///< the chains' random numbers
};

class SignatureDenoiser {
 public:
  SignatureDenoiser() = default;
  /// An untrained denoiser (zero weights) for signatures of `channels` x `bits_per_channel` bits
  /// with `hidden` units. Throws deepsig::error for a zero size or more than 64 channels.
  SignatureDenoiser(std::size_t channels, std::size_t bits_per_channel, std::size_t hidden)
      : channels_(channels), bits_(bits_per_channel), rbm_(channels * bits_per_channel, hidden) {
    if (channels == 0 || channels > 64 || bits_per_channel == 0 || bits_per_channel > 64 || hidden == 0) {
      throw error("denoiser: sizes must be 1-64 channels of 1-64 bits and at least one hidden unit (got " +
                  std::to_string(channels) + " x " + std::to_string(bits_per_channel) + ", " +
                  std::to_string(hidden) + " hidden)");
    }
  }

  [[nodiscard]] bool empty() const noexcept { return channels_ == 0; }
  [[nodiscard]] std::size_t channels() const noexcept { return channels_; }
  [[nodiscard]] std::size_t bits_per_channel() const noexcept { return bits_; }
  [[nodiscard]] std::size_t visible() const noexcept { return channels_ * bits_; }
  [[nodiscard]] std::size_t hidden() const noexcept { return rbm_.hidden(); }
  [[nodiscard]] std::size_t words_per_signature() const noexcept { return (visible() + 31) / 32; }
  [[nodiscard]] const BernoulliRbm& rbm() const noexcept { return rbm_; }
  [[nodiscard]] const DenoiserTrainOptions& options() const noexcept { return options_; }
  [[nodiscard]] bool trained() const noexcept { return trained_; }

  /// Replaces the parameters (for loading); the RBM's shape must match (deepsig::error).
  void set_parameters(BernoulliRbm rbm, const DenoiserTrainOptions& options, bool trained) {
    if (rbm.visible() != visible() || rbm.hidden() != hidden()) {
      throw error("denoiser: parameters of shape " + std::to_string(rbm.visible()) + " x " +
                  std::to_string(rbm.hidden()) + " do not fit " + std::to_string(visible()) + " x " +
                  std::to_string(hidden()));
    }
    rbm_ = std::move(rbm);
    options_ = options;
    trained_ = trained;
  }

  /// Trains from fresh weights on n signatures (`words` holds n * words_per_signature() words, bit
  /// order of index/database.hpp). The visible biases start at the log-odds of each bit's
  /// frequency. Progress reaches the callback once per epoch (EpochStats::reconstruction_error is
  /// the share of wrong bits when the corrupted channel is read back from one mean-field pass;
  /// return false to stop: the denoiser is then left as it was). Transactional; throws
  /// shape_error for a word count that is not a multiple of the signature size and
  /// training_error for no data, bad options or divergence.
  std::vector<EpochStats> train(std::span<const std::uint32_t> words, const DenoiserTrainOptions& options,
                                const ProgressCallback& progress = {});

  /// Repairs n signatures: the channels whose bit is set in `missing` (bit c = channel c) are
  /// filled in from the others; the other bits of `out` are those of `in`. `in` and `out` hold n
  /// signatures each (they may be the same span). Throws shape_error for mismatched sizes or a
  /// mask naming a channel the signature lacks, error when every channel is missing.
  void complete(std::span<const std::uint32_t> in, std::uint64_t missing, std::span<std::uint32_t> out,
                const CompleteOptions& options = {}) const;

  friend bool operator==(const SignatureDenoiser&, const SignatureDenoiser&) = default;

 private:
  void check_words(const char* what, std::size_t n) const {
    if (empty()) throw shape_error(std::string("denoiser: ") + what + " on an empty denoiser");
    if (n % words_per_signature() != 0) {
      throw shape_error(std::string("denoiser: ") + what + " got " + std::to_string(n) +
                        " words, not a multiple of " + std::to_string(words_per_signature()) + " per signature");
    }
  }
  void unpack(std::span<const std::uint32_t> words, std::size_t row, MatrixView<float> out, std::size_t out_row) const {
    const std::size_t w = words_per_signature();
    std::span<float> dst = out.row(out_row);
    for (std::size_t i = 0; i < visible(); ++i) {
      dst[i] = static_cast<float>((words[row * w + i / 32] >> (i % 32)) & 1u);
    }
  }

  std::size_t channels_ = 0;
  std::size_t bits_ = 0;
  BernoulliRbm rbm_;
  DenoiserTrainOptions options_;
  bool trained_ = false;
};

inline std::vector<EpochStats> SignatureDenoiser::train(std::span<const std::uint32_t> words,
                                                        const DenoiserTrainOptions& options,
                                                        const ProgressCallback& progress) {
  check_words("train", words.size());
  const std::size_t n = words.size() / words_per_signature();
  if (n == 0) throw training_error("denoiser: no training signatures");
  if (options.epochs == 0 || options.batch_size == 0 || !(options.learning_rate > 0.0f) ||
      !std::isfinite(options.learning_rate) || !(options.corrupt_fraction >= 0.0f && options.corrupt_fraction <= 1.0f) ||
      !std::isfinite(options.weight_decay) || !std::isfinite(options.momentum_initial) ||
      !std::isfinite(options.momentum_final) || !std::isfinite(options.init_stddev)) {
    throw training_error("denoiser: epochs, batch size and learning rate must be positive and the corrupt "
                         "fraction in [0, 1]");
  }
  const std::size_t v = visible(), h = hidden(), bits = bits_;
  Rng rng(options.seed);
  BernoulliRbm rbm(v, h);
  rbm.initialize(rng, options.init_stddev);
  {
    // Visible biases at the log-odds of each bit (Hinton's practical guide, section 8).
    std::vector<double> ones(v, 0.0);
    const std::size_t w = words_per_signature();
    for (std::size_t r = 0; r < n; ++r) {
      for (std::size_t i = 0; i < v; ++i) ones[i] += static_cast<double>((words[r * w + i / 32] >> (i % 32)) & 1u);
    }
    for (std::size_t i = 0; i < v; ++i) {
      const double p = std::clamp(ones[i] / static_cast<double>(n), 0.01, 0.99);
      rbm.visible_bias()[i] = static_cast<float>(std::log(p / (1.0 - p)));
    }
  }
  const std::size_t batch = std::min<std::size_t>(options.batch_size, n);
  Matrix<float> clean(batch, v), noisy(batch, v), recon(batch, v), p0(batch, h), hs(batch, h), p1(batch, h);
  Matrix<float> grad(v, h), inc(v, h, 0.0f);
  std::vector<float> inc_a(v, 0.0f), inc_b(h, 0.0f);
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<std::uint32_t>(i);
  std::vector<std::size_t> corrupted(batch);
  std::vector<EpochStats> stats;
  for (std::uint32_t epoch = 1; epoch <= options.epochs; ++epoch) {
    const auto t0 = std::chrono::steady_clock::now();
    shuffle(std::span<std::uint32_t>(order), rng);
    const float momentum = epoch <= options.momentum_switch_epoch ? options.momentum_initial : options.momentum_final;
    double wrong = 0.0, judged = 0.0;
    for (std::size_t first = 0; first < n; first += batch) {
      const std::size_t m = std::min(batch, n - first);
      auto vc = clean.view().rows_range(0, m), vn = noisy.view().rows_range(0, m), vr = recon.view().rows_range(0, m);
      auto q0 = p0.view().rows_range(0, m), hh = hs.view().rows_range(0, m), q1 = p1.view().rows_range(0, m);
      for (std::size_t r = 0; r < m; ++r) {
        unpack(words, order[first + r], clean.view(), r);
        std::copy(vc.row(r).begin(), vc.row(r).end(), vn.row(r).begin());
        corrupted[r] = channels_;
        if (rng.bernoulli(options.corrupt_fraction)) {
          corrupted[r] = static_cast<std::size_t>(rng.below(channels_));
          std::fill_n(vn.row(r).begin() + static_cast<std::ptrdiff_t>(corrupted[r] * bits), bits, 0.0f);
        }
      }
      rbm.hidden_probabilities(MatrixView<const float>(vn), q0);
      for (std::size_t r = 0; r < m; ++r) {
        for (std::size_t j = 0; j < h; ++j) hh(r, j) = rng.bernoulli(q0(r, j)) ? 1.0f : 0.0f;
      }
      rbm.visible_means(MatrixView<const float>(hh), vr);
      rbm.hidden_probabilities(MatrixView<const float>(vr), q1);
      for (std::size_t r = 0; r < m; ++r) {
        if (corrupted[r] == channels_) continue;
        for (std::size_t i = corrupted[r] * bits; i < (corrupted[r] + 1) * bits; ++i) {
          wrong += (vr(r, i) > 0.5f) != (vc(r, i) > 0.5f) ? 1.0 : 0.0;
        }
        judged += static_cast<double>(bits);
      }
      const float scale = 1.0f / static_cast<float>(m);
      gemm_tn<float>(MatrixView<const float>(vc), MatrixView<const float>(q0), grad.view(), scale, 0.0f);
      gemm_tn<float>(MatrixView<const float>(vr), MatrixView<const float>(q1), grad.view(), -scale, 1.0f);
      const float rate = options.learning_rate;
      for (std::size_t i = 0; i < v; ++i) {
        std::span<float> wr = rbm.weights().row(i), g = grad.row(i), d = inc.row(i);
        for (std::size_t j = 0; j < h; ++j) {
          d[j] = momentum * d[j] + rate * (g[j] - options.weight_decay * wr[j]);
          wr[j] += d[j];
        }
        double ga = 0.0;
        for (std::size_t r = 0; r < m; ++r) ga += static_cast<double>(vc(r, i) - vr(r, i));
        inc_a[i] = momentum * inc_a[i] + rate * static_cast<float>(ga) * scale;
        rbm.visible_bias()[i] += inc_a[i];
      }
      for (std::size_t j = 0; j < h; ++j) {
        double gb = 0.0;
        for (std::size_t r = 0; r < m; ++r) gb += static_cast<double>(q0(r, j) - q1(r, j));
        inc_b[j] = momentum * inc_b[j] + rate * static_cast<float>(gb) * scale;
        rbm.hidden_bias()[j] += inc_b[j];
      }
    }
    EpochStats s;
    s.epoch = epoch;
    s.epochs = options.epochs;
    s.layer = 0;
    s.reconstruction_error = judged > 0.0 ? wrong / judged : 0.0;
    s.max_abs_weight = rbm.max_abs_weight();
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!std::isfinite(s.max_abs_weight) || s.max_abs_weight > 1e4) {
      throw training_error("denoiser: training diverged in epoch " + std::to_string(epoch) +
                           " (largest weight " + std::to_string(s.max_abs_weight) + "); lower the learning rate");
    }
    stats.push_back(s);
    if (progress && !progress(s)) return stats;
  }
  rbm_ = std::move(rbm);
  options_ = options;
  trained_ = true;
  return stats;
}

inline void SignatureDenoiser::complete(std::span<const std::uint32_t> in, std::uint64_t missing,
                                        std::span<std::uint32_t> out, const CompleteOptions& options) const {
  check_words("complete", in.size());
  if (out.size() != in.size()) {
    throw shape_error("denoiser: complete got " + std::to_string(in.size()) + " words in and " +
                      std::to_string(out.size()) + " out");
  }
  if (channels_ < 64 && (missing >> channels_) != 0) {
    throw shape_error("denoiser: the missing-channel mask names a channel beyond the signature's " +
                      std::to_string(channels_));
  }
  const std::uint64_t all = channels_ == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << channels_) - 1;
  if ((missing & all) == all) throw error("denoiser: every channel is missing; nothing to infer from");
  if (out.data() != in.data()) std::copy(in.begin(), in.end(), out.begin());
  if (missing == 0 || in.empty()) return;
  const std::size_t n = in.size() / words_per_signature(), v = visible(), h = hidden(), w = words_per_signature();
  std::vector<std::size_t> free_bits;
  for (std::size_t c = 0; c < channels_; ++c) {
    if ((missing >> c) & 1u) {
      for (std::size_t j = 0; j < bits_; ++j) free_bits.push_back(c * bits_ + j);
    }
  }
  Rng rng(options.seed);
  constexpr std::size_t kChunk = 256;
  const std::uint32_t sweeps = std::max<std::uint32_t>(options.sweeps, 1);
  const std::uint32_t average_from = sweeps / 2;
  Matrix<float> vis(kChunk, v), hid(kChunk, h), mean(kChunk, v), sum(kChunk, v);
  for (std::size_t first = 0; first < n; first += kChunk) {
    const std::size_t m = std::min(kChunk, n - first);
    auto vv = vis.view().rows_range(0, m), hv = hid.view().rows_range(0, m), mv = mean.view().rows_range(0, m);
    for (std::size_t r = 0; r < m; ++r) {
      unpack(in, first + r, vis.view(), r);
      for (const std::size_t i : free_bits) vv(r, i) = 0.0f;
      std::fill(sum.row(r).begin(), sum.row(r).end(), 0.0f);
    }
    for (std::uint32_t t = 0; t < sweeps; ++t) {
      rbm_.hidden_probabilities(MatrixView<const float>(vv), hv);
      for (std::size_t r = 0; r < m; ++r) {
        for (float& p : hv.row(r)) p = rng.bernoulli(p) ? 1.0f : 0.0f;
      }
      rbm_.visible_means(MatrixView<const float>(hv), mv);
      for (std::size_t r = 0; r < m; ++r) {
        for (const std::size_t i : free_bits) {
          if (t >= average_from) sum(r, i) += mv(r, i);
          vv(r, i) = rng.bernoulli(mv(r, i)) ? 1.0f : 0.0f;
        }
      }
    }
    const float threshold = 0.5f * static_cast<float>(sweeps - average_from);
    for (std::size_t r = 0; r < m; ++r) {
      std::uint32_t* sig = out.data() + (first + r) * w;
      for (const std::size_t i : free_bits) {
        const std::uint32_t bit = std::uint32_t{1} << (i % 32);
        if (sum(r, i) > threshold) {
          sig[i / 32] |= bit;
        } else {
          sig[i / 32] &= ~bit;
        }
      }
    }
  }
}

/// A SignatureDenoiser with compile-time sizes: Signature<C, B> in and out, `Hidden` units.
template <std::size_t C, std::size_t B, std::size_t Hidden = 128>
class TopRbm {
 public:
  using Sig = Signature<C, B>;
  TopRbm() : d_(C, B, Hidden) {}

  [[nodiscard]] const SignatureDenoiser& denoiser() const noexcept { return d_; }
  [[nodiscard]] SignatureDenoiser& denoiser() noexcept { return d_; }

  std::vector<EpochStats> train(std::span<const Sig> sigs, const DenoiserTrainOptions& options,
                                const ProgressCallback& progress = {}) {
    std::vector<std::uint32_t> words;
    words.reserve(sigs.size() * d_.words_per_signature());
    for (const Sig& s : sigs) append_words(s, words);
    return d_.train(words, options, progress);
  }

  /// `sig` with the channels in `missing` (bit c = channel c) filled in from the others.
  [[nodiscard]] Sig complete(const Sig& sig, std::uint64_t missing, const CompleteOptions& options = {}) const {
    std::vector<std::uint32_t> words;
    append_words(sig, words);
    d_.complete(words, missing, words, options);
    typename std::remove_cvref_t<decltype(sig.words())> out{};
    for (std::size_t i = 0; i < words.size(); ++i) out[i / 2] |= std::uint64_t{words[i]} << (32 * (i % 2));
    return Sig::from_words(out);
  }

 private:
  static void append_words(const Sig& s, std::vector<std::uint32_t>& words) {
    const std::size_t w32 = (C * B + 31) / 32;
    for (std::size_t i = 0; i < w32; ++i) words.push_back(static_cast<std::uint32_t>(s.words()[i / 2] >> (32 * (i % 2))));
  }
  SignatureDenoiser d_;
};

DEEPSIG_END_NAMESPACE
