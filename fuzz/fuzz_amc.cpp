// libFuzzer target for parse_amc with a fixed, real-shaped skeleton (CMU bone names and DOF
// lists, a subset of the bones): any input must either parse or throw deepsig::error (and
// nothing else); whatever parses must survive write_amc -> parse_amc with identical values.
//   clang++ -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -I include fuzz/fuzz_amc.cpp
#include <deepsig/io/amc.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace {

// From CMU 02.asf: root, the left leg and the spine up to the head, the left arm.
const char* const kAsf =
    ":version 1.10\n:name VICON\n:units\n  mass 1.0\n  length 0.45\n  angle deg\n"
    ":root\n   order TX TY TZ RX RY RZ\n   axis XYZ\n   position 0 0 0\n   orientation 0 0 0\n"
    ":bonedata\n"
    "  begin\n     id 1\n     name lhipjoint\n     direction 0.655637 -0.713449 0.247245\n"
    "     length 2.52691\n     axis 0 0 0  XYZ\n  end\n"
    "  begin\n     id 2\n     name lfemur\n     direction 0.34202 -0.939693 0\n     length 7.59371\n"
    "     axis 0 0 20  XYZ\n    dof rx ry rz\n    limits (-160.0 20.0)\n           (-70.0 70.0)\n"
    "           (-60.0 70.0)\n  end\n"
    "  begin\n     id 3\n     name ltibia\n     direction 0.34202 -0.939693 0\n     length 7.28717\n"
    "     axis 0 0 20   XYZ\n    dof rx\n    limits (-10.0 170.0)\n  end\n"
    "  begin\n     id 4\n     name lfoot\n     direction 0.0886837 -0.243657 0.965798\n     length 2.2218\n"
    "     axis -90 7.62852e-016 20   XYZ\n    dof rx rz\n    limits (-45.0 90.0)\n           (-70.0 20.0)\n  end\n"
    "  begin\n     id 5\n     name lowerback\n     direction 0.000882 0.999879 -0.0155\n     length 2.06528\n"
    "     axis 0 0 0  XYZ\n    dof rx ry rz\n    limits (-20.0 45.0)\n           (-30.0 30.0)\n"
    "           (-30.0 30.0)\n  end\n"
    "  begin\n     id 6\n     name lwrist\n     direction 1 0 0\n     length 1.1\n"
    "     axis 0 0 90  XYZ\n    dof ry\n    limits (-180.0 0.0)\n  end\n"
    ":hierarchy\n  begin\n    root lhipjoint lowerback\n    lhipjoint lfemur\n    lfemur ltibia\n"
    "    ltibia lfoot\n    lowerback lwrist\n  end\n";

const deepsig::Skeleton& skeleton() {
  static const deepsig::Skeleton s = deepsig::parse_asf(kAsf, "fuzz.asf");
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  deepsig::Motion m;
  try {
    m = deepsig::parse_amc(text, "fuzz.amc", skeleton());
  } catch (const deepsig::error&) {
    return 0;  // rejected with a message: fine
  }
  const std::string written = deepsig::write_amc(skeleton(), m);
  const deepsig::Motion back = deepsig::parse_amc(written, "written.amc", skeleton());
  if (back.frames() != m.frames() || back.dofs() != m.dofs()) {
    std::fprintf(stderr, "fuzz_amc: round trip changed the shape\n");
    std::abort();
  }
  for (std::size_t i = 0; i < m.values().size(); ++i) {
    if (m.values()[i] != back.values()[i]) {
      std::fprintf(stderr, "fuzz_amc: round trip changed value %zu\n", i);
      std::abort();
    }
  }
  return 0;
}
