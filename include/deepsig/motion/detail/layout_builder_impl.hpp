// deepsig: implementation of motion/layout_builder.hpp. Include motion/layout_builder.hpp instead.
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

namespace detail {

// How many DOFs and joints a channel part contributes (a part is a DofList, a DofRef array or a
// JointList); both are known from its type alone.
template <class P>
struct PartSize {
  static_assert(!std::is_same_v<P, P>,
                "a layout part must be a DofList (joint_dofs, rotations, translations, weighted), "
                "a std::array<DofRef, N> or a JointList (joints)");
};
template <std::size_t N>
struct PartSize<DofList<N>> {
  static constexpr std::size_t dofs = N;
  static constexpr std::size_t joints = 0;
};
template <std::size_t N>
struct PartSize<std::array<DofRef, N>> {
  static constexpr std::size_t dofs = N;
  static constexpr std::size_t joints = 0;
};
template <std::size_t N>
struct PartSize<JointList<N>> {
  static constexpr std::size_t dofs = 0;
  static constexpr std::size_t joints = N;
};

template <std::size_t N>
constexpr DofList<N> as_dof_list(const DofList<N>& d) {
  return d;
}
template <std::size_t N>
constexpr DofList<N> as_dof_list(const std::array<DofRef, N>& refs) {
  DofList<N> d;
  d.refs = refs;
  return d;
}

// Appends a part's DOFs or joints at dofs[k] / joints[j].
template <std::size_t N, std::size_t J, class P>
constexpr void append_part(DofList<N>& out, std::size_t& k, JointList<J>& joint_out, std::size_t& j, const P& part) {
  if constexpr (PartSize<P>::joints > 0) {
    for (const std::string_view name : part.names) joint_out.names[j++] = name;
  } else {
    const DofList<PartSize<P>::dofs> d = as_dof_list(part);
    for (std::size_t i = 0; i < d.refs.size(); ++i, ++k) {
      out.refs[k] = d.refs[i];
      out.weights[k] = d.weights[i];
      out.has_weight[k] = d.has_weight[i];
    }
  }
}

inline constexpr std::array<std::array<DofKind, 3>, 6> kRotationOrders{{
    {DofKind::rx, DofKind::ry, DofKind::rz},
    {DofKind::rx, DofKind::rz, DofKind::ry},
    {DofKind::ry, DofKind::rx, DofKind::rz},
    {DofKind::ry, DofKind::rz, DofKind::rx},
    {DofKind::rz, DofKind::rx, DofKind::ry},
    {DofKind::rz, DofKind::ry, DofKind::rx},
}};

template <std::size_t N, class Names>
constexpr DofList<3 * N> rotations_of(RotationOrder order, const Names& names) {
  DofList<3 * N> d;
  const auto& kinds = kRotationOrders[static_cast<std::size_t>(order)];
  std::size_t k = 0;
  for (std::size_t j = 0; j < N; ++j)
    for (const DofKind kind : kinds) d.refs[k++] = DofRef{std::string_view(names[j]), kind};
  return d;
}

// The default segmentation weight of a DOF listed without one (as make_layout_spec does for
// layouts without velocity_weights).
constexpr float default_velocity_weight(DofKind k) noexcept { return is_rotation(k) ? 1.0f : 0.0f; }

}  // namespace detail

template <class... Kinds>
  requires(std::is_same_v<Kinds, DofKind> && ...)
constexpr DofList<sizeof...(Kinds)> joint_dofs(std::string_view joint, Kinds... kinds) {
  DofList<sizeof...(Kinds)> d;
  std::size_t k = 0;
  ((d.refs[k++] = DofRef{joint, kinds}), ...);
  return d;
}

template <class... Joints>
  requires(std::is_convertible_v<const Joints&, std::string_view> && ...)
constexpr DofList<3 * sizeof...(Joints)> rotations(RotationOrder order, const Joints&... joints) {
  const std::array<std::string_view, sizeof...(Joints)> names{std::string_view(joints)...};
  return detail::rotations_of<sizeof...(Joints)>(order, names);
}

template <class... Joints>
  requires(std::is_convertible_v<const Joints&, std::string_view> && ...)
constexpr DofList<3 * sizeof...(Joints)> rotations(const Joints&... joints) {
  return rotations(RotationOrder::xyz, joints...);
}

template <std::size_t N>
constexpr DofList<3 * N> rotations(RotationOrder order, const std::array<std::string_view, N>& joints) {
  return detail::rotations_of<N>(order, joints);
}

constexpr DofList<3> translations(std::string_view joint) {
  return joint_dofs(joint, DofKind::tx, DofKind::ty, DofKind::tz);
}

template <class... Joints>
  requires(std::is_convertible_v<const Joints&, std::string_view> && ...)
constexpr JointList<sizeof...(Joints)> joints(const Joints&... names) {
  return JointList<sizeof...(Joints)>{{std::string_view(names)...}};
}

template <class... Parts>
constexpr auto rig_dofs(const Parts&... parts) {
  static_assert(((detail::PartSize<Parts>::joints == 0) && ...), "rig_dofs takes DOF lists, not joints");
  DofList<(detail::PartSize<Parts>::dofs + ... + 0)> out;
  JointList<0> no_joints;
  std::size_t k = 0;
  std::size_t j = 0;
  (detail::append_part(out, k, no_joints, j, parts), ...);
  (void)k;  // unused when there are no parts
  (void)j;
  return out;
}

template <class... Parts>
constexpr auto weighted(float weight, const Parts&... parts) {
  auto d = rig_dofs(parts...);
  for (std::size_t i = 0; i < d.refs.size(); ++i) {
    d.weights[i] = weight;
    d.has_weight[i] = true;
  }
  return d;
}

