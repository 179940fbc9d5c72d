// deepsig: a compile-time builder for skeleton layouts (motion/layout.hpp), so a layout is
// written as its channels, each a list of joints and joint DOFs, and nothing is counted by hand.
//
//   inline constexpr auto kMyRig = build_layout(
//       "my_rig",
//       rig_dofs(translations("pelvis"), rotations(RotationOrder::zyx, "pelvis", "l_upperarm")),
//       channel("arm", rotations(RotationOrder::zyx, "l_upperarm")),
//       channel("torso", joint_dofs("pelvis", DofKind::ty), rotations(RotationOrder::zyx, "pelvis")));
//   struct MyRig : BuiltLayout<kMyRig> {};        // the layout type the library consumes
//
// `build_layout` returns a `LayoutData` whose array sizes come from the argument types (every
// helper returns a fixed-size list), so sizes are compile-time constants without a count in
// the source. Its arrays are exactly the members a hand-written layout has (`dofs`,
// `channel_dofs`, `channels`, and `channel_joints` / `joint_channels` / `velocity_weights`
// when any channel lists joints or weights), and `BuiltLayout<Data>` exposes them as the
// static members that SkeletonLayout, LayoutMap, features and make_layout_spec read. Nothing
// downstream knows a layout was built.
//
// The builder never fails while it runs: it records the first thing wrong (a DOF of a channel
// that `dofs` lacks, a duplicate DOF, an unfilled entry, a channel size that disagrees with
// its list, ...) as a LayoutFault, and BuiltLayout reports it once, naming the entry, when the
// layout type is defined. Because every array still holds a constant, nothing that uses the
// layout fails after it: one error, not a cascade. docs/layout.md shows the messages.
//
// Everything here is constexpr and works on std::array values; instantiating a layout is a
// handful of constant evaluations, not a recursive template expansion.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>

#include "deepsig/config.hpp"
#include "deepsig/motion/layout.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// DOFs of a rig or of a channel, in order, with optional segmentation weights (see `weighted`).
template <std::size_t N>
struct DofList {
  std::array<DofRef, N> refs{};
  std::array<float, N> weights{};
  std::array<bool, N> has_weight{};  ///< whether weights[i] was given (else the default applies)
};

/// Joints of a channel, for `positions` features (the layout's channel_joints).
template <std::size_t N>
struct JointList {
  std::array<std::string_view, N> names{};
};

/// The order in which `rotations` lists a joint's three rotation DOFs.
enum class RotationOrder : std::uint8_t { xyz, xzy, yxz, yzx, zxy, zyx };

/// One channel: its name, DOFs (with weights) and joints, and the size it was declared with
/// (0: not declared, the size is whatever the list holds).
template <std::size_t N, std::size_t J>
struct ChannelList {
  std::string_view name;
  DofList<N> dofs{};
  JointList<J> joints{};
  std::size_t declared_size = 0;
};

/// What build_layout returns: the layout's arrays plus what the builder found wrong (if
/// anything). Pass it to BuiltLayout to get a layout type.
template <std::size_t N, std::size_t M, std::size_t C, std::size_t J>
struct LayoutData {
  std::string_view name;
  std::array<DofRef, N> dofs{};
  std::array<std::uint16_t, M> channel_dofs{};
  std::array<ChannelDef, C> channels{};
  std::array<std::string_view, J> channel_joints{};
  std::array<ChannelDef, C> joint_channels{};
  std::array<float, M> velocity_weights{};
  bool has_velocity_weights = false;  ///< a channel gave weights (else BuiltLayout has none)
  LayoutFault fault{};                ///< the first problem found, or problem == none
};

// ---- lists of DOFs -----------------------------------------------------------------------

/// The DOFs `kinds` of `joint`, in that order ("these DOFs of this joint"):
/// joint_dofs("lclavicle", DofKind::ry, DofKind::rz).
template <class... Kinds>
  requires(std::is_same_v<Kinds, DofKind> && ...)
constexpr DofList<sizeof...(Kinds)> joint_dofs(std::string_view joint, Kinds... kinds);

/// The three rotation DOFs of each joint, rx ry rz (or `order`) per joint, joints in order:
/// rotations("lhumerus"), rotations(RotationOrder::zyx, "LeftArm", "LeftForeArm").
template <class... Joints>
  requires(std::is_convertible_v<const Joints&, std::string_view> && ...)
