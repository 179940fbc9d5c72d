// Tests for io/asf.hpp: the joint mapping, tolerance of real-file quirks (line ends, order,
// case, limits spelling, radians), exact error messages, the writer's precondition, and the
// whole corpus (DEEPSIG_DATA) parsed and round-tripped.
#include <deepsig/io/asf.hpp>

#include <gtest/gtest.h>

#include "io/io_fixtures.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace deepsig;

namespace {

using io_test::kTinyAsf;

using io_test::corpus;

using io_test::replace;
using io_test::with_line_ends;

/// The message parse_asf throws for `text`, or "" if it does not throw.
std::string asf_error(const std::string& text) {
  try {
    (void)parse_asf(text, "t.asf");
  } catch (const parse_error& e) {
    return e.what();
  }
  return "";
}

void expect_same_skeleton(const Skeleton& a, const Skeleton& b) {
  EXPECT_EQ(a.name(), b.name());
  EXPECT_EQ(a.format(), b.format());
  EXPECT_EQ(a.length_unit(), b.length_unit());
  EXPECT_EQ(a.mass_unit(), b.mass_unit());
  EXPECT_EQ(a.dof_count(), b.dof_count());
  ASSERT_EQ(a.joint_count(), b.joint_count());
  for (std::size_t i = 0; i < a.joint_count(); ++i) {
    const Joint& x = a.joint(i);
    const Joint& y = b.joint(i);
    SCOPED_TRACE("joint " + x.name);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.end_site, y.end_site);
    EXPECT_EQ(x.offset, y.offset);
    EXPECT_EQ(x.axis.m, y.axis.m);
    EXPECT_EQ(x.axis_degrees, y.axis_degrees);
    EXPECT_EQ(x.axis_order, y.axis_order);
    EXPECT_EQ(x.first_dof, y.first_dof);
    EXPECT_EQ(x.dof_count, y.dof_count);
    EXPECT_EQ(x.dofs, y.dofs);
    EXPECT_EQ(x.limits, y.limits);
    EXPECT_EQ(x.rotation_order, y.rotation_order);
    EXPECT_EQ(x.rotation_count, y.rotation_count);
    EXPECT_EQ(x.convention, y.convention);
    EXPECT_EQ(x.direction, y.direction);
    EXPECT_EQ(x.length, y.length);
  }
}

std::vector<std::string> joint_names(const Skeleton& s) {
  std::vector<std::string> out;
  for (const Joint& j : s.joints()) out.push_back(j.name);
  return out;
}

}  // namespace

