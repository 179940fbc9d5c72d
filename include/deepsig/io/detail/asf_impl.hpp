// deepsig: implementation of io/asf.hpp. Include io/asf.hpp, not this file.
//
// The parser makes one pass over the text and collects bones, root fields and hierarchy
// links with the byte offsets of what it read, then resolves names and builds the joint list
// at the end. Resolving last is what lets bones and hierarchy lines come in any order, and the
// stored offsets are what let errors found while resolving still point at the right line.
#pragma once

#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <utility>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/io/file.hpp"
#include "deepsig/io/text.hpp"
#include "deepsig/math/vec.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

// ---- shared by the ASF and AMC writers ------------------------------------------------------

/// Appends `v` in the shortest form that std::from_chars reads back to the same double.
inline void asf_append_number(std::string& out, double v) {
  char buffer[32];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
  DEEPSIG_ASSERT(ec == std::errc());
  (void)ec;
  out.append(buffer, static_cast<std::size_t>(ptr - buffer));
}

/// Throws skeleton_error unless `name` can be written as one ASF/AMC token that reads back
/// as the same bone name.
inline void asf_check_bone_name(const Skeleton& skeleton, const std::string& name) {
  auto fail = [&](const std::string& why) {
    throw skeleton_error("skeleton '" + skeleton.name() + "': joint " + quote_token(name) +
                         " cannot be written to ASF/AMC: " + why);
  };
  if (name.empty()) fail("the name is empty");
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u == 0x7f) fail("the name contains a blank or control byte");
  }
  if (name[0] == '#' || name[0] == ':') fail("the name starts with '#' or ':'");
  if (iequals(name, "begin") || iequals(name, "end")) fail("the name is an ASF keyword");
  if (name == "root") fail("only the root joint may be called 'root'");
}

// ---- parser ----------------------------------------------------------------------------------

/// Maps `rx`, `TY`, ... to a DofKind (case-insensitive).
inline std::optional<DofKind> asf_parse_dof_name(std::string_view t) noexcept {
  constexpr std::array<std::string_view, 6> names{"tx", "ty", "tz", "rx", "ry", "rz"};
  for (std::size_t k = 0; k < names.size(); ++k)
    if (iequals(t, names[k])) return static_cast<DofKind>(k);
  return std::nullopt;
}

/// Parses an axis order such as `XYZ` or `zxy` (a permutation of X, Y, Z).
inline std::optional<std::array<Axis, 3>> asf_parse_axis_order(std::string_view t) noexcept {
  if (t.size() != 3) return std::nullopt;
  std::array<Axis, 3> order{};
  bool seen[3] = {false, false, false};
  for (std::size_t i = 0; i < 3; ++i) {
    char c = t[i];
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
    if (c < 'X' || c > 'Z') return std::nullopt;
    const auto a = static_cast<std::size_t>(c - 'X');
    if (seen[a]) return std::nullopt;
    seen[a] = true;
    order[i] = static_cast<Axis>(a);
  }
  return order;
}

/// Bone::parent of a bone no hierarchy line attaches (-1 is the root).
inline constexpr std::int32_t kAsfNoParent = -2;

inline std::string_view asf_trim(std::string_view s) noexcept {
  while (!s.empty() && TextCursor::is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && TextCursor::is_space(s.back())) s.remove_suffix(1);
  return s;
}

class AsfParser {
 public:
  AsfParser(std::string_view text, const std::string& file) : cur_(text, file) {}

