// Shared by the ASF and AMC tests: a small real-shaped ASF and the corpus location.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "deepsig/error.hpp"

namespace io_test {

// A real-shaped ASF (values from CMU 02.asf) with four bones, a documentation line holding a
// colon, comments, and limits spelled three ways: root (6 DOFs), lhipjoint (none), lfemur (3),
// lowerback (3), lhumerus (rx rz) = 14 values per frame.
inline const char* const kTinyAsf =
    "# AST/ASF file generated using VICON BodyLanguage\n"
    ":version 1.10\n"
    ":name tiny\n"
    ":units\n"
    "  mass 1.0\n"
    "  length 0.45\n"
    "  angle deg\n"
    ":documentation\n"
    "   free text: with a colon inside\n"
    ":root\n"
    "   order TX TY TZ RX RY RZ\n"
    "   axis XYZ\n"
    "   position 1 2 3  \n"
    "   orientation 0 5 0 \n"
    ":bonedata\n"
    "  begin\n"
    "     id 1 \n"
    "     name lhipjoint\n"
    "     direction 0.655637 -0.713449 0.247245 \n"
    "     length 2.52691 \n"
    "     axis 0 0 0  XYZ\n"
    "  end\n"
    "  begin\n"
    "     id 2\n"
    "     name lfemur\n"
    "     direction 0.34202 -0.939693 0\n"
    "     length 7.59371\n"
    "     axis 0 0 20  XYZ\n"
    "    dof rx ry rz\n"
    "    limits (-160.0 20.0)\n"
    "           (-70.0 70.0)\n"
    "           (-60.0 70.0)\n"
    "  end\n"
    "  begin\n"
    "     id 3\n"
    "     name lowerback\n"
    "     direction 0 1 0\n"
    "     length 2\n"
    "     axis 0 0 0 XYZ\n"
    "    dof rx ry rz\n"
    "    limits (-20.0 45.0) (-30.0 30.0) (-30.0 30.0)\n"
    "  end\n"
    "  begin\n"
    "     id 4\n"
    "     name lhumerus\n"
    "     direction 1 0 0\n"
    "     length 5\n"
    "     axis 0 0 -90 XYZ\n"
    "    dof rx rz\n"
    "    limits ( -90 90 )\n"
    "           ( -180 0 )\n"
    "  end\n"
    ":hierarchy\n"
    "  begin\n"
    "    root lhipjoint lowerback\n"
    "    lhipjoint lfemur\n"
    "    lowerback lhumerus\n"
    "  end\n";

/// The corpus root (env DEEPSIG_DATA), or nullopt when the corpus tests should skip.
inline std::optional<std::filesystem::path> corpus() {
  const char* d = std::getenv("DEEPSIG_DATA");
  if (d == nullptr || *d == '\0') return std::nullopt;
  return std::filesystem::path(d);
}

/// `s` with the first `from` replaced by `to` (a test bug if `from` is absent).
inline std::string replace(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << "test bug: '" << from << "' not in the text";
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

/// `lf` (LF line ends) rewritten with "lf", "crlf", "cr" or "mixed" line ends.
inline std::string with_line_ends(const std::string& lf, const std::string& mode) {
  std::string out;
  int n = 0;
  for (const char c : lf) {
    if (c != '\n') {
      out += c;
      continue;
    }
    if (mode == "crlf") out += "\r\n";
    if (mode == "cr") out += "\r";
    if (mode == "mixed") out += (n % 3 == 0) ? "\r\n" : (n % 3 == 1 ? "\n" : "\r");
    ++n;
  }
  return out;
}

/// One malformed file in tests/data/bad and the message its reader must throw (without the
/// path prefix, which the check adds).
struct BadFile {
  const char* file;
  const char* message;
};

/// Reads every file of `cases` from tests/data/bad with `read` and checks the exact
/// parse_error message, `<path>:line:col: error: ...`.
template <class Read>
void expect_bad_files(std::initializer_list<BadFile> cases, Read read) {
  const std::filesystem::path dir = std::filesystem::path(DEEPSIG_TEST_DATA_DIR) / "bad";
  for (const BadFile& c : cases) {
    const std::filesystem::path path = dir / c.file;
    try {
      read(path);
      ADD_FAILURE() << c.file << ": no parse_error";
    } catch (const deepsig::parse_error& e) {
      EXPECT_STREQ(e.what(), (path.string() + c.message).c_str());
    }
  }
}

}  // namespace io_test
