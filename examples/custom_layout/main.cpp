// custom_layout: defining a channel layout for your own skeleton, in user code.
//
// The CMU BVH conversions (cgspeed, e.g. data/cmu/bvh/01_01.bvh) rename the 31 ASF segments
// (Hips, LHipJoint, LeftUpLeg, LeftLeg, ..., LeftShoulder, LeftArm, LeftForeArm, LeftHand, ...)
// and give every joint three rotation channels, Zrotation Yrotation Xrotation. deepsig's
// CmuLayout names the ASF bones (lhumerus, ...), so it does not fit; this program defines a
// layout for the BVH rig without touching the library, checks it at compile time, maps it
// onto a BVH file and prints the channel partition and the first frame's channel values.
//
//   usage: custom_layout <file.bvh> [frame]      (frame: 0-based, default 0)
//
// Channels (41 of the 96 DOFs), chosen by looking at what the file carries: in 01_01.bvh the
// LeftShoulder/RightShoulder channels are 0 in every frame and LeftHand/RightHand move only
// about X, so each arm is LeftArm and LeftForeArm with all three channels plus LeftHand's
// Xrotation (7, as in the paper). A BVH channel triple is the ASF rotation C*M*C^T, so a
// one-DOF ASF knee shows up in all three channels: each leg is the upper leg and the knee with
// three channels each (6). The torso is the root position and rotation plus LowerBack, Spine
// and Spine1 (15). Fingers, thumbs, feet, toes, neck and head are left out for the reasons
// docs/layout.md gives for CmuLayout.
#include <charconv>
#include <array>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "deepsig/features/features.hpp"
#include "deepsig/io/bvh.hpp"
#include "deepsig/motion/layout.hpp"
#include "deepsig/motion/layout_builder.hpp"