  Skeleton parse() {
    const std::string_view text = cur_.text();
    cur_.seek(text_start(text, cur_.file()));  // past a UTF-8 byte order mark; UTF-16 is refused
    bool blank = true;
    for (const char c : text.substr(cur_.pos())) {
      if (!TextCursor::is_space(c)) {
        blank = false;
        break;
      }
    }
    if (blank) cur_.fail_at(0, "file is empty");
    while (next_content_line()) {
      const std::string_view tok = cur_.token();
      if (tok[0] != ':') {
        cur_.fail_at(cur_.offset_of(tok),
                     "expected a section keyword such as ':bonedata', found " + quote_token(tok));
      }
      const std::string_view kw = tok.substr(1);
      if (iequals(kw, "name")) {
        name_ = std::string(asf_trim(cur_.rest_of_line()));
        cur_.next_line();
      } else if (iequals(kw, "units")) {
        parse_units();
      } else if (iequals(kw, "root")) {
        expect_eol("':root'");
        parse_root();
      } else if (iequals(kw, "bonedata")) {
        if (!have_bonedata_) bonedata_pos_ = cur_.offset_of(tok);
        have_bonedata_ = true;
        expect_eol("':bonedata'");
        parse_bonedata();
      } else if (iequals(kw, "hierarchy")) {
        have_hierarchy_ = true;
        expect_eol("':hierarchy'");
        parse_hierarchy();
      } else {
        // :version, :documentation and unknown sections: skip to the next :keyword line.
        cur_.next_line();
        skip_section();
      }
    }
    if (!have_bonedata_) cur_.fail_at(text.size(), "no :bonedata section");
    return resolve();
  }

 private:
  struct Bone {
    std::string_view name;
    std::size_t begin_pos = 0;
    std::size_t name_pos = 0;
    bool has_name = false;
    bool has_direction = false;
    bool has_length = false;
    bool has_dof = false;
    bool has_limits = false;
    Vec3 direction;
    double length = 0.0;
    std::size_t length_pos = 0;
    Vec3 axis;
    std::array<Axis, 3> axis_order{Axis::x, Axis::y, Axis::z};
    std::size_t axis_pos = 0;
    std::vector<DofKind> dofs;
    std::vector<DofLimits> limits;
    std::size_t limits_pos = 0;
    // Filled while resolving the hierarchy.
    std::int32_t parent = -1;  // bone index, -1 = root, kAsfNoParent = not attached
    std::size_t parent_link_pos = 0;
    std::vector<std::uint32_t> children;
  };

  [[nodiscard]] std::size_t line_of(std::size_t pos) const noexcept {
    return text_position(cur_.text(), pos).line;
  }

  /// Moves to the first non-blank byte of the next line that is neither empty nor a comment.
  /// Returns false at the end of the text.
  bool next_content_line() {
    for (;;) {
      cur_.skip_blanks();
      if (cur_.at_end()) return false;
      const char c = cur_.text()[cur_.pos()];
      if (TextCursor::is_eol(c) || c == '#') {
        if (!cur_.next_line()) return false;
        continue;
      }
      return true;
    }
  }
  /// True at the end of the text or at a `:keyword` line (not consumed).
  bool at_section_or_end() {
    if (!next_content_line()) return true;
    return cur_.text()[cur_.pos()] == ':';
  }
  void skip_section() {
    while (!at_section_or_end()) cur_.next_line();
  }
  /// Requires the rest of the line to be blank, then moves to the next line.
  void expect_eol(const std::string& after) {
    if (!cur_.at_eol()) cur_.fail_here("unexpected " + cur_.describe_here() + " after " + after);
    cur_.next_line();
  }
  Vec3 vec3(std::string_view what) {
    Vec3 v;
    v.x = cur_.number(what);
    v.y = cur_.number(what);
    v.z = cur_.number(what);
    return v;
  }

  void parse_units() {
    for (;;) {
      if (cur_.at_eol()) {
        cur_.next_line();
        if (at_section_or_end()) return;
        continue;
      }
      const std::string_view key = cur_.token();
      if (iequals(key, "mass") || iequals(key, "length")) {
        const std::string_view tok = cur_.token();
        const std::string what = std::string(key) + " unit";
        const double v = cur_.to_double(tok, what);
        if (!(v > 0.0)) cur_.fail_at(cur_.offset_of(tok), what + " must be positive, found " + quote_token(tok));
        (iequals(key, "mass") ? mass_unit_ : length_unit_) = v;
      } else if (iequals(key, "angle")) {
        const std::string_view tok = cur_.token();
        if (iequals(tok, "deg") || iequals(tok, "degree") || iequals(tok, "degrees")) {
          radians_ = false;
        } else if (iequals(tok, "rad") || iequals(tok, "radian") || iequals(tok, "radians")) {
          radians_ = true;
        } else {
          if (tok.empty()) cur_.fail_here("expected angle unit 'deg' or 'rad', found " + cur_.describe_here());
          cur_.fail_at(cur_.offset_of(tok), "unknown angle unit " + quote_token(tok) + " (expected 'deg' or 'rad')");
        }
      } else {
        (void)cur_.rest_of_line();  // unknown unit keys are ignored with their values
      }
    }
  }

