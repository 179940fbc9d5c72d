// Shared helpers for the forward-kinematics, conversion and layout tests: seeded random
// skeletons in the ASF and BVH styles, random motions, and FK comparisons.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "deepsig/motion/fk.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

namespace kin_test {

using namespace deepsig;

/// The corpus root (env DEEPSIG_DATA), or nullopt when the corpus tests should skip.
inline std::optional<std::filesystem::path> data_dir() {
  const char* d = std::getenv("DEEPSIG_DATA");
  if (d == nullptr || *d == '\0') return std::nullopt;
  return std::filesystem::path(d);
}

inline RawJoint joint(std::string name, std::int32_t parent, Vec3 offset, std::vector<DofKind> dofs = {},
                      RotationConvention conv = RotationConvention::first_applied_first) {
  RawJoint j;
  j.name = std::move(name);
  j.parent = parent;
  j.offset = offset;
  j.dofs = std::move(dofs);
  j.convention = conv;
  return j;
}

inline RawJoint end_site(std::string name, std::int32_t parent, Vec3 offset) {
  RawJoint j = joint(std::move(name), parent, offset);
  j.end_site = true;
  return j;
}

// Names built with append: GCC 12 warns (-Wrestrict, a false positive) on "literal" + string.
inline std::string numbered(const char* prefix, long long n) {
  std::string s(prefix);
  s.append(std::to_string(n));
  return s;
}

inline double uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

inline Vec3 random_vec(std::mt19937& rng, double lo, double hi) {
  return {uniform(rng, lo, hi), uniform(rng, lo, hi), uniform(rng, lo, hi)};
}

/// A random subset (possibly empty) of rx ry rz in a random order.
inline std::vector<DofKind> random_rotations(std::mt19937& rng, bool at_least_one) {
  std::vector<DofKind> all{DofKind::rx, DofKind::ry, DofKind::rz};
  std::shuffle(all.begin(), all.end(), rng);
  const int lo = at_least_one ? 1 : 0;
  const int count = std::uniform_int_distribution<int>(lo, 3)(rng);
  all.resize(static_cast<std::size_t>(count));
  return all;
}

/// An ASF-style skeleton: every child starts at its parent's bone end (offset = parent
/// direction * length, root children at 0), random axis rotations and axis orders, random
/// DOF subsets, "<bone>_end" end sites on leaves. `joints` bones plus the root.
inline RawSkeleton random_asf(std::uint32_t seed, int bones = 14) {
  std::mt19937 rng(seed);
  RawSkeleton raw;
  raw.name = numbered("asf", seed);
  raw.format = SourceFormat::asf;
  raw.length_unit = 0.45;
  RawJoint root = joint("root", -1, random_vec(rng, -1, 1),
                        {DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rx, DofKind::ry, DofKind::rz});
  root.axis_degrees = random_vec(rng, -40, 40);
  raw.joints.push_back(root);
  std::vector<std::int32_t> parents;
  for (int b = 0; b < bones; ++b) {
    // Parent: the root or an earlier bone, so the tree branches.
    const auto parent = static_cast<std::int32_t>(std::uniform_int_distribution<int>(0, b)(rng));
    RawJoint j = joint(numbered("bone", b), parent, {}, random_rotations(rng, false));
    std::array<Axis, 3> order{Axis::x, Axis::y, Axis::z};
    std::shuffle(order.begin(), order.end(), rng);
    j.axis_order = order;
    j.axis_degrees = random_vec(rng, -180, 180);
    const Vec3 dir = random_vec(rng, -1, 1);
    j.length = uniform(rng, 0.5, 3.0);
    j.direction = dir * (1.0 / norm(dir));
    const RawJoint& p = raw.joints[static_cast<std::size_t>(parent)];
    j.offset = parent == 0 ? Vec3{} : p.direction * p.length;
    raw.joints.push_back(j);
  }
  // End sites for leaves, appended last (parents still precede children).
  const std::size_t count = raw.joints.size();
  for (std::size_t i = 1; i < count; ++i) {
    bool leaf = true;
    for (std::size_t c = 1; c < count; ++c) leaf = leaf && raw.joints[c].parent != static_cast<std::int32_t>(i);
    if (leaf) {
      raw.joints.push_back(end_site(raw.joints[i].name + "_end", static_cast<std::int32_t>(i),
                                    raw.joints[i].direction * raw.joints[i].length));
    }
  }
  return raw;
}

/// A BVH-style skeleton: identity axes, matrix-order channels in random orders, siblings at
/// different offsets, a root at a nonzero offset with root children at nonzero offsets, end
/// sites on some leaves, one leaf without an end site and (when `mixed_end_site`) a joint
/// that has both a joint child and an end site.
inline RawSkeleton random_bvh(std::uint32_t seed, int joints = 14, bool mixed_end_site = true) {
  std::mt19937 rng(seed);
  RawSkeleton raw;
  raw.name = numbered("bvh", seed);
  raw.format = SourceFormat::bvh;
  std::vector<DofKind> root_dofs{DofKind::tx, DofKind::ty, DofKind::tz};
  for (DofKind k : random_rotations(rng, true)) root_dofs.push_back(k);
  raw.joints.push_back(joint("Hips", -1, random_vec(rng, -5, 5), root_dofs, RotationConvention::matrix_order));
  for (int b = 0; b < joints; ++b) {
    const auto parent = static_cast<std::int32_t>(std::uniform_int_distribution<int>(0, b)(rng));
    raw.joints.push_back(joint(numbered("J", b), parent, random_vec(rng, -10, 10),
                               random_rotations(rng, false), RotationConvention::matrix_order));
  }
  // Leaves: alternate End Site and none; optionally one inner joint gets an end site too.
  const std::size_t count = raw.joints.size();
  bool skipped = false;
  bool mixed_done = !mixed_end_site;
  for (std::size_t i = 1; i < count; ++i) {
    bool leaf = true;
    for (std::size_t c = 1; c < count; ++c) leaf = leaf && raw.joints[c].parent != static_cast<std::int32_t>(i);
    bool add = false;
    if (leaf) {
      add = skipped;   // the first leaf keeps no End Site at all
      skipped = true;
    } else if (!mixed_done) {
      add = true;      // an inner joint with an End Site besides its joint children
      mixed_done = true;
    }
    if (add) {
      raw.joints.push_back(end_site(raw.joints[i].name + "_end", static_cast<std::int32_t>(i),
                                    random_vec(rng, -4, 4)));
    }
  }
  // build_skeleton needs parents before children, which appending end sites keeps; a depth-
  // first order is not required by the builder.
  return raw;
}

/// A random frame: translations in [-20, 20], rotations in [-180, 180] degrees.
inline Motion random_motion(const Skeleton& s, std::size_t frames, std::uint32_t seed) {
  std::mt19937 rng(seed);
  Motion m(frames, s.dof_count(), 1.0 / 120.0);
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t d = 0; d < s.dof_count(); ++d) {
      m(f, d) = is_rotation(s.dof_kind(d)) ? uniform(rng, -180, 180) : uniform(rng, -20, 20);
    }
  }
  return m;
}

