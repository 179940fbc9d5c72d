// deepsig: converting a clip between the ASF/AMC and the BVH skeleton conventions.
//
// Both directions preserve forward kinematics: every joint of the input (end sites included)
// has the same world position and rest-frame rotation in every frame of the output, up to
// rounding (the tests check 1e-9 on synthetic skeletons and 1e-4 file units on the corpus).
//
// ASF -> BVH (`asf_to_bvh`), what amc2bvh does:
//   * the same joints, names, offsets and end sites; identity axis (BVH has no `axis`);
//   * root channels Xposition Yposition Zposition Zrotation Yrotation Xrotation, every other
//     joint Zrotation Yrotation Xrotation, even when the ASF bone has fewer rotation DOFs or
//     none (its channels then carry the rotation C * M * C^T of its axis, or zeros);
//   * per frame, the BVH rotation of a joint is C * M * C^T decomposed as Rz * Ry * Rx with
//     `to_euler`; root positions are the ASF root translation DOFs (0 for missing ones).
//     A non-root ASF bone with translation DOFs (rare, not in CMU) keeps them as position
//     channels before its rotations, which BVH allows.
//
// BVH -> ASF for a given ASF skeleton (`bvh_to_asf(bvh, m, asf)`, `transfer_motion`): the
// motion is re-expressed in that skeleton's own DOFs and axes, so ASF -> BVH -> ASF with the
// original ASF returns the original AMC values (tested on every corpus clip).
//
// BVH -> ASF without one (`bvh_to_asf(bvh, m)`): an ASF bone runs from its joint to its end and every child starts
// at its parent's bone end, while BVH siblings may sit at different offsets. For each joint P
// the bone vector is the offset of its first child that is not an end site (else of its end
// site; zero if P has no child). Every other child K whose offset differs from that vector
// (and every end site that is not P's only child) gets a DOF-less intermediate bone
// "<K>_offset" between P and K with vector offset_K - bone_P; having no DOFs it moves
// rigidly with P. Children of the root start at the root position in ASF, so a root child with
// a nonzero offset gets an intermediate with vector offset_K. Rotation DOFs keep their values
// but are listed in reverse with `first_applied_first`, so the motion matrix M is unchanged;
// the root keeps its translation DOFs. Leaf bones end in "<bone>_end" end sites, as the ASF
// reader creates them. The result satisfies write_asf's precondition: every child's offset is
// exactly its parent's direction * length, and root children have offset 0.
//
// Foreign BVH rigs (`simplify_bvh_rig`, which `bvh_to_asf(bvh, m)` applies first). Exporters
// such as MotionBuilder give every joint 6 channels and may add a motionless root above the
// real one (the Bandai-Namco rig: `joint_Root` above `Hips`, 6 channels Z-X-Y everywhere):
//   * a root that never rotates (its rotation channels are zero in every frame; its position
//     channels may move) and has exactly one child, not an end site, with position channels
//     (the child that carries the root motion), in a clip of at least one frame, is dropped:
//     the child becomes the root with offset offset_R + offset_C and, per axis, the sum of the two
//     joints' local positions (motion/fk.hpp local_position) in its position channels, so
//     every joint keeps its world transform (checked with forward kinematics in the tests);
//   * a position channel of a non-root joint that is constant over the clip moves into the
//     joint's offset. A BVH position channel replaces its axis of the OFFSET (skeleton.hpp),
//     so the new offset on that axis is the channel's value: a file whose constant channels
//     repeat the OFFSET (as the Bandai-Namco files do) keeps its OFFSETs. "Constant" means
//     every frame's value is within kConstantChannelTolerance * max(1, |OFFSET| + |frame-1 position|) of frame 1's
//     (1e-9 relative: the Bandai-Namco channels vary by at most 1e-11 cm); the value folded is
//     the middle of its range, so positions move by at most half that tolerance per joint.
//     A channel that varies more is an error naming the joint and the channel.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/math/vec.hpp"
#include "deepsig/motion/fk.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Why a clip cannot be converted: a joint the other convention cannot hold (position
/// channels below the BVH root), a bone whose length overflows, a joint the target skeleton
/// needs and the source lacks, a value that becomes infinite. `what()` is the message alone,
/// in the user's terms (joints and skeletons by name, frames 1-based), without the name of
/// the function that found it; `skeleton()` and `joint()` say where, so that a caller that
/// knows which file each skeleton came from can report `file:line:col: error: message` (the
/// deepsig command does). Derives from skeleton_error, which these functions threw before.
class conversion_error : public skeleton_error {
 public:
  /// Which skeleton `joint()` indexes.
  enum class Side { source, target };
  /// What of the joint is wrong, so a caller can point at that part of its definition.
  enum class Part { joint, offset, channels };
  static constexpr std::size_t kNoJoint = static_cast<std::size_t>(-1);

  explicit conversion_error(const std::string& message, Side side = Side::source, std::size_t joint = kNoJoint,
                            Part part = Part::joint)
      : skeleton_error(message), side_(side), joint_(joint), part_(part) {}

  [[nodiscard]] Side skeleton() const noexcept { return side_; }
  /// Index of the joint in that skeleton, or kNoJoint.
  [[nodiscard]] std::size_t joint() const noexcept { return joint_; }
  [[nodiscard]] Part part() const noexcept { return part_; }

 private:
  Side side_;
  std::size_t joint_;
  Part part_;
};

