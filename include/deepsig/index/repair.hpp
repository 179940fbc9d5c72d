// deepsig: repairing a body channel that the capture got wrong (Wang & Neff 2015, section 4.3).
//
// The steps, each a function here so that evaluations can swap one out:
//  1. cover_frames: the clip cut into pieces that cover every frame (the segmentation's cuts,
//     gaps closed), so the whole clip gets repaired;
//  2. find_donors: per piece, the database segment whose motion fills the bad channel. The
//     piece's signature has the bad channel's bits set to zero; with a denoiser (the top RBM,
//     learn/denoiser.hpp) Gibbs sampling fills them in and the completed signature is the query
//     (the paper's method); without one the query is the Hamming distance over the healthy
//     channels only (a baseline);
//  3. transplant_channel: each donor segment is aligned to its piece by DTW over the healthy
//     channels' rotation DOFs (squared differences in degrees, the layout root's DOFs left
//     out: a clip's position and heading are its own), and the donor's values of the bad
//     channel's DOFs are copied along the warping path (read as a smoothed map from piece frames
//     to fractional donor frames, interpolated). Several donors per piece are averaged. Across
//     each border between pieces the two donors' motions are crossfaded over `blend_frames`
//     frames, each donor continuing past its segment in its own clip, so the repaired channel
//     has no jumps. Angles are blended and averaged through their wrapped
//     difference (the short way round).
// DOFs of the layout's root in the bad channel (BoundLayout::root_joint: the CMU root, or Hips
// below a dummy root such as Bandai-Namco's joint_Root; the torso channel holds them in the CMU
// layout, the path channel in a layout with_path_channel) are not copied: a donor's root
// position and heading say where the donor stood, not where the repaired clip's actor stands;
// they keep the clip's values.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "deepsig/align/dtw.hpp"
#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/index/database.hpp"
#include "deepsig/learn/denoiser.hpp"
#include "deepsig/motion/frame_range.hpp"
#include "deepsig/motion/layout_spec.hpp"
#include "deepsig/motion/motion.hpp"
#include "deepsig/motion/skeleton.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Pieces covering frames [0, frames): one piece per range, each running from its range's first
/// frame to the frame before the next range's (the first from frame 0, the last to the end).
/// Ranges may be unsorted, overlap or leave gaps; duplicates of a first frame collapse. An empty
/// `ranges` (or frames == 0) gives one piece for the whole clip (none for 0 frames).
[[nodiscard]] inline std::vector<FrameRange> cover_frames(std::span<const FrameRange> ranges, std::size_t frames) {
  std::vector<FrameRange> out;
  if (frames == 0) return out;
  std::vector<std::uint32_t> starts;
  for (const FrameRange& r : ranges) {
    if (r.first < frames) starts.push_back(r.first);
  }
  starts.push_back(0);
  std::sort(starts.begin(), starts.end());
  starts.erase(std::unique(starts.begin(), starts.end()), starts.end());
  for (std::size_t i = 0; i < starts.size(); ++i) {
    const std::uint32_t last = i + 1 < starts.size() ? starts[i + 1] - 1 : static_cast<std::uint32_t>(frames - 1);
    out.push_back({starts[i], last});
  }
  return out;
}

/// The segment chosen to fill one piece.
struct Donor {
  std::uint32_t segment = 0;
  std::uint32_t clip = 0;
  FrameRange range;      ///< the segment's frames in its clip
  double distance = 0;   ///< of the query that found it (Hamming, or weighted per QueryOptions)
  friend bool operator==(const Donor&, const Donor&) = default;
};

/// How find_donors queries the database.
struct DonorOptions {
  CompleteOptions complete;  ///< Gibbs sampling of the denoiser
  /// Weights per channel for the completed-signature query (empty: plain Hamming). Ignored
  /// without a denoiser, where the healthy channels count equally.
  std::vector<double> weights;
  /// Donors per piece (the nearest first); transplant_channel averages their motions.
  std::size_t count = 1;
};

