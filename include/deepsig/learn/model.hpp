// deepsig: a trained deep-signature model as run-time data (model files, format versions 2-4).
//
// `MultiChannelEncoder<Layout, Frames, Layers>` (learn/encoder.hpp) fixes its shape at compile
// time, which is what an engine wants. A program that loads whatever model a user trained (the
// `deepsig` command: any layout, feature kind, frame count and layer sizes) needs the same thing
// with run-time shapes: `Model`. It holds everything needed to go from a clip to signatures:
//   * the layout (motion/layout_spec.hpp: channels by DOF and joint names, segmentation weights),
//   * the feature spec (features/features.hpp: angles or positions, frames per segment),
//   * per channel a Standardizer and an RbmStack (Gaussian bottom, binary layers above; the
//     paper's 200-128-64-32, section 3.3 and 4.1), trained greedily with CD-1.
// Signatures are `words_per_signature()` uint32 words per segment with the bit order of
// Signature<C, B>::words(): channel c's bit j is signature bit c * B + j, bit i sits in word
// i / 32 at position i % 32 (index/database.hpp stores them that way).
//
// Encoding is deterministic (mean-field up the stack, top layer thresholded at 0.5, see
// learn/stack.hpp) and keeps every layer's W packed for the GEMM kernel from training or loading
// on, so encoding one segment at a time costs no repacking.
//
// Model files, version 2 (version 1 files hold MultiChannelEncoder models without a layout
// description; learn/model_io.hpp reads them). Version 3 has exactly the fields of version 2:
// it is the version MultiChannelEncoder writes (learn/model_io.hpp), from its compile-time
// layout with angles features, so that its files record which DOFs they were trained on. All
// versions load here; a Model keeps the version it was loaded from and re-serializes to the same
// bytes; a model without sections writes version 2, a trained one version 4 (below). The
// fingerprint databases record covers only version 2's fields, so it is the same in every
// version. The fields identify the inputs completely: per channel the DOFs by bone name and kind
// in feature order (a reordered list is a different model), the joints of positions features,
// the feature kind and the frames per segment; model_fingerprint covers all of them. All fields
// little-endian, fixed width:
//   bytes 8 "DSIGMODL", u32 version (2, 3 or 4), u64 file size, u32 CRC-32 of every later byte, u32 flags (0)
//   layout   string name; u32 C; per channel: string name, u32 D, D x (string bone, u8 kind
//            0..5 = tx ty tz rx ry rz), D x f32 velocity weight, u32 J, J x string joint
//   features u8 kind (1 angles, 2 positions), u32 frames
//   layers   u32 L, L x u32 hidden sizes (the top one is the bits per channel)
//   options  as version 1 (two RbmTrainOptions, u64 seed, u32 channel threads), then the
//            fine-tuning options (u32 epochs, u32 batch size, f32 learning rate, momentum,
//            weight decay, code noise) and u8 trained (0 or 1)
//   per channel u32 n (= frames x width), n x f32 means, n x f32 deviations, then per layer
//            u32 unit tag, u32 visible, u32 hidden, weights (row-major), visible and hidden biases
// Version 4 (what a trained Model writes) is version 2's fields followed by sections:
//   u32 S (at most 16), S x { 4-byte tag, u64 payload size, payload }, each tag at most once:
//   "KSET"  string: the kernel set training ran with (math/cpu.hpp)
//   "SIZE"  u32 N (2), N strings: the layout's size_joints (motion/layout_spec.hpp), when it has them
//   "TRBM"  the denoiser (learn/denoiser.hpp): u32 channels, u32 bits per channel, u32 hidden,
//           options (u32 epochs, u32 batch size, f32 learning rate, f32 initial and final
//           momentum, u32 switch epoch, f32 weight decay, f32 init stddev, f32 corrupt fraction,
//           u64 seed), u8 trained, then the RBM as a layer above (tag, sizes, weights, biases)
// A tag this build does not know is an error (a newer file), not skipped.
// (strings are u32 length + bytes, at most 255). The loader checks the size and checksum first,
// every count against the bytes left before allocating, the shapes against each other, and
// every float for finiteness; anything wrong throws format_error (fuzz/fuzz_model.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/features/features.hpp"
#include "deepsig/learn/denoiser.hpp"
#include "deepsig/learn/encoder.hpp"
#include "deepsig/learn/finetune.hpp"
#include "deepsig/learn/model_io.hpp"
#include "deepsig/learn/stack.hpp"
#include "deepsig/learn/standardize.hpp"
#include "deepsig/math/gemm.hpp"
#include "deepsig/math/matrix.hpp"
#include "deepsig/motion/layout_spec.hpp"

