// The deepsig command and the files it reads and writes: inputs that are not regular files,
// outputs that are replaced all or nothing and keep their mode, an ASF that other AMC files
// use, clips that cannot become AMC files, and errors that name the file (and position).
#include "cli/cli_fixtures.hpp"

#include <sys/stat.h>

#include <cstdlib>
#include <fstream>
#include <string>

using namespace cli_test;

namespace {

// Runs `PREFIX; deepsig ARGS` in a shell, at most 60 seconds (a program that waits forever
// for a FIFO's writer fails the test instead of hanging it), with stdout and stderr captured.
CliResult run_shell(const std::string& prefix, const std::string& args, const fs::path& dir) {
  const fs::path out = dir / "stdout.txt";
  const fs::path err = dir / "stderr.txt";
  std::string cmd = prefix;
  cmd.append("; timeout 60 \"").append(DEEPSIG_CLI_PATH).append("\" ").append(args);
  cmd.append(" >\"").append(out.string()).append("\" 2>\"").append(err.string()).append("\"");
  CliResult r;
  const int raw = std::system(cmd.c_str());  // /bin/sh -c CMD
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

void put(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
}

unsigned mode_of(const fs::path& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 ? static_cast<unsigned>(st.st_mode & 07777) : 0u;
}

fs::path sample_path(const std::string& rel) { return fs::path(DEEPSIG_SAMPLE_DIR) / rel; }

// A BVH whose second joint has position channels (ASF allows them only on the root), and one
// whose offsets are finite but too long for an ASF bone length.
constexpr const char* kSlidingBvh =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    "  JOINT Spine\n"
    "  {\n"
    "    OFFSET 0 1 0\n"
    "    CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 1 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.01\n"
    "0 0 0 0 0 0 0 0 0 0 0 0\n"
    "0 0 0 10 0 0 0.5 0 0 0 0 0\n";  // the Spine slides (constant channels would become offsets)

constexpr const char* kHugeBvh =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    "  JOINT Spine\n"
    "  {\n"
    "    OFFSET 0 0 0\n"
    "    CHANNELS 3 Zrotation Yrotation Xrotation\n"
    "    JOINT Neck\n"
    "    {\n"
    "      OFFSET 1e308 1e308 1e308\n"
    "      CHANNELS 3 Zrotation Yrotation Xrotation\n"
    "      End Site\n"
    "      {\n"
    "        OFFSET 0 1 0\n"
    "      }\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 1\n"
    "Frame Time: 0.01\n"
    "0 0 0 0 0 0 0 0 0 0 0 0\n";

constexpr const char* kNoFramesBvh =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    "  JOINT Spine\n"
    "  {\n"
    "    OFFSET 0 1 0\n"
    "    CHANNELS 3 Zrotation Yrotation Xrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 1 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 0\n"
    "Frame Time: 0.01\n";

}  // namespace

// AddressSanitizer reserves terabytes of address space for its shadow memory, so a build with
// it cannot run under `ulimit -v`; such builds cap CPU time instead.
#if defined(__SANITIZE_ADDRESS__)
constexpr const char* kReaderCap = "ulimit -t 60";
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr const char* kReaderCap = "ulimit -t 60";
#else
constexpr const char* kReaderCap = "ulimit -v 4000000";
#endif
#else
constexpr const char* kReaderCap = "ulimit -v 4000000";
#endif

// /dev/zero (through a link), a FIFO and a folder are refused at once with one line each; the
// virtual memory cap makes a reader without the check fail quickly instead of eating RAM.
TEST(CliFiles, InfoRefusesDevicesFifosAndFoldersWithOneLineEach) {
  const auto dir = tmp_dir("files-special");
  fs::create_symlink("/dev/zero", dir / "zero.bvh");
  ASSERT_EQ(mkfifo((dir / "pipe.bvh").c_str(), 0600), 0);
  fs::create_directory(dir / "folder.bvh");
  const CliResult r = run_shell(kReaderCap, "info " + quoted(dir / "zero.bvh") + " " +
                                                          quoted(dir / "pipe.bvh") + " " + quoted(dir / "folder.bvh") +
                                                          " " + sample("cmu/bvh/01_01.bvh"),
                                dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("zero.bvh: error: cannot read a character device"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("pipe.bvh: error: cannot read a FIFO"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("folder.bvh: error: cannot read a folder"), std::string::npos) << r.err;
  EXPECT_EQ(count(r.err, "\n"), 3u) << r.err;
  EXPECT_NE(r.out.find("01_01.bvh: bvh"), std::string::npos) << r.out;  // the good file is still described
}

TEST(CliFiles, ConvertWithTheWrongNumberOfFilesSaysHowMany) {
  const auto dir = tmp_dir("files-args");
  CliResult r = run_cli("convert " + sample("cmu/bvh/01_01.bvh"), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("deepsig: error: convert needs IN and OUT, got 1 file: '"), std::string::npos) << r.err;
  r = run_cli("convert a.bvh b.amc c.amc", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("convert needs IN and OUT, got 3 files: 'a.bvh', 'b.amc', 'c.amc'"), std::string::npos) << r.err;
}

TEST(CliFiles, ABadAsfIsReportedOnceAndEachSkippedAmcIsNamed) {
  const auto dir = tmp_dir("files-bad-asf");
  put(dir / "bad.asf", ":version 1.10\n:bonedata\n  begin\n    id 1\n");
  fs::copy_file(sample_path("cmu/amc/02_01.amc"), dir / "a.amc");
  fs::copy_file(sample_path("cmu/amc/02_01.amc"), dir / "b.amc");
  const CliResult r = run_cli("info --asf " + quoted(dir / "bad.asf") + " " + quoted(dir / "a.amc") + " " +
                                  quoted(dir / "b.amc") + " " + sample("cmu/bvh/01_01.bvh"),
                              dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(count(r.err, "bad.asf:"), 1u) << r.err;
  EXPECT_NE(r.err.find("a.amc: error: skipped: its skeleton"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("b.amc: error: skipped: its skeleton"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("01_01.bvh: bvh"), std::string::npos) << r.out;
}

// What deepsig writes, deepsig reads: a clip without frames is refused, and nothing is written.
TEST(CliFiles, ConvertRefusesToWriteAnAmcWithoutFrames) {
  const auto dir = tmp_dir("files-no-frames");
  put(dir / "empty.bvh", kNoFramesBvh);
  CliResult r = run_cli("convert " + quoted(dir / "empty.bvh") + " " + quoted(dir / "out.amc"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("empty.bvh: error: the clip has no frames, and an AMC file needs at least one frame"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.amc"));
  EXPECT_FALSE(fs::exists(dir / "out.asf"));
  r = run_cli("convert " + sample("cmu/asf/02.asf") + " " + quoted(dir / "out.amc"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("02.asf: error: an ASF alone has no motion"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.amc"));
  // A 0-frame BVH stays a valid BVH.
  r = run_cli("convert " + quoted(dir / "empty.bvh") + " " + quoted(dir / "out.bvh"), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  r = run_cli("info " + quoted(dir / "out.bvh"), dir);
  EXPECT_EQ(r.status, 0) << r.err;
}

// dir/02.asf is the skeleton of every dir/02_*.amc: converting a BVH to dir/02.amc must not
// silently replace it with another skeleton.
TEST(CliFiles, ConvertRefusesToReplaceAnotherSkeletonWithoutForce) {
  const auto dir = tmp_dir("files-force");
  fs::copy_file(sample_path("cmu/asf/02.asf"), dir / "02.asf");
  fs::copy_file(sample_path("cmu/amc/02_01.amc"), dir / "02_01.amc");
  ASSERT_EQ(::chmod((dir / "02.asf").c_str(), 0640), 0);
  const std::string original = slurp(dir / "02.asf");
  CliResult r = run_cli("convert " + sample("cmu/bvh/01_01.bvh") + " " + quoted(dir / "02.amc"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("02.asf: error: exists and holds another skeleton"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir / "02.asf"), original);
  EXPECT_FALSE(fs::exists(dir / "02.amc"));
  r = run_cli("info " + quoted(dir / "02_01.amc"), dir);
  EXPECT_EQ(r.status, 0) << r.err;

  // The same skeleton (a BVH made from this ASF, back onto it): the ASF is left as it is.
  r = run_cli("convert " + quoted(dir / "02_01.amc") + " " + quoted(dir / "x.bvh"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_cli("convert --asf " + quoted(dir / "02.asf") + " " + quoted(dir / "x.bvh") + " " + quoted(dir / "02.amc"),
              dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(slurp(dir / "02.asf"), original);

  // --force replaces it, and the replaced file keeps its mode.
  r = run_cli("convert --force " + sample("cmu/bvh/01_01.bvh") + " " + quoted(dir / "02.amc"), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(slurp(dir / "02.asf"), original);
  EXPECT_EQ(mode_of(dir / "02.asf"), 0640u);
  r = run_cli("info " + quoted(dir / "02.amc"), dir);
  EXPECT_EQ(r.status, 0) << r.err;
}

// OUT.amc cannot be written (it is a folder): OUT.asf is left as it was.
TEST(CliFiles, ConvertThatCannotWriteTheAmcLeavesTheAsfAsItWas) {
  const auto dir = tmp_dir("files-pair-folder");
  fs::copy_file(sample_path("cmu/asf/02.asf"), dir / "out.asf");
  fs::create_directory(dir / "out.amc");
  const std::string original = slurp(dir / "out.asf");
  const CliResult r = run_cli("convert --force " + sample("cmu/bvh/01_01.bvh") + " " + quoted(dir / "out.amc"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("out.amc: error: cannot replace: Is a directory (no file was replaced)"), std::string::npos)
      << r.err;
  EXPECT_EQ(slurp(dir / "out.asf"), original);
  EXPECT_EQ(count(r.err, "\n"), 1u) << r.err;
}

// A full disk (here a file size limit, write() failing with EFBIG) while writing the AMC:
// neither the old ASF nor the old AMC is replaced, and the message gives the OS reason.
TEST(CliFiles, ConvertOnAFullDiskReplacesNeitherFile) {
  const auto dir = tmp_dir("files-pair-full");
  CliResult r = run_cli("convert " + sample("cmu/amc/02_01.amc") + " " + quoted(dir / "x.bvh"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  fs::copy_file(sample_path("cmu/asf/02.asf"), dir / "out.asf");
  fs::copy_file(sample_path("cmu/amc/02_01.amc"), dir / "out.amc");
  const std::string asf = slurp(dir / "out.asf");
  const std::string amc = slurp(dir / "out.amc");
  // 100 blocks of 512 bytes: room for the ASF (about 5 KB), not for the AMC of 2752 frames.
  r = run_shell("ulimit -f 100; trap \"\" XFSZ", "convert --force " + sample("cmu/bvh/01_01.bvh") + " " +
                                                     quoted(dir / "out.amc"),
                dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("out.amc: error: write failed: File too large"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir / "out.asf"), asf);
  EXPECT_EQ(slurp(dir / "out.amc"), amc);
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 5u);  // x.bvh, out.asf, out.amc, stdout.txt, stderr.txt: no temporary left
}

TEST(CliFiles, ConvertToALongFileName) {
  const auto dir = tmp_dir("files-long");
  const std::string name = std::string(246, 'b') + ".bvh";  // 250 bytes
  const CliResult r = run_cli("convert " + sample("cmu/amc/02_01.amc") + " " + quoted(dir / name), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_regular_file(dir / name));
}

// Errors found while converting read like the parsers': file, line and column of the joint.
TEST(CliFiles, ConversionErrorsNameTheFileAndTheJointsLine) {
  const auto dir = tmp_dir("files-convert-errors");
  put(dir / "sliding.bvh", kSlidingBvh);
  put(dir / "huge.bvh", kHugeBvh);
  CliResult r = run_cli("convert " + quoted(dir / "sliding.bvh") + " " + quoted(dir / "o.amc"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("sliding.bvh:9:5: error: joint 'Spine' of skeleton 'Hips': its channel Xposition varies (by 0.5 "
                       "from frame 1 to frame 2), and ASF allows moving positions only on the root"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("bvh_to_asf"), std::string::npos) << r.err;
  r = run_cli("convert " + quoted(dir / "huge.bvh") + " " + quoted(dir / "o.amc"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("huge.bvh:12:7: error: the bone of joint 'Spine' of skeleton 'Hips', up to joint 'Neck', is "
                       "too long: its length overflows"),
            std::string::npos)
      << r.err;
  // A BVH whose joints do not carry the ASF's bone names: reported at the bone in the ASF.
  r = run_cli("convert --asf " + sample("cmu/asf/02.asf") + " " + sample("cmu/bvh/01_01.bvh") + " " +
                  quoted(dir / "o.amc"),
              dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("02.asf:27:11: error: joint 'lfemur' of skeleton 'VICON' has DOFs but skeleton 'Hips' has no "
                       "joint of that name"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("transfer_motion"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o.amc"));
}