TEST(Asf, MapsTinyFileOntoJointModel) {
  const Skeleton s = parse_asf(kTinyAsf, "tiny.asf");
  EXPECT_EQ(s.name(), "tiny");
  EXPECT_EQ(s.format(), SourceFormat::asf);
  EXPECT_EQ(s.length_unit(), 0.45);
  EXPECT_EQ(s.mass_unit(), 1.0);
  // Depth-first, children in hierarchy order, an end site after every leaf bone.
  EXPECT_EQ(joint_names(s), (std::vector<std::string>{"root", "lhipjoint", "lfemur", "lfemur_end", "lowerback",
                                                      "lhumerus", "lhumerus_end"}));
  EXPECT_EQ(s.bone_count(), 5u);
  EXPECT_EQ(s.dof_count(), 6u + 3u + 3u + 2u);

  const Joint& root = s.joint(0);
  EXPECT_EQ(root.parent, -1);
  EXPECT_EQ(root.offset, (Vec3{1, 2, 3}));
  EXPECT_EQ(root.axis_degrees, (Vec3{0, 5, 0}));
  ASSERT_EQ(root.dof_count, 6);
  EXPECT_EQ(root.dofs[0], DofKind::tx);
  EXPECT_EQ(root.dofs[5], DofKind::rz);

  const Joint& hip = s.joint(1);
  EXPECT_EQ(hip.parent, 0);
  EXPECT_EQ(hip.offset, (Vec3{0, 0, 0}));  // children of the root start at the root
  EXPECT_EQ(hip.dof_count, 0);
  EXPECT_EQ(hip.length, 2.52691);

  const Joint& femur = s.joint(2);
  EXPECT_EQ(femur.parent, 1);
  EXPECT_EQ(femur.offset, (Vec3{0.655637, -0.713449, 0.247245} * 2.52691));
  EXPECT_EQ(femur.axis_degrees, (Vec3{0, 0, 20}));
  EXPECT_EQ(femur.axis_order, (std::array<Axis, 3>{Axis::x, Axis::y, Axis::z}));
  EXPECT_EQ(femur.convention, RotationConvention::first_applied_first);
  ASSERT_EQ(femur.dof_count, 3);
  EXPECT_EQ(femur.first_dof, 6u);
  EXPECT_EQ(femur.limits[0], (DofLimits{-160, 20}));
  EXPECT_EQ(femur.limits[1], (DofLimits{-70, 70}));
  EXPECT_EQ(femur.limits[2], (DofLimits{-60, 70}));

  const Joint& femur_end = s.joint(3);
  EXPECT_TRUE(femur_end.end_site);
  EXPECT_EQ(femur_end.parent, 2);
  EXPECT_EQ(femur_end.offset, (Vec3{0.34202, -0.939693, 0} * 7.59371));
  EXPECT_EQ(femur_end.dof_count, 0);

  const Joint& back = s.joint(4);
  EXPECT_EQ(back.parent, 0);
  EXPECT_EQ(back.limits[2], (DofLimits{-30, 30}));  // three pairs on one line
  const Joint& humerus = s.joint(5);
  EXPECT_EQ(humerus.parent, 4);
  EXPECT_EQ(humerus.offset, (Vec3{0, 2, 0}));
  EXPECT_EQ(humerus.limits[1], (DofLimits{-180, 0}));  // "( -180 0 )"
  EXPECT_EQ(s.find_dof("lhumerus", DofKind::rz), std::optional<std::size_t>(13));
}

TEST(Asf, LineEndingsGiveIdenticalSkeletons) {
  const Skeleton lf = parse_asf(kTinyAsf, "t.asf");
  for (const char* mode : {"crlf", "cr", "mixed"}) {
    SCOPED_TRACE(mode);
    const Skeleton other = parse_asf(with_line_ends(kTinyAsf, mode), "t.asf");
    expect_same_skeleton(lf, other);
  }
}

TEST(Asf, BonesAndHierarchyInAnyOrderAndAnyCase) {
  // Bones defined in reverse order, hierarchy parents listed children-first, keywords in odd
  // case, DOF names upper case, axis order lower case, a limits pair split over two lines.
  const std::string text =
      ":NAME tiny\n:Units\n  LENGTH 0.45\n  angle DEG\n  time 1 sec\n"
      ":ROOT\n  ORDER tx ty tz rx ry rz\n  axis xyz\n  position 1 2 3\n  orientation 0 5 0\n"
      ":BoneData\n"
      " BEGIN\n  name lhumerus\n  direction 1 0 0\n  length 5\n  axis 0 0 -90 XYZ\n  dof RX RZ\n"
      "  limits (-90\n 90) (-180 0)\n END\n"
      " begin\n  name lowerback\n  direction 0 1 0\n  length 2\n  axis 0 0 0 XYZ\n  dof rx ry rz\n"
      "  limits (-20.0 45.0) (-30.0 30.0) (-30.0 30.0)\n end\n"
      " begin\n  name lfemur\n  direction 0.34202 -0.939693 0\n  length 7.59371\n  axis 0 0 20 XYZ\n"
      "  dof rx ry rz\n  limits (-160.0 20.0) (-70.0 70.0) (-60.0 70.0)\n end\n"
      " begin\n  id 1\n  name lhipjoint\n  direction 0.655637 -0.713449 0.247245\n  length 2.52691\n"
      "  axis 0 0 0 XYZ\n end\n"
      ":HIERARCHY\n begin\n  lowerback lhumerus\n  lhipjoint lfemur\n  root lhipjoint lowerback\n END\n";
  const Skeleton a = parse_asf(kTinyAsf, "t.asf");
  const Skeleton b = parse_asf(text, "t.asf");
  expect_same_skeleton(a, b);
  // A parent may be split over several hierarchy lines; children keep the listed order.
  const Skeleton c = parse_asf(replace(kTinyAsf, "    root lhipjoint lowerback\n", "    root lhipjoint\n    root lowerback\n"),
                               "t.asf");
  expect_same_skeleton(a, c);
  const Skeleton d = parse_asf(replace(kTinyAsf, "    root lhipjoint lowerback\n", "    root lowerback lhipjoint\n"),
                               "t.asf");
  EXPECT_EQ(joint_names(d), (std::vector<std::string>{"root", "lowerback", "lhumerus", "lhumerus_end", "lhipjoint",
                                                      "lfemur", "lfemur_end"}));
}

