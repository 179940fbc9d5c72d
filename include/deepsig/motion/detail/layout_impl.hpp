// deepsig: implementation of motion/layout.hpp. Include motion/layout.hpp instead.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {
// Deliberately not constexpr. A consteval check that finds a problem calls the function named
// after it, which is not a constant expression, so the compiler stops and prints the name:
//   error: call to non-'constexpr' function 'void deepsig::...::layout_error_dof_used_twice()'
// C++20 static_assert messages cannot be computed, so this is how the diagnostic says what
// is wrong. The functions are never called at run time.
inline void layout_error_empty_layout_name() {}
inline void layout_error_no_dofs() {}
inline void layout_error_empty_bone_name() {}
inline void layout_error_duplicate_dof() {}
inline void layout_error_too_many_dofs() {}
inline void layout_error_no_channels() {}
inline void layout_error_empty_channel_name() {}
inline void layout_error_duplicate_channel_name() {}
inline void layout_error_empty_channel() {}
inline void layout_error_channels_out_of_order() {}
inline void layout_error_channels_do_not_cover() {}
inline void layout_error_dof_index_out_of_range() {}
inline void layout_error_dof_used_twice() {}
inline void layout_error_dof_not_in_layout() {}
inline void layout_error_no_such_channel() {}
inline void layout_error_channel_too_large() {}
inline void layout_error_joint_channels_do_not_match_channels() {}
inline void layout_error_joint_channels_do_not_cover() {}
inline void layout_error_empty_joint_channel() {}
inline void layout_error_empty_joint_name() {}
inline void layout_error_joint_used_twice_in_a_channel() {}
inline void layout_error_velocity_weights_size() {}
inline void layout_error_velocity_weight_negative_or_not_finite() {}
}  // namespace detail

constexpr std::string_view describe(LayoutProblem p) noexcept {
  switch (p) {
    case LayoutProblem::none: return "";
    case LayoutProblem::empty_layout_name: return "the layout's name is empty";
    case LayoutProblem::no_dofs: return "the layout has no DOFs";
    case LayoutProblem::empty_bone_name: return "a DOF has an empty bone name";
    case LayoutProblem::duplicate_dof: return "two DOFs name the same bone and kind";
    case LayoutProblem::too_many_dofs: return "more than 65535 DOFs";
    case LayoutProblem::no_channels: return "the layout has no channels";
    case LayoutProblem::empty_channel_name: return "a channel has an empty name";
    case LayoutProblem::duplicate_channel_name: return "two channels have the same name";
    case LayoutProblem::empty_channel: return "a channel has no DOFs";
    case LayoutProblem::channels_out_of_order:
      return "a channel does not start where the previous one ends";
    case LayoutProblem::channels_do_not_cover: return "the channels do not cover channel_dofs exactly";
    case LayoutProblem::dof_index_out_of_range: return "a channel_dofs index is not an index into dofs";
    case LayoutProblem::dof_used_twice: return "a DOF is used twice in channel_dofs";
  }
  return "unknown layout problem";
}

template <SkeletonLayout L>
consteval LayoutProblem layout_problem() {
  const std::string_view name = L::name;
  const auto& dofs = L::dofs;
  const auto& cdofs = L::channel_dofs;
  const auto& channels = L::channels;
  if (name.empty()) return LayoutProblem::empty_layout_name;
  if (dofs.empty()) return LayoutProblem::no_dofs;
  for (std::size_t i = 0; i < dofs.size(); ++i) {
    if (dofs[i].bone.empty()) return LayoutProblem::empty_bone_name;
    for (std::size_t k = 0; k < i; ++k)
      if (dofs[k] == dofs[i]) return LayoutProblem::duplicate_dof;
  }
  if (dofs.size() > 0xFFFF) return LayoutProblem::too_many_dofs;
  if (channels.empty()) return LayoutProblem::no_channels;
  std::size_t next = 0;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    if (channels[c].name.empty()) return LayoutProblem::empty_channel_name;
    for (std::size_t k = 0; k < c; ++k)
      if (channels[k].name == channels[c].name) return LayoutProblem::duplicate_channel_name;
    if (channels[c].size == 0) return LayoutProblem::empty_channel;
    if (channels[c].first != next) return LayoutProblem::channels_out_of_order;
    next += channels[c].size;
  }
  if (next != cdofs.size()) return LayoutProblem::channels_do_not_cover;
  for (std::size_t i = 0; i < cdofs.size(); ++i) {
    if (cdofs[i] >= dofs.size()) return LayoutProblem::dof_index_out_of_range;
    for (std::size_t k = 0; k < i; ++k)
      if (cdofs[k] == cdofs[i]) return LayoutProblem::dof_used_twice;
  }
  return LayoutProblem::none;
}

