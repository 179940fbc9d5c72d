// deepsig: implementation of learn/finetune.hpp. Included at the end of finetune.hpp; do not
// include directly.
//
// The network, its gradient and its momentum increments share one type, detail::Autoencoder<S>,
// templated on the scalar so that the tests can check the back-propagation in double against
// finite differences; training itself runs in float.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numeric>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "deepsig/learn/finetune.hpp"
#include "deepsig/learn/units.hpp"
#include "deepsig/math/gemm.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

// One affine map of the unrolled network. Encoder layer l: in = n_{l-1}, out = n_l, weights
// in x out, y = x W + b. Decoder layer l: in = n_l, out = n_{l-1}, weights out x in (the RBM's
// visible x hidden layout, so initialising it is a plain copy), y = x W^T + b.
template <class S>
struct AutoencoderLayer {
  Matrix<S> weights;
  std::vector<S> bias;  // one per output unit
};

// The unrolled stack: encoder[l - 1] is W_l, b_l and decoder[l - 1] is D_l, c_l of the header
// comment (decoder[0] produces the reconstruction). Also used for gradients and momentum
// increments, which have the same shapes.
template <class S>
struct Autoencoder {
  std::vector<AutoencoderLayer<S>> encoder;
  std::vector<AutoencoderLayer<S>> decoder;

  [[nodiscard]] std::size_t layers() const noexcept { return encoder.size(); }
  // n_l, l = 0..layers().
  [[nodiscard]] std::size_t size(std::size_t l) const noexcept {
    return l == 0 ? encoder[0].weights.rows() : encoder[l - 1].weights.cols();
  }
  // Every parameter block (weights as one span, then bias), encoder bottom-up then decoder
  // bottom-up: for element-wise passes and for the tests' finite differences.
  template <class F>
  void for_each_block(F f) {
    for (auto* part : {&encoder, &decoder}) {
      for (AutoencoderLayer<S>& layer : *part) {
        f(std::span<S>(layer.weights.data(), layer.weights.size()), true);
        f(std::span<S>(layer.bias), false);
      }
    }
  }
};

// The unrolled stack with the shapes of `stack`, all zero (for gradients and increments) or
// initialised from the stack (see the header comment).
template <class S>
Autoencoder<S> autoencoder_like(const RbmStack& stack) {
  Autoencoder<S> net;
  for (std::size_t l = 0; l < stack.layer_count(); ++l) {
    const std::size_t in = l == 0 ? stack.input_size() : stack.hidden_size(l - 1);
    const std::size_t out = stack.hidden_size(l);
    net.encoder.push_back({Matrix<S>(in, out), std::vector<S>(out, S(0))});
    net.decoder.push_back({Matrix<S>(in, out), std::vector<S>(in, S(0))});
  }
  return net;
}

template <class S>
Autoencoder<S> unroll(const RbmStack& stack) {
  Autoencoder<S> net = autoencoder_like<S>(stack);
  auto load = [&](const auto& rbm, std::size_t l) {
    const MatrixView<const float> w = rbm.weights();
    for (std::size_t i = 0; i < w.rows(); ++i) {
      for (std::size_t j = 0; j < w.cols(); ++j) {
        net.encoder[l].weights(i, j) = static_cast<S>(w(i, j));
        net.decoder[l].weights(i, j) = static_cast<S>(w(i, j));
      }
    }
    for (std::size_t j = 0; j < rbm.hidden(); ++j) net.encoder[l].bias[j] = static_cast<S>(rbm.hidden_bias()[j]);
    for (std::size_t i = 0; i < rbm.visible(); ++i) net.decoder[l].bias[i] = static_cast<S>(rbm.visible_bias()[i]);
  };
  load(stack.bottom(), 0);
  for (std::size_t l = 1; l < stack.layer_count(); ++l) load(stack.upper(l), l);
  return net;
}

// Batch buffers for up to `batch` rows, allocated once. level[l] holds h_l (l >= 1; level[0]
// is where a shuffled batch is gathered), decoded[l] holds g_l for l < L (decoded[0] is y),
// delta[l] the gradient with respect to the pre-activations of level l (reused by the decoder
// and the encoder pass, which run one after the other).
template <class S>
struct AutoencoderWorkspace {
  std::vector<Matrix<S>> level;
  std::vector<Matrix<S>> decoded;
  std::vector<Matrix<S>> delta;
  Matrix<S> noise;            // batch x n_L
  std::vector<S> bias_sum;    // the widest level
  std::vector<double> error;  // per input column, summed squared error of a batch

