// `deepsig info --joints FILE` (a file's joints, DOFs and rotation orders) and `deepsig layout
// FILE` (a starter layout file for the file's rig, every guess marked).
//
// The starter layout recognises joints by name: the part of the body from keywords (CMU ASF
// `lhumerus`, Mixamo `mixamorig:LeftForeArm`, Bandai/Unity `UpperArm_L`, 3ds Max `LeftUpArm`,
// CMU BVH `LeftArm`) and the side from `Left`/`Right` words, a leading `L`/`R` before a capital
// or `_`, or a `_L`/`.L`/` L` suffix, after a namespace prefix (`mixamorig:`) is stripped. Each
// channel takes the rotation DOFs its joints have, in the paper's split: each arm the upper arm,
// forearm and hand; each leg the thigh and shin; the torso the root's position and rotation and
// the spine joints between the root and the neck. `positions` joints follow CmuLayout's shape:
// shoulder, elbow, wrist, hand end; hip, knee, ankle, toe; root, spine, neck, head.
#include "cli.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace cli {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

enum class Side { none, left, right };
enum class Part { unknown, clavicle, upperarm, forearm, wrist, hand, thigh, shin, foot, toe, hips, spine, neck, head };

struct Guess {
  Side side = Side::none;
  Part part = Part::unknown;
  std::string why;  // for the comment that marks the guess
};

