// Tests for motion/layout.hpp and motion/cmu_layout.hpp: the concept and consteval checks
// (including every problem a broken layout can have), CmuLayout's contents, LayoutMap on
// synthetic and real skeletons with its exact error messages, and a user-defined layout for
// the CMU BVH rig (the same one examples/custom_layout defines).
#include "deepsig/motion/layout.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "deepsig/motion/cmu_layout.hpp"
#include "deepsig/motion/layout_spec.hpp"
#include "motion/kin_fixtures.hpp"

#include "deepsig/io/amc.hpp"
#include "deepsig/io/asf.hpp"
#include "deepsig/io/bvh.hpp"

namespace {

using namespace deepsig;

// ---- compile-time checks ------------------------------------------------------------------

static_assert(SkeletonLayout<CmuLayout>);
static_assert(layout_is_valid<CmuLayout>());
static_assert(layout_problem<CmuLayout>() == LayoutProblem::none);
static_assert(kChannelCount<CmuLayout> == 5);
static_assert(channel_size<CmuLayout>(0) == 7 && channel_size<CmuLayout>(1) == 7 &&
              channel_size<CmuLayout>(2) == 4 && channel_size<CmuLayout>(3) == 4 &&
              channel_size<CmuLayout>(4) == 15);
static_assert(kMaxChannelSize<CmuLayout> == 15);
static_assert(channel_index<CmuLayout>("torso") == 4 && channel_index<CmuLayout>("left_arm") == 0);

// A layout whose members are all right, to derive broken variants from.
struct Good {
  static constexpr std::string_view name = "good";
  static constexpr std::array<DofRef, 4> dofs{{{"a", DofKind::rx}, {"a", DofKind::ry}, {"b", DofKind::rx},
                                               {"c", DofKind::tz}}};
  static constexpr std::array<std::uint16_t, 3> channel_dofs{2, 0, 3};
  static constexpr std::array<ChannelDef, 2> channels{{{"one", 0, 2}, {"two", 2, 1}}};
};
static_assert(SkeletonLayout<Good> && layout_is_valid<Good>());

// Variants: each member can be replaced.
template <std::size_t N = 4, std::size_t M = 3, std::size_t C = 2>
struct Variant {
  std::string_view name = "v";
  std::array<DofRef, N> dofs{};
  std::array<std::uint16_t, M> channel_dofs{};
  std::array<ChannelDef, C> channels{};
};

constexpr Variant<> good_variant() {
  Variant<> v;
  v.name = Good::name;
  v.dofs = Good::dofs;
  v.channel_dofs = Good::channel_dofs;
  v.channels = Good::channels;
  return v;
}

// A layout type made from Good with one edit (a captureless lambda applied to a copy).
template <auto Mutate>
struct Mutated {
  static constexpr Variant<> v = [] {
    Variant<> x = good_variant();
    Mutate(x);
    return x;
  }();
  static constexpr std::string_view name = v.name;
  static constexpr auto dofs = v.dofs;
  static constexpr auto channel_dofs = v.channel_dofs;
  static constexpr auto channels = v.channels;
};

static_assert(layout_problem<Mutated<[](auto&) {}>>() == LayoutProblem::none);
static_assert(layout_problem<Mutated<[](auto& v) { v.name = ""; }>>() ==
              LayoutProblem::empty_layout_name);
static_assert(layout_problem<Mutated<[](auto& v) { v.dofs[1].bone = ""; }>>() ==
              LayoutProblem::empty_bone_name);
static_assert(layout_problem<Mutated<[](auto& v) { v.dofs[3] = {"a", DofKind::rx}; }>>() ==
              LayoutProblem::duplicate_dof);
static_assert(layout_problem<Mutated<[](auto& v) { v.channels[1].name = ""; }>>() ==
              LayoutProblem::empty_channel_name);
static_assert(layout_problem<Mutated<[](auto& v) { v.channels[1].name = "one"; }>>() ==
              LayoutProblem::duplicate_channel_name);
static_assert(layout_problem<Mutated<[](auto& v) { v.channels = {{{"one", 0, 0}, {"two", 0, 3}}}; }>>() ==
              LayoutProblem::empty_channel);
static_assert(layout_problem<Mutated<[](auto& v) { v.channels = {{{"one", 0, 2}, {"two", 1, 1}}}; }>>() ==
              LayoutProblem::channels_out_of_order);
static_assert(layout_problem<Mutated<[](auto& v) { v.channels = {{{"one", 0, 1}, {"two", 1, 1}}}; }>>() ==
              LayoutProblem::channels_do_not_cover);
static_assert(layout_problem<Mutated<[](auto& v) { v.channel_dofs[1] = 4; }>>() ==
              LayoutProblem::dof_index_out_of_range);
static_assert(layout_problem<Mutated<[](auto& v) { v.channel_dofs[2] = 2; }>>() ==
              LayoutProblem::dof_used_twice);

struct NoChannels {
  static constexpr std::string_view name = "none";
  static constexpr std::array<DofRef, 1> dofs{{{"a", DofKind::rx}}};
  static constexpr std::array<std::uint16_t, 0> channel_dofs{};
  static constexpr std::array<ChannelDef, 0> channels{};
};
static_assert(layout_problem<NoChannels>() == LayoutProblem::no_channels);
struct NoDofs {
  static constexpr std::string_view name = "nodofs";
  static constexpr std::array<DofRef, 0> dofs{};
  static constexpr std::array<std::uint16_t, 0> channel_dofs{};
  static constexpr std::array<ChannelDef, 0> channels{};
};
static_assert(layout_problem<NoDofs>() == LayoutProblem::no_dofs);

// Types that are not layouts: a member missing, of the wrong type, or not constexpr.
struct MissingChannels {
  static constexpr std::string_view name = "x";
  static constexpr std::array<DofRef, 1> dofs{};
  static constexpr std::array<std::uint16_t, 1> channel_dofs{};
};
struct WrongIndexType {
  static constexpr std::string_view name = "x";
  static constexpr std::array<DofRef, 1> dofs{};
  static constexpr std::array<int, 1> channel_dofs{};
  static constexpr std::array<ChannelDef, 1> channels{};
};
struct VectorNotArray {
  static constexpr std::string_view name = "x";
  static inline std::vector<DofRef> dofs{};
  [[maybe_unused]] static constexpr std::array<std::uint16_t, 1> channel_dofs{};
  [[maybe_unused]] static constexpr std::array<ChannelDef, 1> channels{};
};
struct NameNotString {
  static constexpr int name = 3;
  [[maybe_unused]] static constexpr std::array<DofRef, 1> dofs{};
  [[maybe_unused]] static constexpr std::array<std::uint16_t, 1> channel_dofs{};
  [[maybe_unused]] static constexpr std::array<ChannelDef, 1> channels{};
};
static_assert(!SkeletonLayout<MissingChannels>);
static_assert(!SkeletonLayout<WrongIndexType>);
static_assert(!SkeletonLayout<VectorNotArray>);
static_assert(!SkeletonLayout<NameNotString>);
static_assert(!SkeletonLayout<int>);

// The custom layout of examples/custom_layout, for the 31-joint CMU BVH rig (01_01.bvh).
constexpr std::array<std::string_view, 30> kBvhJoints{
    "LHipJoint",   "LeftUpLeg",    "LeftLeg",   "LeftFoot",        "LeftToeBase",  "RHipJoint",
    "RightUpLeg",  "RightLeg",     "RightFoot", "RightToeBase",    "LowerBack",    "Spine",
    "Spine1",      "Neck",         "Neck1",     "Head",            "LeftShoulder", "LeftArm",
    "LeftForeArm", "LeftHand",     "LeftFingerBase", "LFingers",   "LThumb",       "RightShoulder",
    "RightArm",    "RightForeArm", "RightHand", "RightFingerBase", "RFingers",     "RThumb"};

consteval std::array<DofRef, 96> bvh_dofs() {
  std::array<DofRef, 96> d{};
  std::size_t k = 0;
  for (DofKind kind : {DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz, DofKind::ry, DofKind::rx})
    d[k++] = {"Hips", kind};
  for (std::string_view joint : kBvhJoints)
    for (DofKind kind : {DofKind::rz, DofKind::ry, DofKind::rx}) d[k++] = {joint, kind};
  return d;
}

consteval std::array<DofRef, 41> bvh_channel_refs() {
  std::array<DofRef, 41> out{};
  std::size_t k = 0;
  auto zyx = [&](std::string_view j) {
    for (DofKind kind : {DofKind::rz, DofKind::ry, DofKind::rx}) out[k++] = {j, kind};
  };
  zyx("LeftArm");
  zyx("LeftForeArm");
  out[k++] = {"LeftHand", DofKind::rx};
  zyx("RightArm");
  zyx("RightForeArm");
  out[k++] = {"RightHand", DofKind::rx};
  for (std::string_view j : {"LeftUpLeg", "LeftLeg", "RightUpLeg", "RightLeg"}) zyx(j);
  for (DofKind kind : {DofKind::tx, DofKind::ty, DofKind::tz}) out[k++] = {"Hips", kind};
  for (std::string_view j : {"Hips", "LowerBack", "Spine", "Spine1"}) zyx(j);
  return out;
}

struct CmuBvhLayout {
  static constexpr std::string_view name = "cmu_bvh31";
  static constexpr std::array<DofRef, 96> dofs = bvh_dofs();
  static constexpr auto channel_dofs = dof_indices(dofs, bvh_channel_refs());
  static constexpr auto channels = make_channels(std::array<ChannelSpec, 5>{
      {{"left_arm", 7}, {"right_arm", 7}, {"left_leg", 6}, {"right_leg", 6}, {"torso", 15}}});
};
static_assert(SkeletonLayout<CmuBvhLayout> && layout_is_valid<CmuBvhLayout>());
static_assert(kChannelDofCount<CmuBvhLayout> == 41 && kLayoutDofCount<CmuBvhLayout> == 96);

// ---- CmuLayout contents -------------------------------------------------------------------

std::vector<std::string> channel_labels(std::size_t c) {
  std::vector<std::string> out;
  const ChannelDef& ch = CmuLayout::channels[c];
  for (std::size_t k = 0; k < ch.size; ++k) {
    const DofRef& r = CmuLayout::dofs[CmuLayout::channel_dofs[ch.first + k]];
    out.push_back(std::string(r.bone) + "." + std::string(dof_name(r.kind)));
  }
  return out;
}

TEST(CmuLayout, ChannelsAreThePapersFive) {
  EXPECT_EQ(CmuLayout::name, "cmu62");
  const std::array<std::string_view, 5> names{"left_arm", "right_arm", "left_leg", "right_leg", "torso"};
  for (std::size_t c = 0; c < 5; ++c) EXPECT_EQ(CmuLayout::channels[c].name, names[c]);
  EXPECT_EQ(channel_labels(0), (std::vector<std::string>{"lclavicle.ry", "lclavicle.rz", "lhumerus.rx", "lhumerus.ry",
                                                          "lhumerus.rz", "lradius.rx", "lwrist.ry"}));
  EXPECT_EQ(channel_labels(1), (std::vector<std::string>{"rclavicle.ry", "rclavicle.rz", "rhumerus.rx", "rhumerus.ry",
                                                          "rhumerus.rz", "rradius.rx", "rwrist.ry"}));
  EXPECT_EQ(channel_labels(2), (std::vector<std::string>{"lfemur.rx", "lfemur.ry", "lfemur.rz", "ltibia.rx"}));
  EXPECT_EQ(channel_labels(3), (std::vector<std::string>{"rfemur.rx", "rfemur.ry", "rfemur.rz", "rtibia.rx"}));
  EXPECT_EQ(channel_labels(4),
            (std::vector<std::string>{"root.tx", "root.ty", "root.tz", "root.rx", "root.ry", "root.rz",
                                      "lowerback.rx", "lowerback.ry", "lowerback.rz", "upperback.rx", "upperback.ry",
                                      "upperback.rz", "thorax.rx", "thorax.ry", "thorax.rz"}));
}

// The CMU skeleton built by hand: AMC bone order, README DOF lists, a depth-first joint order
// that differs from the AMC order (as the ASF reader produces), so frame indices are not the
// layout indices.
RawSkeleton cmu_like() {
  using K = DofKind;
  struct B {
    const char* name;
    const char* parent;
    std::vector<K> dofs;
  };
  const std::vector<B> bones{
      {"lhipjoint", "root", {}},           {"lfemur", "lhipjoint", {K::rx, K::ry, K::rz}},
      {"ltibia", "lfemur", {K::rx}},       {"lfoot", "ltibia", {K::rx, K::rz}},
      {"ltoes", "lfoot", {K::rx}},         {"rhipjoint", "root", {}},
      {"rfemur", "rhipjoint", {K::rx, K::ry, K::rz}}, {"rtibia", "rfemur", {K::rx}},
      {"rfoot", "rtibia", {K::rx, K::rz}}, {"rtoes", "rfoot", {K::rx}},
      {"lowerback", "root", {K::rx, K::ry, K::rz}}, {"upperback", "lowerback", {K::rx, K::ry, K::rz}},
      {"thorax", "upperback", {K::rx, K::ry, K::rz}}, {"lowerneck", "thorax", {K::rx, K::ry, K::rz}},
      {"upperneck", "lowerneck", {K::rx, K::ry, K::rz}}, {"head", "upperneck", {K::rx, K::ry, K::rz}},
      {"lclavicle", "thorax", {K::ry, K::rz}}, {"lhumerus", "lclavicle", {K::rx, K::ry, K::rz}},
      {"lradius", "lhumerus", {K::rx}},    {"lwrist", "lradius", {K::ry}},
      {"lhand", "lwrist", {K::rx, K::rz}}, {"lfingers", "lhand", {K::rx}},
      {"lthumb", "lwrist", {K::rx, K::rz}}, {"rclavicle", "thorax", {K::ry, K::rz}},
      {"rhumerus", "rclavicle", {K::rx, K::ry, K::rz}}, {"rradius", "rhumerus", {K::rx}},
      {"rwrist", "rradius", {K::ry}},      {"rhand", "rwrist", {K::rx, K::rz}},
      {"rfingers", "rhand", {K::rx}},      {"rthumb", "rwrist", {K::rx, K::rz}}};
  RawSkeleton raw;
  raw.name = "VICON";
  raw.format = SourceFormat::asf;
  raw.joints.push_back(kin_test::joint("root", -1, {}, {K::tx, K::ty, K::tz, K::rx, K::ry, K::rz}));
  for (const B& b : bones) {
    std::int32_t parent = -1;
    for (std::size_t i = 0; i < raw.joints.size(); ++i)
      if (raw.joints[i].name == b.parent) parent = static_cast<std::int32_t>(i);
    raw.joints.push_back(kin_test::joint(b.name, parent, {}, b.dofs));
  }
  return raw;
}

TEST(LayoutMap, MapsTheCmuSkeletonByName) {
  const Skeleton s = build_skeleton(cmu_like());
  ASSERT_EQ(s.dof_count(), 62u);
  const LayoutMap<CmuLayout> map(s);
  EXPECT_EQ(map.skeleton_dof_count(), 62u);
  // Every layout DOF lands on the frame slot of the same bone and kind.
  for (std::size_t i = 0; i < CmuLayout::dofs.size(); ++i) {
    const std::size_t f = map.frame_index(i);
    EXPECT_EQ(s.dof_label(f), std::string(CmuLayout::dofs[i].bone) + "." + std::string(dof_name(CmuLayout::dofs[i].kind)));
  }
  // All 62 slots are used exactly once (the layout lists every DOF).
  std::vector<int> used(62, 0);
  for (std::size_t i = 0; i < 62; ++i) ++used[map.frame_index(i)];
  EXPECT_EQ(std::count(used.begin(), used.end(), 1), 62);
  // channel_values copies frame[slot] in channel order: use values = 1000 + slot.
  std::vector<double> frame(62);
  for (std::size_t d = 0; d < 62; ++d) frame[d] = 1000.0 + static_cast<double>(d);
  for (std::size_t c = 0; c < kChannelCount<CmuLayout>; ++c) {
    std::vector<double> out(channel_size<CmuLayout>(c));
    map.channel_values(frame, c, out);
    const auto labels = channel_labels(c);
    for (std::size_t k = 0; k < out.size(); ++k) {
      EXPECT_EQ(s.dof_label(static_cast<std::size_t>(out[k] - 1000.0)), labels[k]);
      EXPECT_EQ(map.channel_indices(c)[k], static_cast<std::uint32_t>(out[k] - 1000.0));
    }
  }
}

std::string mapping_error(const Skeleton& s) {
  try {
    const LayoutMap<CmuLayout> map(s);
    (void)map;
  } catch (const skeleton_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(LayoutMap, NamesTheMissingBoneOrDof) {
  RawSkeleton raw = cmu_like();
  for (RawJoint& j : raw.joints)
    if (j.name == "lhumerus") j.name = "lupperarm";
  EXPECT_EQ(mapping_error(build_skeleton(raw)), "skeleton 'VICON' has no bone 'lhumerus' (needed by layout 'cmu62')");
  raw = cmu_like();
  for (RawJoint& j : raw.joints)
    if (j.name == "lhumerus") j.dofs = {DofKind::ry, DofKind::rz};
  EXPECT_EQ(mapping_error(build_skeleton(raw)),
            "skeleton 'VICON' bone 'lhumerus' has no DOF 'rx' (needed by layout 'cmu62')");
  // An end site called like a bone does not count as the bone.
  raw = cmu_like();
  for (RawJoint& j : raw.joints)
    if (j.name == "ltoes") j.name = "ltoes2";
  raw.joints.push_back(kin_test::end_site("ltoes", static_cast<std::int32_t>(raw.joints.size() - 1), {}));
  EXPECT_EQ(mapping_error(build_skeleton(raw)), "skeleton 'VICON' has no bone 'ltoes' (needed by layout 'cmu62')");
}

// Every missing bone at once, each with its near match (case, a namespace prefix), and the
// name_prefix option that maps an exporter's prefixed rig onto a layout of plain names.
TEST(LayoutMap, NamesEveryMissingBoneWithNearMatchesAndStripsAPrefix) {
  RawSkeleton raw = cmu_like();
  for (RawJoint& j : raw.joints) {
    if (j.name == "lhumerus") j.name = "LHumerus";
    if (j.name == "rfemur") j.name = "rig:rfemur";
    if (j.name == "ltibia") j.name = "shin_l";
  }
  EXPECT_EQ(mapping_error(build_skeleton(raw)),
            "skeleton 'VICON' does not fit layout 'cmu62': no bone 'lhumerus' (the skeleton has 'LHumerus'), no bone "
            "'rfemur' (the skeleton has 'rig:rfemur'), no bone 'ltibia'");
  // One missing bone keeps the one-line wording, with the hint inside.
  raw = cmu_like();
  for (RawJoint& j : raw.joints)
    if (j.name == "thorax") j.name = "Thorax";
  EXPECT_EQ(mapping_error(build_skeleton(raw)),
            "skeleton 'VICON' has no bone 'thorax' (needed by layout 'cmu62'; the skeleton has 'Thorax')");
  // Every joint with an exporter's prefix: mapped with name_prefix, to the same frame indices.
  raw = cmu_like();
  for (RawJoint& j : raw.joints) j.name = "mixamorig:" + j.name;
  const Skeleton prefixed = build_skeleton(raw);
  EXPECT_NE(mapping_error(prefixed).find("no bone 'lhumerus' (the skeleton has 'mixamorig:lhumerus')"), std::string::npos);
  const LayoutMap<CmuLayout> plain(build_skeleton(cmu_like()));
  const LayoutMap<CmuLayout> stripped(prefixed, "mixamorig:");
  for (std::size_t i = 0; i < kLayoutDofCount<CmuLayout>; ++i) EXPECT_EQ(stripped.frame_index(i), plain.frame_index(i)) << i;
  // The run-time binding gives the same hints.
  try {
    const BoundLayout b(make_layout_spec<CmuLayout>(), prefixed, false);
    FAIL() << "expected skeleton_error";
  } catch (const skeleton_error& e) {
    EXPECT_NE(std::string(e.what()).find("no bone 'lhumerus' (the skeleton has 'mixamorig:lhumerus')"), std::string::npos)
        << e.what();
  }
}

TEST(LayoutMapDeathTest, ChecksShapes) {
#if !(defined(DEEPSIG_ENABLE_ASSERTS) && DEEPSIG_ENABLE_ASSERTS)
  GTEST_SKIP() << "built with DEEPSIG_ASSERT off (DEEPSIG_TEST_ASSERTS=OFF)";
#endif
  const Skeleton s = build_skeleton(cmu_like());
  const LayoutMap<CmuLayout> map(s);
  std::vector<double> frame(61);
  std::vector<double> out(7);
  EXPECT_DEATH(map.channel_values(frame, 0, out), "deepsig assertion failed");
  frame.resize(62);
  out.resize(6);
  EXPECT_DEATH(map.channel_values(frame, 0, out), "deepsig assertion failed");
}

// ---- the corpus ---------------------------------------------------------------------------

TEST(LayoutMapCorpus, EveryCorpusAsfMaps) {
  const auto data = kin_test::data_dir();
  if (!data) GTEST_SKIP() << "DEEPSIG_DATA not set; skipping the corpus layout test";
  std::size_t count = 0;
  for (const char* dir : {"cmu/asf", "hdm05/asf"}) {
    for (const auto& e : std::filesystem::directory_iterator(*data / dir)) {
      if (e.path().extension() != ".asf") continue;
      SCOPED_TRACE(e.path().string());
      const Skeleton s = read_asf(e.path());
      EXPECT_EQ(s.dof_count(), 62u);
      const LayoutMap<CmuLayout> map(s);
      for (std::size_t i = 0; i < CmuLayout::dofs.size(); ++i) {
        EXPECT_EQ(map.frame_index(i), s.find_dof(CmuLayout::dofs[i].bone, CmuLayout::dofs[i].kind));
      }
      ++count;
    }
  }
  EXPECT_EQ(count, 26u) << "21 CMU and 5 HDM05 skeletons";
  // Channel values of a real frame are the AMC values of those bones.
  const Skeleton s = read_asf(*data / "cmu/asf/02.asf");
  const Motion m = read_amc(*data / "cmu/amc/02_01.amc", s);
  const LayoutMap<CmuLayout> map(s);
  std::array<double, kMaxChannelSize<CmuLayout>> buf{};
  for (std::size_t c = 0; c < kChannelCount<CmuLayout>; ++c) {
    const std::span<double> out(buf.data(), channel_size<CmuLayout>(c));
    map.channel_values(m.frame(10), c, out);
    for (std::size_t k = 0; k < out.size(); ++k) {
      const DofRef& r = CmuLayout::dofs[CmuLayout::channel_dofs[CmuLayout::channels[c].first + k]];
      EXPECT_EQ(out[k], m(10, *s.find_dof(r.bone, r.kind)));
    }
  }
}

TEST(LayoutMapCorpus, BvhRigNeedsItsOwnLayout) {
  const auto data = kin_test::data_dir();
  if (!data) GTEST_SKIP() << "DEEPSIG_DATA not set; skipping the corpus layout test";
  const Clip bvh = read_bvh(*data / "cmu/bvh/01_01.bvh");
  // Every missing bone at once, with the near matches the rig has.
  EXPECT_EQ(mapping_error(bvh.skeleton).rfind("skeleton 'Hips' does not fit layout 'cmu62': no bone 'root', no bone "
                                              "'lowerback' (the skeleton has 'LowerBack'), no bone 'upperback', ",
                                              0),
            0u)
      << mapping_error(bvh.skeleton);
  const LayoutMap<CmuBvhLayout> map(bvh.skeleton);
  // Frame 0 is the T-pose cgspeed added: upper legs at -/+17 degrees about z, arms -/+5.
  std::array<double, kMaxChannelSize<CmuBvhLayout>> buf{};
  const std::span<double> legs(buf.data(), channel_size<CmuBvhLayout>(2));
  map.channel_values(bvh.motion.frame(0), 2, legs);
  EXPECT_NEAR(legs[0], -17.0, 1e-9);  // LeftUpLeg.rz
  const std::span<double> arm(buf.data(), channel_size<CmuBvhLayout>(0));
  map.channel_values(bvh.motion.frame(0), 0, arm);
  EXPECT_NEAR(arm[0], -5.0, 1e-9);  // LeftArm.rz
  // The 3ds-Max-named conversions use other names.
  const Clip other = read_bvh(*data / "cmu/bvh/131_01.bvh");
  try {
    const LayoutMap<CmuBvhLayout> m2(other.skeleton);
    (void)m2;
    ADD_FAILURE() << "expected skeleton_error";
  } catch (const skeleton_error& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("skeleton 'Hips' does not fit layout 'cmu_bvh31': no bone 'LeftUpLeg', no bone 'LeftLeg', ", 0), 0u) << m;
    EXPECT_NE(m.find("no bone 'LowerBack' (the skeleton has 'lowerback')"), std::string::npos) << m;
  }
}

#if defined(DEEPSIG_CUSTOM_LAYOUT_PATH)
TEST(CustomLayoutExample, PrintsThePartitionAndAFrame) {
  // Both BVH files are in the sample data shipped with the repository.
  const std::optional<std::filesystem::path> data = std::filesystem::path(DEEPSIG_SAMPLE_DIR);
  const std::filesystem::path out = std::filesystem::path(DEEPSIG_TEST_TMP_DIR) / "custom_layout.txt";
  std::filesystem::create_directories(out.parent_path());
  const std::string cmd = std::string("\"") + DEEPSIG_CUSTOM_LAYOUT_PATH + "\" \"" +
                          (*data / "cmu/bvh/01_01.bvh").string() + "\" > \"" + out.string() + "\"";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("layout cmu_bvh31: 5 channels, 41 of 96 DOFs"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("LeftUpLeg.rz=-17"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("positions features: 600, 600, 600, 600, 750 values per segment"), std::string::npos)
      << text.str();
  // A rig without the layout's bones fails with the library's message.
  const std::string bad = std::string("\"") + DEEPSIG_CUSTOM_LAYOUT_PATH + "\" \"" +
                          (*data / "cmu/bvh/131_01.bvh").string() + "\" 2> \"" + out.string() + "\"";
  EXPECT_NE(std::system(bad.c_str()), 0);
  std::ifstream in2(out);
  std::stringstream err;
  err << in2.rdbuf();
  EXPECT_NE(err.str().find("no bone 'LeftUpLeg'"), std::string::npos) << err.str();
}
#endif

}  // namespace
