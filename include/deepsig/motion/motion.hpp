// deepsig: a motion, the values of every DOF for every frame.
//
// Layout: frames x DOFs, row-major, `double`. Frame f's values are contiguous and follow the
// Skeleton's DOF order (joints in depth-first order, each joint's DOFs as listed). Rotations
// are in degrees, translations in the skeleton's length unit.
#pragma once

#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

class Motion {
 public:
  Motion() = default;
  /// `frames` x `dofs` zeros at `frame_time` seconds per frame. Allocates frames*dofs doubles.
  Motion(std::size_t frames, std::size_t dofs, double frame_time)
      : frames_(frames), dofs_(dofs), frame_time_(frame_time), values_(frames * dofs, 0.0) {}
  /// Takes `values` (frames x dofs, row-major); values.size() must equal frames * dofs.
  Motion(std::size_t dofs, double frame_time, std::vector<double> values)
      : frames_(dofs == 0 ? 0 : values.size() / dofs), dofs_(dofs), frame_time_(frame_time),
        values_(std::move(values)) {
    DEEPSIG_ASSERT(dofs == 0 || values_.size() % dofs == 0);
  }

  [[nodiscard]] std::size_t frames() const noexcept { return frames_; }
  [[nodiscard]] std::size_t dofs() const noexcept { return dofs_; }
  /// Seconds per frame.
  [[nodiscard]] double frame_time() const noexcept { return frame_time_; }
  [[nodiscard]] double fps() const noexcept { return frame_time_ > 0.0 ? 1.0 / frame_time_ : 0.0; }
  [[nodiscard]] double duration() const noexcept { return static_cast<double>(frames_) * frame_time_; }
  void set_frame_time(double seconds) noexcept { frame_time_ = seconds; }

  [[nodiscard]] std::span<double> frame(std::size_t f) noexcept {
    DEEPSIG_ASSERT(f < frames_);
    return {values_.data() + f * dofs_, dofs_};
  }
  [[nodiscard]] std::span<const double> frame(std::size_t f) const noexcept {
    DEEPSIG_ASSERT(f < frames_);
    return {values_.data() + f * dofs_, dofs_};
  }
  [[nodiscard]] double operator()(std::size_t f, std::size_t d) const noexcept {
    DEEPSIG_ASSERT(f < frames_ && d < dofs_);
    return values_[f * dofs_ + d];
  }
  [[nodiscard]] double& operator()(std::size_t f, std::size_t d) noexcept {
    DEEPSIG_ASSERT(f < frames_ && d < dofs_);
    return values_[f * dofs_ + d];
  }
  [[nodiscard]] std::span<const double> values() const noexcept { return values_; }
  [[nodiscard]] std::span<double> values() noexcept { return values_; }

  /// Appends one frame (dofs() values). Amortized O(dofs).
  void push_frame(std::span<const double> values) {
    DEEPSIG_ASSERT(values.size() == dofs_);
    values_.insert(values_.end(), values.begin(), values.end());
    ++frames_;
  }
  void reserve_frames(std::size_t n) { values_.reserve(n * dofs_); }

 private:
  std::size_t frames_ = 0;
  std::size_t dofs_ = 0;
  double frame_time_ = 1.0 / 120.0;
  std::vector<double> values_;
};

/// A skeleton with a motion on it (what one BVH file, or one ASF plus one AMC, holds).
struct Clip {
  Skeleton skeleton;
  Motion motion;
};

DEEPSIG_END_NAMESPACE
