// deepsig: motions as stick figures, drawn from forward kinematics (the paper's figures 8-10 show
// query results this way).
//
//  * stick_svg: a strip, one row per motion (for example a query segment and its best results),
//    each row a few poses evenly spaced over the motion's frame range, as one self-contained SVG
//    document (no dependency, no fonts to install).
//  * The pieces under it are public so that the HTML page (viz/html.hpp) draws the same figures:
//    skeleton_bones (the lines to draw, from the parent links), choose_side_view (the projection,
//    chosen from the data) and stick_track (a motion's poses in that projection, in body heights).
//
// Projection. The up axis is found in the data, not assumed: CMU ASF/AMC and most BVH files are
// Y-up, some BVH exporters write Z-up. With a joint called "head" (any case; CMU ASF and the
// usual BVH skeletons have one) it is the world axis along which the head is farthest from the
// root in the median frame, with that sign; without one, the axis along which the body extends
// most in the median frame, positive. The figure is seen along the horizontal direction in which
// the joints spread least over the range, so a walk is seen from the side (it spreads along its
// path) and a jumping jack from the front (it spreads with the arms); the direction of travel of
// the root points to the right. Sizes are in body heights (the rest pose's extent along the up
// axis), so skeletons in inches, centimetres or ASF units are drawn at one size, and heights are
// measured from the lowest joint over the range (the ground), so a jump rises.
//
// Cost: one forward-kinematics pass per frame of each range (motion/fk.hpp), O(frames x joints)
// time and memory; the documents are O(poses x bones) text.
#pragma once

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/math/vec.hpp"
#include "deepsig/motion/fk.hpp"
#include "deepsig/motion/frame_range.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"
#include "deepsig/viz/svg.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// One motion to draw: frames `range` (0-based, inclusive) of `motion` on `skeleton`, with a
/// caption (for example "rank 1, distance 12: 16_15.amc frames 66-135"). Non-owning: the
/// skeleton and the motion must outlive the call that draws them.
struct StickClip {
  const Skeleton* skeleton = nullptr;
  const Motion* motion = nullptr;
  FrameRange range;
  std::string caption;
};

/// A line of a stick figure, from the position of joint `parent` to that of joint `child`.
struct Bone {
  std::uint32_t parent = 0;
  std::uint32_t child = 0;
  friend constexpr bool operator==(const Bone&, const Bone&) = default;
};

/// The bones of `s`: one per joint that has a parent and a non-zero offset from it (a zero
/// offset, as CMU's hip joints have, would be a line of no length), in joint order.
/// O(joints), allocates the result.
inline std::vector<Bone> skeleton_bones(const Skeleton& s);

/// How world positions become a picture: x = dot(p, across), y = dot(p, up) - ground, both
/// divided by `height`.
struct SideView {
  Vec3 up{0, 1, 0};      ///< unit world direction drawn upwards (a principal axis, +/-)
  Vec3 across{1, 0, 0};  ///< unit horizontal world direction drawn to the right
  double height = 1.0;   ///< the body height, in the skeleton's length unit (> 0)
  double ground = 0.0;   ///< the lowest dot(p, up) over the frames the view was chosen from
};

/// The view of the header comment for `positions`, frames x s.joint_count() world positions
/// (as world_positions returns, or range_positions below). Throws std::invalid_argument if
/// positions is empty or not a whole number of frames. O(frames x joints), allocates
/// O(frames) for the medians.
inline SideView choose_side_view(const Skeleton& s, std::span<const Vec3> positions);

/// World positions of every joint for frames range.first..range.last of `m`: range.frames()
/// x s.joint_count(), row-major. Throws std::invalid_argument if m.dofs() != s.dof_count() or the
/// range is not inside the motion. Allocates the result.
inline std::vector<Vec3> range_positions(const Skeleton& s, const Motion& m, FrameRange range);

/// `count` frames evenly spaced over `range`, first and last included (fewer when the range
/// is shorter; one, the middle frame, when count == 1). Allocates the result.
inline std::vector<std::uint32_t> evenly_spaced_frames(FrameRange range, std::size_t count);