  void resize(const Autoencoder<S>& net, std::size_t batch) {
    const std::size_t levels = net.layers() + 1;
    level.resize(levels);
    decoded.resize(levels - 1);
    delta.resize(levels);
    std::size_t widest = 0;
    for (std::size_t l = 0; l < levels; ++l) {
      const std::size_t n = net.size(l);
      widest = (std::max)(widest, n);
      level[l].resize(batch, n);
      delta[l].resize(batch, n);
      if (l + 1 < levels) decoded[l].resize(batch, n);
    }
    noise.resize(batch, net.size(levels - 1));
    bias_sum.assign(widest, S(0));
    error.assign(net.size(0), 0.0);
  }
};

template <class S>
inline S logistic(S x) noexcept {
  if constexpr (std::is_same_v<S, float>)
    return sigmoid(x);  // portable_exp: vectorizes, same bits with every C library
  else
    return S(1) / (S(1) + std::exp(-x));
}

// Forward pass of `batch` (B x n_0) through encoder and decoder into work (h_l, g_l, y);
// `code_noise` (B x n_L) is added to the code's pre-activations unless it is empty. Returns
// the summed squared error sum (x - y)^2 over the batch, in double.
template <class S>
double autoencoder_forward(const Autoencoder<S>& net, MatrixView<const S> batch, MatrixView<const S> code_noise,
                           AutoencoderWorkspace<S>& work) {
  const std::size_t n = batch.rows(), layers = net.layers();
  DEEPSIG_ASSERT(n <= work.level[0].rows() && batch.cols() == net.size(0));
  DEEPSIG_ASSERT(code_noise.empty() || (code_noise.rows() == n && code_noise.cols() == net.size(layers)));
  MatrixView<const S> below = batch;
  for (std::size_t l = 1; l <= layers; ++l) {
    const AutoencoderLayer<S>& e = net.encoder[l - 1];
    const MatrixView<S> h = work.level[l].view().rows_range(0, n);
    gemm_nn<S>(below, e.weights.view(), h, S(1), S(0));
    const S* const b = e.bias.data();
    const bool noisy = l == layers && !code_noise.empty();
    for (std::size_t r = 0; r < n; ++r) {
      S* const x = h.row(r).data();
      if (noisy) {
        const S* const z = code_noise.row(r).data();
        for (std::size_t j = 0; j < h.cols(); ++j) x[j] = logistic<S>(x[j] + b[j] + z[j]);
      } else {
        for (std::size_t j = 0; j < h.cols(); ++j) x[j] = logistic<S>(x[j] + b[j]);
      }
    }
    below = h;
  }
  for (std::size_t l = layers; l >= 1; --l) {
    const AutoencoderLayer<S>& d = net.decoder[l - 1];
    const MatrixView<S> g = work.decoded[l - 1].view().rows_range(0, n);
    gemm_nt<S>(below, d.weights.view(), g, S(1), S(0));
    add_row_vector<S>(g, std::span<const S>(d.bias));
    if (l > 1) {
      for (std::size_t r = 0; r < n; ++r)
        for (S& x : g.row(r)) x = logistic<S>(x);
    }
    below = g;
  }
  // Squared error, accumulated per column in double (element-wise, so it vectorizes).
  double* const err = work.error.data();
  std::fill(work.error.begin(), work.error.end(), 0.0);
  for (std::size_t r = 0; r < n; ++r) {
    const S* const x = batch.row(r).data();
    const S* const y = work.decoded[0].row(r).data();
    for (std::size_t i = 0; i < batch.cols(); ++i) {
      const double t = static_cast<double>(y[i]) - static_cast<double>(x[i]);
      err[i] += t * t;
    }
  }
  double sum = 0.0;
  for (const double v : work.error) sum += v;
  return sum;
}

// dst = beta * dst + alpha * column sums of m (a bias gradient), via work.bias_sum.
template <class S>
void accumulate_bias(MatrixView<const S> m, std::span<S> dst, S alpha, S beta, AutoencoderWorkspace<S>& work) {
  const std::span<S> sum(work.bias_sum.data(), m.cols());
  sum_rows<S>(m, sum);
  for (std::size_t j = 0; j < dst.size(); ++j) dst[j] = beta * dst[j] + alpha * sum[j];
}

// x *= s * (1 - s) element-wise: the logistic's derivative from its output s.
template <class S>
void times_logistic_slope(MatrixView<S> x, MatrixView<const S> s) noexcept {
  for (std::size_t r = 0; r < x.rows(); ++r) {
    S* const d = x.row(r).data();
    const S* const p = s.row(r).data();
    for (std::size_t j = 0; j < x.cols(); ++j) d[j] *= p[j] * (S(1) - p[j]);
  }
}

