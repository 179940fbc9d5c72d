// deepsig: implementation of motion/segment.hpp. Include motion/segment.hpp instead.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/motion/layout.hpp"
#include "deepsig/motion/motion.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

inline void check_frame_count(std::size_t frames, const char* who) {
  if (frames > std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument(std::string(who) + ": more than 2^32-1 frames (" + std::to_string(frames) + ")");
  }
}

inline void check_option(double value, const char* name, bool allow_inf = false) {
  if (std::isnan(value) || value < 0.0 || (!allow_inf && std::isinf(value))) {
    throw std::invalid_argument(std::string("auto_segments: option ") + name + " must be finite and >= 0, got " +
                                std::to_string(value));
  }
}

inline void check_segment_options(const AutoSegmentOptions& o) {
  check_option(o.smoothing_seconds, "smoothing_seconds");
  check_option(o.threshold, "threshold", true);
  check_option(o.min_gap_seconds, "min_gap_seconds");
  check_option(o.min_seconds, "min_seconds");
}

/// Seconds to frames at `fps`, rounded to nearest; saturates instead of overflowing.
inline std::size_t seconds_to_frames(double seconds, double fps) noexcept {
  const double f = std::round(seconds * fps);
  if (!(f > 0.0)) return 0;
  if (f >= 4294967295.0) return 4294967295u;
  return static_cast<std::size_t>(f);
}

/// |a - b| as an angle difference in [0, 180].
inline double angle_step(double a, double b) noexcept {
  double d = std::fabs(a - b);
  if (d > 180.0) {
    d = std::fmod(d, 360.0);
    if (d > 180.0) d = 360.0 - d;
  }
  return d;
}

/// Centred moving average with half-width h, the window cut short at the ends (prefix sums
/// in double, so long clips do not drift).
inline std::vector<double> moving_average(const std::vector<float>& x, std::size_t h) {
  const std::size_t n = x.size();
  std::vector<double> prefix(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + static_cast<double>(x[i]);
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i >= h ? i - h : 0;
    const std::size_t hi = (std::min)(n - 1, i + h);
    out[i] = (prefix[hi + 1] - prefix[lo]) / static_cast<double>(hi - lo + 1);
  }
  return out;
}

inline double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) {
    const double lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
    m = 0.5 * (m + lower);
  }
  return m;
}

}  // namespace detail

inline std::vector<FrameRange> whole_clip(std::size_t frames) {
  detail::check_frame_count(frames, "whole_clip");
  if (frames == 0) return {};
  return {FrameRange{0, static_cast<std::uint32_t>(frames - 1)}};
}

inline std::vector<FrameRange> fixed_windows(std::size_t frames, std::size_t length, std::size_t hop) {
  if (length == 0) throw std::invalid_argument("fixed_windows: length must be at least 1");
  if (hop == 0) throw std::invalid_argument("fixed_windows: hop must be at least 1");
  detail::check_frame_count(frames, "fixed_windows");
  std::vector<FrameRange> out;
  if (frames < length) return out;
  out.reserve((frames - length) / hop + 1);
  for (std::size_t start = 0; start + length <= frames; start += hop) {
    out.push_back({static_cast<std::uint32_t>(start), static_cast<std::uint32_t>(start + length - 1)});
    if (hop > frames) break;  // start += hop cannot overflow past this
  }
  return out;
}

inline std::vector<FrameRange> covering_windows(std::size_t frames, std::size_t length, std::size_t hop) {
  if (length == 0) throw std::invalid_argument("covering_windows: length must be at least 1");
  if (hop == 0) throw std::invalid_argument("covering_windows: hop must be at least 1");
  detail::check_frame_count(frames, "covering_windows");
  if (frames == 0) return {};
  if (frames <= length) return {FrameRange{0, static_cast<std::uint32_t>(frames - 1)}};
  std::vector<FrameRange> out = fixed_windows(frames, length, hop);
  // frames > length, so fixed_windows gave at least the window at 0.
  if (out.back().last != frames - 1) {
    out.push_back({static_cast<std::uint32_t>(frames - length), static_cast<std::uint32_t>(frames - 1)});
  }
  return out;
}

template <SkeletonLayout L>
VelocityWeights velocity_weights(const LayoutMap<L>& map) {
  if constexpr (HasVelocityWeights<L>) static_assert(velocity_weights_are_valid<L>());
  VelocityWeights w;
  w.dofs.reserve(L::channel_dofs.size());
  w.weights.reserve(L::channel_dofs.size());
  for (std::size_t c = 0; c < L::channels.size(); ++c) {
    const std::span<const std::uint32_t> idx = map.channel_indices(c);
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const std::size_t slot = L::channels[c].first + k;
      if (!is_rotation(L::dofs[L::channel_dofs[slot]].kind)) continue;
      float weight = 1.0f;
      if constexpr (HasVelocityWeights<L>) weight = L::velocity_weights[slot];
      if (!(weight != 0.0f)) continue;
      w.dofs.push_back(idx[k]);
      w.weights.push_back(weight);
    }
  }
  return w;
}

