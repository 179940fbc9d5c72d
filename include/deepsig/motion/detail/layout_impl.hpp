// deepsig: implementation of motion/layout.hpp. Include motion/layout.hpp instead.
#pragma once

#include <algorithm>
#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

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
inline void layout_error_channel_size_mismatch() {}

// dof_indices: a channel DOF that `dofs` does not have. clang prints the arguments of this
// call; GCC prints the operands of a pointer comparison it cannot evaluate, so the comparison
// below makes it print the bone and DOF ('(((const char*)"lhumers") < ((const char*)"rx"))'
// is not a constant expression). Either way the error call that follows stops compilation.
constexpr void dof_not_in_layout(std::string_view bone, std::string_view dof, std::size_t entry) {
#if !defined(__clang__)
  if (bone.data() < dof.data()) layout_error_dof_not_in_layout();
#else
  (void)bone;
  (void)dof;
#endif
  if (entry != static_cast<std::size_t>(-1)) layout_error_dof_not_in_layout();
}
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
    case LayoutProblem::dof_not_in_dofs: return "a channel lists a DOF that is not in dofs";
    case LayoutProblem::channel_size_mismatch: return "a channel lists more or fewer DOFs than declared";
    case LayoutProblem::empty_joint_channel: return "a channel has no joints while others do";
    case LayoutProblem::empty_joint_name: return "a channel joint has an empty name";
    case LayoutProblem::joint_used_twice_in_a_channel: return "a joint is listed twice in one channel";
    case LayoutProblem::velocity_weight_negative_or_not_finite:
      return "a velocity weight is negative or not finite";
  }
  return "unknown layout problem";
}

namespace detail {

constexpr LayoutFault make_fault(LayoutProblem problem, std::string_view where, std::size_t index = 0,
                                 std::string_view bone = {}, DofKind dof = DofKind::rx, std::size_t other = 0) {
  LayoutFault f;
  f.problem = problem;
  f.where = where;
  f.index = index;
  f.bone = bone;
  f.dof = dof;
  f.other = other;
  return f;
}

// The first fault of a layout given as plain arrays, in the order layout_problem documents.
// `where` and `index` say which entry: "dofs" and an index into dofs, "channels" and a channel
// index, or "channel_dofs" and an index into channel_dofs.
template <SkeletonLayout L>
consteval LayoutFault array_layout_fault() {
  const std::string_view name = L::name;
  const auto& dofs = L::dofs;
  const auto& cdofs = L::channel_dofs;
  const auto& channels = L::channels;
  if (name.empty()) return make_fault(LayoutProblem::empty_layout_name, "name");
  if (dofs.empty()) return make_fault(LayoutProblem::no_dofs, "dofs");
  for (std::size_t i = 0; i < dofs.size(); ++i) {
    if (dofs[i].bone.empty()) return make_fault(LayoutProblem::empty_bone_name, "dofs", i, "", dofs[i].kind);
    for (std::size_t k = 0; k < i; ++k)
      if (dofs[k] == dofs[i]) return make_fault(LayoutProblem::duplicate_dof, "dofs", i, dofs[i].bone, dofs[i].kind, k);
  }
  if (dofs.size() > 0xFFFF) return make_fault(LayoutProblem::too_many_dofs, "dofs", dofs.size());
  if (channels.empty()) return make_fault(LayoutProblem::no_channels, "channels");
  std::size_t next = 0;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const std::string_view cname = channels[c].name;
    if (cname.empty()) return make_fault(LayoutProblem::empty_channel_name, "channels", c);
    for (std::size_t k = 0; k < c; ++k)
      if (channels[k].name == cname) return make_fault(LayoutProblem::duplicate_channel_name, cname, c, "", DofKind::rx, k);
    if (channels[c].size == 0) return make_fault(LayoutProblem::empty_channel, cname, c);
    if (channels[c].first != next) return make_fault(LayoutProblem::channels_out_of_order, cname, c, "", DofKind::rx, next);
    next += channels[c].size;
  }
  if (next != cdofs.size()) return make_fault(LayoutProblem::channels_do_not_cover, "channels", next, "", DofKind::rx, cdofs.size());
  for (std::size_t i = 0; i < cdofs.size(); ++i) {
    if (cdofs[i] >= dofs.size()) return make_fault(LayoutProblem::dof_index_out_of_range, "channel_dofs", i, "", DofKind::rx, cdofs[i]);
    for (std::size_t k = 0; k < i; ++k)
      if (cdofs[k] == cdofs[i])
        return make_fault(LayoutProblem::dof_used_twice, "channel_dofs", i, dofs[cdofs[i]].bone, dofs[cdofs[i]].kind, k);
  }
  return {};
}

