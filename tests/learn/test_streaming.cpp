// Tests for training that streams (learn/row_source.hpp, issue 11): training from a RowSource
// gives the same bits as training from the matrix, whether the upper layers' inputs are cached
// or recomputed per batch; training asks the source for a mini-batch or a chunk at a time; and
// with the cache off the heap it uses does not grow with the number of rows (measured by
// counting this test binary's allocations: every test file is its own program).
#include <deepsig/learn/encoder.hpp>
#include <deepsig/learn/model.hpp>
#include <deepsig/learn/row_source.hpp>
#include <deepsig/learn/stack.hpp>
#include <deepsig/learn/standardize.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <new>
#include <string>
#include <vector>

#include "learn/golden_model_def.hpp"

// ---- heap accounting for this binary (glibc: malloc_usable_size) --------------------------
#if defined(__GLIBC__)
#include <malloc.h>
#define DEEPSIG_TEST_COUNTS_HEAP 1
#else
#define DEEPSIG_TEST_COUNTS_HEAP 0
#endif

namespace {
std::atomic<long long> g_live{0};
std::atomic<long long> g_peak{0};
}  // namespace

#if DEEPSIG_TEST_COUNTS_HEAP
namespace {
void note_alloc(void* p) {
  if (p == nullptr) return;
  const long long now = g_live.fetch_add(static_cast<long long>(malloc_usable_size(p))) +
                        static_cast<long long>(malloc_usable_size(p));
  long long peak = g_peak.load();
  while (now > peak && !g_peak.compare_exchange_weak(peak, now)) {
  }
}
void note_free(void* p) {
  if (p != nullptr) g_live.fetch_sub(static_cast<long long>(malloc_usable_size(p)));
}
void* counted(std::size_t n) {
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  note_alloc(p);
  return p;
}
void* counted_aligned(std::size_t n, std::align_val_t a) {
  const auto align = static_cast<std::size_t>(a);
  void* p = std::aligned_alloc(align, ((n == 0 ? 1 : n) + align - 1) / align * align);
  if (p == nullptr) throw std::bad_alloc();
  note_alloc(p);
  return p;
}
void release(void* p) noexcept {
  note_free(p);
  std::free(p);
}
}  // namespace