// One forward and backward pass of `batch` (B rows): with G the gradient of the objective
// E = sumsq / (2B) with respect to every parameter, sets out = beta * out + alpha * G block by
// block (alpha = 1, beta = 0 gives the gradient; alpha = -rate, beta = momentum the momentum
// step). Returns sumsq, the batch's summed squared error. No allocation beyond the GEMMs'
// reused scratch.
template <class S>
double autoencoder_backprop(const Autoencoder<S>& net, MatrixView<const S> batch, MatrixView<const S> code_noise,
                            AutoencoderWorkspace<S>& work, Autoencoder<S>& out, S alpha, S beta) {
  const std::size_t n = batch.rows(), layers = net.layers();
  DEEPSIG_ASSERT(n > 0 && out.layers() == layers);
  const double sumsq = autoencoder_forward(net, batch, code_noise, work);
  const S inv_n = S(1) / static_cast<S>(n);
  // Output layer (linear): dE/dy = (y - x) / B.
  {
    const MatrixView<S> d = work.delta[0].view().rows_range(0, n);
    for (std::size_t r = 0; r < n; ++r) {
      const S* const x = batch.row(r).data();
      const S* const y = work.decoded[0].row(r).data();
      S* const t = d.row(r).data();
      for (std::size_t i = 0; i < batch.cols(); ++i) t[i] = (y[i] - x[i]) * inv_n;
    }
  }
  auto level_out = [&](std::size_t l) -> MatrixView<const S> {  // h_l for l >= 1, the input for l == 0
    return l == 0 ? batch : MatrixView<const S>(work.level[l].view().rows_range(0, n));
  };
  auto decoder_in = [&](std::size_t l) -> MatrixView<const S> {  // g_l, l >= 1 (g_L = h_L)
    return l == layers ? level_out(layers) : MatrixView<const S>(work.decoded[l].view().rows_range(0, n));
  };
  // Decoder, bottom (output) up to the code: delta[l - 1] is known, D_l's gradient is
  // delta[l - 1]^T g_l, and delta[l] = (delta[l - 1] D_l) * g_l (1 - g_l).
  for (std::size_t l = 1; l <= layers; ++l) {
    const MatrixView<const S> d_out = work.delta[l - 1].view().rows_range(0, n);
    const MatrixView<const S> in = decoder_in(l);
    AutoencoderLayer<S>& g = out.decoder[l - 1];
    gemm_tn<S>(d_out, in, g.weights.view(), alpha, beta);
    accumulate_bias<S>(d_out, std::span<S>(g.bias), alpha, beta, work);
    const MatrixView<S> d_in = work.delta[l].view().rows_range(0, n);
    gemm_nn<S>(d_out, net.decoder[l - 1].weights.view(), d_in, S(1), S(0));
    times_logistic_slope<S>(d_in, in);
  }
  // delta[L] now holds the decoder's gradient at the code's pre-activation (the code is h_L for
  // both halves). Encoder, top down: W_l's gradient is h_{l-1}^T delta[l], and
  // delta[l - 1] = (delta[l] W_l^T) * h_{l-1} (1 - h_{l-1}) for l > 1.
  for (std::size_t l = layers; l >= 1; --l) {
    const MatrixView<const S> d = work.delta[l].view().rows_range(0, n);
    const MatrixView<const S> in = level_out(l - 1);
    AutoencoderLayer<S>& e = out.encoder[l - 1];
    gemm_tn<S>(in, d, e.weights.view(), alpha, beta);
    accumulate_bias<S>(d, std::span<S>(e.bias), alpha, beta, work);
    if (l > 1) {
      const MatrixView<S> d_in = work.delta[l - 1].view().rows_range(0, n);
      gemm_nt<S>(d, net.encoder[l - 1].weights.view(), d_in, S(1), S(0));
      times_logistic_slope<S>(d_in, in);
    }
  }
  return sumsq;
}

// For the tests: the objective E = sumsq / (2B) of `batch` and its gradient in `grad`
// (shaped like net; overwritten).
template <class S>
double autoencoder_loss_and_gradient(const Autoencoder<S>& net, MatrixView<const S> batch,
                                     MatrixView<const S> code_noise, Autoencoder<S>& grad) {
  AutoencoderWorkspace<S> work;
  work.resize(net, batch.rows());
  const double sumsq = autoencoder_backprop<S>(net, batch, code_noise, work, grad, S(1), S(0));
  return sumsq / (2.0 * static_cast<double>(batch.rows()));
}

// Mean squared error per value of `data` through the network without noise, in chunks of
// work's capacity, read into work.level[0] (which autoencoder_forward does not write).
inline double autoencoder_mse(const Autoencoder<float>& net, RowSource& data, AutoencoderWorkspace<float>& work) {
  const std::size_t cap = work.level[0].rows();
  double sum = 0.0;
  for (std::size_t r0 = 0; r0 < data.rows(); r0 += cap) {
    const std::size_t n = (std::min)(cap, data.rows() - r0);
    const MatrixView<float> x = work.level[0].view().rows_range(0, n);
    data.read(r0, x);
    sum += autoencoder_forward<float>(net, x, {}, work);
  }
  return sum / (static_cast<double>(data.rows()) * static_cast<double>(data.cols()));
}