  void parse_root() {
    while (!at_section_or_end()) {
      const std::string_view key = cur_.token();
      if (iequals(key, "order")) {
        root_dofs_.clear();
        for (std::string_view t = cur_.token(); !t.empty(); t = cur_.token()) {
          const auto kind = asf_parse_dof_name(t);
          if (!kind) {
            cur_.fail_at(cur_.offset_of(t), "unknown root DOF " + quote_token(t) +
                                                " (expected TX, TY, TZ, RX, RY or RZ)");
          }
          for (const DofKind k : root_dofs_)
            if (k == *kind) cur_.fail_at(cur_.offset_of(t), "root DOF " + quote_token(t) + " is listed twice");
          root_dofs_.push_back(*kind);
        }
        cur_.next_line();
      } else if (iequals(key, "axis")) {
        const std::string_view t = cur_.token();
        const auto order = asf_parse_axis_order(t);
        if (!order) {
          if (t.empty()) cur_.fail_here("expected root axis order such as 'XYZ', found " + cur_.describe_here());
          cur_.fail_at(cur_.offset_of(t), "expected root axis order such as 'XYZ', found " + quote_token(t));
        }
        root_axis_order_ = *order;
        expect_eol("root axis");
      } else if (iequals(key, "position")) {
        root_position_ = vec3("root position");
        expect_eol("root position");
      } else if (iequals(key, "orientation")) {
        root_orientation_pos_ = cur_.pos();
        root_orientation_ = vec3("root orientation");
        expect_eol("root orientation");
      } else {
        cur_.fail_at(cur_.offset_of(key), "unknown :root field " + quote_token(key) +
                                              " (expected order, axis, position or orientation)");
      }
    }
  }

  void parse_bonedata() {
    while (!at_section_or_end()) {
      const std::string_view tok = cur_.token();
      if (!iequals(tok, "begin")) {
        cur_.fail_at(cur_.offset_of(tok), "expected 'begin' of a bone in :bonedata, found " + quote_token(tok));
      }
      if (bones_.size() >= kMaxFileJoints) {
        cur_.fail_at(cur_.offset_of(tok), "more than " + std::to_string(kMaxFileJoints) + " bones");
      }
      expect_eol("'begin'");
      parse_bone(cur_.offset_of(tok));
    }
  }

  [[noreturn]] void fail_unclosed(std::size_t at, std::size_t begin_pos, std::string_view what) const {
    const bool eof = at >= cur_.text().size();
    cur_.fail_at(at, std::string(eof ? "unexpected end of file" : "unexpected section keyword") + ": 'begin' of " +
                         std::string(what) + " on line " + std::to_string(line_of(begin_pos)) +
                         " has no 'end'");
  }