/// Converts an ASF skeleton and its motion to BVH conventions (see the header comment).
/// Precondition: m.dofs() == asf.dof_count() (throws conversion_error otherwise, as the two
/// come from different files). The result has SourceFormat::bvh, keeps the skeleton name, length
/// unit and frame time, and is writable by write_bvh. O(frames x joints); allocates the result.
inline Clip asf_to_bvh(const Skeleton& asf, const Motion& m);

/// Relative tolerance of "constant" for simplify_bvh_rig (see the header comment).
inline constexpr double kConstantChannelTolerance = 1e-9;

/// What simplify_bvh_rig changed.
struct RigSimplification {
  std::string dropped_root;                  ///< name of the dummy root that was dropped, or empty
  std::vector<std::string> folded_channels;  ///< "Joint.Xposition" for each channel folded into an offset
};

/// Drops a dummy root and folds constant non-root position channels into the offsets (see the
/// header comment), keeping every remaining joint's world transform in every frame. Joints
/// keep their order (without the dropped root), names, DOF order and convention; the
/// skeleton keeps its name and format. Throws conversion_error (Side::source, Part::channels,
/// the joint indexed in `bvh`) when m.dofs() != bvh.dof_count() (without a joint), when a
/// non-root position channel varies (the message names the joint, the BVH channel and the
/// frame), or when a folded offset or merged root position overflows. A skeleton without
/// either feature comes back unchanged. O(frames x DOFs); allocates the result.
inline Clip simplify_bvh_rig(const Skeleton& bvh, const Motion& m, RigSimplification* report = nullptr);

/// Converts a BVH skeleton and its motion to ASF conventions (see the header comment), after
/// simplify_bvh_rig. Throws conversion_error (a skeleton_error) when m.dofs() != bvh.dof_count(),
/// when a joint other than the root has a position channel that varies (ASF allows
/// translation only on the root), or
/// when a bone's length or an intermediate bone's vector overflows to infinity (offsets near
/// 1e308); the error names the joint and indexes it in `bvh`. The result has SourceFormat::asf and is writable by write_asf / write_amc.
/// O(frames x DOFs); allocates the result.
inline Clip bvh_to_asf(const Skeleton& bvh, const Motion& m);

/// How well transfer_motion could express a motion in the target skeleton's DOFs.
struct TransferReport {
  /// Largest rotation (degrees) that a target joint could not express with its DOFs, over all
  /// frames and joints; about 1e-12 when the motion came from the target skeleton.
  double max_residual_degrees = 0.0;
  std::string worst_joint;      ///< where that largest residual occurred
  std::size_t worst_frame = 0;
  /// Joints of the source that move (a DOF is nonzero in some frame) but have no joint with
  /// DOFs of the same name in the target and no matched descendant whose placement carries
  /// their motion: their motion is dropped.
  std::vector<std::string> unmatched_joints;
};

/// Re-expresses motion `m` of skeleton `from` in the DOFs of skeleton `to`, matching joints by
/// name. The root of `to`, when `from` has no joint of its name, takes the root of `from`,
/// except for a dummy root: when the root of `from` is matched by name to another joint of
/// `to`, or when the root of `to` has a single child that `from` has no joint for (that child
/// then takes the root of `from`), the root of `to` stays at rest (zero DOFs). For each joint
/// of `to` with DOFs, its placement relative to the nearest ancestor that takes motion (offset
/// + translation, and local rotation C M C^T) equals that of its source joint relative to the
/// source of that ancestor, so source joints in between that `to` lacks (the DOF-less
/// "<K>_offset" bones of bvh_to_asf, a dropped dummy root) and DOF-less or resting target
/// joints in between are accounted for; when both skeletons have the same parent, this is
/// the source joint's own offset + translation and rotation. M is decomposed about the
/// target joint's own axes in its own order.
/// A joint with fewer than three rotation DOFs gets the best fit about its axes (exact when the
/// motion came from this skeleton, e.g. lradius with only rx) and the rest is reported in
/// `report`. Angles continue from frame to frame (no +/-180 or 360 jumps; the first frame
/// takes the equivalent angle triple nearest zero). The rotations, and so forward kinematics,
/// are exact; the angle values equal the original AMC's wherever the original also starts
/// from the triple nearest zero and moves continuously (most CMU clips; a file that starts
/// at, say, rhumerus -220 -174 101 comes back as the equivalent -40 -5.6 -79). This is the way back from
/// BVH to the original ASF: `transfer_motion(bvh, m, original_asf)` returns the AMC values.
/// Throws conversion_error (a skeleton_error) if m.dofs() != from.dof_count(), if a joint of
/// `to` with DOFs has no joint of the same name in `from` (indexed in `to`, Side::target), or
/// if a translation overflows to infinity (indexed in `from`). O(frames x joints); allocates the result.
inline Motion transfer_motion(const Skeleton& from, const Motion& m, const Skeleton& to,
                              TransferReport* report = nullptr);

/// BVH -> ASF for a given ASF skeleton (typically the one the BVH was made from): the result
/// is `asf` itself with the motion re-expressed in its DOFs by transfer_motion.
inline Clip bvh_to_asf(const Skeleton& bvh, const Motion& m, const Skeleton& asf,
                       TransferReport* report = nullptr);

DEEPSIG_END_NAMESPACE

#include "deepsig/motion/detail/bvh_rig_impl.hpp"
#include "deepsig/motion/detail/convert_impl.hpp"
