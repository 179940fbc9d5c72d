// deepsig: visible unit types of an RBM, as a policy concept (Wang & Neff 2015, sections 3.1-3.2).
//
// An RBM's hidden units are always binary; its visible units are either binary (section 3.1,
// energy eq. 1) or real-valued Gaussian (section 3.2, eq. 3-4). Everything that differs between
// the two is collected in a policy type that `Rbm<V>` takes as template argument:
//
//   * activate(m)        in place: turns pre-activations x = a + W h (one row per vector of the
//                        batch) into the visible means E[v | h];
//   * reconstruct(m, r)  in place: turns pre-activations into the visible values used in the
//                        negative phase of contrastive divergence (the mean, or a sample);
//   * sample(m, r)       in place: turns means into samples (for Gibbs sampling);
//   * free_energy_term(v, a)   the visible part of the free energy F(v), so that
//                        F(v) = free_energy_term(v, a) - sum_j softplus(b_j + (v W)_j);
//   * default_learning_rate, name, file_tag (stable id in model files), binary (whether the
//                        visible states are {0,1}, so log Z can be enumerated).
//
// The requirements are written as the concept `VisibleUnits`; each implementation is checked with
// a static_assert right after it, so a policy that lacks a member fails at its definition, not deep
// inside Rbm.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/math/matrix.hpp"
#include "deepsig/math/random.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {
// Entry checks of the public Rbm functions (learn/rbm.hpp), in every build: an input of
// in_rows x in_cols and an output of out_rows x out_cols where in_need and out_need columns and
// equal row counts are required. Throws shape_error "Rbm::<fn>: input is 2 x 5 and output
// 3 x 4, expected n x 6 and n x 4".
inline void check_rbm_io(std::string_view fn, std::size_t in_rows, std::size_t in_cols, std::size_t in_need,
                         std::size_t out_rows, std::size_t out_cols, std::size_t out_need) {
  if (in_cols == in_need && out_cols == out_need && in_rows == out_rows) return;
  throw shape_error("Rbm::" + std::string(fn) + ": input is " + std::to_string(in_rows) + " x " +
                    std::to_string(in_cols) + " and output " + std::to_string(out_rows) + " x " +
                    std::to_string(out_cols) + ", expected n x " + std::to_string(in_need) + " and n x " +
                    std::to_string(out_need));
}
// An input of `cols` values per row where `need` are required.
inline void check_rbm_input(std::string_view fn, std::size_t cols, std::size_t need) {
  if (cols == need) return;
  throw shape_error("Rbm::" + std::string(fn) + ": input has " + std::to_string(cols) + " values per row, the RBM has " +
                    std::to_string(need) + " visible units");
}
// Entry check of Rbm::cd_gradient: a non-empty batch of `visible` columns that fits the
// workspace (RbmWorkspace::resize(rows, visible, hidden) with rows >= the batch), a gradient of
// the RBM's shapes and k >= 1. Templated because the two types are declared in rbm.hpp.
template <class Workspace, class Gradient>
void check_rbm_cd_gradient(MatrixView<const float> batch, std::uint32_t k, const Workspace& work, const Gradient& grad,
                           std::size_t visible, std::size_t hidden) {
  const std::size_t n = batch.rows();
  std::string problem;
  if (n == 0) {
    problem = "the batch is empty";
  } else if (batch.cols() != visible) {
    problem = "the batch has " + std::to_string(batch.cols()) + " columns, the RBM " + std::to_string(visible) +
              " visible units";
  } else if (k == 0) {
    problem = "k must be at least 1";
  } else if (work.visible.rows() < 2 * n || work.visible.cols() != visible || work.hidden.rows() < 2 * n ||
             work.hidden.cols() != hidden || work.h.rows() < n || work.h.cols() != hidden ||
             work.squared_error.size() != visible) {
    problem = "the workspace does not fit a batch of " + std::to_string(n) + " rows of a " + std::to_string(visible) +
              " x " + std::to_string(hidden) + " RBM (RbmWorkspace::resize)";
  } else if (grad.weights.rows() != visible || grad.weights.cols() != hidden || grad.visible_bias.size() != visible ||
             grad.hidden_bias.size() != hidden) {
    problem = "the gradient is not shaped like a " + std::to_string(visible) + " x " + std::to_string(hidden) +
              " RBM (RbmGradient::resize)";
  }
  if (!problem.empty()) throw shape_error("Rbm::cd_gradient: " + problem);
}
}  // namespace detail

