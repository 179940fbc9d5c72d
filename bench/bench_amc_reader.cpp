// Benchmark: parse_amc on real CMU files against a naive std::istringstream reader that
// produces the same Motion (the baseline, measured in the same binary).
//
// Data: $DEEPSIG_DATA/cmu/{asf,amc} if DEEPSIG_DATA is set, else DEEPSIG_SAMPLE_DIR/cmu. The
// files are read into memory once; the benchmarks time parsing only. Without data the program
// says why and exits successfully, so CI can run it unconditionally.
#include <deepsig/io/amc.hpp>

#include <benchmark/benchmark.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace fs = std::filesystem;
using namespace deepsig;

namespace {

/// The baseline: tokens and doubles with `>>`, a std::map from bone name to its DOFs. It
/// handles the same well-formed files as parse_amc (no validation beyond unknown bones).
Motion naive_parse_amc(const std::string& text, const Skeleton& skeleton) {
  std::map<std::string, std::pair<std::size_t, std::size_t>> bones;
  for (std::size_t i = 0; i < skeleton.joint_count(); ++i) {
    const Joint& j = skeleton.joint(i);
    if (!j.end_site) bones[i == 0 ? std::string("root") : j.name] = {j.first_dof, j.dof_count};
  }
  const std::size_t dofs = skeleton.dof_count();
  std::istringstream in(text);
  std::vector<double> values;
  std::string tok;
  std::size_t frames = 0;
  while (in >> tok) {
    if (tok[0] == '#' || tok[0] == ':') {
      std::getline(in, tok);
      continue;
    }
    if (std::isdigit(static_cast<unsigned char>(tok[0])) != 0) {
      ++frames;
      values.resize(frames * dofs);
      continue;
    }
    const auto it = bones.find(tok);
    if (it == bones.end() || frames == 0) throw std::runtime_error("naive reader: unexpected " + tok);
    double* row = values.data() + (frames - 1) * dofs;
    for (std::size_t k = 0; k < it->second.second; ++k) in >> row[it->second.first + k];
  }
  return Motion(dofs, kAmcDefaultFrameTime, std::move(values));
}

struct Input {
  std::string name;
  Skeleton skeleton;
  std::string text;
};

void bm_parse_amc(benchmark::State& state, const Input* input) {
  for (auto _ : state) {
    Motion m = parse_amc(input->text, input->name, input->skeleton);
    benchmark::DoNotOptimize(m.values().data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(input->text.size()));
}

void bm_naive_istringstream(benchmark::State& state, const Input* input) {
  for (auto _ : state) {
    Motion m = naive_parse_amc(input->text, input->skeleton);
    benchmark::DoNotOptimize(m.values().data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(input->text.size()));
}

}  // namespace

int main(int argc, char** argv) {
  fs::path root;
  if (const char* d = std::getenv("DEEPSIG_DATA"); d != nullptr && *d != '\0') {
    root = fs::path(d) / "cmu";
  } else {
    root = fs::path(DEEPSIG_SAMPLE_DIR) / "cmu";
  }
  // 01_01: CRLF, 2751 frames; 14_02: LF, 5423 frames.
  const std::pair<const char*, const char*> files[] = {{"01_01", "01"}, {"14_02", "14"}};
  std::vector<Input> inputs;
  inputs.reserve(2);
  for (const auto& [amc, asf] : files) {
    const fs::path amc_path = root / "amc" / (std::string(amc) + ".amc");
    const fs::path asf_path = root / "asf" / (std::string(asf) + ".asf");
    if (!fs::is_regular_file(amc_path) || !fs::is_regular_file(asf_path)) {
      std::cerr << "bench_amc_reader: skipping " << amc << ": " << amc_path << " or " << asf_path
                << " not found (set DEEPSIG_DATA to the data folder, e.g. /work/shared/data)\n";
      continue;
    }
    Input in{amc_path.string(), read_asf(asf_path), read_file(amc_path)};
    // The baseline must compute the same thing, or the ratio means nothing.
    const Motion fast = parse_amc(in.text, in.name, in.skeleton);
    const Motion naive = naive_parse_amc(in.text, in.skeleton);
    if (fast.frames() != naive.frames() ||
        !std::equal(fast.values().begin(), fast.values().end(), naive.values().begin(), naive.values().end())) {
      std::cerr << "bench_amc_reader: the naive reader disagrees with parse_amc on " << amc << "\n";
      return 1;
    }
    inputs.push_back(std::move(in));
  }
  if (inputs.empty()) {
    std::cerr << "bench_amc_reader: no data, nothing to measure\n";
    return 0;
  }
  for (const Input& in : inputs) {
    const std::string stem = fs::path(in.name).stem().string();
    benchmark::RegisterBenchmark(("parse_amc/" + stem).c_str(), bm_parse_amc, &in)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("naive_istringstream/" + stem).c_str(), bm_naive_istringstream, &in)
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
