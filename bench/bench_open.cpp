// Benchmark of opening a database file (index/database.hpp, format version 2): the memory-mapped
// open (map_database) against the full load (load_database) in the same run, and the first
// query after a mapped open.
//
//   BM_OpenMapped/n:N               map_database: header, clip table and section bounds only
//   BM_OpenLoad/n:N                 baseline: load_database reads and checks the whole file
//   BM_MappedOpenFirstKnn/n:N       map_database, then one k = 7 query (scans every signature)
//   BM_MappedOpenFirstExact/n:N     map_database, then one find_exact (touches O(log n) pages)
//   BM_LoadedKnn/n:N                baseline: the same k = 7 query on the loaded database
//
// Sizes: 100,000 segments by default, so a normal run stays short. DEEPSIG_BENCH_LARGE=1 adds
// 10,000,000 segments; DEEPSIG_BENCH_LARGE=<count> (a number > 1) adds that many instead (e.g.
// 100000000: a 3.2 GB file, about 7 GB of memory and a few minutes to generate). The files are
// made once, with random 160-bit signatures in clips of 1000 segments, in $TMPDIR (or /tmp) as
// deepsig-bench-open-<N>.dsdb, and reused by later runs.
//
// The page cache: every iteration here finds the file in the page cache after the first (warm).
// With DEEPSIG_BENCH_DROP_CACHES=1 each iteration of the mapped benchmarks first writes 3 to
// /proc/sys/vm/drop_caches (needs root; outside the timed region), so the first query pays for
// reading the pages it touches from the disk (cold).
#include <deepsig/index/database.hpp>
#include <deepsig/math/random.hpp>

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace deepsig;

fs::path bench_file(std::size_t n) {
  const char* dir = std::getenv("TMPDIR");
  return fs::path(dir != nullptr && *dir != '\0' ? dir : "/tmp") / ("deepsig-bench-open-" + std::to_string(n) + ".dsdb");
}

// The file of n segments (made on first use).
const fs::path& file_of(std::size_t n) {
  static std::map<std::size_t, fs::path> files;
  auto it = files.find(n);
  if (it != files.end()) return it->second;
  const fs::path path = bench_file(n);
  bool ok = false;
  try {
    ok = fs::exists(path) && map_database(path).size() == n;
  } catch (const error&) {
    ok = false;
  }
  if (!ok) {
    std::fprintf(stderr, "bench_open: writing %zu segments to %s\n", n, path.string().c_str());
    MotionDatabase db(5, 32, {"left_arm", "right_arm", "left_leg", "right_leg", "torso"});
    constexpr std::size_t kPerClip = 1000;
    db.reserve(n, n / kPerClip + 1);
    Rng rng(n);
    std::vector<std::uint32_t> words;
    std::vector<FrameRange> ranges;
    for (std::size_t done = 0; done < n;) {
      const std::size_t count = (std::min)(kPerClip, n - done);
      words.resize(count * 5);
      for (auto& w : words) w = static_cast<std::uint32_t>(rng.next_u64());
      ranges.resize(count);
      for (std::size_t j = 0; j < count; ++j) ranges[j] = {static_cast<std::uint32_t>(j), static_cast<std::uint32_t>(j + 119)};
      db.add_clip({"subject/clip_" + std::to_string(done / kPerClip) + ".amc", 120.0,
                   static_cast<std::uint32_t>(count + 120)},
                  ranges, words);
      done += count;
    }
    save_database(db, path);
  }
  return files.emplace(n, path).first->second;
}

void drop_caches_if_asked(benchmark::State& state) {
  static const bool asked = [] {
    const char* v = std::getenv("DEEPSIG_BENCH_DROP_CACHES");
    return v != nullptr && std::string(v) == "1";
  }();
  if (!asked) return;
  state.PauseTiming();
  std::FILE* f = std::fopen("/proc/sys/vm/drop_caches", "w");
  if (f == nullptr || std::fputs("3", f) < 0 || std::fclose(f) != 0) {
    state.SkipWithError("cannot write /proc/sys/vm/drop_caches (not root?)");
  }
  state.ResumeTiming();
}

std::vector<std::uint32_t> query_words() { return {0x12345678u, 0x9abcdef0u, 0x0f0f0f0fu, 0xf0f0f0f0u, 0x5a5a5a5au}; }

void BM_OpenMapped(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const fs::path& path = file_of(n);
  for (auto _ : state) {
    drop_caches_if_asked(state);
    const MotionDatabase db = map_database(path);
    benchmark::DoNotOptimize(db.size());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
  state.counters["file_MB"] = static_cast<double>(fs::file_size(path)) / 1e6;
}

void BM_OpenLoad(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const fs::path& path = file_of(n);
  for (auto _ : state) {
    const MotionDatabase db = load_database(path);
    benchmark::DoNotOptimize(db.size());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(fs::file_size(path)));
}

void BM_MappedOpenFirstKnn(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const fs::path& path = file_of(n);
  const std::vector<std::uint32_t> q = query_words();
  for (auto _ : state) {
    drop_caches_if_asked(state);
    const MotionDatabase db = map_database(path);
    benchmark::DoNotOptimize(db.knn(q, 7));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}

void BM_MappedOpenFirstExact(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const fs::path& path = file_of(n);
  const std::vector<std::uint32_t> q = query_words();
  for (auto _ : state) {
    drop_caches_if_asked(state);
    const MotionDatabase db = map_database(path);
    benchmark::DoNotOptimize(db.find_exact(q));
  }
}

void BM_LoadedKnn(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const MotionDatabase db = load_database(file_of(n));
  const std::vector<std::uint32_t> q = query_words();
  for (auto _ : state) benchmark::DoNotOptimize(db.knn(q, 7));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}

std::vector<std::int64_t> sizes() {
  std::vector<std::int64_t> out{100000};
  if (const char* v = std::getenv("DEEPSIG_BENCH_LARGE"); v != nullptr && *v != '\0' && std::string(v) != "0") {
    const long long asked = std::atoll(v);
    out.push_back(asked > 1 ? asked : 10000000);
  }
  return out;
}

void register_all() {
  for (const std::int64_t n : sizes()) {
    const bool large = n > 1000000;
    auto* open = benchmark::RegisterBenchmark("BM_OpenMapped", BM_OpenMapped)->ArgName("n")->Arg(n)->Unit(benchmark::kMicrosecond);
    auto* load = benchmark::RegisterBenchmark("BM_OpenLoad", BM_OpenLoad)->ArgName("n")->Arg(n)->Unit(benchmark::kMillisecond);
    auto* first = benchmark::RegisterBenchmark("BM_MappedOpenFirstKnn", BM_MappedOpenFirstKnn)->ArgName("n")->Arg(n)->Unit(benchmark::kMillisecond);
    auto* exact = benchmark::RegisterBenchmark("BM_MappedOpenFirstExact", BM_MappedOpenFirstExact)->ArgName("n")->Arg(n)->Unit(benchmark::kMicrosecond);
    auto* knn = benchmark::RegisterBenchmark("BM_LoadedKnn", BM_LoadedKnn)->ArgName("n")->Arg(n)->Unit(benchmark::kMillisecond);
    if (large) {
      // A few iterations are enough at these sizes (one full load is seconds; at 100M, a
      // minute or more and about 7 GB: once).
      load->Iterations(n >= 50000000 ? 1 : 3);
      first->Iterations(5);
      knn->Iterations(5);
      (void)open;
      (void)exact;
    }
  }
}

const bool registered = (register_all(), true);

}  // namespace

BENCHMARK_MAIN();
