// deepsig: implementation of features/features.hpp. Include features/features.hpp instead.
#pragma once

#include <algorithm>
#include <cmath>

#include "deepsig/features/features.hpp"
#include "deepsig/motion/convert.hpp"  // detail::continuous_euler, detail::unwrap_degrees

DEEPSIG_BEGIN_NAMESPACE

inline std::size_t channel_width(const LayoutSpec& layout, FeatureKind kind, std::size_t c) {
  if (c >= layout.channels.size()) {
    throw shape_error("features: no channel " + std::to_string(c) + " in layout '" + layout.name + "' (" +
                      std::to_string(layout.channels.size()) + " channels)");
  }
  return kind == FeatureKind::angles ? layout.channels[c].dofs.size() : 3 * layout.channels[c].joints.size();
}

inline std::size_t channel_input_size(const LayoutSpec& layout, const FeatureSpec& spec, std::size_t c) {
  return channel_width(layout, spec.kind, c) * spec.frames;
}

inline double skeleton_size(const Skeleton& s, std::size_t root) {
  if (s.joint_count() == 0) return 1.0;
  if (root >= s.joint_count()) {
    throw shape_error("skeleton_size: root joint " + std::to_string(root) + " of a skeleton of " +
                      std::to_string(s.joint_count()) + " joints");
  }
  const std::vector<JointTransform> t = forward_kinematics(s, rest_frame(s));
  // The body below the root: the root and its descendants (parents come before children).
  std::vector<char> below(s.joint_count(), 0);
  below[root] = 1;
  const Vec3 at = t[root].position;
  double lo = at.y, hi = lo, reach = 0.0;
  for (std::size_t j = root + 1; j < s.joint_count(); ++j) {
    const std::int32_t parent = s.joint(j).parent;
    if (parent < 0 || below[static_cast<std::size_t>(parent)] == 0) continue;
    below[j] = 1;
    lo = (std::min)(lo, t[j].position.y);
    hi = (std::max)(hi, t[j].position.y);
    reach = (std::max)(reach, norm(t[j].position - at));
  }
  // A rest pose whose height is tiny next to its reach is lying flat: use the reach.
  if (hi - lo > 0.25 * reach && hi - lo > 0.0) return hi - lo;
  return reach > 0.0 ? reach : 1.0;
}

inline double skeleton_chain_length(const Skeleton& s, std::size_t a, std::size_t b) {
  for (const std::size_t j : {a, b}) {
    if (j >= s.joint_count()) {
      throw shape_error("skeleton_chain_length: joint " + std::to_string(j) + " of a skeleton of " +
                        std::to_string(s.joint_count()) + " joints");
    }
  }
  const std::vector<JointTransform> t = forward_kinematics(s, rest_frame(s));
  // Walk up from the deeper of the two (parents come before children, so the larger index is
  // never an ancestor of the smaller) until they meet.
  double length = 0.0;
  while (a != b) {
    std::size_t& up = a > b ? a : b;
    const std::int32_t parent = s.joint(up).parent;
    if (parent < 0) {  // two trees: a skeleton reader never makes one, but a hand-built skeleton might
      throw shape_error("skeleton_chain_length: joints " + std::to_string(a) + " and " + std::to_string(b) +
                        " have no common ancestor");
    }
    length += norm(t[up].position - t[static_cast<std::size_t>(parent)].position);
    up = static_cast<std::size_t>(parent);
  }
  return length;
}

inline std::vector<std::span<float>> FeatureSet::add_row() {
  std::vector<std::span<float>> out(sizes_.size());
  for (std::size_t c = 0; c < sizes_.size(); ++c) {
    data_[c].resize(data_[c].size() + sizes_[c], 0.0f);
    out[c] = std::span<float>(data_[c].data() + rows_ * sizes_[c], sizes_[c]);
  }
  ++rows_;
  return out;
}

inline void FeatureSet::pop_row() noexcept {
  if (rows_ == 0) return;
  --rows_;
  for (std::size_t c = 0; c < sizes_.size(); ++c) data_[c].resize(rows_ * sizes_[c]);
}

inline std::vector<MatrixView<const float>> FeatureSet::views() const {
  std::vector<MatrixView<const float>> v;
  v.reserve(sizes_.size());
  for (std::size_t c = 0; c < sizes_.size(); ++c) v.push_back(view(c));
  return v;
}