// Side and part of a joint name.
Guess recognise(std::string_view original) {
  Guess g;
  std::string_view name = original;
  if (const std::size_t colon = name.rfind(':'); colon != std::string_view::npos) name = name.substr(colon + 1);
  std::string s = lower(name);
  std::string side_why;
  auto strip = [&](std::size_t at, std::size_t len) { s.erase(at, len); };
  if (s.rfind("left", 0) == 0) {
    g.side = Side::left, side_why = "'Left'", strip(0, 4);
  } else if (s.rfind("right", 0) == 0) {
    g.side = Side::right, side_why = "'Right'", strip(0, 5);
  } else if (s.size() > 4 && (s.ends_with("_left") || s.ends_with(".left"))) {
    g.side = Side::left, side_why = "'_Left'", strip(s.size() - 5, 5);
  } else if (s.size() > 5 && (s.ends_with("_right") || s.ends_with(".right"))) {
    g.side = Side::right, side_why = "'_Right'", strip(s.size() - 6, 6);
  } else if (s.size() > 2 && (s.ends_with("_l") || s.ends_with(".l") || s.ends_with(" l") || s.ends_with("-l"))) {
    g.side = Side::left, side_why = "the suffix '" + std::string(name.substr(name.size() - 2)) + "'", strip(s.size() - 2, 2);
  } else if (s.size() > 2 && (s.ends_with("_r") || s.ends_with(".r") || s.ends_with(" r") || s.ends_with("-r"))) {
    g.side = Side::right, side_why = "the suffix '" + std::string(name.substr(name.size() - 2)) + "'", strip(s.size() - 2, 2);
  } else if (name.size() > 1 && (name[0] == 'L' || name[0] == 'R') &&
             (std::isupper(static_cast<unsigned char>(name[1])) || name[1] == '_')) {
    g.side = name[0] == 'L' ? Side::left : Side::right;
    side_why = std::string("the leading '") + name[0] + "'";
    strip(0, name[1] == '_' ? 2 : 1);
  } else if (s.size() > 1 && (s[0] == 'l' || s[0] == 'r') && s[1] == '_') {
    g.side = s[0] == 'l' ? Side::left : Side::right, side_why = "the prefix '" + s.substr(0, 2) + "'", strip(0, 2);
  }
  // CMU ASF names: a lowercase l or r glued to a known part (lhumerus, rfemur).
  static const std::vector<std::pair<std::string_view, Part>> kParts{
      {"clavicle", Part::clavicle}, {"collar", Part::clavicle},   {"shoulder", Part::clavicle},
      {"upperarm", Part::upperarm}, {"uparm", Part::upperarm},    {"humerus", Part::upperarm},
      {"forearm", Part::forearm},   {"lowerarm", Part::forearm},  {"radius", Part::forearm},
      {"elbow", Part::forearm},     {"wrist", Part::wrist},       {"hand", Part::hand},
      {"thigh", Part::thigh},       {"upleg", Part::thigh},       {"upperleg", Part::thigh},
      {"femur", Part::thigh},       {"shin", Part::shin},         {"calf", Part::shin},
      {"lowerleg", Part::shin},     {"tibia", Part::shin},        {"knee", Part::shin},
      {"foot", Part::foot},         {"ankle", Part::foot},        {"toe", Part::toe},
      {"hips", Part::hips},         {"pelvis", Part::hips},       {"root", Part::hips},
      {"spine", Part::spine},       {"chest", Part::spine},       {"thorax", Part::spine},
      {"back", Part::spine},        {"abdomen", Part::spine},     {"torso", Part::spine},
      {"neck", Part::neck},         {"head", Part::head}};
  std::erase_if(s, [](char c) { return c == '_' || c == ' ' || c == '.' || c == '-'; });
  auto prefix_part = [&](std::string_view t) -> std::pair<Part, std::string_view> {
    for (const auto& [key, part] : kParts)
      if (t.rfind(key, 0) == 0) return {part, key};
    return {Part::unknown, {}};
  };
  auto [part, key] = prefix_part(s);
  // CMU ASF names: a lowercase l or r glued to a limb part (lhumerus, rfemur, ltoes).
  if (part == Part::unknown && g.side == Side::none && s.size() > 1 && (s[0] == 'l' || s[0] == 'r')) {
    const auto [p2, k2] = prefix_part(std::string_view(s).substr(1));
    if (p2 != Part::unknown && p2 != Part::hips && p2 != Part::spine && p2 != Part::neck && p2 != Part::head) {
      g.side = s[0] == 'l' ? Side::left : Side::right;
      side_why = std::string("the leading '") + s[0] + "'";
      part = p2;
      key = k2;
    }
  }
  // Whole-word names: "arm" alone is the upper arm, "leg" alone the shin (CMU BVH LeftArm,
  // LeftLeg); then any part keyword inside the name (lowerback, upperneck).
  if (part == Part::unknown && s == "arm") part = Part::upperarm, key = "arm";
  if (part == Part::unknown && s == "leg") part = Part::shin, key = "leg";
  if (part == Part::unknown && s == "hip" && g.side != Side::none) part = Part::thigh, key = "hip";  // 3ds Max LeftHip
  for (std::size_t k = 0; part == Part::unknown && k < kParts.size(); ++k) {
    if (s.find(kParts[k].first) != std::string::npos) part = kParts[k].second, key = kParts[k].first;
  }
  g.part = part;
  if (part != Part::unknown) {
    g.why = "'" + std::string(key) + "'";
    if (g.side != Side::none) g.why += " and " + side_why;
  }
  return g;
}

// Rotation DOFs of joint j, in the order rx ry rz (those it has).
std::vector<deepsig::DofKind> rotations_of(const deepsig::Joint& j) {
  std::vector<deepsig::DofKind> out;
  for (const deepsig::DofKind k : {deepsig::DofKind::rx, deepsig::DofKind::ry, deepsig::DofKind::rz}) {
    const auto kinds = j.dof_kinds();
    if (std::find(kinds.begin(), kinds.end(), k) != kinds.end()) out.push_back(k);
  }
  return out;
}

struct Starter {
  deepsig::LayoutSpec spec;
  std::vector<std::string> notes;  // the '# guess' comments, one per recognised joint
  std::vector<std::string> missing;
};