namespace {

using deepsig::DofKind;
using deepsig::DofRef;
using deepsig::RotationOrder;

// The 30 joints below the root, in the file's order (every one has Z, Y, X rotations).
constexpr std::array<std::string_view, 30> kJoints{
    "LHipJoint",    "LeftUpLeg",  "LeftLeg",      "LeftFoot",     "LeftToeBase",    "RHipJoint",
    "RightUpLeg",   "RightLeg",   "RightFoot",    "RightToeBase", "LowerBack",      "Spine",
    "Spine1",       "Neck",       "Neck1",        "Head",         "LeftShoulder",   "LeftArm",
    "LeftForeArm",  "LeftHand",   "LeftFingerBase", "LFingers",   "LThumb",         "RightShoulder",
    "RightArm",     "RightForeArm", "RightHand",  "RightFingerBase", "RFingers",    "RThumb"};

constexpr RotationOrder kZyx = RotationOrder::zyx;  // every BVH joint here: Zrotation Yrotation Xrotation

// The layout, built at compile time (deepsig/motion/layout_builder.hpp): every DOF of the rig in
// frame order, then each channel as its list of joint DOFs and the joints of `positions`
// features (docs/features.md: shoulder, elbow, wrist and hand of each arm; hip, knee, ankle and
// toes of each leg; the root (its trajectory), spine, neck and head for the torso; a joint sits
// at the start of its bone). No sizes are written: they follow from the lists.
inline constexpr auto kCmuBvh = deepsig::build_layout(
    "cmu_bvh31",
    deepsig::rig_dofs(deepsig::translations("Hips"), deepsig::rotations(kZyx, "Hips"), deepsig::rotations(kZyx, kJoints)),
    deepsig::channel("left_arm", deepsig::rotations(kZyx, "LeftArm", "LeftForeArm"),
                     deepsig::joint_dofs("LeftHand", DofKind::rx),
                     deepsig::joints("LeftArm", "LeftForeArm", "LeftHand", "LeftFingerBase")),
    deepsig::channel("right_arm", deepsig::rotations(kZyx, "RightArm", "RightForeArm"),
                     deepsig::joint_dofs("RightHand", DofKind::rx),
                     deepsig::joints("RightArm", "RightForeArm", "RightHand", "RightFingerBase")),
    deepsig::channel("left_leg", deepsig::rotations(kZyx, "LeftUpLeg", "LeftLeg"),
                     deepsig::joints("LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase")),
    deepsig::channel("right_leg", deepsig::rotations(kZyx, "RightUpLeg", "RightLeg"),
                     deepsig::joints("RightUpLeg", "RightLeg", "RightFoot", "RightToeBase")),
    deepsig::channel("torso", deepsig::translations("Hips"), deepsig::rotations(kZyx, "Hips", "LowerBack", "Spine", "Spine1"),
                     deepsig::joints("Hips", "Spine", "Spine1", "Neck1", "Head")));

// The layout type: name, dofs, channel_dofs, channels, channel_joints and joint_channels.
// A misspelt joint above fails to compile here, in one error naming the channel, the entry
// and the DOF (docs/layout.md).
struct CmuBvhLayout : deepsig::BuiltLayout<kCmuBvh> {};

static_assert(deepsig::SkeletonLayout<CmuBvhLayout>);
static_assert(deepsig::layout_is_valid<CmuBvhLayout>());
static_assert(deepsig::kChannelDofCount<CmuBvhLayout> == 41 && deepsig::kLayoutDofCount<CmuBvhLayout> == 96);
static_assert(deepsig::HasChannelJoints<CmuBvhLayout> && deepsig::joint_channels_are_valid<CmuBvhLayout>());

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::fprintf(stderr, "usage: %s <file.bvh> [frame]\n", argc > 0 ? argv[0] : "custom_layout");
    return 2;
  }
  std::size_t frame = 0;
  if (argc == 3) {
    const std::string_view arg = argv[2];
    const auto [end, ec] = std::from_chars(arg.data(), arg.data() + arg.size(), frame);
    if (ec != std::errc() || end != arg.data() + arg.size()) {
      std::fprintf(stderr, "custom_layout: frame must be a non-negative integer, got '%s'\n", argv[2]);
      return 2;
    }
  }
  try {
    const deepsig::Clip clip = deepsig::read_bvh(argv[1]);
    const deepsig::LayoutMap<CmuBvhLayout> map(clip.skeleton);  // throws if a bone is missing
    std::printf("layout %s: %zu channels, %zu of %zu DOFs; skeleton '%s': %zu joints, %zu frames\n",
                std::string(CmuBvhLayout::name).c_str(), deepsig::kChannelCount<CmuBvhLayout>,
                deepsig::kChannelDofCount<CmuBvhLayout>, deepsig::kLayoutDofCount<CmuBvhLayout>,
                clip.skeleton.name().c_str(), clip.skeleton.joint_count(), clip.motion.frames());
    // The same layout at run time (what a model file stores) gives positions features too.
    const deepsig::LayoutSpec spec = deepsig::make_layout_spec<CmuBvhLayout>();
    const deepsig::FeatureExtractor fx(spec, deepsig::FeatureSpec{deepsig::FeatureKind::positions, 50}, clip.skeleton);
    std::printf("positions features: %zu, %zu, %zu, %zu, %zu values per segment\n", fx.input_size(0), fx.input_size(1),
                fx.input_size(2), fx.input_size(3), fx.input_size(4));
    if (frame >= clip.motion.frames()) {
      std::fprintf(stderr, "custom_layout: frame %zu out of range (the file has %zu)\n", frame, clip.motion.frames());
      return 1;
    }
    std::printf("frame %zu:\n", frame);
    std::vector<double> values(deepsig::kMaxChannelSize<CmuBvhLayout>);
    for (std::size_t c = 0; c < deepsig::kChannelCount<CmuBvhLayout>; ++c) {
      const auto& ch = CmuBvhLayout::channels[c];
      const std::span<double> out(values.data(), ch.size);
      map.channel_values(clip.motion.frame(frame), c, out);
      std::printf("%-9s (%2u):", std::string(ch.name).c_str(), static_cast<unsigned>(ch.size));
      for (std::size_t k = 0; k < ch.size; ++k) {
        const DofRef& ref = CmuBvhLayout::dofs[CmuBvhLayout::channel_dofs[ch.first + k]];
        std::printf(" %s.%s=%.4g", std::string(ref.bone).c_str(), std::string(deepsig::dof_name(ref.kind)).c_str(),
                    out[k]);
      }
      std::printf("\n");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "custom_layout: %s\n", e.what());
    return 1;
  }
  return 0;
}
