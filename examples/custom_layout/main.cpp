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
#include <algorithm>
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

namespace {

using deepsig::ChannelSpec;
using deepsig::DofKind;
using deepsig::DofRef;

// The 30 joints below the root, in the file's order (every one has Z, Y, X rotations).
constexpr std::array<std::string_view, 30> kJoints{
    "LHipJoint",    "LeftUpLeg",  "LeftLeg",      "LeftFoot",     "LeftToeBase",    "RHipJoint",
    "RightUpLeg",   "RightLeg",   "RightFoot",    "RightToeBase", "LowerBack",      "Spine",
    "Spine1",       "Neck",       "Neck1",        "Head",         "LeftShoulder",   "LeftArm",
    "LeftForeArm",  "LeftHand",   "LeftFingerBase", "LFingers",   "LThumb",         "RightShoulder",
    "RightArm",     "RightForeArm", "RightHand",  "RightFingerBase", "RFingers",    "RThumb"};

// Every DOF of the rig in frame order, built at compile time instead of typed out 96 times.
consteval std::array<DofRef, 96> all_dofs() {
  std::array<DofRef, 96> d{};
  std::size_t k = 0;
  for (DofKind kind : {DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz, DofKind::ry, DofKind::rx})
    d[k++] = {"Hips", kind};
  for (std::string_view joint : kJoints)
    for (DofKind kind : {DofKind::rz, DofKind::ry, DofKind::rx}) d[k++] = {joint, kind};
  return d;
}

// The three rotation channels of one joint, for the channel lists below.
consteval std::array<DofRef, 3> zyx(std::string_view joint) {
  return {{{joint, DofKind::rz}, {joint, DofKind::ry}, {joint, DofKind::rx}}};
}

consteval std::array<DofRef, 1> one(std::string_view joint, DofKind kind) { return {{{joint, kind}}}; }

template <std::size_t... N>
consteval auto concat(const std::array<DofRef, N>&... parts) {
  std::array<DofRef, (N + ...)> out{};
  std::size_t k = 0;
  ((std::copy(parts.begin(), parts.end(), out.begin() + static_cast<std::ptrdiff_t>(k)), k += N), ...);
  return out;
}

struct CmuBvhLayout {
  static constexpr std::string_view name = "cmu_bvh31";
  static constexpr std::array<DofRef, 96> dofs = all_dofs();
  static constexpr auto channel_dofs = deepsig::dof_indices(
      dofs, concat(zyx("LeftArm"), zyx("LeftForeArm"), one("LeftHand", DofKind::rx),      // left_arm
                   zyx("RightArm"), zyx("RightForeArm"), one("RightHand", DofKind::rx),  // right_arm
                   zyx("LeftUpLeg"), zyx("LeftLeg"),                               // left_leg
                   zyx("RightUpLeg"), zyx("RightLeg"),                             // right_leg
                   std::array<DofRef, 6>{{{"Hips", DofKind::tx}, {"Hips", DofKind::ty},
                                          {"Hips", DofKind::tz}, {"Hips", DofKind::rz},
                                          {"Hips", DofKind::ry}, {"Hips", DofKind::rx}}},
                   zyx("LowerBack"), zyx("Spine"), zyx("Spine1")));                // torso
  static constexpr auto channels = deepsig::make_channels(std::array<ChannelSpec, 5>{
      {{"left_arm", 7}, {"right_arm", 7}, {"left_leg", 6}, {"right_leg", 6}, {"torso", 15}}});
  // The joints of `positions` features (docs/features.md): shoulder, elbow, wrist and hand of
  // each arm; hip, knee, ankle and toes of each leg; the root (its trajectory), spine, neck and
  // head for the torso. A joint sits at the start of its bone.
  static constexpr std::array<std::string_view, 21> channel_joints{{
      "LeftArm", "LeftForeArm", "LeftHand", "LeftFingerBase",
      "RightArm", "RightForeArm", "RightHand", "RightFingerBase",
      "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase",
      "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase",
      "Hips", "Spine", "Spine1", "Neck1", "Head"}};
  static constexpr auto joint_channels = deepsig::make_channels(std::array<ChannelSpec, 5>{
      {{"left_arm", 4}, {"right_arm", 4}, {"left_leg", 4}, {"right_leg", 4}, {"torso", 5}}});
};

static_assert(deepsig::SkeletonLayout<CmuBvhLayout>);
static_assert(deepsig::layout_is_valid<CmuBvhLayout>());
static_assert(deepsig::kChannelDofCount<CmuBvhLayout> == 41);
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
