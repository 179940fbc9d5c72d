// deepsig: compile-time skeleton layouts, the map from a skeleton's DOFs to the paper's channels.
//
// Wang & Neff (MIG 2015), section 4.1, split the 62 DOFs of the CMU skeleton into five channels
// (left arm, right arm, left leg, right leg, torso of 7, 7, 4, 4 and 15 DOFs) and encode each
// channel with its own autoencoder. A *layout* is that split written down as `constexpr` data,
// so the channel sizes are compile-time constants the encoders can be shaped by, and the data
// is checked by the compiler:
//
//   struct MyLayout {
//     static constexpr std::string_view name = "my_rig";
//     static constexpr std::array<DofRef, N> dofs{...};             // every DOF of the rig
//     static constexpr std::array<std::uint16_t, M> channel_dofs{...};  // indices into dofs,
//                                                                    // grouped by channel
//     static constexpr std::array<ChannelDef, C> channels{...};     // partition of channel_dofs
//   };
//   static_assert(SkeletonLayout<MyLayout>);    // the members exist with these types
//   static_assert(layout_is_valid<MyLayout>()); // the data is consistent (see layout_problem)
//
// The layout builder (motion/layout_builder.hpp) writes those arrays from each channel's list of
// joints and joint DOFs, with every size inferred; `dof_indices` and `make_channels` help with
// hand-written ones. A layout whose data is wrong fails to compile with one error naming the
// entry (array or channel, index, bone and DOF). CmuLayout (motion/cmu_layout.hpp) is the
// paper's layout; docs/layout.md shows how to write one for another rig.
//
// At run time a `LayoutMap<L>` binds a layout to one `Skeleton` by bone and DOF names, once,
// and then copies channel values out of motion frames with no look-ups and no allocation.
//
// Layouts are plain constexpr arrays, not type lists: instantiating a layout costs the
// compiler a few constant evaluations, not a recursive template expansion.
#pragma once

#include <algorithm>
#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// One DOF of a layout, named by the bone that owns it and its kind (for example
/// {"lhumerus", DofKind::rx}). Matched against Skeleton joint names exactly (case-sensitive).
struct DofRef {
  std::string_view bone;
  DofKind kind = DofKind::rx;
  friend constexpr bool operator==(const DofRef&, const DofRef&) = default;
};

/// One channel: `size` consecutive entries of `channel_dofs` starting at `first`.
struct ChannelDef {
  std::string_view name;
  std::uint16_t first = 0;
  std::uint16_t size = 0;
};

/// A channel's name and size, for `make_channels`.
struct ChannelSpec {
  std::string_view name;
  std::uint16_t size = 0;
};

namespace detail {
template <class T, class Elem>
struct IsStdArrayOf : std::false_type {};
template <class Elem, std::size_t N>
struct IsStdArrayOf<std::array<Elem, N>, Elem> : std::true_type {};
template <class T, class Elem>
inline constexpr bool kIsStdArrayOf = IsStdArrayOf<std::remove_cv_t<T>, Elem>::value;
}  // namespace detail

/// What a layout type provides: static constexpr `name` (convertible to std::string_view),
/// `dofs` (std::array<DofRef, N>), `channel_dofs` (std::array<std::uint16_t, M>) and
/// `channels` (std::array<ChannelDef, C>), all usable in constant expressions. The concept
/// checks the shape only; `layout_is_valid` checks the contents.
template <class L>
concept SkeletonLayout =
    requires {
      { L::name } -> std::convertible_to<std::string_view>;
      typename std::integral_constant<std::size_t, std::string_view(L::name).size()>;
      typename std::integral_constant<std::size_t, L::dofs.size()>;
      typename std::integral_constant<std::size_t, L::channel_dofs.size()>;
      typename std::integral_constant<std::size_t, L::channels.size()>;
    } && detail::kIsStdArrayOf<decltype(L::dofs), DofRef> &&
    detail::kIsStdArrayOf<decltype(L::channel_dofs), std::uint16_t> &&
    detail::kIsStdArrayOf<decltype(L::channels), ChannelDef>;

/// The first thing wrong with a layout's data, in the order `layout_problem` checks.
enum class LayoutProblem : std::uint8_t {
  none = 0,
  empty_layout_name,         ///< `name` is empty
  no_dofs,                   ///< `dofs` is empty
  empty_bone_name,           ///< a DofRef has an empty bone name
  duplicate_dof,             ///< two entries of `dofs` name the same bone and kind
  too_many_dofs,             ///< more DOFs than a uint16 index can address
  no_channels,               ///< `channels` is empty
  empty_channel_name,        ///< a channel has an empty name
  duplicate_channel_name,    ///< two channels share a name
  empty_channel,             ///< a channel has size 0
  channels_out_of_order,     ///< a channel does not start where the previous one ends
  channels_do_not_cover,     ///< the channels do not end exactly at channel_dofs.size()
  dof_index_out_of_range,    ///< an entry of channel_dofs is >= dofs.size()
  dof_used_twice,            ///< a DOF appears twice in channel_dofs
  // Found by the layout builder (motion/layout_builder.hpp), which sees more than the arrays:
  dof_not_in_dofs,           ///< a channel lists a DOF that `dofs` does not have
  channel_size_mismatch,     ///< a channel lists more or fewer DOFs than its declared size
  empty_joint_channel,       ///< a channel has no joints while other channels have some
  empty_joint_name,          ///< a channel joint has an empty name
  joint_used_twice_in_a_channel,  ///< a joint is listed twice in one channel
  velocity_weight_negative_or_not_finite,  ///< a velocity weight is < 0, NaN or infinite
};

