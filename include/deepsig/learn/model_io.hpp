// deepsig: saving and loading trained encoders (model files, format versions 3 and 1).
//
// A model file holds everything needed to encode segments again, exactly: what the inputs are
// (so loading into another configuration fails with a message instead of producing garbage),
// the training settings and seed (so the model can be reproduced), the standardization
// statistics and every layer's parameters.
//
// serialize_model / save_model write format version 3: the fields of version 2 documented in
// learn/model.hpp (the run-time Model's format), filled from the encoder's compile-time types:
// the layout as make_layout_spec<Layout>() (name; per channel its name, its DOFs by bone name and
// kind in feature order, velocity weights, joints), the features as angles x Frames (the only
// kind whose width is the channel's DOF count), the layer sizes, the options, trained(), the
// parameters. parse_model / load_model read versions 3 and 2 (a Model file of angles features
// and this layout loads into the encoder) and refuse a file whose layout, DOF list, feature kind,
// frames or layer sizes differ from the encoder's, naming both sides: for a reordered DOF list,
// "model.dsm: error: channel 'left_arm': the model's DOFs are lhumerus.rx lhumerus.ry ...,
// this encoder's layout 'cmu62' has lhumerus.ry lhumerus.rx ... (DOF 1 differs)". A version-2 or
// version-3 file is also a Model file: deepsig::read_model (and the `deepsig` command) load it.
//
// Version 1, the older encoder format, stored the layout's name and the channels' DOF counts but
// not which DOFs, nor the feature kind. It is still read: for a version-1 file the layout name,
// the channel count and each channel's DOF count, the frames, the layer sizes and the bits are
// checked, but a layout whose channels list other DOFs (or the same DOFs in another order) with
// the same counts is NOT detected. An encoder loaded from a version-1 file keeps
// format_version() 1 and re-serializes to the same version-1 bytes; call
// set_format_version(kModelFormatVersion3) before saving to upgrade the file. Version-1 layout,
// all fields little-endian with fixed widths (io/binary.hpp; never size_t, int or bool raw):
//
//   bytes   8   magic "DSIGMODL"
//   u32         format version (1)
//   u64         total file size in bytes
//   u32         CRC-32 (zlib polynomial) of every byte after this field, to the end of the file
//   u32         flags (0; reserved)
//   u32 + bytes layout name (at most 255 bytes)
//   u32 C       channel count (at most 64), then C x u32 channel DOF counts
//   u32         frames per segment
//   u32 L       layer count (at most 32), then L x u32 hidden sizes, bottom to top
//   u32         signature bits per channel (= the top layer size)
//   2 x options Gaussian-layer then binary-layer RbmTrainOptions: u32 epochs, u32 batch_size,
//               u8 has_learning_rate, f32 learning_rate, f32 momentum_initial, f32 momentum_final,
//               u32 momentum_switch_epoch, f32 weight_decay, u32 cd_k, f32 init_stddev,
//               u32 threads, u8 monitor_log_likelihood, f32 divergence_bound
//   u64         seed;  u32 channel threads
//   per channel u32 n (= frames x DOFs), n x f32 means, n x f32 standard deviations, then per
//               layer: u32 unit tag (units.hpp file_tag), u32 visible, u32 hidden,
//               visible*hidden x f32 weights (row-major), visible x f32, hidden x f32 biases
//
// Size and checksum sit in the header, so a cut-off file is reported as truncated and a damaged
// one as a checksum mismatch before any other field is trusted. The parser still treats the rest
// as hostile (a file can be crafted with a valid checksum): every count is checked against the
// remaining bytes before anything is allocated, every float parameter must be finite, and
// trailing bytes are an error. Any problem throws
// deepsig::format_error; the loader never crashes on hostile input (fuzz/fuzz_model.cpp).
//
// Writing goes through write_file_atomic (io/file.hpp): a crash leaves the old file or the new.
#pragma once

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/io/binary.hpp"
#include "deepsig/io/file.hpp"
#include "deepsig/learn/encoder.hpp"

DEEPSIG_BEGIN_NAMESPACE

inline constexpr std::string_view kModelMagic = "DSIGMODL";
/// The first model format: MultiChannelEncoder files without a layout description (read only
/// for compatibility; see the header comment).
inline constexpr std::uint32_t kModelFormatVersion = 1;
/// The format MultiChannelEncoder files are written in: version 2's fields (learn/model.hpp).
inline constexpr std::uint32_t kModelFormatVersion3 = 3;

namespace detail {
template <class T>
struct IsMultiChannelEncoder : std::false_type {};
template <SkeletonLayout L, std::size_t F, LayerSizeList Ls>
struct IsMultiChannelEncoder<MultiChannelEncoder<L, F, Ls>> : std::true_type {};
}  // namespace detail

/// A MultiChannelEncoder<...> instantiation.
template <class E>
concept ModelEncoder = detail::IsMultiChannelEncoder<E>::value;

/// The model file bytes of `encoder` in its format_version() (3 unless it was loaded from an
/// older file; see the header comment). Allocates the whole file.
template <ModelEncoder E>
[[nodiscard]] std::string serialize_model(const E& encoder);

/// Parses model bytes (format version 1, 2 or 3) into an encoder of type E. `file` names the
/// source in messages. Throws format_error for anything but a complete, intact model of exactly
/// E's shape and inputs, e.g. "model.dsm: error: model has layers 200-128-64-32 for layout
/// 'cmu62' (7,7,4,4,15 DOFs x 50 frames), this encoder expects 100-32 for layout 'cmu62'
/// (7,7,4,4,15 DOFs x 50 frames)", or for a version-2/3 file whose DOF list differs, a message
/// naming both DOF lists (see the header comment).
template <ModelEncoder E>
[[nodiscard]] E parse_model(std::string_view bytes, const std::string& file = "<memory>");

/// Writes the model atomically. Throws io_error if the file cannot be written.
template <ModelEncoder E>
void save_model(const E& encoder, const std::filesystem::path& path);

/// Reads and parses a model file. Throws io_error (cannot read) or format_error (see parse_model).
template <ModelEncoder E>
[[nodiscard]] E load_model(const std::filesystem::path& path);

/// "200-128-64-32 for layout 'cmu62' (7,7,4,4,15 DOFs x 50 frames)": the shape of E as the
/// mismatch messages print it.
template <ModelEncoder E>
[[nodiscard]] std::string describe_model_shape();

DEEPSIG_END_NAMESPACE

#include "deepsig/learn/detail/model_io_impl.hpp"
// Versions 2 and 3 are parsed by the run-time Model's reader (learn/model.hpp), which defines
// the two functions model_io_impl.hpp declares for them.
#include "deepsig/learn/model.hpp"
