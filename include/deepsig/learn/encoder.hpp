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
#include <type_traits>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/index/signature.hpp"
#include "deepsig/learn/finetune.hpp"
#include "deepsig/learn/rbm.hpp"
#include "deepsig/learn/stack.hpp"
#include "deepsig/learn/standardize.hpp"
#include "deepsig/math/matrix.hpp"
#include "deepsig/math/random.hpp"
#include "deepsig/motion/cmu_layout.hpp"
#include "deepsig/motion/layout.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Training settings of a whole encoder.
struct EncoderTrainOptions {
  StackTrainOptions layers;   ///< per-layer RBM settings (Gaussian bottom, binary above)
  std::uint64_t seed = 1;     ///< channel c uses Rng(derive_seed(seed, c))
  unsigned threads = 1;       ///< channels trained in parallel (at most one thread per channel)
  /// Autoencoder fine-tuning after pre-training (learn/finetune.hpp). Off by default (the
  /// paper's recipe). Applied by Model::train and stored in version-2 model files;
  /// MultiChannelEncoder (version-1 files) ignores it.
  FinetuneOptions finetune;
  friend bool operator==(const EncoderTrainOptions&, const EncoderTrainOptions&) = default;
};

/// What train() reports.
struct EncoderTrainReport {
  std::vector<EpochStats> epochs;  ///< every epoch of every layer of every channel, channel-major
  bool stopped = false;            ///< the progress callback asked to stop
};

/// Buffers for encode(), reusable across calls so that encoding small batches (or one segment at
/// a time) does not allocate. Sized on first use.
struct EncoderWorkspace {
  Matrix<float> standardized;  ///< kEncodeChunk x (largest channel input)
  Matrix<float> top;           ///< kEncodeChunk x bits per channel
  StackWorkspace stack;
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
  /// every channel at the end of its current epoch. Transactional: every channel is trained in
  /// a copy, and the encoder (parameters, options(), trained()) changes only when all of them
  /// finished; when the callback stops training (report.stopped) or training throws, the
  /// encoder is left exactly as it was. Allocates a copy of the parameters and, within
  /// options.layers.layer_cache_bytes, the upper layers' inputs; the data is not copied.
  EncoderTrainReport train(const ChannelInputs& data, const EncoderTrainOptions& options,
                           const ProgressCallback& progress = {});
  /// One row source per channel (learn/row_source.hpp), each input_size(c) wide with the same
  /// row count.
  using ChannelSources = std::array<RowSource*, kChannels>;
  /// The same reading each channel's rows from its source a mini-batch or a chunk at a time:
  /// no copy of the data (see Model::train). Same rows, same bits. With options.threads > 1
  /// the sources must be distinct objects (training_error otherwise).
  EncoderTrainReport train(const ChannelSources& data, const EncoderTrainOptions& options,
                           const ProgressCallback& progress = {});

  /// Signatures of many segments: out[r] for row r of every channel view. Shapes are checked in
  /// every build (inputs[c] must be n x input_size(c) with n = out.size(), else shape_error,
  /// before anything is written). Works in chunks of kEncodeChunk rows with buffers allocated
  /// once per call; no random numbers (see stack.hpp on determinism).
  void encode(const ChannelInputs& inputs, std::span<SignatureType> out) const;
  /// The same with caller-owned buffers: no allocation once `work` has been used for this
  /// encoder type.
  void encode(const ChannelInputs& inputs, std::span<SignatureType> out, EncoderWorkspace& work) const;
  /// The signature of one segment (one span per channel, input_size(c) values each, else
  /// shape_error).
  [[nodiscard]] SignatureType encode_one(const std::array<std::span<const float>, kChannels>& segment) const;
  [[nodiscard]] SignatureType encode_one(const std::array<std::span<const float>, kChannels>& segment,
                                         EncoderWorkspace& work) const;

  [[nodiscard]] const Standardizer& standardizer(std::size_t c) const noexcept { return standardizers_[c]; }
  [[nodiscard]] Standardizer& standardizer(std::size_t c) noexcept { return standardizers_[c]; }
  [[nodiscard]] const Stack& stack(std::size_t c) const noexcept { return stacks_[c]; }
  [[nodiscard]] Stack& stack(std::size_t c) noexcept { return stacks_[c]; }
  /// The options of the last train() (or of the loaded model).
  [[nodiscard]] const EncoderTrainOptions& options() const noexcept { return options_; }
  void set_options(const EncoderTrainOptions& o) { options_ = o; }
  /// True once train() completed, or for a loaded model that was trained (version-1 files,
  /// which do not say, count as trained).
  [[nodiscard]] bool trained() const noexcept { return trained_; }
  void set_trained(bool t) noexcept { trained_ = t; }
  /// The model file format version serialize_model() writes for this encoder: the current one
  /// (kModelFormatVersion3, learn/model_io.hpp) unless the encoder was loaded from an older file,
  /// whose version it keeps so that a loaded file re-serializes to the same bytes.
  [[nodiscard]] std::uint32_t format_version() const noexcept { return format_version_; }
  void set_format_version(std::uint32_t v) noexcept { format_version_ = v; }

  /// Rows encoded per chunk in encode(): large enough for efficient GEMMs, small enough that
  /// the buffers stay in L2 (256 x (750 + 200 + 128 + 64 + 32) floats = 1.2 MB for the torso).
  static constexpr std::size_t kEncodeChunk = 256;

  /// Same parameters and options (trained() and format_version() are not compared).
  friend bool operator==(const MultiChannelEncoder& a, const MultiChannelEncoder& b) {
    return a.standardizers_ == b.standardizers_ && a.stacks_ == b.stacks_ && a.options_ == b.options_;
  }

 private:
  std::array<Standardizer, kChannels> standardizers_;
  std::array<Stack, kChannels> stacks_;
  EncoderTrainOptions options_;
  bool trained_ = false;
  std::uint32_t format_version_ = 3;  // kModelFormatVersion3 (learn/model_io.hpp)
};

/// The paper's encoder: the CMU layout's five channels, 50 frames, layers 200-128-64-32,
/// Signature160 (sections 3.4 and 4.1).
using PaperEncoder = MultiChannelEncoder<CmuLayout>;
static_assert(std::is_same_v<PaperEncoder::SignatureType, Signature160>);

DEEPSIG_END_NAMESPACE

#include "deepsig/learn/detail/encoder_impl.hpp"
