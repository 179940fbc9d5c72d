// libFuzzer target for the BVH reader and writer.
//
// Any input either parses or throws deepsig::error (anything else escaping, a crash, a hang,
// a leak or a sanitizer report is a bug). When it parses, writing it and parsing the result
// must succeed and reproduce the skeleton and every motion value exactly: the writer accepts
// everything the reader produces, and the shortest round-trip numbers lose nothing.
//
// Build: clang++ -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -I include fuzz/fuzz_bvh.cpp
#include <deepsig/io/bvh.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace {

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_bvh: round trip broke: %s\n", what);
  std::abort();
}

// Bit-level comparison would also distinguish -0 from 0; to_chars writes "-0", so even the
// sign of zero survives, and == plus signbit checks it.
bool same_value(double a, double b) { return a == b && std::signbit(a) == std::signbit(b); }

void check_same(const deepsig::Clip& a, const deepsig::Clip& b) {
  const deepsig::Skeleton& s = a.skeleton;
  const deepsig::Skeleton& t = b.skeleton;
  if (s.name() != t.name()) fail("skeleton name");
  if (s.joint_count() != t.joint_count() || s.dof_count() != t.dof_count()) fail("joint or DOF count");
  for (std::size_t i = 0; i < s.joint_count(); ++i) {
    const deepsig::Joint& x = s.joint(i);
    const deepsig::Joint& y = t.joint(i);
    if (x.name != y.name || x.parent != y.parent || x.end_site != y.end_site) fail("joint identity");
    if (!same_value(x.offset.x, y.offset.x) || !same_value(x.offset.y, y.offset.y) ||
        !same_value(x.offset.z, y.offset.z)) {
      fail("offset");
    }
    if (x.dof_count != y.dof_count) fail("joint DOF count");
    for (std::uint8_t k = 0; k < x.dof_count; ++k)
      if (x.dofs[k] != y.dofs[k]) fail("DOF kind");
  }
  if (a.motion.frames() != b.motion.frames() || a.motion.dofs() != b.motion.dofs()) fail("motion shape");
  if (!same_value(a.motion.frame_time(), b.motion.frame_time())) fail("frame time");
  const auto va = a.motion.values();
  const auto vb = b.motion.values();
  for (std::size_t i = 0; i < va.size(); ++i)
    if (!same_value(va[i], vb[i])) fail("motion value");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  deepsig::Clip clip;
  try {
    clip = deepsig::parse_bvh(text, "fuzz.bvh");
  } catch (const deepsig::error&) {
    return 0;
  }
  // Outside the try: the writer and the second parse must not throw at all.
  const std::string written = deepsig::write_bvh(clip.skeleton, clip.motion);
  const deepsig::Clip again = deepsig::parse_bvh(written, "written.bvh");
  check_same(clip, again);
  return 0;
}
