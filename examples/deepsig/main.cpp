// The `deepsig` command: the library's front door for people who have mocap files.
//
//   deepsig info [--json] [--asf FILE] [--fps N] FILE...
//   deepsig convert [--asf FILE] [--fps N] IN OUT
//
// `info` prints, per file, its format, frame count, frame rate, bones, DOFs and duration. An
// AMC file finds its ASF by itself (same folder or a sibling asf/ folder, the ASF whose name
// is the longest `_`-separated prefix of the AMC's name); --asf overrides. A bad file prints
// its `file:line:col: error:` line to stderr, the other files are still processed, and the
// exit status is 2.
//
// `convert` picks the direction from the extensions: .amc -> .bvh, .bvh -> .amc (the ASF is
// written beside the AMC, same name with .asf), and also .amc -> .amc / .bvh -> .bvh
// (rewrites in deepsig's normalized form). For .bvh -> .amc, --asf names the skeleton to
// convert back onto (for example the ASF the BVH was made from): the AMC then uses that
// skeleton's own bones, DOFs and axes. Outputs are replaced atomically.
#include <deepsig/deepsig.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fs = std::filesystem;

namespace {

constexpr const char* kUsage =
    "usage: deepsig info [--json] [--asf FILE] [--fps N] FILE...\n"
    "       deepsig convert [--asf FILE] [--fps N] IN OUT\n"
    "\n"
    "Formats: ASF/AMC (CMU, HDM05; AMC is read at 120 fps unless --fps says otherwise) and BVH.\n"
    "convert chooses the direction from the extensions (.amc <-> .bvh); a BVH converted to\n"
    "AMC gets its ASF written beside it; with --asf FILE the motion is put back onto that\n"
    "skeleton (e.g. the ASF the BVH was made from) in its own DOFs.\n";

struct Options {
  bool json = false;
  std::optional<fs::path> asf;
  double fps = 120.0;
  std::vector<std::string> files;
};

// Lower-case extension without the dot.
std::string extension(const fs::path& p) {
  std::string e = p.extension().string();
  if (!e.empty() && e[0] == '.') e.erase(0, 1);
  for (char& c : e) c = static_cast<char>((c >= 'A' && c <= 'Z') ? c - 'A' + 'a' : c);
  return e;
}

// JSON string literal; bytes that are not printable ASCII are escaped as \u00XX so the output
// is valid JSON even for file names with Latin-1 bytes.
std::string json_string(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20 || c >= 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

struct Loaded {
  std::string format;  // "amc", "bvh" or "asf"
  deepsig::Clip clip;
  fs::path asf;        // the ASF used, for AMC
};

// Skeletons already read, by path: `info` over a folder of AMC files reads each ASF once.
using AsfCache = std::map<fs::path, deepsig::Skeleton>;

const deepsig::Skeleton& cached_asf(const fs::path& path, AsfCache& cache) {
  auto it = cache.find(path);
  if (it == cache.end()) it = cache.emplace(path, deepsig::read_asf(path)).first;
  return it->second;
}

// Loads an AMC (with its ASF), a BVH, or an ASF alone (zero frames).
Loaded load(const fs::path& path, const Options& opt, AsfCache& cache) {
  const std::string ext = extension(path);
  Loaded out;
  if (ext == "bvh") {
    out.format = "bvh";
    out.clip = deepsig::read_bvh(path);
  } else if (ext == "amc") {
    out.format = "amc";
    if (opt.asf) {
      out.asf = *opt.asf;
    } else if (auto found = deepsig::find_asf_for_amc(path)) {
      out.asf = *found;
    } else {
      throw deepsig::io_error(path.string() +
                              ": error: no ASF found for this AMC (looked in its folder and in a "
                              "sibling asf/ folder for the longest '_'-separated prefix of its "
                              "name); pass --asf FILE");
    }
    out.clip.skeleton = cached_asf(out.asf, cache);
    out.clip.motion = deepsig::read_amc(path, out.clip.skeleton, 1.0 / opt.fps);
  } else if (ext == "asf") {
    out.format = "asf";
    out.clip.skeleton = cached_asf(path, cache);
    out.clip.motion = deepsig::Motion(0, out.clip.skeleton.dof_count(), 1.0 / opt.fps);
  } else {
    throw deepsig::io_error(path.string() + ": error: unknown file type '." + ext +
                            "' (expected .amc, .asf or .bvh)");
  }
  return out;
}

int cmd_info(const Options& opt) {
  int status = 0;
  bool first = true;
  AsfCache cache;
  if (opt.json) std::printf("[");
  for (const std::string& file : opt.files) {
    try {
      const Loaded l = load(file, opt, cache);
      const auto& m = l.clip.motion;
      const auto& s = l.clip.skeleton;
      if (opt.json) {
        std::printf("%s\n  {\"file\": %s, \"format\": \"%s\", \"frames\": %zu, \"fps\": %.6g, "
                    "\"bones\": %zu, \"dofs\": %zu, \"duration\": %.6g",
                    first ? "" : ",", json_string(file).c_str(), l.format.c_str(), m.frames(),
                    m.fps(), s.bone_count(), s.dof_count(), m.duration());
        if (!l.asf.empty()) std::printf(", \"asf\": %s", json_string(l.asf.string()).c_str());
        std::printf("}");
        first = false;
      } else {
        std::printf("%s: %s, %zu frames at %.6g fps (%.2f s), %zu bones, %zu DOFs", file.c_str(),
                    l.format.c_str(), m.frames(), m.fps(), m.duration(), s.bone_count(),
                    s.dof_count());
        if (!l.asf.empty()) std::printf(", skeleton %s", l.asf.string().c_str());
        std::printf("\n");
      }
    } catch (const deepsig::error& e) {
      std::fflush(stdout);
      std::fprintf(stderr, "%s\n", e.what());
      status = 2;
    }
  }
  if (opt.json) std::printf("%s]\n", first ? "" : "\n");
  return status;
}

int cmd_convert(const Options& opt) {
  if (opt.files.size() != 2) {
    std::fputs(kUsage, stderr);
    return 1;
  }
  const fs::path in = opt.files[0];
  const fs::path out = opt.files[1];
  try {
    AsfCache cache;
    const Loaded l = load(in, opt, cache);
    const std::string to = extension(out);
    if (to == "bvh") {
      const deepsig::Clip bvh = l.format == "bvh" ? l.clip : deepsig::asf_to_bvh(l.clip.skeleton, l.clip.motion);
      deepsig::save_bvh(out, bvh.skeleton, bvh.motion);
      std::printf("wrote %s (%zu frames, %zu DOFs)\n", out.string().c_str(), bvh.motion.frames(),
                  bvh.motion.dofs());
    } else if (to == "amc") {
      deepsig::Clip amc;
      if (l.format == "bvh" && opt.asf) {
        // Back onto a given ASF (typically the one the BVH was made from): its own DOFs and
        // axes, so the AMC fits that skeleton.
        deepsig::TransferReport report;
        amc = deepsig::bvh_to_asf(l.clip.skeleton, l.clip.motion, deepsig::read_asf(*opt.asf), &report);
        if (report.max_residual_degrees > 0.01) {
          std::fprintf(stderr, "deepsig: warning: %s cannot express all of the motion: up to %.3g degrees "
                       "of joint '%s' (frame %zu) are lost\n", opt.asf->string().c_str(),
                       report.max_residual_degrees, report.worst_joint.c_str(), report.worst_frame + 1);
        }
        for (const std::string& j : report.unmatched_joints) {
          std::fprintf(stderr, "deepsig: warning: joint '%s' moves but %s has no such bone; its motion is dropped\n",
                       j.c_str(), opt.asf->string().c_str());
        }
      } else {
        amc = l.format == "bvh" ? deepsig::bvh_to_asf(l.clip.skeleton, l.clip.motion) : l.clip;
      }
      fs::path asf = out;
      asf.replace_extension(".asf");
      deepsig::save_asf(asf, amc.skeleton);
      deepsig::save_amc(out, amc.skeleton, amc.motion);
      std::printf("wrote %s and %s (%zu frames, %zu DOFs)\n", out.string().c_str(),
                  asf.string().c_str(), amc.motion.frames(), amc.motion.dofs());
    } else {
      std::fprintf(stderr, "%s: error: cannot write '.%s' files (use .bvh or .amc)\n",
                   out.string().c_str(), to.c_str());
      return 1;
    }
  } catch (const deepsig::error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fputs(kUsage, stderr);
    return 1;
  }
  const std::string_view command = argv[1];
  if (command == "-h" || command == "--help" || command == "help") {
    std::fputs(kUsage, stdout);
    return 0;
  }
  Options opt;
  for (int i = 2; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--json") {
      opt.json = true;
    } else if (a == "--asf" && i + 1 < argc) {
      opt.asf = fs::path(argv[++i]);
    } else if (a == "--fps" && i + 1 < argc) {
      char* end = nullptr;
      opt.fps = std::strtod(argv[++i], &end);
      if (end == argv[i] || *end != '\0' || !(opt.fps > 0.0) || opt.fps > 1e6) {
        std::fprintf(stderr, "deepsig: error: --fps needs a positive number, got '%s'\n", argv[i]);
        return 1;
      }
    } else if (a.size() > 1 && a[0] == '-' && a != "-") {
      std::fprintf(stderr, "deepsig: error: unknown option '%s'\n%s", argv[i], kUsage);
      return 1;
    } else {
      opt.files.emplace_back(a);
    }
  }
  if (command == "info") {
    if (opt.files.empty()) {
      std::fputs(kUsage, stderr);
      return 1;
    }
    return cmd_info(opt);
  }
  if (command == "convert") return cmd_convert(opt);
  std::fprintf(stderr, "deepsig: error: unknown command '%s'\n%s", argv[1], kUsage);
  return 1;
}