  void parse_bone(std::size_t begin_pos) {
    Bone b;
    b.begin_pos = begin_pos;
    for (;;) {
      if (!next_content_line()) fail_unclosed(cur_.text().size(), begin_pos, "a bone");
      if (cur_.text()[cur_.pos()] == ':') fail_unclosed(cur_.pos(), begin_pos, "a bone");
      const std::string_view key = cur_.token();
      const std::size_t key_pos = cur_.offset_of(key);
      if (iequals(key, "end")) {
        expect_eol("'end'");
        break;
      }
      if (iequals(key, "id")) {
        (void)cur_.count("bone id");
        expect_eol("bone id");
      } else if (iequals(key, "name")) {
        if (b.has_name) cur_.fail_at(key_pos, "bone " + quote_token(b.name) + " has a second 'name'");
        const std::string_view n = cur_.token();
        if (n.empty()) cur_.fail_here("expected bone name, found " + cur_.describe_here());
        if (n[0] == '#' || n[0] == ':') {
          cur_.fail_at(cur_.offset_of(n), "bone name " + quote_token(n) + " cannot start with '#' or ':'");
        }
        if (iequals(n, "begin") || iequals(n, "end") || n == "root") {
          cur_.fail_at(cur_.offset_of(n), "bone name " + quote_token(n) + " is reserved");
        }
        b.name = n;
        b.name_pos = cur_.offset_of(n);
        b.has_name = true;
        expect_eol("bone name");
      } else if (iequals(key, "direction")) {
        b.direction = vec3("bone direction");
        b.has_direction = true;
        expect_eol("bone direction");
      } else if (iequals(key, "length")) {
        const std::string_view t = cur_.token();
        b.length_pos = cur_.offset_of(t);
        b.length = cur_.to_double(t, "bone length");
        if (b.length < 0.0) cur_.fail_at(cur_.offset_of(t), "bone length " + quote_token(t) + " is negative");
        b.has_length = true;
        expect_eol("bone length");
      } else if (iequals(key, "axis")) {
        b.axis_pos = cur_.pos();
        b.axis = vec3("bone axis angle");
        const std::string_view t = cur_.token();
        if (!t.empty()) {
          const auto order = asf_parse_axis_order(t);
          if (!order) cur_.fail_at(cur_.offset_of(t), "expected axis order such as 'XYZ', found " + quote_token(t));
          b.axis_order = *order;
        }
        expect_eol("bone axis");
      } else if (iequals(key, "dof")) {
        if (b.has_dof) cur_.fail_at(key_pos, "bone has a second 'dof' line");
        b.has_dof = true;
        for (std::string_view t = cur_.token(); !t.empty(); t = cur_.token()) {
          const auto kind = asf_parse_dof_name(t);
          if (!kind) {
            cur_.fail_at(cur_.offset_of(t),
                         "unknown DOF " + quote_token(t) + " (expected rx, ry, rz, tx, ty or tz)");
          }
          for (const DofKind k : b.dofs)
            if (k == *kind) cur_.fail_at(cur_.offset_of(t), "DOF " + quote_token(t) + " is listed twice");
          b.dofs.push_back(*kind);
        }
        cur_.next_line();
      } else if (iequals(key, "limits")) {
        if (b.has_limits) cur_.fail_at(key_pos, "bone has a second 'limits' entry");
        b.has_limits = true;
        b.limits_pos = key_pos;
        parse_limits(b.limits);
        // parse_limits stops at the first byte that does not open a pair (possibly on a later
        // line); the field loop continues from there.
      } else if (iequals(key, "bodymass") || iequals(key, "cofmass")) {
        (void)cur_.rest_of_line();
        cur_.next_line();
      } else {
        cur_.fail_at(key_pos, "unknown bone field " + quote_token(key) +
                                  " (expected id, name, direction, length, axis, dof or limits)");
      }
    }
    if (!b.has_name) cur_.fail_at(begin_pos, "bone has no 'name'");
    if (!b.has_direction) cur_.fail_at(b.name_pos, "bone " + quote_token(b.name) + " has no 'direction'");
    if (!b.has_length) cur_.fail_at(b.name_pos, "bone " + quote_token(b.name) + " has no 'length'");
    // direction * length is the offset of the bone's children (or of its end site): report an
    // overflow here, at the length, rather than as a non-finite joint once the skeleton is built.
    const Vec3 tip = b.direction * b.length;
    if (!std::isfinite(tip.x) || !std::isfinite(tip.y) || !std::isfinite(tip.z)) {
      cur_.fail_at(b.length_pos, "bone " + quote_token(b.name) +
                                     ": direction * length is not finite (the bone ends out of the range of a double)");
    }
    if (b.has_limits && b.limits.size() != b.dofs.size()) {
      cur_.fail_at(b.limits_pos, "bone " + quote_token(b.name) + " has " + std::to_string(b.limits.size()) +
                                     " limits for " + std::to_string(b.dofs.size()) + " DOFs");
    }
    bones_.push_back(std::move(b));
  }

