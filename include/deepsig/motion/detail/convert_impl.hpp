// deepsig: implementation of motion/convert.hpp. Include motion/convert.hpp instead.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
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

inline void check_motion_matches(const Skeleton& s, const Motion& m) {
  if (m.dofs() != s.dof_count()) {
    throw conversion_error("the motion has " + std::to_string(m.dofs()) + " values per frame but skeleton '" +
                           s.name() + "' has " + std::to_string(s.dof_count()) + " DOFs");
  }
}

/// build_skeleton for a converted skeleton: what it rejects is reported as a conversion_error.
inline Skeleton build_converted(const RawSkeleton& raw) {
  try {
    return build_skeleton(raw);
  } catch (const skeleton_error& e) {
    throw conversion_error(std::string("the converted skeleton is not valid: ") + e.what());
  }
}

inline bool finite3(Vec3 v) noexcept { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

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

/// `a` shifted by a multiple of 360 degrees to lie within 180 of `near`.
inline double unwrap_degrees(double a, double near) noexcept {
  return a + 360.0 * std::round((near - a) / 360.0);
}

/// Tait-Bryan angles of `r` in `order` (see to_euler) that continue `prev`: of the two triples
/// that give the same matrix, (t0, t1, t2) and (t0 + 180, 180 - t1, t2 + 180), each shifted
/// by multiples of 360 towards `prev`, the one closest to `prev` (L1). For a first frame pass
/// zeros: the triple nearest zero is chosen. Channels then carry no +/-180 or 360 jumps when a
/// joint turns round, as motion-capture solvers write them and as learning and curve editors
/// need them.
inline std::array<double, 3> continuous_euler(const Mat3& r, std::array<Axis, 3> order,
                                              const std::array<double, 3>& p) noexcept {
  const std::array<double, 3> a = to_euler(r, order);
  const std::array<double, 3> x{unwrap_degrees(a[0], p[0]), unwrap_degrees(a[1], p[1]), unwrap_degrees(a[2], p[2])};
  const std::array<double, 3> y{unwrap_degrees(a[0] + 180.0, p[0]), unwrap_degrees(180.0 - a[1], p[1]),
                                unwrap_degrees(a[2] + 180.0, p[2])};
  auto dist = [&](const std::array<double, 3>& v) {
    return std::abs(v[0] - p[0]) + std::abs(v[1] - p[1]) + std::abs(v[2] - p[2]);
  };
  return dist(y) < dist(x) ? y : x;
}

/// Angle in degrees of the rotation that takes `a` to `b` (both proper rotations). From the
/// Frobenius distance, |A - B| = 2 sqrt(2) sin(angle / 2), which stays accurate for tiny
/// angles where acos of the trace would bottom out at about 1e-6 degrees.
inline double rotation_angle_between(const Mat3& a, const Mat3& b) noexcept {
  double sq = 0.0;
  for (std::size_t i = 0; i < 9; ++i) sq += (a.m[i] - b.m[i]) * (a.m[i] - b.m[i]);
  double s = std::sqrt(sq) / (2.0 * std::numbers::sqrt2);
  s = s > 1.0 ? 1.0 : s;
  return 2.0 * std::asin(s) * kRadToDeg;
}

/// The third principal axis, given two distinct ones.
inline Axis missing_axis(Axis a, Axis b) noexcept {
  return static_cast<Axis>(3 - static_cast<int>(a) - static_cast<int>(b));
}

}  // namespace detail

inline Clip asf_to_bvh(const Skeleton& asf, const Motion& m) {
  detail::check_motion_matches(asf, m);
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
    r.absolute_translation = true;  // as parse_bvh reads it back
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
  out.skeleton = detail::build_converted(raw);
  out.motion = Motion(m.frames(), out.skeleton.dof_count(), m.frame_time());
  constexpr std::array<Axis, 3> kZyx{Axis::z, Axis::y, Axis::x};
  std::vector<std::array<double, 3>> previous(asf.joint_count(), {0.0, 0.0, 0.0});
  for (std::size_t f = 0; f < m.frames(); ++f) {
    const std::span<const double> src = m.frame(f);
    const std::span<double> dst = out.motion.frame(f);
    for (std::size_t i = 0; i < asf.joint_count(); ++i) {
      const Joint& j = asf.joint(i);
      if (j.end_site) continue;
      std::size_t d = out.skeleton.joint(i).first_dof;
      if (positions[i]) {
        // BVH position channels replace the offset, so they carry offset + translation.
        const Vec3 t = local_position(j, src);
        dst[d++] = t.x;
        dst[d++] = t.y;
        dst[d++] = t.z;
      }
      // R = C * M * C^T is the whole local rotation; BVH expresses it as Rz * Ry * Rx, with
      // angles that continue the previous frame's.
      const std::array<double, 3> zyx = detail::continuous_euler(local_rotation(j, src), kZyx, previous[i]);
      previous[i] = zyx;
      dst[d++] = zyx[0];
      dst[d++] = zyx[1];
      dst[d] = zyx[2];
    }
  }
  return out;
}

