// Must not compile: the rig lists lhumerus.ry twice, as dofs[7] and dofs[10].
// expect: (duplicate_dof|two DOFs name the same bone)
// expect: "dofs"[^"]*, 10, [^"]*"lhumerus"[^"]*(DofKind::ry, 7>|"ry"\[0\]}, 7, )
#include "deepsig/motion/layout_builder.hpp"

using namespace deepsig;

inline constexpr auto kRig = build_layout(
    "rig",
    rig_dofs(translations("root"), rotations("root", "lhumerus"), joint_dofs("lradius", DofKind::rx),
             joint_dofs("lhumerus", DofKind::ry)),
    channel("left_arm", rotations("lhumerus"), joint_dofs("lradius", DofKind::rx)),
    channel("torso", translations("root"), rotations("root")));
struct Rig : BuiltLayout<kRig> {};
static_assert(layout_is_valid<Rig>());