DEEPSIG_BEGIN_NAMESPACE

inline constexpr std::uint32_t kModelFormatVersion2 = 2;
/// Version 2's fields followed by sections: the kernel set training ran with, the denoiser.
inline constexpr std::uint32_t kModelFormatVersion4 = 4;

/// Buffers for Model::encode, reusable across calls (sized on first use).
struct ModelWorkspace {
  Matrix<float> standardized;
  std::vector<Matrix<float>> layers;
};

class Model {
 public:
  /// An empty model (no channels).
  Model() = default;
  /// An untrained model: identity standardization, zero weights. Throws deepsig::error for an
  /// invalid layout, no layers, a zero layer size, or a layout without joints for positions.
  Model(LayoutSpec layout, FeatureSpec features, std::vector<std::size_t> layers);

  [[nodiscard]] const LayoutSpec& layout() const noexcept { return layout_; }
  [[nodiscard]] const FeatureSpec& features() const noexcept { return features_; }
  [[nodiscard]] const std::vector<std::size_t>& layers() const noexcept { return layers_; }
  [[nodiscard]] std::size_t channels() const noexcept { return stacks_.size(); }
  [[nodiscard]] std::size_t bits_per_channel() const noexcept { return layers_.empty() ? 0 : layers_.back(); }
  [[nodiscard]] std::size_t signature_bits() const noexcept { return channels() * bits_per_channel(); }
  [[nodiscard]] std::size_t words_per_signature() const noexcept { return (signature_bits() + 31) / 32; }
  /// Inputs of channel c: frames x channel width.
  [[nodiscard]] std::size_t input_size(std::size_t c) const noexcept { return stacks_[c].input_size(); }
  [[nodiscard]] std::vector<std::size_t> input_sizes() const;
  /// "200-128-64-32".
  [[nodiscard]] std::string layers_string() const;

  [[nodiscard]] const Standardizer& standardizer(std::size_t c) const noexcept { return standardizers_[c]; }
  [[nodiscard]] const RbmStack& stack(std::size_t c) const noexcept { return stacks_[c]; }
  [[nodiscard]] const EncoderTrainOptions& options() const noexcept { return options_; }
  /// True once train() completed (or a trained model was loaded).
  [[nodiscard]] bool trained() const noexcept { return trained_; }
  /// The kernel set (math/cpu.hpp: "baseline", "avx2" or "avx512") train() ran with; models
  /// trained under different sets may differ in their last bits. Empty when unknown (a model
  /// loaded from a version 2 or 3 file, or never trained). Recorded in the file (version 4).
  [[nodiscard]] const std::string& training_kernel_set() const noexcept { return training_kernel_set_; }
  /// Sets the record (for loading and tests); at most 255 bytes (deepsig::error).
  void set_training_kernel_set(std::string name);
  /// Sets the layout's size_joints (for the model reader: a version 4 file keeps them in a
  /// section after the encoder). Throws deepsig::error if the layout would be invalid.
  void set_size_joints(std::vector<std::string> joints);
  /// The top RBM that fills in a missing channel (learn/denoiser.hpp), or an empty one.
  [[nodiscard]] const SignatureDenoiser& denoiser() const noexcept { return denoiser_; }
  [[nodiscard]] bool has_denoiser() const noexcept { return !denoiser_.empty(); }
  /// Attaches a denoiser for this model's signatures (its channels and bits must match:
  /// shape_error); an empty one removes it. train() removes it too (new codes, old denoiser).
  void set_denoiser(SignatureDenoiser d);

  /// Fits each channel's standardizer and trains its stack, as MultiChannelEncoder::train
  /// (same seeds per channel, same determinism, same callback contract), then, when
  /// options.finetune.epochs > 0, fine-tunes each stack as an autoencoder (learn/finetune.hpp;
  /// its epochs reach the callback as layer layers().size()). Transactional: training runs on
  /// copies that replace the model's parameters, options() and trained() only when every
  /// channel finished pre-training and fine-tuning. When the callback stops training
  /// (report.stopped) or training throws, the model is left exactly as it was (its file bytes
  /// do not change).
  EncoderTrainReport train(std::span<const MatrixView<const float>> data, const EncoderTrainOptions& options,
                           const ProgressCallback& progress = {});
  /// The same reading each channel's rows from its own source (learn/row_source.hpp), a
  /// mini-batch or a chunk at a time: data[c] gives channel c's rows (input_size(c) wide, the
  /// same row count for every channel), and no copy of the data is made. The standardizer is
  /// fit in two passes over the source, the Gaussian layer standardizes each batch as it reads
  /// it, and the upper layers' inputs are cached within options.layers.layer_cache_bytes per
  /// channel, else recomputed per batch. Same rows, same model bits as the MatrixView overload.
  /// With options.threads > 1 channels train in parallel: the sources must be distinct objects.
  EncoderTrainReport train(std::span<RowSource* const> data, const EncoderTrainOptions& options,
                           const ProgressCallback& progress = {});

