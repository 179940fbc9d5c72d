// Helpers of the command-line tests: run the `deepsig` example program as a user does, with
// stdout and stderr captured separately, on the sample data in data/.
#pragma once

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#ifndef DEEPSIG_CLI_PATH
#error "tests/cli needs the deepsig example (DEEPSIG_BUILD_EXAMPLES=ON)"
#endif

namespace fs = std::filesystem;

namespace cli_test {

struct CliResult {
  int status = -1;
  std::string out;
  std::string err;
};

inline fs::path tmp_dir(const std::string& name) {
  fs::path p = fs::path(DEEPSIG_TEST_TMP_DIR) / ("cli-" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Runs `deepsig ARGS` with stdout and stderr captured separately.
inline CliResult run_cli(const std::string& args, const fs::path& dir) {
  const fs::path out = dir / "stdout.txt";
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = std::string("\"") + DEEPSIG_CLI_PATH + "\" " + args + " >\"" + out.string() +
                          "\" 2>\"" + err.string() + "\"";
  CliResult r;
  const int raw = std::system(cmd.c_str());
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// A path in double quotes for the shell. (Built with append: GCC 12 reports a false
// -Wrestrict on chains of operator+ with string literals.)
inline std::string quoted(const fs::path& p) {
  std::string s;
  s.append(1, '"').append(p.string()).append(1, '"');
  return s;
}

// The number after `key` at or after position `from` in a JSON text, -1 if `key` is not there
// (std::regex is avoided: GCC 12 reports false -Wmaybe-uninitialized warnings inside it under
// the sanitizers).
inline double number_after(const std::string& s, const std::string& key, std::size_t from = 0) {
  const std::size_t at = s.find(key, from);
  if (at == std::string::npos) return -1.0;
  return std::strtod(s.c_str() + at + key.size(), nullptr);
}

inline std::string sample(const std::string& rel) { return quoted(fs::path(DEEPSIG_SAMPLE_DIR) / rel); }

/// A model and a database of the sample CMU clips, trained and indexed once per test process
/// (ctest runs every test in its own process, in parallel, so each trains its own, in its own
/// folder named after `name` and the process id). 10 epochs + 2 of fine-tuning: the pipeline,
/// not the quality; fewer epochs give every segment the same signature, which would let tests
/// pass with a broken encoder (RetrievalCli.EverySegmentFindsItselfFirst checks the codes differ).
struct TrainedSample {
  fs::path dir;
  std::string model, db;  // quoted paths
};

inline TrainedSample train_sample(const std::string& name) {
  TrainedSample x;
  x.dir = tmp_dir(name + "-" + std::to_string(::getpid()));
  x.model = quoted(x.dir / "m.dsm");
  x.db = quoted(x.dir / "m.dsdb");
  CliResult r = run_cli("train " + sample("cmu/amc") + " --epochs 10 --finetune 2 --seed 3 -o " + x.model, x.dir);
  EXPECT_EQ(r.status, 0) << r.err;
  r = run_cli("index --model " + x.model + " " + sample("cmu/amc") + " -o " + x.db, x.dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return x;
}

/// How often `what` occurs in `s`.
inline std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

}  // namespace cli_test

