// deepsig: whole-file reading and atomic writing.
//
// Readers take the whole file as one `std::string` and parse a `std::string_view` of it, so
// the parsers never touch a stream in their hot loops. Writers build the file in memory and
// replace the destination atomically: the bytes go to `PATH.tmp-XXXX` in the same folder, are
// flushed, and the temporary is renamed over PATH. A crash at any point leaves either the old
// file or the new one, never a half-written one.
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <string_view>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"

#if defined(__unix__) || defined(__APPLE__)
#include <unistd.h>
#define DEEPSIG_HAVE_FSYNC 1
#endif

DEEPSIG_BEGIN_NAMESPACE

/// Reads a whole file into a string. Throws io_error naming the file and the OS reason.
/// Allocates the file's size once.
inline std::string read_file(const std::filesystem::path& path) {
  std::FILE* f = std::fopen(path.string().c_str(), "rb");
  if (f == nullptr) {
    throw io_error(path.string() + ": error: cannot open: " + std::strerror(errno));
  }
  std::string out;
  char buffer[1 << 16];
  for (;;) {
    const std::size_t n = std::fread(buffer, 1, sizeof buffer, f);
    out.append(buffer, n);
    if (n < sizeof buffer) break;
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw io_error(path.string() + ": error: read failed");
  return out;
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, flush, rename).
/// On failure the destination is untouched, the temporary is removed, and io_error is thrown.
inline void write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  std::random_device rd;
  const std::filesystem::path tmp =
      path.string() + ".tmp-" + std::to_string(static_cast<unsigned>(rd()) & 0xffffffu);
  std::FILE* f = std::fopen(tmp.string().c_str(), "wb");
  if (f == nullptr) {
    throw io_error(path.string() + ": error: cannot create " + tmp.string() + ": " +
                   std::strerror(errno));
  }
  bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  ok = (std::fflush(f) == 0) && ok;
#if defined(DEEPSIG_HAVE_FSYNC)
  ok = (::fsync(::fileno(f)) == 0) && ok;
#endif
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw io_error(path.string() + ": error: write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw io_error(path.string() + ": error: cannot replace: " + ec.message());
  }
}

DEEPSIG_END_NAMESPACE
