// deepsig: implementation of io/amc.hpp. Include io/amc.hpp, not this file.
//
// The reader is one loop over raw pointers into the text. It never builds a std::string on
// the success path: bone names are compared as string_views, numbers go through
// std::from_chars, and the slow, message-building paths of TextCursor run only once an error
// is certain. Bones are matched first against the bone that stood on the same line of the
// previous frame (real files repeat one order), then through a hash map, so files with bones
// in any order still parse in linear time.
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <optional>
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
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

/// One bone an AMC line can name.
struct AmcSlot {
  std::string_view name;
  std::uint32_t first_dof = 0;
  std::uint8_t count = 0;
  std::uint8_t rotation_mask = 0;  ///< bit k: DOF k is a rotation (converted for :RADIANS)
};

/// The fast path for one value: accepts exactly what TextCursor::to_double accepts (an
/// optional leading '+', then a finite number filling the token) and reports failure instead
/// of throwing, so the caller can hand the token to the message-building slow path.
inline bool amc_fast_double(const char* first, const char* last, double& out) noexcept {
  if (first != last && *first == '+') ++first;
  const auto r = std::from_chars(first, last, out);
  return r.ec == std::errc() && r.ptr == last && std::isfinite(out);
}

inline Motion parse_amc_text(std::string_view text, const std::string& file, const Skeleton& skeleton,
                             double frame_time) {
  // The frame time is the caller's, not the file's, and is checked in every build: 1 / 4e-320
  // is an infinite frame rate, and an infinite or NaN time would make every duration so.
  if (!(frame_time > 0.0) || !std::isfinite(frame_time) || !std::isfinite(1.0 / frame_time)) {
    char shown[32];
    const auto r = std::to_chars(shown, shown + sizeof shown, frame_time);
    throw error(file + ": error: frame time " + std::string(shown, r.ptr) +
                " s is not usable (it must be positive and finite, with a finite frame rate 1 / frame time)");
  }
  const TextCursor cur(text, file);  // for messages and slow paths only
  const std::size_t dofs = skeleton.dof_count();

  std::vector<AmcSlot> slots;
  slots.reserve(skeleton.joint_count());
  std::unordered_map<std::string_view, std::uint32_t> by_name;
  by_name.reserve(skeleton.joint_count());
  std::size_t needed = 0;  // bones that must appear in every frame
  for (std::size_t i = 0; i < skeleton.joint_count(); ++i) {
    const Joint& j = skeleton.joint(i);
    if (j.end_site) continue;
    AmcSlot s;
    s.name = i == 0 ? std::string_view("root") : std::string_view(j.name);
    s.first_dof = j.first_dof;
    s.count = j.dof_count;
    for (std::uint8_t k = 0; k < j.dof_count; ++k)
      if (is_rotation(j.dofs[k])) s.rotation_mask = static_cast<std::uint8_t>(s.rotation_mask | (1u << k));
    if (s.count > 0) ++needed;
    by_name.emplace(s.name, static_cast<std::uint32_t>(slots.size()));
    slots.push_back(s);
  }
  // stamp[s] == frames when bone s was seen in the current frame (frames counts from 1).
  std::vector<std::size_t> stamp(slots.size(), 0);
  // order[k] = the bone on line k of the previous frame: the prediction for this frame.
  std::vector<std::uint32_t> order;
  order.reserve(slots.size());
  std::vector<double> values;

  const char* const begin = text.data();
  const char* const end = begin + text.size();
  const char* p = begin + text_start(text, file);  // past a UTF-8 byte order mark; UTF-16 is refused
  auto offset = [begin](const char* q) { return static_cast<std::size_t>(q - begin); };

  bool radians = false;
  bool any_content = false;
  std::uint64_t frame_no = 0;
  std::size_t frames = 0;
  std::size_t line_in_frame = 0;
  std::size_t seen = 0;
  std::size_t first_frame_pos = 0;
  std::size_t last_frame_pos = 0;
  double* row = nullptr;

  // Called at a frame line or the end of the text: the frame just finished must be complete.
  auto check_complete = [&](std::size_t at) {
    if (seen == needed) return;
    for (std::size_t s = 0; s < slots.size(); ++s) {
      if (slots[s].count > 0 && stamp[s] != frames) {
        cur.fail_at(at, "frame " + std::to_string(frame_no) + " has no values for bone " + quote_token(slots[s].name));
      }
    }
  };
  auto fail_count = [&](const char* line, const AmcSlot& s, std::size_t found) {
    cur.fail_at(offset(line), "bone " + quote_token(s.name) + " has " + std::to_string(s.count) +
                                  (s.count == 1 ? " DOF" : " DOFs") + " but the line has " + std::to_string(found) +
                                  (found == 1 ? " value" : " values"));
  };

  while (p < end) {
    const char c = *p;
    if (TextCursor::is_space(c)) {  // leading blanks, empty lines, any line end
      ++p;
      continue;
    }
    any_content = true;
    if (c == '#') {  // comment: any bytes up to the line end
      while (p < end && !TextCursor::is_eol(*p)) ++p;
      continue;
    }
    const char* const t = p;
    while (p < end && !TextCursor::is_space(*p)) ++p;
    const std::string_view tok(t, static_cast<std::size_t>(p - t));

    if (frames == 0 && c == ':') {  // header keyword
      if (iequals(tok, ":RADIANS")) radians = true;
      if (iequals(tok, ":DEGREES")) radians = false;
      while (p < end && !TextCursor::is_eol(*p)) ++p;
      continue;
    }

    // A frame line holds one token, the frame number.
    if ((c >= '0' && c <= '9') || c == '+' || c == '-') {
      const char* q = p;
      while (q < end && TextCursor::is_blank(*q)) ++q;
      if (q == end || TextCursor::is_eol(*q)) {
        if (c == '-') {
          // `-1` alone on a line is a frame number, not a bone without values.
          bool digits = tok.size() > 1;
          for (const char d : tok.substr(1)) digits = digits && d >= '0' && d <= '9';
          if (digits) cur.fail_at(offset(t), "frame numbers must not be negative, found " + quote_token(tok));
        }
      }
      if (c != '-' && (q == end || TextCursor::is_eol(*q))) {
        p = q;
        const std::uint64_t n = cur.to_count(tok, "frame number");
        if (frames > 0) {
          check_complete(offset(t));
          if (n != frame_no + 1) {
            cur.fail_at(offset(t), "frame number " + std::to_string(n) + " follows frame " + std::to_string(frame_no) +
                                       " (expected " + std::to_string(frame_no + 1) + ")");
          }
          if (frames == 1 && dofs > 0) {
            // Reserve from the size of the first frame. The first frame is complete, so it
            // holds at least two bytes per value and the estimate never exceeds half the
            // remaining bytes in values: a hostile file cannot make us over-allocate.
            const std::size_t frame_bytes = offset(t) - first_frame_pos;
            const std::size_t estimate = static_cast<std::size_t>(end - t) / frame_bytes + 2;
            values.reserve(values.size() + estimate * dofs);
          }
        } else {
          first_frame_pos = offset(t);
        }
        frame_no = n;
        last_frame_pos = offset(t);
        ++frames;
        seen = 0;
        line_in_frame = 0;
        values.resize(values.size() + dofs);
        row = values.data() + (values.size() - dofs);
        continue;
      }
    }

    // A bone line: name, then its values.
    if (frames == 0) {
      cur.fail_at(offset(t), "values for bone " + quote_token(tok) + " before the first frame number");
    }
    std::uint32_t s = 0;
    if (line_in_frame < order.size() && slots[order[line_in_frame]].name == tok) {
      s = order[line_in_frame];
    } else {
      const auto it = by_name.find(tok);
      if (it == by_name.end()) cur.fail_at(offset(t), "unknown bone " + quote_token(tok));
      s = it->second;
    }
    if (stamp[s] == frames) {
      cur.fail_at(offset(t), "bone " + quote_token(tok) + " is listed twice in frame " + std::to_string(frame_no));
    }
    stamp[s] = frames;
    if (line_in_frame < order.size()) {
      order[line_in_frame] = s;
    } else {
      order.push_back(s);
    }
    ++line_in_frame;
    const AmcSlot& slot = slots[s];
    if (slot.count > 0) ++seen;
    double* const dst = row + slot.first_dof;
    for (std::size_t k = 0; k < slot.count; ++k) {
      while (p < end && TextCursor::is_blank(*p)) ++p;
      if (p == end || TextCursor::is_eol(*p)) fail_count(t, slot, k);
      const char* const v = p;
      while (p < end && !TextCursor::is_space(*p)) ++p;
      double x = 0.0;
      if (!amc_fast_double(v, p, x)) {
        x = cur.to_double(std::string_view(v, static_cast<std::size_t>(p - v)),
                          std::string(slot.name) + "." + std::string(dof_name(skeleton.dof_kind(slot.first_dof + k))) +
                              " value");
      }
      if (radians && ((slot.rotation_mask >> k) & 1u) != 0) {
        x *= kRadToDeg;
        if (!std::isfinite(x)) {
          cur.fail_at(offset(v), "value " + quote_token(std::string_view(v, static_cast<std::size_t>(p - v))) +
                                     " is out of range when converted from radians to degrees");
        }
      }
      dst[k] = x;
    }
    while (p < end && TextCursor::is_blank(*p)) ++p;
    if (p < end && !TextCursor::is_eol(*p)) {
      std::size_t extra = 0;
      while (p < end && !TextCursor::is_eol(*p)) {
        ++extra;
        while (p < end && !TextCursor::is_space(*p)) ++p;
        while (p < end && TextCursor::is_blank(*p)) ++p;
      }
      fail_count(t, slot, slot.count + extra);
    }
  }

  if (frames == 0) {
    if (!any_content) cur.fail_at(0, "file is empty");
    cur.fail_at(text.size(), "no frames (expected a line holding a frame number)");
  }
  check_complete(text.size());
  if (!std::isfinite(static_cast<double>(frames) * frame_time)) {
    cur.fail_at(last_frame_pos, std::to_string(frames) + " frames at the given frame time last longer than a double can hold");
  }
  if (dofs == 0) return Motion(frames, 0, frame_time);
  return Motion(dofs, frame_time, std::move(values));
}

}  // namespace detail

