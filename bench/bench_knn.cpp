// Benchmarks of exact Hamming k-NN over 160-bit signatures (index/database.hpp).
//
//   BM_Knn/<method>/<data>/n:<n>/k:<k>       one query per iteration (SetItemsProcessed = queries)
//   BM_KnnBatch/<method>/<data>/n:<n>/k:<k>  100 queries per iteration, one thread
//
// Methods: "deepsig" (MotionDatabase::knn / knn_batch: blocked scan with a running bound),
// "plain" (the baseline in this binary: a scalar std::popcount loop over Signature160 and
// std::partial_sort), and "faiss" (faiss::IndexBinaryFlat, d = 160, OpenMP limited to one thread)
// when the build found FAISS (DEEPSIG_HAVE_FAISS). Data: "random" (uniform random signatures) and
// "realistic" (copies of a base set with 1 to 3 random bits flipped, so there are many near
// neighbours; the base set is 16,045 random signatures, or the signatures of the .dsdb file named
// by the environment variable DEEPSIG_BENCH_DB). Sizes 16,045 (the paper's database), 1M and 10M;
// the largest needs about 1 GB of memory. Every method is checked against "plain" on a few
// queries before it is timed.
#include <deepsig/index/database.hpp>
#include <deepsig/math/random.hpp>

#include <benchmark/benchmark.h>

#include "bench_kernel_set.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#if defined(DEEPSIG_HAVE_FAISS)
#include <faiss/IndexBinaryFlat.h>
#include <omp.h>
#endif

#if defined(DEEPSIG_HAVE_FAISS)
using FaissIdx = faiss::IndexBinary::idx_t;
#endif

