// deepsig: whole-file reading and atomic, durable writing.
//
// Readers take the whole file as one `std::string` and parse a `std::string_view` of it, so
// the parsers never touch a stream in their hot loops. read_file accepts only regular files
// (after following symbolic links) of at most ReadOptions::max_bytes (4 GiB unless the caller
// says otherwise): `/dev/zero`, a FIFO or a folder given as an input is refused at once
// instead of growing a string until memory runs out or waiting forever for a writer.
//
// Writers build the file in memory and replace the destination atomically:
//   1. the bytes go to a new temporary file `NAME.tmp-XXXXXXXX` in the destination's folder,
//      created exclusively (POSIX O_EXCL: an existing file or symbolic link of that name is
//      never opened or followed; another name is tried), with the permissions of the file it
//      replaces (or the usual 0666 & ~umask for a new file); NAME is shortened, at a UTF-8
//      character boundary, so that the temporary's name fits in 255 bytes (NAME_MAX);
//   2. the temporary is flushed to the disk (fsync);
//   3. it is renamed over the destination, and the folder is synced so that the rename
//      itself survives a power cut (durable, not only atomic).
// A crash at any point leaves either the old file or the new one, never a half-written one;
// when a step fails the temporary is removed, the destination is untouched and io_error says
// which step failed and why (the operating system's reason, e.g. "No space left on device").
// write_files_atomic does the same for several files that belong together (an ASF and its
// AMC): every temporary is written before any destination is replaced (see its comment for
// the guarantee).
//
// On POSIX systems this uses open/fstat/read/write/fsync/rename; elsewhere a portable
// fallback with std::filesystem and std::ofstream (no O_EXCL, no fsync: atomic rename only).
#pragma once

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#define DEEPSIG_FILE_POSIX 1
#else
#define DEEPSIG_FILE_POSIX 0
#endif

DEEPSIG_BEGIN_NAMESPACE

/// The largest file read_file accepts unless told otherwise: 4 GiB. Far above any motion
/// file, model or index deepsig makes, low enough to fail with a message instead of
/// exhausting memory on a runaway input.
inline constexpr std::uint64_t kDefaultMaxReadBytes = std::uint64_t{4} << 30;

/// What read_file accepts.
struct ReadOptions {
  /// Files larger than this are refused before anything is allocated (and a file that grows
  /// past it while being read is refused too).
  std::uint64_t max_bytes = kDefaultMaxReadBytes;
};

/// Reads a whole regular file into a string.
/// Throws io_error (`path: error: ...`, with the operating system's reason) if the file
/// cannot be opened or read, is not a regular file after following symbolic links (a folder,
/// a device such as /dev/zero, a FIFO, a socket), or is larger than `options.max_bytes`.
/// Never blocks on a FIFO. Allocates the file's size once (plus growth if the file grows).
inline std::string read_file(const std::filesystem::path& path, const ReadOptions& options = {});

/// Writes `bytes` to `path` atomically and durably (see the header comment): exclusive
/// temporary in the same folder, flush, fsync, rename, folder sync. A replaced file keeps its
/// permission bits. Throws io_error naming the file and the OS reason; the destination is then
/// untouched and the temporary removed, except when only the final folder sync fails (the
/// message then says the file was replaced). Refuses to replace something that is not a
/// regular file (a device, a FIFO: renaming over /dev/full would replace the device);
/// replacing a folder fails with the OS reason. A symbolic link at `path` is replaced by the
/// new file (the link's target is left alone).
inline void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

/// One file of write_files_atomic.
struct FileWrite {
  std::filesystem::path path;
  std::string_view bytes;
};

