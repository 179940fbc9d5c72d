// The Bandai-Namco evaluation of docs/evaluation.md ("Another studio's rig"), run in CI: the
// starter layouts (five channels, and the root's path as a sixth), a model trained on the
// Bandai clips and the CMU positions models read through those layouts, and `eval retrieval`
// over the contents with at least 5 clips, with and without walk-left/walk-right merged, and
// the Bandai run and walk clips matched against the CMU corpus (what they find, by the CMU
// trial descriptions); and the same CMU models on HDM05 with clip matching. Every P@7 must be
// the documented one (to 0.02: the tables are rounded, and a compiler may change the last bits
// of a trained model; baselines without training to 0.005), and every count within 3 of it,
// for models trained with the AVX2 or AVX-512 kernels (on a CPU with neither, the tests skip
// and say why). Needs DEEPSIG_DATA (the clips are CC BY-NC 4.0 and stay in ../shared); skips
// and says so without it. scripts/eval_bandai.sh runs the same and more.
#include "cli/cli_fixtures.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace cli_test;

namespace {

struct Bandai {
  fs::path data, dir;
  bool ok = false;
};

// labels.tsv without the contents of fewer than 5 clips, paths made absolute; `merged` also
// turns walk-left and walk-right into walk.
void write_labels(const fs::path& bandai, const fs::path& out, bool merged) {
  std::ifstream in(bandai / "labels.tsv");
  std::string header, line;
  std::getline(in, header);
  std::vector<std::pair<std::string, std::string>> rows;
  std::map<std::string, int> count;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t tab = line.find('\t');
    if (tab == std::string::npos) continue;
    const std::size_t end = line.find('\t', tab + 1);
    const std::string cls = line.substr(tab + 1, end == std::string::npos ? std::string::npos : end - tab - 1);
    rows.emplace_back(line.substr(0, tab), cls);
    ++count[cls];
  }
  std::ofstream o(out);
  o << "file\tclass\n";
  for (const auto& [file, cls] : rows) {
    if (count[cls] < 5) continue;
    const bool side_walk = cls == "walk-left" || cls == "walk-right";
    o << (bandai / file).string() << "\t" << (merged && side_walk ? std::string("walk") : cls) << "\n";
  }
}

// The layouts, the labels and two models in a folder of their own: `own` trains on the Bandai
// clips, otherwise the CMU positions models (five channels, and cmu62_path.layout) are trained.
// Two tests with two folders, so that ctest -j runs the two halves side by side and each stays
// well inside the timeout under the sanitizers (the CMU trainings take minutes there).
Bandai setup(bool own) {
  Bandai x;
  const char* data = std::getenv("DEEPSIG_DATA");
  if (data == nullptr || *data == '\0') return x;
  x.data = data;
  if (!fs::exists(x.data / "bandai/labels.tsv") || !fs::is_directory(x.data / "cmu/amc")) return x;
  x.dir = tmp_dir(own ? "bandai-eval-own" : "bandai-eval-cmu");
  const fs::path clip = x.data / "bandai/bvh/dataset-1_bow_active_001.bvh";
  write_labels(x.data / "bandai", x.dir / "labels5.tsv", false);
  write_labels(x.data / "bandai", x.dir / "merged.tsv", true);
  const std::string bvh = quoted(x.data / "bandai/bvh"), cmu = quoted(x.data / "cmu/amc");
  const std::string path_layout = quoted(fs::path(DEEPSIG_SAMPLE_DIR) / ".." / "examples/layouts/cmu62_path.layout");
  auto in = [&](const char* name) { return quoted(x.dir / name); };
  std::vector<std::pair<std::string, int>> steps = {
      {"layout " + quoted(clip) + " --name bandai22 -o " + in("bandai.layout"), 0},
      {"layout " + quoted(clip) + " --name bandai22_path --path-channel -o " + in("bandai_path.layout"), 0},
  };
  if (own) {
    steps.push_back({"train " + bvh + " --layout " + in("bandai.layout") + " --segments windows:30:8 -o " + in("bandai.dsm"), 0});
    steps.push_back(
        {"train " + bvh + " --layout " + in("bandai_path.layout") + " --segments windows:30:8 -o " + in("bandai_path.dsm"), 0});
  } else {
    // Status 2: 13_29-13_31 have no ASF in the corpus and are skipped.
    steps.push_back({"train " + cmu + " -o " + in("cmu.dsm"), 2});
    steps.push_back({"train " + cmu + " --layout " + path_layout + " -o " + in("cmu_path.dsm"), 2});
  }
  for (const auto& [args, status] : steps) {
    const CliResult r = run_cli(args, x.dir);
    if (r.status != status) {
      ADD_FAILURE() << "deepsig " << args << ": status " << r.status << "\n" << r.err;
      return x;
    }
  }
  x.ok = true;
  return x;
}

