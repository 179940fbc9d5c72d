// Must not compile: a hand-written layout lists lhumerus.rx as dofs[1] and again as dofs[3].
// expect: (duplicate_dof|two DOFs name the same bone)
// expect: "dofs"[^"]*, 3, [^"]*"lhumerus"[^"]*(DofKind::rx, 1>|"rx"\[0\]}, 1, )
#include "deepsig/motion/layout.hpp"

using namespace deepsig;

struct Rig {
  static constexpr std::string_view name = "rig";
  static constexpr std::array<DofRef, 4> dofs{{
      {"root", DofKind::tx}, {"lhumerus", DofKind::rx}, {"lhumerus", DofKind::ry}, {"lhumerus", DofKind::rx}}};
  static constexpr std::array<std::uint16_t, 2> channel_dofs{1, 0};
  static constexpr std::array<ChannelDef, 2> channels{{{"arm", 0, 1}, {"torso", 1, 1}}};
};
static_assert(layout_is_valid<Rig>());