/// Writes several files that belong together (an ASF and the AMC that needs it) so that
/// either all of them are replaced or none is.
///   * Every file's temporary is written and synced first; if any of that fails (a full
///     disk), every temporary is removed and no destination has been touched.
///   * Before the renames, each destination that exists (all but the last) gets a backup
///     hard link `NAME.bak-XXXXXXXX` (a copy where hard links are not available); if the k-th
///     rename fails (e.g. the destination is a folder), the destinations already replaced are
///     restored from their backups (or removed if they did not exist), so the user keeps the
///     old, consistent set; backups are removed at the end.
///   * A crash (power cut) between two renames, a window of a few system calls, can leave
///     the first files new and the rest old; the backups then hold the old content.
/// Each file is written as by write_file_atomic (mode kept, fsync, folder synced). The paths
/// must be distinct. Throws io_error naming the file that failed and the OS reason.
inline void write_files_atomic(std::span<const FileWrite> files);

namespace detail {

/// The operating system's text for an errno value ("No space left on device"); unlike
/// std::strerror, safe to call from several threads.
inline std::string os_reason(int err) { return std::generic_category().message(err); }

/// The longest file name most file systems accept (POSIX NAME_MAX on Linux, macOS, Windows).
inline constexpr std::size_t kMaxFileNameBytes = 255;

/// `target`'s sibling named `NAME<tag><8 hex digits>`, NAME shortened at a UTF-8 character
/// boundary so the whole name fits in kMaxFileNameBytes.
inline std::filesystem::path sibling_name(const std::filesystem::path& target, std::string_view tag,
                                          std::uint32_t random) {
  std::string name = target.filename().string();
  const std::size_t suffix = tag.size() + 8;
  if (name.size() + suffix > kMaxFileNameBytes) {
    std::size_t keep = kMaxFileNameBytes - suffix;
    while (keep > 0 && (static_cast<unsigned char>(name[keep]) & 0xC0u) == 0x80u) --keep;
    name.resize(keep);
  }
  char hex[9];
  std::snprintf(hex, sizeof hex, "%08x", static_cast<unsigned>(random));
  name.append(tag).append(hex, 8);
  return target.parent_path() / name;
}

/// What a file that is not a regular one is, for messages.
inline std::string file_kind(const std::filesystem::file_status& st) {
  namespace fs = std::filesystem;
  switch (st.type()) {
    case fs::file_type::directory: return "a folder";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::fifo: return "a FIFO (named pipe)";
    case fs::file_type::socket: return "a socket";
    default: return "not a regular file";
  }
}

#if DEEPSIG_FILE_POSIX
/// Opens `path` (called `name` in messages) read-only and fstats it into `st`; returns the file
/// descriptor. Throws io_error when it cannot be opened or is not a regular file ("cannot
/// <verb> a folder (deepsig <verb>s regular files only)"). O_NONBLOCK: opening a FIFO must not
/// wait for a writer (it is refused here); it has no effect on a regular file.
inline int open_regular_file(const std::filesystem::path& path, const std::string& name, const char* verb,
                             struct stat& st) {
  int fd = -1;
  do {
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) {
    const int err = errno;
    throw io_error(name + ": error: cannot open: " + os_reason(err));
  }
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throw io_error(name + ": error: cannot open: " + os_reason(err));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    namespace fs = std::filesystem;
    const fs::file_type type = S_ISDIR(st.st_mode)    ? fs::file_type::directory
                               : S_ISCHR(st.st_mode)  ? fs::file_type::character
                               : S_ISBLK(st.st_mode)  ? fs::file_type::block
                               : S_ISFIFO(st.st_mode) ? fs::file_type::fifo
                               : S_ISSOCK(st.st_mode) ? fs::file_type::socket
                                                      : fs::file_type::unknown;
    std::string m = name;
    m.append(": error: cannot ").append(verb).append(" ").append(file_kind(fs::file_status(type)));
    m.append(" (deepsig ").append(verb).append("s regular files only)");
    throw io_error(m);
  }
  return fd;
}
#endif

/// A file of write_files_atomic on its way: its destination, temporary and backup.
struct PendingFile {
  std::filesystem::path target;
  std::filesystem::path temp;
  std::filesystem::path backup;  // empty unless made
  bool target_existed = false;
  bool target_regular = false;
  bool replaced = false;
};

inline void remove_quietly(const std::filesystem::path& p) {
  std::error_code ec;
  std::filesystem::remove(p, ec);
}

