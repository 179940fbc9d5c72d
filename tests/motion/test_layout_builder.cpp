// Tests for motion/layout_builder.hpp: the helpers, the arrays build_layout makes, the faults
// it records (the compile-time messages themselves are checked by tests/compile_fail), and
// CmuLayout, now built with it, against the literal arrays it was written as before (golden
// model files depend on its exact DOF order, channels, joints and weights).
#include "deepsig/motion/layout_builder.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "deepsig/motion/cmu_layout.hpp"
#include "deepsig/motion/layout_spec.hpp"

namespace {

using namespace deepsig;

// ---- CmuLayout as it was written before the builder (copied verbatim) ---------------------

// clang-format off
struct OldCmuLayout {
  static constexpr std::string_view name = "cmu62";

  /// Every DOF of the CMU skeleton, in the order an AMC frame lists them.
  static constexpr std::array<DofRef, 62> dofs{{
      {"root", DofKind::tx},      {"root", DofKind::ty},      {"root", DofKind::tz},
      {"root", DofKind::rx},      {"root", DofKind::ry},      {"root", DofKind::rz},
      {"lowerback", DofKind::rx}, {"lowerback", DofKind::ry}, {"lowerback", DofKind::rz},
      {"upperback", DofKind::rx}, {"upperback", DofKind::ry}, {"upperback", DofKind::rz},
      {"thorax", DofKind::rx},    {"thorax", DofKind::ry},    {"thorax", DofKind::rz},
      {"lowerneck", DofKind::rx}, {"lowerneck", DofKind::ry}, {"lowerneck", DofKind::rz},
      {"upperneck", DofKind::rx}, {"upperneck", DofKind::ry}, {"upperneck", DofKind::rz},
      {"head", DofKind::rx},      {"head", DofKind::ry},      {"head", DofKind::rz},
      {"rclavicle", DofKind::ry}, {"rclavicle", DofKind::rz},
      {"rhumerus", DofKind::rx},  {"rhumerus", DofKind::ry},  {"rhumerus", DofKind::rz},
      {"rradius", DofKind::rx},
      {"rwrist", DofKind::ry},
      {"rhand", DofKind::rx},     {"rhand", DofKind::rz},
      {"rfingers", DofKind::rx},
      {"rthumb", DofKind::rx},    {"rthumb", DofKind::rz},
      {"lclavicle", DofKind::ry}, {"lclavicle", DofKind::rz},
      {"lhumerus", DofKind::rx},  {"lhumerus", DofKind::ry},  {"lhumerus", DofKind::rz},
      {"lradius", DofKind::rx},
      {"lwrist", DofKind::ry},
      {"lhand", DofKind::rx},     {"lhand", DofKind::rz},
      {"lfingers", DofKind::rx},
      {"lthumb", DofKind::rx},    {"lthumb", DofKind::rz},
      {"rfemur", DofKind::rx},    {"rfemur", DofKind::ry},    {"rfemur", DofKind::rz},
      {"rtibia", DofKind::rx},
      {"rfoot", DofKind::rx},     {"rfoot", DofKind::rz},
      {"rtoes", DofKind::rx},
      {"lfemur", DofKind::rx},    {"lfemur", DofKind::ry},    {"lfemur", DofKind::rz},
      {"ltibia", DofKind::rx},
      {"lfoot", DofKind::rx},     {"lfoot", DofKind::rz},
      {"ltoes", DofKind::rx},
  }};