inline double distance(Vec3 a, Vec3 b) { return norm(a - b); }

inline double max_abs_diff(const Mat3& a, const Mat3& b) {
  double e = 0.0;
  for (std::size_t i = 0; i < 9; ++i) e = (std::max)(e, std::abs(a.m[i] - b.m[i]));
  return e;
}

/// Largest position difference over all frames between joint `a[i]` of skeleton sa and joint
/// `map[i]` of skeleton sb (map[i] < 0: skipped).
inline double max_position_error(const Skeleton& sa, const Motion& ma, const Skeleton& sb, const Motion& mb,
                                 const std::vector<std::int64_t>& map) {
  EXPECT_EQ(ma.frames(), mb.frames());
  std::vector<JointTransform> ta(sa.joint_count());
  std::vector<JointTransform> tb(sb.joint_count());
  double err = 0.0;
  for (std::size_t f = 0; f < ma.frames() && f < mb.frames(); ++f) {
    forward_kinematics(sa, ma.frame(f), std::span<JointTransform>(ta));
    forward_kinematics(sb, mb.frame(f), std::span<JointTransform>(tb));
    for (std::size_t i = 0; i < map.size(); ++i) {
      if (map[i] < 0) continue;
      err = (std::max)(err, distance(ta[i].position, tb[static_cast<std::size_t>(map[i])].position));
    }
  }
  return err;
}

/// Largest relative change of a bone's length over every frame: |pos(child) - pos(parent)|
/// against |offset(child)| (zero-length bones are compared absolutely).
inline double worst_bone_length_error(const Skeleton& s, const Motion& m) {
  const std::vector<Vec3> p = world_positions(s, m);
  const std::size_t n = s.joint_count();
  double worst = 0.0;
  for (std::size_t f = 0; f < m.frames(); ++f) {
    for (std::size_t j = 1; j < n; ++j) {
      const Joint& jt = s.joint(j);
      const double len = norm(jt.offset);
      const double d = norm(p[f * n + j] - p[f * n + static_cast<std::size_t>(jt.parent)]);
      worst = (std::max)(worst, std::abs(d - len) / (len > 0 ? len : 1.0));
    }
  }
  return worst;
}

}  // namespace kin_test