  /// Signatures of n segments: inputs[c] is n x input_size(c) (throws shape_error, a
  /// deepsig::error, on any shape mismatch, in every build, before anything is written), out has
  /// n * words_per_signature() words. Deterministic,
  /// no random numbers; uses `work`'s buffers (no allocation once they are sized).
  void encode(std::span<const MatrixView<const float>> inputs, std::span<std::uint32_t> out, ModelWorkspace& work) const;
  void encode(std::span<const MatrixView<const float>> inputs, std::span<std::uint32_t> out) const;

  /// Replaces channel c's parameters (for loading). Shapes must match (deepsig::error).
  void set_channel(std::size_t c, Standardizer st, RbmStack stack);
  void set_options(const EncoderTrainOptions& o) { options_ = o; }
  void set_trained(bool t) noexcept { trained_ = t; }
  /// The file format version serialize_model writes when the model has no sections (no
  /// training kernel set recorded, no denoiser): 2, or the version it was loaded from (2 or 3).
  /// With sections it writes version 4. Not compared by ==.
  [[nodiscard]] std::uint32_t format_version() const noexcept { return format_version_; }
  /// 2, 3 or 4 (deepsig::error otherwise).
  void set_format_version(std::uint32_t v);

  /// Same layout, features, layers, options, parameters and denoiser (not the kernel-set
  /// record, which says how the parameters were computed, not what they are).
  friend bool operator==(const Model& a, const Model& b) {
    return a.layout_ == b.layout_ && a.features_ == b.features_ && a.layers_ == b.layers_ &&
           a.options_ == b.options_ && a.standardizers_ == b.standardizers_ && a.stacks_ == b.stacks_ &&
           a.denoiser_ == b.denoiser_;
  }

  /// Rows encoded per chunk.
  static constexpr std::size_t kEncodeChunk = 256;

 private:
  void repack();

  LayoutSpec layout_;
  FeatureSpec features_;
  std::vector<std::size_t> layers_;
  std::vector<Standardizer> standardizers_;
  std::vector<RbmStack> stacks_;
  EncoderTrainOptions options_;
  bool trained_ = false;
  std::uint32_t format_version_ = 2;
  std::string training_kernel_set_;
  SignatureDenoiser denoiser_;
  // packed_[c][l]: W of layer l of channel c, packed for gemm_nn (kept in step with stacks_).
  std::vector<std::vector<PackedMatrix<float>>> packed_;
};

/// A model for a compile-time layout: make_layout_spec<L>() with the given features and layers.
template <SkeletonLayout L>
[[nodiscard]] Model make_model(FeatureSpec features, std::vector<std::size_t> layers = {200, 128, 64, 32}) {
  return Model(make_layout_spec<L>(), features, std::move(layers));
}

/// The format version serialize_model and save_model write for `m`: 4 when it has sections (a
/// training kernel set, a denoiser, size joints) or was loaded from a version-4 file, otherwise
/// m.format_version() (2 unless loaded from a version-3 file). For a model read from a file,
/// that file's version.
[[nodiscard]] std::uint32_t model_file_version(const Model& m) noexcept;
/// The file bytes of `m`, in model_file_version(m). Allocates the whole file.
[[nodiscard]] std::string serialize_model(const Model& m);
/// Parses model bytes of format version 2, 3 or 4. `file` names the source in messages. Throws
/// format_error for anything but a complete, intact, consistent model; a version-1 file gets a
/// message saying it lacks a layout description.
[[nodiscard]] Model parse_model_bytes(std::string_view bytes, const std::string& file = "<memory>");
/// Writes `m` atomically (temporary file, flush, rename). Throws io_error.
void save_model(const Model& m, const std::filesystem::path& path);
/// Reads a model file of format version 2, 3 or 4. Throws io_error or format_error.
[[nodiscard]] Model read_model(const std::filesystem::path& path);
/// Identifies the encoder (databases record it so that a query with another model is refused):
/// the CRC-32 of the file's bytes from the flags to the last channel's parameters, which is the
/// header CRC of a version 2 or 3 file. The sections of version 4 are outside it, so attaching a
/// denoiser or recording the kernel set keeps every database built with the model valid.
[[nodiscard]] std::uint32_t model_fingerprint(const Model& m);

DEEPSIG_END_NAMESPACE

#include "deepsig/learn/detail/model_impl.hpp"
