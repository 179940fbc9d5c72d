// deepsig: skeletons, raw (as parsed) and runtime (validated, immutable).
//
// Following ozz-animation's offline/runtime split, parsers produce a forgiving
// `RawSkeleton`; `build_skeleton` validates it once and produces a `Skeleton` that the rest of
// the library trusts. Both ASF and BVH map onto the same joint model:
//
//   * A joint sits at the start of a bone. Its `offset` is the vector from the parent joint,
//     expressed in the parent's frame before the parent's motion rotation is applied (BVH
//     OFFSET; for ASF the parent bone's direction * length).
//   * The local transform of joint j for one frame is
//         T(p) * C * M * C^T
//     where C is the ASF `axis` rotation (identity for BVH) and M the product of the joint's
//     rotation DOFs in `rotation_order` (see Joint). World transforms chain from the root.
//   * The local position p depends on `Joint::absolute_translation`. ASF joints (false) add
//     their tx/ty/tz values to the offset: p = offset + translation. BVH joints (true) take
//     the value of each position channel they have in place of that axis of OFFSET, as
//     MotionBuilder, Blender and three.js read BVH: a rig that lists position channels on
//     every joint repeats the OFFSET in them, and adding would double every bone. The rest
//     pose of such a joint is its OFFSET (`rest_frame` in motion/fk.hpp).
//   * ASF leaf bones and BVH `End Site`s become joints with `end_site == true` and no DOFs,
//     so forward kinematics also yields the tip positions.
//
// Units are the file's: rotation DOFs are in degrees in every Motion (the readers convert
// radians), translations and offsets are in the file's length unit (`Skeleton::length_unit`
// records the ASF `:units length` value; for CMU, metres = value * 0.0254 / 0.45).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/math/vec.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// One degree of freedom: a translation or a rotation about a principal axis.
enum class DofKind : std::uint8_t { tx = 0, ty, tz, rx, ry, rz };

constexpr bool is_rotation(DofKind k) noexcept { return static_cast<int>(k) >= 3; }
constexpr Axis dof_axis(DofKind k) noexcept { return static_cast<Axis>(static_cast<int>(k) % 3); }
constexpr std::string_view dof_name(DofKind k) noexcept {
  constexpr std::array<std::string_view, 6> names{"tx", "ty", "tz", "rx", "ry", "rz"};
  return names[static_cast<std::size_t>(k)];
}

/// Which file format a skeleton came from (decides how it is written back by default).
enum class SourceFormat : std::uint8_t { unknown = 0, asf, bvh };

/// How a joint's listed rotation DOFs compose into its motion rotation M.
///  * `first_applied_first` (ASF/AMC): `dof rx ry rz` rotates about x first, so M = Rz Ry Rx.
///  * `matrix_order` (BVH): `Zrotation Yrotation Xrotation` means M = Rz Ry Rx, the product
///    in listed order (so the last listed is applied to a vector first).
enum class RotationConvention : std::uint8_t { first_applied_first, matrix_order };

struct DofLimits {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  friend constexpr bool operator==(const DofLimits&, const DofLimits&) = default;
};

/// A joint as a parser produces it. Nothing here is trusted until `build_skeleton`.
struct RawJoint {
  std::string name;
  std::int32_t parent = -1;  ///< index into RawSkeleton::joints, -1 for the root
  Vec3 offset;               ///< from the parent joint, in the parent's rest frame
  /// ASF `axis` angles in degrees, indexed by axis (x, y, z), applied in `axis_order` (the
  /// file's letters, first applied first: "XYZ" gives C = Rz Ry Rx). Zero for BVH.
  Vec3 axis_degrees;
  std::array<Axis, 3> axis_order{Axis::x, Axis::y, Axis::z};
  std::vector<DofKind> dofs;       ///< in the order a frame lists their values
  std::vector<DofLimits> limits;   ///< empty, or one per DOF
  RotationConvention convention = RotationConvention::first_applied_first;
  bool end_site = false;
  /// Position DOFs replace the offset on their axes (BVH) instead of adding to it (ASF); see
  /// the header comment.
  bool absolute_translation = false;
  /// The bone from this joint to its end (ASF direction and length). Parsers of formats
  /// without it (BVH) leave length at 0; the builder fills it in from the first child.
  Vec3 direction;
  double length = 0.0;
};

struct RawSkeleton {
  std::string name;
  SourceFormat format = SourceFormat::unknown;
  double length_unit = 1.0;  ///< ASF `:units length` (file units per inch / ...), 1 for BVH
  double mass_unit = 1.0;    ///< ASF `:units mass`
  std::vector<RawJoint> joints;  ///< parents before children; joints[0] is the root
};

/// Most joints a file reader accepts in one skeleton: parse_bvh counts every ROOT, JOINT and
/// End Site (kBvhMaxJoints), parse_asf every bone of :bonedata (the end sites it adds come on
/// top). Real skeletons have tens to a few hundred joints; the cap bounds the time and memory
/// a hostile file can cost. build_skeleton itself has no cap (it is linear in the joints).
inline constexpr std::size_t kMaxFileJoints = 10000;

