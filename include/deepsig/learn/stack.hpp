// deepsig: the deep encoder of one body channel, a stack of RBMs (Wang & Neff 2015, section 3.3).
//
// For each channel the paper builds a 4-layer "deep autoencoder": a Gaussian RBM on the real-valued,
// standardized input, then binary RBMs, with 200, 128, 64 and 32 hidden units bottom to top
// (section 4.1), pre-trained greedily layer by layer with CD-1 for 50 epochs and used without the
// decoding path or back-propagation fine tuning (section 3.3). `EncoderStack<LayerSizes<...>>` is
// that stack; the hidden sizes are compile-time parameters, the input size (frames x channel DOFs)
// is given at construction.
//
// Greedy training (train()): layer 0 (GaussianRbm) is trained on the data; its hidden
// probabilities P(h | v) for every row become the training data of layer 1 (a BernoulliRbm), and so
// on. Using probabilities rather than sampled states as the next layer's data follows Hinton and
// Salakhutdinov (2006) and removes sampling noise.
//
// Deterministic encoding (encode()): the paper describes stochastic binary units. An index needs
// the opposite: the same segment must always get the same signature, or a query would not find its
// own segment. So encoding propagates the probabilities (mean-field) up through the layers and
// thresholds only the top layer: bit j is 1 when P(h_j = 1 | input) > 0.5, the most likely state of
// each top unit. No random numbers are used after training.
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <memory>
#include <type_traits>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/learn/rbm.hpp"
#include "deepsig/learn/row_source.hpp"
#include "deepsig/math/matrix.hpp"
#include "deepsig/math/random.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Hidden sizes of a stack, bottom to top, as compile-time constants.
template <std::size_t... Sizes>
struct LayerSizes {
  static_assert(sizeof...(Sizes) >= 1, "a stack needs at least one layer");
  static_assert(((Sizes > 0) && ...), "every layer needs at least one hidden unit");
  static constexpr std::size_t count = sizeof...(Sizes);
  static constexpr std::array<std::size_t, count> values{Sizes...};
  /// Bits per channel of the signature: the top layer's size.
  static constexpr std::size_t top = values[count - 1];
  /// "200-128-64-32", as model files and error messages print it.
  static std::string to_string() {
    std::string s;
    for (std::size_t i = 0; i < count; ++i) {
      if (i != 0) s += '-';
      s += std::to_string(values[i]);
    }
    return s;
  }
};

/// The paper's configuration (section 4.1).
using PaperLayers = LayerSizes<200, 128, 64, 32>;

/// A LayerSizes<...> instantiation.
template <class T>
concept LayerSizeList = requires {
  { T::count } -> std::convertible_to<std::size_t>;
  { T::top } -> std::convertible_to<std::size_t>;
  T::values;
} && T::values.size() == T::count;

static_assert(LayerSizeList<PaperLayers>);

/// Training settings of a stack: one set for the Gaussian bottom layer, one for the binary layers.
/// Defaults: 50 epochs of CD-1 each (section 4.1), learning rates 0.001 and 0.1 (units.hpp).
struct StackTrainOptions {
  RbmTrainOptions gaussian;
  RbmTrainOptions bernoulli;
  /// Memory budget, in bytes, for keeping an upper layer's input (rows x the hidden size below,
  /// as float) in memory while the layer trains. Over it, every mini-batch is read from the
  /// data and propagated through the layers below again (about one forward product per layer
  /// below and batch: slower, but the memory no longer grows with the rows). The model is the
  /// same bits either way (tested), so this is an execution setting like `threads`: model files
  /// do not store it and operator== ignores it. Default 256 MiB: a cache up to 335,000 rows at
  /// the paper's 200 units. 0 streams every upper layer; SIZE_MAX caches every one.
  std::size_t layer_cache_bytes = std::size_t{256} << 20;
  friend bool operator==(const StackTrainOptions& a, const StackTrainOptions& b) {
    return a.gaussian == b.gaussian && a.bernoulli == b.bernoulli;
  }
};

/// What a stack's train() reports.
struct StackTrainReport {
  std::vector<EpochStats> epochs;  ///< every completed epoch of every layer, in order
  bool stopped = false;            ///< the progress callback asked to stop
};

