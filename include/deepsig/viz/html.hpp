// deepsig: a results page, the query and its matches as animated stick figures side by side.
//
// motion_html returns one self-contained HTML5 document: no network, no external script, style
// or font, so it opens from the file system in any browser. Each motion is a panel (a <canvas>
// with a caption) that loops over its frame range at the clip's frame rate; panels are grouped
// in sections (for example one per query segment: the query first, then its results).
//
// Data layout. The figures are computed here, not in the browser: forward kinematics
// (motion/fk.hpp), projected to the side view of viz/stick.hpp (stick_track), subsampled to
// about `sample_fps` frames per second and rounded to thousandths of a body height (about 2 mm
// for a person), embedded as JSON in a <script type="application/json"> element:
//
//   {"title": "...", "figure_px": 160, "sections": [{"heading": "...", "panels": [
//     {"caption": "...", "first": 1, "last": 120, "step": 4, "fps": 30,
//      "width": 850, "height": 1020, "bones": [parent, child, ...],
//      "poses": [[x0, y0, x1, y1, ...], ...]}]}]}
//
// where first/last are the 1-based clip frames of the range, pose i shows clip frame
// first + i * step, fps is the rate the poses are played at (clip fps / step), x is measured
// from the panel's leftmost point and y from the ground, both in thousandths of a body height,
// and width/height bound them. The inline script draws a panel's first pose at once, then
// animates with requestAnimationFrame; text from the data is shown with textContent, never
// parsed as HTML, and every '<', '>' and '&' in the JSON is written as \u003c, \u003e,
// \u0026, so no caption can end the script element.
//
// Self-report (for tests and headless browsers): the element #status holds "ok" once every
// panel has been drawn (its data-panels attribute lists each canvas as x,y,w,h in CSS pixels,
// separated by ';'), or "error: ..." if the script failed.
//
// Cost: O(range frames x joints) per panel for the kinematics; the page is about
// 5 bytes x 2 x joints per pose shown (a 30-joint figure, 4 s at 30 fps: 100 kB).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/viz/stick.hpp"
#include "deepsig/viz/svg.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// A group of panels under one heading (for example "query 16_15.amc frames 66-135" and its
/// results). The clips are as for stick_svg; their captions should say rank, distance, clip and
/// 1-based frames.
struct HtmlSection {
  std::string heading;
  std::vector<StickClip> clips;
};

/// Options of motion_html.
struct HtmlPageOptions {
  std::string title = "deepsig results";
  double sample_fps = 30.0;     ///< poses kept per second of motion (the clip's own rate if lower)
  std::size_t figure_px = 160;  ///< pixels per body height
};

/// The page of the header comment. Throws std::invalid_argument if there is no clip at all,
/// options.sample_fps is not positive and finite, figure_px is 0, or a clip is invalid as for
/// stick_track (no skeleton or motion, range outside the motion). A clip's frame rate is its
/// motion's fps(); a motion without one (frame time 0) is played at sample_fps.
inline std::string motion_html(std::span<const HtmlSection> sections, const HtmlPageOptions& options = {});

/// `s` as the contents of a JSON string literal (no quotes) that is safe inside an HTML
/// <script> element: '"' and '\' escaped, control characters, '<', '>' and '&' as \u00XX.
/// Other bytes are copied (the page is UTF-8; a browser shows bytes that are not as U+FFFD).
inline std::string json_escape_for_html(std::string_view s);

// ---- implementation ------------------------------------------------------------------------

inline std::string json_escape_for_html(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  char buf[8];
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (u < 0x20 || ch == '<' || ch == '>' || ch == '&' || u == 0x7f) {
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(u));
      out += buf;
    } else {
      out += ch;
    }
  }
  return out;
}

