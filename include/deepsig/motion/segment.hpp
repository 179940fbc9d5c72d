// deepsig: cutting motion clips into segments, the units the database indexes.
//
// Wang & Neff (MIG 2015), section 4.1: "We first compute the weighted velocity of joint
// rotations per frame. Torso joint rotations are given higher weights than end-effector joint
// rotations like the wrists and fingers. If the weighted velocity of frame i is a local minima,
// and below a velocity threshold, frame i is then detected as a segmentation point. [...]
// Typically, an automatically segmented motion segment is about one hundred frames long [...].
// We discard short segments which are less than 20 frames long." Section 5.2.1 adds that the
// segments "are typically 100 to 200 frames long".
//
// Segments are FrameRange values (motion/frame_range.hpp: 0-based, inclusive).
// This header offers that method (`auto_segments`), and three trivial ones (`whole_clip`,
// `fixed_windows`, `covering_windows`). Manual segments come from label tables
// (io/segment_table.hpp).
//
// The pipeline of auto_segments, every parameter in seconds so that a clip captured at 60 fps
// is cut at the same times as the same motion at 120 fps (docs/segmentation.md has the
// measurements on the CMU corpus behind the defaults):
//
//   1. weighted_speed: per frame, sum over the chosen rotation DOFs of
//      weight * |angle change since the previous frame, wrapped to (-180, 180]| * fps,
//      in weighted degrees per second;
//   2. a centred moving average over `smoothing_seconds` (mocap jitter makes raw minima
//      meaningless);
//   3. candidates: frames that are the minimum of the smoothed speed within +-`min_gap_seconds`
//      (the first frame of a flat stretch wins) and lie below `threshold` x the clip's median
//      smoothed speed (a relative threshold adapts to each clip: a slow tai chi clip and a
//      fast boxing clip are both cut at their own pauses);
//   4. segments tile the clip between the candidates (a candidate frame starts a segment);
//      segments shorter than `min_seconds` are discarded, not merged, as in the paper.
//
// The DOFs and weights are run-time data (`VelocityWeights`), so the method works for any rig;
// `velocity_weights(LayoutMap<L>)` builds them from a compile-time layout.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/motion/frame_range.hpp"
#include "deepsig/motion/layout.hpp"
#include "deepsig/motion/layout_spec.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

// ---- trivial segmentations -----------------------------------------------------------------

/// The whole clip as one segment: {[0, frames-1]}, or nothing for 0 frames.
/// Throws std::invalid_argument if frames exceeds 2^32-1. Allocates one element.
inline std::vector<FrameRange> whole_clip(std::size_t frames);

/// Windows of `length` frames starting every `hop` frames (0, hop, 2 hop, ...), each fully
/// inside the clip: the last one ends at or before frames-1, so the tail that does not fill a
/// window is not covered. No windows if frames < length.
/// Throws std::invalid_argument if length or hop is 0 or frames exceeds 2^32-1.
/// O(frames / hop); allocates the result.
inline std::vector<FrameRange> fixed_windows(std::size_t frames, std::size_t length, std::size_t hop);

/// Windows that cover the whole clip, for matching a clip by its parts (eval retrieval
/// --match-segments): the windows of fixed_windows, plus a tail window
/// [frames-length, frames-1] when the last of them does not end on frame frames-1, so the
/// last window ends on the clip's last frame (with hop <= length every frame is in a window).
/// A clip of at most `length` frames is one window [0, frames-1], shorter than `length` when
/// frames < length; 0 frames give none. fixed_windows stays as it is (no tail), so segments cut with it
/// and the databases built from them do not change. Example: covering_windows(10, 4, 4) is
/// {[0, 3], [4, 7], [6, 9]}.
/// Throws std::invalid_argument if length or hop is 0 or frames exceeds 2^32-1.
/// O(frames / hop); allocates the result.
inline std::vector<FrameRange> covering_windows(std::size_t frames, std::size_t length, std::size_t hop);

// ---- velocity-based automatic segmentation (paper section 4.1) -----------------------------

/// Which values of a Motion frame enter the weighted speed, and with what weight.
/// `dofs[k]` is an index into a Motion frame (a rotation DOF, in degrees); `weights[k]` its
/// weight. The two vectors have the same size. Translation DOFs do not belong here (their
/// differences would be wrapped like angles).
struct VelocityWeights {
  std::vector<std::uint32_t> dofs;
  std::vector<float> weights;
};