Starter starter_layout(const deepsig::Skeleton& sk, const deepsig::Motion& motion, const std::string& rig_name) {
  Starter st;
  const auto joints = sk.joints();
  std::vector<Guess> guess(joints.size());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].end_site) continue;
    guess[i] = recognise(joints[i].name);
  }
  // The root that moves: the first joint with a position DOF that changes over the clip (a dummy
  // root above the real one, all zeros, is skipped); else the skeleton's root.
  std::optional<std::size_t> root;
  for (std::size_t i = 0; i < joints.size() && !root; ++i) {
    for (std::uint8_t d = 0; d < joints[i].dof_count && !root; ++d) {
      if (deepsig::is_rotation(joints[i].dofs[d])) continue;
      const std::size_t col = joints[i].first_dof + d;
      for (std::size_t f = 1; f < motion.frames(); ++f) {
        if (motion.frame(f)[col] != motion.frame(0)[col]) {
          root = i;
          break;
        }
      }
    }
  }
  if (!root) root = 0;
  auto first = [&](Side side, Part part) -> std::optional<std::size_t> {
    for (std::size_t i = 0; i < joints.size(); ++i)
      if (!joints[i].end_site && guess[i].side == side && guess[i].part == part) return i;
    return std::nullopt;
  };
  auto child_of = [&](std::size_t p) -> std::optional<std::size_t> {
    for (std::size_t i = p + 1; i < joints.size(); ++i)
      if (joints[i].parent == static_cast<std::int32_t>(p)) return i;
    return std::nullopt;
  };
  auto note = [&](std::size_t i, const std::string& role) {
    const Guess& g = guess[i];
    st.notes.push_back("# guess: " + joints[i].name + " is the " + role +
                       (g.why.empty() ? " (by its place in the hierarchy)" : " (from " + g.why + ")"));
  };
  st.spec.name = rig_name;
  auto add_rotations = [&](deepsig::ChannelSpecRt& ch, std::size_t j) {
    for (const deepsig::DofKind k : rotations_of(joints[j])) {
      ch.dofs.push_back({joints[j].name, k});
      ch.velocity_weights.push_back(1.0f);
    }
  };
  for (const Side side : {Side::left, Side::right}) {
    const std::string sname = side == Side::left ? "left" : "right";
    deepsig::ChannelSpecRt arm;
    arm.name = sname + "_arm";
    auto up = first(side, Part::upperarm);
    const auto fore = first(side, Part::forearm);
    if (!up) {
      // 3ds Max style: LeftCollar is the clavicle and LeftShoulder, its child, the upper arm.
      for (std::size_t i = 1; i < joints.size() && !up; ++i) {
        const auto p = static_cast<std::size_t>(joints[i].parent);
        if (joints[i].parent >= 0 && guess[i].side == side && guess[i].part == Part::clavicle &&
            guess[p].part == Part::clavicle && lower(joints[i].name).find("shoulder") != std::string::npos) {
          up = i;
          guess[i].why += ", below the collar " + joints[p].name;
        }
      }
    }
    const auto hand = first(side, Part::wrist) ? first(side, Part::wrist) : first(side, Part::hand);
    for (const auto& [j, role] : {std::pair{up, "upper arm"}, std::pair{fore, "forearm"}, std::pair{hand, "hand"}}) {
      if (!j) {
        st.missing.push_back(sname + " " + role);
        continue;
      }
      note(*j, sname + " " + role);
      add_rotations(arm, *j);
      arm.joints.push_back(joints[*j].name);
    }
    if (hand) {
      if (const auto end = child_of(*hand)) arm.joints.push_back(joints[*end].name);
    }
    deepsig::ChannelSpecRt leg;
    leg.name = sname + "_leg";
    const auto thigh = first(side, Part::thigh), shin = first(side, Part::shin);
    for (const auto& [j, role] : {std::pair{thigh, "thigh"}, std::pair{shin, "shin"}}) {
      if (!j) {
        st.missing.push_back(sname + " " + role);
        continue;
      }
      note(*j, sname + " " + role);
      add_rotations(leg, *j);
      leg.joints.push_back(joints[*j].name);
    }
    if (const auto foot = first(side, Part::foot)) {
      leg.joints.push_back(joints[*foot].name);
      if (const auto toe = first(side, Part::toe)) {
        leg.joints.push_back(joints[*toe].name);
      } else if (const auto end = child_of(*foot)) {
        leg.joints.push_back(joints[*end].name);
      }
    }
    st.spec.channels.push_back(std::move(arm));
    st.spec.channels.push_back(std::move(leg));
  }
  // Channel order as CmuLayout: left_arm, right_arm, left_leg, right_leg, torso.
  std::swap(st.spec.channels[1], st.spec.channels[2]);
  deepsig::ChannelSpecRt torso;
  torso.name = "torso";
  note(*root, "root (the first joint whose position channels move)");
  for (const deepsig::DofKind k : joints[*root].dof_kinds()) {
    if (deepsig::is_rotation(k)) continue;
    torso.dofs.push_back({joints[*root].name, k});
    torso.velocity_weights.push_back(0.0f);
  }
  add_rotations(torso, *root);
  torso.joints.push_back(joints[*root].name);
  // The spine: joints below the root, above the neck, recognised as spine.
  std::optional<std::size_t> neck = first(Side::none, Part::neck), head = first(Side::none, Part::head);
  for (std::size_t i = *root + 1; i < joints.size(); ++i) {
    if (joints[i].end_site || guess[i].part != Part::spine || guess[i].side != Side::none) continue;
    note(i, "spine");
    add_rotations(torso, i);
    torso.joints.push_back(joints[i].name);
  }
  if (neck) {
    note(*neck, "neck");
    torso.joints.push_back(joints[*neck].name);
  }
  if (head) {
    note(*head, "head");
    torso.joints.push_back(joints[*head].name);
  }
  st.spec.channels.push_back(std::move(torso));
  for (const auto& ch : st.spec.channels)
    if (ch.dofs.empty()) st.missing.push_back("every joint of channel " + ch.name);
  // A rest pose that does not stand upright (Bandai-Namco's bones lie along their x axes) has a
  // height that says little about the body: measure it by the chain from the head to the left
  // foot, which in the CMU and HDM05 T-poses is 0.95-0.99 of the height (docs/features.md).
  const auto foot = first(Side::left, Part::foot);
  if (head && foot) {
    const double height = deepsig::skeleton_size(sk, *root);
    const double chain = deepsig::skeleton_chain_length(sk, *head, *foot);
    if (height < 0.9 * chain) {
      st.spec.size_joints = {joints[*head].name, joints[*foot].name};
      char buf[200];
      std::snprintf(buf, sizeof buf, "the rest pose's height (%.4g) is less than 0.9 of the bone chain %s to %s (%.4g)",
                    height, joints[*head].name.c_str(), joints[*foot].name.c_str(), chain);
      st.notes.push_back("# guess: the rest pose does not stand upright: " + std::string(buf) +
                         ", so the size is that chain (the size line)");
    }
  }
  return st;
}