/// A validated joint of a runtime Skeleton.
struct Joint {
  std::string name;
  std::int32_t parent = -1;
  bool end_site = false;
  Vec3 offset;
  Mat3 axis;              ///< C, from axis_degrees/axis_order
  Vec3 axis_degrees;      ///< as given, for writing the ASF back
  std::array<Axis, 3> axis_order{Axis::x, Axis::y, Axis::z};
  std::uint32_t first_dof = 0;  ///< index of this joint's first DOF in a frame
  std::uint8_t dof_count = 0;
  std::array<DofKind, 6> dofs{};
  std::array<DofLimits, 6> limits{};
  /// Positions (0..dof_count-1) of the rotation DOFs in matrix-product order:
  /// M = R(dofs[rotation_order[0]]) * R(dofs[rotation_order[1]]) * ...
  std::array<std::uint8_t, 3> rotation_order{};
  std::uint8_t rotation_count = 0;
  RotationConvention convention = RotationConvention::first_applied_first;
  /// Position DOFs replace the offset on their axes (BVH) instead of adding to it (ASF).
  bool absolute_translation = false;
  Vec3 direction;  ///< unit bone direction (rest frame); zero for a zero-length bone
  double length = 0.0;

  [[nodiscard]] std::span<const DofKind> dof_kinds() const noexcept { return {dofs.data(), dof_count}; }
};

/// An immutable, validated skeleton. Joints are in depth-first order (parents first), so one
/// forward pass over `joints()` computes forward kinematics. Move-only in spirit but copyable
/// (it is small); all accessors are O(1) except the name look-ups, which are O(joints).
class Skeleton {
 public:
  Skeleton() = default;

  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] SourceFormat format() const noexcept { return format_; }
  [[nodiscard]] double length_unit() const noexcept { return length_unit_; }
  [[nodiscard]] double mass_unit() const noexcept { return mass_unit_; }
  [[nodiscard]] std::span<const Joint> joints() const noexcept { return joints_; }
  [[nodiscard]] const Joint& joint(std::size_t i) const noexcept {
    DEEPSIG_ASSERT(i < joints_.size());
    return joints_[i];
  }
  [[nodiscard]] std::size_t joint_count() const noexcept { return joints_.size(); }
  /// Number of joints that are not end sites (the "bones" a user counts).
  [[nodiscard]] std::size_t bone_count() const noexcept {
    return static_cast<std::size_t>(std::count_if(joints_.begin(), joints_.end(),
                                                  [](const Joint& j) { return !j.end_site; }));
  }
  /// Values per frame.
  [[nodiscard]] std::size_t dof_count() const noexcept { return dof_joint_.size(); }
  /// Joint owning DOF `d` and the DOF's kind.
  [[nodiscard]] std::size_t dof_joint(std::size_t d) const noexcept { return dof_joint_[d]; }
  [[nodiscard]] DofKind dof_kind(std::size_t d) const noexcept {
    const Joint& j = joints_[dof_joint_[d]];
    return j.dofs[d - j.first_dof];
  }
  /// "bone.kind", for example "lhumerus.rx".
  [[nodiscard]] std::string dof_label(std::size_t d) const {
    return joints_[dof_joint_[d]].name + "." + std::string(dof_name(dof_kind(d)));
  }

  /// Index of the (non end-site) joint called `name`, if any.
  [[nodiscard]] std::optional<std::size_t> find_joint(std::string_view name) const noexcept {
    for (std::size_t i = 0; i < joints_.size(); ++i)
      if (!joints_[i].end_site && joints_[i].name == name) return i;
    return std::nullopt;
  }
  /// Frame index of DOF `kind` of joint `name`, if the skeleton has it.
  [[nodiscard]] std::optional<std::size_t> find_dof(std::string_view name, DofKind kind) const noexcept {
    const auto j = find_joint(name);
    if (!j) return std::nullopt;
    const Joint& jt = joints_[*j];
    for (std::uint8_t k = 0; k < jt.dof_count; ++k)
      if (jt.dofs[k] == kind) return jt.first_dof + k;
    return std::nullopt;
  }

 private:
  friend Skeleton build_skeleton(const RawSkeleton& raw);
  std::string name_;
  SourceFormat format_ = SourceFormat::unknown;
  double length_unit_ = 1.0;
  double mass_unit_ = 1.0;
  std::vector<Joint> joints_;
  std::vector<std::uint32_t> dof_joint_;
};

/// The ASF axis rotation C for angles (x, y, z) in degrees applied in `order` (first applied
/// first): for order X,Y,Z this is Rz * Ry * Rx.
inline Mat3 axis_rotation(Vec3 degrees, std::array<Axis, 3> order) noexcept {
  return rotation(order[2], degrees[static_cast<int>(order[2])]) *
         rotation(order[1], degrees[static_cast<int>(order[1])]) *
         rotation(order[0], degrees[static_cast<int>(order[0])]);
}

