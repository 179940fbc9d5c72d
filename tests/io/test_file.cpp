// Tests of io/file.hpp: read_file refuses what is not a regular file or is too large, and the
// atomic writers keep modes, fit long names, never follow planted links, report the OS reason,
// leave no temporary behind, and replace several files all or none.
#include <deepsig/io/file.hpp>

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using deepsig::FileWrite;
using deepsig::io_error;
using deepsig::read_file;
using deepsig::ReadOptions;
using deepsig::write_file_atomic;
using deepsig::write_files_atomic;

namespace {

fs::path fresh_dir(const std::string& name) {
  fs::path p = fs::path(DEEPSIG_TEST_TMP_DIR) / ("file-" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void put(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
}

std::string get(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The names in `dir`, to check that no temporary or backup is left behind.
std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

// The message of the io_error `f` throws ("" if it throws nothing).
template <class F>
std::string io_error_of(F&& f) {
  try {
    f();
  } catch (const io_error& e) {
    return e.what();
  }
  return "";
}

// Limits the size of files this process may write (RLIMIT_FSIZE), with SIGXFSZ ignored so
// that write() fails with EFBIG ("File too large") as on a full disk; restored on scope exit.
struct FileSizeLimit {
  rlimit old{};
  void (*old_handler)(int) = nullptr;
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &old);
    old_handler = signal(SIGXFSZ, SIG_IGN);
    rlimit now = old;
    now.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &now);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &old);
    signal(SIGXFSZ, old_handler);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;
};

// Small limit: if the regular-file check were missing, reading /dev/zero would stop at 1 MiB
// with the "larger than" error instead of allocating gigabytes.
constexpr ReadOptions kSmall{std::uint64_t{1} << 20};

}  // namespace

TEST(ReadFile, RefusesDevZeroAndALinkToIt) {
  const std::string direct = io_error_of([] { (void)read_file("/dev/zero", kSmall); });
  EXPECT_NE(direct.find("/dev/zero: error: cannot read a character device"), std::string::npos) << direct;
  const fs::path dir = fresh_dir("zero");
  fs::create_symlink("/dev/zero", dir / "zero.bvh");
  const std::string linked = io_error_of([&] { (void)read_file(dir / "zero.bvh", kSmall); });
  EXPECT_NE(linked.find("zero.bvh: error: cannot read a character device"), std::string::npos) << linked;
}

TEST(ReadFile, RefusesAFifoWithoutWaitingForAWriter) {
  const fs::path dir = fresh_dir("fifo");
  ASSERT_EQ(mkfifo((dir / "pipe.amc").c_str(), 0600), 0);
  const std::string m = io_error_of([&] { (void)read_file(dir / "pipe.amc", kSmall); });
  EXPECT_NE(m.find("pipe.amc: error: cannot read a FIFO"), std::string::npos) << m;
}

TEST(ReadFile, RefusesAFolder) {
  const fs::path dir = fresh_dir("folder");
  const std::string m = io_error_of([&] { (void)read_file(dir, kSmall); });
  EXPECT_NE(m.find("error: cannot read a folder"), std::string::npos) << m;
}

TEST(ReadFile, RefusesAFileOverTheLimitAndReadsOneAtIt) {
  const fs::path dir = fresh_dir("limit");
  put(dir / "a.bvh", std::string(100, 'x'));
  const std::string m = io_error_of([&] { (void)read_file(dir / "a.bvh", ReadOptions{99}); });
  EXPECT_NE(m.find("a.bvh: error: the file is 100 bytes, larger than the limit of 99 bytes"), std::string::npos) << m;
  EXPECT_EQ(read_file(dir / "a.bvh", ReadOptions{100}), std::string(100, 'x'));
  EXPECT_EQ(read_file(dir / "a.bvh"), std::string(100, 'x'));
  EXPECT_EQ(deepsig::kDefaultMaxReadBytes, std::uint64_t{4} << 30);
}

// /proc files report size 0 but have content: read on past fstat's size, within the limit.
TEST(ReadFile, ReadsPastAZeroSizeAndStopsAtTheLimit) {
  if (!fs::exists("/proc/self/status")) GTEST_SKIP() << "no /proc";
  EXPECT_NE(read_file("/proc/self/status").find("Name:"), std::string::npos);
  const std::string m = io_error_of([] { (void)read_file("/proc/self/status", ReadOptions{10}); });
  EXPECT_NE(m.find("/proc/self/status: error: the file is larger than the limit of 10 bytes"), std::string::npos) << m;
}

