// deepsig: segment features, the vectors the channel encoders see (Wang & Neff 2015, section 3.4).
//
// A segment (frames [first, last] of a clip) becomes one vector per body channel by the paper's
// three steps:
//   * the root: the joint of the layout's first translation DOF (CMU's `root`; `Hips` on a
//     rig with a motionless dummy root above it, such as Bandai-Namco's `joint_Root`), or
//     joint 0 when the layout has no translation. Joints above it are not features; `positions`
//     see their motion through forward kinematics, `angles` read the root's own channels only.
//   * spatial relocation: the segment starts at the origin, facing a fixed direction. The
//     heading of the first frame is the yaw of the root's rest frame, taken from the horizontal
//     projections of its x and z axes together (so it stays defined when the body lies on its
//     back or side); every later frame is turned by the same yaw and the root's path is taken
//     relative to the first frame. The vertical axis is y, as in CMU/HDM05 ASF files and BVH.
//   * resampling to `frames` frames (50 in the paper): frame k sits at time
//     first + k (last - first) / (frames - 1) and is interpolated linearly between the two raw
//     frames around it. Angles are unwrapped first (a DOF that goes 179 -> -179 moves 2
//     degrees, not 358) and root rotations are re-expressed as continuous Euler triples, so
//     interpolation never jumps at +-180 degrees. For positions the pose itself is
//     interpolated (every rotation DOF along the shorter way round) and forward kinematics
//     runs once per output frame.
//   * channel separation and temporal unfolding: channel c's vector is frame 0's channel
//     values, then frame 1's, ... (frames x width(c) values).
//
// Two kinds (FeatureKind), chosen per model and stored in the model file:
//   * `angles`, the paper's: the layout's channel DOFs. Root translations become the path
//     relative to the first frame, turned by the first frame's heading and divided by the
//     skeleton's size; the root's rotation DOFs become the Euler angles of its turned rotation.
//     Width of channel c: its DOF count (7, 7, 4, 4, 15 for CmuLayout).
//   * `positions`, beyond the paper: each channel's joints (LayoutSpec joints) from forward
//     kinematics: the root joint (above) as the path relative to the first frame, every
//     other joint relative to the root of its own frame; all turned by the first frame's
//     heading and divided by the skeleton's size, so tall and short actors compare. Width: 3 per
//     joint (12, 12, 12, 12, 15 for CmuLayout).
// The size of a skeleton (skeleton_size, taken below the root above) is the height of its rest
// pose: the vertical extent of the root and the joints below it with every rotation at zero
// (for CMU ASF files and BVH T-poses, feet to head), wherever the root's offset puts it; or,
// when the layout names two size_joints (a rig whose rest pose does not stand upright), the
// length of the rest pose's bone chain between them (skeleton_chain_length).
//
// Standardization (per column mean and deviation) is not done here: it belongs to the model,
// which fits it at training time (learn/standardize.hpp).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/math/matrix.hpp"
#include "deepsig/motion/fk.hpp"
#include "deepsig/motion/frame_range.hpp"
#include "deepsig/motion/layout_spec.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// What a channel vector holds (see the header comment).
enum class FeatureKind : std::uint8_t { angles = 1, positions = 2 };

/// "angles" or "positions".
[[nodiscard]] constexpr std::string_view feature_kind_name(FeatureKind k) noexcept {
  return k == FeatureKind::angles ? "angles" : k == FeatureKind::positions ? "positions" : "unknown";
}
/// The kind called `name`, or nullopt.
[[nodiscard]] constexpr std::optional<FeatureKind> parse_feature_kind(std::string_view name) noexcept {
  if (name == "angles") return FeatureKind::angles;
  if (name == "positions") return FeatureKind::positions;
  return std::nullopt;
}

/// How segments become vectors: the kind and the number of resampled frames.
struct FeatureSpec {
  FeatureKind kind = FeatureKind::angles;
  std::uint32_t frames = 50;  ///< paper section 4.1: segments "subsampled to 50 frames"
  friend bool operator==(const FeatureSpec&, const FeatureSpec&) = default;
};

/// Values per frame of channel c: its DOF count (angles) or 3 per joint (positions). Throws
/// shape_error if the layout has no channel c.
[[nodiscard]] std::size_t channel_width(const LayoutSpec& layout, FeatureKind kind, std::size_t c);
/// Values of channel c's unfolded vector: frames * channel_width.
[[nodiscard]] std::size_t channel_input_size(const LayoutSpec& layout, const FeatureSpec& spec, std::size_t c);