TEST(Asf, RadiansAreConvertedToDegrees) {
  std::string text = replace(kTinyAsf, "angle deg", "angle rad");
  text = replace(text, "orientation 0 5 0", "orientation 0 0.5 0");
  text = replace(text, "axis 0 0 20  XYZ", "axis 0 0 0.25  XYZ");
  text = replace(text, "limits (-160.0 20.0)", "limits (-1.5 inf)");
  const Skeleton s = parse_asf(text, "t.asf");
  EXPECT_DOUBLE_EQ(s.joint(0).axis_degrees.y, 0.5 * kRadToDeg);
  EXPECT_DOUBLE_EQ(s.joint(2).axis_degrees.z, 0.25 * kRadToDeg);
  EXPECT_DOUBLE_EQ(s.joint(2).limits[0].lo, -1.5 * kRadToDeg);
  EXPECT_EQ(s.joint(2).limits[0].hi, std::numeric_limits<double>::infinity());
  EXPECT_DOUBLE_EQ(s.joint(2).limits[1].hi, 70.0 * kRadToDeg);
  // Directions and lengths are not angles.
  EXPECT_EQ(s.joint(2).length, 7.59371);
}

TEST(Asf, WriteThenParseIsExact) {
  const Skeleton s = parse_asf(kTinyAsf, "t.asf");
  const std::string w = write_asf(s);
  EXPECT_NE(w.find(":version 1.10\n:name tiny\n"), std::string::npos);
  EXPECT_NE(w.find("  angle deg\n"), std::string::npos);
  EXPECT_NE(w.find("    id 4\n    name lhumerus\n"), std::string::npos);
  EXPECT_NE(w.find("    axis 0 0 20 XYZ\n    dof rx ry rz\n    limits (-160 20)\n           (-70 70)\n"),
            std::string::npos);
  EXPECT_NE(w.find("    root lhipjoint lowerback\n"), std::string::npos);
  EXPECT_EQ(w.find("_end"), std::string::npos);  // end sites are not bones
  const Skeleton back = parse_asf(w, "w.asf");
  expect_same_skeleton(s, back);
  EXPECT_EQ(write_asf(back), w);

  // Unlimited DOFs written as inf read back as unlimited.
  const Skeleton inf = parse_asf(replace(kTinyAsf, "limits (-160.0 20.0)", "limits (-inf inf)"), "t.asf");
  expect_same_skeleton(inf, parse_asf(write_asf(inf), "w.asf"));
}

TEST(Asf, SaveAndReadFile) {
  const fs::path dir = fs::path(DEEPSIG_TEST_TMP_DIR) / "asf_save";
  fs::create_directories(dir);
  const Skeleton s = parse_asf(kTinyAsf, "t.asf");
  save_asf(dir / "tiny.asf", s);
  expect_same_skeleton(s, read_asf(dir / "tiny.asf"));
  try {
    (void)read_asf(dir / "missing.asf");
    ADD_FAILURE() << "no io_error";
  } catch (const io_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.asf: error: cannot open"), std::string::npos) << e.what();
  }
}