TEST(ReadFile, MissingFileGivesTheReason) {
  const fs::path dir = fresh_dir("missing");
  const std::string m = io_error_of([&] { (void)read_file(dir / "nope.asf"); });
  EXPECT_NE(m.find("nope.asf: error: cannot open: No such file or directory"), std::string::npos) << m;
}

TEST(WriteAll, FullDiskGivesTheReason) {
  const int fd = ::open("/dev/full", O_WRONLY | O_CLOEXEC);
  if (fd < 0) GTEST_SKIP() << "no /dev/full";
  const int err = deepsig::detail::write_all(fd, "some bytes");
  ::close(fd);
  EXPECT_EQ(err, ENOSPC);
  EXPECT_EQ(deepsig::detail::os_reason(err), "No space left on device");
}

TEST(WriteFileAtomic, WriteFailureGivesTheReasonKeepsTheOldFileAndRemovesTheTemporary) {
  const fs::path dir = fresh_dir("efbig");
  put(dir / "m.dsm", "old");
  std::string m;
  {
    const FileSizeLimit limit(16);
    m = io_error_of([&] { write_file_atomic(dir / "m.dsm", std::string(1000, 'n')); });
  }
  EXPECT_NE(m.find("m.dsm: error: write failed: File too large"), std::string::npos) << m;
  EXPECT_EQ(get(dir / "m.dsm"), "old");
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"m.dsm"});
}

TEST(WriteFileAtomic, MissingFolderGivesTheReason) {
  const fs::path dir = fresh_dir("nofolder");
  const std::string m = io_error_of([&] { write_file_atomic(dir / "sub" / "x.asf", "x"); });
  EXPECT_NE(m.find("No such file or directory"), std::string::npos) << m;
}

TEST(WriteFileAtomic, KeepsTheModeOfTheFileItReplaces) {
  const fs::path dir = fresh_dir("mode");
  put(dir / "a.asf", "old");
  ASSERT_EQ(::chmod((dir / "a.asf").c_str(), 0640), 0);
  write_file_atomic(dir / "a.asf", "new");
  struct stat st {};
  ASSERT_EQ(::stat((dir / "a.asf").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
  EXPECT_EQ(get(dir / "a.asf"), "new");
  ASSERT_EQ(::chmod((dir / "a.asf").c_str(), 0604), 0);
  write_file_atomic(dir / "a.asf", "newer");
  ASSERT_EQ(::stat((dir / "a.asf").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0604u);
}

TEST(WriteFileAtomic, LongFileNameFitsTheTemporaryInNameMax) {
  const fs::path dir = fresh_dir("long");
  const std::string name = std::string(246, 'a') + ".amc";  // 250 bytes
  write_file_atomic(dir / name, "frames");
  EXPECT_EQ(get(dir / name), "frames");
  EXPECT_EQ(names_in(dir), std::vector<std::string>{name});
  // The temporary's name is cut at a character boundary, never inside a UTF-8 sequence.
  const std::string accents = std::string(1, 'x') + [] {
    std::string s;
    for (int i = 0; i < 125; ++i) s += "\xc3\xa9";  // U+00E9, 2 bytes each: 255 bytes in all
    return s;
  }() + ".amc";
  const fs::path t = deepsig::detail::sibling_name(dir / accents, ".tmp-", 0xabcdef12u);
  const std::string tn = t.filename().string();
  EXPECT_LE(tn.size(), 255u);
  EXPECT_EQ(tn.substr(tn.size() - 13), ".tmp-abcdef12");
  const std::string kept = tn.substr(0, tn.size() - 13);
  EXPECT_EQ(accents.compare(0, kept.size(), kept), 0);
  EXPECT_EQ(kept.size() % 2, 1u);  // 'x' plus whole 2-byte characters
  write_file_atomic(dir / accents, "e");
  EXPECT_EQ(get(dir / accents), "e");
}

TEST(WriteFileAtomic, TemporaryIsCreatedExclusivelyAndNeverFollowsAPlantedLink) {
  const fs::path dir = fresh_dir("excl");
  put(dir / "victim", "precious");
  fs::create_symlink(dir / "victim", dir / "planted.tmp-00000000");
  const int fd = deepsig::detail::open_exclusive(dir / "planted.tmp-00000000");
  const int err = errno;
  if (fd >= 0) ::close(fd);
  EXPECT_LT(fd, 0);
  EXPECT_EQ(err, EEXIST);
  EXPECT_EQ(get(dir / "victim"), "precious");
  put(dir / "plain.tmp-00000001", "also precious");
  EXPECT_LT(deepsig::detail::open_exclusive(dir / "plain.tmp-00000001"), 0);
  EXPECT_EQ(get(dir / "plain.tmp-00000001"), "also precious");
}

TEST(WriteFileAtomic, RefusesToReplaceAFifoOrDevice) {
  const fs::path dir = fresh_dir("fifo-out");
  ASSERT_EQ(mkfifo((dir / "out.bvh").c_str(), 0600), 0);
  const std::string m = io_error_of([&] { write_file_atomic(dir / "out.bvh", "x"); });
  EXPECT_NE(m.find("out.bvh: error: cannot replace a FIFO (named pipe) with a file"), std::string::npos) << m;
  EXPECT_TRUE(fs::is_fifo(dir / "out.bvh"));
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"out.bvh"});
}

TEST(WriteFileAtomic, ReplacingAFolderFailsWithTheReason) {
  const fs::path dir = fresh_dir("dir-out");
  fs::create_directory(dir / "out.amc");
  const std::string m = io_error_of([&] { write_file_atomic(dir / "out.amc", "x"); });
  EXPECT_NE(m.find("out.amc: error: cannot replace: Is a directory"), std::string::npos) << m;
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"out.amc"});
}

