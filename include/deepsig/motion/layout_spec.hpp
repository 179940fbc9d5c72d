// deepsig: layouts as run-time data, for files and for programs that load any model.
//
// A compile-time layout (motion/layout.hpp) shapes an engine's encoder types. A model file must
// describe its layout too, so that a program that was compiled without it (the `deepsig`
// command) can cut, featurize and encode clips for it. `LayoutSpec` is that description: the
// layout's name and, per channel, its name, its DOFs by bone name and kind, the DOFs' weights in
// the segmentation speed, and the joints of its `positions` features. `make_layout_spec<L>()`
// builds it from a compile-time layout; model files store and load it (learn/model.hpp).
//
// `BoundLayout` binds a LayoutSpec to one Skeleton by names, once: the frame index of every
// channel DOF and the joint index of every channel joint. It reports every name the skeleton
// lacks in one message, so a user fixes a rig in one go.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/motion/layout.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// One DOF of a run-time layout: the bone that owns it and its kind.
struct DofSpec {
  std::string bone;
  DofKind kind = DofKind::rx;
  friend bool operator==(const DofSpec&, const DofSpec&) = default;
};

/// One channel of a run-time layout.
struct ChannelSpecRt {
  std::string name;
  std::vector<DofSpec> dofs;              ///< the channel's DOFs, in feature order
  std::vector<float> velocity_weights;    ///< one per DOF (segmentation speed weights)
  std::vector<std::string> joints;        ///< joints of `positions` features (may be empty)
  friend bool operator==(const ChannelSpecRt&, const ChannelSpecRt&) = default;
};

/// A layout as data. Invariants (checked by validate()): a non-empty name, at least one
/// channel, unique non-empty channel names, every channel with at least one DOF, one finite
/// non-negative weight per DOF, no DOF in two channels, and either every channel has joints or
/// none has.
struct LayoutSpec {
  std::string name;
  std::vector<ChannelSpecRt> channels;
  /// How the features measure the skeleton's size (they divide positions by it, so that one
  /// model serves tall and short bodies and rigs in other length units). Empty: the height of
  /// the rest pose (skeleton_size in features/features.hpp). Two joints, for a rig whose rest
  /// pose does not stand upright (Bandai-Namco's lies along its bones' x axes): the length of
  /// the rest pose's bone chain between them (skeleton_chain_length), for example the head and
  /// a foot. In the upright T-poses of CMU and HDM05 the chain from `head` to `lfoot` is
  /// 0.95-0.99 of the height, so the two measures agree across rigs (docs/features.md).
  std::vector<std::string> size_joints;

  [[nodiscard]] std::size_t channel_count() const noexcept { return channels.size(); }
  /// True when every channel lists joints (so `positions` features are available).
  [[nodiscard]] bool has_joints() const noexcept;
  /// Index of the channel called `name`, or channel_count() if there is none.
  [[nodiscard]] std::size_t find_channel(std::string_view channel) const noexcept;
  /// Throws deepsig::error naming the first broken invariant (see the struct comment).
  void validate() const;
  friend bool operator==(const LayoutSpec&, const LayoutSpec&) = default;
};

/// The run-time description of a compile-time layout. Velocity weights come from
/// L::velocity_weights when L has them (1 for rotations, 0 for translations otherwise); joints
/// from L::channel_joints when L has them (none otherwise).
template <SkeletonLayout L>
[[nodiscard]] LayoutSpec make_layout_spec();

/// The layout with the root's path as a channel of its own, appended last and called
/// `channel`: the translation DOFs of the root (the bone of the first translation DOF, in
/// channel order) leave the channel that held them, with their weights, and so does the root
/// joint from that channel's joints. With `positions` features the new channel is the root's
/// trajectory alone (3 values per frame) and the channel it left keeps the body's pose, so a
/// query can weigh where the body goes apart from what it does (docs/evaluation.md measures
/// it). Throws deepsig::error if the layout has no translation DOF, a channel would be left
/// without DOFs or joints, or a channel is already called `channel`.
[[nodiscard]] LayoutSpec with_path_channel(LayoutSpec spec, const std::string& channel = "path");