/// Preallocated per-layer buffers for encoding `rows` segments at a time.
struct StackWorkspace {
  std::vector<Matrix<float>> layers;
};

/// A stack whose hidden sizes are run-time values (models loaded from files, see
/// learn/model.hpp). EncoderStack<Layers> is the same stack with compile-time sizes.
class RbmStack {
 public:
  RbmStack() = default;
  /// An untrained stack for inputs of `input_size` values with hidden sizes `hidden` (bottom to
  /// top, at least one, all > 0; throws training_error otherwise): all parameters zero.
  RbmStack(std::size_t input_size, std::span<const std::size_t> hidden);

  [[nodiscard]] std::size_t input_size() const noexcept { return bottom_.visible(); }
  [[nodiscard]] std::size_t layer_count() const noexcept { return bottom_.hidden() == 0 ? 0 : 1 + upper_.size(); }
  /// Hidden units of layer l (l < layer_count()).
  [[nodiscard]] std::size_t hidden_size(std::size_t l) const noexcept {
    DEEPSIG_ASSERT(l < layer_count());
    return l == 0 ? bottom_.hidden() : upper_[l - 1].hidden();
  }
  /// Bits of the code: the top layer's size.
  [[nodiscard]] std::size_t top_size() const noexcept { return upper_.empty() ? bottom_.hidden() : upper_.back().hidden(); }

  /// Layer 0, the Gaussian RBM.
  [[nodiscard]] const GaussianRbm& bottom() const noexcept { return bottom_; }
  [[nodiscard]] GaussianRbm& bottom() noexcept { return bottom_; }
  /// Layer l >= 1, a binary RBM (asserted: 1 <= l < layer_count()).
  [[nodiscard]] const BernoulliRbm& upper(std::size_t l) const noexcept {
    DEEPSIG_ASSERT(l >= 1 && l < layer_count());
    return upper_[l - 1];
  }
  [[nodiscard]] BernoulliRbm& upper(std::size_t l) noexcept {
    DEEPSIG_ASSERT(l >= 1 && l < layer_count());
    return upper_[l - 1];
  }

  /// Greedy layer-wise training on `data` (rows x input_size(), already standardized).
  /// Every layer is initialized from `rng` before it is trained. Transactional: the layers are
  /// trained in a copy of the stack that replaces it only when every layer finished. If the
  /// callback returns false (report.stopped is true) or training throws, the stack is left
  /// exactly as it was (never new lower layers under old upper ones); `rng` has advanced either
  /// way. `channel` and `name` label the epochs and error messages. Throws training_error
  /// (shape, divergence: "channel 'torso' layer 2 (bernoulli 128-64) diverged in epoch 7: ...").
  /// Allocates the copy of the stack, and the inputs of the upper layers (rows x hidden floats)
  /// where options.layer_cache_bytes allows; above it they are recomputed per mini-batch.
  StackTrainReport train(MatrixView<const float> data, const StackTrainOptions& options, Rng& rng,
                         std::size_t channel = 0, std::string_view name = "stack",
                         const ProgressCallback& progress = {});
  /// The same reading the rows from `data` a mini-batch or a chunk at a time
  /// (learn/row_source.hpp). With layer_cache_bytes = 0 the memory is O(batch x widest layer)
  /// whatever data.rows() is. Same rows, same bits as the MatrixView overload.
  StackTrainReport train(RowSource& data, const StackTrainOptions& options, Rng& rng, std::size_t channel = 0,
                         std::string_view name = "stack", const ProgressCallback& progress = {});

  /// out = top-layer probabilities of every input row (input: n x input_size(), out: n x top_size();
  /// shape_error otherwise), mean-field through the layers. Uses `work` (resized on first use,
  /// then reused).
  void top_probabilities(MatrixView<const float> input, MatrixView<float> out, StackWorkspace& work) const;

  friend bool operator==(const RbmStack&, const RbmStack&) = default;

  /// Rows per chunk when train() computes a cached layer input.
  static constexpr std::size_t kCacheChunk = 4096;

