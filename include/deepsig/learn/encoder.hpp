// deepsig: the multi-channel deep autoencoder that turns motion segments into deep signatures
// (Wang & Neff 2015, section 3.4 and Figure 3).
//
// A segment of `Frames` frames is split into the channels of a compile-time `Layout` (see
// motion/layout.hpp; the paper's is CmuLayout: left arm 7, right arm 7, left leg 4, right leg 4,
// torso 15 DOFs). Each channel's values are unfolded along time into one row vector (temporal
// unfolding: frame 0's channel DOFs, then frame 1's, ...), so channel c has
// input_size(c) = Frames * channel_size<Layout>(c) inputs. Every channel has its own
// Standardizer and its own EncoderStack<Layers>; the top layers' bits are concatenated into a
// Signature<channels, Layers::top> (the paper: 5 x 32 = 160 bits).
//
// Input data: one MatrixView<const float> per channel, all with one row per segment, in the same
// segment order. How segments are cut, subsampled to `Frames` and relocated (section 3.4) is the
// caller's business; this class only learns and encodes.
//
// Reproducibility: channel c is trained with Rng(derive_seed(seed, c)), so the model is the same
// whether channels are trained one after the other or in parallel (`threads`), and the same for
// any GEMM thread count. Same seed, same data, same options, same build: bit-identical model bytes.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/index/signature.hpp"
#include "deepsig/learn/rbm.hpp"
#include "deepsig/learn/stack.hpp"
#include "deepsig/learn/standardize.hpp"
#include "deepsig/math/matrix.hpp"
#include "deepsig/math/random.hpp"
#include "deepsig/motion/layout.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Training settings of a whole encoder.
struct EncoderTrainOptions {
  StackTrainOptions layers;   ///< per-layer RBM settings (Gaussian bottom, binary above)
  std::uint64_t seed = 1;     ///< channel c uses Rng(derive_seed(seed, c))
  unsigned threads = 1;       ///< channels trained in parallel (at most one thread per channel)
  friend bool operator==(const EncoderTrainOptions&, const EncoderTrainOptions&) = default;
};

/// What train() reports.
struct EncoderTrainReport {
  std::vector<EpochStats> epochs;  ///< every epoch of every layer of every channel, channel-major
  bool stopped = false;            ///< the progress callback asked to stop
};

template <SkeletonLayout Layout, std::size_t Frames = 50, LayerSizeList Layers = PaperLayers>
class MultiChannelEncoder {
  static_assert(Frames > 0, "a segment needs at least one frame");

 public:
  using LayoutType = Layout;
  using LayersType = Layers;
  static constexpr std::size_t kChannels = kChannelCount<Layout>;
  static constexpr std::size_t kFrames = Frames;
  static constexpr std::size_t kBitsPerChannel = Layers::top;
  using SignatureType = Signature<kChannels, kBitsPerChannel>;
  using Stack = EncoderStack<Layers>;
  /// One view per channel: segments x input_size(c).
  using ChannelInputs = std::array<MatrixView<const float>, kChannels>;

  /// Number of inputs of channel c: Frames * channel_size<Layout>(c).
  [[nodiscard]] static constexpr std::size_t input_size(std::size_t c) noexcept {
    return Frames * channel_size<Layout>(c);
  }

  /// An untrained encoder (identity standardization, zero weights): every segment encodes to 0.
  MultiChannelEncoder();

  /// Fits each channel's standardizer and trains its stack (section 3.3: greedy CD-1).
  /// Throws training_error if a channel's view has the wrong width, the channels disagree on the
  /// number of segments, there are no segments, or training diverges (the message names the
  /// channel and layer). The progress callback may be called from several threads when
  /// options.threads > 1, but never concurrently (calls are serialized); returning false stops
  /// every channel at the end of its current epoch. Allocates a standardized copy of each channel.
  EncoderTrainReport train(const ChannelInputs& data, const EncoderTrainOptions& options,
                           const ProgressCallback& progress = {});