// A layout made by BuiltLayout (layout_builder.hpp) carries what the builder found; it has been
// reported where the layout type was defined.
template <class L>
concept HasBuildFault = requires {
  { L::build_fault } -> std::convertible_to<LayoutFault>;
};

template <SkeletonLayout L>
struct ArrayFaultOf {
  static constexpr LayoutFault fault = array_layout_fault<L>();
};

// Which non-constexpr function to call for a problem (see the top of this file).
constexpr void call_layout_error(LayoutProblem p) {
  switch (p) {
    case LayoutProblem::none: return;
    case LayoutProblem::empty_layout_name: layout_error_empty_layout_name(); return;
    case LayoutProblem::no_dofs: layout_error_no_dofs(); return;
    case LayoutProblem::empty_bone_name: layout_error_empty_bone_name(); return;
    case LayoutProblem::duplicate_dof: layout_error_duplicate_dof(); return;
    case LayoutProblem::too_many_dofs: layout_error_too_many_dofs(); return;
    case LayoutProblem::no_channels: layout_error_no_channels(); return;
    case LayoutProblem::empty_channel_name: layout_error_empty_channel_name(); return;
    case LayoutProblem::duplicate_channel_name: layout_error_duplicate_channel_name(); return;
    case LayoutProblem::empty_channel: layout_error_empty_channel(); return;
    case LayoutProblem::channels_out_of_order: layout_error_channels_out_of_order(); return;
    case LayoutProblem::channels_do_not_cover: layout_error_channels_do_not_cover(); return;
    case LayoutProblem::dof_index_out_of_range: layout_error_dof_index_out_of_range(); return;
    case LayoutProblem::dof_used_twice: layout_error_dof_used_twice(); return;
    case LayoutProblem::dof_not_in_dofs: layout_error_dof_not_in_layout(); return;
    case LayoutProblem::channel_size_mismatch: layout_error_channel_size_mismatch(); return;
    case LayoutProblem::empty_joint_channel: layout_error_empty_joint_channel(); return;
    case LayoutProblem::empty_joint_name: layout_error_empty_joint_name(); return;
    case LayoutProblem::joint_used_twice_in_a_channel: layout_error_joint_used_twice_in_a_channel(); return;
    case LayoutProblem::velocity_weight_negative_or_not_finite:
      layout_error_velocity_weight_negative_or_not_finite();
      return;
  }
}

// clang prints the arguments of every call in a failed constant evaluation, strings included
// ("in call to 'layout_entry_error({41, &"a channel lists a DOF that is not in dofs"[0]},
// {8, &"left_arm"[0]}, 3, {7, &"lhumers"[0]}, {2, &"rx"[0]}, 3, 14)'"), so failing inside this
// call names the problem (describe's text) and the entry: where, index, bone, DOF, other.
constexpr bool layout_entry_error(std::string_view what, std::string_view where, std::size_t index,
                                  std::string_view bone, std::string_view dof, std::size_t other,
                                  LayoutProblem problem) {
  (void)what;
  (void)where;
  (void)index;
  (void)bone;
  (void)dof;
  (void)other;
  call_layout_error(problem);
  return problem == LayoutProblem::none;
}

// A string as a template argument: GCC prints it as Text<7>{"lhumers"}.
template <std::size_t N>
struct Text {
  char chars[N + 1]{};
  consteval explicit Text(std::string_view s) {
    for (std::size_t i = 0; i < N; ++i) chars[i] = s[i];
  }
};