namespace detail {

/// bvh_to_asf for a skeleton without a dummy root and without non-root position channels.
inline Clip bvh_to_asf_plain(const Skeleton& bvh, const Motion& m) {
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
      // ASF adds the root's translations to `position`; where a BVH position channel
      // replaces the OFFSET, the ASF position on that axis is 0 and the value carries it all.
      if (j.absolute_translation) {
        for (std::uint8_t d = 0; d < j.dof_count; ++d)
          if (!is_rotation(j.dofs[d])) r.offset[static_cast<int>(dof_axis(j.dofs[d]))] = 0.0;
      }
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
        if (!detail::finite3(j.offset - bone_p) || !std::isfinite(mid.length)) {
          throw conversion_error("joint '" + j.name + "' of skeleton '" + bvh.name() +
                                     "' is too far from the end of its parent's bone: the distance overflows",
                                 conversion_error::Side::source, k, conversion_error::Part::offset);
        }
        attach = static_cast<std::int32_t>(raw.joints.size());
        raw.joints.push_back(std::move(mid));
      }
      const RawJoint& host = raw.joints[static_cast<std::size_t>(attach)];
      r.parent = attach;
      r.offset = detail::bone_end(host);
      r.name = j.end_site ? host.name + "_end" : j.name;
      if (j.end_site) r.axis_degrees = Vec3{};
    }
    if (!j.end_site && k != 0 && primary[k]) {
      detail::set_bone(r, joints[*primary[k]].offset);
      if (!std::isfinite(r.length)) {
        const Joint& child = joints[*primary[k]];
        throw conversion_error("the bone of joint '" + j.name + "' of skeleton '" + bvh.name() + "', up to " +
                                   (child.end_site ? std::string("its end site") : "joint '" + child.name + "'") +
                                   ", is too long: its length overflows",
                               conversion_error::Side::source, *primary[k], conversion_error::Part::offset);
      }
    }

    // DOFs: translations (root only) in their order, then rotations reversed so that the
    // first-applied-first reading gives the same matrix M as BVH's matrix order.
    if (j.parent >= 0 && detail::has_translation(j)) {
      throw conversion_error("joint '" + j.name + "' of skeleton '" + bvh.name() +
                                 "' has position channels, which ASF allows only on the root",
                             conversion_error::Side::source, k, conversion_error::Part::channels);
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
  out.skeleton = detail::build_converted(raw);
  DEEPSIG_ASSERT(out.skeleton.dof_count() == source_dof.size());
  out.motion = Motion(m.frames(), source_dof.size(), m.frame_time());
  for (std::size_t f = 0; f < m.frames(); ++f) {
    const std::span<const double> src = m.frame(f);
    const std::span<double> dst = out.motion.frame(f);
    for (std::size_t d = 0; d < source_dof.size(); ++d) dst[d] = src[source_dof[d]];
  }
  return out;
}

}  // namespace detail

inline Clip bvh_to_asf(const Skeleton& bvh, const Motion& m) {
  detail::check_motion_matches(bvh, m);
  bool plain = !detail::droppable_root(bvh, m);
  for (std::size_t k = 1; k < bvh.joint_count() && plain; ++k) plain = !detail::has_translation(bvh.joint(k));
  if (plain) return detail::bvh_to_asf_plain(bvh, m);
  const Clip simple = simplify_bvh_rig(bvh, m);
  // Errors index the joints of `bvh`: after a dropped root, joint k of `simple` is k + 1.
  const std::size_t shift = bvh.joint_count() - simple.skeleton.joint_count();
  try {
    return detail::bvh_to_asf_plain(simple.skeleton, simple.motion);
  } catch (const conversion_error& e) {
    throw conversion_error(e.what(), e.skeleton(),
                           e.joint() == conversion_error::kNoJoint ? e.joint() : e.joint() + shift, e.part());
  }
}

