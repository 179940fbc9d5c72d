// Benchmarks of multi-index hashing (index/mih.hpp) against the linear scan it must equal
// (MotionDatabase::knn), 160-bit signatures, k = 7, one thread, one query per iteration.
//
//   BM_MihKnn/<data>/n:<n>    MultiIndexHash::knn; counters: build_s (index build, seconds),
//                             index_B_per_seg (memory_bytes() / n), scan_ms (MotionDatabase::knn
//                             on 8 of the same queries, measured in the same run), speedup
//                             (scan_ms / MIH wall time per query), probes, candidates, scanned (fraction of
//                             queries the probe budget sent to the scan)
//   BM_ScanKnn/<data>/n:<n>   MotionDatabase::knn (the baseline)
//
// Data: "realistic" = copies of cluster centres, each with 1 to 4 random bits flipped. The
// centres are the real signatures of the database file DEEPSIG_BENCH_DB when it is set (a 5 x
// 32-bit database, e.g. `deepsig index` of the shared CMU and HDM05 corpus, docs/scale.md),
// else 4,096 random 160-bit signatures; "uniform" = uniform random signatures (the
// MIH worst case). Queries: 64 database signatures with 2 random bits flipped that are not
// themselves members. Every MIH answer is checked against the scan before timing.
// Sizes 10M (under 1 GB) and, with DEEPSIG_BENCH_LARGE=1, 100M (about 7 GB peak while the
// index is built). Select with --benchmark_filter, e.g. 'BM_.*/realistic/n:100000000'.
#include <deepsig/index/database.hpp>
#include <deepsig/index/mih.hpp>
#include <deepsig/math/random.hpp>

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace {

constexpr std::size_t kWords = 5;
constexpr std::size_t kQueries = 64;
constexpr std::size_t kCentres = 4096;
constexpr std::size_t kClip = std::size_t{1} << 20;

struct DataSet {
  std::string kind;
  std::size_t n = 0;
  std::unique_ptr<deepsig::MotionDatabase> db;
  std::unique_ptr<deepsig::MultiIndexHash> mih;
  std::vector<std::vector<std::uint32_t>> queries;
  double build_s = 0.0;
  double db_build_s = 0.0;
  double scan_ms = 0.0;
};

std::unique_ptr<DataSet>& slot() {
  static std::unique_ptr<DataSet> d;  // one data set at a time keeps the 100M runs under 8 GB
  return d;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

DataSet& data(const std::string& kind, std::size_t n) {
  std::unique_ptr<DataSet>& d = slot();
  if (d && d->kind == kind && d->n == n) return *d;
  d.reset();
  d = std::make_unique<DataSet>();
  d->kind = kind;
  d->n = n;
  deepsig::Rng rng(0xB17B17 + n);
  std::vector<std::uint32_t> centres(kCentres * kWords);
  for (auto& w : centres) w = static_cast<std::uint32_t>(rng.next_u64());
  if (const char* real = std::getenv("DEEPSIG_BENCH_DB"); real != nullptr && *real != '\0') {
    const deepsig::MotionDatabase source = deepsig::load_database(real);
    if (source.words_per_signature() != kWords || source.empty()) {
      std::fprintf(stderr, "bench_mih: %s is not a non-empty database of 160-bit signatures\n", real);
      std::abort();
    }
    centres.resize(source.size() * kWords);
    for (std::size_t i = 0; i < source.size(); ++i)
      source.signature_words(i, std::span<std::uint32_t>(centres.data() + i * kWords, kWords));
  }
  const std::size_t centre_count = centres.size() / kWords;
  const auto t_db = std::chrono::steady_clock::now();
  d->db = std::make_unique<deepsig::MotionDatabase>(5, 32, std::vector<std::string>{"a", "b", "c", "d", "e"});
  d->db->reserve(n, n / kClip + 1);
  std::vector<std::uint32_t> words;
  std::vector<deepsig::FrameRange> ranges;
  for (std::size_t done = 0; done < n;) {
    const std::size_t count = (std::min)(kClip, n - done);
    words.resize(count * kWords);
    ranges.assign(count, deepsig::FrameRange{0, 0});
    for (std::size_t i = 0; i < count; ++i) {
      std::uint32_t* s = &words[i * kWords];
      if (kind == "uniform") {
        for (std::size_t w = 0; w < kWords; ++w) s[w] = static_cast<std::uint32_t>(rng.next_u64());
        continue;
      }
      const std::size_t c = static_cast<std::size_t>(rng.next_u64() % centre_count);
      for (std::size_t w = 0; w < kWords; ++w) s[w] = centres[c * kWords + w];
      const std::size_t flips = 1 + static_cast<std::size_t>(rng.next_u64() % 4);
      for (std::size_t f = 0; f < flips; ++f) {
        const std::size_t bit = static_cast<std::size_t>(rng.next_u64() % 160);
        s[bit / 32] ^= std::uint32_t{1} << (bit % 32);
      }
    }
    d->db->add_clip({"clip" + std::to_string(done / kClip), 30.0, 1}, ranges, words);
    done += count;
  }
  d->db->shrink_to_fit();
  d->db_build_s = seconds_since(t_db);

  const auto t0 = std::chrono::steady_clock::now();
  d->mih = std::make_unique<deepsig::MultiIndexHash>(*d->db);
  d->build_s = seconds_since(t0);

  while (d->queries.size() < kQueries) {
    std::vector<std::uint32_t> q = d->db->signature_words(static_cast<std::size_t>(rng.next_u64() % n));
    for (int f = 0; f < 2; ++f) {
      const std::size_t bit = static_cast<std::size_t>(rng.next_u64() % 160);
      q[bit / 32] ^= std::uint32_t{1} << (bit % 32);
    }
    if (d->db->find_exact(q).empty()) d->queries.push_back(std::move(q));
  }
  // Check, and time the scan on the first 8 queries.
  const auto ts = std::chrono::steady_clock::now();
  std::vector<std::vector<deepsig::Neighbor>> expect;
  for (std::size_t i = 0; i < 8; ++i) expect.push_back(d->db->knn(d->queries[i], 7));
  d->scan_ms = seconds_since(ts) * 1000.0 / 8.0;
  for (std::size_t i = 0; i < 8; ++i) {
    if (d->mih->knn(d->queries[i], 7) != expect[i]) {
      std::fprintf(stderr, "bench_mih: MIH differs from the scan on query %zu\n", i);
      std::abort();
    }
  }
  std::fprintf(stderr, "bench_mih: %s n=%zu: database built in %.1f s, index in %.1f s, %.2f B/segment\n",
               kind.c_str(), n, d->db_build_s, d->build_s,
               static_cast<double>(d->mih->memory_bytes()) / static_cast<double>(n));
  return *d;
}

void BM_MihKnn(benchmark::State& state, std::string kind, std::size_t n) {
  DataSet& d = data(kind, n);
  std::size_t qi = 0;
  double probes = 0;
  double candidates = 0;
  double scanned = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    deepsig::MihQueryStats st;
    benchmark::DoNotOptimize(d.mih->knn(d.queries[qi % kQueries], 7, {}, &st));
    probes += static_cast<double>(st.probes);
    candidates += static_cast<double>(st.candidates);
    scanned += st.scanned ? 1.0 : 0.0;
    ++qi;
  }
  const double q = static_cast<double>(state.iterations());
  const double mih_ms = seconds_since(t0) * 1000.0 / q;
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["build_s"] = d.build_s;
  state.counters["index_B_per_seg"] = static_cast<double>(d.mih->memory_bytes()) / static_cast<double>(n);
  state.counters["scan_ms"] = d.scan_ms;
  state.counters["probes"] = probes / q;
  state.counters["candidates"] = candidates / q;
  state.counters["scanned"] = scanned / q;
  state.counters["speedup"] = d.scan_ms / mih_ms;
}

void BM_ScanKnn(benchmark::State& state, std::string kind, std::size_t n) {
  DataSet& d = data(kind, n);
  std::size_t qi = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(d.db->knn(d.queries[qi % kQueries], 7));
    ++qi;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

const bool kRegistered = [] {
  const char* large = std::getenv("DEEPSIG_BENCH_LARGE");
  std::vector<std::size_t> sizes = {10'000'000};
  if (large != nullptr && std::string(large) == "1") sizes.push_back(100'000'000);
  for (const std::size_t n : sizes) {
    for (const std::string kind : {"realistic", "uniform"}) {
      const std::string tail = "/" + kind + "/n:" + std::to_string(n);
      benchmark::RegisterBenchmark(("BM_MihKnn" + tail).c_str(), BM_MihKnn, kind, n)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(kind == "uniform" ? 16 : 256);
      benchmark::RegisterBenchmark(("BM_ScanKnn" + tail).c_str(), BM_ScanKnn, kind, n)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(n > 20'000'000 ? 8 : 32);
    }
  }
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
