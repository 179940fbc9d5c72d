// Shared by the ASF and AMC tests: a small real-shaped ASF and the corpus location.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <optional>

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

}  // namespace io_test
