// Benchmark of one query end to end (paper section 4.2): a segment already in memory becomes
// its features (features/features.hpp), its signature (learn/model.hpp) and its k = 7 nearest
// segments in a database of 16,045 (index/database.hpp), one thread, one query per iteration.
//
//   BM_QueryEndToEnd/deepsig/n:16045   the library as the `deepsig query` command uses it
//                                      (inference weights kept packed by the Model)
//   BM_QueryEndToEnd/repack/n:16045    baseline in the same binary: the same query encoded
//                                      through RbmStack::top_probabilities, which packs every
//                                      layer's weights again on each call
//   BM_QueryStage/<stage>              the three stages alone (features, encode, knn)
//   BM_IndexCorpus/deepsig             with DEEPSIG_DATA set: read, segment (auto), featurize and
//                                      encode every AMC of $DEEPSIG_DATA/cmu/amc, once; the
//                                      baseline in the same run is reading the files alone
//
// The model has the paper's shape (CmuLayout, positions features, 50 frames, 200-128-64-32) with
// random weights (N(0, 0.05^2)): the cost does not depend on the values. Its standardizers are
// fitted on features of the sample clips so inputs are realistic. Signatures are random.
#include <deepsig/deepsig.hpp>

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace deepsig;

constexpr std::size_t kDatabase = 16045;