/// A motion's poses in its side view.
struct StickTrack {
  std::size_t joints = 0;
  std::vector<Bone> bones;
  std::vector<std::uint32_t> frames;  ///< the clip frames drawn (0-based)
  /// frames.size() x joints x (x, y), in body heights: x along the view's `across`, y above the
  /// ground. Pose i, joint j is at points[2 * (i * joints + j)].
  std::vector<double> points;
  double min_x = 0.0, max_x = 0.0, max_y = 0.0;  ///< bounds of all points
  SideView view;
};

/// The poses of `clip` at `frames` (each inside clip.range), with the view chosen from every
/// frame of the range. Throws std::invalid_argument when the skeleton or the motion is null,
/// they do not fit each other, the range is not inside the motion, or a frame is outside the
/// range. O(range frames x joints).
inline StickTrack stick_track(const StickClip& clip, std::span<const std::uint32_t> frames);

/// Options of stick_svg.
struct StickSvgOptions {
  std::size_t poses = 5;         ///< poses per row, evenly spaced over the range
  std::size_t figure_px = 120;   ///< pixels per body height
  std::string title;             ///< drawn above the rows when not empty
};

/// The motions as one SVG document: per motion a `<g class="motion">` holding its caption and
/// `options.poses` poses (`<g class="pose">`, one `<path>` of its bones, the 1-based frame
/// number under it), on a ground line. Captions and the title are escaped (xml_escape).
/// Throws std::invalid_argument if `clips` is empty, options.poses or figure_px is 0, or a clip
/// is invalid as for stick_track.
inline std::string stick_svg(std::span<const StickClip> clips, const StickSvgOptions& options = {});

/// Two motions of one skeleton drawn over each other, as the paper's figure 12 draws a repaired
/// channel over the original: one `<g class="overlay">` row of options.poses poses, each a
/// `<g class="pose">` with `under`'s bones in wide light grey (`<path class="under">`) and
/// `over`'s in the figures' blue on top (`<path class="over">`), both seen in under's view and
/// placed by under's extent, so only what differs shows. Throws std::invalid_argument as
/// stick_svg, or if the two clips' ranges or joint counts differ.
inline std::string stick_overlay_svg(const StickClip& under, const StickClip& over, const StickSvgOptions& options = {});

namespace detail {
inline StickTrack stick_track_in_view(const StickClip& clip, std::span<const std::uint32_t> frames, const SideView* view);
}  // namespace detail

// ---- implementation ------------------------------------------------------------------------

inline std::vector<Bone> skeleton_bones(const Skeleton& s) {
  std::vector<Bone> out;
  const std::span<const Joint> joints = s.joints();
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].parent < 0 || joints[i].offset == Vec3{}) continue;
    out.push_back({static_cast<std::uint32_t>(joints[i].parent), static_cast<std::uint32_t>(i)});
  }
  return out;
}

namespace detail {

inline double stick_median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

inline bool stick_is_head(std::string_view name) {
  if (name.size() != 4) return false;
  const char* want = "head";
  for (std::size_t i = 0; i < 4; ++i)
    if (std::tolower(static_cast<unsigned char>(name[i])) != want[i]) return false;
  return true;
}

inline Vec3 stick_unit(int axis, double sign) {
  Vec3 v;
  v[axis] = sign < 0.0 ? -1.0 : 1.0;
  return v;
}

// Joints above the first joint with a translation DOF that is not zero in the drawn frames (a
// dummy root such as Bandai-Namco's all-zero joint_Root on the floor, above Hips) are drawn at
// that joint: a bone from the floor to the pelvis is not part of the body, and it would
// stretch as the actor walks away from the room's origin. A root that translates (CMU) is
// that joint itself, and nothing changes.
inline void stick_collapse_dummy_root(const Skeleton& s, const Motion& m, FrameRange range, std::vector<Vec3>& pos) {
  const std::size_t n = s.joint_count();
  std::size_t mover = n;
  for (std::size_t j = 0; j < n && mover == n; ++j) {
    const Joint& jt = s.joint(j);
    for (std::uint8_t d = 0; d < jt.dof_count && mover == n; ++d) {
      if (is_rotation(jt.dofs[d])) continue;
      for (std::uint32_t f = range.first; f <= range.last && mover == n; ++f)
        if (m(f, jt.first_dof + d) != 0.0) mover = j;
    }
  }
  if (mover == 0 || mover == n) return;
  for (std::size_t f = 0; f * n < pos.size(); ++f) {
    Vec3* p = pos.data() + f * n;
    for (std::int32_t a = s.joint(mover).parent; a >= 0; a = s.joint(static_cast<std::size_t>(a)).parent) {
      p[static_cast<std::size_t>(a)] = p[mover];
    }
  }
}

inline void stick_check(const StickClip& clip) {
  if (clip.skeleton == nullptr || clip.motion == nullptr)
    throw std::invalid_argument("stick figures: clip '" + clip.caption + "' has no skeleton or no motion");
}

}  // namespace detail