/// The channel DOFs of L bound to one skeleton, with weights: `L::velocity_weights` when L has
/// it (HasVelocityWeights, motion/layout.hpp; checked by velocity_weights_are_valid at compile
/// time), otherwise 1 for every rotation DOF. Translation DOFs and DOFs of
/// weight 0 are always left out. Order: channel_dofs order. Never throws except bad_alloc.
template <SkeletonLayout L>
VelocityWeights velocity_weights(const LayoutMap<L>& map);

/// The same for a run-time layout bound to a skeleton (motion/layout_spec.hpp): its channel
/// DOFs with a positive weight that are rotations, with their weights.
inline VelocityWeights velocity_weights(const BoundLayout& bound) {
  return VelocityWeights{{bound.weighted_dofs().begin(), bound.weighted_dofs().end()},
                         {bound.weights().begin(), bound.weights().end()}};
}

/// The weighted speed of every frame, in weighted degrees per second:
///   speed[f] = sum_k weights[k] * |wrap(m(f, dofs[k]) - m(f-1, dofs[k]))| * m.fps()
/// where wrap maps an angle difference into (-180, 180], so a DOF stepping from 179 to -179
/// degrees moved 2 degrees, not 358. speed[0] copies speed[1] (a clip of one frame gets 0).
/// Returns one value per frame (empty for an empty motion).
/// Throws std::invalid_argument if dofs and weights differ in size, a DOF index is not below
/// m.dofs(), or m.frame_time() is not positive. O(frames x dofs.size()); allocates the result.
inline std::vector<float> weighted_speed(const Motion& m, const VelocityWeights& w);

/// Parameters of auto_segments. All durations are in seconds and converted to frames with the
/// clip's own frame rate (rounded to the nearest frame), so clips of different rates get cuts
/// at the same times. The defaults were chosen on the CMU corpus (docs/segmentation.md).
struct AutoSegmentOptions {
  /// Width of the centred moving average applied to the weighted speed (0 or less than one
  /// frame: no smoothing). The window is 2h+1 frames, h = round(smoothing_seconds * fps / 2),
  /// cut short at the clip's ends.
  double smoothing_seconds = 0.1;
  /// A frame can be a boundary only if its smoothed speed is below threshold x the clip's
  /// median smoothed speed (relative, so it adapts to each clip). Values > 1 admit minima
  /// above the median; a very large value (e.g. 1e30) disables the test.
  double threshold = 1.0;
  /// A boundary must be the smallest smoothed speed within +-min_gap_seconds (ties: the
  /// earliest frame), so two boundaries are at least that far apart and noise ripples within a
  /// pause give one cut, not many.
  double min_gap_seconds = 0.5;
  /// Segments shorter than this are discarded (the paper: "less than 20 frames long", which is
  /// 1/6 s at the CMU's 120 fps). At least one frame is always required.
  double min_seconds = 20.0 / 120.0;
};

/// Cuts a clip at local minima of its weighted speed (see the header comment and
/// AutoSegmentOptions). The result is sorted, non-overlapping, inside [0, frames-1]; the kept
/// segments are those of the tiling [0, b1-1], [b1, b2-1], ..., [bk, frames-1] that are at least
/// min_seconds long, so dropped short segments leave gaps. A clip without boundaries is one
/// segment (if long enough). Deterministic: the same input gives the same cuts.
/// Throws std::invalid_argument for invalid weights or frame time (as weighted_speed), an
/// option that is negative or not finite (threshold may be +inf), or more than 2^32 frames.
/// O(frames x (dofs + gap frames + smoothing frames)); allocates O(frames).
inline std::vector<FrameRange> auto_segments(const Motion& m, const VelocityWeights& w,
                                             const AutoSegmentOptions& options = {});

/// The boundary frames auto_segments cuts at (each starts a segment; frame 0 is never one),
/// computed from an already computed speed curve at `fps` frames per second. Exposed for
/// inspection and plotting; auto_segments(m, w, o) equals segments_from_boundaries of these.
/// Throws std::invalid_argument for invalid options or non-positive fps. Allocates O(frames).
inline std::vector<std::uint32_t> speed_boundaries(const std::vector<float>& speed, double fps,
                                                   const AutoSegmentOptions& options = {});

/// The tiling of [0, frames-1] cut at `boundaries` (sorted, each in (0, frames)), keeping the
/// pieces of at least `min_frames` frames (min_frames 0 counts as 1).
inline std::vector<FrameRange> segments_from_boundaries(std::size_t frames,
                                                        const std::vector<std::uint32_t>& boundaries,
                                                        std::size_t min_frames);

DEEPSIG_END_NAMESPACE

#include "deepsig/motion/detail/segment_impl.hpp"