TEST(WriteFilesAtomic, SecondRenameFailingRestoresTheFirstFile) {
  const fs::path dir = fresh_dir("pair-rename");
  put(dir / "o.asf", "old skeleton");
  ASSERT_EQ(::chmod((dir / "o.asf").c_str(), 0600), 0);
  fs::create_directory(dir / "o.amc");  // the rename over it fails
  const std::vector<FileWrite> files{{dir / "o.asf", "new skeleton"}, {dir / "o.amc", "new motion"}};
  const std::string m = io_error_of([&] { write_files_atomic(files); });
  EXPECT_NE(m.find("o.amc: error: cannot replace: Is a directory (no file was replaced)"), std::string::npos) << m;
  EXPECT_EQ(get(dir / "o.asf"), "old skeleton");
  struct stat st {};
  ASSERT_EQ(::stat((dir / "o.asf").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0600u);
  EXPECT_EQ(names_in(dir), (std::vector<std::string>{"o.amc", "o.asf"}));
}

TEST(WriteFilesAtomic, SecondRenameFailingRemovesAFirstFileThatDidNotExist) {
  const fs::path dir = fresh_dir("pair-new");
  fs::create_directory(dir / "o.amc");
  const std::vector<FileWrite> files{{dir / "o.asf", "new skeleton"}, {dir / "o.amc", "new motion"}};
  EXPECT_THROW(write_files_atomic(files), io_error);
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"o.amc"});
}

TEST(WriteFilesAtomic, FullDiskOnTheSecondFileReplacesNeither) {
  const fs::path dir = fresh_dir("pair-full");
  put(dir / "o.asf", "old skeleton");
  put(dir / "o.amc", "old motion");
  std::string m;
  const std::string motion(1000, 'm');  // outlives the FileWrite that views it
  {
    const FileSizeLimit limit(64);
    const std::vector<FileWrite> files{{dir / "o.asf", "new skeleton"}, {dir / "o.amc", motion}};
    m = io_error_of([&] { write_files_atomic(files); });
  }
  EXPECT_NE(m.find("o.amc: error: write failed: File too large"), std::string::npos) << m;
  EXPECT_EQ(get(dir / "o.asf"), "old skeleton");
  EXPECT_EQ(get(dir / "o.amc"), "old motion");
  EXPECT_EQ(names_in(dir), (std::vector<std::string>{"o.amc", "o.asf"}));
}

TEST(WriteFilesAtomic, ReplacesBothAndLeavesNoBackup) {
  const fs::path dir = fresh_dir("pair-ok");
  put(dir / "o.asf", "old skeleton");
  put(dir / "o.amc", "old motion");
  const std::vector<FileWrite> files{{dir / "o.asf", "new skeleton"}, {dir / "o.amc", "new motion"}};
  write_files_atomic(files);
  EXPECT_EQ(get(dir / "o.asf"), "new skeleton");
  EXPECT_EQ(get(dir / "o.amc"), "new motion");
  EXPECT_EQ(names_in(dir), (std::vector<std::string>{"o.amc", "o.asf"}));
}