inline SideView choose_side_view(const Skeleton& s, std::span<const Vec3> positions) {
  const std::size_t joints = s.joint_count();
  if (joints == 0 || positions.empty() || positions.size() % joints != 0)
    throw std::invalid_argument("choose_side_view: " + std::to_string(positions.size()) + " positions for " +
                                std::to_string(joints) + " joints");
  const std::size_t frames = positions.size() / joints;
  std::size_t head = joints;
  for (std::size_t j = 0; j < joints; ++j)
    if (!s.joint(j).end_site && detail::stick_is_head(s.joint(j).name)) head = j;

  // Up: from the head's offset to the root (median frame), else the largest median extent.
  SideView v;
  std::array<std::vector<double>, 3> per_axis;
  for (auto& a : per_axis) a.reserve(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    const Vec3* p = positions.data() + f * joints;
    for (int a = 0; a < 3; ++a) {
      if (head < joints) {
        per_axis[static_cast<std::size_t>(a)].push_back(p[head][a] - p[0][a]);
      } else {
        double lo = p[0][a], hi = p[0][a];
        for (std::size_t j = 1; j < joints; ++j) lo = (std::min)(lo, p[j][a]), hi = (std::max)(hi, p[j][a]);
        per_axis[static_cast<std::size_t>(a)].push_back(hi - lo);
      }
    }
  }
  int up = 1;
  double best = -1.0, sign = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double m = detail::stick_median(per_axis[static_cast<std::size_t>(a)]);
    if (std::fabs(m) > best) best = std::fabs(m), up = a, sign = m;
  }
  v.up = detail::stick_unit(up, sign);

  // Across: the principal direction of the joints' spread in the ground plane (axes h0, h1).
  const int h0 = (up + 1) % 3, h1 = (up + 2) % 3;
  double mean0 = 0.0, mean1 = 0.0;
  for (const Vec3& p : positions) mean0 += p[h0], mean1 += p[h1];
  const double n = static_cast<double>(positions.size());
  mean0 /= n, mean1 /= n;
  double c00 = 0.0, c01 = 0.0, c11 = 0.0;
  for (const Vec3& p : positions) {
    const double a = p[h0] - mean0, b = p[h1] - mean1;
    c00 += a * a, c01 += a * b, c11 += b * b;
  }
  // Eigenvector of the larger eigenvalue of [[c00, c01], [c01, c11]]: angle 0.5 atan2(2 c01, c00 - c11).
  const double angle = 0.5 * std::atan2(2.0 * c01, c00 - c11);
  Vec3 across;
  across[h0] = std::cos(angle);
  across[h1] = std::sin(angle);
  const Vec3 travel = positions[(frames - 1) * joints] - positions[0];
  if (dot(travel, across) < 0.0) across = across * -1.0;
  v.across = across;

  // Height from the rest pose (rest_frame: each joint at its offset), ground from the data.
  const std::vector<JointTransform> rest = forward_kinematics(s, rest_frame(s));
  double lo = dot(rest[0].position, v.up), hi = lo;
  for (const JointTransform& t : rest) lo = (std::min)(lo, dot(t.position, v.up)), hi = (std::max)(hi, dot(t.position, v.up));
  v.height = hi - lo;
  if (!(v.height > 0.0) || !std::isfinite(v.height)) v.height = head < joints ? 2.0 * std::fabs(best) : best;
  if (!(v.height > 0.0) || !std::isfinite(v.height)) v.height = 1.0;
  v.ground = dot(positions[0], v.up);
  for (const Vec3& p : positions) v.ground = (std::min)(v.ground, dot(p, v.up));
  return v;
}

