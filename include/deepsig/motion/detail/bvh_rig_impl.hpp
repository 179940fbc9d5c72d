// deepsig: implementation of simplify_bvh_rig (motion/convert.hpp). Include motion/convert.hpp instead.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/math/vec.hpp"
#include "deepsig/motion/fk.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

/// The BVH CHANNELS name of a DOF ("Xposition", ..., "Zrotation"), as users see it in the file.
inline std::string bvh_channel_name(DofKind k) {
  constexpr std::array<std::string_view, 3> axes{"X", "Y", "Z"};
  return std::string(axes[static_cast<std::size_t>(dof_axis(k))]) + (is_rotation(k) ? "rotation" : "position");
}

/// Whether the root of `s` is a dummy simplify_bvh_rig drops: exactly one child, not an end
/// site and with position channels, and every rotation DOF of the root zero in every frame
/// (its translations may move);
/// a clip needs at least one frame.
inline bool droppable_root(const Skeleton& s, const Motion& m) noexcept {
  // Without frames nothing shows that the root is a dummy (rather than a real root at rest).
  if (s.joint_count() < 2 || m.frames() == 0) return false;
  std::size_t children = 0;
  for (std::size_t k = 1; k < s.joint_count(); ++k) children += s.joint(k).parent == 0 ? 1 : 0;
  if (children != 1 || s.joint(1).parent != 0 || s.joint(1).end_site) return false;
  // Only a child with position channels needs its parent gone (it then carries the root
  // motion, as Hips does below joint_Root); a root above a rotating-only child is a real root.
  bool child_translates = false;
  for (const DofKind k : s.joint(1).dof_kinds()) child_translates = child_translates || !is_rotation(k);
  if (!child_translates) return false;
  const Joint& r = s.joint(0);
  for (std::uint8_t d = 0; d < r.dof_count; ++d) {
    if (!is_rotation(r.dofs[d])) continue;
    for (std::size_t f = 0; f < m.frames(); ++f)
      if (m(f, r.first_dof + d) != 0.0) return false;
  }
  return true;
}

}  // namespace detail

