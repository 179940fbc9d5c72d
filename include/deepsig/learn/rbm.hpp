// deepsig: restricted Boltzmann machines trained with contrastive divergence
// (Wang & Neff 2015, sections 3.1-3.3; training recipe after Hinton, "A practical guide to
// training restricted Boltzmann machines", UTML TR 2010-003, and Hinton & Salakhutdinov 2006).
//
// `Rbm<V>` has `visible` units of type V (BernoulliUnits or GaussianUnits, see units.hpp) and
// `hidden` binary units. Parameters, all float:
//   weights        visible x hidden, row-major (W(i, j) connects visible i and hidden j)
//   visible_bias   a, one per visible unit
//   hidden_bias    b, one per hidden unit
// Energy (eq. 1, and eq. 3 with sigma = 1): E(v, h) = U_V(v, a) - b^T h - v^T W h, with
// U_V = -a^T v for binary and ||v - a||^2 / 2 for Gaussian visible units. Hence
//   P(h_j = 1 | v) = sigmoid(b_j + (v W)_j)          (both unit types)
//   E[v | h]       = a + W h (Gaussian) or sigmoid(a + W h) (binary).
//
// Data is a batch of row vectors: a MatrixView<const float> of rows x visible. All products go
// through gemm_nn / gemm_nt / gemm_tn (math/gemm.hpp).
//
// Training (train()): CD-k on shuffled mini-batches. Per batch, with probabilities p0 = P(h | v0),
// hidden states h ~ p0 drive k Gibbs steps to (vk, pk); the gradient is the batch mean of
// v0^T p0 - vk^T pk (and the matching bias terms), applied with momentum and L2 weight decay:
//   inc = momentum * inc + rate * (grad - decay * W);   W += inc.
// The hot loop allocates nothing: all batch buffers live in an RbmWorkspace sized once.
//
// Determinism: the result depends only on the initial parameters, the data, the options and the
// Rng state and the kernel set (math/cpu.hpp; chosen once per train() call). It does not depend
// on `threads` (the GEMMs are thread-count invariant bit for bit, everything else runs on the
// calling thread). Models trained under different kernel sets may differ in the last bits
// (baseline vs the FMA sets avx2 and avx512, which agree with each other).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/learn/row_source.hpp"
#include "deepsig/learn/units.hpp"
#include "deepsig/math/gemm.hpp"
#include "deepsig/math/matrix.hpp"
#include "deepsig/math/random.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Hyper-parameters of one RBM's training. Defaults follow Hinton & Salakhutdinov (2006) and
/// Hinton's practical guide; see docs/training.md for the reasoning behind each.
struct RbmTrainOptions {
  std::uint32_t epochs = 50;        ///< passes over the data (paper section 4.1: 50)
  std::uint32_t batch_size = 100;   ///< rows per mini-batch; the last batch may be smaller
  /// Step size; empty means V::default_learning_rate (0.1 binary, 0.001 Gaussian visible units).
  std::optional<float> learning_rate;
  float momentum_initial = 0.5f;    ///< momentum for the first momentum_switch_epoch epochs
  float momentum_final = 0.9f;      ///< momentum afterwards
  std::uint32_t momentum_switch_epoch = 5;
  float weight_decay = 0.0002f;     ///< L2 penalty on weights (not biases)
  std::uint32_t cd_k = 1;           ///< Gibbs steps per gradient estimate (CD-k)
  float init_stddev = 0.01f;        ///< weights start as N(0, init_stddev^2), biases at 0
  /// GEMM threads (the caller included); results do not depend on it. With > 1, train()
  /// starts that many - 1 GemmWorkers once and reuses them for every product of the run.
  unsigned threads = 1;
  /// Compute the exact log-likelihood after every epoch (binary visible units and
  /// min(visible, hidden) <= kMaxExactUnits only; otherwise ignored). Costs 2^min(v,h) work.
  bool monitor_log_likelihood = false;
  /// Training throws training_error when a weight's magnitude exceeds this (divergence).
  float divergence_bound = 1e4f;
  friend bool operator==(const RbmTrainOptions&, const RbmTrainOptions&) = default;
};