inline std::vector<Vec3> range_positions(const Skeleton& s, const Motion& m, FrameRange range) {
  if (m.dofs() != s.dof_count())
    throw std::invalid_argument("stick figures: a motion of " + std::to_string(m.dofs()) + " DOFs on a skeleton of " +
                                std::to_string(s.dof_count()));
  if (range.last < range.first || range.last >= m.frames())
    throw std::invalid_argument("stick figures: frames " + std::to_string(range.first + 1) + "-" +
                                std::to_string(range.last + 1) + " are not inside a motion of " +
                                std::to_string(m.frames()) + " frames");
  const std::size_t joints = s.joint_count();
  std::vector<Vec3> out(range.frames() * joints);
  std::vector<JointTransform> scratch(joints);
  for (std::uint32_t f = range.first; f <= range.last; ++f) {
    forward_kinematics(s, m.frame(f), scratch);
    for (std::size_t j = 0; j < joints; ++j) out[(f - range.first) * joints + j] = scratch[j].position;
  }
  return out;
}

inline std::vector<std::uint32_t> evenly_spaced_frames(FrameRange range, std::size_t count) {
  std::vector<std::uint32_t> out;
  if (count == 0 || range.last < range.first) return out;
  const std::size_t n = (std::min)(count, static_cast<std::size_t>(range.frames()));
  if (n == 1) return {range.first + (range.last - range.first) / 2};
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(range.first + static_cast<std::uint32_t>(i * (range.last - range.first) / (n - 1)));
  return out;
}

inline StickTrack stick_track(const StickClip& clip, std::span<const std::uint32_t> frames) {
  return detail::stick_track_in_view(clip, frames, nullptr);
}

namespace detail {

// stick_track, seen in `view` when it is given (so that two motions can share one view).
inline StickTrack stick_track_in_view(const StickClip& clip, std::span<const std::uint32_t> frames, const SideView* view) {
  detail::stick_check(clip);
  const Skeleton& s = *clip.skeleton;
  std::vector<Vec3> pos = range_positions(s, *clip.motion, clip.range);
  stick_collapse_dummy_root(s, *clip.motion, clip.range, pos);
  StickTrack t;
  t.joints = s.joint_count();
  t.bones = skeleton_bones(s);
  t.view = view != nullptr ? *view : choose_side_view(s, pos);
  t.frames.assign(frames.begin(), frames.end());
  t.points.reserve(frames.size() * t.joints * 2);
  bool first = true;
  for (const std::uint32_t f : frames) {
    if (f < clip.range.first || f > clip.range.last)
      throw std::invalid_argument("stick figures: frame " + std::to_string(f + 1) + " is outside frames " +
                                  std::to_string(clip.range.first + 1) + "-" + std::to_string(clip.range.last + 1));
    for (std::size_t j = 0; j < t.joints; ++j) {
      const Vec3 p = pos[(f - clip.range.first) * t.joints + j];
      const double x = dot(p, t.view.across) / t.view.height;
      const double y = (dot(p, t.view.up) - t.view.ground) / t.view.height;
      t.points.push_back(x);
      t.points.push_back(y);
      t.min_x = first ? x : (std::min)(t.min_x, x);
      t.max_x = first ? x : (std::max)(t.max_x, x);
      t.max_y = first ? y : (std::max)(t.max_y, y);
      first = false;
    }
  }
  return t;
}

// The horizontal extent [lo, hi] of pose i of t, in body heights.
inline std::pair<double, double> stick_pose_extent(const StickTrack& t, std::size_t i) {
  double lo = 0.0, hi = 0.0;
  for (std::size_t j = 0; j < t.joints; ++j) {
    const double x = t.points[2 * (i * t.joints + j)];
    lo = j == 0 ? x : (std::min)(lo, x);
    hi = j == 0 ? x : (std::max)(hi, x);
  }
  return {lo, hi};
}

// The SVG path of pose i of t: its bones as line segments, x0 the pixel of x = 0, ground_y the
// pixel row of y = 0.
inline std::string stick_pose_path(const StickTrack& t, std::size_t i, double x0, double ground_y, double scale) {
  std::string d;
  char num[96];
  for (const Bone& b : t.bones) {
    const double* p = &t.points[2 * (i * t.joints + b.parent)];
    const double* c = &t.points[2 * (i * t.joints + b.child)];
    std::snprintf(num, sizeof num, "M%.1f %.1fL%.1f %.1f", x0 + p[0] * scale, ground_y - p[1] * scale, x0 + c[0] * scale,
                  ground_y - c[1] * scale);
    d += num;
  }
  return d;
}

}  // namespace detail