inline std::vector<float> weighted_speed(const Motion& m, const VelocityWeights& w) {
  if (w.dofs.size() != w.weights.size()) {
    throw std::invalid_argument("weighted_speed: " + std::to_string(w.dofs.size()) + " DOFs but " +
                                std::to_string(w.weights.size()) + " weights");
  }
  for (const std::uint32_t d : w.dofs) {
    if (d >= m.dofs()) {
      throw std::invalid_argument("weighted_speed: DOF index " + std::to_string(d) + " is not below the motion's " +
                                  std::to_string(m.dofs()) + " DOFs");
    }
  }
  if (!(m.frame_time() > 0.0) || !std::isfinite(m.frame_time())) {
    throw std::invalid_argument("weighted_speed: the motion's frame time must be positive");
  }
  const std::size_t n = m.frames();
  std::vector<float> out(n, 0.0f);
  if (n < 2) return out;
  const double fps = m.fps();
  for (std::size_t f = 1; f < n; ++f) {
    const std::span<const double> cur = m.frame(f);
    const std::span<const double> prev = m.frame(f - 1);
    double sum = 0.0;
    for (std::size_t k = 0; k < w.dofs.size(); ++k) {
      sum += static_cast<double>(w.weights[k]) * detail::angle_step(cur[w.dofs[k]], prev[w.dofs[k]]);
    }
    out[f] = static_cast<float>(sum * fps);
  }
  out[0] = out[1];
  return out;
}

inline std::vector<std::uint32_t> speed_boundaries(const std::vector<float>& speed, double fps,
                                                   const AutoSegmentOptions& options) {
  detail::check_segment_options(options);
  if (!(fps > 0.0) || !std::isfinite(fps)) throw std::invalid_argument("speed_boundaries: fps must be positive");
  detail::check_frame_count(speed.size(), "speed_boundaries");
  const std::size_t n = speed.size();
  std::vector<std::uint32_t> out;
  if (n < 3) return out;

  const std::size_t h = detail::seconds_to_frames(options.smoothing_seconds / 2.0, fps);
  const std::vector<double> s = detail::moving_average(speed, h);
  const double limit = std::isinf(options.threshold) ? std::numeric_limits<double>::infinity()
                                                     : options.threshold * detail::median_of(s);
  // At least one frame on each side, so a minimum means something even with min_gap 0.
  const std::size_t g = (std::max)(std::size_t{1}, detail::seconds_to_frames(options.min_gap_seconds, fps));

  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (!(s[i] < limit)) continue;  // strictly below: a clip at rest (median 0) is not cut
    const std::size_t lo = i >= g ? i - g : 0;
    const std::size_t hi = (std::min)(n - 1, i + g);
    bool is_min = true;
    // Earlier frames must be strictly larger (the first frame of a flat stretch wins), later
    // ones larger or equal.
    for (std::size_t j = lo; j < i && is_min; ++j) is_min = s[j] > s[i];
    for (std::size_t j = i + 1; j <= hi && is_min; ++j) is_min = s[j] >= s[i];
    if (is_min) out.push_back(static_cast<std::uint32_t>(i));
  }
  return out;
}

inline std::vector<FrameRange> segments_from_boundaries(std::size_t frames,
                                                        const std::vector<std::uint32_t>& boundaries,
                                                        std::size_t min_frames) {
  detail::check_frame_count(frames, "segments_from_boundaries");
  if (min_frames == 0) min_frames = 1;
  std::vector<FrameRange> out;
  if (frames == 0) return out;
  std::size_t start = 0;
  auto emit = [&](std::size_t end_exclusive) {
    if (end_exclusive > start && end_exclusive - start >= min_frames) {
      out.push_back({static_cast<std::uint32_t>(start), static_cast<std::uint32_t>(end_exclusive - 1)});
    }
  };
  for (const std::uint32_t b : boundaries) {
    if (b <= start || b >= frames) continue;  // unsorted, repeated or out-of-range cuts are ignored
    emit(b);
    start = b;
  }
  emit(frames);
  return out;
}

inline std::vector<FrameRange> auto_segments(const Motion& m, const VelocityWeights& w,
                                             const AutoSegmentOptions& options) {
  detail::check_segment_options(options);
  detail::check_frame_count(m.frames(), "auto_segments");
  const std::vector<float> speed = weighted_speed(m, w);
  const double fps = m.fps();
  const std::vector<std::uint32_t> cuts = speed_boundaries(speed, fps, options);
  return segments_from_boundaries(m.frames(), cuts, detail::seconds_to_frames(options.min_seconds, fps));
}

DEEPSIG_END_NAMESPACE