TEST(Asf, WriterRejectsSkeletonsAsfCannotExpress) {
  RawSkeleton raw;
  raw.name = "bvh-like";
  raw.format = SourceFormat::bvh;
  RawJoint root;
  root.name = "Hips";
  root.dofs = {DofKind::tx, DofKind::ty, DofKind::tz, DofKind::rz, DofKind::ry, DofKind::rx};
  RawJoint spine;
  spine.name = "Spine";
  spine.parent = 0;
  spine.offset = {0, 1, 0};  // children of the root must start at the root in ASF
  spine.dofs = {DofKind::rz, DofKind::ry, DofKind::rx};
  raw.joints = {root, spine};
  try {
    (void)write_asf(build_skeleton(raw));
    ADD_FAILURE() << "no skeleton_error";
  } catch (const skeleton_error& e) {
    EXPECT_STREQ(e.what(),
                 "skeleton 'bvh-like' cannot be written as ASF: joint 'Spine' has an offset that is not its parent's "
                 "direction * length (children of the root must have a zero offset)");
  }
  raw.joints[1].offset = {};
  raw.joints[1].name = "left arm";
  try {
    (void)write_asf(build_skeleton(raw));
    ADD_FAILURE() << "no skeleton_error";
  } catch (const skeleton_error& e) {
    EXPECT_STREQ(e.what(),
                 "skeleton 'bvh-like': joint 'left arm' cannot be written to ASF/AMC: the name contains a blank or "
                 "control byte");
  }
  // An ASF-shaped skeleton from elsewhere writes, and the root is called root.
  raw.joints[1].name = "Spine";
  raw.joints[1].direction = {0, 1, 0};
  raw.joints[1].length = 3;
  RawJoint tip;
  tip.name = "Spine_tip";
  tip.parent = 1;
  tip.end_site = true;
  tip.offset = {0, 3, 0};
  raw.joints.push_back(tip);
  const std::string w = write_asf(build_skeleton(raw));
  const Skeleton back = parse_asf(w, "w.asf");
  EXPECT_EQ(joint_names(back), (std::vector<std::string>{"root", "Spine", "Spine_end"}));
  EXPECT_EQ(back.joint(2).offset, (Vec3{0, 3, 0}));
  EXPECT_EQ(back.joint(0).dofs[3], DofKind::rz);
}

// ---- exact error messages -------------------------------------------------------------------

TEST(AsfErrors, EmptyAndSectionless) {
  EXPECT_EQ(asf_error(""), "t.asf:1:1: error: file is empty");
  EXPECT_EQ(asf_error(" \r\n\t\n"), "t.asf:1:1: error: file is empty");
  EXPECT_EQ(asf_error("# only a comment\n:version 1.10\n:name x\n"), "t.asf:4:1: error: no :bonedata section");
  EXPECT_EQ(asf_error("name lfemur\n"), "t.asf:1:1: error: expected a section keyword such as ':bonedata', found 'name'");
}

TEST(AsfErrors, TruncatedBone) {
  const std::string text(kTinyAsf);
  const std::string cut = text.substr(0, text.find("    dof rx ry rz\n"));
  EXPECT_EQ(asf_error(cut), "t.asf:29:1: error: unexpected end of file: 'begin' of a bone on line 23 has no 'end'");
  EXPECT_EQ(asf_error(cut + ":hierarchy\n"),
            "t.asf:29:1: error: unexpected section keyword: 'begin' of a bone on line 23 has no 'end'");
  const std::string no_end = replace(kTinyAsf, "    lowerback lhumerus\n  end\n", "    lowerback lhumerus\n");
  EXPECT_EQ(asf_error(no_end),
            "t.asf:58:1: error: unexpected end of file: 'begin' of :hierarchy on line 54 has no 'end'");
}