/// Per query signature (`signatures` holds n of db.words_per_signature() words; channel
/// `channel`'s bits are ignored), the options.count nearest database segments for which
/// `accept` (when given) returns true (fewer only when the database has fewer), nearest first, found as the header describes: with `denoiser` (not null) by the completed
/// signature, otherwise by Hamming distance over the other channels. Ties go to the lower
/// segment id. Throws shape_error for a channel out of range, a signature count that does not
/// fit, or a denoiser of another signature shape; error when no database segment is accepted.
[[nodiscard]] inline std::vector<std::vector<Donor>> find_donors(const MotionDatabase& db, std::span<const std::uint32_t> signatures,
                                                    std::size_t channel, const SignatureDenoiser* denoiser,
                                                    const DonorOptions& options = {},
                                                    const std::function<bool(std::uint32_t)>& accept = {}) {
  const std::size_t w = db.words_per_signature();
  if (channel >= db.channels()) {
    throw shape_error("find_donors: channel " + std::to_string(channel) + " of a database with " +
                      std::to_string(db.channels()) + " channels");
  }
  if (signatures.size() % w != 0) {
    throw shape_error("find_donors: " + std::to_string(signatures.size()) + " words are not whole signatures of " +
                      std::to_string(w) + " words");
  }
  if (denoiser != nullptr && (denoiser->channels() != db.channels() || denoiser->bits_per_channel() != db.bits_per_channel())) {
    throw shape_error("find_donors: the denoiser's signatures (" + std::to_string(denoiser->channels()) + " x " +
                      std::to_string(denoiser->bits_per_channel()) + " bits) are not the database's (" +
                      std::to_string(db.channels()) + " x " + std::to_string(db.bits_per_channel()) + ")");
  }
  if (db.empty()) throw error("find_donors: the database is empty");
  const std::size_t n = signatures.size() / w;
  std::vector<std::uint32_t> query(signatures.begin(), signatures.end());
  const std::size_t bits = db.bits_per_channel();
  for (std::size_t s = 0; s < n; ++s) {
    for (std::size_t j = 0; j < bits; ++j) {
      const std::size_t bit = channel * bits + j;
      query[s * w + bit / 32] &= ~(std::uint32_t{1} << (bit % 32));
    }
  }
  QueryOptions q;
  if (denoiser != nullptr) {
    denoiser->complete(query, std::uint64_t{1} << channel, query, options.complete);
    q.weights = options.weights;
  } else {
    q.channel_mask = (db.channels() == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << db.channels()) - 1) &
                     ~(std::uint64_t{1} << channel);
  }
  if (options.count == 0) throw shape_error("find_donors: count must be at least 1");
  std::vector<std::vector<Donor>> out(n);
  for (std::size_t s = 0; s < n; ++s) {
    const std::span<const std::uint32_t> one(query.data() + s * w, w);
    std::vector<Donor>& found = out[s];
    for (std::size_t k = std::min(db.size(), std::max<std::size_t>(16, 2 * options.count));;
         k = std::min(db.size(), k * 8)) {
      found.clear();
      for (const Neighbor& nb : db.knn(one, k, q)) {
        if (accept && !accept(nb.id)) continue;
        const SegmentInfo info = db.segment(nb.id);
        found.push_back(Donor{nb.id, info.clip, FrameRange{info.first, info.last}, nb.distance});
        if (found.size() == options.count) break;
      }
      if (found.size() == options.count || k == db.size()) break;
    }
    if (found.empty()) throw error("find_donors: no segment of the database may donate (every one was excluded)");
  }
  return out;
}

/// A donor's clip as transplant_channel reads it: its frames and the layout bound to its
/// skeleton (the same LayoutSpec as the repaired clip's).
struct DonorClip {
  const Motion* motion = nullptr;
  const BoundLayout* bound = nullptr;
  const Skeleton* skeleton = nullptr;
};