#define DEEPSIG_NEED_BANDAI()                                                                            \
  if (const char* d = std::getenv("DEEPSIG_DATA"); d == nullptr || *d == '\0')                           \
    GTEST_SKIP() << "DEEPSIG_DATA is not set (the Bandai clips are in ../shared/data): skipping";       \
  if (!fs::exists(fs::path(std::getenv("DEEPSIG_DATA")) / "bandai/labels.tsv"))                          \
    GTEST_SKIP() << "no bandai/labels.tsv under DEEPSIG_DATA: skipping"

// The documented numbers are for models trained with the AVX2 or AVX-512 kernels (the two give
// the same models; the baseline kernels round differently and train other models,
// docs/evaluation.md). True when `model` was trained with the baseline kernels.
bool baseline_kernels(const Bandai& b, const char* model) {
  const CliResult r = run_cli("info " + quoted(b.dir / model), b.dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return r.out.find("trained with the baseline kernels") != std::string::npos;
}

// P@7 of `method` in eval retrieval's --json output.
double p_at_7(const std::string& json, const std::string& method) {
  const std::size_t at = json.find("{\"name\": \"" + method + "\", ");
  EXPECT_NE(at, std::string::npos) << method << "\n" << json;
  return at == std::string::npos ? -1.0 : number_after(json, "\"p_at_7\": ", at);
}

struct Row {
  const char* model;
  const char* layout;  // "" for the model's own
  const char* labels;
  double deep, deep_match;
  double euclidean_match;  // the same clip matching over the windows' standardized features
};

// eval retrieval --json of `model` (in dir) over `labels`, read through `layout` (in dir; ""
// for the model's own), clip matching over `match_segments`, with `extra` arguments; checks that
// it evaluated `clips` clips, each one segment, and returns the JSON.
std::string eval(const fs::path& dir, const std::string& model, const fs::path& labels, const std::string& layout,
                 const std::string& match_segments, int clips, const std::string& extra = "") {
  std::string args = "eval retrieval --model " + quoted(dir / model) + " --labels " + quoted(labels) +
                     " --match-segments " + match_segments + " --json" + extra;
  if (!layout.empty()) args += " --layout " + quoted(dir / layout);
  const CliResult r = run_cli(args, dir);
  EXPECT_EQ(r.status, 0) << args << "\n" << r.err;
  const std::string n = std::to_string(clips);
  EXPECT_NE(r.err.find("eval: " + n + " segments of " + n + " clips"), std::string::npos) << r.err;
  return r.out;
}

// The deep, deep-match and euclidean-match P@7 of an eval's JSON. euclidean-match has no
// training of its own, only the model's standardizers: as exact as the other baselines.
void check_p_at_7(const std::string& json, double deep, double deep_match, double euclidean_match,
                  const std::string& what) {
  EXPECT_NEAR(p_at_7(json, "deep"), deep, 0.02) << what;
  EXPECT_NEAR(p_at_7(json, "deep-match"), deep_match, 0.02) << what;
  EXPECT_NEAR(p_at_7(json, "euclidean-match"), euclidean_match, 0.005) << what;
}

// The rows --learn-weights adds (docs/evaluation.md, "Channel weights learned from the labels"):
// each query ranked with channel weights chosen without it. The Euclidean ones depend only on
// the model's standardizers: as exact as the other baselines.
void check_learned(const std::string& json, double deep, double deep_match, double euclidean_match, double euclidean,
                   const std::string& what) {
  EXPECT_NEAR(p_at_7(json, "deep-learned"), deep, 0.02) << what;
  EXPECT_NEAR(p_at_7(json, "deep-match-learned"), deep_match, 0.02) << what;
  EXPECT_NEAR(p_at_7(json, "euclidean-match-learned"), euclidean_match, 0.005) << what;
  EXPECT_NEAR(p_at_7(json, "euclidean-learned"), euclidean, 0.005) << what;
}

// Runs eval retrieval for each row and checks its deep, deep-match and euclidean-match P@7;
// returns the outputs.
template <std::size_t N>
std::vector<std::string> check_rows(const Bandai& b, const Row (&rows)[N]) {
  std::vector<std::string> outs;
  for (const Row& row : rows) {
    outs.push_back(eval(b.dir, row.model, b.dir / row.labels, row.layout, "windows:1s:0.25s", 77));
    check_p_at_7(outs.back(), row.deep, row.deep_match, row.euclidean_match, std::string(row.model) + " " + row.labels);
  }
  return outs;
}

// The tables of "A rig that does not stand upright" in docs/evaluation.md (the starter
// layouts' `size Head Foot_L`), protocol 1 (trained on the Bandai clips): deep and deep-match
// P@7 for both label sets and both layouts, the baselines, and the per-label rows quoted there.
TEST(BandaiEval, TrainedOnTheRigTheDocumentedTablesReproduce) {
  DEEPSIG_NEED_BANDAI();
  const Bandai b = setup(true);
  ASSERT_TRUE(b.ok) << "setting up the Bandai evaluation failed (see above)";
  if (baseline_kernels(b, "bandai.dsm")) GTEST_SKIP() << "this CPU trains with the baseline kernels; the tables are for AVX2/AVX-512";
  const Row rows[] = {
      {"bandai.dsm", "", "labels5.tsv", 0.405, 0.408, 0.384},
      {"bandai.dsm", "", "merged.tsv", 0.536, 0.573, 0.547},
      {"bandai_path.dsm", "", "labels5.tsv", 0.400, 0.416, 0.384},
      {"bandai_path.dsm", "", "merged.tsv", 0.533, 0.579, 0.547},
  };
  const std::vector<std::string> outs = check_rows(b, rows);
  // The baselines do not depend on the model, but for Euclidean, which standardizes with the
  // model's statistics.
  const std::string& p1 = outs[0];
  EXPECT_NEAR(p_at_7(p1, "simhash"), 0.324, 0.005);
  EXPECT_NEAR(p_at_7(p1, "pcasign"), 0.249, 0.005);
  EXPECT_NEAR(p_at_7(p1, "euclidean"), 0.501, 0.005);
  EXPECT_NEAR(p_at_7(p1, "dtw"), 0.410, 0.005);
  EXPECT_NEAR(p_at_7(p1, "random"), 0.074, 0.005);
  // Per label: the Euclidean baseline finds walk-right (0.776) far better than deep-match
  // (0.286), and deep-match finds bow best (0.633).
  auto label_p7 = [](const std::string& json, const std::string& method, const std::string& label) {
    const std::size_t m = json.find("{\"name\": \"" + method + "\", ");
    const std::size_t at = json.find("{\"label\": \"" + label + "\", ", m);
    EXPECT_NE(at, std::string::npos) << method << " " << label << "\n" << json;
    return at == std::string::npos ? -1.0 : number_after(json, "\"p_at_7\": ", at);
  };
  EXPECT_NEAR(label_p7(p1, "euclidean", "walk-right"), 0.776, 0.005);
  EXPECT_NEAR(label_p7(p1, "deep-match", "walk-right"), 0.286, 0.03);
  EXPECT_NEAR(label_p7(p1, "deep-match", "bow"), 0.633, 0.03);
  // Channel weights learned from the labels, through the path-channel layout.
  check_learned(eval(b.dir, "bandai_path.dsm", b.dir / "labels5.tsv", "", "windows:1s:0.25s", 77, " --learn-weights"),
                0.551, 0.521, 0.490, 0.545, "bandai_path.dsm --learn-weights");
}

// Protocol 2: the CMU positions models (five channels, and examples/layouts/cmu62_path.layout)
// read through the Bandai layouts.
TEST(BandaiEval, TrainedOnCmuTheDocumentedTablesReproduce) {
  DEEPSIG_NEED_BANDAI();
  const Bandai b = setup(false);
  ASSERT_TRUE(b.ok) << "setting up the Bandai evaluation failed (see above)";
  if (baseline_kernels(b, "cmu.dsm")) GTEST_SKIP() << "this CPU trains with the baseline kernels; the tables are for AVX2/AVX-512";
  const Row rows[] = {
      {"cmu.dsm", "bandai.layout", "labels5.tsv", 0.433, 0.429, 0.430},
      {"cmu.dsm", "bandai.layout", "merged.tsv", 0.596, 0.579, 0.594},
      {"cmu_path.dsm", "bandai_path.layout", "labels5.tsv", 0.461, 0.469, 0.430},
      {"cmu_path.dsm", "bandai_path.layout", "merged.tsv", 0.607, 0.612, 0.594},
  };
  const std::vector<std::string> outs = check_rows(b, rows);
  // Euclidean standardizes with the model's statistics: the same for both CMU models' inputs.
  EXPECT_NEAR(p_at_7(outs[0], "euclidean"), 0.532, 0.005);
  EXPECT_NEAR(p_at_7(outs[2], "euclidean"), 0.532, 0.005);
  // Channel weights learned from the labels: deep-match passes the 0.50.
  check_learned(eval(b.dir, "cmu_path.dsm", b.dir / "labels5.tsv", "bandai_path.layout", "windows:1s:0.25s", 77,
                     " --learn-weights"),
                0.501, 0.516, 0.523, 0.536, "cmu_path.dsm --learn-weights");

  // Cross-rig by clip matching (docs/evaluation.md, "Seeds, what did not close the gap, and
  // cross-rig clip matching"):
  // each Bandai run and walk clip in 0.8 s windows, matched against the CMU corpus in 0.8 s
  // windows through the path-channel layout; of the 7 best CMU clips of each, the runs (of the
  // run clips) and the walks (of the walk clips) by the CMU trial descriptions: 38 of 49 and 86
  // of 98.
  const CliResult ix = run_cli("index --model " + quoted(b.dir / "cmu_path.dsm") + " " + quoted(b.data / "cmu/amc") +
                                   " --segments windows:96:24 -o " + quoted(b.dir / "cmu_path_w96.dsdb"),
                               b.dir);
  ASSERT_EQ(ix.status, 2) << ix.err;  // 13_29-13_31 have no ASF
  std::map<std::string, std::string> description;
  {
    std::ifstream in(b.data / "cmu/cmu-mocap-index-text.txt");
    std::string line;
    while (std::getline(in, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const std::size_t tab = line.find('\t');
      if (tab != std::string::npos) description.emplace(line.substr(0, tab), line.substr(tab + 1));
    }
  }
  auto lower = [](std::string t) {
    for (char& c : t) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return t;
  };
  for (const auto& [content, expected] : {std::pair<std::string, int>{"run", 38}, {"walk", 86}}) {
    int same = 0, results = 0;
    std::vector<fs::path> clips;
    for (const auto& e : fs::directory_iterator(b.data / "bandai/bvh")) {
      if (e.path().filename().string().rfind("dataset-1_" + content + "_", 0) == 0) clips.push_back(e.path());
    }
    for (const fs::path& clip : clips) {
      const CliResult r = run_cli("match --db " + quoted(b.dir / "cmu_path_w96.dsdb") + " --model " +
                                      quoted(b.dir / "cmu_path.dsm") + " --layout " + quoted(b.dir / "bandai_path.layout") +
                                      " " + quoted(clip) + " --segments windows:24:6 -k 7",
                                  b.dir);
      ASSERT_EQ(r.status, 0) << clip << "\n" << r.err;
      for (std::size_t at = r.out.find(".amc "); at != std::string::npos; at = r.out.find(".amc ", at + 1)) {
        const std::size_t slash = r.out.rfind('/', at);
        const std::string trial = r.out.substr(slash + 1, at - slash - 1);
        const std::string what = lower(description[trial]);
        ++results;
        const bool run = what.find("run") != std::string::npos || what.find("jog") != std::string::npos;
        if (content == "run" ? run : what.find("walk") != std::string::npos) ++same;
      }
    }
    EXPECT_EQ(results, 7 * static_cast<int>(clips.size())) << content;
    EXPECT_NEAR(same, expected, 3) << content << " clips: " << same << " of " << results;
  }

  // The same two models on HDM05, each clip one segment (docs/evaluation.md, "The codes or the
  // alignment"): clip matching over the automatic segments and over 1 s windows, against its
  // baseline over the same parts. Without --fit: only SimHash and PCA signs use it.
  const fs::path hdm05 = b.data / "hdm05/labels.tsv";
  if (!fs::exists(hdm05)) {
    std::printf("no hdm05/labels.tsv under DEEPSIG_DATA: the HDM05 rows are not checked\n");
    return;
  }
  struct Hdm05Row {
    const char* model;
    const char* match_segments;
    double deep, deep_match, euclidean_match;
  };
  for (const Hdm05Row& row : {Hdm05Row{"cmu.dsm", "auto", 0.838, 0.762, 0.708},
                              Hdm05Row{"cmu.dsm", "windows:1s:0.25s", 0.838, 0.888, 0.855},
                              Hdm05Row{"cmu_path.dsm", "auto", 0.854, 0.764, 0.708},
                              Hdm05Row{"cmu_path.dsm", "windows:1s:0.25s", 0.854, 0.897, 0.855}}) {
    const std::string what = std::string(row.model) + " " + row.match_segments;
    const std::string out = eval(b.dir, row.model, hdm05, "", row.match_segments, 110);
    check_p_at_7(out, row.deep, row.deep_match, row.euclidean_match, what);
    EXPECT_NEAR(p_at_7(out, "euclidean"), 0.842, 0.005) << what;
    EXPECT_NEAR(p_at_7(out, "dtw"), 0.901, 0.005) << what;
  }
  check_learned(eval(b.dir, "cmu_path.dsm", hdm05, "", "windows:1s:0.25s", 110, " --learn-weights"), 0.878, 0.919,
                0.886, 0.861, "HDM05 cmu_path.dsm --learn-weights");
}

}  // namespace