TEST(AsfErrors, BadNumbers) {
  EXPECT_EQ(asf_error(replace(kTinyAsf, "direction 0 1 0", "direction 0 abc 0")),
            "t.asf:37:18: error: expected bone direction, found 'abc'");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "length 2\n", "length nan\n")),
            "t.asf:38:13: error: bone length 'nan' is not finite");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "direction 0 1 0", "direction 0 1 inf")),
            "t.asf:37:20: error: bone direction 'inf' is not finite");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "direction 0 1 0", "direction 0 1")),
            "t.asf:37:19: error: expected bone direction, found end of line");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "length 2\n", "length 2 3\n")),
            "t.asf:38:15: error: unexpected '3' after bone length");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "length 2\n", "length -2\n")),
            "t.asf:38:13: error: bone length '-2' is negative");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "(-20.0 45.0)", "(-20.0 nan)")),
            "t.asf:41:19: error: upper limit 'nan' is not finite");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "(-20.0 45.0)", "(-20.0 45.0")),
            "t.asf:41:24: error: expected ')' after the limits pair, found '(-30.0'");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "length 0.45", "length 0")),
            "t.asf:6:10: error: length unit must be positive, found '0'");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "angle deg", "angle grad")),
            "t.asf:7:9: error: unknown angle unit 'grad' (expected 'deg' or 'rad')");
}

TEST(AsfErrors, DofsAndLimits) {
  EXPECT_EQ(asf_error(replace(kTinyAsf, "dof rx rz", "dof rx l")),
            "t.asf:49:12: error: unknown DOF 'l' (expected rx, ry, rz, tx, ty or tz)");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "dof rx rz", "dof rx rx")), "t.asf:49:12: error: DOF 'rx' is listed twice");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "           (-60.0 70.0)\n", "")),
            "t.asf:30:5: error: bone 'lfemur' has 2 limits for 3 DOFs");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "order TX TY TZ RX RY RZ", "order TX TY TZ RX RY RW")),
            "t.asf:11:25: error: unknown root DOF 'RW' (expected TX, TY, TZ, RX, RY or RZ)");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "axis 0 0 20  XYZ", "axis 0 0 20  XXZ")),
            "t.asf:28:19: error: expected axis order such as 'XYZ', found 'XXZ'");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "     length 5\n", "     length 5\n     colour red\n")),
            "t.asf:48:6: error: unknown bone field 'colour' (expected id, name, direction, length, axis, dof or limits)");
}

TEST(AsfErrors, MissingFields) {
  EXPECT_EQ(asf_error(replace(kTinyAsf, "     name lowerback\n", "")), "t.asf:34:3: error: bone has no 'name'");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "     direction 0 1 0\n", "")),
            "t.asf:36:11: error: bone 'lowerback' has no 'direction'");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "     length 2\n", "")), "t.asf:36:11: error: bone 'lowerback' has no 'length'");
}

TEST(AsfErrors, Hierarchy) {
  EXPECT_EQ(asf_error(replace(kTinyAsf, "lowerback lhumerus\n", "lowerback lhumerus lfoot\n")),
            "t.asf:57:24: error: unknown bone 'lfoot' in :hierarchy (not defined in :bonedata)");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "    lowerback lhumerus\n", "")),
            "t.asf:45:11: error: bone 'lhumerus' is not attached to the root in :hierarchy");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "    root lhipjoint lowerback\n", "    root lhipjoint\n    lhumerus lowerback\n")),
            "t.asf:58:15: error: bone 'lhumerus' is part of a cycle in :hierarchy");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "lowerback lhumerus\n", "lowerback lhumerus lfemur\n")),
            "t.asf:57:24: error: bone 'lfemur' has two parents, 'lhipjoint' (line 56) and 'lowerback'");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "name lowerback", "name lfemur")),
            "t.asf:36:11: error: bone 'lfemur' is defined twice (first on line 25)");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "name lowerback", "name root")), "t.asf:36:11: error: bone name 'root' is reserved");
  EXPECT_EQ(asf_error(replace(kTinyAsf, "lowerback lhumerus\n", "lowerback root\n")),
            "t.asf:57:15: error: the root cannot be the child of 'lowerback'");
  const std::string text(kTinyAsf);
  EXPECT_EQ(asf_error(text.substr(0, text.find(":hierarchy"))),
            "t.asf:18:11: error: bone 'lhipjoint' is not attached to the root (the file has no :hierarchy section)");
}