inline std::string stick_overlay_svg(const StickClip& under, const StickClip& over, const StickSvgOptions& options) {
  if (options.poses == 0 || options.figure_px == 0)
    throw std::invalid_argument("stick_overlay_svg: poses and figure size must be positive");
  detail::stick_check(under);
  detail::stick_check(over);
  if (under.range != over.range || under.skeleton->joint_count() != over.skeleton->joint_count()) {
    throw std::invalid_argument("stick_overlay_svg: the two motions must have the same frames and joints");
  }
  const double scale = static_cast<double>(options.figure_px);
  const std::size_t pad = 10, line = 18, label_h = 14;
  const std::size_t title_h = options.title.empty() ? 0 : line + 4;
  const std::vector<std::uint32_t> frames = evenly_spaced_frames(under.range, options.poses);
  const StickTrack tu = stick_track(under, frames);
  const StickTrack to = detail::stick_track_in_view(over, frames, &tu.view);
  double widest = 0.4, top = 1.0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto [lu, hu] = detail::stick_pose_extent(tu, i);
    const auto [lo, ho] = detail::stick_pose_extent(to, i);
    widest = (std::max)(widest, (std::max)(hu, ho) - (std::min)(lu, lo));
  }
  top = (std::max)({top, tu.max_y, to.max_y});
  const std::size_t cell_w = static_cast<std::size_t>(std::ceil(widest * scale)) + 2 * pad;
  const std::size_t figure_h = static_cast<std::size_t>(std::ceil(top * scale));
  const std::string caption = over.caption + " (blue) over " + under.caption + " (grey)";
  const std::size_t width = (std::max)({pad + frames.size() * cell_w + pad, pad + 7 * caption.size() + pad,
                                        pad + 8 * options.title.size() + pad});
  const std::size_t height = pad + title_h + line + figure_h + 4 + label_h + 2 * pad;

  std::string out = detail::svg_header(width, height);
  if (!options.title.empty()) out += detail::svg_text(pad, pad + 14, options.title, " font-weight=\"bold\"");
  std::size_t y = pad + title_h;
  out += "<g class=\"overlay\">\n";
  out += detail::svg_text(pad, y + 13, caption);
  y += line;
  const std::size_t ground_y = y + figure_h;
  out += "<line x1=\"" + std::to_string(pad) + "\" y1=\"" + std::to_string(ground_y) + "\" x2=\"" +
         std::to_string(pad + frames.size() * cell_w) + "\" y2=\"" + std::to_string(ground_y) +
         "\" stroke=\"#bbbbbb\" stroke-width=\"1\"/>\n";
  for (std::size_t i = 0; i < frames.size(); ++i) {
    // Both poses placed by the original's extent, so what moved shows as an offset.
    const auto [lo, hi] = detail::stick_pose_extent(tu, i);
    const double cx = static_cast<double>(pad + i * cell_w) + 0.5 * static_cast<double>(cell_w);
    const double x0 = cx - 0.5 * (lo + hi) * scale;
    const double gy = static_cast<double>(ground_y);
    out += "<g class=\"pose\">\n<path class=\"under\" d=\"" + detail::stick_pose_path(tu, i, x0, gy, scale) +
           "\" fill=\"none\" stroke=\"#aaaaaa\" stroke-width=\"4\" stroke-linecap=\"round\" stroke-linejoin=\"round\"/>\n";
    out += "<path class=\"over\" d=\"" + detail::stick_pose_path(to, i, x0, gy, scale) +
           "\" fill=\"none\" stroke=\"#1f3a93\" stroke-width=\"2\" stroke-linecap=\"round\" stroke-linejoin=\"round\"/>\n";
    out += detail::svg_text(pad + i * cell_w + cell_w / 2, ground_y + 4 + 10, "frame " + std::to_string(frames[i] + 1),
                            " font-size=\"10\" fill=\"#555555\" text-anchor=\"middle\"");
    out += "</g>\n";
  }
  out += "</g>\n</svg>\n";
  return out;
}

