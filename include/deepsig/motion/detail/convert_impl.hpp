// deepsig: implementation of motion/convert.hpp. Include motion/convert.hpp instead.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/math/vec.hpp"
#include "deepsig/motion/fk.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

inline void check_motion_matches(const Skeleton& s, const Motion& m, const char* function) {
  if (m.dofs() != s.dof_count()) {
    throw skeleton_error(std::string(function) + ": motion has " + std::to_string(m.dofs()) +
                         " values per frame but skeleton '" + s.name() + "' has " +
                         std::to_string(s.dof_count()) + " DOFs");
  }
}

inline bool has_translation(const Joint& j) noexcept {
  for (const DofKind k : j.dof_kinds())
    if (!is_rotation(k)) return true;
  return false;
}

inline bool has_finite_limits(const Joint& j) noexcept {
  for (std::uint8_t k = 0; k < j.dof_count; ++k) {
    if (j.limits[k].lo != -std::numeric_limits<double>::infinity() ||
        j.limits[k].hi != std::numeric_limits<double>::infinity()) {
      return true;
    }
  }
  return false;
}

/// Splits a bone vector into the ASF unit direction and length. A zero vector gives a zero
/// direction and length, which skeleton.hpp documents as a zero-length bone.
inline void set_bone(RawJoint& r, Vec3 v) noexcept {
  const double len = norm(v);
  r.length = len;
  r.direction = len > 0.0 ? v * (1.0 / len) : Vec3{};
}

/// The vector an ASF child of `r` starts at: exactly direction * length, so that the
/// "child offset == parent direction * length" precondition of write_asf holds bit for bit.
inline Vec3 bone_end(const RawJoint& r) noexcept { return r.direction * r.length; }

}  // namespace detail

inline Clip asf_to_bvh(const Skeleton& asf, const Motion& m) {
  detail::check_motion_matches(asf, m, "asf_to_bvh");
  RawSkeleton raw;
  raw.name = asf.name();
  raw.format = SourceFormat::bvh;
  raw.length_unit = asf.length_unit();
  raw.mass_unit = asf.mass_unit();
  raw.joints.reserve(asf.joint_count());
  // Whether each joint gets position channels; every non-end-site joint gets rotations.
  std::vector<bool> positions(asf.joint_count(), false);
  for (std::size_t i = 0; i < asf.joint_count(); ++i) {
    const Joint& j = asf.joint(i);
    RawJoint r;
    r.name = j.name;
    r.parent = j.parent;
    r.offset = j.offset;
    r.end_site = j.end_site;
    r.convention = RotationConvention::matrix_order;
    r.direction = j.direction;
    r.length = j.length;
    if (!j.end_site) {
      positions[i] = j.parent < 0 || detail::has_translation(j);
      if (positions[i]) r.dofs = {DofKind::tx, DofKind::ty, DofKind::tz};
      r.dofs.insert(r.dofs.end(), {DofKind::rz, DofKind::ry, DofKind::rx});
    }
    raw.joints.push_back(std::move(r));
  }
  Clip out;
  out.skeleton = build_skeleton(raw);
  out.motion = Motion(m.frames(), out.skeleton.dof_count(), m.frame_time());
  constexpr std::array<Axis, 3> kZyx{Axis::z, Axis::y, Axis::x};
  for (std::size_t f = 0; f < m.frames(); ++f) {
    const std::span<const double> src = m.frame(f);
    const std::span<double> dst = out.motion.frame(f);
    for (std::size_t i = 0; i < asf.joint_count(); ++i) {
      const Joint& j = asf.joint(i);
      if (j.end_site) continue;
      std::size_t d = out.skeleton.joint(i).first_dof;
      if (positions[i]) {
        const Vec3 t = local_translation(j, src);
        dst[d++] = t.x;
        dst[d++] = t.y;
        dst[d++] = t.z;
      }
      // R = C * M * C^T is the whole local rotation; BVH expresses it as Rz * Ry * Rx.
      const std::array<double, 3> zyx = to_euler(local_rotation(j, src), kZyx);
      dst[d++] = zyx[0];
      dst[d++] = zyx[1];
      dst[d] = zyx[2];
    }
  }
  return out;
}

