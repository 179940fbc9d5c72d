// Benchmarks of DTW (align/dtw.hpp, align/dtw_bounds.hpp), baselines in the same binary:
//
//   BM_DtwCells/deepsig      dtw_frames on two 50-frame segments of 37 DOFs (CmuLayout's
//                            channel DOFs), no band: counter cells_per_second
//   BM_DtwCells/plain        baseline: the textbook full-matrix DTW (an (n+1) x (m+1) table of
//                            doubles, the frame distance computed in the cell loop)
//   BM_DtwKnn/cascade        k = 7 nearest segments under DTW of every 50-frame window of the
//                            sample clips (windows every 25 frames, 37 DOFs in degrees, each
//                            window against the windows of the other clips, a DtwFrameIndex per
//                            clip left out), with LB_Kim -> LB_Keogh (both envelopes) ->
//                            DTW abandoned on the cumulative bound; counters: pruning rate and
//                            the share of candidates each stage settled
//   BM_DtwKnn/full           baseline: the same search computing every DTW to the end
//   BM_DtwKnn/*/band:5       the same with a Sakoe-Chiba band of 5 frames (10% of 50)
//
// The segments are real motion: the CMU clips shipped in data/cmu (see data/README.md).
#include <deepsig/align/dtw.hpp>
#include <deepsig/align/dtw_bounds.hpp>
#include <deepsig/io/amc.hpp>
#include <deepsig/io/asf.hpp>
#include <deepsig/motion/cmu_layout.hpp>
#include <deepsig/motion/layout.hpp>

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace deepsig;

constexpr std::size_t kFrames = 50;
constexpr std::size_t kDims = kChannelDofCount<CmuLayout>;  // 37

struct Segments {
  std::vector<std::vector<float>> frames;  // kFrames x kDims each
  std::vector<std::size_t> clip;           // clip index of each segment
};

// Every 50-frame window (step 25) of every sample clip, as the layout's 37 channel DOFs.
const Segments& segments() {
  static const Segments s = [] {
    Segments out;
    const fs::path sample = DEEPSIG_SAMPLE_DIR;
    std::map<std::string, Skeleton> skeletons;
    std::size_t clip = 0;
    for (const auto& entry : fs::directory_iterator(sample / "cmu/amc")) {
      if (entry.path().extension() != ".amc") continue;
      const std::string subject = entry.path().stem().string().substr(0, 2);
      auto it = skeletons.find(subject);
      if (it == skeletons.end()) it = skeletons.emplace(subject, read_asf(sample / "cmu/asf" / (subject + ".asf"))).first;
      const Motion m = read_amc(entry.path(), it->second);
      const LayoutMap<CmuLayout> map(it->second);
      std::vector<double> channel(kMaxChannelSize<CmuLayout>);
      for (std::size_t start = 0; start + kFrames <= m.frames(); start += kFrames / 2) {
        std::vector<float> seg;
        seg.reserve(kFrames * kDims);
        for (std::size_t f = start; f < start + kFrames; ++f) {
          for (std::size_t c = 0; c < kChannelCount<CmuLayout>; ++c) {
            const std::span<double> dst(channel.data(), channel_size<CmuLayout>(c));
            map.channel_values(m.frame(f), c, dst);
            for (const double v : dst) seg.push_back(static_cast<float>(v));
          }
        }
        out.frames.push_back(std::move(seg));
        out.clip.push_back(clip);
      }
      ++clip;
    }
    return out;
  }();
  return s;
}

// The textbook DTW: full table with a border of +inf, distance computed per cell.
double plain_dtw(const float* a, std::size_t n, const float* b, std::size_t m, std::size_t dims) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> d((n + 1) * (m + 1), inf);
  d[0] = 0.0;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      double s = 0.0;
      for (std::size_t k = 0; k < dims; ++k) {
        const double x = static_cast<double>(a[(i - 1) * dims + k]) - b[(j - 1) * dims + k];
        s += x * x;
      }
      const double best = std::min({d[(i - 1) * (m + 1) + j], d[i * (m + 1) + j - 1], d[(i - 1) * (m + 1) + j - 1]});
      d[i * (m + 1) + j] = std::sqrt(s) + best;
    }
  }
  return d[n * (m + 1) + m];
}

void BM_DtwCells(benchmark::State& state, bool plain) {
  const Segments& s = segments();
  const std::vector<float>& a = s.frames.front();
  const std::vector<float>& b = s.frames[s.frames.size() / 2];
  for (auto _ : state) {
    const double c = plain ? plain_dtw(a.data(), kFrames, b.data(), kFrames, kDims)
                           : dtw_frames(a.data(), kFrames, b.data(), kFrames, kDims).cost;
    benchmark::DoNotOptimize(c);
  }
  state.counters["cells_per_second"] =
      benchmark::Counter(static_cast<double>(kFrames * kFrames), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK_CAPTURE(BM_DtwCells, deepsig, false);
BENCHMARK_CAPTURE(BM_DtwCells, plain, true);

// One iteration: every segment queries the segments of the other clips (k = 7), through a
// DtwFrameIndex per clip left out (built before the timing; its build cost is reported).
void BM_DtwKnn(benchmark::State& state, bool cascade) {
  const Segments& s = segments();
  const std::optional<std::size_t> band =
      state.range(0) > 0 ? std::optional<std::size_t>(static_cast<std::size_t>(state.range(0))) : std::nullopt;
  const std::size_t clips = s.clip.back() + 1;
  std::vector<std::vector<FrameSequence>> others(clips);
  std::vector<std::vector<std::size_t>> ids(clips);
  for (std::size_t q = 0; q < clips; ++q)
    for (std::size_t c = 0; c < s.frames.size(); ++c)
      if (s.clip[c] != q) others[q].push_back({s.frames[c].data(), kFrames});
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<DtwFrameIndex> index;
  for (std::size_t q = 0; q < clips; ++q) index.emplace_back(others[q], kDims, kFrames, band);
  const double build = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  DtwSearchStats total;
  std::size_t queries = 0;
  for (auto _ : state) {
    total = {};
    queries = 0;
    for (std::size_t q = 0; q < s.frames.size(); ++q) {
      DtwSearchStats st;
      benchmark::DoNotOptimize(index[s.clip[q]].knn({s.frames[q].data(), kFrames}, 7, &st, cascade));
      total.candidates += st.candidates;
      total.pruned_kim += st.pruned_kim;
      total.pruned_keogh_query += st.pruned_keogh_query;
      total.pruned_keogh_candidate += st.pruned_keogh_candidate;
      total.abandoned += st.abandoned;
      total.full += st.full;
      ++queries;
    }
  }
  const auto frac = [&](std::size_t x) { return static_cast<double>(x) / static_cast<double>(total.candidates); };
  state.counters["segments"] = static_cast<double>(s.frames.size());
  state.counters["index_build_ms"] = 1e3 * build;
  state.counters["queries_per_second"] =
      benchmark::Counter(static_cast<double>(queries), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["pruning_rate"] = total.pruning_rate();
  state.counters["kim"] = frac(total.pruned_kim);
  state.counters["keogh_q"] = frac(total.pruned_keogh_query);
  state.counters["keogh_c"] = frac(total.pruned_keogh_candidate);
  state.counters["abandoned"] = frac(total.abandoned);
}
BENCHMARK_CAPTURE(BM_DtwKnn, cascade, true)->ArgName("band")->Arg(0)->Arg(5)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DtwKnn, full, false)->ArgName("band")->Arg(0)->Arg(5)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