inline Motion parse_amc(std::string_view text, const std::string& file, const Skeleton& skeleton, double frame_time) {
  return detail::parse_amc_text(text, file, skeleton, frame_time);
}

inline Motion read_amc(const std::filesystem::path& path, const Skeleton& skeleton, double frame_time) {
  const std::string text = read_file(path);
  return parse_amc(text, path.string(), skeleton, frame_time);
}

inline std::string write_amc(const Skeleton& skeleton, const Motion& motion) {
  if (motion.dofs() != skeleton.dof_count()) {
    throw skeleton_error("skeleton '" + skeleton.name() + "' has " + std::to_string(skeleton.dof_count()) +
                         " DOFs but the motion has " + std::to_string(motion.dofs()) + " values per frame");
  }
  // What deepsig writes, deepsig reads: parse_amc rejects a file without frames.
  if (motion.frames() == 0) {
    throw error("the motion has no frames, and an AMC file needs at least one (parse_amc rejects one without)");
  }
  // The joints that get a line, with the name the line starts with.
  std::vector<std::pair<std::string_view, const Joint*>> lines;
  for (std::size_t i = 0; i < skeleton.joint_count(); ++i) {
    const Joint& j = skeleton.joint(i);
    if (j.end_site || j.dof_count == 0) continue;
    if (i > 0) detail::asf_check_bone_name(skeleton, j.name);
    lines.emplace_back(i == 0 ? std::string_view("root") : std::string_view(j.name), &j);
  }
  std::string out;
  std::size_t name_bytes = 0;
  for (const auto& l : lines) name_bytes += l.first.size() + 2;
  out.reserve(64 + skeleton.name().size() + motion.frames() * (8 + name_bytes + motion.dofs() * 12));
  out += "#!OML:ASF ";
  for (const char c : skeleton.name()) out += TextCursor::is_eol(c) ? ' ' : c;
  out += ".asf\n:FULLY-SPECIFIED\n:DEGREES\n";
  for (std::size_t f = 0; f < motion.frames(); ++f) {
    const std::span<const double> row = motion.frame(f);
    out += std::to_string(f + 1);
    out += '\n';
    for (const auto& [name, j] : lines) {
      out += name;
      for (std::size_t k = 0; k < j->dof_count; ++k) {
        const double v = row[j->first_dof + k];
        if (!std::isfinite(v)) {
          throw error("motion value " + skeleton.dof_label(j->first_dof + k) + " of frame " + std::to_string(f + 1) +
                      " is not finite and cannot be written to AMC");
        }
        out += ' ';
        detail::asf_append_number(out, v);
      }
      out += '\n';
    }
  }
  return out;
}

