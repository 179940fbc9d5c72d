// Corpus test for motion/segment.hpp: auto_segments over every AMC clip of the CMU corpus
// (DEEPSIG_DATA/cmu/amc, 113 clips at 120 fps), with the proposed CMU velocity weights.
// Prints the segment-length distribution for the defaults and for the alternatives tried
// (the numbers in docs/segmentation.md come from this output) and checks sane bounds: the
// median of the default segmentation is of the paper's typical length, no segment is shorter
// than the minimum, every segment is inside its clip, segments are sorted and disjoint.
//
// Run: DEEPSIG_DATA=/work/shared/data build/tests/motion_test_segment_corpus
// Without DEEPSIG_DATA the test is skipped.
#include "deepsig/motion/segment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "deepsig/io/amc.hpp"
#include "deepsig/io/asf.hpp"
#include "deepsig/motion/cmu_layout.hpp"
#include "deepsig/motion/layout.hpp"

namespace fs = std::filesystem;
using namespace deepsig;

namespace {

// CmuLayout::velocity_weights are the weights proposed in docs/segmentation.md: torso
// rotations 1.0, shoulders (clavicle, humerus) and hips (femur) 0.7, elbows and knees 0.4,
// wrists 0.2, root translation 0.
static_assert(HasVelocityWeights<CmuLayout>);

struct Loaded {
  std::string name;
  Motion motion;
  VelocityWeights weights;
};

std::optional<fs::path> corpus() {
  const char* d = std::getenv("DEEPSIG_DATA");
  if (d == nullptr || *d == '\0') return std::nullopt;
  return fs::path(d);
}

const std::vector<Loaded>& clips(const fs::path& root) {
  static const std::vector<Loaded> all = [&] {
    std::vector<Loaded> out;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(root / "cmu" / "amc"))
      if (e.path().extension() == ".amc") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      std::optional<fs::path> asf = find_asf_for_amc(f);
      // Subject 13 has no ASF in the corpus (data/cmu/README.md); its AMC files have the DOF
      // layout of 14.asf, and segmentation needs only the angles, not the bone lengths.
      if (!asf && f.stem().string().rfind("13_", 0) == 0) asf = root / "cmu" / "asf" / "14.asf";
      EXPECT_TRUE(asf.has_value()) << f;
      if (!asf) continue;
      const Skeleton s = read_asf(*asf);
      Loaded l;
      l.name = f.stem().string();
      l.motion = read_amc(f, s);
      l.weights = velocity_weights(LayoutMap<CmuLayout>(s));
      out.push_back(std::move(l));
    }
    return out;
  }();
  return all;
}

struct Stats {
  std::size_t count = 0, min = 0, q1 = 0, median = 0, q3 = 0, max = 0;
  double covered = 0;  // fraction of all frames inside a kept segment
};

std::size_t quantile(const std::vector<std::size_t>& sorted, double q) {
  const std::size_t k = static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1) + 0.5);
  return sorted[k];
}

Stats run(const std::vector<Loaded>& all, const AutoSegmentOptions& o, const std::string& title, bool print) {
  std::vector<std::size_t> len;
  std::size_t frames = 0;
  std::size_t kept = 0;
  const auto min_frames = static_cast<std::size_t>(o.min_seconds * 120.0 + 0.5);
  for (const Loaded& c : all) {
    const std::vector<FrameRange> seg = auto_segments(c.motion, c.weights, o);
    frames += c.motion.frames();
    for (std::size_t k = 0; k < seg.size(); ++k) {
      EXPECT_LE(seg[k].first, seg[k].last) << c.name;
      EXPECT_LT(seg[k].last, c.motion.frames()) << c.name << ": segment crosses the clip's end";
      EXPECT_GE(seg[k].frames(), min_frames) << c.name << ": segment shorter than the minimum";
      if (k > 0) {
        EXPECT_GT(seg[k].first, seg[k - 1].last) << c.name << ": segments overlap or are unsorted";
      }
      len.push_back(seg[k].frames());
      kept += seg[k].frames();
    }
  }
  std::sort(len.begin(), len.end());
  Stats s;
  if (len.empty()) return s;
  s.count = len.size();
  s.min = len.front();
  s.q1 = quantile(len, 0.25);
  s.median = quantile(len, 0.5);
  s.q3 = quantile(len, 0.75);
  s.max = len.back();
  s.covered = static_cast<double>(kept) / static_cast<double>(frames);
  if (print) {
    std::printf("\n%s\n  smoothing %.3f s, threshold %g x median, min_gap %.3f s, min %.4f s\n", title.c_str(),
                o.smoothing_seconds, o.threshold, o.min_gap_seconds, o.min_seconds);
    std::printf("  %zu clips, %zu frames, %zu segments, %.1f%% of frames kept\n", all.size(), frames, s.count,
                100.0 * s.covered);
    std::printf("  length (frames): min %zu  q1 %zu  median %zu  q3 %zu  max %zu\n", s.min, s.q1, s.median, s.q3,
                s.max);
    const std::array<std::size_t, 9> edges{0, 20, 50, 100, 150, 200, 300, 500, 1000};
    for (std::size_t b = 0; b < edges.size(); ++b) {
      const std::size_t lo = edges[b];
      const std::size_t hi = b + 1 < edges.size() ? edges[b + 1] : static_cast<std::size_t>(-1);
      const auto n = static_cast<std::size_t>(std::count_if(len.begin(), len.end(), [&](std::size_t v) {
        return v >= lo && v < hi;
      }));
      const std::string bar(static_cast<std::size_t>(60.0 * static_cast<double>(n) / static_cast<double>(s.count) + 0.5),
                            '#');
      if (hi == static_cast<std::size_t>(-1)) {
        std::printf("  %5zu+      %5zu %s\n", lo, n, bar.c_str());
      } else {
        std::printf("  %5zu-%-5zu %5zu %s\n", lo, hi - 1, n, bar.c_str());
      }
    }
  }
  return s;
}