  /// Signatures of many segments: out[r] for row r of every channel view. Shapes asserted
  /// (inputs[c] is n x input_size(c), out.size() == n). Works in chunks of kEncodeChunk rows with
  /// buffers allocated once per call; no random numbers (see stack.hpp on determinism).
  void encode(const ChannelInputs& inputs, std::span<SignatureType> out) const;
  /// The signature of one segment (one span per channel, input_size(c) values each).
  [[nodiscard]] SignatureType encode_one(const std::array<std::span<const float>, kChannels>& segment) const;

  [[nodiscard]] const Standardizer& standardizer(std::size_t c) const noexcept { return standardizers_[c]; }
  [[nodiscard]] Standardizer& standardizer(std::size_t c) noexcept { return standardizers_[c]; }
  [[nodiscard]] const Stack& stack(std::size_t c) const noexcept { return stacks_[c]; }
  [[nodiscard]] Stack& stack(std::size_t c) noexcept { return stacks_[c]; }
  /// The options of the last train() (or of the loaded model).
  [[nodiscard]] const EncoderTrainOptions& options() const noexcept { return options_; }
  void set_options(const EncoderTrainOptions& o) { options_ = o; }

  /// Rows encoded per chunk in encode(): large enough for efficient GEMMs, small enough that
  /// the buffers stay in L2 (256 x (750 + 200 + 128 + 64 + 32) floats = 1.2 MB for the torso).
  static constexpr std::size_t kEncodeChunk = 256;

  friend bool operator==(const MultiChannelEncoder&, const MultiChannelEncoder&) = default;

 private:
  std::array<Standardizer, kChannels> standardizers_;
  std::array<Stack, kChannels> stacks_;
  EncoderTrainOptions options_;
};

/// The paper's encoder for the CMU skeleton lives in motion/cmu_layout.hpp's terms:
/// MultiChannelEncoder<CmuLayout> (50 frames, 200-128-64-32, Signature160).

// ---- implementation ---------------------------------------------------------------------

template <SkeletonLayout Layout, std::size_t Frames, LayerSizeList Layers>
MultiChannelEncoder<Layout, Frames, Layers>::MultiChannelEncoder() {
  for (std::size_t c = 0; c < kChannels; ++c) {
    standardizers_[c] = Standardizer(input_size(c));
    stacks_[c] = Stack(input_size(c));
  }
}

