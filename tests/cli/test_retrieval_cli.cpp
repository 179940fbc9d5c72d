// Drives `deepsig train`, `index`, `query`, `info` and `eval` end to end on the sample data, the
// way a user does: a model trained on the sample clips, a database of them, queries that find
// their own segments first, the documented JSON, and one clear line with exit status 2 for
// input that does not fit. With DEEPSIG_DATA set, the same job runs on the shared CMU corpus.
#include "cli/cli_fixtures.hpp"

#include <deepsig/math/cpu.hpp>

#include <unistd.h>

#include <cstdlib>
#include <set>
#include <string>

using namespace cli_test;

namespace {

// One model and database of the sample CMU clips (cli_fixtures.hpp, train_sample).
using Trained = TrainedSample;

const Trained& trained() {
  static const Trained t = train_sample("retrieval");
  return t;
}

}  // namespace

TEST(RetrievalCli, TrainIndexAndInfo) {
  const Trained& t = trained();
  const CliResult r = run_cli("info " + t.model + " " + t.db, t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  // Trained now: format 4, with the kernel set training ran with and the denoiser (top RBM).
  EXPECT_NE(r.out.find("deepsig model (format 4), layout cmu62"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("; trained with the " + std::string(deepsig::kernel_set_name(deepsig::active_kernel_set())) +
                       " kernels; denoiser 160-128 top RBM, "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("features positions x 50 frames (size: rest-pose height); layers 200-128-64-32, 160-bit signatures"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("deepsig database (format 2)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("in 8 clips, 5 x 32-bit signatures; model: layout cmu62, features positions"), std::string::npos)
      << r.out;
  const CliResult j = run_cli("info --json " + t.model + " " + t.db, t.dir);
  ASSERT_EQ(j.status, 0) << j.err;
  EXPECT_NE(j.out.find("\"format\": \"model\""), std::string::npos) << j.out;
  EXPECT_NE(j.out.find("\"format\": \"database\""), std::string::npos) << j.out;
  EXPECT_NE(j.out.find("\"version\": 4,"), std::string::npos) << j.out;
  EXPECT_NE(j.out.find("\"denoiser\": {\"visible\": 160, \"hidden\": 128, \"trained\": true, \"epochs\": "),
            std::string::npos)
      << j.out;
}

// train --kernels SET trains with that kernel set and records it: the same bytes as training
// under DEEPSIG_MAX_ISA=SET, another model with an FMA set; a set the environment caps below, or
// a name that is no set, is refused before any work.
TEST(RetrievalCli, TrainKernelsPicksTheKernelSet) {
  const fs::path dir = tmp_dir("kernels-" + std::to_string(::getpid()));
  const std::string train = "train " + sample("cmu/amc/16_15.amc") + " --epochs 3 --finetune 1 --denoiser-epochs 2 --seed 3 -o ";
  const auto trained_with = [&](const std::string& model) {
    const CliResult info = run_cli("info " + quoted(dir / model), dir);
    EXPECT_EQ(info.status, 0) << info.err;
    const std::size_t at = info.out.find("; trained with the ");
    return at == std::string::npos ? std::string() : info.out.substr(at + 19, info.out.find(' ', at + 19) - at - 19);
  };
  CliResult r = run_cli(train + quoted(dir / "base.dsm") + " --kernels baseline", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(trained_with("base.dsm"), "baseline");
  ASSERT_EQ(::setenv("DEEPSIG_MAX_ISA", "baseline", 1), 0);
  r = run_cli(train + quoted(dir / "env.dsm"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(slurp(dir / "env.dsm"), slurp(dir / "base.dsm"));
  if (deepsig::kernel_set_supported(deepsig::KernelSet::avx2)) {
    r = run_cli(train + quoted(dir / "capped.dsm") + " --kernels avx2", dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("--kernels avx2: DEEPSIG_MAX_ISA=baseline caps the kernel set at baseline"), std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(dir / "capped.dsm"));
  }
  ASSERT_EQ(::unsetenv("DEEPSIG_MAX_ISA"), 0);
  if (deepsig::kernel_set_supported(deepsig::KernelSet::avx2)) {
    r = run_cli(train + quoted(dir / "avx2.dsm") + " --kernels avx2", dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(trained_with("avx2.dsm"), "avx2");
    EXPECT_NE(slurp(dir / "avx2.dsm"), slurp(dir / "base.dsm"));
  }
  for (const deepsig::KernelSet k : {deepsig::KernelSet::avx2, deepsig::KernelSet::avx512}) {
    if (deepsig::kernel_set_supported(k)) continue;
    const std::string name = deepsig::kernel_set_name(k);
    r = run_cli(train + quoted(dir / "no.dsm") + " --kernels " + name, dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("cannot run the " + name + " kernels"), std::string::npos) << r.err;
  }
  r = run_cli(train + quoted(dir / "no.dsm") + " --kernels sse9", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("--kernels must be baseline, avx2 or avx512, got 'sse9'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "no.dsm"));
}

TEST(RetrievalCli, EverySegmentFindsItselfFirst) {
  const Trained& t = trained();
  // Auto segments of a clip in the database: each query's best match is at distance 0, and the
  // segment itself is among the matches at distance 0 (other segments may share its code).
  const CliResult r = run_cli("query --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") +
                                  " -k 50 --json",
                              t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::size_t queries = count(r.out, "\"signature\": ");
  EXPECT_GE(queries, 2u) << r.out;
  // The segments do not all share one code (a collapsed or broken encoder would pass the rest).
  std::set<std::string> codes;
  for (std::size_t at = r.out.find("\"signature\": \""); at != std::string::npos;
       at = r.out.find("\"signature\": \"", at + 1))
    codes.insert(r.out.substr(at + 14, 40));
  EXPECT_GE(codes.size(), queries - 1) << r.out;
  // Once per query, and once more where the flat list of all results starts.
  EXPECT_EQ(count(r.out, "\"results\": [{\"rank\": 1, \"distance\": 0, \"channel_distances\": [0, 0, 0, 0, 0]"),
            queries + 1)
      << r.out;
  // Per-query entries (the flat list's entries end with "query" after "segment").
  const std::string zero = "\"distance\": 0, \"channel_distances\": [0, 0, 0, 0, 0], \"clip\": \"";
  std::size_t found = 0;
  for (std::size_t at = r.out.find(zero); at != std::string::npos; at = r.out.find(zero, at + 1)) {
    const std::size_t clip_end = r.out.find('"', at + zero.size());
    const std::string clip = r.out.substr(at + zero.size(), clip_end - at - zero.size());
    const std::size_t seg = r.out.find("\"segment\": ", clip_end);
    std::size_t end = seg + 11;
    while (end < r.out.size() && r.out[end] >= '0' && r.out[end] <= '9') ++end;
    const bool per_query = end + 1 < r.out.size() && r.out[end] == '}' && (r.out[end + 1] == ',' || r.out[end + 1] == ']');
    if (per_query && clip.size() >= 9 && clip.compare(clip.size() - 9, 9, "16_15.amc") == 0) ++found;
  }
  EXPECT_GE(found, queries) << r.out;  // once per query (its own segment), in the per-query lists
  // The document holds every key the README promises.
  for (const char* key : {"\"queries\": ", "\"results\": ", "\"rank\": ", "\"distance\": ", "\"channel_distances\": ",
                          "\"clip\": ", "\"start_frame\": ", "\"end_frame\": "}) {
    EXPECT_NE(r.out.find(key), std::string::npos) << key;
  }
  EXPECT_EQ(count(r.out, "\"rank\": 1,"), 2 * queries) << r.out;  // per query and in the flat list
}

TEST(RetrievalCli, TextOutputMasksAndWeights) {
  const Trained& t = trained();
  const CliResult r = run_cli("query --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/02_01.amc") +
                                  " --frames 1:120 -k 7 --channels left_leg,right_leg",
                              t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("query "), std::string::npos);
  EXPECT_NE(r.out.find("frames 1-120 (segment 1 of 1): 7 results"), std::string::npos) << r.out;
  EXPECT_EQ(count(r.out, ".amc "), 8u) << r.out;  // the query line and 7 results
  const CliResult w = run_cli("query --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/02_01.amc") +
                                  " --frames 1:120 --weights 1,1,2,2,0.5 --radius 1e9 -k 3 --json",
                              t.dir);
  ASSERT_EQ(w.status, 0) << w.err;
  EXPECT_EQ(count(w.out, "\"query\": 0"), 3u) << w.out;
}

TEST(RetrievalCli, BadInputIsOneLineAndStatusTwo) {
  const Trained& t = trained();
  const std::string base = "query --db " + t.db + " --model " + t.model + " ";
  CliResult r = run_cli(base + sample("cmu/amc/02_01.amc") + " --channels left_arm,tail", t.dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err,
            "deepsig: error: --channels: no channel 'tail' in layout cmu62 (channels: left_arm, right_arm, left_leg, "
            "right_leg, torso)\n");
  r = run_cli(base + sample("cmu/amc/02_01.amc") + " --frames 300:400", t.dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--frames 300:400 is not inside"), std::string::npos) << r.err;
  EXPECT_EQ(count(r.err, "\n"), 1u) << r.err;
  r = run_cli(base + sample("cmu/amc/02_01.amc") + " --weights 1,2", t.dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(count(r.err, "\n"), 1u) << r.err;
  // A file that is not a model.
  r = run_cli("query --db " + t.db + " --model " + sample("cmu/asf/02.asf") + " " + sample("cmu/amc/02_01.amc"), t.dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("not a deepsig model file"), std::string::npos) << r.err;
  EXPECT_EQ(count(r.err, "\n"), 1u) << r.err;
  // A database of another model: refused, naming both.
  const std::string other = quoted(t.dir / "other.dsm");
  ASSERT_EQ(run_cli("train " + sample("cmu/amc/02_01.amc") + " --epochs 1 --features angles -o " + other, t.dir).status, 0);
  r = run_cli("query --db " + t.db + " --model " + other + " " + sample("cmu/amc/02_01.amc"), t.dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("was indexed with another model"), std::string::npos) << r.err;
  EXPECT_EQ(count(r.err, "\n"), 1u) << r.err;
}

TEST(RetrievalCli, UnreadableFilesAreReportedAndSkipped) {
  const auto dir = tmp_dir("skip");
  {
    std::ofstream bad(dir / "broken.amc");
    bad << "#!OML:ASF x\n:FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2\n";
  }
  // broken.amc has no ASF beside it; 01_01.bvh does not fit the CMU ASF layout.
  const CliResult r = run_cli("train " + sample("cmu/amc/02_01.amc") + " " + quoted(dir / "broken.amc") + " " +
                                  sample("cmu/bvh/01_01.bvh") + " --epochs 1 -o " + quoted(dir / "m.dsm"),
                              dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("broken.amc: error: no ASF found"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("does not fit layout 'cmu62'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2 files skipped"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(dir / "m.dsm"));
}

TEST(RetrievalCli, EvalRetrievalReportsEveryMethod) {
  const Trained& t = trained();
  {
    std::ofstream labels(t.dir / "labels.tsv");
    const fs::path amc = fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/amc";
    labels << "file\tclass\n";
    labels << (amc / "02_01.amc").string() << "\twalk\n" << (amc / "16_15.amc").string() << "\twalk\n";
    labels << (amc / "02_03.amc").string() << "\trun\n" << (amc / "09_06.amc").string() << "\trun\n";
    labels << (amc / "16_05.amc").string() << "\tjump\n" << (amc / "02_04.amc").string() << "\tjump\n";
  }
  const CliResult r = run_cli("eval retrieval --model " + t.model + " --labels " + quoted(t.dir / "labels.tsv") + " --json",
                              t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* name : {"deep", "deep-match", "euclidean-match", "simhash", "pcasign", "euclidean", "dtw", "random"}) {
    const std::size_t at = r.out.find(std::string("{\"name\": \"") + name + "\", \"p_at_1\": ");
    ASSERT_NE(at, std::string::npos) << name << "\n" << r.out;
    const double p1 = number_after(r.out, "\"p_at_1\": ", at);
    const double p7 = number_after(r.out, "\"p_at_7\": ", at);
    const double map = number_after(r.out, "\"map\": ", at);
    EXPECT_EQ(number_after(r.out, "\"queries\": ", at), 6.0) << name;
    for (const double v : {p1, p7, map}) {
      EXPECT_GE(v, 0.0) << name;
      EXPECT_LE(v, 1.0) << name;
    }
    // One relevant item among 5 candidates: P@7 is exactly 1/7.
    EXPECT_NEAR(p7, 1.0 / 7.0, 1e-6) << name;
  }
}

// --weights and --channels reach both deep methods (the baselines ignore them), and every
// method reports its scores per label (JSON always, text with --per-label).
TEST(RetrievalCli, EvalRetrievalWeightsChannelsAndPerLabelScores) {
  const Trained& t = trained();
  const fs::path dir = t.dir / "weights";
  fs::create_directories(dir);
  {
    std::ofstream labels(dir / "labels.tsv");
    const fs::path amc = fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/amc";
    labels << "file\tclass\n";
    labels << (amc / "02_01.amc").string() << "\twalk\n" << (amc / "16_15.amc").string() << "\twalk\n";
    labels << (amc / "02_03.amc").string() << "\trun\n" << (amc / "09_06.amc").string() << "\trun\n";
    labels << (amc / "16_05.amc").string() << "\tjump\n" << (amc / "02_04.amc").string() << "\tjump\n";
  }
  const std::string base = "eval retrieval --model " + t.model + " --labels " + quoted(dir / "labels.tsv") + " --json";
  struct Scores {
    double p1, map;
  };
  auto scores = [](const std::string& out, const char* method) {
    const std::size_t at = out.find(std::string("{\"name\": \"") + method + "\", \"p_at_1\": ");
    EXPECT_NE(at, std::string::npos) << method << "\n" << out;
    return Scores{number_after(out, "\"p_at_1\": ", at), number_after(out, "\"map\": ", at)};
  };
  const CliResult plain = run_cli(base, dir);
  ASSERT_EQ(plain.status, 0) << plain.err;
  // All weights 0: every distance is 0, so every candidate ties. With one relevant candidate of
  // five, P@1 is 1/5 and AP the mean of 1/rank over ranks 1-5, for both deep methods.
  const CliResult zero = run_cli(base + " --weights 0,0,0,0,0", dir);
  ASSERT_EQ(zero.status, 0) << zero.err;
  const double all_tied_ap = (1.0 + 1.0 / 2 + 1.0 / 3 + 1.0 / 4 + 1.0 / 5) / 5.0;
  for (const char* method : {"deep", "deep-match"}) {
    EXPECT_NEAR(scores(zero.out, method).p1, 0.2, 1e-6) << method;
    EXPECT_NEAR(scores(zero.out, method).map, all_tied_ap, 1e-6) << method;
    EXPECT_GT(std::abs(scores(plain.out, method).map - all_tied_ap), 1e-3) << method;
  }
  // The baselines do not change.
  for (const char* method : {"euclidean-match", "simhash", "euclidean", "dtw"}) {
    EXPECT_EQ(scores(zero.out, method).map, scores(plain.out, method).map) << method;
  }
  // A mask of one channel is the weights 1 there and 0 elsewhere; weights of 1 change nothing.
  const CliResult mask = run_cli(base + " --channels torso", dir);
  const CliResult one_hot = run_cli(base + " --weights 0,0,0,0,1", dir);
  const CliResult ones = run_cli(base + " --weights 1,1,1,1,1", dir);
  ASSERT_EQ(mask.status, 0) << mask.err;
  ASSERT_EQ(one_hot.status, 0) << one_hot.err;
  ASSERT_EQ(ones.status, 0) << ones.err;
  for (const char* method : {"deep", "deep-match"}) {
    EXPECT_EQ(scores(mask.out, method).map, scores(one_hot.out, method).map) << method;
    EXPECT_EQ(scores(ones.out, method).map, scores(plain.out, method).map) << method;
  }
  // Per label, in the order the labels first appear: three labels of two queries each.
  const std::size_t deep = plain.out.find("{\"name\": \"deep\", ");
  const std::size_t per = plain.out.find("\"per_label\": [", deep);
  ASSERT_NE(per, std::string::npos) << plain.out;
  std::size_t at = per;
  for (const char* label : {"walk", "run", "jump"}) {
    at = plain.out.find(std::string("{\"label\": \"") + label + "\", \"queries\": 2, ", at);
    ASSERT_NE(at, std::string::npos) << label << "\n" << plain.out;
    EXPECT_NEAR(number_after(plain.out, "\"p_at_7\": ", at), 1.0 / 7.0, 1e-6) << label;
  }
  EXPECT_LT(at, plain.out.find("{\"name\": \"deep-match\", ")) << plain.out;
  const CliResult text = run_cli("eval retrieval --model " + t.model + " --labels " + quoted(dir / "labels.tsv") +
                                     " --per-label",
                                 dir);
  ASSERT_EQ(text.status, 0) << text.err;
  // A column as wide as its method's name, at least 10.
  EXPECT_NE(text.out.find("\nP@7 per label\nlabel queries       deep deep-match euclidean-match    simhash"),
            std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("\nwalk        2      0.143      0.143           0.143      0.143"), std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("\neuclidean-match "), std::string::npos) << text.out;
  // Errors: a weight per channel, known channel names, and only for eval retrieval.
  const CliResult few = run_cli(base + " --weights 1,2", dir);
  EXPECT_EQ(few.status, 2) << few.err;
  EXPECT_NE(few.err.find("--weights needs 5 numbers (one per channel), got 2"), std::string::npos) << few.err;
  const CliResult unknown = run_cli(base + " --channels tail", dir);
  EXPECT_NE(unknown.err.find("--channels: no channel 'tail' in layout cmu62"), std::string::npos) << unknown.err;
  const CliResult elsewhere = run_cli("eval correlation --model " + t.model + " " + sample("cmu/amc") + " --weights 1", dir);
  EXPECT_EQ(elsewhere.status, 1) << elsewhere.err;
  EXPECT_NE(elsewhere.err.find("deepsig: error: --weights applies to eval retrieval only"), std::string::npos)
      << elsewhere.err;
}

// --learn-weights adds rows ranked with channel weights learned from the labels (each query with
// weights chosen without it, eval/weights.hpp) and prints the weights chosen on the whole set:
// the fixed rows do not move, the printed weights read back through --weights and score more
// than the start weights on the set they were chosen on (the search only climbs), and a channel
// mask stays a mask. 19 clips (the sample's 8 CMU and 11 HDM05 clips) in 6 classes, so
// that P@7, which the search maximizes, depends on the ranking.
TEST(RetrievalCli, EvalRetrievalLearnsChannelWeights) {
  const Trained& t = trained();
  const fs::path dir = t.dir / "learn";
  fs::create_directories(dir);
  {
    std::ofstream labels(dir / "labels.tsv");
    const fs::path cmu = fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/amc", hdm = fs::path(DEEPSIG_SAMPLE_DIR) / "hdm05/amc";
    labels << "file\tclass\n";
    for (const char* c : {"02_01", "16_15"}) labels << (cmu / (std::string(c) + ".amc")).string() << "\twalk\n";
    for (const char* c : {"02_03", "09_06"}) labels << (cmu / (std::string(c) + ".amc")).string() << "\trun\n";
    for (const char* c : {"16_05", "02_04"}) labels << (cmu / (std::string(c) + ".amc")).string() << "\tjump\n";
    for (const char* c : {"14_14", "49_06"}) labels << (cmu / (std::string(c) + ".amc")).string() << "\texercise\n";
    std::size_t i = 0;
    for (const auto& e : fs::directory_iterator(hdm)) {
      if (e.path().extension() != ".amc") continue;
      const char* classes[] = {"walk", "run", "jump", "exercise", "floor"};
      labels << e.path().string() << "\t" << classes[i++ % 5] << "\n";
    }
  }
  const std::string base = "eval retrieval --model " + t.model + " --labels " + quoted(dir / "labels.tsv") + " --json";
  const CliResult plain = run_cli(base, dir);
  const CliResult learned = run_cli(base + " --learn-weights", dir);
  ASSERT_EQ(plain.status, 0) << plain.err;
  ASSERT_EQ(learned.status, 0) << learned.err;
  auto row = [](const std::string& out, const std::string& method) {
    const std::size_t at = out.find("{\"name\": \"" + method + "\", \"p_at_1\": ");
    EXPECT_NE(at, std::string::npos) << method << "\n" << out;
    return at == std::string::npos ? std::string() : out.substr(at, out.find("\"seconds\"", at) - at);
  };
  auto p_at_7 = [&](const std::string& out, const std::string& method) {
    return number_after(row(out, method), "\"p_at_7\": ");
  };
  // The learned weights of a row, as --weights takes them.
  auto weights = [](const std::string& out, const std::string& method) {
    const std::string key = "\"" + method + "\": {\"weights\": [";
    const std::size_t at = out.find(key);
    EXPECT_NE(at, std::string::npos) << method << "\n" << out;
    if (at == std::string::npos) return std::string();
    std::string list = out.substr(at + key.size(), out.find(']', at) - at - key.size());
    std::erase(list, ' ');
    return list;
  };
  for (const char* method : {"deep", "deep-match", "euclidean-match", "simhash", "euclidean", "dtw"}) {
    EXPECT_EQ(row(learned.out, method), row(plain.out, method)) << method;
  }
  for (const char* method : {"deep-learned", "deep-match-learned", "euclidean-match-learned", "euclidean-learned"}) {
    EXPECT_NE(row(learned.out, method), "") << method;
    const std::string w = weights(learned.out, method);
    EXPECT_EQ(std::count(w.begin(), w.end(), ','), 4) << method << ": " << w;  // a weight per channel
  }
  for (const char* fixed : {"deep", "deep-match"}) {
    const std::string w = weights(learned.out, std::string(fixed) + "-learned");
    const CliResult again = run_cli(base + " --weights " + w, dir);
    ASSERT_EQ(again.status, 0) << w << "\n" << again.err;
    // The search moves only to a strictly higher P@7 of the whole set, so weights other than
    // the start score more there than the start (on this set both searches move).
    EXPECT_NE(w, "1,1,1,1,1") << fixed;
    EXPECT_GT(p_at_7(again.out, fixed), p_at_7(plain.out, fixed) + 1e-9) << fixed << " with " << w;
  }
  // A mask: the other channels stay 0.
  const CliResult torso = run_cli(base + " --learn-weights --channels torso", dir);
  ASSERT_EQ(torso.status, 0) << torso.err;
  for (const char* method : {"deep-learned", "deep-match-learned", "euclidean-match-learned", "euclidean-learned"}) {
    const std::string w = weights(torso.out, method);
    EXPECT_EQ(w.substr(0, 8), "0,0,0,0,") << method << ": " << w;
    EXPECT_NE(w.substr(8), "0") << method << ": " << w;
  }
  // The text output says which weights were chosen, and how often the held-out queries agreed.
  const CliResult text = run_cli("eval retrieval --model " + t.model + " --labels " + quoted(dir / "labels.tsv") +
                                     " --learn-weights",
                                 dir);
  ASSERT_EQ(text.status, 0) << text.err;
  for (const char* method : {"deep-learned", "deep-match-learned", "euclidean-match-learned", "euclidean-learned"}) {
    std::string line = "\n";
    line.append(method).append(": weights ").append(weights(learned.out, method));
    line.append(" chosen on all 19 queries; the held-out queries chose ");
    EXPECT_NE(text.out.find(line), std::string::npos) << method << "\n" << text.out;
  }
  // The matrices it keeps are bounded: 4,739 windows of 0.1 s are too many, said before the search.
  const CliResult many = run_cli(base + " --learn-weights --match-segments windows:0.1s:0.02s", dir);
  EXPECT_EQ(many.status, 1) << many.err;
  EXPECT_NE(many.err.find("--learn-weights keeps a distance matrix per channel: at most 4000 segments and "
                          "clip-matching parts, got 4739"),
            std::string::npos)
      << many.err;
  const CliResult elsewhere = run_cli("eval correlation --model " + t.model + " " + sample("cmu/amc") + " --learn-weights", dir);
  EXPECT_EQ(elsewhere.status, 1) << elsewhere.err;
  EXPECT_NE(elsewhere.err.find("deepsig: error: --learn-weights applies to eval retrieval only"), std::string::npos)
      << elsewhere.err;
}

// Clip matching compares clips by DTW over their automatic segments' signatures (deep-match), or
// over their standardized features (euclidean-match): a clip listed twice is its own twin's
// nearest neighbour at distance 0.
TEST(RetrievalCli, EvalRetrievalClipMatchingFindsTheTwin) {
  const Trained& t = trained();
  {
    std::ofstream labels(t.dir / "twins.tsv");
    const fs::path amc = fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/amc";
    labels << "file\tclass\n";
    for (const char* clip : {"02_01", "09_06", "16_15"}) {
      for (int twice = 0; twice < 2; ++twice) labels << (amc / (std::string(clip) + ".amc")).string() << "\t" << clip << "\n";
    }
  }
  const CliResult r = run_cli("eval retrieval --model " + t.model + " --labels " + quoted(t.dir / "twins.tsv") + " --json",
                              t.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* method : {"deep-match", "euclidean-match"}) {
    const std::size_t at = r.out.find(std::string("{\"name\": \"") + method + "\", \"p_at_1\": ");
    ASSERT_NE(at, std::string::npos) << method << "\n" << r.out;
    EXPECT_EQ(number_after(r.out, "\"p_at_1\": ", at), 1.0) << method << "\n" << r.out;
    EXPECT_EQ(number_after(r.out, "\"queries\": ", at), 6.0) << method << "\n" << r.out;
  }
}

// --match-segments windows:LEN:HOP cuts each clip into overlapping windows for clip matching,
// in seconds or frames, the last window ending at the clip's last frame. At 120 fps,
// windows:1s:0.25s are 120 frames every 30: 02_01 (343 frames) gets 8 + the tail window,
// 09_06 (141) 1 + the tail, 16_15 (471) 12 + the tail, so the six rows have 2 x 24 parts;
// windows:2s:1s gives 2, 1 (the clip is shorter than a window: one part) and 3. Each
// --match-cost still finds the twin at distance 0.
TEST(RetrievalCli, EvalRetrievalClipMatchingOverWindows) {
  const Trained& t = trained();
  {
    std::ofstream labels(t.dir / "twins_windows.tsv");
    const fs::path amc = fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/amc";
    labels << "file\tclass\n";
    for (const char* clip : {"02_01", "09_06", "16_15"}) {
      for (int twice = 0; twice < 2; ++twice) labels << (amc / (std::string(clip) + ".amc")).string() << "\t" << clip << "\n";
    }
  }
  const std::string base = "eval retrieval --model " + t.model + " --labels " + quoted(t.dir / "twins_windows.tsv") + " --json";
  struct Case {
    std::string args;
    double parts;
  };
  for (const Case& c : {Case{"--match-segments windows:1s:0.25s", 48.0}, Case{"--match-segments windows:120:30", 48.0},
                        Case{"--match-segments windows:2s:1s", 12.0},
                        Case{"--match-segments windows:1s:0.25s --match-cost subsequence", 48.0},
                        Case{"--match-segments windows:1s:0.25s --match-cost mean-min", 48.0}}) {
    const CliResult r = run_cli(base + " " + c.args, t.dir);
    ASSERT_EQ(r.status, 0) << c.args << "\n" << r.err;
    EXPECT_EQ(number_after(r.out, "\"match_parts\": "), c.parts) << c.args << "\n" << r.out;
    for (const char* method : {"deep-match", "euclidean-match"}) {
      const std::size_t at = r.out.find(std::string("{\"name\": \"") + method + "\", \"p_at_1\": ");
      ASSERT_NE(at, std::string::npos) << method << "\n" << r.out;
      EXPECT_EQ(number_after(r.out, "\"p_at_1\": ", at), 1.0) << method << " " << c.args << "\n" << r.out;
    }
  }
  // Without the option: the automatic segments, as before.
  const CliResult a = run_cli(base, t.dir);
  ASSERT_EQ(a.status, 0) << a.err;
  EXPECT_NE(a.out.find("\"match_segments\": \"auto\", \"match_cost\": \"dtw\", "), std::string::npos) << a.out;
  // Malformed values are usage errors (status 1) that say what is expected.
  for (const char* bad : {"--match-segments windows:1s:30", "--match-segments windows:0s:1s", "--match-segments windows:1.5:1",
                          "--match-segments clip", "--match-cost euclid"}) {
    const CliResult r = run_cli(base + " " + bad, t.dir);
    EXPECT_EQ(r.status, 1) << bad << "\n" << r.err;
    EXPECT_NE(r.err.find(std::string(bad).find("cost") != std::string::npos ? "--match-cost must be" : "--match-segments must be"),
              std::string::npos)
        << bad << "\n" << r.err;
  }
}

// --match-cost reaches the ranking, shown with distances that are exactly 0: P is the first
// 90 frames of 02_01 (a file of its own), listed twice, once in class "a" with the whole
// 02_01 (L) and once in class "b" (E, the same frames as P). Over windows:0.25s:0.25s (30
// frames every 30 at 120 fps) P's three parts are L's first three, so under subsequence P
// lies inside L at cost 0, while whole-sequence DTW and mean-min also pay for L's other nine
// parts (cost > 0). E is P, so every cost puts it at 0 from P and equally far from L as P.
//   query P: dtw and mean-min rank E (0) before L: P@1 0, AP 1/2; subsequence ties E and L
//            at 0: P@1 1/2, AP 3/4 (ties count in expectation, eval/metrics.hpp);
//   query L: P and E tie under every cost: P@1 1/2, AP 3/4;   E has no relevant item: skipped.
// So deep-match is P@1 0.25, mAP 0.625 for dtw and mean-min, and 0.5, 0.75 for subsequence;
// euclidean-match (the same alignment over the parts' features, also exactly 0 between equal
// parts) is the same.
TEST(RetrievalCli, EvalRetrievalMatchCostChangesTheRanking) {
  const Trained& t = trained();
  const fs::path dir = t.dir / "match_cost";
  fs::create_directories(dir);
  {
    std::ifstream in(fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/amc/02_01.amc");
    std::ofstream out(dir / "02_90.amc");
    std::string line;
    // Three header lines, then per frame its number and 29 bone lines.
    for (int i = 0; i < 3 + 90 * 30 && std::getline(in, line); ++i) out << line << "\n";
  }
  fs::copy_file(fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/asf/02.asf", dir / "02.asf", fs::copy_options::overwrite_existing);
  {
    std::ofstream labels(dir / "prefix.tsv");
    labels << "file\tclass\n";
    labels << (dir / "02_90.amc").string() << "\ta\n";
    labels << (fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/amc/02_01.amc").string() << "\ta\n";
    labels << (dir / "02_90.amc").string() << "\tb\n";
  }
  // --fit: the baselines are fitted on the sample's automatic segments, not on these three rows.
  const std::string base = "eval retrieval --model " + t.model + " --labels " + quoted(dir / "prefix.tsv") + " --fit " +
                           sample("cmu/amc") + " --json --match-segments windows:0.25s:0.25s --match-cost ";
  struct Case {
    const char* cost;
    double p_at_1, map;
  };
  for (const Case& c : {Case{"dtw", 0.25, 0.625}, Case{"subsequence", 0.5, 0.75}, Case{"mean-min", 0.25, 0.625}}) {
    const CliResult r = run_cli(base + c.cost, dir);
    ASSERT_EQ(r.status, 0) << c.cost << "\n" << r.err;
    EXPECT_NE(r.out.find(std::string("\"match_cost\": \"") + c.cost + "\", \"match_parts\": 18, "), std::string::npos)
        << r.out;  // 3 + 12 (11 windows and the tail) + 3
    for (const char* method : {"deep-match", "euclidean-match"}) {
      const std::size_t at = r.out.find(std::string("{\"name\": \"") + method + "\", \"p_at_1\": ");
      ASSERT_NE(at, std::string::npos) << method << "\n" << r.out;
      const std::string what = std::string(method) + " " + c.cost;
      EXPECT_EQ(number_after(r.out, "\"queries\": ", at), 2.0) << what << "\n" << r.out;
      EXPECT_NEAR(number_after(r.out, "\"p_at_1\": ", at), c.p_at_1, 1e-6) << what << "\n" << r.out;
      EXPECT_NEAR(number_after(r.out, "\"map\": ", at), c.map, 1e-6) << what << "\n" << r.out;
    }
  }
  const CliResult bad = run_cli(base + "foo", dir);
  EXPECT_EQ(bad.status, 1) << bad.err;
  EXPECT_NE(bad.err.find("deepsig: error: --match-cost must be dtw, subsequence or mean-min, got 'foo'"),
            std::string::npos)
      << bad.err;
}

// Two clips and no --fit: the PCA baseline is fitted on two rows, a rank-1 covariance whose
// rounding noise once overflowed symmetric_eigen's reflector and aborted the command
// ("malloc(): invalid size"; tests/math/test_eigen.cpp has the matrix).
TEST(RetrievalCli, EvalRetrievalOnTwoClipsFitsItsBaselines) {
  const Trained& t = trained();
  const fs::path dir = t.dir / "two_clips";
  fs::create_directories(dir);
  {
    std::ofstream labels(dir / "two.tsv");
    labels << "file\tclass\n";
    labels << (fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/amc/02_01.amc").string() << "\ta\n";
    labels << (fs::path(DEEPSIG_SAMPLE_DIR) / "cmu/amc/02_03.amc").string() << "\ta\n";
  }
  const CliResult r = run_cli("eval retrieval --model " + t.model + " --labels " + quoted(dir / "two.tsv") + " --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::size_t at = r.out.find("{\"name\": \"pcasign\", \"p_at_1\": ");
  ASSERT_NE(at, std::string::npos) << r.out;
  EXPECT_EQ(number_after(r.out, "\"p_at_1\": ", at), 1.0) << r.out;  // the other clip is the only one
}

// --segments windows:LEN:HOP in seconds (train, index, query): each clip resolves them with its
// own frame rate, so at 120 fps windows:1s:0.25s is windows:120:30 (the same model and the
// same database, byte for byte) and at --fps 60 it is windows:60:15. Progress lines print the
// spec as given.
TEST(RetrievalCli, SegmentsInSeconds) {
  const Trained& t = trained();
  const fs::path dir = t.dir / "seconds";
  fs::create_directories(dir);
  const std::string train = "train " + sample("cmu/amc") + " --epochs 1 --finetune 0 --denoiser-epochs 0 --seed 5 ";
  struct Pair {
    std::string seconds, frames, fps;
  };
  for (const Pair& p :
       {Pair{"windows:1s:0.25s", "windows:120:30", ""}, Pair{"windows:1s:0.25s", "windows:60:15", " --fps 60"}}) {
    const std::string fps_name = p.fps.empty() ? "120" : "60";
    const fs::path a = dir / ("s" + fps_name + ".dsm"), b = dir / ("f" + fps_name + ".dsm");
    const CliResult rs = run_cli(train + "--segments " + p.seconds + p.fps + " -o " + quoted(a), dir);
    ASSERT_EQ(rs.status, 0) << rs.err;
    EXPECT_NE(rs.err.find(" clips (" + p.seconds + " segments, positions features)"), std::string::npos) << rs.err;
    const CliResult rf = run_cli(train + "--segments " + p.frames + p.fps + " -o " + quoted(b), dir);
    ASSERT_EQ(rf.status, 0) << rf.err;
    EXPECT_NE(rf.err.find(" clips (" + p.frames + " segments, positions features)"), std::string::npos) << rf.err;
    ASSERT_TRUE(fs::exists(a));
    EXPECT_EQ(number_after(rs.err, "train: "), number_after(rf.err, "train: ")) << rs.err << rf.err;
    EXPECT_GT(number_after(rs.err, "train: "), 0.0) << rs.err;
    EXPECT_TRUE(slurp(a) == slurp(b)) << p.seconds << p.fps << " and " << p.frames << " trained different models";
  }
  // index and query take seconds too.
  const fs::path ds = dir / "s.dsdb", df = dir / "f.dsdb";
  const std::string index = "index --model " + t.model + " " + sample("cmu/amc") + " --segments ";
  CliResult r = run_cli(index + "windows:1s:0.25s -o " + quoted(ds), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find(" clips (windows:1s:0.25s segments), "), std::string::npos) << r.err;
  r = run_cli(index + "windows:120:30 -o " + quoted(df), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(slurp(ds) == slurp(df)) << "windows:1s:0.25s and windows:120:30 indexed different databases";
  const std::string query =
      "query --db " + t.db + " --model " + t.model + " " + sample("cmu/amc/16_15.amc") + " --json --segments ";
  const CliResult qs = run_cli(query + "windows:1s:0.25s", dir);
  ASSERT_EQ(qs.status, 0) << qs.err;
  const CliResult qf = run_cli(query + "windows:120:30", dir);
  ASSERT_EQ(qf.status, 0) << qf.err;
  EXPECT_EQ(qs.out, qf.out);
  EXPECT_EQ(count(qs.out, "\"signature\": "), 12u) << qs.out;  // 471 frames: windows at 0, 30, ..., 330
}

// Malformed windows are usage errors (status 1) that name the flag and say what is wrong.
TEST(RetrievalCli, MalformedSegmentWindowsAreUsageErrors) {
  const Trained& t = trained();
  struct Case {
    const char* spec;
    const char* why;
  };
  const std::string expected = "deepsig: error: --segments must be windows:LEN:HOP with LEN and HOP whole frame counts";
  for (const Case& c : {Case{"windows:1s:3", " (LEN and HOP both in seconds or both in frames)\n"},
                        Case{"windows:0.5:2", " (a frame count is a whole number; seconds take an s suffix)\n"},
                        Case{"windows:0s:1s", " (seconds must be positive, at most 1000000)\n"},
                        Case{"windows:0:30", " (frame counts are 1 to 1000000)\n"}, Case{"windows:1x:2", "\n"}}) {
    const std::string clip = sample("cmu/amc/02_01.amc");
    for (const std::string& cmd : {"train " + clip + " --epochs 1 -o " + quoted(t.dir / "bad.dsm"),
                                   "index --model " + t.model + " " + clip + " -o " + quoted(t.dir / "bad.dsdb"),
                                   "query --db " + t.db + " --model " + t.model + " " + clip}) {
      const CliResult r = run_cli(cmd + " --segments " + c.spec, t.dir);
      EXPECT_EQ(r.status, 1) << cmd << " " << c.spec << "\n" << r.err;
      EXPECT_EQ(r.err.rfind(expected, 0), 0u) << c.spec << "\n" << r.err;
      EXPECT_NE(r.err.find(std::string("got '").append(c.spec).append("'").append(c.why)), std::string::npos)
          << c.spec << "\n" << r.err;
    }
  }
  EXPECT_FALSE(fs::exists(t.dir / "bad.dsm"));
  EXPECT_FALSE(fs::exists(t.dir / "bad.dsdb"));
}

TEST(RetrievalCli, TheSharedCorpusEndToEnd) {
  const char* data = std::getenv("DEEPSIG_DATA");
  if (data == nullptr) GTEST_SKIP() << "DEEPSIG_DATA is not set: the shared corpus run is skipped";
  const auto dir = tmp_dir("corpus");
  const std::string cmu = quoted(fs::path(data) / "cmu/amc");
  const std::string model = quoted(dir / "cmu.dsm"), db = quoted(dir / "cmu.dsdb");
  // Subject 13 has no ASF in the corpus: its three trials are reported and skipped, the
  // commands go on with the other 110 clips and exit with status 2 at the end.
  CliResult r = run_cli("train " + cmu + " --epochs 3 --finetune 1 -o " + model, dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("13_29.amc: error: no ASF found"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("from 110 clips"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("3 files skipped"), std::string::npos) << r.err;
  r = run_cli("index --model " + model + " " + cmu + " -o " + db, dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("from 110 clips"), std::string::npos) << r.err;
  r = run_cli("query --db " + db + " --model " + model + " " + quoted(fs::path(data) / "cmu/amc/09_01.amc") +
                  " --segments clip -k 7",
              dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(count(r.out, ".amc "), 8u) << r.out;  // the query line and 7 results
  std::printf("%s", r.out.c_str());
}
