// deepsig: a read-only view of a whole file, memory-mapped where the platform allows.
//
// MappedFile is what lets a large index open without being read (index/database.hpp,
// map_database): on POSIX systems open() maps the file with mmap(PROT_READ, MAP_PRIVATE), so
// opening costs a few system calls whatever the size, and the kernel pages in only the bytes a
// caller touches (and may drop them again under memory pressure; they are read back from the
// file). Elsewhere (no <sys/mman.h>) open() falls back to reading the whole file into an owned
// buffer, with the same interface. copy_of() makes an owned copy of bytes already in memory
// (tests, fuzzing), through the same code paths as a real mapping.
//
// The bytes start at an address aligned to kMappedAlignment (64) in every case: a page for
// mmap, an aligned allocation otherwise, so 64-byte aligned offsets inside the file are 64-byte
// aligned in memory and can be read as arrays of uint32.
//
// RAII and move-only: the destructor unmaps (or frees). Share one mapping between several
// owners with std::shared_ptr<const MappedFile>. The view must not be used after the
// MappedFile is destroyed. A file that another process truncates while it is mapped makes
// later reads of the lost pages raise SIGBUS (POSIX semantics); deepsig's own writers never do
// that, they replace files atomically (io/file.hpp), which leaves an existing mapping intact.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <new>
#include <string>
#include <string_view>
#include <utility>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/io/file.hpp"

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#define DEEPSIG_MMAP_POSIX_ 1
#else
#define DEEPSIG_MMAP_POSIX_ 0
#endif

DEEPSIG_BEGIN_NAMESPACE

/// The alignment of MappedFile::data().
inline constexpr std::size_t kMappedAlignment = 64;

/// A whole file (or a copy of some bytes) as one read-only, 64-byte aligned byte view.
class MappedFile {
 public:
  /// An empty view (size 0).
  MappedFile() noexcept = default;

  /// Maps the regular file at `path` read-only (POSIX mmap), or reads it into an owned buffer
  /// where mmap is not available. Throws io_error (`path: error: ...` with the operating
  /// system's reason) if it cannot be opened, is not a regular file, or cannot be mapped.
  /// O(1) on POSIX (no byte of the file is read); allocates only the object.
  [[nodiscard]] static MappedFile open(const std::filesystem::path& path);

  /// An owned, 64-byte aligned copy of `bytes` (is_mapped() false). Allocates bytes.size().
  [[nodiscard]] static MappedFile copy_of(std::string_view bytes);

  MappedFile(MappedFile&& other) noexcept
      : data_(std::exchange(other.data_, nullptr)),
        size_(std::exchange(other.size_, 0)),
        mapped_(std::exchange(other.mapped_, false)) {}
  MappedFile& operator=(MappedFile&& other) noexcept {
    if (this != &other) {
      release();
      data_ = std::exchange(other.data_, nullptr);
      size_ = std::exchange(other.size_, 0);
      mapped_ = std::exchange(other.mapped_, false);
    }
    return *this;
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  ~MappedFile() { release(); }

  /// The first byte (aligned to kMappedAlignment; nullptr when empty).
  [[nodiscard]] const char* data() const noexcept { return static_cast<const char*>(data_); }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] std::string_view bytes() const noexcept { return {data(), size_}; }
  /// True when the bytes are an operating-system mapping of a file (not a copy in memory).
  [[nodiscard]] bool is_mapped() const noexcept { return mapped_; }

 private:
  void release() noexcept {
    if (data_ == nullptr) return;
#if DEEPSIG_MMAP_POSIX_
    if (mapped_) {
      ::munmap(data_, size_);
      data_ = nullptr;
      return;
    }
#endif
    ::operator delete(data_, std::align_val_t{kMappedAlignment});
    data_ = nullptr;
  }

  void* data_ = nullptr;
  std::size_t size_ = 0;
  bool mapped_ = false;
};

inline MappedFile MappedFile::copy_of(std::string_view bytes) {
  MappedFile m;
  if (bytes.empty()) return m;
  m.data_ = ::operator new(bytes.size(), std::align_val_t{kMappedAlignment});
  std::memcpy(m.data_, bytes.data(), bytes.size());
  m.size_ = bytes.size();
  return m;
}

inline MappedFile MappedFile::open(const std::filesystem::path& path) {
#if DEEPSIG_MMAP_POSIX_
  const std::string name = path.string();
  struct stat st {};
  const int fd = detail::open_regular_file(path, name, "map", st);
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > (std::numeric_limits<std::size_t>::max)() / 2) {
    ::close(fd);
    throw io_error(name + ": error: the file is too large to map (" + std::to_string(size) + " bytes)");
  }
  MappedFile m;
  if (size == 0) {
    ::close(fd);
    return m;
  }
  void* p = ::mmap(nullptr, static_cast<std::size_t>(size), PROT_READ, MAP_PRIVATE, fd, 0);
  const int err = errno;
  ::close(fd);  // the mapping keeps the file alive
  if (p == MAP_FAILED) throw io_error(name + ": error: cannot map: " + detail::os_reason(err));
  m.data_ = p;
  m.size_ = static_cast<std::size_t>(size);
  m.mapped_ = true;
  return m;
#else
  return copy_of(read_file(path, ReadOptions{(std::numeric_limits<std::uint64_t>::max)()}));
#endif
}

DEEPSIG_END_NAMESPACE

#undef DEEPSIG_MMAP_POSIX_