/// Validates `raw` and builds the runtime skeleton.
/// Throws skeleton_error (message names the joint) when: there are no joints; joint 0 is not
/// the only root; a parent index does not precede its child; a name is empty or repeated; a
/// joint has more than 6 DOFs, a repeated DOF, more than 3 rotation DOFs, or a limits list
/// of the wrong length; an end site has DOFs or children; a value is not finite.
/// O(joints) expected time (names are checked with a hash table).
inline Skeleton build_skeleton(const RawSkeleton& raw) {
  auto fail = [&](const std::string& what) -> void {
    throw skeleton_error("skeleton '" + raw.name + "': " + what);
  };
  auto finite = [](Vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); };
  if (raw.joints.empty()) fail("has no joints");
  Skeleton s;
  s.name_ = raw.name;
  s.format_ = raw.format;
  s.length_unit_ = raw.length_unit;
  s.mass_unit_ = raw.mass_unit;
  s.joints_.reserve(raw.joints.size());
  std::unordered_set<std::string_view> names;  // of the joints that are not end sites
  names.reserve(raw.joints.size());
  std::uint32_t dof = 0;
  for (std::size_t i = 0; i < raw.joints.size(); ++i) {
    const RawJoint& r = raw.joints[i];
    const std::string who = "joint '" + r.name + "'";
    if (i == 0 && r.parent != -1) fail(who + " (the first joint) must be the root");
    if (i > 0 && (r.parent < 0 || static_cast<std::size_t>(r.parent) >= i)) {
      fail(r.parent < 0 ? who + " is a second root" : who + " comes before its parent");
    }
    if (i > 0) {
      if (raw.joints[static_cast<std::size_t>(r.parent)].end_site) fail(who + " has an end site as parent");
    }
    if (!r.end_site) {
      if (r.name.empty()) fail("joint " + std::to_string(i) + " has no name");
      if (!names.insert(r.name).second) fail(who + " is defined twice");
    }
    if (r.dofs.size() > 6) fail(who + " has " + std::to_string(r.dofs.size()) + " DOFs (at most 6)");
    if (r.end_site && !r.dofs.empty()) fail(who + " is an end site with DOFs");
    if (!r.limits.empty() && r.limits.size() != r.dofs.size()) {
      fail(who + " has " + std::to_string(r.limits.size()) + " limits for " +
           std::to_string(r.dofs.size()) + " DOFs");
    }
    if (!finite(r.offset) || !finite(r.axis_degrees) || !finite(r.direction) || !std::isfinite(r.length)) {
      fail(who + " has a value that is not finite");
    }
    Joint j;
    j.name = r.name;
    j.parent = r.parent;
    j.end_site = r.end_site;
    j.offset = r.offset;
    j.axis_degrees = r.axis_degrees;
    j.axis_order = r.axis_order;
    j.axis = axis_rotation(r.axis_degrees, r.axis_order);
    j.first_dof = dof;
    j.dof_count = static_cast<std::uint8_t>(r.dofs.size());
    j.convention = r.convention;
    j.absolute_translation = r.absolute_translation;
    std::array<bool, 6> seen{};
    std::uint8_t rot[3] = {0, 0, 0};
    std::uint8_t nrot = 0;
    for (std::size_t k = 0; k < r.dofs.size(); ++k) {
      const auto kind = r.dofs[k];
      if (seen[static_cast<std::size_t>(kind)]) fail(who + " lists DOF " + std::string(dof_name(kind)) + " twice");
      seen[static_cast<std::size_t>(kind)] = true;
      j.dofs[k] = kind;
      if (!r.limits.empty()) {
        j.limits[k] = r.limits[k];
        if (std::isnan(r.limits[k].lo) || std::isnan(r.limits[k].hi)) fail(who + " has a limit that is NaN");
      }
      if (is_rotation(kind)) rot[nrot++] = static_cast<std::uint8_t>(k);
      s.dof_joint_.push_back(static_cast<std::uint32_t>(i));
    }
    j.rotation_count = nrot;
    for (std::uint8_t k = 0; k < nrot; ++k) {
      j.rotation_order[k] = r.convention == RotationConvention::matrix_order ? rot[k] : rot[nrot - 1 - k];
    }
    dof += j.dof_count;
    j.length = r.length;
    j.direction = r.direction;
    s.joints_.push_back(std::move(j));
  }
  // Bones without a parsed length (BVH) take their vector from the first child's offset.
  if (raw.format != SourceFormat::asf) {
    constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
    std::vector<std::size_t> first_child(s.joints_.size(), kNone);
    for (std::size_t c = s.joints_.size(); c-- > 1;) {
      first_child[static_cast<std::size_t>(s.joints_[c].parent)] = c;  // the lowest index wins
    }
    for (std::size_t i = 0; i < s.joints_.size(); ++i) {
      Joint& j = s.joints_[i];
      if (j.end_site || raw.joints[i].length != 0.0 || first_child[i] == kNone) continue;
      const Vec3 offset = s.joints_[first_child[i]].offset;
      const double len = norm(offset);
      j.length = len;
      j.direction = len > 0.0 ? offset * (1.0 / len) : Vec3{};
    }
  }
  return s;
}

DEEPSIG_END_NAMESPACE
