// deepsig: implementation of learn/rbm.hpp. Included at the end of rbm.hpp; do not include
// directly.
#pragma once

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>

#include "deepsig/learn/rbm.hpp"
#include "deepsig/learn/row_source.hpp"
#include "deepsig/math/detail/ks_dispatch.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

// Streaming log-sum-exp: add terms one at a time without overflow.
struct LogSumExp {
  double max = -std::numeric_limits<double>::infinity();
  double sum = 0.0;  // sum of exp(term - max)
  void add(double t) noexcept {
    if (t <= max) {
      sum += std::exp(t - max);
    } else {
      sum = sum * std::exp(max - t) + 1.0;
      max = t;
    }
  }
  [[nodiscard]] double value() const noexcept { return max + std::log(sum); }
};

// log sum over all binary x of exp(c^T x + sum_k softplus(d_k + (M x)_k)), where M(k, i) is
// `at(k, i)` for i < n bits and k < m outputs; enumerated in Gray-code order so each state costs
// O(m) to update instead of O(n m).
template <class At>
double enumerate_log_sum(std::size_t n, std::size_t m, std::span<const float> c,
                         std::span<const float> d, At at) {
  std::vector<double> pre(d.begin(), d.end());
  std::vector<unsigned char> x(n, 0);
  double linear = 0.0;
  LogSumExp acc;
  auto term = [&] {
    double s = linear;
    for (std::size_t k = 0; k < m; ++k) s += softplus(pre[k]);
    return s;
  };
  acc.add(term());
  const std::uint64_t states = std::uint64_t{1} << n;
  for (std::uint64_t g = 1; g < states; ++g) {
    const auto bit = static_cast<std::size_t>(std::countr_zero(g));  // Gray code flips this bit
    const double sign = x[bit] != 0 ? -1.0 : 1.0;
    x[bit] = static_cast<unsigned char>(x[bit] ^ 1u);
    linear += sign * c[bit];
    for (std::size_t k = 0; k < m; ++k) pre[k] += sign * static_cast<double>(at(k, bit));
    acc.add(term());
  }
  return acc.value();
}

inline std::string format_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// W packed for the products of one CD-k step: `w` as the right operand of v W (k + 1 times:
// data and reconstructions), `wt` as W^T for h W^T (k times). train() packs both once, then
// refreshes them strip by strip in its weight update pass (PackedMatrix::repack_rows), while
// each strip of W is in cache; the products with them give the same bits as unpacked ones.
struct CdPackedWeights {
  PackedMatrix<float> w;
  PackedMatrix<float> wt;
};

// Where one CD step puts its weight statistics S = v0^T p0 - vk^T pk (summed over the batch):
// dst = beta * dst + alpha * S. cd_gradient asks for the mean (alpha = 1 / n, beta = 0);
// train() for the momentum step itself (alpha = rate / n, beta = momentum, dst = increment),
// which saves a pass over a gradient matrix the size of W.
struct CdWeightTarget {
  MatrixView<float> dst;
  float alpha = 1.0f;
  float beta = 0.0f;
};

// One CD-k step on `batch` (the contract of Rbm::cd_gradient, with the statistics delivered as
// above). visible_sum and hidden_sum receive the batch sums of v0 - vk and p0 - pk (not yet
// divided by n). With `packed` (train()), the products use W packed there, which must be current;
// without, the products pack W themselves, so a direct cd_gradient call allocates nothing beyond
// the GEMM's reused per-thread scratch. Same bits either way.

}  // namespace detail
DEEPSIG_END_NAMESPACE

// cd_step and the element-wise passes, once per kernel set (rbm_kernels.hpp).
#define DEEPSIG_KS_FILE_ "deepsig/learn/detail/rbm_kernels.hpp"
#include "deepsig/math/detail/ks_each.hpp"
#undef DEEPSIG_KS_FILE_

DEEPSIG_BEGIN_NAMESPACE
namespace detail {
// cd_step with the kernel set `ks`.
template <VisibleUnits V>
double cd_step(KernelSet ks, const Rbm<V>& rbm, MatrixView<const float> batch, std::uint32_t k, Rng& rng, RbmWorkspace& work,
               std::span<float> visible_sum, std::span<float> hidden_sum, CdWeightTarget target, GemmOptions gemm,
               CdPackedWeights* packed) {
  double err = 0.0;
  DEEPSIG_KS_DISPATCH_(ks, ::deepsig::detail::rbm,
                       err = K::cd_step<V>(rbm, batch, k, rng, work, visible_sum, hidden_sum, target, gemm, packed));
  return err;
}
}  // namespace detail