TEST(SegmentCorpus, DefaultsGiveThePapersTypicalLengths) {
  const std::optional<fs::path> root = corpus();
  if (!root) GTEST_SKIP() << "DEEPSIG_DATA is not set; the CMU corpus test needs it";
  const std::vector<Loaded>& all = clips(*root);
  ASSERT_EQ(all.size(), 113u);

  const Stats d = run(all, AutoSegmentOptions{}, "defaults", true);
  EXPECT_GE(d.median, 80u);
  EXPECT_LE(d.median, 250u);
  EXPECT_GE(d.min, 20u);
  EXPECT_GT(d.count, 300u);
  EXPECT_GT(d.covered, 0.9);

  // Alternatives tried while choosing the defaults, each changing one default
  // (docs/segmentation.md).
  AutoSegmentOptions a;
  a.threshold = 0.6;
  run(all, a, "alternative A: threshold 0.6 x median", true);
  AutoSegmentOptions b;
  b.min_gap_seconds = 0.3;
  run(all, b, "alternative B: min_gap 0.3 s", true);
  AutoSegmentOptions c;
  c.smoothing_seconds = 0.25;
  run(all, c, "alternative C: smoothing 0.25 s", true);
  AutoSegmentOptions e;
  e.threshold = 1e30;
  run(all, e, "alternative D: no threshold (every local minimum)", true);
}

TEST(SegmentCorpus, SameCutsInSecondsAtHalfTheFrameRate) {
  const std::optional<fs::path> root = corpus();
  if (!root) GTEST_SKIP() << "DEEPSIG_DATA is not set; the CMU corpus test needs it";
  // Every clip subsampled by 2 (60 fps): the fraction of segment starts that have a start of
  // the other rate within 3 frames of 60 fps (1/20 s), both ways, over the whole corpus.
  std::size_t n120 = 0, n60 = 0, hit120 = 0, hit60 = 0;
  for (const Loaded& c : clips(*root)) {
    Motion half(0, c.motion.dofs(), 2.0 * c.motion.frame_time());
    for (std::size_t f = 0; f < c.motion.frames(); f += 2) half.push_frame(c.motion.frame(f));
    const std::vector<FrameRange> a = auto_segments(c.motion, c.weights);
    const std::vector<FrameRange> b = auto_segments(half, c.weights);
    auto near = [](const FrameRange& x, double fx, const std::vector<FrameRange>& ys, double fy) {
      for (const FrameRange& y : ys)
        if (std::abs(static_cast<double>(x.first) / fx - static_cast<double>(y.first) / fy) <= 0.05) return true;
      return false;
    };
    for (const FrameRange& x : a) hit120 += near(x, 120.0, b, 60.0) ? 1 : 0;
    for (const FrameRange& y : b) hit60 += near(y, 60.0, a, 120.0) ? 1 : 0;
    n120 += a.size();
    n60 += b.size();
  }
  const double f120 = static_cast<double>(hit120) / static_cast<double>(n120);
  const double f60 = static_cast<double>(hit60) / static_cast<double>(n60);
  std::printf("\nframe-rate check: %zu segments at 120 fps, %zu at 60 fps; %.1f%% of the 120 fps starts have a "
              "60 fps start within 0.05 s, %.1f%% the other way\n",
              n120, n60, 100.0 * f120, 100.0 * f60);
  EXPECT_GE(f120, 0.8);
  EXPECT_GE(f60, 0.8);
}

}  // namespace