// `s` as a C++ string literal, quotes included: printable ASCII as it is, except `"` and `\`,
// which are escaped, and every other byte (control characters, UTF-8) as a three-digit octal
// escape, which cannot run into the next character as a hex escape would.
std::string cpp_string(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u >= 0x20 && u < 0x7f) {
      out += c;
    } else {
      out += '\\';
      out += static_cast<char>('0' + (u >> 6));
      out += static_cast<char>('0' + ((u >> 3) & 7));
      out += static_cast<char>('0' + (u & 7));
    }
  }
  return out + "\"";
}

// The struct's name: the layout name with every character that is not a letter or digit as
// `_`, then `_layout`; prefixed with `layout_` when that would start with a digit or `_` (not an
// identifier, or one reserved to the implementation).
std::string cpp_struct_name(std::string_view name) {
  std::string id;
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    id += u < 0x80 && std::isalnum(u) ? c : '_';
  }
  if (id.empty() || id[0] == '_' || std::isdigit(static_cast<unsigned char>(id[0]))) id = "layout_" + id;
  return id + "_layout";
}

// The C++ layout struct of `deepsig layout --cpp`: the members SkeletonLayout, HasVelocityWeights,
// HasChannelJoints and HasSizeJoints read, so make_layout_spec<T>() gives back `s` (tests/layout_cpp/ compiles
// the output for the sample rigs and checks that).
std::string cpp_layout(const deepsig::LayoutSpec& s) {
  std::vector<deepsig::DofSpec> dofs;
  for (const auto& ch : s.channels) dofs.insert(dofs.end(), ch.dofs.begin(), ch.dofs.end());
  const std::string id = cpp_struct_name(s.name);
  std::string out = "// Generated by `deepsig layout --cpp`; check the guesses listed by `deepsig layout`.\n"
                    "#include <deepsig/motion/layout.hpp>\n\nstruct " + id + " {\n"
                    "  static constexpr std::string_view name = " + cpp_string(s.name) + ";\n"
                    "  static constexpr std::array<deepsig::DofRef, " + std::to_string(dofs.size()) + "> dofs{{\n";
  for (const auto& d : dofs) out += "      {" + cpp_string(d.bone) + ", deepsig::DofKind::" + std::string(deepsig::dof_name(d.kind)) + "},\n";
  out += "  }};\n  static constexpr std::array<std::uint16_t, " + std::to_string(dofs.size()) +
         "> channel_dofs = deepsig::dof_indices(dofs, dofs);\n";
  auto channels = [&](const char* member, bool joints) {
    // append, not operator+: GCC 12 reports a false -Wrestrict on the temporaries here.
    const std::string count = std::to_string(s.channels.size());
    out.append("  static constexpr std::array<deepsig::ChannelDef, ").append(count).append("> ").append(member);
    out.append(" = deepsig::make_channels(std::array<deepsig::ChannelSpec, ").append(count).append(">{{\n      ");
    for (const auto& ch : s.channels) {
      out.append("{").append(cpp_string(ch.name)).append(", ");
      out.append(std::to_string(joints ? ch.joints.size() : ch.dofs.size())).append("}, ");
    }
    out += "}});\n";
  };
  channels("channels", false);
  out += "  static constexpr std::array<float, " + std::to_string(dofs.size()) + "> velocity_weights{{";
  for (const auto& ch : s.channels)
    for (const float w : ch.velocity_weights) out.append(w == 0.0f ? std::string("0.0f") : std::to_string(w) + "f").append(", ");
  out += "}};\n";
  if (s.has_joints()) {
    std::size_t n = 0;
    for (const auto& ch : s.channels) n += ch.joints.size();
    out += "  static constexpr std::array<std::string_view, " + std::to_string(n) + "> channel_joints{{\n     ";
    for (const auto& ch : s.channels)
      for (const auto& j : ch.joints) out.append(" ").append(cpp_string(j)).append(",");
    out += "\n  }};\n";
    channels("joint_channels", true);
  }
  if (!s.size_joints.empty()) {
    out.append("  static constexpr std::array<std::string_view, 2> size_joints{{").append(cpp_string(s.size_joints[0]));
    out.append(", ").append(cpp_string(s.size_joints[1])).append("}};\n");
  }
  out += "};\nstatic_assert(deepsig::layout_is_valid<" + id + ">());\n";
  return out;
}

}  // namespace