template <VisibleUnits V>
void Rbm<V>::initialize(Rng& rng, float stddev) {
  for (std::size_t i = 0; i < visible(); ++i) {
    for (float& w : weights_.row(i)) w = static_cast<float>(rng.normal() * stddev);
  }
  std::fill(visible_bias_.begin(), visible_bias_.end(), 0.0f);
  std::fill(hidden_bias_.begin(), hidden_bias_.end(), 0.0f);
}

template <VisibleUnits V>
void Rbm<V>::hidden_probabilities(MatrixView<const float> v, MatrixView<float> out, unsigned threads) const {
  detail::check_rbm_io("hidden_probabilities", v.rows(), v.cols(), visible(), out.rows(), out.cols(), hidden());
  const KernelSet ks = active_kernel_set();
  detail::gemm::product<float>(ks, v, detail::gemm::Op::n, weights_.view(), detail::gemm::Op::n, out, 1.0f, 0.0f,
                               GemmOptions{threads});
  DEEPSIG_KS_DISPATCH_(ks, ::deepsig::detail::rbm, K::add_bias_sigmoid(out, hidden_bias_.data()));
}

template <VisibleUnits V>
void Rbm<V>::hidden_probabilities(MatrixView<const float> v, const PackedMatrix<float>& w,
                                  MatrixView<float> out) const {
  detail::check_rbm_io("hidden_probabilities", v.rows(), v.cols(), visible(), out.rows(), out.cols(), hidden());
  detail::check_rbm_io("hidden_probabilities (packed weights)", w.rows(), w.cols(), hidden(), visible(), hidden(), hidden());
  const KernelSet ks = active_kernel_set();
  detail::gemm::packed_product<float>(ks, v, detail::gemm::Op::n, w, out, 1.0f, 0.0f, GemmOptions{});
  DEEPSIG_KS_DISPATCH_(ks, ::deepsig::detail::rbm, K::add_bias_sigmoid(out, hidden_bias_.data()));
}

template <VisibleUnits V>
void Rbm<V>::visible_means(MatrixView<const float> h, MatrixView<float> out, unsigned threads) const {
  detail::check_rbm_io("visible_means", h.rows(), h.cols(), hidden(), out.rows(), out.cols(), visible());
  const KernelSet ks = active_kernel_set();
  detail::gemm::product<float>(ks, h, detail::gemm::Op::n, weights_.view(), detail::gemm::Op::t, out, 1.0f, 0.0f,
                               GemmOptions{threads});
  DEEPSIG_KS_DISPATCH_(ks, ::deepsig::detail::rbm,
                       K::template add_bias_activate<V>(out, std::span<const float>(visible_bias_)));
}

template <VisibleUnits V>
void Rbm<V>::encode(MatrixView<const float> v, MatrixView<float> out, unsigned threads) const {
  hidden_probabilities(v, out, threads);
  for (std::size_t r = 0; r < out.rows(); ++r) {
    for (float& p : out.row(r)) p = p > 0.5f ? 1.0f : 0.0f;
  }
}

template <VisibleUnits V>
double Rbm<V>::free_energy(std::span<const float> v) const {
  detail::check_rbm_input("free_energy", v.size(), visible());
  double f = V::free_energy_term(v, visible_bias_);
  for (std::size_t j = 0; j < hidden(); ++j) {
    double x = hidden_bias_[j];
    for (std::size_t i = 0; i < visible(); ++i) x += static_cast<double>(v[i]) * weights_(i, j);
    f -= softplus(x);
  }
  return f;
}

template <VisibleUnits V>
double Rbm<V>::log_partition() const
  requires(V::binary)
{
  const std::size_t nv = visible(), nh = hidden();
  if ((std::min)(nv, nh) > kMaxExactUnits) {
    throw training_error("log_partition: " + std::to_string(nv) + "x" + std::to_string(nh) +
                         " RBM is too large to enumerate (min(visible, hidden) must be <= " +
                         std::to_string(kMaxExactUnits) + ")");
  }
  if (nh <= nv) {
    // Sum over h: exp(b^T h) * prod_i (1 + exp(a_i + (W h)_i)).
    return detail::enumerate_log_sum(nh, nv, hidden_bias_, visible_bias_,
                                     [&](std::size_t i, std::size_t j) { return weights_(i, j); });
  }
  return detail::enumerate_log_sum(nv, nh, visible_bias_, hidden_bias_,
                                   [&](std::size_t j, std::size_t i) { return weights_(i, j); });
}