/// A LayoutSpec bound to one skeleton: where each channel's DOFs are in a Motion frame and
/// which joints its positions come from. Immutable after construction; O(1) accessors.
class BoundLayout {
 public:
  /// Finds every channel DOF (and, with `need_joints`, every channel joint) of `spec` in `s` by
  /// name, and the two size_joints if the layout names them (joints may be end sites). Throws
  /// skeleton_error listing every missing bone, DOF or joint, e.g.
  ///   skeleton 'VICON' does not fit layout 'cmu62': no bone 'lhumerus', no DOF 'rz' on bone 'lwrist'
  /// Also throws deepsig::error if `spec` is invalid (LayoutSpec::validate).
  BoundLayout(const LayoutSpec& spec, const Skeleton& s, bool need_joints);

  [[nodiscard]] std::size_t channel_count() const noexcept { return dofs_.size(); }
  /// Frame indices of channel c's DOFs, in the spec's order.
  [[nodiscard]] std::span<const std::uint32_t> channel_dofs(std::size_t c) const noexcept {
    DEEPSIG_ASSERT(c < dofs_.size());
    return dofs_[c];
  }
  /// Joint indices of channel c's joints (empty unless bound with need_joints).
  [[nodiscard]] std::span<const std::uint32_t> channel_joints(std::size_t c) const noexcept {
    DEEPSIG_ASSERT(c < joints_.size());
    return joints_[c];
  }
  /// Frame indices and weights of every channel DOF with a positive velocity weight, for
  /// the weighted rotation speed of automatic segmentation.
  [[nodiscard]] std::span<const std::uint32_t> weighted_dofs() const noexcept { return weighted_dofs_; }
  [[nodiscard]] std::span<const float> weights() const noexcept { return weights_; }
  /// Values per frame of the bound skeleton.
  [[nodiscard]] std::size_t skeleton_dof_count() const noexcept { return skeleton_dofs_; }
  /// The layout's root: the joint of its first translation DOF in skeleton order (the CMU root;
  /// `Hips` below a dummy root such as Bandai-Namco's joint_Root), else joint 0. Features are
  /// relative to it, and a channel repair keeps its DOFs (index/repair.hpp).
  [[nodiscard]] std::size_t root_joint() const noexcept { return root_; }
  /// The two joints of LayoutSpec::size_joints, if the layout names them.
  [[nodiscard]] const std::optional<std::array<std::uint32_t, 2>>& size_joints() const noexcept { return size_joints_; }

 private:
  std::vector<std::vector<std::uint32_t>> dofs_;
  std::vector<std::vector<std::uint32_t>> joints_;
  std::vector<std::uint32_t> weighted_dofs_;
  std::vector<float> weights_;
  std::size_t skeleton_dofs_ = 0;
  std::size_t root_ = 0;
  std::optional<std::array<std::uint32_t, 2>> size_joints_;
};

// ---- implementation ------------------------------------------------------------------------

inline bool LayoutSpec::has_joints() const noexcept {
  if (channels.empty()) return false;
  for (const ChannelSpecRt& c : channels)
    if (c.joints.empty()) return false;
  return true;
}

inline std::size_t LayoutSpec::find_channel(std::string_view channel) const noexcept {
  for (std::size_t c = 0; c < channels.size(); ++c)
    if (channels[c].name == channel) return c;
  return channels.size();
}

inline void LayoutSpec::validate() const {
  auto fail = [&](const std::string& what) { throw error("layout '" + name + "': " + what); };
  if (name.empty()) throw error("layout: the name is empty");
  if (channels.empty()) fail("has no channels");
  bool any_joints = false;
  bool all_joints = true;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const ChannelSpecRt& ch = channels[c];
    if (ch.name.empty()) fail("channel " + std::to_string(c) + " has no name");
    for (std::size_t k = 0; k < c; ++k)
      if (channels[k].name == ch.name) fail("two channels are called '" + ch.name + "'");
    if (ch.dofs.empty()) fail("channel '" + ch.name + "' has no DOFs");
    if (ch.velocity_weights.size() != ch.dofs.size()) {
      fail("channel '" + ch.name + "' has " + std::to_string(ch.velocity_weights.size()) + " velocity weights for " +
           std::to_string(ch.dofs.size()) + " DOFs");
    }
    for (const float w : ch.velocity_weights)
      if (!(w >= 0.0f && w <= 3.0e38f)) fail("channel '" + ch.name + "' has a velocity weight that is negative or not finite");
    for (const DofSpec& d : ch.dofs)
      if (d.bone.empty()) fail("channel '" + ch.name + "' has a DOF with an empty bone name");
    for (const std::string& j : ch.joints)
      if (j.empty()) fail("channel '" + ch.name + "' has an empty joint name");
    any_joints = any_joints || !ch.joints.empty();
    all_joints = all_joints && !ch.joints.empty();
  }
  if (any_joints && !all_joints) fail("some channels list joints and others do not");
  if (!size_joints.empty()) {
    if (size_joints.size() != 2) fail("size_joints holds " + std::to_string(size_joints.size()) + " joints, not 0 or 2");
    if (size_joints[0].empty() || size_joints[1].empty()) fail("size_joints has an empty joint name");
    if (size_joints[0] == size_joints[1]) fail("size_joints names '" + size_joints[0] + "' twice (a chain needs two joints)");
  }
  for (std::size_t c = 0; c < channels.size(); ++c)
    for (const DofSpec& d : channels[c].dofs)
      for (std::size_t k = 0; k <= c; ++k)
        for (const DofSpec& e : channels[k].dofs) {
          if (&d == &e) break;
          if (d == e) fail("DOF " + d.bone + "." + std::string(dof_name(d.kind)) + " is used twice");
        }
}

