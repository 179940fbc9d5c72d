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
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// The 62 CMU DOFs in AMC order and the paper's five channels (see the header comment).
struct CmuLayout {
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

static_assert(SkeletonLayout<CmuLayout>);
static_assert(layout_is_valid<CmuLayout>());
static_assert(HasChannelJoints<CmuLayout> && joint_channels_are_valid<CmuLayout>());
static_assert(HasVelocityWeights<CmuLayout> && velocity_weights_are_valid<CmuLayout>());
static_assert(kChannelCount<CmuLayout> == 5 && kLayoutDofCount<CmuLayout> == 62 &&
              kChannelDofCount<CmuLayout> == 37 && kMaxChannelSize<CmuLayout> == 15);

DEEPSIG_END_NAMESPACE