  /// One bound inside a limits pair: a number, or inf / -inf (no limit).
  double limit_value(std::string_view what) {
    cur_.skip_space();
    const std::string_view text = cur_.text();
    const std::size_t start = cur_.pos();
    std::size_t end = start;
    while (end < text.size() && !TextCursor::is_space(text[end]) && text[end] != ')' && text[end] != '(') ++end;
    cur_.seek(end);
    const std::string_view t = text.substr(start, end - start);
    if (iequals(t, "inf") || iequals(t, "+inf") || iequals(t, "infinity")) return std::numeric_limits<double>::infinity();
    if (iequals(t, "-inf") || iequals(t, "-infinity")) return -std::numeric_limits<double>::infinity();
    return cur_.to_double(t, what);
  }

  void parse_limits(std::vector<DofLimits>& out) {
    const std::string_view text = cur_.text();
    for (;;) {
      cur_.skip_space();
      if (cur_.at_end() || text[cur_.pos()] != '(') return;
      cur_.seek(cur_.pos() + 1);
      DofLimits l;
      l.lo = limit_value("lower limit");
      l.hi = limit_value("upper limit");
      cur_.skip_space();
      if (cur_.at_end() || text[cur_.pos()] != ')') {
        cur_.fail_here("expected ')' after the limits pair, found " + cur_.describe_here());
      }
      cur_.seek(cur_.pos() + 1);
      out.push_back(l);
    }
  }

  struct Link {
    std::string_view name;
    std::size_t pos;
    bool parent;  // first name of a hierarchy line
  };

  void parse_hierarchy() {
    bool begun = false;
    std::size_t begin_pos = 0;
    for (;;) {
      if (!next_content_line()) {
        if (begun) fail_unclosed(cur_.text().size(), begin_pos, ":hierarchy");
        return;
      }
      if (cur_.text()[cur_.pos()] == ':') {
        if (begun) fail_unclosed(cur_.pos(), begin_pos, ":hierarchy");
        return;
      }
      const std::string_view first = cur_.token();
      if (!begun && links_.empty() && iequals(first, "begin")) {
        begun = true;
        begin_pos = cur_.offset_of(first);
        expect_eol("'begin'");
        continue;
      }
      if (begun && iequals(first, "end")) {
        expect_eol("'end'");
        return;
      }
      links_.push_back({first, cur_.offset_of(first), true});
      for (std::string_view t = cur_.token(); !t.empty(); t = cur_.token())
        links_.push_back({t, cur_.offset_of(t), false});
      cur_.next_line();
    }
  }