/// Options of transplant_channel.
struct TransplantOptions {
  std::size_t blend_frames = 12;       ///< crossfade width across each border (0: hard cuts)
  std::optional<std::size_t> band;     ///< Sakoe-Chiba band of the alignment (nullopt: none)
  /// Half-width in frames of the moving average that smooths the warping path's time map (at
  /// most a quarter of the piece).
  std::size_t smooth_frames = 3;
};

namespace detail::repair {

// a - b wrapped into [-180, 180).
inline double angle_delta(double a, double b) noexcept {
  double d = std::fmod(a - b + 180.0, 360.0);
  if (d < 0.0) d += 360.0;
  return d - 180.0;
}

// The columns DTW compares: rotation DOFs of every channel but `skip`, without the root's.
inline std::vector<std::uint32_t> alignment_columns(const BoundLayout& b, const Skeleton& s, std::size_t skip) {
  std::vector<std::uint32_t> cols;
  for (std::size_t c = 0; c < b.channel_count(); ++c) {
    if (c == skip) continue;
    for (const std::uint32_t d : b.channel_dofs(c)) {
      if (s.dof_joint(d) != b.root_joint() && is_rotation(s.dof_kind(d))) cols.push_back(d);
    }
  }
  return cols;
}

}  // namespace detail::repair

/// Reorders each piece's donors by how well their motion fits the piece's healthy channels and
/// keeps the best `keep`: the cost is the DTW distance (dtw_frames, Euclidean in degrees per
/// frame pair, band `band`) between the piece and the donor segment over the rotation DOFs of
/// every channel but `channel` (the root's left out, as transplant_channel aligns), divided by
/// the path-independent n + m so that donors of other lengths compare fairly. Ties keep the
/// search's order. With a search that returned more candidates than wanted (DonorOptions::count
/// = a shortlist), this is the signatures' shortlist reranked on the motion itself. Throws as
/// transplant_channel for ranges outside their clips or bindings that do not match.
inline void rerank_donors(const Motion& target, const BoundLayout& bound, const Skeleton& skeleton, std::size_t channel,
                          std::span<const FrameRange> pieces, std::vector<std::vector<Donor>>& donors,
                          const std::function<DonorClip(std::uint32_t)>& clip_of, std::size_t keep,
                          std::optional<std::size_t> band = std::nullopt) {
  using detail::repair::angle_delta;
  if (pieces.size() != donors.size()) {
    throw shape_error("rerank_donors: " + std::to_string(pieces.size()) + " pieces but " +
                      std::to_string(donors.size()) + " donor lists");
  }
  const std::vector<std::uint32_t> align_t = detail::repair::alignment_columns(bound, skeleton, channel);
  const std::size_t dims = align_t.size();
  std::vector<float> a, b;
  std::vector<std::pair<double, std::size_t>> order;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const FrameRange piece = pieces[p];
    if (piece.last < piece.first || piece.last >= target.frames()) {
      throw shape_error("rerank_donors: piece " + std::to_string(p) + " lies outside the clip's " +
                        std::to_string(target.frames()) + " frames");
    }
    const std::size_t n = piece.frames();
    a.resize(n * dims);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t d = 0; d < dims; ++d) a[i * dims + d] = static_cast<float>(target(piece.first + i, align_t[d]));
    order.clear();
    for (std::size_t di = 0; di < donors[p].size(); ++di) {
      const Donor& donor = donors[p][di];
      const DonorClip dc = clip_of(donor.clip);
      if (dc.motion == nullptr || dc.bound == nullptr || dc.skeleton == nullptr) {
        throw error("rerank_donors: no clip for donor clip " + std::to_string(donor.clip));
      }
      if (donor.range.last < donor.range.first || donor.range.last >= dc.motion->frames()) {
        throw shape_error("rerank_donors: donor segment " + std::to_string(donor.segment) + " lies outside its clip's " +
                          std::to_string(dc.motion->frames()) + " frames");
      }
      const std::vector<std::uint32_t> align_d = detail::repair::alignment_columns(*dc.bound, *dc.skeleton, channel);
      if (align_d.size() != dims) throw shape_error("rerank_donors: the donor clip's layout binding does not match the target's");
      const std::size_t m = donor.range.frames();
      b.resize(m * dims);
      for (std::size_t j = 0; j < m; ++j)
        for (std::size_t d = 0; d < dims; ++d) {
          const double v = (*dc.motion)(donor.range.first + j, align_d[d]);
          b[j * dims + d] = static_cast<float>(a[d] + angle_delta(v, a[d]));
        }
      DtwOptions o;
      o.band = band;
      const double cost = dims == 0 ? 0.0 : dtw_frames(a.data(), n, b.data(), m, dims, o).cost;
      order.emplace_back(cost / static_cast<double>(n + m), di);
    }
    std::stable_sort(order.begin(), order.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    std::vector<Donor> kept;
    for (std::size_t k = 0; k < std::min(keep, order.size()); ++k) kept.push_back(donors[p][order[k].second]);
    donors[p] = std::move(kept);
  }
}