void* operator new(std::size_t n) { return counted(n); }
void* operator new[](std::size_t n) { return counted(n); }
void* operator new(std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void operator delete(void* p) noexcept { release(p); }
void operator delete[](void* p) noexcept { release(p); }
void operator delete(void* p, std::size_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t) noexcept { release(p); }
void operator delete(void* p, std::align_val_t) noexcept { release(p); }
void operator delete[](void* p, std::align_val_t) noexcept { release(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { release(p); }
#endif  // DEEPSIG_TEST_COUNTS_HEAP

namespace {

using deepsig::Matrix;
using deepsig::MatrixView;
using deepsig::RowSource;

// Rows computed from their index: nothing is stored, so any memory training uses is its own.
// Records the largest request, and how many rows were read in all.
class GeneratedRows final : public RowSource {
 public:
  GeneratedRows(std::size_t rows, std::size_t cols, std::uint64_t salt) : rows_(rows), cols_(cols), salt_(salt) {}
  [[nodiscard]] std::size_t rows() const noexcept override { return rows_; }
  [[nodiscard]] std::size_t cols() const noexcept override { return cols_; }
  void gather(std::span<const std::uint32_t> idx, MatrixView<float> out) override {
    largest_gather = (std::max)(largest_gather, idx.size());
    rows_read += idx.size();
    for (std::size_t i = 0; i < idx.size(); ++i) fill(idx[i], out.row(i));
  }
  void read(std::size_t first, MatrixView<float> out) override {
    largest_read = (std::max)(largest_read, out.rows());
    rows_read += out.rows();
    for (std::size_t i = 0; i < out.rows(); ++i) fill(first + i, out.row(i));
  }
  /// The same rows as a matrix.
  [[nodiscard]] Matrix<float> materialize() const {
    Matrix<float> m(rows_, cols_);
    for (std::size_t r = 0; r < rows_; ++r) fill(r, m.row(r));
    return m;
  }
  std::size_t largest_gather = 0, largest_read = 0, rows_read = 0;

 private:
  // Four classes of rows with a per-row wobble, in degrees-like units (not standardized).
  void fill(std::size_t r, std::span<float> row) const {
    const double cls = static_cast<double>((r * 2654435761u + salt_) % 4);
    for (std::size_t c = 0; c < row.size(); ++c) {
      const double wobble = std::sin(0.37 * static_cast<double>(r) + 1.3 * static_cast<double>(c + salt_));
      row[c] = static_cast<float>(20.0 * cls * static_cast<double>(c % 3 + 1) - 30.0 + 5.0 * wobble);
    }
  }
  std::size_t rows_, cols_;
  std::uint64_t salt_;
};

constexpr std::size_t kFrames = 12;

deepsig::Model tiny_model() {
  return deepsig::Model(deepsig::make_layout_spec<golden::TinyLayout>(),
                        deepsig::FeatureSpec{deepsig::FeatureKind::angles, kFrames}, {16, 8, 4});
}

deepsig::EncoderTrainOptions options(std::size_t cache_bytes) {
  deepsig::EncoderTrainOptions o;
  o.seed = 5;
  o.layers.gaussian.epochs = 3;
  o.layers.gaussian.batch_size = 40;
  o.layers.gaussian.learning_rate = 0.01f;
  o.layers.bernoulli.epochs = 2;
  o.layers.bernoulli.batch_size = 40;
  o.layers.layer_cache_bytes = cache_bytes;
  o.finetune.epochs = 2;
  o.finetune.batch_size = 30;
  return o;
}

constexpr std::size_t kAll = std::numeric_limits<std::size_t>::max();

TEST(StreamingTraining, AStackTrainsToTheSameBitsCachedStreamedOrFromASource) {
  // 537 rows: batches of 40 leave a short last batch, and the cache is computed in one
  // chunk while the streamed path propagates shuffled batches.
  GeneratedRows gen(537, 24, 1);
  const Matrix<float> m = gen.materialize();
  deepsig::StackTrainOptions opt = options(0).layers;
  auto train = [&](auto&& data, std::size_t cache) {
    deepsig::EncoderStack<deepsig::LayerSizes<16, 8, 4>> s(24);
    deepsig::Rng rng(9);
    opt.layer_cache_bytes = cache;
    EXPECT_FALSE(s.train(data, opt, rng).stopped);
    return s;
  };
  const auto reference = train(m.view(), kAll);
  EXPECT_TRUE(reference == train(m.view(), 0)) << "streamed upper layers changed the model";
  GeneratedRows again(537, 24, 1);
  EXPECT_TRUE(reference == train(again, 0)) << "training from a RowSource changed the model";
  // A budget that caches the 8-unit input but not the 16-unit one: a mixed chain.
  EXPECT_TRUE(reference == train(m.view(), 537 * 8 * sizeof(float))) << "a partly cached chain changed the model";
  // The model really trained (the comparison is not between untrained stacks).
  EXPECT_GT(reference.bottom().max_abs_weight(), 0.0);
  EXPECT_GT(reference.upper(2).max_abs_weight(), 0.0);
}

TEST(StreamingTraining, AModelTrainsToTheSameBytesFromSourcesAsFromMatrices) {
  const std::size_t n = 301;
  GeneratedRows arm(n, 2 * kFrames, 1), leg(n, kFrames, 2);
  const Matrix<float> ma = arm.materialize(), ml = leg.materialize();
  const std::vector<MatrixView<const float>> views{ma.view(), ml.view()};

  deepsig::Model from_matrices = tiny_model();
  auto o = options(kAll);
  o.threads = 2;  // channels in parallel, each from its own source
  o.layers.gaussian.epochs = o.layers.bernoulli.epochs = 15;  // long enough for codes to differ
  ASSERT_FALSE(from_matrices.train(views, o).stopped);
  const std::string reference = deepsig::serialize_model(from_matrices);

  deepsig::Model streamed = tiny_model();
  RowSource* sources[] = {&arm, &leg};
  auto so = o;
  so.layers.layer_cache_bytes = 0;
  ASSERT_FALSE(streamed.train(std::span<RowSource* const>(sources), so).stopped);
  EXPECT_TRUE(deepsig::serialize_model(streamed) == reference) << "the model file bytes differ";
  EXPECT_TRUE(streamed.standardizer(1) == from_matrices.standardizer(1));

  // Signatures too, and they are not all alike.
  std::vector<std::uint32_t> a(n * from_matrices.words_per_signature()), b(a.size());
  from_matrices.encode(views, a);
  streamed.encode(views, b);
  EXPECT_EQ(a, b);
  EXPECT_NE(std::count(a.begin(), a.end(), a[0]), static_cast<std::ptrdiff_t>(a.size()));
}

TEST(StreamingTraining, TheSourceIsReadABatchOrAChunkAtATime) {
  const std::size_t n = 5000;
  GeneratedRows arm(n, 2 * kFrames, 1), leg(n, kFrames, 2);
  deepsig::Model model = tiny_model();
  RowSource* sources[] = {&arm, &leg};
  ASSERT_FALSE(model.train(std::span<RowSource* const>(sources), options(0)).stopped);
  for (const GeneratedRows* g : {&arm, &leg}) {
    EXPECT_LE(g->largest_gather, 40u);  // the pre-training batch (fine-tuning's is 30)
    EXPECT_GT(g->largest_gather, 0u);
    const std::size_t chunk = (std::max)(deepsig::Standardizer::kFitChunk, deepsig::RbmStack::kCacheChunk);
    EXPECT_LE(g->largest_read, chunk);
    EXPECT_GT(g->largest_read, 0u);
    // Streamed: the Gaussian layer's 3 epochs, 2 epochs of each upper layer read through the
    // layers below, 2 fitting passes, fine-tuning (2 epochs plus 3 loss passes).
    EXPECT_EQ(g->rows_read, n * (3 + 2 + 2 + 2 + 2 + 3));
  }
}

TEST(StreamingTraining, TheCompileTimeEncoderTrainsFromSourcesToo) {
  using Tiny = deepsig::MultiChannelEncoder<golden::TinyLayout, kFrames, deepsig::LayerSizes<16, 8, 4>>;
  GeneratedRows arm(260, 2 * kFrames, 1), leg(260, kFrames, 2);
  const Matrix<float> ma = arm.materialize(), ml = leg.materialize();
  Tiny a, b;
  auto o = options(kAll);
  o.finetune.epochs = 0;
  o.threads = 2;
  ASSERT_FALSE(a.train({ma.view(), ml.view()}, o).stopped);
  o.layers.layer_cache_bytes = 0;
  ASSERT_FALSE(b.train(Tiny::ChannelSources{&arm, &leg}, o).stopped);
  EXPECT_TRUE(deepsig::serialize_model(a) == deepsig::serialize_model(b)) << "the model file bytes differ";
  EXPECT_GT(a.stack(0).upper(2).max_abs_weight(), 0.0);
  // One source object for two channels read from two threads is refused.
  Tiny c;
  GeneratedRows both(260, 2 * kFrames, 1);
  EXPECT_THROW((void)c.train(Tiny::ChannelSources{&both, &both}, o), deepsig::training_error);
}

// The heap a Model::train call needs on top of what was live before it.
long long training_heap(std::size_t n, std::size_t cache_bytes) {
  GeneratedRows arm(n, 2 * kFrames, 1), leg(n, kFrames, 2);
  deepsig::Model model = tiny_model();
  RowSource* sources[] = {&arm, &leg};
  auto o = options(cache_bytes);
  o.layers.gaussian.epochs = 1;
  o.layers.bernoulli.epochs = 1;
  o.finetune.epochs = 1;
  const long long before = g_live.load();
  g_peak.store(before);
  const bool stopped = model.train(std::span<RowSource* const>(sources), o).stopped;
  EXPECT_FALSE(stopped);
  return g_peak.load() - before;
}

TEST(StreamingTraining, WithTheCacheOffTrainingHeapDoesNotGrowWithTheRows) {
  if (!DEEPSIG_TEST_COUNTS_HEAP) GTEST_SKIP() << "heap counting needs glibc's malloc_usable_size";
  // One copy of the data would be n x 36 floats (144 bytes a row); the upper layers' inputs
  // n x 16 and n x 8 floats. What may grow with n is the shuffle order (4 bytes a row, in
  // pre-training and in fine-tuning).
  const std::size_t n = 60000;
  const long long small = training_heap(n, 0);
  const long long large = training_heap(2 * n, 0);
  const long long per_row_bound = 12;  // bytes per row allowed for index vectors
  EXPECT_LT(large - small, per_row_bound * static_cast<long long>(n)) << small << " -> " << large;
  EXPECT_LT(large, 1'000'000 + per_row_bound * static_cast<long long>(2 * n));
  // The same measurement sees a cache: with every layer cached the n x 16 input is on the heap.
  const long long cached = training_heap(2 * n, kAll);
  EXPECT_GT(cached, static_cast<long long>(2 * n * 16 * sizeof(float))) << cached;
  EXPECT_GT(cached - large, static_cast<long long>(2 * n * 16 * sizeof(float)) / 2);
}

TEST(StreamingTraining, ASourceThatThrowsLeavesTheModelAsItWas) {
  class Failing final : public RowSource {
   public:
    [[nodiscard]] std::size_t rows() const noexcept override { return 200; }
    [[nodiscard]] std::size_t cols() const noexcept override { return kFrames; }
    void gather(std::span<const std::uint32_t> idx, MatrixView<float> out) override {
      if (++calls > 3) throw deepsig::io_error("the feature file went away");
      for (std::size_t i = 0; i < idx.size(); ++i)
        for (float& x : out.row(i)) x = static_cast<float>(idx[i] % 7);
    }
    int calls = 0;
  };
  GeneratedRows arm(200, 2 * kFrames, 1);
  Failing leg;
  deepsig::Model model = tiny_model();
  const std::string before = deepsig::serialize_model(model);
  RowSource* sources[] = {&arm, &leg};
  EXPECT_THROW((void)model.train(std::span<RowSource* const>(sources), options(0)), deepsig::io_error);
  EXPECT_EQ(deepsig::serialize_model(model), before);
  EXPECT_FALSE(model.trained());
}

}  // namespace