namespace detail {

// The page's style and script, constant text. The script reads #deepsig-data and only writes
// text through textContent.
inline constexpr std::string_view kHtmlHead = R"css(<style>
body { font-family: sans-serif; margin: 16px; color: #222; background: #ffffff; }
h1 { font-size: 20px; } h2 { font-size: 15px; margin: 18px 0 6px; }
.panels { display: flex; flex-wrap: wrap; gap: 12px; align-items: flex-start; }
figure { margin: 0; border: 1px solid #dddddd; padding: 6px; }
figcaption { font-size: 12px; max-width: 420px; }
figcaption .frame { color: #777777; }
canvas { display: block; }
#status { font-size: 11px; color: #999999; }
#status.error { color: #cc0000; font-size: 14px; }
</style>
)css";

inline constexpr std::string_view kHtmlScript = R"js(<script>
(function () {
  "use strict";
  var status = document.getElementById("status");
  function fail(message) { status.textContent = "error: " + message; status.className = "error"; }
  window.addEventListener("error", function (e) { fail(e.message || String(e)); });
  try {
    var data = JSON.parse(document.getElementById("deepsig-data").textContent);
    var px = data.figure_px / 1000, margin = 8, maxWidth = 4000;  // widest view: 4 body heights
    var root = document.getElementById("panels");
    var panels = [];
    data.sections.forEach(function (section) {
      var h = document.createElement("h2");
      h.textContent = section.heading;
      root.appendChild(h);
      var row = document.createElement("div");
      row.className = "panels";
      root.appendChild(row);
      section.panels.forEach(function (p) {
        var fig = document.createElement("figure");
        var canvas = document.createElement("canvas");
        var view = Math.min(Math.max(p.width, 600), maxWidth);
        canvas.width = Math.round(view * px) + 2 * margin;
        canvas.height = Math.round(Math.max(p.height, 1000) * px) + 2 * margin;
        var cap = document.createElement("figcaption");
        var text = document.createElement("div");
        text.textContent = p.caption;
        var frame = document.createElement("div");
        frame.className = "frame";
        cap.appendChild(text);
        cap.appendChild(frame);
        fig.appendChild(canvas);
        fig.appendChild(cap);
        row.appendChild(fig);
        panels.push({ p: p, canvas: canvas, frame: frame, view: view, shown: -1 });
      });
    });
    function draw(q, index) {
      var p = q.p, c = q.canvas.getContext("2d"), pose = p.poses[index], n = pose.length / 2;
      var ground = q.canvas.height - margin;
      // A view wider than maxWidth follows the root (joint 0), clamped to the motion's extent.
      var left = 0;
      if (p.width > q.view) left = Math.min(Math.max(pose[0] - q.view / 2, 0), p.width - q.view);
      var ox = margin + (q.view - Math.min(p.width, q.view)) / 2 * px - left * px;
      c.clearRect(0, 0, q.canvas.width, q.canvas.height);
      c.strokeStyle = "#bbbbbb";
      c.lineWidth = 1;
      c.beginPath();
      c.moveTo(0, ground + 0.5);
      c.lineTo(q.canvas.width, ground + 0.5);
      for (var t = Math.ceil(left / 500) * 500; t <= left + q.view; t += 500) {
        c.moveTo(ox + t * px, ground);
        c.lineTo(ox + t * px, ground + 5);
      }
      c.stroke();
      c.strokeStyle = "#1f3a93";
      c.lineWidth = 3;
      c.lineCap = "round";
      c.beginPath();
      for (var b = 0; b + 1 < p.bones.length; b += 2) {
        var i = p.bones[b], j = p.bones[b + 1];
        if (i >= n || j >= n) throw new Error("bone " + i + "-" + j + " of a " + n + "-joint pose");
        c.moveTo(ox + pose[2 * i] * px, ground - pose[2 * i + 1] * px);
        c.lineTo(ox + pose[2 * j] * px, ground - pose[2 * j + 1] * px);
      }
      c.stroke();
      q.frame.textContent = "frame " + (p.first + index * p.step) + " (" + p.first + "-" + p.last + ")";
      q.shown = index;
    }
    panels.forEach(function (q) { draw(q, 0); });
    var rects = panels.map(function (q) {
      var r = q.canvas.getBoundingClientRect();
      return [r.left + window.scrollX, r.top + window.scrollY, r.width, r.height].map(Math.round).join(",");
    });
    status.setAttribute("data-panels", rects.join(";"));
    status.textContent = "ok";
    var start = null;
    function tick(now) {
      if (start === null) start = now;
      var seconds = (now - start) / 1000;
      panels.forEach(function (q) {
        var index = Math.floor(seconds * q.p.fps) % q.p.poses.length;
        if (index !== q.shown) draw(q, index);
      });
      window.requestAnimationFrame(tick);
    }
    window.requestAnimationFrame(tick);
  } catch (e) {
    fail(e && e.message ? e.message : String(e));
  }
})();
</script>
)js";

}  // namespace detail

inline std::string motion_html(std::span<const HtmlSection> sections, const HtmlPageOptions& options) {
  std::size_t total = 0;
  for (const HtmlSection& s : sections) total += s.clips.size();
  if (total == 0) throw std::invalid_argument("motion_html: no motions to show");
  if (!(options.sample_fps > 0.0) || !std::isfinite(options.sample_fps) || options.figure_px == 0)
    throw std::invalid_argument("motion_html: the sample rate and figure size must be positive");

  std::string json = "{\"title\": \"" + json_escape_for_html(options.title) +
                     "\", \"figure_px\": " + std::to_string(options.figure_px) + ", \"sections\": [";
  char num[64];
  for (std::size_t si = 0; si < sections.size(); ++si) {
    const HtmlSection& sec = sections[si];
    json += std::string(si ? ",\n" : "\n") + "{\"heading\": \"" + json_escape_for_html(sec.heading) + "\", \"panels\": [";
    for (std::size_t ci = 0; ci < sec.clips.size(); ++ci) {
      const StickClip& clip = sec.clips[ci];
      detail::stick_check(clip);
      const double clip_fps = clip.motion->fps() > 0.0 ? clip.motion->fps() : options.sample_fps;
      const auto step = static_cast<std::uint32_t>((std::max)(1.0, std::round(clip_fps / options.sample_fps)));
      std::vector<std::uint32_t> frames;
      for (std::uint64_t f = clip.range.first; f <= clip.range.last; f += step) frames.push_back(static_cast<std::uint32_t>(f));
      const StickTrack t = stick_track(clip, frames);
      auto milli = [](double v) { return static_cast<long long>(std::llround(v * 1000.0)); };
      std::snprintf(num, sizeof num, "%.6g", clip_fps / step);
      json += std::string(ci ? ",\n" : "\n") + "{\"caption\": \"" + json_escape_for_html(clip.caption) +
              "\", \"first\": " + std::to_string(clip.range.first + 1) + ", \"last\": " + std::to_string(clip.range.last + 1) +
              ", \"step\": " + std::to_string(step) + ", \"fps\": " + num +
              ", \"width\": " + std::to_string(milli(t.max_x - t.min_x)) + ", \"height\": " + std::to_string(milli(t.max_y)) +
              ", \"bones\": [";
      for (std::size_t b = 0; b < t.bones.size(); ++b) {
        std::snprintf(num, sizeof num, "%s%u,%u", b ? "," : "", static_cast<unsigned>(t.bones[b].parent),
                      static_cast<unsigned>(t.bones[b].child));
        json += num;
      }
      json += "],\n\"poses\": [";
      for (std::size_t i = 0; i < t.frames.size(); ++i) {
        json += i ? ",\n[" : "[";
        for (std::size_t j = 0; j < t.joints; ++j) {
          const double* p = &t.points[2 * (i * t.joints + j)];
          std::snprintf(num, sizeof num, "%s%lld,%lld", j ? "," : "", milli(p[0] - t.min_x), milli(p[1]));
          json += num;
        }
        json += "]";
      }
      json += "]}";
    }
    json += "]}";
  }
  json += "]}";

  std::string out = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
                    xml_escape(options.title) + "</title>\n";
  out += detail::kHtmlHead;
  out += "</head>\n<body>\n<h1>" + xml_escape(options.title) + "</h1>\n<div id=\"panels\"></div>\n";
  out += "<p id=\"status\">loading (this page needs JavaScript)</p>\n";
  out += "<script type=\"application/json\" id=\"deepsig-data\">\n" + json + "\n</script>\n";
  out += detail::kHtmlScript;
  out += "</body>\n</html>\n";
  return out;
}

DEEPSIG_END_NAMESPACE