inline Motion transfer_motion(const Skeleton& from, const Motion& m, const Skeleton& to,
                              TransferReport* report) {
  detail::check_motion_matches(from, m);
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  const std::size_t n = to.joint_count();
  auto takes_dofs = [&](std::size_t i) { return !to.joint(i).end_site && to.joint(i).dof_count > 0; };
  // Each joint of `to` with DOFs takes its motion from the joint of `from` with its name.
  std::vector<std::size_t> source(n, kNone);
  for (std::size_t i = 1; i < n; ++i) {
    if (!takes_dofs(i)) continue;
    if (const auto k = from.find_joint(to.joint(i).name)) source[i] = *k;
  }
  // The root of `to`: by name, else the root of `from`, unless that root is a dummy that stays
  // at rest (see the contract in convert.hpp).
  bool resting_root = false;
  if (takes_dofs(0)) {
    if (const auto k = from.find_joint(to.joint(0).name)) {
      source[0] = *k;
    } else {
      bool root_taken = false;
      for (std::size_t i = 1; i < n; ++i) root_taken = root_taken || source[i] == 0;
      std::size_t children = 0, child = kNone;
      for (std::size_t i = 1; i < n; ++i) {
        if (to.joint(i).parent != 0) continue;
        ++children;
        child = i;
      }
      if (root_taken) {
        resting_root = true;
      } else if (children == 1 && takes_dofs(child) && source[child] == kNone) {
        source[child] = 0;
        resting_root = true;
      } else {
        source[0] = 0;
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!takes_dofs(i) || source[i] != kNone || (i == 0 && resting_root)) continue;
    const Joint& t = to.joint(i);
    throw conversion_error("joint '" + t.name + "' of skeleton '" + to.name() + "' has DOFs but skeleton '" +
                               from.name() + "' has no joint of that name",
                           conversion_error::Side::target, i, conversion_error::Part::joint);
  }
  // For each driven joint of `to`, the nearest driven ancestor (kNone: none) and where the
  // joint's parent sits in that ancestor's frame: the joints in between do not move (no DOFs,
  // or the resting root), so that is the sum of their offsets.
  std::vector<std::size_t> anchor(n, kNone);
  std::vector<Vec3> between(n);
  // Whether the joint's placement is the source joint's own local one (same parent on both
  // sides), or must be derived from world transforms of `from`.
  std::vector<bool> direct(n, false);
  bool need_world = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (source[i] == kNone) continue;
    std::int32_t a = to.joint(i).parent;
    while (a >= 0 && source[static_cast<std::size_t>(a)] == kNone) {
      between[i] = between[i] + to.joint(static_cast<std::size_t>(a)).offset;
      a = to.joint(static_cast<std::size_t>(a)).parent;
    }
    anchor[i] = a >= 0 ? static_cast<std::size_t>(a) : kNone;
    const std::int32_t source_parent = from.joint(source[i]).parent;
    direct[i] = a == to.joint(i).parent &&
                (a < 0 ? source_parent < 0
                       : source_parent == static_cast<std::int32_t>(source[static_cast<std::size_t>(a)]));
    need_world = need_world || !direct[i];
  }
  TransferReport local;
  TransferReport& rep = report != nullptr ? *report : local;
  rep = TransferReport{};
  // Source joints that move in some frame but have nowhere to go (DOFs that are zero in
  // every frame, like the hip joints of an ASF-made BVH, lose nothing). A joint between a
  // matched joint and the source of its anchor is carried by that joint's placement.
  std::vector<bool> used(from.joint_count(), false);
  for (std::size_t i = 0; i < n; ++i) {
    if (source[i] == kNone) continue;
    used[source[i]] = true;
    const std::int32_t stop = anchor[i] == kNone ? -1 : static_cast<std::int32_t>(source[anchor[i]]);
    for (std::int32_t k = from.joint(source[i]).parent; k >= 0 && k != stop; k = from.joint(static_cast<std::size_t>(k)).parent)
      used[static_cast<std::size_t>(k)] = true;
  }
  for (std::size_t k = 0; k < from.joint_count(); ++k) {
    const Joint& j = from.joint(k);
    if (j.end_site || j.dof_count == 0 || used[k]) continue;
    bool moves = false;
    for (std::size_t f = 0; f < m.frames() && !moves; ++f)
      for (std::uint8_t d = 0; d < j.dof_count; ++d) moves = moves || m(f, j.first_dof + d) != 0.0;
    if (moves) rep.unmatched_joints.push_back(j.name);
  }
  Motion out(m.frames(), to.dof_count(), m.frame_time());
  // Each joint's angles of the previous frame, in decomposition order (zeros before frame 0).
  std::vector<std::array<double, 3>> previous(n, {0.0, 0.0, 0.0});
  std::vector<JointTransform> world(need_world ? from.joint_count() : 0);
  for (std::size_t f = 0; f < m.frames(); ++f) {
    const std::span<const double> src = m.frame(f);
    const std::span<double> dst = out.frame(f);
    if (need_world) forward_kinematics(from, src, std::span<JointTransform>(world));
    for (std::size_t i = 0; i < n; ++i) {
      if (source[i] == kNone) continue;
      const Joint& t = to.joint(i);
      const Joint& s = from.joint(source[i]);
      // The source joint's placement relative to the source of the target's anchor: its own
      // offset + translation and local rotation when the parents agree, else from the world
      // transforms (rest-frame rotations, so R_a^T R_s is the relative one).
      Vec3 placed;
      Mat3 rotated;
      if (direct[i]) {
        placed = local_position(s, src);
        rotated = local_rotation(s, src);
      } else if (anchor[i] == kNone) {
        placed = world[source[i]].position - between[i];
        rotated = world[source[i]].rotation;
      } else {
        const JointTransform& a = world[source[anchor[i]]];
        const Mat3 inverse = a.rotation.transposed();
        placed = inverse * (world[source[i]].position - a.position) - between[i];
        rotated = inverse * world[source[i]].rotation;
      }
      // Translation: the local position is the same in both skeletons (an absolute position
      // DOF is the position itself, an ASF one what it adds to the offset).
      const Vec3 pos = t.absolute_translation ? placed : placed - t.offset;
      if (!detail::finite3(pos)) {
        throw conversion_error("frame " + std::to_string(f + 1) + ": the position of joint '" + s.name +
                                   "' of skeleton '" + from.name() + "' overflows in skeleton '" + to.name() + "'",
                               conversion_error::Side::source, source[i], conversion_error::Part::channels);
      }
      for (std::uint8_t d = 0; d < t.dof_count; ++d)
        if (!is_rotation(t.dofs[d])) dst[t.first_dof + d] = pos[static_cast<int>(dof_axis(t.dofs[d]))];
      if (t.rotation_count == 0) continue;
      // Rotation: C_t M_t C_t^T == C_s M_s C_s^T, so M_t = C_t^T R C_t, decomposed about the
      // target's own axes in its own order (rotation_order is the matrix-product order).
      // Angles continue the previous frame's (see continuous_euler).
      const Mat3 r = t.axis.transposed() * rotated * t.axis;
      std::array<Axis, 3> axes{};
      for (std::uint8_t q = 0; q < t.rotation_count; ++q) axes[q] = dof_axis(t.dofs[t.rotation_order[q]]);
      std::array<double, 3> angles{};
      if (t.rotation_count == 3) {
        angles = detail::continuous_euler(r, axes, previous[i]);
      } else if (t.rotation_count == 2) {
        // The missing axis goes in the middle: its angle (zero when the motion fits) then
        // never sits at gimbal lock, and the outer two are exact.
        const std::array<Axis, 3> order{axes[0], detail::missing_axis(axes[0], axes[1]), axes[1]};
        const std::array<double, 3> e = to_euler(r, order);
        // Only to_euler's triple keeps the missing middle angle near zero, so the outer two
        // are unwrapped one by one instead of switching triples.
        angles = {detail::unwrap_degrees(e[0], previous[i][0]), detail::unwrap_degrees(e[2], previous[i][1]), 0.0};
      } else {
        // One axis: the best-fitting angle about it.
        const int a = static_cast<int>(axes[0]);
        const int b = (a + 1) % 3;
        const int c = (a + 2) % 3;
        angles = {detail::unwrap_degrees(std::atan2(r(c, b) - r(b, c), r(b, b) + r(c, c)) * kRadToDeg, previous[i][0]),
                  0.0, 0.0};
      }
      previous[i] = angles;
      for (std::uint8_t q = 0; q < t.rotation_count; ++q) dst[t.first_dof + t.rotation_order[q]] = angles[q];
      // local_rotation is the whole C M C^T of a joint.
      const double residual = detail::rotation_angle_between(local_rotation(t, dst), rotated);
      if (residual > rep.max_residual_degrees) {
        rep.max_residual_degrees = residual;
        rep.worst_joint = t.name;
        rep.worst_frame = f;
      }
    }
  }
  return out;
}

inline Clip bvh_to_asf(const Skeleton& bvh, const Motion& m, const Skeleton& asf, TransferReport* report) {
  Clip out;
  out.motion = transfer_motion(bvh, m, asf, report);
  out.skeleton = asf;
  return out;
}

DEEPSIG_END_NAMESPACE
