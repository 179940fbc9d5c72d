// deepsig: layout files, the run-time layout (motion/layout_spec.hpp) as a small text file.
//
// The `deepsig` command is compiled with the CMU layout only; a user with another rig writes
// (or lets `deepsig layout` write) a layout file and passes `--layout FILE`. The file holds
// what a compile-time layout holds: the channels, each with its DOFs in feature order, the
// DOFs' weights in the segmentation speed, and the joints of its `positions` features.
//
//   # deepsig layout: lines are a keyword and its arguments; '#' starts a comment
//   layout bandai22
//   size Head Foot_L                           # optional: the size is this rest-pose bone chain
//   channel left_arm
//     rotations UpperArm_L LowerArm_L Hand_L   # rx ry rz of each joint, in that order
//     joints UpperArm_L LowerArm_L Hand_L
//   channel torso
//     positions Hips                           # tx ty tz
//     dofs Hips.rx Hips.ry Hips.rz Spine.rx    # single DOFs: BONE.KIND, KIND one of tx..rz
//     weights 0 0 0 1 1 1 1                    # optional: one per DOF of the channel
//     joints Hips Spine Chest Head
//
// Keywords: `layout NAME` (once, first), `size JOINT JOINT` (optional, once, before the
// channels: LayoutSpec::size_joints), `channel NAME` (starts a channel), and inside a
// channel `dofs`, `rotations`, `positions` (append DOFs, may repeat), `weights` (one number per
// DOF of the channel, given after its DOFs; default 1 for rotations and 0 for translations),
// `joints` (append joints, may repeat). Bone and joint names are tokens without blanks; a '#'
// anywhere starts a comment; a name may contain '.', the DOF kind is what follows the last '.'.
// Every mistake is a parse_error at its file:line:col: an unknown keyword or DOF kind, a DOF
// used twice (naming both places), a channel without DOFs, a weights count that does not
// match, channels of which some list joints and others do not. LF, CRLF and CR line ends and a
// UTF-8 byte order mark are accepted, as in every deepsig text reader.
//
// format_layout writes the same format back; parse_layout(format_layout(s)) == s.
#pragma once

#include <charconv>
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/io/file.hpp"
#include "deepsig/io/text.hpp"
#include "deepsig/motion/layout_spec.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Parses a layout file's text. `file` names it in error messages. Throws parse_error.
[[nodiscard]] LayoutSpec parse_layout(std::string_view text, const std::string& file);

/// Reads and parses a layout file. Throws io_error or parse_error.
[[nodiscard]] LayoutSpec read_layout_file(const std::filesystem::path& path);

/// The layout as layout-file text (weights only where they differ from the defaults).
/// Throws deepsig::error if `spec` is invalid or a name cannot be written (empty, or with a
/// blank or '#').
[[nodiscard]] std::string format_layout(const LayoutSpec& spec);

// ---- implementation ------------------------------------------------------------------------

namespace detail::layout_file {

inline bool parse_kind(std::string_view s, DofKind& out) noexcept {
  for (int k = 0; k < 6; ++k) {
    if (s == dof_name(static_cast<DofKind>(k))) {
      out = static_cast<DofKind>(k);
      return true;
    }
  }
  return false;
}

inline float default_weight(DofKind k) noexcept { return is_rotation(k) ? 1.0f : 0.0f; }

inline void check_name(std::string_view what, const std::string& name) {
  if (name.empty()) throw error("layout file: " + std::string(what) + " is empty");
  for (const char c : name) {
    if (TextCursor::is_space(c) || c == '#') {
      throw error("layout file: " + std::string(what) + " " + quote_token(name) +
                  " contains a blank or '#', which a layout file cannot hold");
    }
  }
}

}  // namespace detail::layout_file