  /// Resolves names and the hierarchy, converts angles, and builds the Skeleton.
  Skeleton resolve() {
    std::unordered_map<std::string_view, std::uint32_t> index;
    index.reserve(bones_.size());
    for (std::size_t i = 0; i < bones_.size(); ++i) {
      const auto [it, inserted] = index.emplace(bones_[i].name, static_cast<std::uint32_t>(i));
      if (!inserted) {
        cur_.fail_at(bones_[i].name_pos, "bone " + quote_token(bones_[i].name) + " is defined twice (first on line " +
                                             std::to_string(line_of(bones_[it->second].name_pos)) + ")");
      }
      bones_[i].parent = kAsfNoParent;
    }
    constexpr std::int32_t kRoot = -1;
    std::vector<std::uint32_t> root_children;
    std::int32_t parent = kRoot;
    std::string_view parent_name;
    for (const Link& l : links_) {
      std::int32_t who = kRoot;
      if (l.name != "root") {
        const auto it = index.find(l.name);
        if (it == index.end()) {
          cur_.fail_at(l.pos, "unknown bone " + quote_token(l.name) + " in :hierarchy (not defined in :bonedata)");
        }
        who = static_cast<std::int32_t>(it->second);
      }
      if (l.parent) {
        parent = who;
        parent_name = l.name;
        continue;
      }
      if (who == kRoot) cur_.fail_at(l.pos, "the root cannot be the child of " + quote_token(parent_name));
      Bone& child = bones_[static_cast<std::size_t>(who)];
      if (who == parent) cur_.fail_at(l.pos, "bone " + quote_token(l.name) + " is listed as its own child");
      if (child.parent != kAsfNoParent) {
        const std::string_view old = child.parent == kRoot ? std::string_view("root")
                                                           : bones_[static_cast<std::size_t>(child.parent)].name;
        cur_.fail_at(l.pos, "bone " + quote_token(l.name) + " has two parents, " + quote_token(old) + " (line " +
                                std::to_string(line_of(child.parent_link_pos)) + ") and " + quote_token(parent_name));
      }
      child.parent = parent;
      child.parent_link_pos = l.pos;
      (parent == kRoot ? root_children : bones_[static_cast<std::size_t>(parent)].children)
          .push_back(static_cast<std::uint32_t>(who));
    }

    RawSkeleton raw;
    raw.name = name_;
    raw.format = SourceFormat::asf;
    raw.length_unit = length_unit_;
    raw.mass_unit = mass_unit_;
    raw.joints.reserve(2 * bones_.size() + 1);
    RawJoint root;
    root.name = "root";
    root.parent = -1;
    root.offset = root_position_;
    root.axis_degrees = to_degrees(root_orientation_, root_orientation_pos_, "root orientation");
    root.axis_order = root_axis_order_;
    root.dofs = root_dofs_;
    root.convention = RotationConvention::first_applied_first;
    raw.joints.push_back(std::move(root));

    // Depth-first, children in listed order, with an explicit stack (a deep chain in a
    // hostile file must not overflow the call stack). Stack entries: bone, parent joint.
    std::vector<std::pair<std::uint32_t, std::int32_t>> stack;
    std::vector<bool> placed(bones_.size(), false);
    for (std::size_t k = root_children.size(); k-- > 0;) stack.emplace_back(root_children[k], 0);
    while (!stack.empty()) {
      const auto [bi, pj] = stack.back();
      stack.pop_back();
      const Bone& b = bones_[bi];
      placed[bi] = true;
      RawJoint j;
      j.name = std::string(b.name);
      j.parent = pj;
      if (pj != 0) {
        const RawJoint& p = raw.joints[static_cast<std::size_t>(pj)];
        j.offset = p.direction * p.length;
      }
      j.axis_degrees = to_degrees(b.axis, b.axis_pos, "bone axis angle");
      j.axis_order = b.axis_order;
      j.dofs = b.dofs;
      j.limits = b.limits;
      if (radians_) {
        for (std::size_t k = 0; k < j.limits.size(); ++k) {
          if (!is_rotation(j.dofs[k])) continue;
          j.limits[k].lo = limit_to_degrees(j.limits[k].lo, b.limits_pos);
          j.limits[k].hi = limit_to_degrees(j.limits[k].hi, b.limits_pos);
        }
      }
      j.convention = RotationConvention::first_applied_first;
      j.direction = b.direction;
      j.length = b.length;
      const auto self = static_cast<std::int32_t>(raw.joints.size());
      raw.joints.push_back(std::move(j));
      if (b.children.empty()) {
        RawJoint e;
        e.name = std::string(b.name) + "_end";
        e.parent = self;
        e.end_site = true;
        e.offset = b.direction * b.length;
        raw.joints.push_back(std::move(e));
      }
      for (std::size_t k = b.children.size(); k-- > 0;) stack.emplace_back(b.children[k], self);
    }
    for (std::size_t i = 0; i < bones_.size(); ++i) {
      if (placed[i]) continue;
      // Every bone has at most one parent, so an unplaced bone's parent chain either stops
      // at a bone without a parent or runs into a cycle.
      std::size_t at = i;
      for (std::size_t steps = 0; steps <= bones_.size(); ++steps) {
        if (bones_[at].parent == kAsfNoParent) {
          cur_.fail_at(bones_[at].name_pos,
                       "bone " + quote_token(bones_[at].name) + " is not attached to the root" +
                           (have_hierarchy_ ? " in :hierarchy" : " (the file has no :hierarchy section)"));
        }
        at = static_cast<std::size_t>(bones_[at].parent);
      }
      // More steps than bones: `at` is on a cycle.
      cur_.fail_at(bones_[at].parent_link_pos,
                   "bone " + quote_token(bones_[at].name) + " is part of a cycle in :hierarchy");
    }
    try {
      return build_skeleton(raw);
    } catch (const skeleton_error& e) {
      // The checks above should leave nothing for the builder to reject; if it does, report
      // it as a problem of this file rather than let a different exception type escape.
      cur_.fail_at(bonedata_pos_, e.what());
    }
  }