// GCC prints the template arguments of a failing instantiation but not the values of a failed
// constant evaluation, so there the fault becomes a class template specialization whose
// arguments name the entry:
//   In instantiation of 'struct deepsig::v0_1::detail::layout_error<
//       deepsig::v0_1::LayoutProblem::dof_not_in_dofs, ...Text<8>{"left_arm"}, 3,
//       ...Text<7>{"lhumers"}, deepsig::v0_1::DofKind::rx, 0>'
//   error: static assertion failed: a channel lists a DOF that is not in the layout's dofs ...
// Where and Index say which entry (see LayoutFault); Other is the second index or count the
// message mentions.
template <LayoutProblem Problem, Text Where, std::size_t Index, Text Bone, DofKind Dof, std::size_t Other>
struct layout_error {
  // Each message says what the template arguments above are, after the problem:
  // layout_error<problem, where, index, bone, DOF, other>.
  static_assert(Problem != LayoutProblem::empty_layout_name, "the layout's name is empty");
  static_assert(Problem != LayoutProblem::no_dofs, "the layout has no DOFs");
  static_assert(Problem != LayoutProblem::empty_bone_name,
                "a DOF has an empty bone name, an entry left unfilled (is the array longer than its "
                "list?): layout_error<problem, \"dofs\", index in dofs, ...>");
  static_assert(Problem != LayoutProblem::duplicate_dof,
                "a DOF is listed twice: layout_error<problem, \"dofs\", index in dofs, bone, DOF, "
                "index of the first listing>");
  static_assert(Problem != LayoutProblem::too_many_dofs, "more than 65535 DOFs");
  static_assert(Problem != LayoutProblem::no_channels, "the layout has no channels");
  static_assert(Problem != LayoutProblem::empty_channel_name,
                "a channel has an empty name: layout_error<problem, \"channels\", channel index, ...>");
  static_assert(Problem != LayoutProblem::duplicate_channel_name,
                "two channels have the same name: layout_error<problem, name, channel index, \"\", "
                "rx, index of the first>");
  static_assert(Problem != LayoutProblem::empty_channel,
                "a channel has no DOFs: layout_error<problem, channel, channel index, ...>");
  static_assert(Problem != LayoutProblem::channels_out_of_order,
                "a channel does not start where the previous one ends: layout_error<problem, channel, "
                "channel index, \"\", rx, where it should start>");
  static_assert(Problem != LayoutProblem::channels_do_not_cover,
                "the channel sizes do not add up to channel_dofs.size(): layout_error<problem, "
                "\"channels\", sum of the sizes, \"\", rx, channel_dofs.size()>");
  static_assert(Problem != LayoutProblem::dof_index_out_of_range,
                "an entry of channel_dofs is not an index into dofs: layout_error<problem, "
                "\"channel_dofs\", entry, \"\", rx, its value>");
  static_assert(Problem != LayoutProblem::dof_used_twice,
                "a DOF is used twice: layout_error<problem, channel (or \"channel_dofs\"), entry, "
                "bone, DOF, channel_dofs index of the first use>");
  static_assert(Problem != LayoutProblem::dof_not_in_dofs,
                "a channel lists a DOF that is not in the layout's dofs (misspelt?): "
                "layout_error<problem, channel, entry in the channel, bone, DOF, channel_dofs index>");
  static_assert(Problem != LayoutProblem::channel_size_mismatch,
                "a channel lists more or fewer DOFs than its declared size: layout_error<problem, "
                "channel, DOFs listed, \"\", rx, declared size>");
  static_assert(Problem != LayoutProblem::empty_joint_channel,
                "a channel has no joints while other channels do: layout_error<problem, channel, "
                "channel index, ...>");
  static_assert(Problem != LayoutProblem::empty_joint_name,
                "a channel joint has an empty name: layout_error<problem, channel, joint entry, ...>");
  static_assert(Problem != LayoutProblem::joint_used_twice_in_a_channel,
                "a joint is listed twice in a channel: layout_error<problem, channel, joint entry, "
                "joint, rx, entry of the first>");
  static_assert(Problem != LayoutProblem::velocity_weight_negative_or_not_finite,
                "a velocity weight is negative or not finite: layout_error<problem, channel, entry, "
                "bone, DOF, 0>");
  static constexpr bool reported = true;
};

// Reports Source::fault at compile time, naming the entry, and returns true when there is none.
// With a fault: clang fails this constant evaluation (one error), GCC instantiates layout_error
// (one error) and returns true so that no follow-on static_assert fails.
// constexpr, not consteval: clang reports a failed consteval call in a constexpr initializer
// twice.
template <class Source>
constexpr bool report_layout_fault() {
  constexpr LayoutFault f = Source::fault;
  if constexpr (f.problem == LayoutProblem::none) {
    return true;
  } else {
#if defined(__clang__)
    return layout_entry_error(describe(f.problem), f.where, f.index, f.bone, dof_name(f.dof), f.other, f.problem);
#else
    return layout_error<f.problem, Text<f.where.size()>(f.where), f.index, Text<f.bone.size()>(f.bone), f.dof,
                        f.other>::reported;
#endif
  }
}

}  // namespace detail

template <SkeletonLayout L>
consteval LayoutProblem layout_problem() {
  if constexpr (detail::HasBuildFault<L>) {
    if (L::build_fault.problem != LayoutProblem::none) return L::build_fault.problem;
  }
  return detail::array_layout_fault<L>().problem;
}

namespace detail {
// The report for one layout, made once: a variable's initializer is evaluated once, so
// LayoutMap's check and the user's static_assert do not report the same fault twice.
template <class Source>
inline constexpr bool kFaultReported = report_layout_fault<Source>();

template <SkeletonLayout L>
consteval bool report_array_fault() {
  // Names kFaultReported (so its initializer runs and reports) without reading it: reading a
  // variable whose initializer failed would be a second error.
  static_assert(true || kFaultReported<ArrayFaultOf<L>>, "the layout is inconsistent (see above)");
  return true;
}
}  // namespace detail