inline void write_encoder(const Autoencoder<float>& net, RbmStack& stack) {
  auto store = [&](auto& rbm, std::size_t l) {
    copy<float>(net.encoder[l].weights.view(), rbm.weights());
    std::copy(net.encoder[l].bias.begin(), net.encoder[l].bias.end(), rbm.hidden_bias().begin());
  };
  store(stack.bottom(), 0);
  for (std::size_t l = 1; l < stack.layer_count(); ++l) store(stack.upper(l), l);
}

}  // namespace detail

inline FinetuneReport finetune_autoencoder(RbmStack& stack, MatrixView<const float> data,
                                           const FinetuneOptions& options, Rng& rng,
                                           const FinetuneProgress& progress) {
  MatrixRowSource source(data);
  return finetune_autoencoder(stack, source, options, rng, progress);
}

inline FinetuneReport finetune_autoencoder(RbmStack& stack, RowSource& data, const FinetuneOptions& options,
                                           Rng& rng, const FinetuneProgress& progress) {
  const std::string where = "finetune_autoencoder: ";
  if (stack.layer_count() == 0) throw training_error(where + "the stack has no layers");
  if (data.cols() != stack.input_size()) {
    throw training_error(where + "data has " + std::to_string(data.cols()) + " columns, the stack expects " +
                         std::to_string(stack.input_size()));
  }
  if (data.rows() == 0) throw training_error(where + "no training rows");
  if (data.rows() > std::numeric_limits<std::uint32_t>::max()) throw training_error(where + "more than 2^32 - 1 rows");
  if (options.batch_size == 0) throw training_error(where + "batch_size must be at least 1");
  FinetuneReport report;
  if (options.epochs == 0) return report;

  const std::size_t rows = data.rows();
  const std::size_t batch = (std::min)(static_cast<std::size_t>(options.batch_size), rows);
  detail::Autoencoder<float> net = detail::unroll<float>(stack);
  detail::Autoencoder<float> inc = detail::autoencoder_like<float>(stack);
  detail::AutoencoderWorkspace<float> work;
  work.resize(net, batch);
  std::vector<std::uint32_t> order(rows);
  std::iota(order.begin(), order.end(), std::uint32_t{0});
  const float rate = options.learning_rate, momentum = options.momentum;
  const float decay_step = -options.learning_rate * options.weight_decay;
  const double noise_stddev = options.code_noise_stddev;

  auto check = [&](double loss, std::uint32_t epoch, const char* what) {
    if (!std::isfinite(loss)) {
      throw training_error(where + "diverged in epoch " + std::to_string(epoch) + ": " + what + " loss is " +
                           detail::format_double(loss));
    }
  };
  report.initial_loss = detail::autoencoder_mse(net, data, work);
  check(report.initial_loss, 0, "initial");

  for (std::uint32_t epoch = 1; epoch <= options.epochs; ++epoch) {
    shuffle(std::span<std::uint32_t>(order), rng);
    for (std::size_t r0 = 0; r0 < rows; r0 += batch) {
      const std::size_t n = (std::min)(batch, rows - r0);
      const MatrixView<float> x = work.level[0].view().rows_range(0, n);
      data.gather(std::span<const std::uint32_t>(order).subspan(r0, n), x);
      MatrixView<const float> noise;
      if (noise_stddev != 0.0) {
        const MatrixView<float> z = work.noise.view().rows_range(0, n);
        for (std::size_t r = 0; r < n; ++r)
          for (float& v : z.row(r)) v = static_cast<float>(rng.normal() * noise_stddev);
        noise = z;
      }
      // inc = momentum * inc - rate * dE/dparams, then weight decay and the step.
      const double sumsq = detail::autoencoder_backprop<float>(net, x, noise, work, inc, -rate, momentum);
      check(sumsq, epoch, "batch");
      auto step = [&](detail::AutoencoderLayer<float>& p, detail::AutoencoderLayer<float>& d) {
        if (decay_step != 0.0f) axpy<float>(decay_step, p.weights.view(), d.weights.view());
        axpy<float>(1.0f, d.weights.view(), p.weights.view());
        for (std::size_t j = 0; j < p.bias.size(); ++j) p.bias[j] += d.bias[j];
      };
      for (std::size_t l = 0; l < net.layers(); ++l) {
        step(net.encoder[l], inc.encoder[l]);
        step(net.decoder[l], inc.decoder[l]);
      }
    }
    const double loss = detail::autoencoder_mse(net, data, work);
    check(loss, epoch, "epoch");
    report.epoch_loss.push_back(loss);
    if (progress && !progress(epoch, loss)) {
      report.stopped = true;
      break;
    }
  }
  detail::write_encoder(net, stack);
  return report;
}

DEEPSIG_END_NAMESPACE