  Vec3 to_degrees(Vec3 v, std::size_t pos, std::string_view what) const {
    if (!radians_) return v;
    const Vec3 d = v * kRadToDeg;
    if (!std::isfinite(d.x) || !std::isfinite(d.y) || !std::isfinite(d.z)) {
      cur_.fail_at(pos, std::string(what) + " is out of range when converted from radians to degrees");
    }
    return d;
  }
  double limit_to_degrees(double v, std::size_t pos) const {
    if (std::isinf(v)) return v;
    const double d = v * kRadToDeg;
    if (!std::isfinite(d)) cur_.fail_at(pos, "limit is out of range when converted from radians to degrees");
    return d;
  }

  TextCursor cur_;
  std::string name_;
  double mass_unit_ = 1.0;
  double length_unit_ = 1.0;
  bool radians_ = false;
  bool have_bonedata_ = false;
  bool have_hierarchy_ = false;
  std::size_t bonedata_pos_ = 0;
  std::vector<DofKind> root_dofs_;
  std::array<Axis, 3> root_axis_order_{Axis::x, Axis::y, Axis::z};
  Vec3 root_position_;
  Vec3 root_orientation_;
  std::size_t root_orientation_pos_ = 0;
  std::vector<Bone> bones_;
  std::vector<Link> links_;
};

inline void asf_append_vec3(std::string& out, Vec3 v) {
  asf_append_number(out, v.x);
  out += ' ';
  asf_append_number(out, v.y);
  out += ' ';
  asf_append_number(out, v.z);
}

inline void asf_append_axis_order(std::string& out, const std::array<Axis, 3>& order) {
  for (const Axis a : order) out += static_cast<char>('X' + static_cast<int>(a));
}

}  // namespace detail

inline Skeleton parse_asf(std::string_view text, const std::string& file) {
  return detail::AsfParser(text, file).parse();
}

inline Skeleton read_asf(const std::filesystem::path& path) {
  const std::string text = read_file(path);
  return parse_asf(text, path.string());
}