 private:
  StackTrainReport train_in_place(RowSource& data, const StackTrainOptions& options, Rng& rng,
                                  std::size_t channel, std::string_view name, const ProgressCallback& progress);

  GaussianRbm bottom_;
  std::vector<BernoulliRbm> upper_;
};

/// The stack of one channel with compile-time hidden sizes `Layers` (the paper's: PaperLayers).
template <LayerSizeList Layers>
class EncoderStack : public RbmStack {
 public:
  static constexpr std::size_t kLayers = Layers::count;
  static constexpr std::size_t kTopBits = Layers::top;

  EncoderStack() = default;
  /// An untrained stack for inputs of `input_size` values: all parameters zero.
  explicit EncoderStack(std::size_t input_size) : RbmStack(input_size, std::span<const std::size_t>(Layers::values)) {}

  friend bool operator==(const EncoderStack&, const EncoderStack&) = default;
};

// ---- implementation ---------------------------------------------------------------------

inline RbmStack::RbmStack(std::size_t input_size, std::span<const std::size_t> hidden) {
  if (hidden.empty()) throw training_error("a stack needs at least one layer");
  for (const std::size_t h : hidden)
    if (h == 0) throw training_error("every layer needs at least one hidden unit");
  bottom_ = GaussianRbm(input_size, hidden[0]);
  for (std::size_t l = 1; l < hidden.size(); ++l) upper_.emplace_back(hidden[l - 1], hidden[l]);
}

inline StackTrainReport RbmStack::train(MatrixView<const float> data, const StackTrainOptions& options, Rng& rng,
                                        std::size_t channel, std::string_view name, const ProgressCallback& progress) {
  MatrixRowSource source(data);
  return train(source, options, rng, channel, name, progress);
}

inline StackTrainReport RbmStack::train(RowSource& data, const StackTrainOptions& options, Rng& rng,
                                        std::size_t channel, std::string_view name, const ProgressCallback& progress) {
  if (data.cols() != input_size()) {
    throw training_error(std::string(name) + ": training data has " + std::to_string(data.cols()) +
                         " columns, the stack expects " + std::to_string(input_size()));
  }
  RbmStack next = *this;
  StackTrainReport report = next.train_in_place(data, options, rng, channel, name, progress);
  if (!report.stopped) *this = std::move(next);
  return report;
}

namespace detail {

// The rows of `below` put through one trained layer: out = P(h | row). What an upper layer
// trains on when its input is not cached. Buffers grow to the largest request and are reused.
template <class R>
class PropagatedRowSource final : public RowSource {
 public:
  // `threads`: GEMM threads for read() (chunks), not for gather() (mini-batches are too small).
  PropagatedRowSource(RowSource& below, const R& layer, unsigned threads = 1)
      : below_(below), layer_(layer), threads_(threads) {}
  [[nodiscard]] std::size_t rows() const noexcept override { return below_.rows(); }
  [[nodiscard]] std::size_t cols() const noexcept override { return layer_.hidden(); }
  void gather(std::span<const std::uint32_t> rows, MatrixView<float> out) override {
    below_.gather(rows, input(rows.size()));
    layer_.hidden_probabilities(input(rows.size()), out);
  }
  void read(std::size_t first, MatrixView<float> out) override {
    below_.read(first, input(out.rows()));
    layer_.hidden_probabilities(input(out.rows()), out, threads_);
  }

 private:
  MatrixView<float> input(std::size_t n) {
    if (buf_.rows() < n) buf_.resize(n, below_.cols());
    return buf_.view().rows_range(0, n);
  }
  RowSource& below_;
  const R& layer_;
  unsigned threads_;
  Matrix<float> buf_;
};

}  // namespace detail