template <SkeletonLayout L>
LayoutSpec make_layout_spec() {
  static_assert(layout_is_valid<L>());
  LayoutSpec spec;
  spec.name = std::string(std::string_view(L::name));
  for (std::size_t c = 0; c < L::channels.size(); ++c) {
    ChannelSpecRt ch;
    ch.name = std::string(L::channels[c].name);
    for (std::size_t k = L::channels[c].first; k < L::channels[c].first + L::channels[c].size; ++k) {
      const DofRef& d = L::dofs[L::channel_dofs[k]];
      ch.dofs.push_back(DofSpec{std::string(d.bone), d.kind});
      if constexpr (HasVelocityWeights<L>) {
        static_assert(velocity_weights_are_valid<L>());
        ch.velocity_weights.push_back(L::velocity_weights[k]);
      } else {
        ch.velocity_weights.push_back(is_rotation(d.kind) ? 1.0f : 0.0f);
      }
    }
    if constexpr (HasChannelJoints<L>) {
      static_assert(joint_channels_are_valid<L>());
      const ChannelDef& jc = L::joint_channels[c];
      for (std::size_t k = jc.first; k < jc.first + jc.size; ++k) ch.joints.emplace_back(L::channel_joints[k]);
    }
    spec.channels.push_back(std::move(ch));
  }
  if constexpr (HasSizeJoints<L>) {
    static_assert(L::size_joints.size() == 2, "size_joints names two joints: the ends of the bone chain that measures the size");
    for (const std::string_view j : L::size_joints) spec.size_joints.emplace_back(j);
  }
  spec.validate();
  return spec;
}

inline LayoutSpec with_path_channel(LayoutSpec spec, const std::string& channel) {
  spec.validate();
  if (spec.find_channel(channel) != spec.channel_count()) {
    throw error(std::string("with_path_channel: layout '").append(spec.name).append("' already has a channel '").append(channel).append("'"));
  }
  std::string root;
  for (const ChannelSpecRt& c : spec.channels) {
    for (const DofSpec& d : c.dofs) {
      if (root.empty() && !is_rotation(d.kind)) root = d.bone;
    }
  }
  if (root.empty()) {
    throw error(std::string("with_path_channel: layout '").append(spec.name).append("' has no translation DOF (no root path)"));
  }
  const bool joints = spec.has_joints();
  ChannelSpecRt path{channel, {}, {}, {}};
  for (ChannelSpecRt& c : spec.channels) {
    ChannelSpecRt kept{c.name, {}, {}, {}};
    for (std::size_t i = 0; i < c.dofs.size(); ++i) {
      ChannelSpecRt& to = c.dofs[i].bone == root && !is_rotation(c.dofs[i].kind) ? path : kept;
      to.dofs.push_back(c.dofs[i]);
      to.velocity_weights.push_back(c.velocity_weights[i]);
    }
    const bool held_the_path = kept.dofs.size() != c.dofs.size();
    for (std::string& j : c.joints) {
      if (held_the_path && j == root && path.joints.empty()) {
        path.joints.push_back(j);
      } else {
        kept.joints.push_back(std::move(j));
      }
    }
    if (kept.dofs.empty()) {
      throw error(std::string("with_path_channel: channel '")
                      .append(c.name)
                      .append("' holds only the root's translations (it is a path channel already)"));
    }
    if (joints && kept.joints.empty()) {
      throw error(std::string("with_path_channel: channel '").append(c.name).append("' would keep no joint without '").append(root).append("'"));
    }
    c = std::move(kept);
  }
  if (joints && path.joints.empty()) path.joints.push_back(root);
  spec.channels.push_back(std::move(path));
  spec.validate();
  return spec;
}