#if DEEPSIG_FILE_POSIX

/// Writes all of `bytes` to `fd`, retrying partial writes and EINTR. Returns 0 or the errno.
inline int write_all(int fd, std::string_view bytes) noexcept {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const std::size_t chunk = left < (std::size_t{1} << 30) ? left : (std::size_t{1} << 30);
    const ssize_t n = ::write(fd, p, chunk);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return 0;
}

/// Creates `p` for writing, exclusively: fails with EEXIST (returns -1, errno set) when
/// anything, a symbolic link included, already has that name, so a planted link can never
/// redirect the write. New files get 0666 & ~umask.
inline int open_exclusive(const std::filesystem::path& p) noexcept {
  int fd = -1;
  do {
    fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  } while (fd < 0 && errno == EINTR);
  return fd;
}

/// Syncs the folder holding `file` so a rename in it is durable. Returns 0 or the errno;
/// file systems that cannot sync a folder (EINVAL, ENOTSUP) count as success.
inline int sync_parent_folder(const std::filesystem::path& file) noexcept {
  const std::filesystem::path dir = file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
  const int fd = ::open(dir.c_str(), O_RDONLY | O_CLOEXEC
#if defined(O_DIRECTORY)
                                         | O_DIRECTORY
#endif
  );
  if (fd < 0) return errno == EACCES ? 0 : errno;
  int err = 0;
  if (::fsync(fd) != 0 && errno != EINVAL && errno != ENOTSUP) err = errno;
  ::close(fd);
  return err;
}

#endif

/// Refuses a destination that exists and is neither a regular file nor a folder (renaming
/// over a device would replace the device node; renaming over a folder fails by itself with
/// the OS reason). Sets whether something exists at `target` and whether it is a regular
/// file (the only kind that gets a backup). Throws io_error.
inline void check_destination(PendingFile& pf) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(pf.target, ec);  // follows a symbolic link
  if (ec || !fs::exists(st)) {
    std::error_code ignored;
    pf.target_existed = fs::exists(fs::symlink_status(pf.target, ignored));  // a dangling link
    return;
  }
  pf.target_existed = true;
  pf.target_regular = fs::is_regular_file(st);
  if (pf.target_regular || fs::is_directory(st)) return;
  throw io_error(pf.target.string() + ": error: cannot replace " + file_kind(st) + " with a file");
}

/// Creates, fills and syncs the temporary of `target`. On failure removes it and throws.
inline PendingFile write_temporary(const std::filesystem::path& target, std::string_view bytes) {
  PendingFile pf;
  pf.target = target;
  check_destination(pf);
  std::random_device rd;
#if DEEPSIG_FILE_POSIX
  struct stat st {};
  const bool keep_mode = ::stat(target.c_str(), &st) == 0 && S_ISREG(st.st_mode);
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    pf.temp = sibling_name(target, ".tmp-", static_cast<std::uint32_t>(rd()));
    fd = open_exclusive(pf.temp);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0) {
    const int err = errno;
    throw io_error(target.string() + ": error: cannot create the temporary file " + pf.temp.string() + ": " +
                   os_reason(err));
  }
  int err = 0;
  const char* step = "write failed";
  if (keep_mode && ::fchmod(fd, st.st_mode & 07777) != 0) {
    err = errno;
    step = "cannot keep the permissions of the file it replaces";
  }
  if (err == 0) err = write_all(fd, bytes);
  if (err == 0 && ::fsync(fd) != 0) {
    err = errno;
    step = "flushing to the disk failed";
  }
  if (::close(fd) != 0 && err == 0) {
    err = errno;
    step = "write failed";
  }
  if (err != 0) {
    remove_quietly(pf.temp);
    throw io_error(target.string() + ": error: " + step + ": " + os_reason(err));
  }