inline void save_amc(const std::filesystem::path& path, const Skeleton& skeleton, const Motion& motion) {
  write_file_atomic(path, write_amc(skeleton, motion));
}

inline std::optional<std::filesystem::path> find_asf_for_amc(const std::filesystem::path& amc) {
  namespace fs = std::filesystem;
  const fs::path dir = amc.parent_path();
  fs::path sibling;
  if (!dir.empty() && dir.filename() != "." && dir.filename() != "..") {
    sibling = dir.parent_path() / "asf";
  } else {
    sibling = (dir.empty() ? fs::path(".") : dir) / ".." / "asf";
  }
  const std::string stem = amc.stem().string();
  std::string_view prefix = stem;
  while (!prefix.empty()) {
    for (const fs::path* folder : {&dir, static_cast<const fs::path*>(&sibling)}) {
      for (const char* ext : {".asf", ".ASF"}) {
        fs::path candidate = *folder / (std::string(prefix) + ext);
        std::error_code ec;
        if (fs::is_regular_file(candidate, ec)) return candidate;
      }
    }
    const std::size_t cut = prefix.rfind('_');
    if (cut == std::string_view::npos) break;
    prefix = prefix.substr(0, cut);
  }
  return std::nullopt;
}

DEEPSIG_END_NAMESPACE