TEST(AsfErrors, FilesInTestData) {
  // Small malformed files kept in tests/data/bad (CRLF line ends, as CMU ships them).
  io_test::expect_bad_files(
      {
          {"truncated.asf", ":29:1: error: unexpected end of file: 'begin' of a bone on line 23 has no 'end'"},
          {"limits_mismatch.asf", ":30:5: error: bone 'lfemur' has 2 limits for 3 DOFs"},
          {"nan_length.asf", ":38:13: error: bone length 'nan' is not finite"},
          {"long_bone.asf",
           ":38:13: error: bone 'lowerback': direction * length is not finite (the bone ends out of the range of a "
           "double)"},
          {"utf16le_nobom.asf", ":1:1: error: UTF-16 is not supported (convert the file to UTF-8)"},
      },
      [](const fs::path& path) { (void)read_asf(path); });
}

// A bone whose direction * length overflows is reported at its length (it was reported at
// the :root line, as "joint 'lhumerus' has a value that is not finite", the child that got the
// offset).
TEST(AsfErrors, OverflowingBoneIsReportedAtItsLength) {
  const std::string big = replace(replace(kTinyAsf, "direction 0 1 0", "direction 0 10 0"), "length 2\n", "length 1e308\n");
  EXPECT_EQ(asf_error(big),
            "t.asf:38:13: error: bone 'lowerback': direction * length is not finite (the bone ends out of the range "
            "of a double)");
  // A leaf bone (its end site gets the offset) too.
  EXPECT_EQ(asf_error(replace(replace(kTinyAsf, "direction 1 0 0", "direction -3 0 0"), "length 5\n", "length 1e308\n")),
            "t.asf:47:13: error: bone 'lhumerus': direction * length is not finite (the bone ends out of the range "
            "of a double)");
  // Large but finite is fine.
  EXPECT_EQ(asf_error(replace(kTinyAsf, "length 2\n", "length 1e308\n")), "");
}

namespace {

/// An ASF with `bones` bones, all children of the root (50 per hierarchy line).
std::string many_bones(std::size_t bones) {
  std::string out =
      ":version 1.10\n:name many\n:units\n  length 1\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n"
      "  position 0 0 0\n  orientation 0 0 0\n:bonedata\n";
  for (std::size_t i = 0; i < bones; ++i) {
    out += "  begin\n    id ";
    out += std::to_string(i + 1);
    out += "\n    name b";
    out += std::to_string(i);
    out += "\n    direction 0 1 0\n    length 1\n    axis 0 0 0 XYZ\n    dof rx\n  end\n";
  }
  out += ":hierarchy\n  begin\n";
  for (std::size_t i = 0; i < bones; ++i) {
    if (i % 50 == 0) out += i == 0 ? "    root" : "\n    root";
    out += " b";
    out += std::to_string(i);
  }
  out += "\n  end\n";
  return out;
}

}  // namespace

// The bone count is capped at kMaxFileJoints (the cap BVH applies to its joints), with the
// error at the first bone too many; a file at the cap parses (quickly: building the skeleton
// is linear in the bones now, it was quadratic).
TEST(AsfErrors, BoneCountIsCapped) {
  const Skeleton at_cap = parse_asf(many_bones(kMaxFileJoints), "t.asf");
  EXPECT_EQ(at_cap.bone_count(), kMaxFileJoints + 1);  // the bones and the root
  EXPECT_EQ(at_cap.joint_count(), 2 * kMaxFileJoints + 1);
  EXPECT_EQ(at_cap.joint(at_cap.joint_count() - 2).name, "b" + std::to_string(kMaxFileJoints - 1));

  // The 'begin' of bone kMaxFileJoints + 1: after 11 header lines and 8 lines per bone.
  const std::size_t line = 11 + 8 * kMaxFileJoints + 1;
  EXPECT_EQ(asf_error(many_bones(kMaxFileJoints + 1)),
            "t.asf:" + std::to_string(line) + ":3: error: more than " + std::to_string(kMaxFileJoints) + " bones");
}