/// Which entry of a layout is wrong, for compile-time diagnostics that name it. `where` is
/// the array or channel ("dofs", "channels", "channel_dofs" or a channel's name), `index` the
/// entry in it (for channel entries: the position within the channel), `bone` and `dof` the
/// DOF concerned, and `other` the second index or count the problem involves (the earlier
/// duplicate, the declared size, ...). `problem == LayoutProblem::none` when nothing is wrong.
struct LayoutFault {
  LayoutProblem problem = LayoutProblem::none;
  std::string_view where;
  std::size_t index = 0;
  std::string_view bone;
  DofKind dof = DofKind::rx;
  std::size_t other = 0;
};

/// A one-line English description of a problem ("" for none).
constexpr std::string_view describe(LayoutProblem p) noexcept;

/// The first problem in L's data, or LayoutProblem::none. Usable in static_assert and in
/// tests of deliberately broken layouts.
template <SkeletonLayout L>
consteval LayoutProblem layout_problem();

/// True when L's data is consistent: DOFs named and unique, channels non-empty, uniquely
/// named, tiling channel_dofs exactly in order, every index in range and no DOF used twice.
/// When it is not, compilation fails with one error that names the problem and the entry
/// (array or channel, index, bone and DOF): clang prints them as the arguments of
/// `layout_entry_error(...)` after a note naming `layout_error_<problem>`, GCC as the template
/// arguments of `detail::layout_error<LayoutProblem::<problem>, ...>` with a sentence saying
/// what is wrong. docs/layout.md shows both. For a layout made by BuiltLayout
/// (motion/layout_builder.hpp) the builder's findings were reported where the type was
/// defined, and this returns true rather than repeat them.
template <SkeletonLayout L>
consteval bool layout_is_valid();

template <SkeletonLayout L>
inline constexpr std::size_t kChannelCount = L::channels.size();
template <SkeletonLayout L>
inline constexpr std::size_t kLayoutDofCount = L::dofs.size();
/// Total DOFs over all channels (the layout DOFs that feed the encoders).
template <SkeletonLayout L>
inline constexpr std::size_t kChannelDofCount = L::channel_dofs.size();

/// Number of DOFs in channel c. Precondition: c < kChannelCount<L>.
template <SkeletonLayout L>
constexpr std::size_t channel_size(std::size_t c) noexcept {
  DEEPSIG_ASSERT(c < L::channels.size());
  return L::channels[c].size;
}

/// The largest channel's size (for buffers that hold any one channel).
template <SkeletonLayout L>
inline constexpr std::size_t kMaxChannelSize = [] {
  std::size_t m = 0;
  for (const ChannelDef& c : L::channels) m = (std::max)(m, static_cast<std::size_t>(c.size));
  return m;
}();

/// Index of the channel called `name`; compilation fails if there is none.
template <SkeletonLayout L>
consteval std::size_t channel_index(std::string_view name);

/// Builds `channel_dofs`: the index in `dofs` of every DofRef in `wanted`, in order.
/// Compilation fails (in `layout_error_dof_not_in_layout`, naming the bone and DOF) if one is
/// not in `dofs`. The layout builder (motion/layout_builder.hpp) does this and more, and also
/// names the channel and entry.
template <std::size_t N, std::size_t M>
constexpr std::array<std::uint16_t, M> dof_indices(const std::array<DofRef, N>& dofs,
                                                   const std::array<DofRef, M>& wanted);

/// Builds `channels` from names and sizes, laying them out back to back from index 0.
template <std::size_t C>
consteval std::array<ChannelDef, C> make_channels(const std::array<ChannelSpec, C>& specs);

