// Must not compile: channel "left_arm" names bone "lhumers" (for "lhumerus"), entry 3.
// The one error names the channel, the entry and the DOF (tests/compile_fail/CMakeLists.txt).
// expect: (dof_not_in_dofs|not in dofs)
// expect: "left_arm"[^"]*, 3, [^"]*"lhumers"[^"]*(DofKind::rx|"rx")
#include "deepsig/motion/layout_builder.hpp"

using namespace deepsig;

inline constexpr auto kRig = build_layout(
    "rig", rig_dofs(translations("root"), rotations("root", "lclavicle", "lhumerus", "lradius")),
    channel("left_arm", rotations("lclavicle", "lhumers"), joint_dofs("lradius", DofKind::rx)),
    channel("torso", translations("root"), rotations("root")));
struct Rig : BuiltLayout<kRig> {};

// Uses of the layout after the error add no errors of their own.
static_assert(SkeletonLayout<Rig> && layout_is_valid<Rig>());
static_assert(kChannelDofCount<Rig> == 13);
inline int use(const Skeleton& s) { return static_cast<int>(LayoutMap<Rig>(s).skeleton_dof_count()); }
