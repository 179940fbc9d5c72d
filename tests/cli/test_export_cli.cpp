// `deepsig export` and `deepsig import` on a database of the sample clips: FAISS IndexBinaryFlat
// and NumPy files that hold the database's codes, and back into a database (issue 11).
#include "cli/cli_fixtures.hpp"

#include <deepsig/io/faiss.hpp>

#include <string>

using namespace cli_test;

namespace {

// One trained sample per test process (ctest runs each test in its own process).
const TrainedSample& sample_db() {
  static const TrainedSample x = train_sample("export");
  return x;
}

fs::path db_path() { return sample_db().dir / "m.dsdb"; }

}  // namespace

TEST(ExportCli, FaissAndNpyHoldTheDatabaseCodes) {
  const TrainedSample& x = sample_db();
  const fs::path dir = tmp_dir("export-both");
  const CliResult r = run_cli("export --faiss " + quoted(dir / "m.index") + " --npy " + quoted(dir / "m") + " " + x.db, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find("wrote " + (dir / "m.index").string() + ": FAISS IndexBinaryFlat, d = 160, "), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("codes of 20 bytes (5 x 32 bits)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find((dir / "m.codes.npy").string() + " (uint8, shape ("), std::string::npos) << r.err;
  const deepsig::MotionDatabase db = deepsig::load_database(db_path());
  const deepsig::BinaryCodes codes = deepsig::database_codes(db);
  EXPECT_EQ(slurp(dir / "m.index"), deepsig::serialize_faiss_binary_flat(db));
  EXPECT_EQ(deepsig::load_faiss_binary_flat(dir / "m.index"), codes);
  EXPECT_EQ(deepsig::load_npy_export(dir / "m"), codes);
  EXPECT_EQ(slurp(dir / "m.codes.npy").size(), 128 + 20 * db.size());  // a 128-byte header, then the codes
  EXPECT_EQ(slurp(dir / "m.ids.npy").size(), 128 + 8 * db.size());
}

TEST(ExportCli, ImportLikeGivesBackTheSameDatabase) {
  const TrainedSample& x = sample_db();
  const fs::path dir = tmp_dir("export-like");
  CliResult r = run_cli("export --faiss " + quoted(dir / "m.index") + " --npy " + quoted(dir / "m") + " " + x.db, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("import --faiss " + quoted(dir / "m.index") + " --like " + x.db + " -o " + quoted(dir / "f.dsdb"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("wrote " + (dir / "f.dsdb").string() + ": "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("clips, frames and model from"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir / "f.dsdb"), slurp(db_path())) << "the same file, byte for byte";
  r = run_cli("import --npy " + quoted(dir / "m") + " --like " + x.db + " -o " + quoted(dir / "n.dsdb"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(slurp(dir / "n.dsdb"), slurp(db_path()));
  // The imported database answers queries like the original.
  const std::string clip = sample("cmu/amc/16_15.amc");
  const CliResult a = run_cli("query --db " + x.db + " --model " + x.model + " " + clip + " -k 3 --json", dir);
  const CliResult b = run_cli("query --db " + quoted(dir / "f.dsdb") + " --model " + x.model + " " + clip + " -k 3 --json", dir);
  EXPECT_EQ(a.status, 0) << a.err;
  EXPECT_EQ(b.status, 0) << b.err;
  EXPECT_FALSE(a.out.empty());
  EXPECT_EQ(b.out, a.out);
}

TEST(ExportCli, ImportWithoutLikeMakesOneSyntheticClip) {
  const TrainedSample& x = sample_db();
  const fs::path dir = tmp_dir("export-plain");
  CliResult r = run_cli("export --faiss " + quoted(dir / "m.index") + " " + x.db, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("import --faiss " + quoted(dir / "m.index") + " -o " + quoted(dir / "p.dsdb"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("in 1 clip, 4 x 40-bit signatures"), std::string::npos) << r.err;
  r = run_cli("import --faiss " + quoted(dir / "m.index") + " --shape 5x32 --fps 30 -o " + quoted(dir / "s.dsdb"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const deepsig::MotionDatabase db = deepsig::load_database(db_path());
  const deepsig::MotionDatabase s = deepsig::load_database(dir / "s.dsdb");
  ASSERT_EQ(s.size(), db.size());
  EXPECT_EQ(s.clip_count(), 1u);
  EXPECT_EQ(s.clip(0).fps, 30.0);
  EXPECT_EQ(s.clip(0).frames, db.size());
  EXPECT_EQ(s.channel_names()[4], "c4");
  for (std::size_t i = 0; i < db.size(); ++i) EXPECT_EQ(s.signature_words(i), db.signature_words(i)) << i;
  r = run_cli("info " + quoted(dir / "s.dsdb"), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find(std::to_string(db.size()) + " segments in 1 clips, 5 x 32-bit signatures"), std::string::npos)
      << r.out;
}

TEST(ExportCli, UsageAndInputErrors) {
  const TrainedSample& x = sample_db();
  const fs::path dir = tmp_dir("export-errors");
  // Usage errors: status 1, the message and the usage text.
  for (const std::string& args :
       {std::string("export ") + x.db, std::string("export --faiss a.index"),
        "export --faiss a.index " + x.db + " " + x.db, std::string("import --faiss a.index"),
        std::string("import -o b.dsdb"), std::string("import --faiss a.index --npy p -o b.dsdb"),
        std::string("import --faiss a.index --shape 5y32 -o b.dsdb"),
        std::string("import --faiss a.index --shape 65x1 -o b.dsdb"),
        "import --faiss a.index --like " + x.db + " --shape 5x32 -o b.dsdb"}) {
    const CliResult r = run_cli(args, dir);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
    EXPECT_EQ(r.err.rfind("deepsig: error: ", 0), 0u) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("usage: deepsig"), std::string::npos) << args;
  }
  // Input errors: status 2, one line naming the file.
  auto one_line = [&](const std::string& args, const std::string& what) {
    const CliResult r = run_cli(args, dir);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_EQ(count(r.err, "\n"), 1u) << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << args << "\n" << r.err;
  };
  one_line("export --faiss " + quoted(dir / "a.index") + " " + quoted(dir / "missing.dsdb"), "missing.dsdb: error: cannot open");
  EXPECT_FALSE(fs::exists(dir / "a.index"));
  {
    std::ofstream(dir / "cut.index", std::ios::binary) << deepsig::serialize_faiss_binary_flat(deepsig::load_database(db_path())).substr(0, 40);
  }
  one_line("import --faiss " + quoted(dir / "cut.index") + " -o " + quoted(dir / "b.dsdb"),
           "cut.index: error: at byte 25: truncated: the code vector says");
  {
    std::ofstream(dir / "db.index", std::ios::binary) << slurp(db_path());
  }
  one_line("import --faiss " + quoted(dir / "db.index") + " -o " + quoted(dir / "b.dsdb"),
           "db.index: error: at byte 0: not a FAISS IndexBinaryFlat file (its fourcc is \"DSIG\"");
  // Codes of another database: the counts must match.
  deepsig::MotionDatabase small(5, 32, {"a", "b", "c", "d", "e"});
  const deepsig::FrameRange one[1] = {{0, 0}};
  const std::uint32_t words[5] = {1, 2, 3, 4, 5};
  (void)small.add_clip({"x.bvh", 30.0, 1}, one, words);
  deepsig::save_faiss_binary_flat(small, dir / "small.index");
  one_line("import --faiss " + quoted(dir / "small.index") + " --like " + x.db + " -o " + quoted(dir / "b.dsdb"),
           "small.index: error: 1 codes, the database has ");
  EXPECT_FALSE(fs::exists(dir / "b.dsdb")) << "nothing is written on an error";
}