template <std::size_t DeclaredSize, class... Parts>
constexpr auto channel(std::string_view name, const Parts&... parts) {
  ChannelList<(detail::PartSize<Parts>::dofs + ... + 0), (detail::PartSize<Parts>::joints + ... + 0)> c;
  c.name = name;
  c.declared_size = DeclaredSize;
  std::size_t k = 0;
  std::size_t j = 0;
  (detail::append_part(c.dofs, k, c.joints, j, parts), ...);
  (void)k;  // unused when there are no parts
  (void)j;
  return c;
}

template <class RigDofs, std::size_t... Ns, std::size_t... Js>
constexpr auto build_layout(std::string_view name, const RigDofs& rig, const ChannelList<Ns, Js>&... channel_lists) {
  constexpr std::size_t kDofs = detail::PartSize<RigDofs>::dofs;
  constexpr std::size_t kChannels = sizeof...(Ns);
  constexpr std::size_t kChannelDofs = (Ns + ... + 0);
  constexpr std::size_t kJoints = (Js + ... + 0);
  static_assert(detail::PartSize<RigDofs>::joints == 0, "build_layout: the rig's DOFs come second, as a DOF list");
  LayoutData<kDofs, kChannelDofs, kChannels, kJoints> out;
  out.name = name;
  out.dofs = detail::as_dof_list(rig).refs;
  LayoutFault& fault = out.fault;
  // Records the first problem only: the one the user sees.
  auto note = [&fault](LayoutFault f) {
    if (fault.problem == LayoutProblem::none) fault = f;
  };
  if (name.empty()) note(detail::make_fault(LayoutProblem::empty_layout_name, "name"));
  if (kDofs == 0) note(detail::make_fault(LayoutProblem::no_dofs, "dofs"));
  for (std::size_t i = 0; i < kDofs; ++i) {
    const DofRef& d = out.dofs[i];
    if (d.bone.empty()) note(detail::make_fault(LayoutProblem::empty_bone_name, "dofs", i, "", d.kind));
    for (std::size_t k = 0; k < i; ++k)
      if (out.dofs[k] == d) note(detail::make_fault(LayoutProblem::duplicate_dof, "dofs", i, d.bone, d.kind, k));
  }
  if (kDofs > 0xFFFF) note(detail::make_fault(LayoutProblem::too_many_dofs, "dofs", kDofs));
  if (kChannels == 0) note(detail::make_fault(LayoutProblem::no_channels, "channels"));

  std::size_t c = 0;     // channel index
  std::size_t at = 0;    // next channel_dofs entry
  std::size_t jat = 0;   // next channel_joints entry
  auto add_channel = [&](const auto& ch) {
    const std::size_t n = ch.dofs.refs.size();
    const std::size_t nj = ch.joints.names.size();
    if (ch.name.empty()) note(detail::make_fault(LayoutProblem::empty_channel_name, "channels", c));
    for (std::size_t k = 0; k < c; ++k)
      if (out.channels[k].name == ch.name) note(detail::make_fault(LayoutProblem::duplicate_channel_name, ch.name, c, "", DofKind::rx, k));
    if (n == 0) note(detail::make_fault(LayoutProblem::empty_channel, ch.name, c));
    if (ch.declared_size != 0 && ch.declared_size != n)
      note(detail::make_fault(LayoutProblem::channel_size_mismatch, ch.name, n, "", DofKind::rx, ch.declared_size));
    out.channels[c] = ChannelDef{ch.name, static_cast<std::uint16_t>(at), static_cast<std::uint16_t>(n)};
    for (std::size_t e = 0; e < n; ++e, ++at) {
      const DofRef& want = ch.dofs.refs[e];
      std::size_t i = 0;
      while (i < kDofs && !(out.dofs[i] == want)) ++i;
      if (i == kDofs) {
        note(detail::make_fault(LayoutProblem::dof_not_in_dofs, ch.name, e, want.bone, want.kind, at));
        i = 0;  // keeps the array a valid constant; the fault stops compilation
      }
      for (std::size_t k = 0; k < at; ++k)
        if (out.channel_dofs[k] == i && i < kDofs && out.dofs[i] == want)
          note(detail::make_fault(LayoutProblem::dof_used_twice, ch.name, e, want.bone, want.kind, k));
      out.channel_dofs[at] = static_cast<std::uint16_t>(i);
      const float w = ch.dofs.has_weight[e] ? ch.dofs.weights[e] : detail::default_velocity_weight(want.kind);
      if (!(w >= 0.0f && w <= 3.0e38f))
        note(detail::make_fault(LayoutProblem::velocity_weight_negative_or_not_finite, ch.name, e, want.bone, want.kind));
      out.velocity_weights[at] = w;
      if (ch.dofs.has_weight[e]) out.has_velocity_weights = true;
    }
    if (kJoints > 0 && nj == 0) note(detail::make_fault(LayoutProblem::empty_joint_channel, ch.name, c));
    out.joint_channels[c] = ChannelDef{ch.name, static_cast<std::uint16_t>(jat), static_cast<std::uint16_t>(nj)};
    for (std::size_t e = 0; e < nj; ++e) {
      const std::string_view joint = ch.joints.names[e];
      if (joint.empty()) note(detail::make_fault(LayoutProblem::empty_joint_name, ch.name, e));
      for (std::size_t k = 0; k < e; ++k)
        if (ch.joints.names[k] == joint)
          note(detail::make_fault(LayoutProblem::joint_used_twice_in_a_channel, ch.name, e, joint, DofKind::rx, k));
      out.channel_joints[jat++] = joint;
    }
    ++c;
  };
  (add_channel(channel_lists), ...);
  (void)add_channel;  // unused when there are no channels
  return out;
}

DEEPSIG_END_NAMESPACE