struct Fixture {
  Skeleton skeleton;
  Motion motion;
  FrameRange range{120, 239};
  Model model;
  MotionDatabase db{5, 32, {"left_arm", "right_arm", "left_leg", "right_leg", "torso"}};
  Fixture() {
    const fs::path sample = DEEPSIG_SAMPLE_DIR;
    skeleton = read_asf(sample / "cmu/asf/16.asf");
    motion = read_amc(sample / "cmu/amc/16_15.amc", skeleton);
    model = make_model<CmuLayout>(FeatureSpec{FeatureKind::positions, 50});
    // Standardizers from windows of the clip; random weights.
    FeatureExtractor fx(model.layout(), model.features(), skeleton);
    FeatureSet set(fx.input_sizes());
    fx.extract_all(motion, fixed_windows(motion.frames(), 120, 10), set);
    Rng rng(1);
    for (std::size_t c = 0; c < model.channels(); ++c) {
      Standardizer st;
      st.fit(set.view(c));
      RbmStack stack(model.input_size(c), std::span<const std::size_t>(model.layers()));
      stack.bottom().initialize(rng, 0.05f);
      for (std::size_t l = 1; l < stack.layer_count(); ++l) stack.upper(l).initialize(rng, 0.05f);
      model.set_channel(c, std::move(st), std::move(stack));
    }
    std::vector<std::uint32_t> words(kDatabase * 5);
    for (auto& w : words) w = static_cast<std::uint32_t>(rng.next_u64());
    std::vector<FrameRange> ranges(kDatabase, FrameRange{0, 0});
    db.add_clip(ClipInfo{"random", 120.0, 1}, ranges, words);
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

// Per-query scratch: feature buffers, the extractor, the encoder workspace.
struct Query {
  const Fixture& f = fixture();
  FeatureExtractor fx{f.model.layout(), f.model.features(), f.skeleton};
  std::vector<std::vector<float>> buffers;
  std::vector<std::span<float>> spans;
  std::vector<MatrixView<const float>> views;
  ModelWorkspace work;
  StackWorkspace stack_work;
  Matrix<float> standardized, top;
  std::vector<std::uint32_t> sig = std::vector<std::uint32_t>(5);
  Query() {
    for (std::size_t c = 0; c < f.model.channels(); ++c) buffers.emplace_back(f.model.input_size(c));
    for (auto& b : buffers) {
      spans.emplace_back(b);
      views.emplace_back(b.data(), 1, b.size(), b.size());
    }
  }
  void features() { fx.extract(f.motion, f.range, spans); }
  void encode() { f.model.encode(views, sig, work); }
  // The baseline encoder: the same mean-field pass through RbmStack::top_probabilities, which
  // packs W inside every product.
  void encode_repacking() {
    std::fill(sig.begin(), sig.end(), 0u);
    for (std::size_t c = 0; c < f.model.channels(); ++c) {
      const std::size_t n = f.model.input_size(c);
      if (standardized.cols() != n) standardized.resize(1, n);
      if (top.cols() != 32) top.resize(1, 32);
      f.model.standardizer(c).apply(views[c], standardized.view());
      f.model.stack(c).top_probabilities(standardized.view(), top.view(), stack_work);
      for (std::size_t j = 0; j < 32; ++j) sig[c] |= static_cast<std::uint32_t>(top(0, j) > 0.5f) << j;
    }
  }
  std::vector<Neighbor> knn() const { return f.db.knn(sig, 7); }
};

void BM_QueryEndToEnd_deepsig(benchmark::State& state) {
  Query q;
  for (auto _ : state) {
    q.features();
    q.encode();
    benchmark::DoNotOptimize(q.knn());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_QueryEndToEnd_deepsig)->Name("BM_QueryEndToEnd/deepsig/n:16045")->Unit(benchmark::kMicrosecond);

void BM_QueryEndToEnd_repack(benchmark::State& state) {
  Query q;
  for (auto _ : state) {
    q.features();
    q.encode_repacking();
    benchmark::DoNotOptimize(q.knn());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_QueryEndToEnd_repack)->Name("BM_QueryEndToEnd/repack/n:16045")->Unit(benchmark::kMicrosecond);

void BM_QueryStage_features(benchmark::State& state) {
  Query q;
  for (auto _ : state) {
    q.features();
    benchmark::DoNotOptimize(q.buffers[0].data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_QueryStage_features)->Name("BM_QueryStage/features")->Unit(benchmark::kMicrosecond);

void BM_QueryStage_encode(benchmark::State& state) {
  Query q;
  q.features();
  for (auto _ : state) {
    q.encode();
    benchmark::DoNotOptimize(q.sig.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_QueryStage_encode)->Name("BM_QueryStage/encode")->Unit(benchmark::kMicrosecond);

void BM_QueryStage_knn(benchmark::State& state) {
  Query q;
  q.features();
  q.encode();
  for (auto _ : state) benchmark::DoNotOptimize(q.knn());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_QueryStage_knn)->Name("BM_QueryStage/knn/n:16045")->Unit(benchmark::kMicrosecond);

// Indexing the shared CMU corpus: read + auto segments + features + encode, or read only.
void index_corpus(benchmark::State& state, bool full) {
  const char* data = std::getenv("DEEPSIG_DATA");
  if (data == nullptr) {
    state.SkipWithError("DEEPSIG_DATA is not set (the corpus benchmark needs $DEEPSIG_DATA/cmu/amc)");
    return;
  }
  const Model& model = fixture().model;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fs::path(data) / "cmu/amc"))
    if (e.path().extension() == ".amc") files.push_back(e.path());
  std::size_t segments = 0;
  for (auto _ : state) {
    segments = 0;
    std::map<fs::path, Skeleton> skeletons;
    for (const fs::path& f : files) {
      const auto asf = find_asf_for_amc(f);
      if (!asf) continue;  // subject 13 has no ASF in the corpus
      auto it = skeletons.find(*asf);
      if (it == skeletons.end()) it = skeletons.emplace(*asf, read_asf(*asf)).first;
      const Motion m = read_amc(f, it->second);
      if (!full) {
        benchmark::DoNotOptimize(m.values().data());
        continue;
      }
      FeatureExtractor fx(model.layout(), model.features(), it->second);
      const std::vector<FrameRange> cuts = auto_segments(m, velocity_weights(fx.bound()));
      FeatureSet set(fx.input_sizes());
      fx.extract_all(m, cuts, set);
      std::vector<std::uint32_t> sig(set.rows() * model.words_per_signature());
      const auto views = set.views();
      model.encode(views, sig);
      segments += set.rows();
    }
  }
  state.counters["files"] = static_cast<double>(files.size());
  state.counters["segments"] = static_cast<double>(segments);
}

void BM_IndexCorpus_deepsig(benchmark::State& state) { index_corpus(state, true); }
void BM_IndexCorpus_read(benchmark::State& state) { index_corpus(state, false); }
BENCHMARK(BM_IndexCorpus_deepsig)->Name("BM_IndexCorpus/deepsig")->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_IndexCorpus_read)->Name("BM_IndexCorpus/read_only")->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