template <SkeletonLayout L>
consteval bool layout_is_valid() {
  switch (layout_problem<L>()) {
    case LayoutProblem::none: return true;
    case LayoutProblem::empty_layout_name: detail::layout_error_empty_layout_name(); break;
    case LayoutProblem::no_dofs: detail::layout_error_no_dofs(); break;
    case LayoutProblem::empty_bone_name: detail::layout_error_empty_bone_name(); break;
    case LayoutProblem::duplicate_dof: detail::layout_error_duplicate_dof(); break;
    case LayoutProblem::too_many_dofs: detail::layout_error_too_many_dofs(); break;
    case LayoutProblem::no_channels: detail::layout_error_no_channels(); break;
    case LayoutProblem::empty_channel_name: detail::layout_error_empty_channel_name(); break;
    case LayoutProblem::duplicate_channel_name: detail::layout_error_duplicate_channel_name(); break;
    case LayoutProblem::empty_channel: detail::layout_error_empty_channel(); break;
    case LayoutProblem::channels_out_of_order: detail::layout_error_channels_out_of_order(); break;
    case LayoutProblem::channels_do_not_cover: detail::layout_error_channels_do_not_cover(); break;
    case LayoutProblem::dof_index_out_of_range: detail::layout_error_dof_index_out_of_range(); break;
    case LayoutProblem::dof_used_twice: detail::layout_error_dof_used_twice(); break;
  }
  return false;
}

template <HasChannelJoints L>
consteval bool joint_channels_are_valid() {
  const auto& jc = L::joint_channels;
  const auto& joints = L::channel_joints;
  if (jc.size() != L::channels.size()) {
    detail::layout_error_joint_channels_do_not_match_channels();
    return false;
  }
  std::size_t next = 0;
  for (std::size_t c = 0; c < jc.size(); ++c) {
    if (jc[c].name != L::channels[c].name) detail::layout_error_joint_channels_do_not_match_channels();
    if (jc[c].size == 0) detail::layout_error_empty_joint_channel();
    if (jc[c].first != next) detail::layout_error_joint_channels_do_not_cover();
    next += jc[c].size;
  }
  if (next != joints.size()) detail::layout_error_joint_channels_do_not_cover();
  for (std::size_t c = 0; c < jc.size(); ++c) {
    for (std::size_t i = jc[c].first; i < jc[c].first + jc[c].size && i < joints.size(); ++i) {
      if (joints[i].empty()) detail::layout_error_empty_joint_name();
      for (std::size_t k = jc[c].first; k < i; ++k)
        if (joints[k] == joints[i]) detail::layout_error_joint_used_twice_in_a_channel();
    }
  }
  return true;
}

template <HasVelocityWeights L>
consteval bool velocity_weights_are_valid() {
  if (L::velocity_weights.size() != L::channel_dofs.size()) {
    detail::layout_error_velocity_weights_size();
    return false;
  }
  for (const float w : L::velocity_weights) {
    // Finite and >= 0 (NaN fails the first comparison).
    if (!(w >= 0.0f && w <= 3.0e38f)) detail::layout_error_velocity_weight_negative_or_not_finite();
  }
  return true;
}

template <SkeletonLayout L>
consteval std::size_t channel_index(std::string_view name) {
  for (std::size_t c = 0; c < L::channels.size(); ++c)
    if (L::channels[c].name == name) return c;
  detail::layout_error_no_such_channel();
  return L::channels.size();
}

template <std::size_t N, std::size_t M>
consteval std::array<std::uint16_t, M> dof_indices(const std::array<DofRef, N>& dofs,
                                                   const std::array<DofRef, M>& wanted) {
  std::array<std::uint16_t, M> out{};
  for (std::size_t w = 0; w < M; ++w) {
    std::size_t i = 0;
    while (i < N && !(dofs[i] == wanted[w])) ++i;
    if (i == N || i > 0xFFFF) detail::layout_error_dof_not_in_layout();
    out[w] = static_cast<std::uint16_t>(i);
  }
  return out;
}

template <std::size_t C>
consteval std::array<ChannelDef, C> make_channels(const std::array<ChannelSpec, C>& specs) {
  std::array<ChannelDef, C> out{};
  std::size_t first = 0;
  for (std::size_t c = 0; c < C; ++c) {
    if (first > 0xFFFF) detail::layout_error_channel_too_large();
    out[c] = ChannelDef{specs[c].name, static_cast<std::uint16_t>(first), specs[c].size};
    first += specs[c].size;
  }
  return out;
}

template <SkeletonLayout L>
LayoutMap<L>::LayoutMap(const Skeleton& s) : skeleton_dofs_(s.dof_count()) {
  const std::string_view layout = L::name;
  auto needed = [&] { return " (needed by layout '" + std::string(layout) + "')"; };
  for (std::size_t i = 0; i < L::dofs.size(); ++i) {
    const DofRef& ref = L::dofs[i];
    const auto joint = s.find_joint(ref.bone);
    if (!joint) {
      throw skeleton_error("skeleton '" + s.name() + "' has no bone '" + std::string(ref.bone) + "'" +
                           needed());
    }
    const auto dof = s.find_dof(ref.bone, ref.kind);
    if (!dof) {
      throw skeleton_error("skeleton '" + s.name() + "' bone '" + std::string(ref.bone) + "' has no DOF '" +
                           std::string(dof_name(ref.kind)) + "'" + needed());
    }
    frame_index_[i] = static_cast<std::uint32_t>(*dof);
  }
  for (std::size_t k = 0; k < L::channel_dofs.size(); ++k) {
    channel_frame_index_[k] = frame_index_[L::channel_dofs[k]];
  }
}

DEEPSIG_END_NAMESPACE
