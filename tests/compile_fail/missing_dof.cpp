// Must not compile: channel "left_arm" asks for lradius.ry, but the rig gives lradius only rx.
// expect: (dof_not_in_dofs|not in dofs)
// expect: "left_arm"[^"]*, 3, [^"]*"lradius"[^"]*(DofKind::ry|"ry")
#include "deepsig/motion/layout_builder.hpp"

using namespace deepsig;

inline constexpr auto kRig = build_layout(
    "rig", rig_dofs(translations("root"), rotations("root", "lhumerus"), joint_dofs("lradius", DofKind::rx)),
    channel("left_arm", rotations("lhumerus"), joint_dofs("lradius", DofKind::ry)),
    channel("torso", translations("root"), rotations("root")));
struct Rig : BuiltLayout<kRig> {};
static_assert(layout_is_valid<Rig>());
