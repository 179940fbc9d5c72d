// deepsig: the paper's channel layout for the 62-DOF CMU (and HDM05) ASF skeleton.
//
// Wang & Neff (MIG 2015), section 4.1: "The typical skeleton in CMU Motion Database has 62
// DOFs. We separate its rotations value into five different channels, and discard DOFs with
// little significance, such as the fingertips and foot toes." The channel inputs are 50x7
// (left arm), 50x7 (right arm), 50x4 (left leg), 50x4 (right leg) and 50x15 (torso). The paper
// does not list which DOFs those are; this layout is our reading of it:
//
//   left_arm  (7)  lclavicle ry rz, lhumerus rx ry rz, lradius rx, lwrist ry
//   right_arm (7)  rclavicle ry rz, rhumerus rx ry rz, rradius rx, rwrist ry
//   left_leg  (4)  lfemur rx ry rz, ltibia rx
//   right_leg (4)  rfemur rx ry rz, rtibia rx
//   torso    (15)  root tx ty tz rx ry rz, lowerback rx ry rz, upperback rx ry rz,
//                  thorax rx ry rz
//
// 37 of the 62 DOFs feed the encoders. Dropped, and why:
//   * hands, fingers, thumbs (l/rhand rx rz, l/rfingers rx, l/rthumb rx rz): CMU states that
//     fingers and thumbs were not captured, and the hand DOFs are tiny and noisy;
//   * feet and toes (l/rfoot rx rz, l/rtoes rx): the paper discards "foot toes", and the foot
//     angles add little to a leg's 4 DOFs beyond ground-contact jitter;
//   * lowerneck, upperneck, head (3 each): small, mostly gaze; the torso's 15 DOFs are better
//     spent on the root trajectory and the spine, which the spatial relocation of section 3.4
//     makes meaningful (root translation and heading relative to the segment's first frame);
//   * l/rhipjoint: these bones have no DOFs.
// The root's translation is in the torso, as the channel budget of 15 requires (6 root + 9
// spine). HDM05's ASF files use the same bone names, hierarchy and DOF lists, so this layout
// serves both databases.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "deepsig/config.hpp"
#include "deepsig/motion/layout.hpp"
#include "deepsig/motion/layout_builder.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {
/// The data of CmuLayout (see the header comment), written with the layout builder
/// (motion/layout_builder.hpp); the arrays are the ones this header held as literals before
/// the builder existed (tests/motion/test_layout_builder.cpp compares them entry by entry).
inline constexpr auto kCmuLayoutData = build_layout(
    "cmu62",
    // Every DOF of the CMU skeleton, in the order an AMC frame lists them.
    rig_dofs(translations("root"), rotations("root", "lowerback", "upperback", "thorax", "lowerneck", "upperneck", "head"),
             joint_dofs("rclavicle", DofKind::ry, DofKind::rz), rotations("rhumerus"),
             joint_dofs("rradius", DofKind::rx), joint_dofs("rwrist", DofKind::ry),
             joint_dofs("rhand", DofKind::rx, DofKind::rz), joint_dofs("rfingers", DofKind::rx),
             joint_dofs("rthumb", DofKind::rx, DofKind::rz),  //
             joint_dofs("lclavicle", DofKind::ry, DofKind::rz), rotations("lhumerus"),
             joint_dofs("lradius", DofKind::rx), joint_dofs("lwrist", DofKind::ry),
             joint_dofs("lhand", DofKind::rx, DofKind::rz), joint_dofs("lfingers", DofKind::rx),
             joint_dofs("lthumb", DofKind::rx, DofKind::rz),  //
             rotations("rfemur"), joint_dofs("rtibia", DofKind::rx), joint_dofs("rfoot", DofKind::rx, DofKind::rz),
             joint_dofs("rtoes", DofKind::rx),  //
             rotations("lfemur"), joint_dofs("ltibia", DofKind::rx), joint_dofs("lfoot", DofKind::rx, DofKind::rz),
             joint_dofs("ltoes", DofKind::rx)),
    // The channels, with the paper's sizes declared (7, 7, 4, 4, 15). The weights are each DOF's
    // weight in the weighted joint-rotation speed of automatic segmentation (section 4.1:
    // "Torso joint rotations are given higher weights than end-effector joint rotations");
    // translations do not count (weight 0): the root's speed through the room is not a pose
    // change. docs/segmentation.md says how the values were chosen. The joints are those whose
    // positions form each channel of `positions` features (features/). A joint sits at the start
    // of its bone (motion/skeleton.hpp), so "lradius" is the elbow and "ltibia" the knee; the
    // root stands for the root trajectory (relative to the segment's first frame), every other
    // joint is taken relative to the root of the same frame. Values per frame: 4 joints x 3
    // coordinates per limb, and 3 (trajectory) + 4 x 3 for the torso: 12, 12, 12, 12, 15
    // (docs/features.md).
    channel<7>("left_arm", weighted(0.7f, joint_dofs("lclavicle", DofKind::ry, DofKind::rz), rotations("lhumerus")),
               weighted(0.4f, joint_dofs("lradius", DofKind::rx)), weighted(0.2f, joint_dofs("lwrist", DofKind::ry)),
               joints("lhumerus", "lradius", "lwrist", "lfingers")),  // shoulder, elbow, wrist, hand
    channel<7>("right_arm", weighted(0.7f, joint_dofs("rclavicle", DofKind::ry, DofKind::rz), rotations("rhumerus")),
               weighted(0.4f, joint_dofs("rradius", DofKind::rx)), weighted(0.2f, joint_dofs("rwrist", DofKind::ry)),
               joints("rhumerus", "rradius", "rwrist", "rfingers")),
    channel<4>("left_leg", weighted(0.7f, rotations("lfemur")), weighted(0.4f, joint_dofs("ltibia", DofKind::rx)),
               joints("lfemur", "ltibia", "lfoot", "ltoes")),  // hip, knee, ankle, ball of foot
    channel<4>("right_leg", weighted(0.7f, rotations("rfemur")), weighted(0.4f, joint_dofs("rtibia", DofKind::rx)),
               joints("rfemur", "rtibia", "rfoot", "rtoes")),
    channel<15>("torso", weighted(0.0f, translations("root")),
                weighted(1.0f, rotations("root", "lowerback", "upperback", "thorax")),
                joints("root", "upperback", "thorax", "lowerneck", "head")));  // trajectory, spine, neck, head
}  // namespace detail

/// The 62 CMU DOFs in AMC order and the paper's five channels (see the header comment):
/// `name` "cmu62", `dofs` (62), `channel_dofs` (37), `channels` (5), `velocity_weights` (37),
/// `channel_joints` (21) and `joint_channels` (5), as static members.
struct CmuLayout : BuiltLayout<detail::kCmuLayoutData> {};

static_assert(SkeletonLayout<CmuLayout>);
static_assert(layout_is_valid<CmuLayout>());
static_assert(HasChannelJoints<CmuLayout> && joint_channels_are_valid<CmuLayout>());
static_assert(HasVelocityWeights<CmuLayout> && velocity_weights_are_valid<CmuLayout>());
static_assert(kChannelCount<CmuLayout> == 5 && kLayoutDofCount<CmuLayout> == 62 &&
              kChannelDofCount<CmuLayout> == 37 && kMaxChannelSize<CmuLayout> == 15);

DEEPSIG_END_NAMESPACE