inline std::string write_asf(const Skeleton& skeleton) {
  const std::span<const Joint> joints = skeleton.joints();
  auto fail = [&](const std::string& what) -> void {
    throw skeleton_error("skeleton '" + skeleton.name() + "' cannot be written as ASF: " + what);
  };
  if (joints.empty()) fail("it has no joints");
  for (const char c : skeleton.name())
    if (TextCursor::is_eol(c)) fail("its name contains a line end");

  // Check the shape first: which joints have bone children, and whether every offset is
  // what the ASF reader will recompute from the parent's direction and length.
  std::vector<std::uint32_t> bone_children(joints.size(), 0);
  std::vector<std::uint32_t> end_children(joints.size(), 0);
  for (std::size_t i = 1; i < joints.size(); ++i) {
    const Joint& j = joints[i];
    const std::string who = "joint " + quote_token(j.name);
    const auto p = static_cast<std::size_t>(j.parent);
    const Joint& parent = joints[p];
    const Vec3 expected = p == 0 ? Vec3{} : parent.direction * parent.length;
    const Vec3 d = j.offset - expected;
    const double tol = 1e-9 * (1.0 + norm(expected));
    if (!(std::abs(d.x) <= tol && std::abs(d.y) <= tol && std::abs(d.z) <= tol)) {
      fail(who + " has an offset that is not its parent's direction * length (" +
           (p == 0 ? std::string("children of the root must have a zero offset") : "parent " + quote_token(parent.name)) +
           ")");
    }
    if (j.end_site) {
      if (p == 0) fail(who + " is an end site of the root (ASF has no place for it)");
      ++end_children[p];
    } else {
      detail::asf_check_bone_name(skeleton, j.name);
      ++bone_children[p];
    }
  }
  for (std::size_t i = 1; i < joints.size(); ++i) {
    if (end_children[i] > 1 || (end_children[i] == 1 && bone_children[i] > 0)) {
      fail("joint " + quote_token(joints[i].name) + " has an end site and other children (an ASF leaf bone has one end site)");
    }
  }

  std::string out;
  out.reserve(512 + joints.size() * 256);
  out += ":version 1.10\n:name ";
  out += skeleton.name();
  out += "\n:units\n  mass ";
  detail::asf_append_number(out, skeleton.mass_unit());
  out += "\n  length ";
  detail::asf_append_number(out, skeleton.length_unit());
  out += "\n  angle deg\n:documentation\n  written by deepsig\n:root\n  order";
  const Joint& root = joints[0];
  for (const DofKind k : root.dof_kinds()) {
    out += ' ';
    const std::string_view n = dof_name(k);
    out += static_cast<char>(n[0] - 'a' + 'A');
    out += static_cast<char>(n[1] - 'a' + 'A');
  }
  out += "\n  axis ";
  detail::asf_append_axis_order(out, root.axis_order);
  out += "\n  position ";
  detail::asf_append_vec3(out, root.offset);
  out += "\n  orientation ";
  detail::asf_append_vec3(out, root.axis_degrees);
  out += "\n:bonedata\n";
  std::size_t id = 0;
  for (std::size_t i = 1; i < joints.size(); ++i) {
    const Joint& j = joints[i];
    if (j.end_site) continue;
    out += "  begin\n    id ";
    out += std::to_string(++id);
    out += "\n    name ";
    out += j.name;
    out += "\n    direction ";
    detail::asf_append_vec3(out, j.direction);
    out += "\n    length ";
    detail::asf_append_number(out, j.length);
    out += "\n    axis ";
    detail::asf_append_vec3(out, j.axis_degrees);
    out += ' ';
    detail::asf_append_axis_order(out, j.axis_order);
    out += '\n';
    if (j.dof_count > 0) {
      out += "    dof";
      for (const DofKind k : j.dof_kinds()) {
        out += ' ';
        out += dof_name(k);
      }
      out += '\n';
      // Omit the limits when every DOF has the default (-inf, inf): the reader restores it.
      constexpr double kInf = std::numeric_limits<double>::infinity();
      bool limited = false;
      for (std::size_t k = 0; k < j.dof_count; ++k)
        limited = limited || !(j.limits[k].lo == -kInf && j.limits[k].hi == kInf);
      if (limited) {
        for (std::size_t k = 0; k < j.dof_count; ++k) {
          out += k == 0 ? "    limits (" : "           (";
          detail::asf_append_number(out, j.limits[k].lo);
          out += ' ';
          detail::asf_append_number(out, j.limits[k].hi);
          out += ")\n";
        }
      }
    }
    out += "  end\n";
  }
  out += ":hierarchy\n  begin\n";
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (bone_children[i] == 0) continue;
    out += "    ";
    out += i == 0 ? std::string_view("root") : std::string_view(joints[i].name);
    for (std::size_t c = i + 1; c < joints.size(); ++c) {
      if (joints[c].parent == static_cast<std::int32_t>(i) && !joints[c].end_site) {
        out += ' ';
        out += joints[c].name;
      }
    }
    out += '\n';
  }
  out += "  end\n";
  return out;
}

inline void save_asf(const std::filesystem::path& path, const Skeleton& skeleton) {
  write_file_atomic(path, write_asf(skeleton));
}

DEEPSIG_END_NAMESPACE
