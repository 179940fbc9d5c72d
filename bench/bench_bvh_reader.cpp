// Benchmark: parse_bvh on a real CMU file against a naive std::istringstream reader that
// produces the same values, both in this binary so the ratio comes from one run.
//
// The file is $DEEPSIG_DATA/cmu/bvh/01_01.bvh, else DEEPSIG_SAMPLE_DIR/cmu/bvh/01_01.bvh
// (2 MB, 2752 frames x 96 channels). It is read into memory once; the timings cover parsing
// only. Bytes processed are the file's bytes, so the MB/s columns compare directly.
#include <deepsig/io/bvh.hpp>

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

std::string g_text;  // the file, loaded once by main

fs::path find_file(std::string& tried) {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("DEEPSIG_DATA"); env != nullptr && *env != '\0') {
    candidates.push_back(fs::path(env) / "cmu" / "bvh" / "01_01.bvh");
  }
  candidates.push_back(fs::path(DEEPSIG_SAMPLE_DIR) / "cmu" / "bvh" / "01_01.bvh");
  for (const fs::path& p : candidates) {
    if (fs::is_regular_file(p)) return p;
    tried += ' ';  // (not " " + p.string(): GCC 12 warns falsely, -Wrestrict)
    tried += p.string();
  }
  return {};
}

// The baseline: what one writes in an afternoon. Tokens with >>, CHANNELS counts summed,
// then Frames x channels doubles with >>. No validation beyond stream failure.
struct NaiveResult {
  std::size_t channels = 0;
  std::size_t frames = 0;
  double frame_time = 0.0;
  std::vector<double> values;
};

NaiveResult naive_read(const std::string& text) {
  std::istringstream in(text);
  NaiveResult r;
  std::string tok;
  while (in >> tok) {
    if (tok == "CHANNELS") {
      std::size_t n = 0;
      in >> n;
      r.channels += n;
    } else if (tok == "Frames:") {
      in >> r.frames;
    } else if (tok == "Time:") {
      in >> r.frame_time;
      break;
    }
  }
  r.values.resize(r.frames * r.channels);
  for (double& v : r.values) in >> v;
  if (!in && !in.eof()) r.values.clear();
  return r;
}

void BM_parse_bvh(benchmark::State& state) {
  for (auto _ : state) {
    deepsig::Clip clip = deepsig::parse_bvh(g_text, "01_01.bvh");
    benchmark::DoNotOptimize(clip.motion.values().data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(g_text.size()));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 2752 * 96);
}

void BM_naive_istringstream(benchmark::State& state) {
  for (auto _ : state) {
    NaiveResult r = naive_read(g_text);
    benchmark::DoNotOptimize(r.values.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(g_text.size()));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 2752 * 96);
}

// Not the reader, but the other half of a round trip: bytes processed are the bytes written.
void BM_write_bvh(benchmark::State& state) {
  const deepsig::Clip clip = deepsig::parse_bvh(g_text, "01_01.bvh");
  std::size_t bytes = 0;
  for (auto _ : state) {
    std::string out = deepsig::write_bvh(clip.skeleton, clip.motion);
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(bytes));
}

}  // namespace

int main(int argc, char** argv) {
  std::string tried;
  const fs::path path = find_file(tried);
  if (path.empty()) {
    std::printf("bench_bvh_reader: skipped: no 01_01.bvh (set DEEPSIG_DATA; tried:%s)\n", tried.c_str());
    return 0;
  }
  g_text = deepsig::read_file(path);
  std::printf("bench_bvh_reader: %s, %zu bytes\n", path.string().c_str(), g_text.size());

  // Both readers must produce the same values, or the comparison means nothing.
  const deepsig::Clip clip = deepsig::parse_bvh(g_text, path.string());
  const NaiveResult naive = naive_read(g_text);
  const auto values = clip.motion.values();
  bool same = naive.values.size() == values.size() && naive.frame_time == clip.motion.frame_time();
  for (std::size_t i = 0; same && i < values.size(); ++i) same = naive.values[i] == values[i];
  if (!same) {
    std::printf("bench_bvh_reader: the naive reader disagrees with parse_bvh; not benchmarking\n");
    return 1;
  }

  benchmark::RegisterBenchmark("BM_parse_bvh", BM_parse_bvh)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_naive_istringstream", BM_naive_istringstream)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_write_bvh", BM_write_bvh)->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