#else
  namespace fs = std::filesystem;
  std::error_code ec;
  for (int attempt = 0; attempt < 100; ++attempt) {
    pf.temp = sibling_name(target, ".tmp-", static_cast<std::uint32_t>(rd()));
    if (!fs::exists(fs::symlink_status(pf.temp, ec))) break;
  }
  bool ok = false;
  {
    std::ofstream out(pf.temp, std::ios::binary | std::ios::trunc);
    if (!out) {
      const int err = errno;
      throw io_error(target.string() + ": error: cannot create the temporary file " + pf.temp.string() + ": " +
                     os_reason(err));
    }
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    ok = static_cast<bool>(out);
  }
  if (!ok) {
    const int err = errno;
    remove_quietly(pf.temp);
    throw io_error(target.string() + ": error: write failed: " + os_reason(err));
  }
  if (pf.target_regular) {
    const fs::perms p = fs::status(target, ec).permissions();
    if (!ec) fs::permissions(pf.temp, p, ec);
  }
#endif
  return pf;
}

/// Renames `from` over `to`. Returns 0 or the errno.
inline int rename_over(const std::filesystem::path& from, const std::filesystem::path& to) noexcept {
#if DEEPSIG_FILE_POSIX
  return ::rename(from.c_str(), to.c_str()) == 0 ? 0 : errno;
#else
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  return ec ? (ec.value() != 0 ? ec.value() : EIO) : 0;
#endif
}

/// A backup of `pf.target` (hard link, else copy) so a later failure can restore it.
inline void make_backup(PendingFile& pf) {
  namespace fs = std::filesystem;
  std::random_device rd;
  int err = 0;
  for (int attempt = 0; attempt < 100; ++attempt) {
    pf.backup = sibling_name(pf.target, ".bak-", static_cast<std::uint32_t>(rd()));
    std::error_code ec;
    fs::create_hard_link(pf.target, pf.backup, ec);
    if (!ec) return;
    if (ec == std::errc::file_exists) continue;
    fs::copy_file(pf.target, pf.backup, fs::copy_options::none, ec);
    if (!ec) return;
    err = ec.value();
    if (ec != std::errc::file_exists) break;
  }
  pf.backup.clear();
  throw io_error(pf.target.string() + ": error: cannot make a backup before replacing it: " + os_reason(err));
}

/// Undoes the replacements made so far; returns a note for the message if one failed.
inline std::string roll_back(std::vector<PendingFile>& pending) {
  std::string note;
  for (PendingFile& pf : pending) {
    if (!pf.replaced) continue;
    if (!pf.backup.empty()) {
      if (rename_over(pf.backup, pf.target) == 0) {
        pf.backup.clear();
      } else {
        note += "; restoring " + pf.target.string() + " failed, its old content is in " + pf.backup.string();
        pf.backup.clear();  // keep it on disk: it is the user's data
      }
    } else if (!pf.target_existed) {
      remove_quietly(pf.target);
    }
  }
  return note;
}

}  // namespace detail

inline std::string read_file(const std::filesystem::path& path, const ReadOptions& options) {
  const std::string name = path.string();
  // `size` 0: the file grew past the limit while being read.
  auto too_large = [&](std::uint64_t size) {
    std::string m = name;
    m.append(": error: the file is ");
    if (size != 0) m.append(std::to_string(size)).append(" bytes, ");
    m.append("larger than the limit of ").append(std::to_string(options.max_bytes));
    m.append(" bytes (ReadOptions::max_bytes)");
    return io_error(m);
  };
#if DEEPSIG_FILE_POSIX
  struct stat st {};
  const int fd = detail::open_regular_file(path, name, "read", st);
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > options.max_bytes || size > (std::numeric_limits<std::size_t>::max)() / 2) {
    ::close(fd);
    throw too_large(size);
  }
  std::string out;
  out.resize(static_cast<std::size_t>(size));
  std::size_t have = 0;
  auto read_some = [&](char* into, std::size_t room) {
    for (;;) {
      const ssize_t n = ::read(fd, into, room);
      if (n >= 0) return static_cast<std::size_t>(n);
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      throw io_error(name + ": error: read failed: " + detail::os_reason(err));
    }
  };
  while (have < out.size()) {
    const std::size_t n = read_some(out.data() + have, out.size() - have);
    if (n == 0) break;  // the file shrank
    have += n;
  }
  if (have == out.size()) {
    // The file may be longer than fstat said (it grows, or a /proc-like file reports size 0):
    // read on in chunks, within the limit.
    char chunk[1 << 16];
    for (;;) {
      const std::size_t n = read_some(chunk, sizeof chunk);
      if (n == 0) break;
      if (n > options.max_bytes - have) {
        ::close(fd);
        throw too_large(0);
      }
      out.append(chunk, n);
      have += n;
    }
  }
  ::close(fd);
  out.resize(have);
  return out;