template <VisibleUnits V>
double Rbm<V>::log_likelihood(MatrixView<const float> data) const
  requires(V::binary)
{
  detail::check_rbm_input("log_likelihood", data.cols(), visible());
  if (data.rows() == 0) return 0.0;
  const double log_z = log_partition();
  double sum = 0.0;
  for (std::size_t r = 0; r < data.rows(); ++r) sum += -free_energy(data.row(r)) - log_z;
  return sum / static_cast<double>(data.rows());
}

template <VisibleUnits V>
double Rbm<V>::reconstruction_error(MatrixView<const float> data, unsigned threads) const {
  detail::check_rbm_input("reconstruction_error", data.cols(), visible());
  if (data.rows() == 0 || visible() == 0) return 0.0;
  Matrix<float> h(data.rows(), hidden());
  Matrix<float> v(data.rows(), visible());
  hidden_probabilities(data, h.view(), threads);
  visible_means(h.view(), v.view(), threads);
  double err = 0.0;
  for (std::size_t r = 0; r < data.rows(); ++r) {
    for (std::size_t i = 0; i < visible(); ++i) {
      const double d = static_cast<double>(data(r, i)) - v(r, i);
      err += d * d;
    }
  }
  return err / static_cast<double>(data.rows() * visible());
}

template <VisibleUnits V>
double Rbm<V>::cd_gradient(MatrixView<const float> batch, std::uint32_t k, Rng& rng, RbmWorkspace& work,
                           RbmGradient& grad, unsigned threads) const {
  detail::check_rbm_cd_gradient(batch, k, work, grad, visible(), hidden());
  const float inv_n = 1.0f / static_cast<float>(batch.rows());
  const double err = detail::cd_step(active_kernel_set(), *this, batch, k, rng, work, std::span<float>(grad.visible_bias),
                                     std::span<float>(grad.hidden_bias),
                                     detail::CdWeightTarget{grad.weights.view(), inv_n, 0.0f}, GemmOptions{threads}, nullptr);
  for (float& g : grad.visible_bias) g *= inv_n;
  for (float& g : grad.hidden_bias) g *= inv_n;
  return err;
}

template <VisibleUnits V>
double Rbm<V>::max_abs_weight() const noexcept {
  double m = 0.0;
  auto visit = [&m](float x) {
    if (std::isnan(x)) {
      m = std::numeric_limits<double>::quiet_NaN();
    } else if (!std::isnan(m)) {
      m = (std::max)(m, static_cast<double>(std::abs(x)));
    }
  };
  for (std::size_t i = 0; i < visible(); ++i) {
    for (const float w : weights_.row(i)) visit(w);
  }
  for (const float b : visible_bias_) visit(b);
  for (const float b : hidden_bias_) visit(b);
  return m;
}

template <VisibleUnits V>
std::vector<EpochStats> Rbm<V>::train(MatrixView<const float> data, const RbmTrainOptions& options, Rng& rng,
                                      const LayerInfo& info, const ProgressCallback& progress) {
  MatrixRowSource source(data);
  return train(source, options, rng, info, progress);
}