inline Clip simplify_bvh_rig(const Skeleton& bvh, const Motion& m, RigSimplification* report) {
  if (m.dofs() != bvh.dof_count()) {
    throw conversion_error("the motion has " + std::to_string(m.dofs()) + " values per frame but skeleton '" +
                           bvh.name() + "' has " + std::to_string(bvh.dof_count()) + " DOFs");
  }
  RigSimplification local;
  RigSimplification& rep = report != nullptr ? *report : local;
  rep = RigSimplification{};
  const std::size_t n = bvh.joint_count();
  const bool drop = detail::droppable_root(bvh, m);
  const std::size_t first = drop ? 1 : 0;  // the joint of `bvh` that becomes the root

  RawSkeleton raw;
  raw.name = bvh.name();
  raw.format = bvh.format();
  raw.length_unit = bvh.length_unit();
  raw.mass_unit = bvh.mass_unit();
  raw.joints.reserve(n - first);
  // For each DOF of the result, the DOF of `bvh` it takes its value from; kMerged marks a
  // translation of the new root, whose value is the dropped root's and its child's local
  // positions summed on that axis (computed per frame below).
  constexpr std::size_t kMerged = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> columns;
  columns.reserve(bvh.dof_count());
  auto add_dof = [&](RawJoint& r, DofKind kind, const DofLimits& lim, bool limits, std::size_t column) {
    r.dofs.push_back(kind);
    if (limits) r.limits.push_back(lim);
    columns.push_back(column);
  };

  for (std::size_t k = first; k < n; ++k) {
    const Joint& j = bvh.joint(k);
    RawJoint r;
    r.name = j.name;
    r.parent = k == first ? -1 : j.parent - static_cast<std::int32_t>(first);
    r.offset = j.offset;
    r.axis_degrees = j.axis_degrees;
    r.axis_order = j.axis_order;
    r.convention = j.convention;
    r.absolute_translation = j.absolute_translation;
    r.end_site = j.end_site;
    if (bvh.format() == SourceFormat::asf) {
      r.direction = j.direction;
      r.length = j.length;
    }  // else build_skeleton recomputes the bone from the (possibly new) first child offset
    bool limits = false;
    for (std::uint8_t d = 0; d < j.dof_count; ++d)
      limits = limits || j.limits[d].lo != -std::numeric_limits<double>::infinity() ||
               j.limits[d].hi != std::numeric_limits<double>::infinity();

    if (k == first) {
      if (drop) {
        // The dropped root R never rotates, so the world position of this joint C is
        // p_R + p_C (their local positions, motion/fk.hpp), and its rotation is C's own. The
        // new root takes C's DOFs, and first a translation for each axis on which only R
        // moves; its position DOFs carry p_R + p_C, replacing the offset on their axes, and
        // its offset is the rest pose's p_R + p_C.
        const Joint& root = bvh.joint(0);
        const std::vector<double> rest = rest_frame(bvh);
        r.offset = local_position(root, rest) + local_position(j, rest);
        r.absolute_translation = true;
        std::array<bool, 3> root_moves{};
        for (std::uint8_t d = 0; d < root.dof_count; ++d) {
          if (is_rotation(root.dofs[d])) continue;
          bool moves = false;
          const std::size_t col = root.first_dof + d;
          for (std::size_t f = 1; f < m.frames() && !moves; ++f) moves = m(f, col) != m(0, col);
          root_moves[static_cast<std::size_t>(dof_axis(root.dofs[d]))] = moves;
        }
        std::array<bool, 3> child_t{};
        for (std::uint8_t d = 0; d < j.dof_count; ++d)
          if (!is_rotation(j.dofs[d])) child_t[static_cast<std::size_t>(dof_axis(j.dofs[d]))] = true;
        for (std::size_t a = 0; a < 3; ++a) {
          if (root_moves[a] && !child_t[a]) add_dof(r, static_cast<DofKind>(a), DofLimits{}, limits, kMerged);
        }
        for (std::uint8_t d = 0; d < j.dof_count; ++d) {
          add_dof(r, j.dofs[d], j.limits[d], limits, is_rotation(j.dofs[d]) ? j.first_dof + d : kMerged);
        }
        // An axis the new root has no DOF for keeps p_R + p_C of frame 1 (it is constant).
        if (m.frames() > 0) {
          const Vec3 p = local_position(root, m.frame(0)) + local_position(j, m.frame(0));
          for (std::size_t a = 0; a < 3; ++a)
            if (!child_t[a] && !root_moves[a]) r.offset[static_cast<int>(a)] = p[static_cast<int>(a)];
        }
        rep.dropped_root = root.name;
      } else {
        for (std::uint8_t d = 0; d < j.dof_count; ++d) add_dof(r, j.dofs[d], j.limits[d], limits, j.first_dof + d);
      }
      raw.joints.push_back(std::move(r));
      continue;
    }

    // A non-root joint: a position channel that is constant over the clip moves into the
    // offset (at the middle of its range); one that varies cannot be expressed in ASF.
    // "Constant" is measured against the size of the joint's placement, |OFFSET| plus the
    // length of its frame-1 position vector: every frame's value is within
    // kConstantChannelTolerance times that (at least 1) of frame 1's.
    Vec3 first_t;
    for (std::uint8_t d = 0; d < j.dof_count; ++d)
      if (!is_rotation(j.dofs[d]) && m.frames() > 0) first_t[static_cast<int>(dof_axis(j.dofs[d]))] = m(0, j.first_dof + d);
    const double scale = (std::max)(1.0, norm(j.offset) + norm(first_t));
    const double tol = kConstantChannelTolerance * scale;
    for (std::uint8_t d = 0; d < j.dof_count; ++d) {
      const std::size_t col = j.first_dof + d;
      if (is_rotation(j.dofs[d])) {
        add_dof(r, j.dofs[d], j.limits[d], limits, col);
        continue;
      }
      double lo = 0.0, hi = 0.0;
      std::size_t worst_frame = 0;
      double worst = 0.0;
      for (std::size_t f = 0; f < m.frames(); ++f) {
        const double v = m(f, col);
        lo = f == 0 ? v : (std::min)(lo, v);
        hi = f == 0 ? v : (std::max)(hi, v);
        const double dev = std::abs(v - m(0, col));
        if (dev > worst) {
          worst = dev;
          worst_frame = f;
        }
      }
      if (worst > tol) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.6g", worst);
        throw conversion_error("joint '" + j.name + "' of skeleton '" + bvh.name() + "': its channel " +
                                   detail::bvh_channel_name(j.dofs[d]) + " varies (by " + buf + " from frame 1 to frame " +
                                   std::to_string(worst_frame + 1) +
                                   "), and ASF allows moving positions only on the root",
                               conversion_error::Side::source, k, conversion_error::Part::channels);
      }
      // A BVH position channel replaces its axis of the OFFSET; an ASF-style one adds to it.
      const double value = 0.5 * (lo + hi);
      double& axis = r.offset[static_cast<int>(dof_axis(j.dofs[d]))];
      axis = j.absolute_translation ? value : axis + value;
      if (!std::isfinite(axis)) {
        throw conversion_error("joint '" + j.name + "' of skeleton '" + bvh.name() + "': its offset plus its constant " +
                                   detail::bvh_channel_name(j.dofs[d]) + " overflows",
                               conversion_error::Side::source, k, conversion_error::Part::channels);
      }
      rep.folded_channels.push_back(j.name + "." + detail::bvh_channel_name(j.dofs[d]));
    }
    raw.joints.push_back(std::move(r));
  }

  Clip out;
  try {
    out.skeleton = build_skeleton(raw);
  } catch (const skeleton_error& e) {
    throw conversion_error(std::string("the simplified skeleton is not valid: ") + e.what());
  }
  DEEPSIG_ASSERT(out.skeleton.dof_count() == columns.size());
  out.motion = Motion(m.frames(), columns.size(), m.frame_time());
  const Joint& new_root = out.skeleton.joint(0);
  for (std::size_t f = 0; f < m.frames(); ++f) {
    const std::span<const double> src = m.frame(f);
    const std::span<double> dst = out.motion.frame(f);
    Vec3 merged;
    if (drop) merged = local_position(bvh.joint(0), src) + local_position(bvh.joint(1), src);
    for (std::size_t d = 0; d < columns.size(); ++d) {
      dst[d] = columns[d] != kMerged ? src[columns[d]]
                                     : merged[static_cast<int>(dof_axis(new_root.dofs[d - new_root.first_dof]))];
    }
  }
  if (drop) {
    const Joint& root = out.skeleton.joint(0);
    for (std::uint8_t d = 0; d < root.dof_count; ++d) {
      if (is_rotation(root.dofs[d])) continue;
      for (std::size_t f = 0; f < m.frames(); ++f) {
        if (!std::isfinite(out.motion(f, root.first_dof + d))) {
          throw conversion_error("frame " + std::to_string(f + 1) + ": the position of joint '" + root.name +
                                     "' of skeleton '" + bvh.name() + "' overflows once its parent '" +
                                     rep.dropped_root + "' is dropped",
                                 conversion_error::Side::source, 1, conversion_error::Part::channels);
        }
      }
    }
  }
  return out;
}

DEEPSIG_END_NAMESPACE
