// Must not compile: dof_indices (the helper for hand-written layouts) is asked for "lhumers".
// expect: ("lhumers"\) < \(\(const char\*\)"ry"|"lhumers"\[0\]}, {2, &"ry"\[0\]}, 0\))
#include "deepsig/motion/layout.hpp"

using namespace deepsig;

struct Rig {
  static constexpr std::string_view name = "rig";
  static constexpr std::array<DofRef, 4> dofs{{
      {"root", DofKind::tx}, {"lhumerus", DofKind::rx}, {"lhumerus", DofKind::ry}, {"lhumerus", DofKind::rz}}};
  static constexpr auto channel_dofs = dof_indices(dofs, std::array<DofRef, 2>{{{"lhumers", DofKind::ry}, {"root", DofKind::tx}}});
  static constexpr auto channels = make_channels(std::array<ChannelSpec, 2>{{{"arm", 1}, {"torso", 1}}});
};