inline LayoutSpec parse_layout(std::string_view text, const std::string& file) {
  namespace lf = detail::layout_file;
  TextCursor cur(text, file);
  cur.seek(text_start(text, file));
  LayoutSpec spec;
  std::size_t layout_at = std::string_view::npos;
  std::vector<std::size_t> channel_at;                   // offset of each `channel` keyword
  std::vector<std::vector<std::size_t>> dof_at;          // offset of each DOF token
  std::vector<bool> has_weights;
  std::vector<std::size_t> joints_at;                    // first `joints` line of each channel
  // The next token of the line; a '#' anywhere starts a comment to the end of the line.
  auto token = [&]() -> std::string_view {
    std::string_view t = cur.token();
    if (const std::size_t hash = t.find('#'); hash != std::string_view::npos) {
      (void)cur.rest_of_line();
      t = t.substr(0, hash);
    }
    return t;
  };
  auto need_channel = [&](std::string_view keyword) {
    if (spec.channels.empty()) {
      cur.fail_at(cur.offset_of(keyword), quote_token(keyword) + " before the first 'channel' line");
    }
  };
  auto add_dof = [&](std::string_view tok, const std::string& bone, DofKind kind) {
    const std::size_t c = spec.channels.size() - 1;
    if (has_weights[c]) cur.fail_at(cur.offset_of(tok), "DOFs after the channel's 'weights' line (give weights last)");
    const DofSpec d{bone, kind};
    for (std::size_t k = 0; k < spec.channels.size(); ++k) {
      for (std::size_t i = 0; i < spec.channels[k].dofs.size(); ++i) {
        if (spec.channels[k].dofs[i] == d) {
          const TextPosition p = text_position(text, dof_at[k][i]);
          cur.fail_at(cur.offset_of(tok), "DOF " + bone + "." + std::string(dof_name(kind)) + " is already in channel '" +
                                              spec.channels[k].name + "' (line " + std::to_string(p.line) + ", column " +
                                              std::to_string(p.column) + ")");
        }
      }
    }
    spec.channels[c].dofs.push_back(d);
    spec.channels[c].velocity_weights.push_back(lf::default_weight(kind));
    dof_at[c].push_back(cur.offset_of(tok));
  };
  do {
    const std::string_view keyword = token();
    if (keyword.empty()) continue;
    if (keyword == "layout") {
      if (layout_at != std::string_view::npos) cur.fail_at(cur.offset_of(keyword), "a second 'layout' line");
      if (!spec.channels.empty()) cur.fail_at(cur.offset_of(keyword), "'layout' must come before the channels");
      const std::string_view name = token();
      if (name.empty()) cur.fail_here("expected the layout's name after 'layout', found " + cur.describe_here());
      spec.name = std::string(name);
      layout_at = cur.offset_of(keyword);
    } else if (keyword == "size") {
      if (layout_at == std::string_view::npos) cur.fail_at(cur.offset_of(keyword), "expected 'layout NAME' before 'size'");
      if (!spec.channels.empty()) cur.fail_at(cur.offset_of(keyword), "'size' must come before the channels");
      if (!spec.size_joints.empty()) cur.fail_at(cur.offset_of(keyword), "a second 'size' line");
      for (int k = 0; k < 2; ++k) {
        const std::string_view j = token();
        if (j.empty()) {
          cur.fail_here("expected two joints after 'size' (the ends of the bone chain that measures the skeleton, for "
                        "example Head Foot_L), found " + cur.describe_here());
        }
        if (k == 1 && j == spec.size_joints[0]) cur.fail_at(cur.offset_of(j), "'size' names " + quote_token(j) + " twice");
        spec.size_joints.emplace_back(j);
      }
    } else if (keyword == "channel") {
      if (layout_at == std::string_view::npos) {
        cur.fail_at(cur.offset_of(keyword), "expected 'layout NAME' before the first channel");
      }
      const std::string_view name = token();
      if (name.empty()) cur.fail_here("expected the channel's name after 'channel', found " + cur.describe_here());
      for (const ChannelSpecRt& ch : spec.channels) {
        if (ch.name == name) cur.fail_at(cur.offset_of(name), "a second channel called " + quote_token(name));
      }
      ChannelSpecRt ch;
      ch.name = std::string(name);
      spec.channels.push_back(std::move(ch));
      channel_at.push_back(cur.offset_of(keyword));
      dof_at.emplace_back();
      has_weights.push_back(false);
      joints_at.push_back(std::string_view::npos);
    } else if (keyword == "dofs") {
      need_channel(keyword);
      bool any = false;
      for (std::string_view t = token(); !t.empty(); t = token()) {
        const std::size_t dot = t.rfind('.');
        DofKind kind{};
        if (dot == std::string_view::npos || dot == 0) {
          cur.fail_at(cur.offset_of(t), "expected BONE.KIND (for example lhumerus.rx), found " + quote_token(t));
        }
        if (!lf::parse_kind(t.substr(dot + 1), kind)) {
          cur.fail_at(cur.offset_of(t) + dot + 1,
                      "unknown DOF kind " + quote_token(t.substr(dot + 1)) + " (one of tx ty tz rx ry rz)");
        }
        add_dof(t, std::string(t.substr(0, dot)), kind);
        any = true;
      }
      if (!any) cur.fail_here("expected at least one BONE.KIND after 'dofs', found " + cur.describe_here());
    } else if (keyword == "rotations" || keyword == "positions") {
      need_channel(keyword);
      const bool rot = keyword == "rotations";
      bool any = false;
      for (std::string_view t = token(); !t.empty(); t = token()) {
        for (int a = 0; a < 3; ++a) add_dof(t, std::string(t), static_cast<DofKind>(a + (rot ? 3 : 0)));
        any = true;
      }
      if (!any) cur.fail_here("expected at least one joint after " + quote_token(keyword) + ", found " + cur.describe_here());
    } else if (keyword == "weights") {
      need_channel(keyword);
      const std::size_t c = spec.channels.size() - 1;
      if (has_weights[c]) cur.fail_at(cur.offset_of(keyword), "a second 'weights' line in channel '" + spec.channels[c].name + "'");
      std::vector<float> w;
      for (std::string_view t = token(); !t.empty(); t = token()) {
        const double v = cur.to_double(t, "a weight");
        if (v < 0.0 || v > 1.0e30) cur.fail_at(cur.offset_of(t), "weight " + quote_token(t) + " is negative or too large");
        w.push_back(static_cast<float>(v));
      }
      if (w.size() != spec.channels[c].dofs.size()) {
        cur.fail_at(cur.offset_of(keyword), std::to_string(w.size()) + " weights for the " +
                                                std::to_string(spec.channels[c].dofs.size()) + " DOFs of channel '" +
                                                spec.channels[c].name + "'");
      }
      spec.channels[c].velocity_weights = std::move(w);
      has_weights[c] = true;
    } else if (keyword == "joints") {
      need_channel(keyword);
      const std::size_t c = spec.channels.size() - 1;
      if (joints_at[c] == std::string_view::npos) joints_at[c] = cur.offset_of(keyword);
      bool any = false;
      for (std::string_view t = token(); !t.empty(); t = token()) {
        for (const std::string& j : spec.channels[c].joints) {
          if (j == t) cur.fail_at(cur.offset_of(t), "joint " + quote_token(t) + " is listed twice in this channel");
        }
        spec.channels[c].joints.emplace_back(t);
        any = true;
      }
      if (!any) cur.fail_here("expected at least one joint after 'joints', found " + cur.describe_here());
    } else {
      cur.fail_at(cur.offset_of(keyword), "unknown keyword " + quote_token(keyword) +
                                              " (layout, size, channel, dofs, rotations, positions, weights, joints)");
    }
    if (!cur.at_eol()) {
      const std::string_view extra = token();
      if (!extra.empty()) cur.fail_at(cur.offset_of(extra), "unexpected " + quote_token(extra) + " at the end of the line");
    }
  } while (cur.next_line());

  if (layout_at == std::string_view::npos) cur.fail_at(text_start(text, file), "expected 'layout NAME' (the file has no layout line)");
  if (spec.channels.empty()) cur.fail_at(layout_at, "layout '" + spec.name + "' has no channels");
  bool any_joints = false;
  std::size_t with_joints = 0;
  for (std::size_t c = 0; c < spec.channels.size(); ++c) {
    if (spec.channels[c].dofs.empty()) {
      cur.fail_at(channel_at[c], "channel '" + spec.channels[c].name + "' has no DOFs (add a dofs, rotations or positions line)");
    }
    if (!spec.channels[c].joints.empty()) {
      any_joints = true;
      with_joints = c;
    }
  }
  if (any_joints) {
    for (std::size_t c = 0; c < spec.channels.size(); ++c) {
      if (spec.channels[c].joints.empty()) {
        cur.fail_at(channel_at[c], "channel '" + spec.channels[c].name + "' lists no joints but channel '" +
                                       spec.channels[with_joints].name +
                                       "' does (either every channel has a joints line, for positions features, or none)");
      }
    }
  }
  try {
    spec.validate();  // everything above should have caught it; this keeps the two rule sets one
  } catch (const parse_error&) {
    throw;
  } catch (const error& e) {
    cur.fail_at(layout_at, e.what());
  }
  return spec;
}

