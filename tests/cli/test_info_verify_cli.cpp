// `deepsig info DB` opens a database mapped (format version 2: the header, clip table and section
// bounds are checked, the checksum is not), and `deepsig info --verify DB` reads and checks the
// whole file, checksum included, for versions 1 and 2: "OK" and exit 0, or the error and exit 2.
#include "cli/cli_fixtures.hpp"

#include <deepsig/index/database.hpp>

#include <string>
#include <vector>

namespace {

using cli_test::quoted;
using cli_test::run_cli;

deepsig::MotionDatabase small_db() {
  deepsig::MotionDatabase db(5, 32, {"left_arm", "right_arm", "left_leg", "right_leg", "torso"});
  std::vector<deepsig::FrameRange> ranges;
  std::vector<std::uint32_t> words;
  for (std::uint32_t s = 0; s < 21; ++s) {
    ranges.push_back({s, s + 10});
    for (std::uint32_t w = 0; w < 5; ++w) words.push_back(0x9E3779B9u * (s * 5u + w + 1u));
  }
  db.add_clip({"clips/a.amc", 120.0, 40}, ranges, words);
  return db;
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(InfoVerifyCli, IntactFilesOfBothVersionsVerify) {
  const fs::path dir = cli_test::tmp_dir("info-verify-ok");
  const fs::path v2 = dir / "v2.dsdb";
  deepsig::save_database(small_db(), v2);
  cli_test::CliResult r = run_cli("info " + quoted(v2), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("deepsig database (format 2), 21 segments in 1 clips"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bytes mapped"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("OK"), std::string::npos) << r.out;

  r = run_cli("info --verify " + quoted(v2), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find(v2.string() + ": OK (checksum and contents verified)"), std::string::npos) << r.out;

  const fs::path v1 = fs::path(DEEPSIG_TEST_DATA_DIR) / "database_v1.dsdb";
  r = run_cli("info --verify " + quoted(v1), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find(": OK (checksum and contents verified)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("deepsig database (format 1), 5 segments in 3 clips"), std::string::npos) << r.out;

  r = run_cli("info --json --verify " + quoted(v2), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\"version\": 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"verified\": true"), std::string::npos) << r.out;
}

TEST(InfoVerifyCli, ChecksumIsCheckedByVerifyOnly) {
  const fs::path dir = cli_test::tmp_dir("info-verify-bad");
  std::string bytes = deepsig::serialize_database(small_db());
  bytes[400] = static_cast<char>(bytes[400] ^ 0x04);  // a signature byte; the checksum is not updated
  const fs::path bad = dir / "bad.dsdb";
  write_bytes(bad, bytes);
  // Plain info opens mapped and does not read the signatures: it still describes the file.
  cli_test::CliResult r = run_cli("info " + quoted(bad), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("21 segments"), std::string::npos) << r.out;
  // --verify reads everything and reports the mismatch.
  r = run_cli("info --verify " + quoted(bad), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out.find("OK"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find(bad.string() + ": error: at byte 20: checksum mismatch"), std::string::npos) << r.err;

  // A truncated file fails both ways (the mapped open checks the size and the sections).
  const fs::path cut = dir / "cut.dsdb";
  write_bytes(cut, bytes.substr(0, bytes.size() - 64));
  r = run_cli("info " + quoted(cut), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
  r = run_cli("info --verify " + quoted(cut), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
}

}  // namespace
