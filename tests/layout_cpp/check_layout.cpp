// Compiled by run_layout_cpp.cmake against the header `deepsig layout FILE --cpp` printed
// (generated_layout.hpp in the test's build folder), with what the text output of `deepsig
// layout FILE` says the layout holds:
//   DEEPSIG_LAYOUT_TYPE     the struct the header defines
//   EXPECTED_CHANNELS       number of `channel` lines
//   EXPECTED_SIZES          DOFs per channel (3 per `rotations`/`positions` bone, 1 per `dofs`)
//   EXPECTED_JOINTS         joints per channel (`joints` lines)
// At compile time: the struct is a SkeletonLayout with channel joints and velocity weights, its
// data is valid, and its channel count and sizes are those numbers. At run time (argv: the
// motion file, the text layout): make_layout_spec of the struct equals the text layout read by
// read_layout_file (names, DOFs, weights, joints), and the layout binds to the file's skeleton,
// through the compile-time LayoutMap and the run-time BoundLayout alike, to the same columns.
#include "generated_layout.hpp"

#include <deepsig/io/amc.hpp>
#include <deepsig/io/asf.hpp>
#include <deepsig/io/bvh.hpp>
#include <deepsig/io/layout_file.hpp>
#include <deepsig/motion/layout_spec.hpp>

#include <array>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#if !defined(DEEPSIG_LAYOUT_TYPE) || !defined(EXPECTED_CHANNELS) || !defined(EXPECTED_SIZES) || !defined(EXPECTED_JOINTS)
#error "check_layout.cpp needs DEEPSIG_LAYOUT_TYPE, EXPECTED_CHANNELS, EXPECTED_SIZES and EXPECTED_JOINTS"
#endif

using Layout = DEEPSIG_LAYOUT_TYPE;

static_assert(deepsig::SkeletonLayout<Layout>, "the --cpp struct is not a SkeletonLayout");
static_assert(deepsig::HasChannelJoints<Layout>, "the --cpp struct has no channel joints");
static_assert(deepsig::HasVelocityWeights<Layout>, "the --cpp struct has no velocity weights");
static_assert(deepsig::layout_is_valid<Layout>(), "the --cpp struct's data is inconsistent");
static_assert(deepsig::joint_channels_are_valid<Layout>(), "the --cpp struct's joint channels are inconsistent");
static_assert(deepsig::velocity_weights_are_valid<Layout>(), "the --cpp struct's velocity weights are invalid");
static_assert(deepsig::kChannelCount<Layout> == EXPECTED_CHANNELS, "channel count differs from the text layout");

namespace {

constexpr std::array<std::size_t, EXPECTED_CHANNELS> kSizes{EXPECTED_SIZES};
constexpr std::array<std::size_t, EXPECTED_CHANNELS> kJoints{EXPECTED_JOINTS};

consteval bool sizes_match() {
  std::size_t total = 0;
  for (std::size_t c = 0; c < kSizes.size(); ++c) {
    if (deepsig::channel_size<Layout>(c) != kSizes[c]) return false;
    if (Layout::joint_channels[c].size != kJoints[c]) return false;
    total += kSizes[c];
  }
  return total == deepsig::kChannelDofCount<Layout> && total == deepsig::kLayoutDofCount<Layout>;
}
static_assert(sizes_match(), "channel sizes or joint counts differ from the text layout");

// Every channel can be found by its own name at compile time.
consteval bool names_resolve() {
  for (std::size_t c = 0; c < Layout::channels.size(); ++c) {
    if (deepsig::channel_index<Layout>(Layout::channels[c].name) != c) return false;
  }
  return true;
}
static_assert(names_resolve(), "a channel name does not resolve to its own index");

deepsig::Skeleton skeleton_of(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  for (char& ch : ext) ch = static_cast<char>(ch >= 'A' && ch <= 'Z' ? ch - 'A' + 'a' : ch);
  if (ext == ".bvh") return deepsig::read_bvh(file).skeleton;
  if (ext == ".asf") return deepsig::read_asf(file);
  if (ext == ".amc") {
    const auto asf = deepsig::find_asf_for_amc(file);
    if (!asf) throw deepsig::error(file.string() + ": no ASF found for this AMC");
    return deepsig::read_asf(*asf);
  }
  throw deepsig::error(file.string() + ": not a .bvh, .asf or .amc file");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: check_layout MOTION_FILE TEXT_LAYOUT\n");
    return 2;
  }
  try {
    const deepsig::LayoutSpec from_cpp = deepsig::make_layout_spec<Layout>();
    const deepsig::LayoutSpec from_text = deepsig::read_layout_file(argv[2]);
    if (!(from_cpp == from_text)) {
      std::fprintf(stderr, "make_layout_spec of the --cpp struct differs from %s; the struct as a layout file:\n%s", argv[2],
                   deepsig::format_layout(from_cpp).c_str());
      return 1;
    }
    const deepsig::Skeleton sk = skeleton_of(argv[1]);
    const deepsig::LayoutMap<Layout> map(sk);
    const deepsig::BoundLayout bound(from_cpp, sk, true);
    for (std::size_t c = 0; c < deepsig::kChannelCount<Layout>; ++c) {
      const auto a = map.channel_indices(c);
      const auto b = bound.channel_dofs(c);
      if (a.size() != b.size()) {
        std::fprintf(stderr, "channel %zu: LayoutMap has %zu columns, BoundLayout %zu\n", c, a.size(), b.size());
        return 1;
      }
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (a[i] != b[i]) {
          std::fprintf(stderr, "channel %zu DOF %zu: LayoutMap column %u, BoundLayout column %u\n", c, i, a[i], b[i]);
          return 1;
        }
      }
      if (bound.channel_joints(c).size() != kJoints[c]) {
        std::fprintf(stderr, "channel %zu: %zu joints bound, %zu expected\n", c, bound.channel_joints(c).size(), kJoints[c]);
        return 1;
      }
    }
    std::printf("%s: layout '%s' (%zu channels, %zu DOFs) compiles, equals %s and binds to skeleton '%s'\n", argv[1],
                std::string(Layout::name).c_str(), deepsig::kChannelCount<Layout>, deepsig::kLayoutDofCount<Layout>,
                argv[2], sk.name().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