inline void FeatureSet::reserve(std::size_t rows) {
  for (std::size_t c = 0; c < sizes_.size(); ++c) data_[c].reserve(rows * sizes_[c]);
}

inline void FeatureSet::append(const FeatureSet& other) {
  if (other.sizes_ != sizes_) throw shape_error("feature sets of different channel widths cannot be joined");
  for (std::size_t c = 0; c < sizes_.size(); ++c) data_[c].insert(data_[c].end(), other.data_[c].begin(), other.data_[c].end());
  rows_ += other.rows_;
}

namespace detail {
// Yaw (degrees, about +y) of a rotation's rest frame: the horizontal projection of its x axis
// plus that of its z axis turned by 90 degrees. For a pure yaw Ry(a) both are (cos a, 0, -sin a),
// so this is exact there, and it stays defined when one of the axes is vertical.
inline double heading_degrees(const Mat3& r) noexcept {
  const double hx = r(0, 0) + r(2, 2);
  const double hz = r(2, 0) - r(0, 2);
  if (hx == 0.0 && hz == 0.0) return 0.0;
  return std::atan2(-hz, hx) * kRadToDeg;
}

// The axes of a joint's three rotation DOFs in matrix-product order.
inline std::array<Axis, 3> rotation_axes(const Joint& j) noexcept {
  std::array<Axis, 3> axes{};
  for (std::size_t i = 0; i < 3; ++i) axes[i] = dof_axis(j.dofs[j.rotation_order[i]]);
  return axes;
}

// M of a joint whose local rotation C M C^T is turned by `turn` (the product of its rotation
// DOFs that gives turn * C M C^T), for re-expressing it as Euler angles in the joint's order.
inline Mat3 turned_motion_rotation(const Joint& j, std::span<const double> frame, const Mat3& turn) noexcept {
  const Mat3 r = turn * local_rotation(j, frame);
  return j.axis_degrees == Vec3{} ? r : j.axis.transposed() * r * j.axis;
}
}  // namespace detail

inline FeatureExtractor::FeatureExtractor(const LayoutSpec& layout, const FeatureSpec& spec, const Skeleton& skeleton)
    : skeleton_(&skeleton), spec_(spec), bound_(layout, skeleton, spec.kind == FeatureKind::positions) {
  if (spec.frames == 0) throw error("features: a segment needs at least one resampled frame");
  if (spec.kind != FeatureKind::angles && spec.kind != FeatureKind::positions) throw error("features: unknown feature kind");
  for (std::size_t c = 0; c < layout.channels.size(); ++c) widths_.push_back(channel_width(layout, spec.kind, c));
  is_rotation_.resize(skeleton.dof_count());
  for (std::size_t d = 0; d < skeleton.dof_count(); ++d) is_rotation_[d] = is_rotation(skeleton.dof_kind(d));
  fk_.resize(skeleton.joint_count());
  // The root the features are relative to: the joint of the layout's first translation DOF
  // (the CMU root; Hips below a dummy root such as Bandai-Namco's joint_Root), else joint 0.
  root_ = static_cast<std::uint32_t>(bound_.root_joint());
  if (const auto& ends = bound_.size_joints()) {
    size_ = skeleton_chain_length(skeleton, (*ends)[0], (*ends)[1]);
    if (!(size_ > 0.0) || !std::isfinite(size_)) {
      throw error("features: layout '" + layout.name + "' measures the size from '" + layout.size_joints[0] + "' to '" +
                  layout.size_joints[1] + "', a bone chain of length 0 in skeleton '" + skeleton.name() + "'");
    }
  } else {
    size_ = skeleton_size(skeleton, root_);
  }
}

inline std::vector<std::size_t> FeatureExtractor::input_sizes() const {
  std::vector<std::size_t> s;
  for (std::size_t c = 0; c < widths_.size(); ++c) s.push_back(input_size(c));
  return s;
}