/// The largest min(visible, hidden) for which log_partition() enumerates states.
inline constexpr std::size_t kMaxExactUnits = 24;

/// What train() reports after every epoch (and passes to the progress callback).
struct EpochStats {
  std::size_t channel = 0;        ///< set by callers that train several encoders
  std::size_t layer = 0;          ///< index of the layer in its stack
  std::uint32_t epoch = 0;        ///< 1-based
  std::uint32_t epochs = 0;       ///< total planned
  double reconstruction_error = 0.0;  ///< mean squared error per visible value over the epoch
  double log_likelihood = std::numeric_limits<double>::quiet_NaN();  ///< mean, if monitored
  double max_abs_weight = 0.0;
  double seconds = 0.0;           ///< wall time of this epoch
};

/// Called after every epoch; return false to stop training early (the model keeps the
/// parameters reached so far).
using ProgressCallback = std::function<bool(const EpochStats&)>;

/// Where a layer sits, for progress reports and error messages ("channel 'torso' layer 2").
struct LayerInfo {
  std::string_view name = "rbm";
  std::size_t channel = 0;
  std::size_t layer = 0;
};

/// A gradient (or parameter increment) with the shapes of an Rbm's parameters.
struct RbmGradient {
  Matrix<float> weights;
  std::vector<float> visible_bias;
  std::vector<float> hidden_bias;
  void resize(std::size_t visible, std::size_t hidden) {
    weights.resize(visible, hidden, 0.0f);
    visible_bias.assign(visible, 0.0f);
    hidden_bias.assign(hidden, 0.0f);
  }
};

/// Preallocated buffers for CD on batches of up to `batch` rows. Reused across batches and
/// epochs, so the training loop never allocates.
///
/// `visible` stacks the data batch v0 (rows [0, n)) on top of the reconstruction vk (rows
/// [n, 2n)), and `hidden` stacks p0 on top of -pk, so the weight gradient
/// v0^T p0 - vk^T pk is one product [v0; vk]^T [p0; -pk] with k = 2n: one pass over the
/// visible x hidden gradient instead of two.
struct RbmWorkspace {
  Matrix<float> visible;  // 2 * batch x visible units
  Matrix<float> hidden;   // 2 * batch x hidden units
  Matrix<float> h;        // batch x hidden units: sampled states
  std::vector<float> squared_error;  // per visible unit, summed over the batch
  void resize(std::size_t batch, std::size_t visible_units, std::size_t hidden_units) {
    squared_error.assign(visible_units, 0.0f);
    visible.resize(2 * batch, visible_units);
    hidden.resize(2 * batch, hidden_units);
    h.resize(batch, hidden_units);
  }
  /// Where train() gathers a batch of n rows so that cd_gradient need not copy it.
  [[nodiscard]] MatrixView<float> batch_rows(std::size_t n) noexcept { return visible.view().rows_range(0, n); }
};

template <VisibleUnits V>
class Rbm {
 public:
  using Units = V;

  Rbm() = default;
  /// All parameters zero. Allocates visible * hidden floats.
  Rbm(std::size_t visible, std::size_t hidden)
      : weights_(visible, hidden, 0.0f), visible_bias_(visible, 0.0f), hidden_bias_(hidden, 0.0f) {}

  [[nodiscard]] std::size_t visible() const noexcept { return weights_.rows(); }
  [[nodiscard]] std::size_t hidden() const noexcept { return weights_.cols(); }

  [[nodiscard]] MatrixView<const float> weights() const noexcept { return weights_.view(); }
  [[nodiscard]] MatrixView<float> weights() noexcept { return weights_.view(); }
  [[nodiscard]] std::span<const float> visible_bias() const noexcept { return visible_bias_; }
  [[nodiscard]] std::span<float> visible_bias() noexcept { return visible_bias_; }
  [[nodiscard]] std::span<const float> hidden_bias() const noexcept { return hidden_bias_; }
  [[nodiscard]] std::span<float> hidden_bias() noexcept { return hidden_bias_; }

  /// Weights ~ N(0, stddev^2) drawn row by row from `rng`, biases 0.
  void initialize(Rng& rng, float stddev);