template <SkeletonLayout L>
consteval bool layout_is_valid() {
  // A fault is a compile error (reported once, naming the entry), so this returns true or
  // does not compile. A BuiltLayout's own fault was reported where it was defined; its arrays
  // are still checked (the builder keeps them consistent even then, so that is silent).
  if constexpr (detail::HasBuildFault<L>) {
    if constexpr (L::build_fault.problem != LayoutProblem::none) {
      return true;
    } else {
      return detail::report_array_fault<L>();
    }
  } else {
    return detail::report_array_fault<L>();
  }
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
constexpr std::array<std::uint16_t, M> dof_indices(const std::array<DofRef, N>& dofs,
                                                   const std::array<DofRef, M>& wanted) {
  std::array<std::uint16_t, M> out{};
  for (std::size_t w = 0; w < M; ++w) {
    std::size_t i = 0;
    while (i < N && !(dofs[i] == wanted[w])) ++i;
    if (i == N || i > 0xFFFF) detail::dof_not_in_layout(wanted[w].bone, dof_name(wanted[w].kind), w);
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

namespace detail {

/// `name` without a namespace prefix ("mixamorig:LeftArm" -> "LeftArm"; the part after the
/// last ':'), lower-cased, for near-match hints.
inline std::string loose_joint_name(std::string_view name) {
  if (const std::size_t colon = name.rfind(':'); colon != std::string_view::npos) name = name.substr(colon + 1);
  std::string out(name);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

/// A joint of `s` (not an end site) whose name equals `bone` but for case or a namespace
/// prefix, or "" if there is none.
inline std::string near_joint_name(const Skeleton& s, std::string_view bone) {
  const std::string want = loose_joint_name(bone);
  for (const Joint& j : s.joints())
    if (!j.end_site && loose_joint_name(j.name) == want) return j.name;
  return {};
}

/// Index of the (non end-site) joint of `s` whose name is `prefix` + `bone`, or `bone` when
/// the joint's name does not start with `prefix`.
inline std::optional<std::size_t> find_joint_with_prefix(const Skeleton& s, std::string_view bone,
                                                         std::string_view prefix) {
  if (prefix.empty()) return s.find_joint(bone);
  for (std::size_t i = 0; i < s.joint_count(); ++i) {
    const Joint& j = s.joint(i);
    if (j.end_site) continue;
    std::string_view name = j.name;
    if (name.size() >= prefix.size() && name.substr(0, prefix.size()) == prefix) name.remove_prefix(prefix.size());
    if (name == bone) return i;
  }
  return std::nullopt;
}

}  // namespace detail

template <SkeletonLayout L>
LayoutMap<L>::LayoutMap(const Skeleton& s, std::string_view name_prefix) : skeleton_dofs_(s.dof_count()) {
  const std::string layout(L::name);
  // Every missing bone (once) and DOF, in the layout's order.
  std::vector<std::string> missing;
  std::vector<std::string_view> missing_bones;  // each named once
  std::string single;  // the message when exactly one thing is missing (the original wording)
  for (std::size_t i = 0; i < L::dofs.size(); ++i) {
    const DofRef& ref = L::dofs[i];
    const std::string bone(ref.bone);
    const auto joint = detail::find_joint_with_prefix(s, ref.bone, name_prefix);
    if (!joint) {
      if (std::find(missing_bones.begin(), missing_bones.end(), ref.bone) != missing_bones.end()) continue;
      missing_bones.push_back(ref.bone);
      const std::string near = detail::near_joint_name(s, ref.bone);
      missing.push_back("no bone '" + bone + "'" + (near.empty() ? "" : " (the skeleton has '" + near + "')"));
      single = "skeleton '" + s.name() + "' has no bone '" + bone + "' (needed by layout '" + layout + "'" +
               (near.empty() ? "" : "; the skeleton has '" + near + "'") + ")";
      continue;
    }
    const std::optional<std::size_t> dof = s.find_dof(s.joint(*joint).name, ref.kind);
    if (!dof) {
      missing.push_back("no DOF '" + std::string(dof_name(ref.kind)) + "' on bone '" + bone + "'");
      single = "skeleton '" + s.name() + "' bone '" + bone + "' has no DOF '" + std::string(dof_name(ref.kind)) +
               "' (needed by layout '" + layout + "')";
      continue;
    }
    frame_index_[i] = static_cast<std::uint32_t>(*dof);
  }
  if (missing.size() == 1) throw skeleton_error(single);
  if (!missing.empty()) {
    std::string list;
    for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
    throw skeleton_error("skeleton '" + s.name() + "' does not fit layout '" + layout + "': " + list);
  }
  for (std::size_t k = 0; k < L::channel_dofs.size(); ++k) {
    channel_frame_index_[k] = frame_index_[L::channel_dofs[k]];
  }
}

DEEPSIG_END_NAMESPACE