/// The height of the body below joint `root` in the skeleton's rest pose (rest_frame in
/// motion/fk.hpp: rotations 0, each joint at its offset): the vertical (y) extent of the
/// positions of `root` and its descendants. Joints above the root (a dummy root on the floor)
/// and where the root's offset puts it in the room do not count: BVH files whose position
/// channels are absolute store the take's first position as the root's OFFSET. Falls back to
/// the largest distance of a joint from the root when the pose is flat (a rig whose rest pose
/// lies along its bones' x axes), and to 1 for a single point. Throws shape_error if `root` is
/// not a joint of `s` (an empty skeleton gives 1). O(joints).
[[nodiscard]] double skeleton_size(const Skeleton& s, std::size_t root = 0);

/// The length of the bone chain between joints `a` and `b` in the skeleton's rest pose: the
/// sum of the distances from each joint to its parent on the path from `a` up to their
/// nearest common ancestor and down to `b`. It does not depend on how the rest pose is bent,
/// so it measures a rig that does not stand upright at rest the way skeleton_size measures
/// one that does (LayoutSpec::size_joints). Throws shape_error if `a` or `b` is not a joint of
/// `s`. O(joints).
[[nodiscard]] double skeleton_chain_length(const Skeleton& s, std::size_t a, std::size_t b);

/// Feature vectors of many segments: one row-major matrix per channel, one row per segment,
/// rows in the order they were added. The views are valid until the next add.
class FeatureSet {
 public:
  FeatureSet() = default;
  /// An empty set with these channel widths (values per row).
  explicit FeatureSet(std::vector<std::size_t> input_sizes) : sizes_(std::move(input_sizes)), data_(sizes_.size()) {}

  [[nodiscard]] std::size_t rows() const noexcept { return rows_; }
  [[nodiscard]] std::size_t channels() const noexcept { return sizes_.size(); }
  [[nodiscard]] std::size_t input_size(std::size_t c) const noexcept { return sizes_[c]; }
  /// Appends one zero row to every channel and returns spans over the new rows.
  std::vector<std::span<float>> add_row();
  /// Drops the last row (for a segment whose features could not be computed).
  void pop_row() noexcept;
  /// Row r of channel c.
  [[nodiscard]] std::span<const float> row(std::size_t c, std::size_t r) const noexcept {
    return {data_[c].data() + r * sizes_[c], sizes_[c]};
  }
  /// Channel c as a rows() x input_size(c) view.
  [[nodiscard]] MatrixView<const float> view(std::size_t c) const noexcept {
    return MatrixView<const float>(data_[c].data(), rows_, sizes_[c], sizes_[c]);
  }
  /// All channels' views.
  [[nodiscard]] std::vector<MatrixView<const float>> views() const;
  void reserve(std::size_t rows);
  /// Appends every row of `other` (same channel widths, else deepsig::error).
  void append(const FeatureSet& other);

 private:
  std::vector<std::size_t> sizes_;
  std::vector<std::vector<float>> data_;
  std::size_t rows_ = 0;
};

/// Computes segment features for one skeleton. Binds the layout once (throws skeleton_error
/// naming every bone or joint the skeleton lacks), then extracts any number of segments of
/// motions of that skeleton. Not thread-safe (keeps scratch buffers); use one per thread.
class FeatureExtractor {
 public:
  FeatureExtractor(const LayoutSpec& layout, const FeatureSpec& spec, const Skeleton& skeleton);

  [[nodiscard]] const FeatureSpec& spec() const noexcept { return spec_; }
  [[nodiscard]] std::size_t channels() const noexcept { return widths_.size(); }
  [[nodiscard]] std::size_t input_size(std::size_t c) const noexcept { return widths_[c] * spec_.frames; }
  [[nodiscard]] std::vector<std::size_t> input_sizes() const;
  [[nodiscard]] const BoundLayout& bound() const noexcept { return bound_; }

  /// Writes the features of frames `range` of `m` into out[c] (input_size(c) floats each).
  /// Throws deepsig::error if the range is empty or outside the motion, if m does not have the
  /// skeleton's DOF count, or if a value is not finite, and shape_error (before writing
  /// anything) if out does not hold channels() spans of input_size(c) floats. Allocates only
  /// on first use.
  void extract(const Motion& m, FrameRange range, std::span<const std::span<float>> out);
  /// Appends the features of every range to `set` (whose widths must be input_sizes(), else
  /// shape_error).
  void extract_all(const Motion& m, std::span<const FrameRange> ranges, FeatureSet& set);

 private:
  void raw_frame(const Motion& m, std::size_t f, const Mat3& turn, Vec3 origin);

  const Skeleton* skeleton_;
  FeatureSpec spec_;
  BoundLayout bound_;
  std::vector<std::size_t> widths_;
  double size_ = 1.0;
  std::vector<JointTransform> fk_;
  std::vector<double> scratch_a_, scratch_b_, prev_, pose_;
  std::vector<bool> is_rotation_;
  std::array<double, 3> prev_root_euler_{};
  std::uint32_t root_ = 0;  // the joint the features are relative to (see the header comment)
};

DEEPSIG_END_NAMESPACE

#include "deepsig/features/detail/features_impl.hpp"