template <VisibleUnits V>
std::vector<EpochStats> Rbm<V>::train(RowSource& data, const RbmTrainOptions& options, Rng& rng,
                                      const LayerInfo& info, const ProgressCallback& progress) {
  const std::size_t n = data.rows(), nv = visible(), nh = hidden();
  const std::string where = std::string(info.name);
  if (nv == 0 || nh == 0) throw training_error(where + ": the RBM has no units (construct it with sizes)");
  if (data.cols() != nv) {
    throw training_error(where + ": training data has " + std::to_string(data.cols()) +
                         " columns, the RBM has " + std::to_string(nv) + " visible units");
  }
  if (n == 0) throw training_error(where + ": no training rows");
  if (options.batch_size == 0) throw training_error(where + ": batch_size must be at least 1");
  if (options.cd_k == 0) throw training_error(where + ": cd_k must be at least 1");
  const float rate = options.learning_rate.value_or(V::default_learning_rate);
  if (!(rate > 0.0f) || !std::isfinite(rate)) {
    throw training_error(where + ": learning rate must be positive and finite");
  }

  const std::size_t batch = (std::min)(static_cast<std::size_t>(options.batch_size), n);
  RbmWorkspace work;
  work.resize(batch, nv, nh);
  // Batch sums of the bias statistics; the weight statistics go straight into inc.
  std::vector<float> visible_sum(nv), hidden_sum(nh);
  RbmGradient inc;
  inc.resize(nv, nh);
  // One kernel set for the whole run (products, packing and element-wise passes).
  const KernelSet ks = active_kernel_set();
  // With threads > 1, workers owned by this call serve every product of the run (no thread
  // start per product, scratch kept warm); they stop when train() returns.
  std::optional<GemmWorkers> workers;
  if (options.threads > 1) workers.emplace(options.threads);
  const GemmOptions gemm{options.threads, workers ? &*workers : nullptr};
  detail::CdPackedWeights packed;  // kept current by the update pass below
  packed.w.pack(weights_.view());
  packed.wt.pack_transposed(weights_.view());
  const std::size_t kStrip = packed.w.panel_width();
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);

  std::vector<EpochStats> history;
  history.reserve(options.epochs);
  for (std::uint32_t epoch = 0; epoch < options.epochs; ++epoch) {
    const auto t0 = std::chrono::steady_clock::now();
    shuffle(std::span<std::uint32_t>(order), rng);
    const float momentum = epoch < options.momentum_switch_epoch ? options.momentum_initial : options.momentum_final;
    double err = 0.0;
    for (std::size_t start = 0; start < n; start += batch) {
      const std::size_t rows = (std::min)(batch, n - start);
      const MatrixView<float> v0 = work.batch_rows(rows);
      data.gather(std::span<const std::uint32_t>(order).subspan(start, rows), v0);
      // The step writes inc = momentum * inc + rate * (v0^T p0 - vk^T pk) / n directly;
      // the decay term and W += inc follow in one pass. Biases are not decayed.
      const float step_rate = rate / static_cast<float>(rows);
      const double batch_err = detail::cd_step(
          ks, *this, v0, options.cd_k, rng, work, std::span<float>(visible_sum), std::span<float>(hidden_sum),
          detail::CdWeightTarget{inc.weights.view(), step_rate, momentum}, gemm, &packed);
      if (!std::isfinite(batch_err)) {
        throw training_error(where + " diverged in epoch " + std::to_string(epoch + 1) +
                             ": reconstruction error is not finite (learning rate " +
                             detail::format_double(rate) + " is too high?)");
      }
      err += batch_err;
      const float rate_decay = rate * options.weight_decay;
      for (std::size_t first = 0; first < nv; first += kStrip) {
        const std::size_t count = (std::min)(kStrip, nv - first);
        DEEPSIG_KS_DISPATCH_(ks, ::deepsig::detail::rbm,
                             K::weight_step(weights_.view(), inc.weights.view(), first, count, rate_decay));
        packed.w.repack_rows(weights_.view(), first, count);
        packed.wt.repack_rows(weights_.view(), first, count);
      }
      DEEPSIG_KS_DISPATCH_(ks, ::deepsig::detail::rbm, {
        K::bias_step(std::span<float>(inc.visible_bias), std::span<float>(visible_bias_),
                     std::span<const float>(visible_sum), momentum, step_rate);
        K::bias_step(std::span<float>(inc.hidden_bias), std::span<float>(hidden_bias_),
                     std::span<const float>(hidden_sum), momentum, step_rate);
      });
    }

    EpochStats stats;
    stats.channel = info.channel;
    stats.layer = info.layer;
    stats.epoch = epoch + 1;
    stats.epochs = options.epochs;
    stats.reconstruction_error = err / static_cast<double>(n * nv);
    stats.max_abs_weight = max_abs_weight();
    if (!std::isfinite(stats.max_abs_weight) || stats.max_abs_weight > options.divergence_bound) {
      throw training_error(where + " diverged in epoch " + std::to_string(epoch + 1) + ": max |weight| = " +
                           detail::format_double(stats.max_abs_weight) + " exceeds the bound " +
                           detail::format_double(options.divergence_bound) + " (learning rate " +
                           detail::format_double(rate) + " is too high?)");
    }
    if constexpr (V::binary) {
      if (options.monitor_log_likelihood && (std::min)(nv, nh) <= kMaxExactUnits) {
        // log_likelihood() over the whole set, chunk by chunk (the same sum in the same order).
        const double log_z = log_partition();
        double sum = 0.0;
        for_each_chunk(data, 1024, [&](std::size_t, MatrixView<const float> chunk) {
          for (std::size_t r = 0; r < chunk.rows(); ++r) sum += -free_energy(chunk.row(r)) - log_z;
        });
        stats.log_likelihood = sum / static_cast<double>(n);
      }
    }
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    history.push_back(stats);
    if (progress && !progress(stats)) break;
  }
  return history;
}

DEEPSIG_END_NAMESPACE