/// e^x in float, written with +, *, and exact conversions only (Cody-Waite range reduction and
/// the Cephes expf polynomial; max relative error about 2e-7, i.e. 1-2 ulp). Two reasons not to
/// call std::exp: the loop over a batch row auto-vectorizes (libm's expf is an opaque call per
/// element, about a quarter of encoding time), and the result is the same with every C library
/// (see math/random.hpp on FMA contraction). The argument is clamped to [-87, 88], so the result
/// is always a finite, normal float (e^-87 = 1.6e-38 stands in for smaller values). NaN stays NaN.
inline float portable_exp(float x) noexcept {
  const bool is_nan = !(x == x);
  x = is_nan ? 0.0f : x;  // keeps the float -> int conversion below defined
  x = x < -87.0f ? -87.0f : x;
  x = x > 88.0f ? 88.0f : x;
  // n = round(x / ln 2) by the 1.5 * 2^23 trick (exact for |x / ln 2| < 2^22, no rounding mode
  // dependence beyond the default round-to-nearest).
  constexpr float kShift = 12582912.0f;
  const float n = (x * 1.44269504088896341f + kShift) - kShift;
  const float r = (x - n * 0.693359375f) - n * -2.12194440e-4f;  // x - n ln 2, in two parts
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  const float e = p * r * r + r + 1.0f;
  // Multiply by 2^n through the exponent bits (n is in [-126, 127] after the clamp).
  const auto bits = static_cast<std::uint32_t>(static_cast<std::int32_t>(n) + 127) << 23;
  const float result = e * std::bit_cast<float>(bits);
  return is_nan ? std::numeric_limits<float>::quiet_NaN() : result;
}

/// The logistic function 1 / (1 + e^-x), in float, via portable_exp. Saturates smoothly
/// (sigmoid(-100) is about 1.6e-38, sigmoid(100) is 1) and never produces NaN for finite x.
inline float sigmoid(float x) noexcept { return 1.0f / (1.0f + portable_exp(-x)); }

/// log(1 + e^x) without overflow, in double (used by free energies).
inline double softplus(double x) noexcept {
  return x > 0.0 ? x + std::log1p(std::exp(-x)) : std::log1p(std::exp(x));
}

/// What an RBM needs to know about its visible units (see the header comment).
template <class V>
concept VisibleUnits = requires(MatrixView<float> m, Rng& rng, std::span<const float> v,
                                std::span<const float> bias) {
  { V::name } -> std::convertible_to<std::string_view>;
  { V::file_tag } -> std::convertible_to<std::uint32_t>;
  { V::default_learning_rate } -> std::convertible_to<float>;
  { V::binary } -> std::convertible_to<bool>;
  V::activate(m);
  V::reconstruct(m, rng);
  V::sample(m, rng);
  { V::free_energy_term(v, bias) } -> std::convertible_to<double>;
};

/// Binary visible units (section 3.1): E[v_i | h] = sigmoid(a_i + W_i h).
/// Reconstructions use the probabilities rather than sampled states, as Hinton's practical guide
/// (UTML TR 2010-003, section 3.2) recommends: less sampling noise, same fixed points.
struct BernoulliUnits {
  static constexpr std::string_view name = "bernoulli";
  static constexpr std::uint32_t file_tag = 1;
  /// Hinton and Salakhutdinov (2006) train binary layers with 0.1.
  static constexpr float default_learning_rate = 0.1f;
  static constexpr bool binary = true;