// A UTF-8 byte order mark is skipped (it was "expected a section keyword such as ':bonedata',
// found '\xef\xbb\xbf#'"); UTF-16 is refused with a message that says so.
TEST(Asf, ByteOrderMarkAndUtf16) {
  const Skeleton plain = parse_asf(kTinyAsf, "t.asf");
  expect_same_skeleton(plain, parse_asf("\xEF\xBB\xBF" + std::string(kTinyAsf), "t.asf"));
  expect_same_skeleton(plain, parse_asf("\xEF\xBB\xBF" + with_line_ends(kTinyAsf, "crlf"), "t.asf"));
  EXPECT_EQ(asf_error("\xEF\xBB\xBF"), "t.asf:1:1: error: file is empty");
  EXPECT_EQ(asf_error("\xEF\xBB\xBF\xEF\xBB\xBF:name x\n"),
            "t.asf:1:4: error: expected a section keyword such as ':bonedata', found '\\xef\\xbb\\xbf:name'");
  std::string le;
  for (const char c : std::string(kTinyAsf)) le.append(1, c).append(1, '\0');
  const std::string message = "t.asf:1:1: error: UTF-16 is not supported (convert the file to UTF-8)";
  EXPECT_EQ(asf_error("\xFF\xFE" + le), message);
  EXPECT_EQ(asf_error(le), message);
  EXPECT_EQ(asf_error("\xFE\xFF" + std::string(1, '\0') + le.substr(0, le.size() - 1)), message);  // UTF-16 BE
}

// ---- the corpus -----------------------------------------------------------------------------

TEST(AsfCorpus, EveryAsfParsesAndRoundTrips) {
  const auto root = corpus();
  if (!root) GTEST_SKIP() << "DEEPSIG_DATA not set; set it to the data folder (e.g. /work/shared/data) to run";
  std::size_t files = 0;
  for (const char* sub : {"cmu/asf", "hdm05/asf"}) {
    const fs::path dir = *root / sub;
    ASSERT_TRUE(fs::is_directory(dir)) << dir;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.path().extension() != ".asf") continue;
      SCOPED_TRACE(entry.path().string());
      ++files;
      const Skeleton s = read_asf(entry.path());
      // Every CMU and HDM05 skeleton: root + 30 bones, 62 DOFs, 7 leaf bones.
      EXPECT_EQ(s.bone_count(), 31u);
      EXPECT_EQ(s.dof_count(), 62u);
      EXPECT_EQ(s.joint_count(), 31u + 7u);
      EXPECT_EQ(s.length_unit(), 0.45);
      EXPECT_EQ(s.joint(*s.find_joint("lfemur")).parent, static_cast<std::int32_t>(*s.find_joint("lhipjoint")));
      EXPECT_EQ(s.joint(*s.find_joint("lhipjoint")).dof_count, 0);
      EXPECT_EQ(s.joint(*s.find_joint("lhand")).dof_count, 2);
      const std::string w = write_asf(s);
      const Skeleton back = parse_asf(w, "written");
      expect_same_skeleton(s, back);
      EXPECT_EQ(write_asf(back), w);
    }
  }
  EXPECT_EQ(files, 21u + 5u);
}

TEST(AsfCorpus, KnownValuesOf02) {
  const auto root = corpus();
  if (!root) GTEST_SKIP() << "DEEPSIG_DATA not set; set it to the data folder (e.g. /work/shared/data) to run";
  const Skeleton s = read_asf(*root / "cmu/asf/02.asf");
  EXPECT_EQ(s.name(), "VICON");
  EXPECT_EQ(joint_names(s)[1], "lhipjoint");  // "root lhipjoint rhipjoint lowerback"
  const Joint& foot = s.joint(*s.find_joint("lfoot"));
  EXPECT_EQ(foot.axis_degrees, (Vec3{-90, 7.62852e-016, 20}));
  EXPECT_EQ(foot.limits[1], (DofLimits{-70, 20}));
  const Joint& femur = s.joint(*s.find_joint("lfemur"));
  EXPECT_EQ(femur.offset, (Vec3{0.655637, -0.713449, 0.247245} * 2.52691));
  EXPECT_EQ(femur.length, 7.59371);
}