/// Copies channel `channel`'s DOFs into `target` (in place) from each piece's donors, as the
/// header describes. pieces[i] is filled from donors[i] (one or more segments; several are
/// averaged frame by frame after each is aligned); `clip_of(donor.clip)` gives the donor's
/// clip (it must stay valid for the call). Only the channel's DOFs (minus the root's) change.
/// Throws shape_error when pieces and donors differ in number, a piece or donor range lies
/// outside its clip, or a donor clip's layout binding has other channel sizes.
inline void transplant_channel(Motion& target, const BoundLayout& bound, const Skeleton& skeleton, std::size_t channel,
                               std::span<const FrameRange> pieces, std::span<const std::vector<Donor>> donors,
                               const std::function<DonorClip(std::uint32_t)>& clip_of,
                               const TransplantOptions& options = {}) {
  using detail::repair::angle_delta;
  if (pieces.size() != donors.size()) {
    throw shape_error("transplant_channel: " + std::to_string(pieces.size()) + " pieces but " +
                      std::to_string(donors.size()) + " donors");
  }
  if (channel >= bound.channel_count()) {
    throw shape_error("transplant_channel: channel " + std::to_string(channel) + " of a layout with " +
                      std::to_string(bound.channel_count()) + " channels");
  }
  const std::size_t frames = target.frames();
  std::vector<std::uint32_t> fill;  // target columns to fill, and their positions in the channel
  std::vector<std::size_t> fill_at;
  const auto channel_cols = bound.channel_dofs(channel);
  for (std::size_t k = 0; k < channel_cols.size(); ++k) {
    if (skeleton.dof_joint(channel_cols[k]) != bound.root_joint()) {
      fill.push_back(channel_cols[k]);
      fill_at.push_back(k);
    }
  }
  if (fill.empty() || pieces.empty()) return;
  const std::vector<std::uint32_t> align_t = detail::repair::alignment_columns(bound, skeleton, channel);
  const std::size_t half = options.blend_frames / 2;
  const std::size_t nf = fill.size();
  std::vector<bool> angle(nf);
  for (std::size_t k = 0; k < nf; ++k) angle[k] = is_rotation(skeleton.dof_kind(fill[k]));
  // Differences of angles go the short way round; of positions, straight.
  const auto delta = [&](std::size_t k, double x, double y) { return angle[k] ? angle_delta(x, y) : x - y; };

  // Per piece: the channel's values over the piece extended by `half` frames on each side.
  struct Filled {
    std::size_t from = 0;  // first target frame held
    std::vector<double> values;  // (frames held) x nf
  };
  std::vector<Filled> filled(pieces.size());
  std::vector<float> a, b;
  std::vector<double> one;     // one donor's values over the extended piece
  std::vector<double> deltas;  // the other donors' differences from the first, summed
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const FrameRange piece = pieces[p];
    if (piece.last < piece.first || piece.last >= frames) {
      throw shape_error("transplant_channel: piece " + std::to_string(p) + " lies outside the clip's " +
                        std::to_string(frames) + " frames");
    }
    if (donors[p].empty()) throw shape_error("transplant_channel: piece " + std::to_string(p) + " has no donor");
    Filled& f = filled[p];
    const std::size_t from = piece.first >= half ? piece.first - half : 0;
    const std::size_t to = std::min(frames - 1, static_cast<std::size_t>(piece.last) + half);
    f.from = from;
    f.values.assign((to - from + 1) * nf, 0.0);
    for (std::size_t di = 0; di < donors[p].size(); ++di) {
    const Donor& donor = donors[p][di];
    const DonorClip dc = clip_of(donor.clip);
    if (dc.motion == nullptr || dc.bound == nullptr || dc.skeleton == nullptr) {
      throw error("transplant_channel: no clip for donor clip " + std::to_string(donor.clip));
    }
    const Motion& dm = *dc.motion;
    if (donor.range.last < donor.range.first || donor.range.last >= dm.frames()) {
      throw shape_error("transplant_channel: donor segment " + std::to_string(donor.segment) +
                        " lies outside its clip's " + std::to_string(dm.frames()) + " frames");
    }
    if (dc.bound->channel_count() != bound.channel_count() ||
        dc.bound->channel_dofs(channel).size() != channel_cols.size()) {
      throw shape_error("transplant_channel: the donor clip's layout binding does not match the target's");
    }
    const std::vector<std::uint32_t> align_d = detail::repair::alignment_columns(*dc.bound, *dc.skeleton, channel);
    const auto donor_cols = dc.bound->channel_dofs(channel);
    const std::size_t n = piece.frames(), m = donor.range.frames();
    // Align on the healthy channels (both bindings list the same DOFs in the same order).
    std::vector<std::pair<std::uint32_t, std::uint32_t>> path;
    if (!align_t.empty() && align_t.size() == align_d.size()) {
      const std::size_t dims = align_t.size();
      a.resize(n * dims);
      b.resize(m * dims);
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t d = 0; d < dims; ++d) a[i * dims + d] = static_cast<float>(target(piece.first + i, align_t[d]));
      // Donor angles unwrapped towards the piece's first frame, so that 179 vs -179 is near.
      for (std::size_t j = 0; j < m; ++j)
        for (std::size_t d = 0; d < dims; ++d) {
          const double v = dm(donor.range.first + j, align_d[d]);
          b[j * dims + d] = static_cast<float>(a[d] + angle_delta(v, a[d]));
        }
      DtwOptions o;
      o.band = options.band;
      o.want_path = true;
      path = dtw_frames(a.data(), n, b.data(), m, dims, o).path;
    }
    if (path.empty()) {  // nothing to align on: stretch linearly
      for (std::size_t i = 0; i < n; ++i) {
        path.emplace_back(static_cast<std::uint32_t>(i),
                          static_cast<std::uint32_t>(n == 1 ? 0 : (i * (m - 1) + (n - 1) / 2) / (n - 1)));
      }
    }
    // The warping path as a smooth time map: piece frame i -> fractional donor frame, the mean of
    // the donor frames matched to i, smoothed over a few frames (a long vertical run of the path,
    // where the donor moves while the piece holds, would otherwise show as a jump). Frames
    // outside the piece continue at the donor's own speed, in the donor's clip.
    std::vector<double> jf(n, 0.0), smooth(n, 0.0);
    std::vector<std::uint32_t> count(n, 0);
    for (const auto& [i, j] : path) {
      jf[i] += j;
      ++count[i];
    }
    for (std::size_t i = 0; i < n; ++i) jf[i] = jf[i] / static_cast<double>(std::max<std::uint32_t>(count[i], 1));
    const std::size_t r = std::min<std::size_t>(options.smooth_frames, n / 4);
    for (std::size_t i = 0; i < n; ++i) {
      // Symmetric windows, narrower at the ends, so the ends stay put and a straight path stays
      // straight.
      const std::size_t ri = std::min({r, i, n - 1 - i});
      const std::size_t lo = i - ri, hi = i + ri;
      double acc = 0.0;
      for (std::size_t x = lo; x <= hi; ++x) acc += jf[x];
      smooth[i] = acc / static_cast<double>(hi - lo + 1);
    }
    one.resize((to - from + 1) * nf);
    const double last_frame = static_cast<double>(dm.frames() - 1);
    for (std::size_t t = from; t <= to; ++t) {
      double at;  // donor frame (fractional, in the donor's clip) for target frame t
      if (t < piece.first) {
        at = static_cast<double>(donor.range.first) + smooth[0] - static_cast<double>(piece.first - t);
      } else if (t > piece.last) {
        at = static_cast<double>(donor.range.first) + smooth[n - 1] + static_cast<double>(t - piece.last);
      } else {
        at = static_cast<double>(donor.range.first) + smooth[t - piece.first];
      }
      at = std::clamp(at, 0.0, last_frame);
      const auto f0 = static_cast<std::size_t>(at);
      const std::size_t f1 = std::min(f0 + 1, dm.frames() - 1);
      const double u = at - static_cast<double>(f0);
      for (std::size_t k = 0; k < nf; ++k) {
        const double v0 = dm(f0, donor_cols[fill_at[k]]), v1 = dm(f1, donor_cols[fill_at[k]]);
        one[(t - from) * nf + k] = v0 + u * delta(k, v1, v0);
      }
    }
    // Several donors: their mean, as the first donor's values plus the mean difference from them.
    if (di == 0) {
      f.values = one;
    } else {
      if (deltas.size() != one.size()) deltas.assign(one.size(), 0.0);
      for (std::size_t x = 0; x < one.size(); ++x) deltas[x] += delta(x % nf, one[x], f.values[x]);
    }
    }
    if (donors[p].size() > 1) {
      for (std::size_t x = 0; x < f.values.size(); ++x) {
        f.values[x] += deltas[x] / static_cast<double>(donors[p].size());
      }
      deltas.clear();
    }
  }
  // Write the pieces, crossfading around each border.
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const FrameRange piece = pieces[p];
    const Filled& f = filled[p];
    for (std::size_t t = piece.first; t <= piece.last; ++t) {
      for (std::size_t k = 0; k < nf; ++k) target(t, fill[k]) = f.values[(t - f.from) * nf + k];
    }
  }
  if (half == 0) return;
  for (std::size_t p = 0; p + 1 < pieces.size(); ++p) {
    const std::size_t border = pieces[p + 1].first;  // first frame of the next piece
    if (border != static_cast<std::size_t>(pieces[p].last) + 1) continue;  // not adjacent
    const Filled& left = filled[p];
    const Filled& right = filled[p + 1];
    const std::size_t lo = border >= half ? border - half : 0;
    const std::size_t hi = std::min(frames, border + half);  // exclusive
    const std::size_t left_end = left.from + left.values.size() / nf;  // exclusive
    for (std::size_t t = lo; t < hi; ++t) {
      if (t < right.from || t >= left_end) continue;
      const double w = (static_cast<double>(t - lo) + 0.5) / static_cast<double>(hi - lo);
      for (std::size_t k = 0; k < nf; ++k) {
        const double l = left.values[(t - left.from) * nf + k];
        const double r = right.values[(t - right.from) * nf + k];
        target(t, fill[k]) = l + w * delta(k, r, l);
      }
    }
  }
}

DEEPSIG_END_NAMESPACE