// One raw frame's angle features (all channels back to back, into scratch_b_), relocated by `turn` about the
// segment's `origin` (the first frame's root position, or its root translation DOFs for angles),
// angles unwrapped against prev_ (the previous raw frame's values), which it then updates.
inline void FeatureExtractor::raw_frame(const Motion& m, std::size_t f, const Mat3& turn, Vec3 origin) {
  const std::span<const double> frame = m.frame(f);
  for (const double v : frame) {
    if (!std::isfinite(v)) throw error("features: frame " + std::to_string(f + 1) + " has a value that is not finite");
  }
  std::vector<double>& out = scratch_b_;
  out.clear();
  const double inv = 1.0 / size_;
  // Angles: the root's translation relative to the origin, turned; its rotation turned and
  // re-expressed as a continuous Euler triple in the root's own DOF order.
  const Joint& root = skeleton_->joint(root_);
  const Vec3 t = turn * (local_translation(root, frame) - origin) * inv;
  std::array<double, 6> root_values{};
  for (std::uint8_t k = 0; k < root.dof_count; ++k) root_values[k] = frame[root.first_dof + k];
  for (std::uint8_t k = 0; k < root.dof_count; ++k)
    if (!is_rotation(root.dofs[k])) root_values[k] = t[static_cast<int>(dof_axis(root.dofs[k]))];
  if (root.rotation_count == 3) {
    prev_root_euler_ = detail::continuous_euler(detail::turned_motion_rotation(root, frame, turn),
                                                detail::rotation_axes(root), prev_root_euler_);
    for (std::size_t i = 0; i < 3; ++i) root_values[root.rotation_order[i]] = prev_root_euler_[i];
  }
  std::size_t p = 0;
  for (std::size_t c = 0; c < widths_.size(); ++c) {
    for (const std::uint32_t d : bound_.channel_dofs(c)) {
      double v = 0.0;
      const DofKind kind = skeleton_->dof_kind(d);
      if (skeleton_->dof_joint(d) == root_) {
        v = root_values[d - root.first_dof];
      } else if (is_rotation(kind)) {
        v = detail::unwrap_degrees(frame[d], prev_[p]);
      } else {
        v = frame[d] * inv;
      }
      prev_[p++] = v;
      out.push_back(v);
    }
  }
}