#else
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) {
    throw io_error(name + ": error: cannot open: " + (ec ? ec.message() : detail::os_reason(ENOENT)));
  }
  if (!fs::is_regular_file(st)) {
    throw io_error(name + ": error: cannot read " + detail::file_kind(st) + " (deepsig reads regular files only)");
  }
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > options.max_bytes) throw too_large(size);
  std::FILE* f = std::fopen(name.c_str(), "rb");
  if (f == nullptr) {
    const int err = errno;
    throw io_error(name + ": error: cannot open: " + detail::os_reason(err));
  }
  std::string out;
  char buffer[1 << 16];
  for (;;) {
    const std::size_t n = std::fread(buffer, 1, sizeof buffer, f);
    if (out.size() + n > options.max_bytes) {
      std::fclose(f);
      throw too_large(0);
    }
    out.append(buffer, n);
    if (n < sizeof buffer) break;
  }
  const bool failed = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (failed) throw io_error(name + ": error: read failed: " + detail::os_reason(err));
  return out;
#endif
}

inline void write_files_atomic(std::span<const FileWrite> files) {
  std::vector<detail::PendingFile> pending;
  pending.reserve(files.size());
  // Cleans up whatever is left when an exception leaves this function.
  struct Cleanup {
    std::vector<detail::PendingFile>& p;
    ~Cleanup() {
      for (const detail::PendingFile& pf : p) {
        if (!pf.replaced) detail::remove_quietly(pf.temp);
        if (!pf.backup.empty()) detail::remove_quietly(pf.backup);
      }
    }
  } cleanup{pending};
  // 1. Every temporary first: a full disk fails here, before any destination is touched.
  for (const FileWrite& f : files) pending.push_back(detail::write_temporary(f.path, f.bytes));
  // 2. Backups of the destinations that a later failed rename would have to restore.
  for (std::size_t i = 0; i + 1 < pending.size(); ++i)
    if (pending[i].target_regular) detail::make_backup(pending[i]);
  // 3. The renames; a failure restores the ones done.
  for (detail::PendingFile& pf : pending) {
    const int err = detail::rename_over(pf.temp, pf.target);
    if (err != 0) {
      std::string note = detail::roll_back(pending);
      if (pending.size() > 1) {
        note = " (no file was replaced" + note + ")";
      }
      throw io_error(pf.target.string() + ": error: cannot replace: " + detail::os_reason(err) + note);
    }
    pf.replaced = true;
  }
#if DEEPSIG_FILE_POSIX
  // 4. Make the renames durable (the folders once each; usually one folder).
  std::vector<std::filesystem::path> synced;
  for (const detail::PendingFile& pf : pending) {
    const std::filesystem::path dir = pf.target.parent_path();
    bool done = false;
    for (const auto& d : synced) done = done || d == dir;
    if (done) continue;
    synced.push_back(dir);
    if (const int err = detail::sync_parent_folder(pf.target); err != 0) {
      throw io_error(pf.target.string() + ": error: the file was replaced, but syncing its folder failed: " +
                     detail::os_reason(err));
    }
  }
#endif
}

inline void write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  const FileWrite one{path, bytes};
  write_files_atomic(std::span<const FileWrite>(&one, 1));
}

DEEPSIG_END_NAMESPACE

#undef DEEPSIG_FILE_POSIX
