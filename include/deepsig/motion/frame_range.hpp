// deepsig: a range of frames of one clip, the extent of a motion segment.
#pragma once

#include <cstdint>

#include "deepsig/config.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Frames [first, last] of a clip, 0-based and inclusive (a one-frame segment has
/// first == last). Files and the command line show frames 1-based, as AMC files number them.
struct FrameRange {
  std::uint32_t first = 0;
  std::uint32_t last = 0;
  [[nodiscard]] constexpr std::uint32_t frames() const noexcept { return last - first + 1; }
  friend constexpr bool operator==(const FrameRange&, const FrameRange&) = default;
};

DEEPSIG_END_NAMESPACE