inline Clip bvh_to_asf(const Skeleton& bvh, const Motion& m) {
  detail::check_motion_matches(bvh, m, "bvh_to_asf");
  const std::size_t n = bvh.joint_count();
  const std::span<const Joint> joints = bvh.joints();

  // The child that defines each joint's bone: the first child that is not an end site, or
  // else the first end site. The root has no bone in ASF (its children start at the root).
  std::vector<std::optional<std::size_t>> primary(n);
  std::vector<bool> has_children(n, false);
  for (std::size_t k = 1; k < n; ++k) {
    const auto p = static_cast<std::size_t>(joints[k].parent);
    has_children[p] = true;
    if (p == 0) continue;
    if (!primary[p] || (joints[*primary[p]].end_site && !joints[k].end_site)) primary[p] = k;
  }
  // Names for the bones this conversion adds, unique among the bone names (end sites are
  // never looked up by name, and the reader names them "<bone>_end" whatever they were).
  std::vector<std::string> names;
  names.reserve(n);
  for (const Joint& j : joints)
    if (!j.end_site) names.push_back(j.name);
  auto unique_name = [&](std::string base) {
    std::string name = base;
    for (int suffix = 2;; ++suffix) {
      bool taken = false;
      for (const std::string& s : names) taken = taken || s == name;
      if (!taken) break;
      name = base + "_" + std::to_string(suffix);
    }
    names.push_back(name);
    return name;
  };

  RawSkeleton raw;
  raw.name = bvh.name();
  raw.format = SourceFormat::asf;
  raw.length_unit = bvh.length_unit();
  raw.mass_unit = bvh.mass_unit();
  raw.joints.reserve(n + n / 2);
  std::vector<std::int32_t> new_index(n, -1);
  std::vector<std::size_t> source_dof;  // for each new DOF, the BVH DOF it takes its value from
  source_dof.reserve(bvh.dof_count());

  for (std::size_t k = 0; k < n; ++k) {
    const Joint& j = joints[k];
    RawJoint r;
    r.end_site = j.end_site;
    r.axis_degrees = j.axis_degrees;
    r.axis_order = j.axis_order;
    r.convention = RotationConvention::first_applied_first;
    if (j.parent < 0) {
      r.name = j.name;
      r.offset = j.offset;  // the ASF root `position`
    } else {
      const auto p = static_cast<std::size_t>(j.parent);
      const RawJoint& parent = raw.joints[static_cast<std::size_t>(new_index[p])];
      // Where P's bone ends in P's rest frame (the root has no bone: its children start at it).
      const Vec3 bone_p = p == 0 ? Vec3{} : joints[*primary[p]].offset;
      const bool direct = primary[p] == k || (!j.end_site && j.offset == bone_p);
      std::int32_t attach = new_index[p];
      if (!direct) {
        // An intermediate, DOF-less bone from P's bone end to K's start; it moves rigidly with P.
        RawJoint mid;
        mid.name = unique_name((j.end_site ? joints[p].name + "_end" : j.name) + "_offset");
        mid.parent = new_index[p];
        mid.offset = detail::bone_end(parent);
        detail::set_bone(mid, j.offset - bone_p);
        attach = static_cast<std::int32_t>(raw.joints.size());
        raw.joints.push_back(std::move(mid));
      }
      const RawJoint& host = raw.joints[static_cast<std::size_t>(attach)];
      r.parent = attach;
      r.offset = detail::bone_end(host);
      r.name = j.end_site ? host.name + "_end" : j.name;
      if (j.end_site) r.axis_degrees = Vec3{};
    }
    if (!j.end_site && k != 0 && primary[k]) detail::set_bone(r, joints[*primary[k]].offset);

    // DOFs: translations (root only) in their order, then rotations reversed so that the
    // first-applied-first reading gives the same matrix M as BVH's matrix order.
    if (j.parent >= 0 && detail::has_translation(j)) {
      throw skeleton_error("bvh_to_asf: skeleton '" + bvh.name() + "': joint '" + j.name +
                           "' has position channels, which ASF allows only on the root");
    }
    std::vector<std::uint8_t> order;
    for (std::uint8_t d = 0; d < j.dof_count; ++d)
      if (!is_rotation(j.dofs[d])) order.push_back(d);
    std::vector<std::uint8_t> rot;
    for (std::uint8_t d = 0; d < j.dof_count; ++d)
      if (is_rotation(j.dofs[d])) rot.push_back(d);
    if (j.convention == RotationConvention::matrix_order) {
      order.insert(order.end(), rot.rbegin(), rot.rend());
    } else {
      order.insert(order.end(), rot.begin(), rot.end());
    }
    const bool limits = detail::has_finite_limits(j);
    for (const std::uint8_t d : order) {
      r.dofs.push_back(j.dofs[d]);
      if (limits) r.limits.push_back(j.limits[d]);
      source_dof.push_back(j.first_dof + d);
    }
    new_index[k] = static_cast<std::int32_t>(raw.joints.size());
    raw.joints.push_back(std::move(r));

    // A leaf bone without an end site in the BVH gets the "<bone>_end" tip the ASF reader
    // creates for every leaf, here of zero length.
    if (!j.end_site && k != 0 && !has_children[k]) {
      RawJoint tip;
      tip.name = j.name + "_end";
      tip.parent = new_index[k];
      tip.end_site = true;
      raw.joints.push_back(std::move(tip));
    }
  }

  Clip out;
  out.skeleton = build_skeleton(raw);
  DEEPSIG_ASSERT(out.skeleton.dof_count() == source_dof.size());
  out.motion = Motion(m.frames(), source_dof.size(), m.frame_time());
  for (std::size_t f = 0; f < m.frames(); ++f) {
    const std::span<const double> src = m.frame(f);
    const std::span<double> dst = out.motion.frame(f);
    for (std::size_t d = 0; d < source_dof.size(); ++d) dst[d] = src[source_dof[d]];
  }
  return out;
}

DEEPSIG_END_NAMESPACE
