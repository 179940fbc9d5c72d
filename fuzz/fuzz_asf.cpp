// libFuzzer target for parse_asf: any input must either parse or throw deepsig::error (and
// nothing else); whatever parses must survive write_asf -> parse_asf unchanged.
//   clang++ -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -I include fuzz/fuzz_asf.cpp
#include <deepsig/io/asf.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace {

// Aborts (a crash libFuzzer reports) if two skeletons differ in any field a round trip keeps.
void require_same(const deepsig::Skeleton& a, const deepsig::Skeleton& b) {
  auto check = [](bool ok, const char* what) {
    if (!ok) {
      std::fprintf(stderr, "fuzz_asf: round trip changed %s\n", what);
      std::abort();
    }
  };
  check(a.name() == b.name(), "name");
  check(a.length_unit() == b.length_unit() && a.mass_unit() == b.mass_unit(), "units");
  check(a.joint_count() == b.joint_count() && a.dof_count() == b.dof_count(), "joint or DOF count");
  for (std::size_t i = 0; i < a.joint_count(); ++i) {
    const deepsig::Joint& x = a.joint(i);
    const deepsig::Joint& y = b.joint(i);
    check(x.name == y.name && x.parent == y.parent && x.end_site == y.end_site, "joint identity");
    check(x.offset == y.offset && x.direction == y.direction && x.length == y.length, "joint geometry");
    check(x.axis_degrees == y.axis_degrees && x.axis_order == y.axis_order, "joint axis");
    check(x.dof_count == y.dof_count && x.dofs == y.dofs && x.limits == y.limits, "joint DOFs");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  deepsig::Skeleton s;
  try {
    s = deepsig::parse_asf(text, "fuzz.asf");
  } catch (const deepsig::error&) {
    return 0;  // rejected with a message: fine
  }
  // A parsed skeleton must be writable and read back identically; exceptions here escape
  // and libFuzzer reports them.
  const std::string written = deepsig::write_asf(s);
  const deepsig::Skeleton back = deepsig::parse_asf(written, "written.asf");
  require_same(s, back);
  return 0;
}