int cmd_joints(const Args& a) {
  if (a.positional.empty()) throw usage_error("info --joints needs FILE (.bvh, .asf or .amc)");
  const double fps = a.number("fps", 120.0, 1e-6, 1e6);
  AsfCache cache;
  const bool json = a.flag("json");
  if (json) std::printf("[");
  for (std::size_t f = 0; f < a.positional.size(); ++f) {
    const std::string& file = a.positional[f];
    const Loaded l = load_clip(file, a.value("asf") ? std::optional<fs::path>(*a.value("asf")) : std::nullopt, fps, cache);
    const deepsig::Skeleton& sk = l.clip.skeleton;
    if (json) {
      std::printf("%s\n  {\"file\": %s, \"skeleton\": %s, \"joints\": [", f ? "," : "", json_string(file).c_str(),
                  json_string(sk.name()).c_str());
    } else {
      std::printf("%s: skeleton %s, %zu joints, %zu DOFs per frame\n", file.c_str(), sk.name().c_str(), sk.joint_count(),
                  sk.dof_count());
    }
    for (std::size_t i = 0; i < sk.joint_count(); ++i) {
      const deepsig::Joint& j = sk.joint(i);
      std::string dofs, order;
      for (const deepsig::DofKind k : j.dof_kinds()) {
        if (!dofs.empty()) dofs += ' ';
        dofs += deepsig::dof_name(k);
      }
      // Rotation order as the matrix product M = R1 R2 R3 (the last applied to a vector first).
      for (std::uint8_t r = 0; r < j.rotation_count; ++r) {
        const deepsig::DofKind k = j.dofs[j.rotation_order[r]];
        order += static_cast<char>('X' + (static_cast<int>(k) - 3));
      }
      const std::string parent = j.parent < 0 ? "" : sk.joint(static_cast<std::size_t>(j.parent)).name;
      if (json) {
        std::printf("%s\n    {\"name\": %s, \"parent\": %s, \"end_site\": %s, \"dofs\": %s, \"rotation_order\": %s}",
                    i ? "," : "", json_string(j.name).c_str(), j.parent < 0 ? "null" : json_string(parent).c_str(),
                    j.end_site ? "true" : "false", json_string(dofs).c_str(), json_string(order).c_str());
      } else {
        int depth = 0;
        for (std::int32_t p = j.parent; p >= 0; p = sk.joint(static_cast<std::size_t>(p)).parent) ++depth;
        std::printf("  %*s%-*s %-22s%s%s\n", 2 * depth, "", std::max(1, 24 - 2 * depth), j.name.c_str(),
                    j.end_site ? "(end site)" : (dofs.empty() ? "(no DOFs)" : dofs.c_str()),
                    order.empty() ? "" : "  rotation order ", order.c_str());
      }
    }
    if (json) std::printf("]}");
  }
  if (json) std::printf("\n]\n");
  return 0;
}

