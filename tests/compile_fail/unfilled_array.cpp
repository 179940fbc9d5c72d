// Must not compile: a hand-written layout whose dofs array has 5 entries but lists 4, so
// dofs[4] is a default DofRef with no bone name.
// expect: (empty_bone_name|empty bone name)
// expect: "dofs"[^"]*, 4, 
#include "deepsig/motion/layout.hpp"

using namespace deepsig;

struct Rig {
  static constexpr std::string_view name = "rig";
  static constexpr std::array<DofRef, 5> dofs{{
      {"root", DofKind::tx}, {"root", DofKind::ty}, {"root", DofKind::tz}, {"lhumerus", DofKind::rx}}};
  static constexpr std::array<std::uint16_t, 2> channel_dofs{3, 0};
  static constexpr std::array<ChannelDef, 2> channels{{{"arm", 0, 1}, {"torso", 1, 1}}};
};
static_assert(SkeletonLayout<Rig> && layout_is_valid<Rig>());
inline int use(const Skeleton& s) { return static_cast<int>(LayoutMap<Rig>(s).skeleton_dof_count()); }