inline StackTrainReport RbmStack::train_in_place(RowSource& data, const StackTrainOptions& options, Rng& rng,
                                                 std::size_t channel, std::string_view name,
                                                 const ProgressCallback& progress) {
  StackTrainReport report;
  auto wrapped = [&](const EpochStats& s) {
    report.epochs.push_back(s);
    if (progress && !progress(s)) {
      report.stopped = true;
      return false;
    }
    return true;
  };
  auto label = [&](std::size_t l, std::string_view units, std::size_t v, std::size_t h) {
    return std::string(name) + " layer " + std::to_string(l) + " (" + std::string(units) + " " +
           std::to_string(v) + "-" + std::to_string(h) + ")";
  };

  std::string where = label(0, GaussianUnits::name, bottom_.visible(), bottom_.hidden());
  bottom_.initialize(rng, options.gaussian.init_stddev);
  (void)bottom_.train(data, options.gaussian, rng, {where, channel, 0}, wrapped);
  if (report.stopped) return report;

  // Each layer's probabilities are the next layer's data: cached as a matrix when it fits the
  // budget (computed chunk by chunk from the source below), else recomputed per mini-batch
  // through a chain of PropagatedRowSources. Both give the same bits: every row's product is
  // the same whatever rows share its GEMM (math/gemm.hpp: fixed summation order per element).
  const std::size_t n = data.rows();
  std::vector<std::unique_ptr<RowSource>> chain;  // sources above `data`, bottom to top
  Matrix<float> cache;                            // the cached input of the current layer, if any
  RowSource* below = &data;
  auto next_input = [&](const auto& layer, unsigned threads) {
    const std::size_t width = layer.hidden();
    const bool fits = width != 0 && n <= options.layer_cache_bytes / sizeof(float) / width;
    auto through = std::make_unique<detail::PropagatedRowSource<std::decay_t<decltype(layer)>>>(*below, layer, threads);
    if (!fits) {
      chain.push_back(std::move(through));
      below = chain.back().get();
      return;
    }
    Matrix<float> next(n, width);
    for (std::size_t first = 0; first < n; first += kCacheChunk) {
      const std::size_t count = (std::min)(kCacheChunk, n - first);
      through->read(first, next.view().rows_range(first, count));
    }
    through.reset();
    chain.clear();  // everything below the new cache is no longer read
    cache = std::move(next);
    chain.push_back(std::make_unique<MatrixRowSource>(cache.view()));
    below = chain.back().get();
  };
  next_input(bottom_, options.gaussian.threads);
  for (std::size_t l = 1; l < layer_count(); ++l) {
    BernoulliRbm& r = upper_[l - 1];
    where = label(l, BernoulliUnits::name, r.visible(), r.hidden());
    r.initialize(rng, options.bernoulli.init_stddev);
    (void)r.train(*below, options.bernoulli, rng, {where, channel, l}, wrapped);
    if (report.stopped) return report;
    if (l + 1 < layer_count()) next_input(r, options.bernoulli.threads);
  }
  return report;
}

inline void RbmStack::top_probabilities(MatrixView<const float> input, MatrixView<float> out,
                                        StackWorkspace& work) const {
  if (input.cols() != input_size() || out.cols() != top_size() || out.rows() != input.rows()) {
    throw shape_error("RbmStack::top_probabilities: input " + std::to_string(input.rows()) + " x " +
                      std::to_string(input.cols()) + " and output " + std::to_string(out.rows()) + " x " +
                      std::to_string(out.cols()) + ", expected n x " + std::to_string(input_size()) + " and n x " +
                      std::to_string(top_size()));
  }
  const std::size_t n = input.rows();
  const std::size_t layers = layer_count();
  if (layers == 1) {
    bottom_.hidden_probabilities(input, out);
    return;
  }
  work.layers.resize(layers - 1);
  for (std::size_t l = 0; l + 1 < layers; ++l) {
    Matrix<float>& m = work.layers[l];
    if (m.rows() < n || m.cols() != hidden_size(l)) m.resize(n, hidden_size(l));
  }
  bottom_.hidden_probabilities(input, work.layers[0].view().rows_range(0, n));
  for (std::size_t l = 1; l < layers; ++l) {
    const MatrixView<const float> in = work.layers[l - 1].view().rows_range(0, n);
    const MatrixView<float> dst = l + 1 < layers ? work.layers[l].view().rows_range(0, n) : out;
    upper_[l - 1].hidden_probabilities(in, dst);
  }
}

DEEPSIG_END_NAMESPACE