inline void FeatureExtractor::extract(const Motion& m, FrameRange range, std::span<const std::span<float>> out) {
  if (m.dofs() != skeleton_->dof_count()) {
    throw error("features: the motion has " + std::to_string(m.dofs()) + " values per frame, the skeleton " +
                std::to_string(skeleton_->dof_count()));
  }
  if (range.first > range.last || range.last >= m.frames()) {
    throw error("features: frames " + std::to_string(range.first + 1) + "-" + std::to_string(range.last + 1) +
                " are not inside the clip's " + std::to_string(m.frames()) + " frames");
  }
  if (out.size() != widths_.size()) {
    throw shape_error("features: " + std::to_string(out.size()) + " output buffers for " +
                      std::to_string(widths_.size()) + " channels");
  }
  for (std::size_t c = 0; c < widths_.size(); ++c) {
    if (out[c].size() != input_size(c)) {
      throw shape_error("features: output buffer of channel " + std::to_string(c) + " has " +
                        std::to_string(out[c].size()) + " floats, expected " + std::to_string(input_size(c)));
    }
  }
  // Relocation from the first frame: its heading and root position.
  const std::span<const double> first = m.frame(range.first);
  const Joint& root = skeleton_->joint(root_);
  const Mat3 turn = rotation(Axis::y, -detail::heading_degrees(local_rotation(root, first)));
  Vec3 origin;
  if (spec_.kind == FeatureKind::positions) {
    forward_kinematics(*skeleton_, first, std::span<JointTransform>(fk_));
    origin = fk_[root_].position;
  } else {
    origin = local_translation(root, first);
    // Continuity starts from the first frame's own values.
    std::size_t total = 0;
    for (const std::size_t w : widths_) total += w;
    prev_.assign(total, 0.0);
    std::size_t p = 0;
    for (std::size_t c = 0; c < widths_.size(); ++c)
      for (const std::uint32_t d : bound_.channel_dofs(c)) prev_[p++] = first[d];
    // The turned root rotation continues from the principal Euler triple of the turned first
    // frame, which is the same wherever the clip was in the room (the raw values are not).
    if (root.rotation_count == 3) {
      prev_root_euler_ = to_euler(detail::turned_motion_rotation(root, first, turn), detail::rotation_axes(root));
    }
  }

  // Resample: output frame k at raw time first + k * span / (frames - 1), linear between the
  // raw frames i0 = floor and i0 + 1. For angles, raw frames are visited in increasing order,
  // each once, and unwrapped against the previous one.
  const std::size_t frames = spec_.frames;
  const double span = static_cast<double>(range.last - range.first);
  std::size_t have_a = SIZE_MAX, have_b = SIZE_MAX;  // raw frames held in scratch_a_ / scratch_b_
  for (std::size_t k = 0; k < frames; ++k) {
    const double t = frames == 1 ? 0.0 : span * static_cast<double>(k) / static_cast<double>(frames - 1);
    std::size_t i0 = range.first + static_cast<std::size_t>(std::floor(t));
    if (i0 > range.last) i0 = range.last;
    const double frac = (std::min)(1.0, t - static_cast<double>(i0 - range.first));
    const std::size_t i1 = (std::min)(i0 + 1, static_cast<std::size_t>(range.last));
    if (spec_.kind == FeatureKind::positions) {
      // Interpolate the pose (rotations along the shorter way round, translations linearly)
      // and run forward kinematics once per output frame: half the work of interpolating the
      // positions of two raw frames, and the same where the motion is smooth.
      const std::span<const double> fa = m.frame(i0), fb = m.frame(i1);
      pose_.resize(fa.size());
      for (std::size_t d = 0; d < fa.size(); ++d) {
        if (!std::isfinite(fa[d]) || !std::isfinite(fb[d])) {
          throw error("features: frame " + std::to_string((std::isfinite(fa[d]) ? i1 : i0) + 1) +
                      " has a value that is not finite");
        }
        const double delta = is_rotation_[d] ? detail::unwrap_degrees(fb[d], fa[d]) - fa[d] : fb[d] - fa[d];
        pose_[d] = fa[d] + frac * delta;
      }
      forward_kinematics(*skeleton_, pose_, std::span<JointTransform>(fk_));
      const Vec3 pelvis = fk_[root_].position;
      const double inv = 1.0 / size_;
      for (std::size_t c = 0; c < widths_.size(); ++c) {
        float* dst = out[c].data() + k * widths_[c];
        for (const std::uint32_t j : bound_.channel_joints(c)) {
          const Vec3 v = turn * (j == root_ ? pelvis - origin : fk_[j].position - pelvis) * inv;
          *dst++ = static_cast<float>(v.x);
          *dst++ = static_cast<float>(v.y);
          *dst++ = static_cast<float>(v.z);
        }
      }
      continue;
    }
    // Angles: bring raw frames i0 and i1 into (a, b).
    if (have_a != i0) {
      if (have_b == i0) {
        std::swap(scratch_a_, scratch_b_);
        have_a = i0;
        have_b = SIZE_MAX;
      } else {
        raw_frame(m, i0, turn, origin);
        std::swap(scratch_a_, scratch_b_);
        have_a = i0;
        have_b = SIZE_MAX;
      }
    }
    if (i1 != i0 && have_b != i1) {
      raw_frame(m, i1, turn, origin);
      have_b = i1;
    }
    const std::vector<double>& a = scratch_a_;
    const std::vector<double>& b = i1 != i0 ? scratch_b_ : scratch_a_;
    std::size_t p = 0;
    for (std::size_t c = 0; c < widths_.size(); ++c) {
      float* dst = out[c].data() + k * widths_[c];
      for (std::size_t i = 0; i < widths_[c]; ++i, ++p) {
        dst[i] = static_cast<float>(a[p] + frac * (b[p] - a[p]));
      }
    }
  }
}

inline void FeatureExtractor::extract_all(const Motion& m, std::span<const FrameRange> ranges, FeatureSet& set) {
  if (set.channels() != widths_.size()) {
    throw shape_error("features: the feature set has " + std::to_string(set.channels()) + " channels, expected " +
                      std::to_string(widths_.size()));
  }
  for (std::size_t c = 0; c < widths_.size(); ++c) {
    if (set.input_size(c) != input_size(c)) {
      throw shape_error("features: the feature set's channel " + std::to_string(c) + " is " +
                        std::to_string(set.input_size(c)) + " wide, expected " + std::to_string(input_size(c)));
    }
  }
  for (const FrameRange& r : ranges) {
    const std::vector<std::span<float>> row = set.add_row();
    try {
      extract(m, r, row);
    } catch (...) {
      set.pop_row();
      throw;
    }
  }
}

DEEPSIG_END_NAMESPACE