int cmd_layout(const Args& a) {
  if (a.positional.size() != 1) throw usage_error("layout needs exactly one FILE (.bvh, .asf or .amc)");
  const std::string& file = a.positional[0];
  AsfCache cache;
  const Loaded l = load_clip(file, a.value("asf") ? std::optional<fs::path>(*a.value("asf")) : std::nullopt,
                             a.number("fps", 120.0, 1e-6, 1e6), cache);
  std::string name = a.value_or("name", "");
  if (name.empty()) {
    name = l.clip.skeleton.name();
    if (name.empty() || name.find_first_of(" \t#") != std::string::npos) name = fs::path(file).stem().string();
    for (char& c : name)
      if (c == ' ' || c == '\t' || c == '#') c = '_';
  }
  Starter st = starter_layout(l.clip.skeleton, l.clip.motion, name);
  if (!st.missing.empty()) {
    std::string m;
    for (const auto& x : st.missing) m += (m.empty() ? "" : ", ") + x;
    throw input_error(file + ": could not recognise the joints for: " + m +
                      " (write the layout by hand: docs/layout.md; `deepsig info --joints " + file + "` lists the joints)");
  }
  const bool path = a.flag("path-channel");
  // The root's translations and its joint leave the torso for a channel of their own.
  if (path) st.spec = deepsig::with_path_channel(std::move(st.spec));
  // The result must bind to the file it came from.
  (void)deepsig::BoundLayout(st.spec, l.clip.skeleton, true);
  std::string text;
  if (a.flag("cpp")) {
    text = cpp_layout(st.spec);
  } else {
    text = "# Starter layout for " + file + ", written by `deepsig layout`.\n"
           "# Every joint below was recognised by its name: check each guess, edit what is wrong,\n"
           "# then pass the file to `deepsig train --layout` (docs/layout.md).\n";
    for (const auto& n : st.notes) text += n + "\n";
    if (path) text += "# path: the root's translations and trajectory are their own channel, 'path' (--path-channel)\n";
    text += deepsig::format_layout(st.spec);
  }
  if (const auto out = a.value("output")) {
    deepsig::write_file_atomic(*out, text);
    std::fprintf(stderr, "wrote %s: layout %s, %zu channels (%zu guesses to check)\n", out->c_str(), st.spec.name.c_str(),
                 st.spec.channels.size(), st.notes.size());
  } else {
    std::fputs(text.c_str(), stdout);
  }
  return 0;
}

}  // namespace cli