template <SkeletonLayout Layout, std::size_t Frames, LayerSizeList Layers>
EncoderTrainReport MultiChannelEncoder<Layout, Frames, Layers>::train(const ChannelInputs& data,
                                                                      const EncoderTrainOptions& options,
                                                                      const ProgressCallback& progress) {
  const std::size_t n = data[0].rows();
  if (n == 0) throw training_error("encoder: no training segments");
  for (std::size_t c = 0; c < kChannels; ++c) {
    const std::string name(Layout::channels[c].name);
    if (data[c].cols() != input_size(c)) {
      throw training_error("channel '" + name + "': training data has " + std::to_string(data[c].cols()) +
                           " columns, expected " + std::to_string(input_size(c)) + " (" +
                           std::to_string(Frames) + " frames x " + std::to_string(channel_size<Layout>(c)) +
                           " DOFs)");
    }
    if (data[c].rows() != n) {
      throw training_error("channel '" + name + "': " + std::to_string(data[c].rows()) +
                           " segments, channel '" + std::string(Layout::channels[0].name) + "' has " +
                           std::to_string(n));
    }
  }

  std::array<StackTrainReport, kChannels> reports;
  std::array<std::exception_ptr, kChannels> errors{};
  std::mutex callback_mutex;
  std::atomic<bool> stop{false};
  auto serialized = [&](const EpochStats& s) {
    std::lock_guard<std::mutex> lock(callback_mutex);
    if (stop.load()) return false;
    if (progress && !progress(s)) {
      stop.store(true);
      return false;
    }
    return true;
  };
  auto train_channel = [&](std::size_t c) {
    try {
      if (stop.load()) {
        reports[c].stopped = true;
        return;
      }
      Matrix<float> standardized(n, input_size(c));
      standardizers_[c].fit(data[c]);
      standardizers_[c].apply(data[c], standardized.view());
      Rng rng(derive_seed(options.seed, c));
      const std::string name = "channel '" + std::string(Layout::channels[c].name) + "'";
      reports[c] = stacks_[c].train(standardized.view(), options.layers, rng, c, name, serialized);
    } catch (...) {
      errors[c] = std::current_exception();
      stop.store(true);
    }
  };

  const unsigned workers = (std::min)(static_cast<unsigned>(kChannels), (std::max)(options.threads, 1u));
  if (workers <= 1) {
    for (std::size_t c = 0; c < kChannels; ++c) train_channel(c);
  } else {
    std::atomic<std::size_t> next{0};
    std::vector<std::jthread> pool;
    pool.reserve(workers);
    for (unsigned w = 0; w < workers; ++w) {
      pool.emplace_back([&] {
        for (std::size_t c = next++; c < kChannels; c = next++) train_channel(c);
      });
    }
  }  // jthreads join here
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  options_ = options;
  EncoderTrainReport report;
  for (auto& r : reports) {
    report.epochs.insert(report.epochs.end(), r.epochs.begin(), r.epochs.end());
    report.stopped = report.stopped || r.stopped;
  }
  return report;
}

template <SkeletonLayout Layout, std::size_t Frames, LayerSizeList Layers>
void MultiChannelEncoder<Layout, Frames, Layers>::encode(const ChannelInputs& inputs,
                                                         std::span<SignatureType> out) const {
  const std::size_t n = out.size();
  StackWorkspace work;
  Matrix<float> standardized;
  Matrix<float> top(kEncodeChunk, kBitsPerChannel);
  for (std::size_t c = 0; c < kChannels; ++c) {
    DEEPSIG_ASSERT(inputs[c].rows() == n && inputs[c].cols() == input_size(c));
    standardized.resize(kEncodeChunk, input_size(c));
    for (std::size_t start = 0; start < n; start += kEncodeChunk) {
      const std::size_t rows = (std::min)(kEncodeChunk, n - start);
      const MatrixView<float> x = standardized.view().rows_range(0, rows);
      const MatrixView<float> p = top.view().rows_range(0, rows);
      standardizers_[c].apply(inputs[c].rows_range(start, rows), x);
      stacks_[c].top_probabilities(x, p, work);
      for (std::size_t r = 0; r < rows; ++r) {
        typename SignatureType::ChannelCode code{};
        const auto pr = p.row(r);
        for (std::size_t j = 0; j < kBitsPerChannel; ++j) {
          if constexpr (kBitsPerChannel <= 64) {
            code |= static_cast<std::uint64_t>(pr[j] > 0.5f) << j;
          } else {
            code.set(j, pr[j] > 0.5f);
          }
        }
        out[start + r].set_channel(c, code);
      }
    }
  }
}

template <SkeletonLayout Layout, std::size_t Frames, LayerSizeList Layers>
auto MultiChannelEncoder<Layout, Frames, Layers>::encode_one(
    const std::array<std::span<const float>, kChannels>& segment) const -> SignatureType {
  ChannelInputs views;
  for (std::size_t c = 0; c < kChannels; ++c) {
    DEEPSIG_ASSERT(segment[c].size() == input_size(c));
    views[c] = MatrixView<const float>(segment[c].data(), 1, segment[c].size(), segment[c].size());
  }
  SignatureType s;
  encode(views, std::span<SignatureType>(&s, 1));
  return s;
}

DEEPSIG_END_NAMESPACE
