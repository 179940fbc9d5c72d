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
};

static_assert(SkeletonLayout<CmuLayout>);
static_assert(layout_is_valid<CmuLayout>());
static_assert(kChannelCount<CmuLayout> == 5 && kLayoutDofCount<CmuLayout> == 62 &&
              kChannelDofCount<CmuLayout> == 37 && kMaxChannelSize<CmuLayout> == 15);

DEEPSIG_END_NAMESPACE