constexpr DofList<3 * sizeof...(Joints)> rotations(RotationOrder order, const Joints&... joints);
template <class... Joints>
  requires(std::is_convertible_v<const Joints&, std::string_view> && ...)
constexpr DofList<3 * sizeof...(Joints)> rotations(const Joints&... joints);
/// The same for an array of joint names (a rig's joint list kept in one place).
template <std::size_t N>
constexpr DofList<3 * N> rotations(RotationOrder order, const std::array<std::string_view, N>& joints);

/// A joint's three position DOFs tx ty tz (a root's translation).
constexpr DofList<3> translations(std::string_view joint);

/// The DOFs of `parts` (concatenated as by rig_dofs), each with segmentation weight `weight`
/// (the layout's velocity_weights). A layout gets velocity_weights when any channel uses
/// `weighted`; its DOFs listed without a weight then get 1 for rotations and 0 for
/// translations, as for layouts without weights.
template <class... Parts>
constexpr auto weighted(float weight, const Parts&... parts);

/// Joint names for a channel's `positions` features: joints("lhumerus", "lradius").
template <class... Joints>
  requires(std::is_convertible_v<const Joints&, std::string_view> && ...)
constexpr JointList<sizeof...(Joints)> joints(const Joints&... names);

/// Every DOF of the rig, in frame order (the layout's `dofs`): the lists concatenated. A
/// std::array<DofRef, N> written out by hand is accepted wherever a DofList is.
template <class... Parts>
constexpr auto rig_dofs(const Parts&... parts);

/// A channel called `name` made of `parts`: DofLists (and DofRef arrays) in order, and
/// JointLists for its joints. Its size is the number of DOFs listed. channel<7>(...) also
/// declares the size, and the builder reports a list that does not have it.
template <std::size_t DeclaredSize = 0, class... Parts>
constexpr auto channel(std::string_view name, const Parts&... parts);

/// The layout: its name, every DOF of the rig (a DofList or std::array<DofRef, N>) and its
/// channels in order. Never fails; what is wrong is in the result's `fault` and reported by
/// BuiltLayout.
template <class RigDofs, std::size_t... Ns, std::size_t... Js>
constexpr auto build_layout(std::string_view name, const RigDofs& dofs, const ChannelList<Ns, Js>&... channels);

namespace detail {
template <const auto& Data>
struct BuiltFault {
  static constexpr LayoutFault fault = Data.fault;
};
template <const auto& Data, bool HasJoints = (Data.channel_joints.size() > 0)>
struct BuiltJointMembers {};
template <const auto& Data>
struct BuiltJointMembers<Data, true> {
  static constexpr auto channel_joints = Data.channel_joints;
  static constexpr auto joint_channels = Data.joint_channels;
};
template <const auto& Data, bool HasWeights = Data.has_velocity_weights>
struct BuiltWeightMembers {};
template <const auto& Data>
struct BuiltWeightMembers<Data, true> {
  static constexpr auto velocity_weights = Data.velocity_weights;
};
}  // namespace detail

/// A layout type from a `LayoutData` constant with static storage (an `inline constexpr`
/// variable, or a static constexpr member of another class): `struct MyRig :
/// BuiltLayout<kMyRig> {};`. Provides `name`, `dofs`, `channel_dofs`, `channels`, and
/// `channel_joints` / `joint_channels` / `velocity_weights` when the data has them, so it is
/// a SkeletonLayout (and HasChannelJoints / HasVelocityWeights). Defining it reports the
/// builder's fault, if any, as one compile error naming the entry.
template <const auto& Data>
struct BuiltLayout : detail::BuiltJointMembers<Data>, detail::BuiltWeightMembers<Data> {
  static constexpr std::string_view name = Data.name;
  static constexpr auto dofs = Data.dofs;
  static constexpr auto channel_dofs = Data.channel_dofs;
  static constexpr auto channels = Data.channels;
  /// What the builder found (LayoutProblem::none when the layout is right).
  static constexpr LayoutFault build_fault = Data.fault;
  /// True once the builder's fault, if any, has been reported. The report is this member's
  /// initializer, which the static_assert below instantiates without reading it: a failed
  /// static_assert would make clang drop the class's members and every later use of the
  /// layout would fail too.
  static constexpr bool build_reported = detail::report_layout_fault<detail::BuiltFault<Data>>();
  static_assert(true || build_reported, "the layout is inconsistent (see above)");
};

DEEPSIG_END_NAMESPACE

#include "deepsig/motion/detail/layout_builder_impl.hpp"
