// Must compile: the control for the other files here (same include path and flags), with the
// layouts they break written correctly.
// expect-success
#include "deepsig/motion/layout_builder.hpp"

using namespace deepsig;

inline constexpr auto kRig = build_layout(
    "rig", rig_dofs(translations("root"), rotations("root", "lclavicle", "lhumerus", "lradius")),
    channel<7>("left_arm", rotations("lclavicle", "lhumerus"), joint_dofs("lradius", DofKind::rx)),
    channel("torso", translations("root"), rotations("root")));
struct Rig : BuiltLayout<kRig> {};
static_assert(SkeletonLayout<Rig> && layout_is_valid<Rig>());
static_assert(kChannelDofCount<Rig> == 13);
inline int use(const Skeleton& s) { return static_cast<int>(LayoutMap<Rig>(s).skeleton_dof_count()); }

struct Literal {
  static constexpr std::string_view name = "literal";
  static constexpr std::array<DofRef, 4> dofs{{
      {"root", DofKind::tx}, {"lhumerus", DofKind::rx}, {"lhumerus", DofKind::ry}, {"lhumerus", DofKind::rz}}};
  static constexpr auto channel_dofs = dof_indices(dofs, std::array<DofRef, 2>{{{"lhumerus", DofKind::ry}, {"root", DofKind::tx}}});
  static constexpr auto channels = make_channels(std::array<ChannelSpec, 2>{{{"arm", 1}, {"torso", 1}}});
};
static_assert(layout_is_valid<Literal>());
