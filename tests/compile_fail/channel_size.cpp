// Must not compile: channel "right_arm" is declared with 9 DOFs but lists 8 (one went to the
// left arm). Without a declared size the lists alone decide, and nothing can be miscounted.
// expect: (channel_size_mismatch|more or fewer DOFs than declared)
// expect: "left_arm"[^"]*, 10, [^"]*""[^"]*(DofKind::rx, 9>|"rx"\[0\]}, 9, )
#include "deepsig/motion/layout_builder.hpp"

using namespace deepsig;

inline constexpr auto kRig = build_layout(
    "rig", rig_dofs(rotations("Hand_L", "Arm_L", "Fore_L", "Hand_R", "Arm_R", "Fore_R")),
    channel<9>("left_arm", rotations("Arm_L", "Fore_L", "Hand_L"), joint_dofs("Hand_R", DofKind::ry)),
    channel<9>("right_arm", rotations("Arm_R", "Fore_R"), joint_dofs("Hand_R", DofKind::rx, DofKind::rz)));
struct Rig : BuiltLayout<kRig> {};
static_assert(layout_is_valid<Rig>());