inline std::string stick_svg(std::span<const StickClip> clips, const StickSvgOptions& options) {
  if (clips.empty()) throw std::invalid_argument("stick_svg: no motions to draw");
  if (options.poses == 0 || options.figure_px == 0)
    throw std::invalid_argument("stick_svg: poses and figure size must be positive");
  const double scale = static_cast<double>(options.figure_px);
  const std::size_t pad = 10, line = 18, label_h = 14;
  const std::size_t title_h = options.title.empty() ? 0 : line + 4;

  // Per row: its poses, a cell as wide as its widest pose, as tall as its highest point.
  struct Row {
    StickTrack track;
    std::size_t cell_w = 0, figure_h = 0;
  };
  std::vector<Row> rows;
  rows.reserve(clips.size());
  std::size_t width = pad + 8 * options.title.size() + pad, height = pad + title_h;
  for (const StickClip& c : clips) {
    detail::stick_check(c);
    Row r;
    r.track = stick_track(c, evenly_spaced_frames(c.range, options.poses));
    double widest = 0.4;  // body heights, so a pose seen edge-on still gets a cell
    for (std::size_t i = 0; i < r.track.frames.size(); ++i) {
      const auto [lo, hi] = detail::stick_pose_extent(r.track, i);
      widest = (std::max)(widest, hi - lo);
    }
    r.cell_w = static_cast<std::size_t>(std::ceil(widest * scale)) + 2 * pad;
    r.figure_h = static_cast<std::size_t>(std::ceil((std::max)(r.track.max_y, 1.0) * scale));
    width = (std::max)(width, pad + r.track.frames.size() * r.cell_w + pad);
    width = (std::max)(width, pad + 7 * c.caption.size() + pad);
    height += line + r.figure_h + 4 + label_h + pad;
    rows.push_back(std::move(r));
  }
  height += pad;

  std::string out = detail::svg_header(width, height);
  if (!options.title.empty()) out += detail::svg_text(pad, pad + 14, options.title, " font-weight=\"bold\"");
  std::size_t y = pad + title_h;
  for (std::size_t ri = 0; ri < rows.size(); ++ri) {
    const Row& r = rows[ri];
    const StickTrack& t = r.track;
    out += "<g class=\"motion\">\n";
    out += detail::svg_text(pad, y + 13, clips[ri].caption);
    y += line;
    const std::size_t ground_y = y + r.figure_h;
    out += "<line x1=\"" + std::to_string(pad) + "\" y1=\"" + std::to_string(ground_y) + "\" x2=\"" +
           std::to_string(pad + t.frames.size() * r.cell_w) + "\" y2=\"" + std::to_string(ground_y) +
           "\" stroke=\"#bbbbbb\" stroke-width=\"1\"/>\n";
    for (std::size_t i = 0; i < t.frames.size(); ++i) {
      // Each pose centred in its cell by its own horizontal extent.
      const auto [lo, hi] = detail::stick_pose_extent(t, i);
      const double cx = static_cast<double>(pad + i * r.cell_w) + 0.5 * static_cast<double>(r.cell_w);
      const double x0 = cx - 0.5 * (lo + hi) * scale;
      const std::string d = detail::stick_pose_path(t, i, x0, static_cast<double>(ground_y), scale);
      out += "<g class=\"pose\">\n<path d=\"" + d +
             "\" fill=\"none\" stroke=\"#1f3a93\" stroke-width=\"2\" stroke-linecap=\"round\" stroke-linejoin=\"round\"/>\n";
      out += detail::svg_text(pad + i * r.cell_w + r.cell_w / 2, ground_y + 4 + 10, "frame " + std::to_string(t.frames[i] + 1),
                              " font-size=\"10\" fill=\"#555555\" text-anchor=\"middle\"");
      out += "</g>\n";
    }
    y = ground_y + 4 + label_h + pad;
    out += "</g>\n";
  }
  out += "</svg>\n";
  return out;
}

DEEPSIG_END_NAMESPACE