  /// The channels' DOFs, by name (dof_indices turns them into indices into `dofs`).
  static constexpr std::array<std::uint16_t, 37> channel_dofs = dof_indices(dofs, std::array<DofRef, 37>{{
      // left_arm
      {"lclavicle", DofKind::ry}, {"lclavicle", DofKind::rz},
      {"lhumerus", DofKind::rx},  {"lhumerus", DofKind::ry},  {"lhumerus", DofKind::rz},
      {"lradius", DofKind::rx},   {"lwrist", DofKind::ry},
      // right_arm
      {"rclavicle", DofKind::ry}, {"rclavicle", DofKind::rz},
      {"rhumerus", DofKind::rx},  {"rhumerus", DofKind::ry},  {"rhumerus", DofKind::rz},
      {"rradius", DofKind::rx},   {"rwrist", DofKind::ry},
      // left_leg
      {"lfemur", DofKind::rx},    {"lfemur", DofKind::ry},    {"lfemur", DofKind::rz},
      {"ltibia", DofKind::rx},
      // right_leg
      {"rfemur", DofKind::rx},    {"rfemur", DofKind::ry},    {"rfemur", DofKind::rz},
      {"rtibia", DofKind::rx},
      // torso
      {"root", DofKind::tx},      {"root", DofKind::ty},      {"root", DofKind::tz},
      {"root", DofKind::rx},      {"root", DofKind::ry},      {"root", DofKind::rz},
      {"lowerback", DofKind::rx}, {"lowerback", DofKind::ry}, {"lowerback", DofKind::rz},
      {"upperback", DofKind::rx}, {"upperback", DofKind::ry}, {"upperback", DofKind::rz},
      {"thorax", DofKind::rx},    {"thorax", DofKind::ry},    {"thorax", DofKind::rz},
  }});

  static constexpr std::array<ChannelDef, 5> channels = make_channels(std::array<ChannelSpec, 5>{{
      {"left_arm", 7}, {"right_arm", 7}, {"left_leg", 4}, {"right_leg", 4}, {"torso", 15}}});

  /// Weight of each channel DOF (aligned with `channel_dofs`) in the weighted joint-rotation
  /// speed of automatic segmentation (section 4.1: "Torso joint rotations are given higher
  /// weights than end-effector joint rotations"). Translations do not count (weight 0): the
  /// root's speed through the room is not a pose change. docs/segmentation.md says how the
  /// values were chosen.
  static constexpr std::array<float, 37> velocity_weights{{
      // left_arm: clavicle ry rz, humerus rx ry rz, radius rx, wrist ry
      0.7f, 0.7f, 0.7f, 0.7f, 0.7f, 0.4f, 0.2f,
      // right_arm
      0.7f, 0.7f, 0.7f, 0.7f, 0.7f, 0.4f, 0.2f,
      // left_leg: femur rx ry rz, tibia rx
      0.7f, 0.7f, 0.7f, 0.4f,
      // right_leg
      0.7f, 0.7f, 0.7f, 0.4f,
      // torso: root tx ty tz (not counted), root rx ry rz, lowerback, upperback, thorax
      0.0f, 0.0f, 0.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f,
  }};