  /// out = P(h = 1 | v) = sigmoid(v W + b) for every row of v. v: n x visible, out: n x hidden;
  /// other shapes throw shape_error in every build. No allocation.
  void hidden_probabilities(MatrixView<const float> v, MatrixView<float> out, unsigned threads = 1) const;
  /// The same with W already packed (`w` must be PackedMatrix::pack(weights()) of the current
  /// weights): same bits, no packing per call. For encoding one segment at a time.
  void hidden_probabilities(MatrixView<const float> v, const PackedMatrix<float>& w, MatrixView<float> out) const;
  /// out = E[v | h] for every row of h. h: n x hidden, out: n x visible. No allocation.
  void visible_means(MatrixView<const float> h, MatrixView<float> out, unsigned threads = 1) const;
  /// Deterministic binary code: out(r, j) = 1 if P(h_j = 1 | v_r) > 0.5 else 0 (see stack.hpp
  /// for why thresholding rather than sampling). No allocation.
  void encode(MatrixView<const float> v, MatrixView<float> out, unsigned threads = 1) const;

  /// Free energy F(v) of one visible vector, in double: log P(v) = -F(v) - log Z.
  [[nodiscard]] double free_energy(std::span<const float> v) const;
  /// Exact log Z by enumerating all 2^min(visible, hidden) states of the smaller layer
  /// (binary visible units only; throws training_error if min(visible, hidden) > kMaxExactUnits).
  [[nodiscard]] double log_partition() const
    requires(V::binary);
  /// Exact mean log-likelihood of the rows of `data` (binary visible units only).
  [[nodiscard]] double log_likelihood(MatrixView<const float> data) const
    requires(V::binary);
  /// Mean squared error per value of one mean-field reconstruction v -> P(h|v) -> E[v|h].
  /// Allocates two n-row buffers.
  [[nodiscard]] double reconstruction_error(MatrixView<const float> data, unsigned threads = 1) const;

  /// One CD-k gradient estimate on `batch` (rows x visible, rows <= workspace capacity; when it
  /// is work.batch_rows(rows) it is used in place, otherwise copied there), written
  /// to `grad` as the batch mean of positive minus negative statistics (the ascent direction).
  /// Returns the batch's summed squared reconstruction error, v0 - vk for the chain's last
  /// visible state (the usual one-step reconstruction error for CD-1).
  double cd_gradient(MatrixView<const float> batch, std::uint32_t k, Rng& rng, RbmWorkspace& work,
                     RbmGradient& grad, unsigned threads = 1) const;

  /// Trains on `data` (rows x visible) from the current parameters (call initialize()
  /// first for a fresh model). Shuffles the row order every epoch with `rng`. Returns the
  /// statistics of every completed epoch. Throws training_error if the data is empty or has the
  /// wrong width, or if training diverges (a non-finite value, or max |w| > divergence_bound),
  /// naming `info` and the epoch. Allocates the workspace and gradients once.
  std::vector<EpochStats> train(MatrixView<const float> data, const RbmTrainOptions& options, Rng& rng,
                                const LayerInfo& info = {}, const ProgressCallback& progress = {});
  /// The same reading the rows from `data` a mini-batch at a time (learn/row_source.hpp):
  /// memory O(batch_size x visible) whatever data.rows() is. Same data, same bits.
  std::vector<EpochStats> train(RowSource& data, const RbmTrainOptions& options, Rng& rng,
                                const LayerInfo& info = {}, const ProgressCallback& progress = {});

  /// Largest |w| (0 for an empty model); NaN if any weight or bias is NaN.
  [[nodiscard]] double max_abs_weight() const noexcept;

  friend bool operator==(const Rbm&, const Rbm&) = default;

 private:
  Matrix<float> weights_;
  std::vector<float> visible_bias_;
  std::vector<float> hidden_bias_;
};

/// The two RBM types of the paper's stacks.
using GaussianRbm = Rbm<GaussianUnits>;
using BernoulliRbm = Rbm<BernoulliUnits>;

DEEPSIG_END_NAMESPACE

#include "deepsig/learn/detail/rbm_impl.hpp"