inline BoundLayout::BoundLayout(const LayoutSpec& spec, const Skeleton& s, bool need_joints)
    : skeleton_dofs_(s.dof_count()) {
  spec.validate();
  std::string missing;
  std::vector<std::string> missing_bones, missing_joints;  // each named once
  auto note = [&](const std::string& what) {
    if (!missing.empty()) missing += ", ";
    missing += what;
  };
  // Joints of positions features and of the size may also be end sites (a BVH `End Site`
  // below Hand_L is the joint "Hand_L_end": the hand's tip), which find_joint leaves out.
  auto find_any_joint = [&](const std::string& j) {
    std::optional<std::size_t> idx = s.find_joint(j);
    for (std::size_t i = 0; i < s.joint_count() && !idx; ++i)
      if (s.joint(i).end_site && s.joint(i).name == j) idx = i;
    return idx;
  };
  dofs_.resize(spec.channels.size());
  joints_.resize(spec.channels.size());
  for (std::size_t c = 0; c < spec.channels.size(); ++c) {
    const ChannelSpecRt& ch = spec.channels[c];
    for (std::size_t k = 0; k < ch.dofs.size(); ++k) {
      const DofSpec& d = ch.dofs[k];
      if (!s.find_joint(d.bone)) {
        if (std::find(missing_bones.begin(), missing_bones.end(), d.bone) == missing_bones.end()) {
          missing_bones.push_back(d.bone);
          const std::string near = detail::near_joint_name(s, d.bone);
          note("no bone '" + d.bone + "'" + (near.empty() ? "" : " (the skeleton has '" + near + "')"));
        }
        continue;
      }
      const auto idx = s.find_dof(d.bone, d.kind);
      if (!idx) {
        note("no DOF '" + std::string(dof_name(d.kind)) + "' on bone '" + d.bone + "'");
        continue;
      }
      dofs_[c].push_back(static_cast<std::uint32_t>(*idx));
      if (ch.velocity_weights[k] > 0.0f && is_rotation(d.kind)) {
        weighted_dofs_.push_back(static_cast<std::uint32_t>(*idx));
        weights_.push_back(ch.velocity_weights[k]);
      }
    }
    if (!need_joints) continue;
    if (ch.joints.empty()) {
      throw skeleton_error("layout '" + spec.name + "' lists no joints for channel '" + ch.name +
                           "', so it cannot give positions features");
    }
    for (const std::string& j : ch.joints) {
      const std::optional<std::size_t> idx = find_any_joint(j);
      if (!idx) {
        if (std::find(missing_joints.begin(), missing_joints.end(), j) == missing_joints.end()) {
          missing_joints.push_back(j);
          note("no joint '" + j + "'");
        }
        continue;
      }
      joints_[c].push_back(static_cast<std::uint32_t>(*idx));
    }
  }
  if (!spec.size_joints.empty()) {
    std::array<std::uint32_t, 2> at{};
    bool found = true;
    for (std::size_t k = 0; k < 2; ++k) {
      const std::string& j = spec.size_joints[k];
      const std::optional<std::size_t> idx = find_any_joint(j);
      if (idx) {
        at[k] = static_cast<std::uint32_t>(*idx);
        continue;
      }
      found = false;
      const std::string near = detail::near_joint_name(s, j);
      note("no joint '" + j + "' for the size" + (near.empty() ? "" : " (the skeleton has '" + near + "')"));
    }
    if (found) size_joints_ = at;
  }
  if (!missing.empty()) {
    throw skeleton_error("skeleton '" + s.name() + "' does not fit layout '" + spec.name + "': " + missing);
  }
  std::size_t root_dof = s.dof_count();
  for (const std::vector<std::uint32_t>& ch : dofs_) {
    for (const std::uint32_t d : ch) {
      if (!is_rotation(s.dof_kind(d)) && d < root_dof) root_dof = d;
    }
  }
  root_ = root_dof < s.dof_count() ? s.dof_joint(root_dof) : 0;
}

DEEPSIG_END_NAMESPACE