inline LayoutSpec read_layout_file(const std::filesystem::path& path) {
  const std::string text = read_file(path);
  return parse_layout(text, path.string());
}

inline std::string format_layout(const LayoutSpec& spec) {
  namespace lf = detail::layout_file;
  spec.validate();
  lf::check_name("the layout name", spec.name);
  std::string out = "# deepsig layout file (docs/layout.md)\nlayout " + spec.name + "\n";
  // `keyword name name ...` on one line, each name checked; nothing when there are none.
  auto names_line = [&](std::string_view keyword, const std::vector<std::string>& names, std::string_view what) {
    if (names.empty()) return;
    out += keyword;
    for (const std::string& n : names) {
      lf::check_name(what, n);
      out += " " + n;
    }
    out += "\n";
  };
  names_line("size", spec.size_joints, "size joint");
  for (const ChannelSpecRt& ch : spec.channels) {
    lf::check_name("channel name", ch.name);
    out += "channel " + ch.name + "\n";
    // Runs of rx ry rz (or tx ty tz) of one bone become `rotations` / `positions`; the rest
    // `dofs`, in the channel's order. triple(i): 'r' or 't' when dofs i..i+2 are such a run.
    auto triple = [&](std::size_t i) -> char {
      if (i + 2 >= ch.dofs.size()) return 0;
      const DofSpec& d = ch.dofs[i];
      if (d.kind != DofKind::rx && d.kind != DofKind::tx) return 0;
      for (int k = 1; k < 3; ++k) {
        const DofSpec& e = ch.dofs[i + static_cast<std::size_t>(k)];
        if (e.bone != d.bone || e.kind != static_cast<DofKind>(static_cast<int>(d.kind) + k)) return 0;
      }
      return d.kind == DofKind::rx ? 'r' : 't';
    };
    std::size_t i = 0;
    while (i < ch.dofs.size()) {
      const char run = triple(i);
      if (run != 0) {
        out += run == 'r' ? "  rotations" : "  positions";
        for (; i < ch.dofs.size() && triple(i) == run; i += 3) {
          lf::check_name("bone name", ch.dofs[i].bone);
          out += " " + ch.dofs[i].bone;
        }
      } else {
        out += "  dofs";
        for (std::size_t on_line = 0; i < ch.dofs.size() && triple(i) == 0 && on_line < 8; ++i, ++on_line) {
          lf::check_name("bone name", ch.dofs[i].bone);
          out += " " + ch.dofs[i].bone + "." + std::string(dof_name(ch.dofs[i].kind));
        }
      }
      out += "\n";
    }
    bool defaults = true;
    for (std::size_t k = 0; k < ch.dofs.size(); ++k) {
      if (ch.velocity_weights[k] != lf::default_weight(ch.dofs[k].kind)) defaults = false;
    }
    if (!defaults) {
      out += "  weights";
      for (const float w : ch.velocity_weights) {
        char buf[32];
        const auto r = std::to_chars(buf, buf + sizeof buf, w);  // shortest form that reads back exactly
        out += ' ';
        out.append(buf, r.ptr);
      }
      out += "\n";
    }
    names_line("  joints", ch.joints, "joint name");
  }
  return out;
}

DEEPSIG_END_NAMESPACE
