// deepsig: forward kinematics, world transforms of every joint for one frame.
//
// The joint model is the one documented in motion/skeleton.hpp, shared by ASF and BVH: the
// local transform of joint j is
//
//     T(p_j) * C_j * M_j * C_j^T
//
// where p_j is the joint's local position (`local_position`: offset_j + translation_j for ASF
// joints, whose tx/ty/tz DOFs add to the offset; for BVH joints each position channel
// replaces that axis of the OFFSET), C_j is the ASF `axis` rotation (identity for BVH) and
// M_j the product of its rotation DOFs in `Joint::rotation_order`. Chaining from the root
// gives, for the parent p of j,
//
//     position_j = position_p + rotation_p * p_j
//     rotation_j = rotation_p * C_j * M_j * C_j^T
//
// so `JointTransform::rotation` maps directions of the rest pose (the world-aligned frame in
// which ASF `direction` and BVH OFFSET are written) to world directions. The ASF bone's own
// axis frame in the world is `rotation * joint.axis`. Use `to_quat(t.rotation)` when a
// quaternion is wanted.
//
// Cost: one pass over the joints (they are stored parents first), one sin/cos pair per
// rotation DOF and a few 3x3 products per joint; no allocation in the span overload.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/math/vec.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// World-frame placement of one joint: where it is and how its rest frame is rotated.
struct JointTransform {
  Vec3 position;
  Mat3 rotation;
};

/// The motion rotation C * M * C^T of joint `j` for one frame (its local rotation relative to
/// the parent, without the offset). Precondition: frame.size() == skeleton dof count (the
/// caller guarantees j's DOFs are in range). Does not allocate.
inline Mat3 local_rotation(const Joint& j, std::span<const double> frame) noexcept;

/// The translation of joint `j` from its tx/ty/tz DOFs for one frame (zero if it has none).
inline Vec3 local_translation(const Joint& j, std::span<const double> frame) noexcept;

/// Where joint `j` sits in its parent's rest frame for one frame: offset + translation, or,
/// for a joint with `absolute_translation`, the offset with each axis it has a position DOF
/// for replaced by that DOF's value. Does not allocate.
inline Vec3 local_position(const Joint& j, std::span<const double> frame) noexcept;

/// The rest pose of `s` as a frame: every rotation 0, every ASF translation 0 and every
/// absolute (BVH) position DOF equal to its axis of the joint's offset, so forward kinematics
/// of it places each joint at its offset. Allocates s.dof_count() values.
[[nodiscard]] inline std::vector<double> rest_frame(const Skeleton& s);

/// World transforms of every joint (end sites included) for one frame, written to `out` in
/// joint order. Preconditions (DEEPSIG_ASSERT): frame.size() == s.dof_count() and
/// out.size() == s.joint_count(). O(joints), does not allocate.
inline void forward_kinematics(const Skeleton& s, std::span<const double> frame,
                               std::span<JointTransform> out) noexcept;

/// As above, returning a new vector of s.joint_count() transforms (allocates once).
inline std::vector<JointTransform> forward_kinematics(const Skeleton& s, std::span<const double> frame);

/// World positions of every joint for every frame of `m`: frames x joints, row-major, so the
/// position of joint j in frame f is at index f * s.joint_count() + j. Precondition:
/// m.dofs() == s.dof_count(). Allocates the result and one frame of scratch transforms.
inline std::vector<Vec3> world_positions(const Skeleton& s, const Motion& m);

// ---- implementation ------------------------------------------------------------------------

inline Mat3 local_rotation(const Joint& j, std::span<const double> frame) noexcept {
  DEEPSIG_ASSERT(j.first_dof + j.dof_count <= frame.size());
  Mat3 m = Mat3::identity();
  for (std::uint8_t k = 0; k < j.rotation_count; ++k) {
    const std::uint8_t d = j.rotation_order[k];
    m = m * rotation(dof_axis(j.dofs[d]), frame[j.first_dof + d]);
  }
  // BVH joints (and ASF bones whose axis is 0 0 0) skip the change of basis.
  if (j.axis_degrees == Vec3{}) return m;
  return j.axis * m * j.axis.transposed();
}

inline Vec3 local_translation(const Joint& j, std::span<const double> frame) noexcept {
  DEEPSIG_ASSERT(j.first_dof + j.dof_count <= frame.size());
  Vec3 t;
  for (std::uint8_t k = 0; k < j.dof_count; ++k) {
    const DofKind kind = j.dofs[k];
    if (!is_rotation(kind)) t[static_cast<int>(dof_axis(kind))] += frame[j.first_dof + k];
  }
  return t;
}

inline Vec3 local_position(const Joint& j, std::span<const double> frame) noexcept {
  DEEPSIG_ASSERT(j.first_dof + j.dof_count <= frame.size());
  if (!j.absolute_translation) return j.offset + local_translation(j, frame);
  Vec3 p = j.offset;
  for (std::uint8_t k = 0; k < j.dof_count; ++k) {
    const DofKind kind = j.dofs[k];
    if (!is_rotation(kind)) p[static_cast<int>(dof_axis(kind))] = frame[j.first_dof + k];
  }
  return p;
}

inline std::vector<double> rest_frame(const Skeleton& s) {
  std::vector<double> frame(s.dof_count(), 0.0);
  for (const Joint& j : s.joints()) {
    if (!j.absolute_translation) continue;
    for (std::uint8_t k = 0; k < j.dof_count; ++k)
      if (!is_rotation(j.dofs[k])) frame[j.first_dof + k] = j.offset[static_cast<int>(dof_axis(j.dofs[k]))];
  }
  return frame;
}

inline void forward_kinematics(const Skeleton& s, std::span<const double> frame,
                               std::span<JointTransform> out) noexcept {
  DEEPSIG_ASSERT(frame.size() == s.dof_count());
  DEEPSIG_ASSERT(out.size() == s.joint_count());
  const std::span<const Joint> joints = s.joints();
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const Joint& j = joints[i];
    const Vec3 local_pos = local_position(j, frame);
    const Mat3 local_rot = local_rotation(j, frame);
    if (j.parent < 0) {
      out[i].position = local_pos;
      out[i].rotation = local_rot;
    } else {
      // Parents precede children (a Skeleton invariant), so out[parent] is final here.
      const JointTransform& p = out[static_cast<std::size_t>(j.parent)];
      out[i].position = p.position + p.rotation * local_pos;
      out[i].rotation = p.rotation * local_rot;
    }
  }
}

inline std::vector<JointTransform> forward_kinematics(const Skeleton& s, std::span<const double> frame) {
  std::vector<JointTransform> out(s.joint_count());
  forward_kinematics(s, frame, std::span<JointTransform>(out));
  return out;
}

inline std::vector<Vec3> world_positions(const Skeleton& s, const Motion& m) {
  DEEPSIG_ASSERT(m.dofs() == s.dof_count());
  const std::size_t n = s.joint_count();
  std::vector<Vec3> positions(m.frames() * n);
  std::vector<JointTransform> scratch(n);
  for (std::size_t f = 0; f < m.frames(); ++f) {
    forward_kinematics(s, m.frame(f), std::span<JointTransform>(scratch));
    for (std::size_t j = 0; j < n; ++j) positions[f * n + j] = scratch[j].position;
  }
  return positions;
}

DEEPSIG_END_NAMESPACE