/// Optional layout members beyond the DOF channels:
///
///   static constexpr std::array<std::string_view, J> channel_joints{...};  // joint names,
///                                                            // grouped by channel
///   static constexpr std::array<ChannelDef, C> joint_channels{...};  // partition of
///                                  // channel_joints, one per channel, same names and order
///   static constexpr std::array<float, M> velocity_weights{...};     // one per channel_dofs entry
///   static constexpr std::array<std::string_view, 2> size_joints{"Head", "Foot_L"};
///
/// `channel_joints` feed `positions` features (features/features.hpp): each channel's joint
/// positions from forward kinematics. `velocity_weights` weigh each channel DOF in the joint
/// rotation speed of automatic segmentation (motion/segment.hpp). A layout without them still
/// works with `angles` features and unit weights. `size_joints` (LayoutSpec::size_joints)
/// measures the skeleton's size as the rest pose's bone chain between two joints instead of
/// the rest pose's height, for rigs whose rest pose does not stand upright.
template <class L>
concept HasChannelJoints = SkeletonLayout<L> && requires {
  typename std::integral_constant<std::size_t, L::channel_joints.size()>;
  typename std::integral_constant<std::size_t, L::joint_channels.size()>;
} && detail::kIsStdArrayOf<decltype(L::channel_joints), std::string_view> &&
                           detail::kIsStdArrayOf<decltype(L::joint_channels), ChannelDef>;

template <class L>
concept HasSizeJoints = SkeletonLayout<L> && requires {
  typename std::integral_constant<std::size_t, L::size_joints.size()>;
} && detail::kIsStdArrayOf<decltype(L::size_joints), std::string_view>;

template <class L>
concept HasVelocityWeights = SkeletonLayout<L> && requires {
  typename std::integral_constant<std::size_t, L::velocity_weights.size()>;
} && detail::kIsStdArrayOf<decltype(L::velocity_weights), float>;

/// True when L's joint channels are consistent: one joint channel per DOF channel with the same
/// name, in order, tiling channel_joints, none empty, no empty or repeated joint name within a
/// channel. Compilation fails inside `layout_error_<problem>` otherwise, like layout_is_valid.
template <HasChannelJoints L>
consteval bool joint_channels_are_valid();

/// True when L::velocity_weights has one finite, non-negative weight per channel_dofs entry.
template <HasVelocityWeights L>
consteval bool velocity_weights_are_valid();

/// A layout bound to one runtime skeleton: the frame index of every layout DOF, found once by
/// bone and DOF name. Copyable, no heap memory (two fixed arrays).
template <SkeletonLayout L>
class LayoutMap {
  static_assert(layout_is_valid<L>(), "the layout's data is inconsistent");

 public:
  using Layout = L;

  /// Finds every DOF of L in `s`. O(layout DOFs x joints). `name_prefix` (for example
  /// "mixamorig:") is removed from the front of the skeleton's joint names before they are
  /// compared, so a layout written with plain names maps an exporter's prefixed rig. Throws
  /// skeleton_error naming the skeleton, the layout and every missing bone or DOF at once, each
  /// bone with a near match when the skeleton has one (same name but for case, or for a
  /// namespace prefix such as `mixamorig:`), for example
  ///   skeleton 'VICON' has no bone 'lhumerus' (needed by layout 'cmu62')
  ///   skeleton 'VICON' bone 'lhumerus' has no DOF 'rx' (needed by layout 'cmu62')
  ///   skeleton 'Hips' does not fit layout 'rig': no bone 'LeftArm' (the skeleton has
  ///   'mixamorig:LeftArm'), no bone 'LeftForeArm' (the skeleton has 'mixamorig:LeftForeArm')
  explicit LayoutMap(const Skeleton& s, std::string_view name_prefix = {});

  /// Index into a Motion frame of layout DOF `layout_dof` (an index into L::dofs).
  [[nodiscard]] std::size_t frame_index(std::size_t layout_dof) const noexcept {
    DEEPSIG_ASSERT(layout_dof < frame_index_.size());
    return frame_index_[layout_dof];
  }

  /// Frame indices of channel c's DOFs, in channel_dofs order.
  [[nodiscard]] std::span<const std::uint32_t> channel_indices(std::size_t c) const noexcept {
    DEEPSIG_ASSERT(c < L::channels.size());
    return {channel_frame_index_.data() + L::channels[c].first, L::channels[c].size};
  }

  /// Values per frame of the skeleton this map was built for.
  [[nodiscard]] std::size_t skeleton_dof_count() const noexcept { return skeleton_dofs_; }

  /// Copies channel c's values of one frame, in channel_dofs order, into out.
  /// Preconditions (DEEPSIG_ASSERT): frame.size() == skeleton_dof_count(), c < kChannelCount<L>,
  /// out.size() == channel_size<L>(c). O(channel size), no allocation.
  void channel_values(std::span<const double> frame, std::size_t c, std::span<double> out) const noexcept {
    DEEPSIG_ASSERT(frame.size() == skeleton_dofs_);
    const std::span<const std::uint32_t> idx = channel_indices(c);
    DEEPSIG_ASSERT(out.size() == idx.size());
    for (std::size_t k = 0; k < idx.size(); ++k) out[k] = frame[idx[k]];
  }

 private:
  std::array<std::uint32_t, L::dofs.size()> frame_index_{};
  std::array<std::uint32_t, L::channel_dofs.size()> channel_frame_index_{};
  std::size_t skeleton_dofs_ = 0;
};

DEEPSIG_END_NAMESPACE

#include "deepsig/motion/detail/layout_impl.hpp"