  static void activate(MatrixView<float> m) noexcept {
    for (std::size_t r = 0; r < m.rows(); ++r) {
      for (float& x : m.row(r)) x = sigmoid(x);
    }
  }
  static void reconstruct(MatrixView<float> m, Rng&) noexcept { activate(m); }
  /// Replaces every probability p in m by a state, 1 with probability p. The uniforms come from
  /// a LaneRng seeded from `rng` (one per call, 32 draws of rng), filled a row at a time, then a
  /// branch-free compare loop that vectorizes (on real data the comparison is a coin flip that
  /// a branch predictor cannot learn).
  static void sample(MatrixView<float> m, Rng& rng) noexcept {
    LaneRng lanes(rng);
    sample_from(m, m, lanes);
  }
  /// out(r, j) = 1 if u < p(r, j) else 0 with u from `lanes`; out may be p itself.
  static void sample_from(MatrixView<const float> p, MatrixView<float> out, LaneRng& lanes) noexcept {
    constexpr std::size_t kBlock = 256;
    float u[kBlock];
    for (std::size_t r = 0; r < p.rows(); ++r) {
      const float* const src = p.row(r).data();
      float* const dst = out.row(r).data();
      for (std::size_t start = 0; start < p.cols(); start += kBlock) {
        const std::size_t len = (std::min)(kBlock, p.cols() - start);
        lanes.fill(std::span<float>(u, len));
        for (std::size_t k = 0; k < len; ++k) dst[start + k] = u[k] < src[start + k] ? 1.0f : 0.0f;
      }
    }
  }
  /// -a^T v.
  static double free_energy_term(std::span<const float> v, std::span<const float> a) noexcept {
    double s = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i) s -= static_cast<double>(a[i]) * v[i];
    return s;
  }
};
static_assert(VisibleUnits<BernoulliUnits>);

/// Real-valued Gaussian visible units of unit variance (section 3.2, eq. 3-4 with sigma_i = 1):
/// v_i | h ~ N(a_i + W_i h, 1). The data must be standardized per column first (see
/// standardize.hpp), which is what makes sigma = 1 the right, fixed choice; learning sigma is
/// notoriously unstable (Hinton's guide, section 13.2).
///
/// `SampleReconstruction` chooses the negative phase of CD: false (GaussianUnits, the default)
/// reconstructs with the mean a + W h ("mean-field"), true (NoisyGaussianUnits) adds the unit
/// Gaussian noise of eq. 4. Both estimate the same gradient in expectation; the mean has far less
/// variance, which is why Hinton and Salakhutdinov's code and most practice use it.
template <bool SampleReconstruction>
struct BasicGaussianUnits {
  static constexpr std::string_view name = SampleReconstruction ? "gaussian-sampled" : "gaussian";
  static constexpr std::uint32_t file_tag = SampleReconstruction ? 3 : 2;
  /// Linear units need a rate about 100x lower than binary ones (Hinton's guide, section 13.2;
  /// Hinton and Salakhutdinov use 0.001 for their Gaussian layer).
  static constexpr float default_learning_rate = 0.001f;
  static constexpr bool binary = false;

  static void activate(MatrixView<float>) noexcept {}  // the mean is the pre-activation itself
  static void reconstruct(MatrixView<float> m, Rng& rng) noexcept {
    if constexpr (SampleReconstruction) sample(m, rng);
  }
  static void sample(MatrixView<float> m, Rng& rng) noexcept {
    for (std::size_t r = 0; r < m.rows(); ++r) {
      for (float& x : m.row(r)) x += static_cast<float>(rng.normal());
    }
  }
  /// sum_i (v_i - a_i)^2 / 2.
  static double free_energy_term(std::span<const float> v, std::span<const float> a) noexcept {
    double s = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const double d = static_cast<double>(v[i]) - a[i];
      s += 0.5 * d * d;
    }
    return s;
  }
};
using GaussianUnits = BasicGaussianUnits<false>;
using NoisyGaussianUnits = BasicGaussianUnits<true>;
static_assert(VisibleUnits<GaussianUnits>);
static_assert(VisibleUnits<NoisyGaussianUnits>);

DEEPSIG_END_NAMESPACE