  /// The joints whose positions form each channel of `positions` features (features/), grouped
  /// by channel like channel_dofs. A joint sits at the start of its bone (motion/skeleton.hpp),
  /// so "lradius" is the elbow and "ltibia" the knee. The skeleton's root stands for the root
  /// trajectory (relative to the segment's first frame); every other joint is taken relative
  /// to the root of the same frame. Values per frame: 4 joints x 3 coordinates per limb, and
  /// 3 (trajectory) + 4 x 3 for the torso: 12, 12, 12, 12, 15 (docs/features.md).
  static constexpr std::array<std::string_view, 21> channel_joints{{
      "lhumerus", "lradius", "lwrist", "lfingers",  // left_arm: shoulder, elbow, wrist, hand
      "rhumerus", "rradius", "rwrist", "rfingers",  // right_arm
      "lfemur", "ltibia", "lfoot", "ltoes",          // left_leg: hip, knee, ankle, ball of foot
      "rfemur", "rtibia", "rfoot", "rtoes",          // right_leg
      "root", "upperback", "thorax", "lowerneck", "head",  // torso: trajectory, spine, neck, head
  }};
  static constexpr std::array<ChannelDef, 5> joint_channels = make_channels(std::array<ChannelSpec, 5>{{
      {"left_arm", 4}, {"right_arm", 4}, {"left_leg", 4}, {"right_leg", 4}, {"torso", 5}}});
};

// clang-format on

static_assert(SkeletonLayout<OldCmuLayout> && layout_is_valid<OldCmuLayout>());
static_assert(HasChannelJoints<CmuLayout> && HasVelocityWeights<CmuLayout>);
static_assert(CmuLayout::name == OldCmuLayout::name);
static_assert(CmuLayout::dofs.size() == OldCmuLayout::dofs.size());
static_assert(CmuLayout::channel_dofs.size() == OldCmuLayout::channel_dofs.size());
static_assert(CmuLayout::channels.size() == OldCmuLayout::channels.size());
static_assert(CmuLayout::velocity_weights.size() == OldCmuLayout::velocity_weights.size());
static_assert(CmuLayout::channel_joints.size() == OldCmuLayout::channel_joints.size());
static_assert(CmuLayout::joint_channels.size() == OldCmuLayout::joint_channels.size());
static_assert(CmuLayout::build_fault.problem == LayoutProblem::none);

TEST(CmuLayoutBuilt, DofsAreTheOldLiteralList) {
  for (std::size_t i = 0; i < OldCmuLayout::dofs.size(); ++i) {
    EXPECT_EQ(CmuLayout::dofs[i].bone, OldCmuLayout::dofs[i].bone) << "dofs[" << i << "]";
    EXPECT_EQ(CmuLayout::dofs[i].kind, OldCmuLayout::dofs[i].kind) << "dofs[" << i << "]";
  }
}

TEST(CmuLayoutBuilt, ChannelDofsAndChannelsAreTheOldOnes) {
  for (std::size_t k = 0; k < OldCmuLayout::channel_dofs.size(); ++k)
    EXPECT_EQ(CmuLayout::channel_dofs[k], OldCmuLayout::channel_dofs[k]) << "channel_dofs[" << k << "]";
  for (std::size_t c = 0; c < OldCmuLayout::channels.size(); ++c) {
    EXPECT_EQ(CmuLayout::channels[c].name, OldCmuLayout::channels[c].name) << "channel " << c;
    EXPECT_EQ(CmuLayout::channels[c].first, OldCmuLayout::channels[c].first) << "channel " << c;
    EXPECT_EQ(CmuLayout::channels[c].size, OldCmuLayout::channels[c].size) << "channel " << c;
  }
}

TEST(CmuLayoutBuilt, JointsAndWeightsAreTheOldOnes) {
  for (std::size_t k = 0; k < OldCmuLayout::velocity_weights.size(); ++k)
    EXPECT_EQ(CmuLayout::velocity_weights[k], OldCmuLayout::velocity_weights[k]) << "velocity_weights[" << k << "]";
  for (std::size_t k = 0; k < OldCmuLayout::channel_joints.size(); ++k)
    EXPECT_EQ(CmuLayout::channel_joints[k], OldCmuLayout::channel_joints[k]) << "channel_joints[" << k << "]";
  for (std::size_t c = 0; c < OldCmuLayout::joint_channels.size(); ++c) {
    EXPECT_EQ(CmuLayout::joint_channels[c].name, OldCmuLayout::joint_channels[c].name) << "joint channel " << c;
    EXPECT_EQ(CmuLayout::joint_channels[c].first, OldCmuLayout::joint_channels[c].first) << "joint channel " << c;
    EXPECT_EQ(CmuLayout::joint_channels[c].size, OldCmuLayout::joint_channels[c].size) << "joint channel " << c;
  }
}

// The run-time form (what model files store) is the same too.
TEST(CmuLayoutBuilt, LayoutSpecIsTheOldOne) {
  const LayoutSpec now = make_layout_spec<CmuLayout>();
  const LayoutSpec before = make_layout_spec<OldCmuLayout>();
  EXPECT_TRUE(now == before);
}

// ---- helpers --------------------------------------------------------------------------------

constexpr bool same(const DofRef& a, std::string_view bone, DofKind kind) { return a.bone == bone && a.kind == kind; }

static_assert(same(rotations("a").refs[0], "a", DofKind::rx) && same(rotations("a").refs[2], "a", DofKind::rz));
static_assert(rotations("a", "b").refs.size() == 6 && same(rotations("a", "b").refs[3], "b", DofKind::rx));
static_assert(same(rotations(RotationOrder::zyx, "a").refs[0], "a", DofKind::rz) &&
              same(rotations(RotationOrder::zyx, "a").refs[2], "a", DofKind::rx));
static_assert(same(rotations(RotationOrder::yxz, "a").refs[0], "a", DofKind::ry) &&
              same(rotations(RotationOrder::yxz, "a").refs[1], "a", DofKind::rx));
static_assert(same(translations("r").refs[0], "r", DofKind::tx) && same(translations("r").refs[2], "r", DofKind::tz));
static_assert(joint_dofs("j", DofKind::rz, DofKind::tx).refs.size() == 2 &&
              same(joint_dofs("j", DofKind::rz, DofKind::tx).refs[1], "j", DofKind::tx));
inline constexpr std::array<std::string_view, 2> kTwo{"p", "q"};
static_assert(same(rotations(RotationOrder::xyz, kTwo).refs[5], "q", DofKind::rz));
static_assert(rig_dofs(translations("r"), rotations("a"), std::array<DofRef, 1>{{{"x", DofKind::ry}}}).refs.size() == 7);
static_assert(weighted(0.5f, rotations("a"), translations("b")).weights[5] == 0.5f &&
              weighted(0.5f, rotations("a")).has_weight[0]);
static_assert(channel("c", rotations("a"), joints("a", "b")).dofs.refs.size() == 3 &&
              channel("c", rotations("a"), joints("a", "b")).joints.names.size() == 2);

// ---- a small layout -------------------------------------------------------------------------

inline constexpr auto kSmall = build_layout(
    "small", rig_dofs(translations("pelvis"), rotations(RotationOrder::zyx, "pelvis", "arm")),
    channel("arm", rotations(RotationOrder::zyx, "arm")),
    channel<4>("torso", joint_dofs("pelvis", DofKind::ty), rotations(RotationOrder::zyx, "pelvis")));
struct Small : BuiltLayout<kSmall> {};
static_assert(SkeletonLayout<Small> && layout_is_valid<Small>() && layout_problem<Small>() == LayoutProblem::none);
static_assert(!HasChannelJoints<Small> && !HasVelocityWeights<Small>);  // none given, none made
static_assert(kLayoutDofCount<Small> == 9 && kChannelDofCount<Small> == 7 && kChannelCount<Small> == 2);
static_assert(Small::channels[0].first == 0 && Small::channels[0].size == 3 && Small::channels[1].first == 3 &&
              Small::channels[1].size == 4);
// pelvis tx ty tz rz ry rx (0..5), arm rz ry rx (6..8)
static_assert(Small::channel_dofs == std::array<std::uint16_t, 7>{6, 7, 8, 1, 3, 4, 5});

// Weights on some DOFs: the others get the defaults (1 for rotations, 0 for translations).
inline constexpr auto kWeighted = build_layout("w", rig_dofs(translations("r"), rotations("r")),
                                               channel("all", translations("r"), weighted(0.5f, rotations("r"))));
struct Weighted : BuiltLayout<kWeighted> {};
static_assert(HasVelocityWeights<Weighted> && velocity_weights_are_valid<Weighted>());
static_assert(Weighted::velocity_weights == std::array<float, 6>{0.0f, 0.0f, 0.0f, 0.5f, 0.5f, 0.5f});

// ---- faults: recorded, with the entry they concern ------------------------------------------

constexpr auto kRig = rig_dofs(translations("root"), rotations("root", "lhumerus", "lradius"));

constexpr bool is(const LayoutFault& f, LayoutProblem p, std::string_view where, std::size_t index,
                  std::string_view bone = {}, DofKind dof = DofKind::rx, std::size_t other = 0) {
  return f.problem == p && f.where == where && f.index == index && f.bone == bone && f.dof == dof &&
         f.other == other;
}

static_assert(build_layout("ok", kRig, channel("arm", rotations("lhumerus"))).fault.problem == LayoutProblem::none);
// A misspelt bone: entry 3 of channel "arm", which would be channel_dofs[3].
static_assert(is(build_layout("x", kRig, channel("arm", rotations("lradius", "lhumers"))).fault,
                 LayoutProblem::dof_not_in_dofs, "arm", 3, "lhumers", DofKind::rx, 3));
// A DOF the joint does not have.
static_assert(is(build_layout("x", kRig, channel("arm", joint_dofs("lradius", DofKind::tx))).fault,
                 LayoutProblem::dof_not_in_dofs, "arm", 0, "lradius", DofKind::tx, 0));
// A DOF listed twice in the rig: dofs[9] repeats dofs[6].
static_assert(is(build_layout("x", rig_dofs(kRig, joint_dofs("lhumerus", DofKind::rx)), channel("arm", rotations("lhumerus"))).fault,
                 LayoutProblem::duplicate_dof, "dofs", 12, "lhumerus", DofKind::rx, 6));
// An unfilled entry of a hand-written array (43 entries declared, 42 given: here 3 and 2).
static_assert(is(build_layout("x", std::array<DofRef, 3>{{{"a", DofKind::rx}, {"a", DofKind::ry}}},
                              channel("c", joint_dofs("a", DofKind::rx))).fault,
                 LayoutProblem::empty_bone_name, "dofs", 2));
// A DOF in two channels: entry 1 of "b" is lradius.rx, which channel_dofs[0] already uses.
static_assert(is(build_layout("x", kRig, channel("a", joint_dofs("lradius", DofKind::rx)),
                              channel("b", joint_dofs("root", DofKind::tx), joint_dofs("lradius", DofKind::rx))).fault,
                 LayoutProblem::dof_used_twice, "b", 1, "lradius", DofKind::rx, 0));
// A declared size that the list does not have: "arm" lists 6, declared 7.
static_assert(is(build_layout("x", kRig, channel<7>("arm", rotations("lhumerus", "lradius"))).fault,
                 LayoutProblem::channel_size_mismatch, "arm", 6, "", DofKind::rx, 7));
static_assert(is(build_layout("x", kRig, channel("a", rotations("root")), channel("a", rotations("lradius"))).fault,
                 LayoutProblem::duplicate_channel_name, "a", 1, "", DofKind::rx, 0));
static_assert(is(build_layout("x", kRig, channel("a", rotations("root")), channel("e")).fault,
                 LayoutProblem::empty_channel, "e", 1));
static_assert(is(build_layout("", kRig, channel("a", rotations("root"))).fault, LayoutProblem::empty_layout_name, "name", 0));
static_assert(is(build_layout("x", kRig).fault, LayoutProblem::no_channels, "channels", 0));
static_assert(is(build_layout("x", kRig, channel("a", rotations("root"), joints("root", "root"))).fault,
                 LayoutProblem::joint_used_twice_in_a_channel, "a", 1, "root", DofKind::rx, 0));
static_assert(is(build_layout("x", kRig, channel("a", rotations("root"), joints("root")), channel("b", rotations("lradius"))).fault,
                 LayoutProblem::empty_joint_channel, "b", 1));
static_assert(is(build_layout("x", kRig, channel("a", weighted(-1.0f, rotations("root")))).fault,
                 LayoutProblem::velocity_weight_negative_or_not_finite, "a", 0, "root", DofKind::rx));
// The first fault is the one recorded.
static_assert(is(build_layout("x", kRig, channel("a", rotations("nope")), channel("a", rotations("lradius"))).fault,
                 LayoutProblem::dof_not_in_dofs, "a", 0, "nope", DofKind::rx, 0));

// Hand-written layouts get the same entry-naming faults through layout_is_valid.
struct Unfilled {
  static constexpr std::string_view name = "unfilled";
  static constexpr std::array<DofRef, 3> dofs{{{"a", DofKind::rx}, {"b", DofKind::rx}}};
  static constexpr std::array<std::uint16_t, 1> channel_dofs{0};
  static constexpr std::array<ChannelDef, 1> channels{{{"c", 0, 1}}};
};
static_assert(is(detail::array_layout_fault<Unfilled>(), LayoutProblem::empty_bone_name, "dofs", 2));
static_assert(layout_problem<Unfilled>() == LayoutProblem::empty_bone_name);

TEST(LayoutBuilder, DescribesTheNewProblems) {
  EXPECT_EQ(describe(LayoutProblem::dof_not_in_dofs), "a channel lists a DOF that is not in dofs");
  EXPECT_EQ(describe(LayoutProblem::channel_size_mismatch), "a channel lists more or fewer DOFs than declared");
  EXPECT_FALSE(describe(LayoutProblem::joint_used_twice_in_a_channel).empty());
}

}  // namespace
