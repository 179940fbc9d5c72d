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
// BVH -> ASF (`bvh_to_asf`): an ASF bone runs from its joint to its end and every child starts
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
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/math/vec.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Converts an ASF skeleton and its motion to BVH conventions (see the header comment).
/// Precondition: m.dofs() == asf.dof_count() (throws skeleton_error otherwise, as the two come
/// from different files). The result has SourceFormat::bvh, keeps the skeleton name, length
/// unit and frame time, and is writable by write_bvh. O(frames x joints); allocates the result.
inline Clip asf_to_bvh(const Skeleton& asf, const Motion& m);

/// Converts a BVH skeleton and its motion to ASF conventions (see the header comment).
/// Throws skeleton_error when m.dofs() != bvh.dof_count(), or when a joint other than the
/// root has position channels (ASF allows translation only on the root); the message names
/// the joint. The result has SourceFormat::asf and is writable by write_asf / write_amc.
/// O(frames x DOFs); allocates the result.
inline Clip bvh_to_asf(const Skeleton& bvh, const Motion& m);

DEEPSIG_END_NAMESPACE

#include "deepsig/motion/detail/convert_impl.hpp"