namespace {

constexpr std::size_t kWords = 5;
constexpr std::size_t kQueries = 128;
using Sig = deepsig::Signature160;

struct DataSet {
  std::string kind;
  std::size_t n = 0;
  std::vector<std::uint32_t> words;    // n x 5, segment after segment
  std::vector<std::uint32_t> queries;  // kQueries x 5
  std::unique_ptr<deepsig::MotionDatabase> db;
  std::vector<Sig> plain;
#if defined(DEEPSIG_HAVE_FAISS)
  std::unique_ptr<faiss::IndexBinaryFlat> faiss;
#endif
};

Sig to_sig(const std::uint32_t* w) {
  std::array<std::uint64_t, 3> x{};
  for (std::size_t i = 0; i < kWords; ++i) x[i / 2] |= static_cast<std::uint64_t>(w[i]) << (32 * (i % 2));
  return Sig::from_words(x);
}

std::vector<std::uint32_t> base_set(deepsig::Rng& rng) {
  if (const char* path = std::getenv("DEEPSIG_BENCH_DB"); path != nullptr && *path != '\0') {
    const deepsig::MotionDatabase db = deepsig::load_database(path);
    if (db.words_per_signature() != kWords) {
      std::fprintf(stderr, "DEEPSIG_BENCH_DB: %s has %zu-word signatures, this benchmark needs 5\n", path,
                   db.words_per_signature());
      std::exit(2);
    }
    std::vector<std::uint32_t> out;
    for (std::size_t s = 0; s < db.size(); ++s) {
      const auto w = db.signature_words(s);
      out.insert(out.end(), w.begin(), w.end());
    }
    if (!out.empty()) return out;
  }
  std::vector<std::uint32_t> out(16045 * kWords);
  for (auto& w : out) w = static_cast<std::uint32_t>(rng.next_u64());
  return out;
}

// One data set at a time (the 10M one is large): built on first use, replaced by the next.
DataSet& data(const std::string& kind, std::size_t n) {
  static std::unique_ptr<DataSet> current;
  if (current && current->kind == kind && current->n == n) return *current;
  current.reset();
  auto d = std::make_unique<DataSet>();
  d->kind = kind;
  d->n = n;
  deepsig::Rng rng(20151);
  d->words.resize(n * kWords);
  if (kind == "random") {
    for (auto& w : d->words) w = static_cast<std::uint32_t>(rng.next_u64());
    d->queries.resize(kQueries * kWords);
    for (auto& w : d->queries) w = static_cast<std::uint32_t>(rng.next_u64());
  } else {
    const std::vector<std::uint32_t> base = base_set(rng);
    const std::size_t nb = base.size() / kWords;
    const auto flipped = [&](std::uint32_t* out) {
      const std::size_t src = rng.below(nb);
      std::copy_n(base.begin() + static_cast<std::ptrdiff_t>(src * kWords), kWords, out);
      for (std::uint64_t f = 1 + rng.below(3); f > 0; --f) {
        const std::uint64_t bit = rng.below(160);
        out[bit / 32] ^= std::uint32_t{1} << (bit % 32);
      }
    };
    for (std::size_t s = 0; s < n; ++s) flipped(d->words.data() + s * kWords);
    d->queries.resize(kQueries * kWords);
    for (std::size_t q = 0; q < kQueries; ++q) flipped(d->queries.data() + q * kWords);
  }
  d->db = std::make_unique<deepsig::MotionDatabase>(5, 32, std::vector<std::string>{"la", "ra", "ll", "rl", "t"});
  std::vector<deepsig::FrameRange> ranges(n);
  for (std::size_t s = 0; s < n; ++s) ranges[s] = {static_cast<std::uint32_t>(s), static_cast<std::uint32_t>(s)};
  d->db->add_clip({"bench", 120.0, static_cast<std::uint32_t>(n)}, ranges, d->words);
  d->db->shrink_to_fit();
  d->plain.resize(n);
  for (std::size_t s = 0; s < n; ++s) d->plain[s] = to_sig(d->words.data() + s * kWords);
#if defined(DEEPSIG_HAVE_FAISS)
  omp_set_num_threads(1);
  d->faiss = std::make_unique<faiss::IndexBinaryFlat>(160);
  // uint32 words little-endian are exactly the 20 code bytes.
  d->faiss->add(static_cast<FaissIdx>(n), reinterpret_cast<const std::uint8_t*>(d->words.data()));
#endif
  current = std::move(d);
  return *current;
}

// The baseline: scalar popcount over every signature, then std::partial_sort.
std::vector<deepsig::Neighbor> plain_knn(const std::vector<Sig>& sigs, const Sig& q, std::size_t k,
                                         std::vector<std::pair<std::uint32_t, std::uint32_t>>& scratch) {
  scratch.resize(sigs.size());
  for (std::size_t i = 0; i < sigs.size(); ++i) {
    scratch[i] = {static_cast<std::uint32_t>(deepsig::hamming(sigs[i], q)), static_cast<std::uint32_t>(i)};
  }
  const std::size_t kk = (std::min)(k, scratch.size());
  std::partial_sort(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(kk), scratch.end());
  std::vector<deepsig::Neighbor> out(kk);
  for (std::size_t i = 0; i < kk; ++i) out[i] = {scratch[i].second, static_cast<double>(scratch[i].first)};
  return out;
}

// "deepsig" runs with the kernel set chosen at run time; "deepsig-baseline", "deepsig-avx2"
// and "deepsig-avx512" cap it (the database scan is compiled per kernel set; the AVX-512 copy
// uses VPOPCNTDQ where the CPU has it), so one default-flags binary compares them.
bool is_deepsig(const std::string& method) { return method.rfind("deepsig", 0) == 0; }
std::optional<std::int64_t> method_set(const std::string& method) {
  for (std::int64_t s = 0; s < 3; ++s)
    if (method == std::string("deepsig-") + deepsig::kernel_set_name(static_cast<deepsig::KernelSet>(s))) return s;
  return std::nullopt;
}

void check(bool ok, const char* what, benchmark::State& state) {
  if (!ok) state.SkipWithError(what);
}

void run_single(benchmark::State& state, const std::string& method, const std::string& kind, std::size_t n,
                std::size_t k) {
  std::optional<BenchKernelSet> cap;
  if (const auto s = method_set(method)) cap.emplace(state, *s);
  DataSet& d = data(kind, n);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> scratch;
  const auto query = [&](std::size_t i) { return std::span<const std::uint32_t>(d.queries).subspan(i * kWords, kWords); };
  // Correctness first: every method must return the baseline's distances.
  for (std::size_t i = 0; i < 3; ++i) {
    const auto ref = plain_knn(d.plain, to_sig(query(i).data()), k, scratch);
    if (is_deepsig(method)) {
      check(d.db->knn(query(i), k) == ref, "deepsig differs from the baseline", state);
    }
#if defined(DEEPSIG_HAVE_FAISS)
    if (method == "faiss") {
      std::vector<std::int32_t> dist(k);
      std::vector<FaissIdx> ids(k);
      d.faiss->search(1, reinterpret_cast<const std::uint8_t*>(query(i).data()), static_cast<FaissIdx>(k),
                      dist.data(), ids.data());
      for (std::size_t j = 0; j < k; ++j) check(dist[j] == static_cast<std::int32_t>(ref[j].distance), "faiss distances differ", state);
    }
#endif
  }
  std::size_t i = 0;
#if defined(DEEPSIG_HAVE_FAISS)
  std::vector<std::int32_t> fd(k);
  std::vector<FaissIdx> fi(k);
#endif
  for (auto _ : state) {
    const auto q = query(i++ % kQueries);
    if (is_deepsig(method)) {
      benchmark::DoNotOptimize(d.db->knn(q, k));
    } else if (method == "plain") {
      benchmark::DoNotOptimize(plain_knn(d.plain, to_sig(q.data()), k, scratch));
    } else {
#if defined(DEEPSIG_HAVE_FAISS)
      d.faiss->search(1, reinterpret_cast<const std::uint8_t*>(q.data()), static_cast<FaissIdx>(k), fd.data(),
                      fi.data());
      benchmark::DoNotOptimize(fd.data());
#endif
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void run_batch(benchmark::State& state, const std::string& method, const std::string& kind, std::size_t n,
               std::size_t k) {
  std::optional<BenchKernelSet> cap;
  if (const auto s = method_set(method)) cap.emplace(state, *s);
  constexpr std::size_t kBatch = 100;
  DataSet& d = data(kind, n);
  const std::span<const std::uint32_t> batch = std::span<const std::uint32_t>(d.queries).first(kBatch * kWords);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> scratch;
  {
    const auto r = d.db->knn_batch(batch, k, {}, 1);
    for (std::size_t i = 0; i < 4; ++i) {
      check(r[i] == plain_knn(d.plain, to_sig(batch.data() + i * kWords), k, scratch), "batch differs", state);
    }
  }
#if defined(DEEPSIG_HAVE_FAISS)
  std::vector<std::int32_t> fd(kBatch * k);
  std::vector<FaissIdx> fi(kBatch * k);
#endif
  for (auto _ : state) {
    if (is_deepsig(method)) {
      benchmark::DoNotOptimize(d.db->knn_batch(batch, k, {}, 1));
    } else if (method == "plain") {
      for (std::size_t i = 0; i < kBatch; ++i) {
        benchmark::DoNotOptimize(plain_knn(d.plain, to_sig(batch.data() + i * kWords), k, scratch));
      }
    } else {
#if defined(DEEPSIG_HAVE_FAISS)
      d.faiss->search(static_cast<FaissIdx>(kBatch), reinterpret_cast<const std::uint8_t*>(batch.data()),
                      static_cast<FaissIdx>(k), fd.data(), fi.data());
      benchmark::DoNotOptimize(fd.data());
#endif
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kBatch));
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> methods{"deepsig", "plain"};
  for (const deepsig::KernelSet s : {deepsig::KernelSet::baseline, deepsig::KernelSet::avx2, deepsig::KernelSet::avx512})
    if (deepsig::kernel_set_supported(s)) methods.push_back(std::string("deepsig-") + deepsig::kernel_set_name(s));
#if defined(DEEPSIG_HAVE_FAISS)
  methods.push_back("faiss");
#else
  std::fprintf(stderr, "bench_knn: built without FAISS; comparing with the plain loop only\n");
#endif
  // DEEPSIG_BENCH_MAX_N limits the sizes (e.g. 1000000 to skip the 10M runs).
  std::size_t max_n = 10000000;
  if (const char* m = std::getenv("DEEPSIG_BENCH_MAX_N"); m != nullptr) max_n = std::strtoull(m, nullptr, 10);
  for (const std::size_t n : {std::size_t{16045}, std::size_t{1000000}, std::size_t{10000000}}) {
    if (n > max_n) continue;
    for (const std::string kind : {"random", "realistic"}) {
      for (const std::size_t k : {std::size_t{7}, std::size_t{100}}) {
        for (const std::string& m : methods) {
          if (n == 10000000 && m == "plain" && k == 100) continue;  // slow and adds nothing
          const std::string name =
              "BM_Knn/" + m + "/" + kind + "/n:" + std::to_string(n) + "/k:" + std::to_string(k);
          auto* b = benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& s) { run_single(s, m, kind, n, k); });
          b->Unit(benchmark::kMicrosecond)->UseRealTime();
          if (n >= 10000000) b->Iterations(10);
        }
      }
      if (n <= 1000000) {
        for (const std::string& m : methods) {
          const std::string name = "BM_KnnBatch/" + m + "/" + kind + "/n:" + std::to_string(n) + "/k:7";
          auto* b = benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& s) { run_batch(s, m, kind, n, 7); });
          b->Unit(benchmark::kMillisecond)->UseRealTime();
          if (n >= 1000000) b->Iterations(3);
        }
      }
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
