// `deepsig info` and `deepsig convert`.
#include "cli.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <new>

namespace cli {

namespace {

double fps_option(const Args& a) { return a.number("fps", 120.0, 1e-6, 1e6); }

std::optional<fs::path> asf_option(const Args& a) {
  if (const auto v = a.value("asf")) return fs::path(*v);
  return std::nullopt;
}

// The first 8 bytes of a file (empty if it cannot be read or is shorter). Only regular files
// are opened: opening a FIFO would wait for a writer (read_file then refuses it with a message).
std::string magic_of(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return {};
  std::FILE* f = std::fopen(p.string().c_str(), "rb");
  if (f == nullptr) return {};
  char buf[8];
  const std::size_t n = std::fread(buf, 1, 8, f);
  std::fclose(f);
  return n == 8 ? std::string(buf, 8) : std::string();
}

std::string channel_list(const deepsig::Model& m) {
  std::string s;
  for (std::size_t c = 0; c < m.channels(); ++c) {
    const auto& ch = m.layout().channels[c];
    if (c) s += ", ";
    s += ch.name + " (" + std::to_string(ch.dofs.size()) + " DOFs, " + std::to_string(ch.joints.size()) + " joints)";
  }
  return s;
}

void info_model(const std::string& file, bool json, bool& first) {
  const deepsig::Model m = deepsig::read_model(file);
  const std::uint32_t fp = deepsig::model_fingerprint(m);
  const std::uint32_t version = deepsig::model_file_version(m);
  const std::vector<std::string>& ends = m.layout().size_joints;
  const std::string size_rule =
      ends.empty() ? std::string("rest-pose height") : "rest-pose bone chain " + ends[0] + " to " + ends[1];
  const std::string kernels = m.training_kernel_set().empty() ? std::string("not recorded") : m.training_kernel_set();
  std::string denoiser = "none";
  if (m.has_denoiser()) {
    const auto& d = m.denoiser();
    denoiser = std::to_string(d.visible()) + "-" + std::to_string(d.hidden()) + " top RBM, " +
               (d.trained() ? std::to_string(d.options().epochs) + " epochs" : std::string("untrained"));
  }
  if (json) {
    std::printf("%s\n  {\"file\": %s, \"format\": \"model\", \"version\": %u, \"layout\": %s, \"channels\": [", first ? "" : ",",
                json_string(file).c_str(), version, json_string(m.layout().name).c_str());
    for (std::size_t c = 0; c < m.channels(); ++c) {
      std::printf("%s%s", c ? ", " : "", json_string(m.layout().channels[c].name).c_str());
    }
    std::printf("], \"features\": \"%s\", \"frames\": %u, \"layers\": \"%s\", \"bits\": %zu, \"trained\": %s, "
                "\"size_joints\": %s, \"seed\": %llu, \"fingerprint\": \"%s\", \"training_kernel_set\": %s, "
                "\"denoiser\": ",
                std::string(deepsig::feature_kind_name(m.features().kind)).c_str(), m.features().frames,
                m.layers_string().c_str(), m.signature_bits(), m.trained() ? "true" : "false",
                ends.empty() ? "null" : ("[" + json_string(ends[0]) + ", " + json_string(ends[1]) + "]").c_str(),
                static_cast<unsigned long long>(m.options().seed), hex32(fp).c_str(),
                m.training_kernel_set().empty() ? "null" : json_string(m.training_kernel_set()).c_str());
    if (m.has_denoiser()) {
      std::printf("{\"visible\": %zu, \"hidden\": %zu, \"trained\": %s, \"epochs\": %u}}", m.denoiser().visible(),
                  m.denoiser().hidden(), m.denoiser().trained() ? "true" : "false", m.denoiser().options().epochs);
    } else {
      std::printf("null}");
    }
  } else {
    std::printf("%s: deepsig model (format %u), layout %s: %s; features %s x %u frames (size: %s); layers %s, %zu-bit "
                "signatures; %s, seed %llu, %u epochs (Gaussian layer) / %u (binary), fine-tuning %u epochs; "
                "trained with the %s kernels; denoiser %s; fingerprint %s\n",
                file.c_str(), version, m.layout().name.c_str(), channel_list(m).c_str(),
                std::string(deepsig::feature_kind_name(m.features().kind)).c_str(), m.features().frames,
                size_rule.c_str(), m.layers_string().c_str(), m.signature_bits(), m.trained() ? "trained" : "untrained",
                static_cast<unsigned long long>(m.options().seed), m.options().layers.gaussian.epochs,
                m.options().layers.bernoulli.epochs, m.options().finetune.epochs, kernels.c_str(), denoiser.c_str(),
                hex32(fp).c_str());
  }
  first = false;
}

// The format version of a database file (bytes 8..11, little-endian; 0 if unreadable).
unsigned database_version_of(const fs::path& p) {
  std::FILE* f = std::fopen(p.string().c_str(), "rb");
  if (f == nullptr) return 0;
  unsigned char buf[12];
  const std::size_t n = std::fread(buf, 1, 12, f);
  std::fclose(f);
  if (n != 12) return 0;
  return static_cast<unsigned>(buf[8]) | static_cast<unsigned>(buf[9]) << 8 | static_cast<unsigned>(buf[10]) << 16 |
         static_cast<unsigned>(buf[11]) << 24;
}

// Describes a database. It is opened mapped (map_database: only the header and clip table are
// read, so this is fast for any size, and the checksum is not verified); with --verify it is
// first read and checked completely, checksum included (verify_database), and "OK" is printed;
// a failed check throws format_error (exit status 2).
void info_database(const std::string& file, bool json, bool verify, bool& first) {
  if (verify) deepsig::verify_database(file);
  const deepsig::MotionDatabase db = deepsig::map_database(file);
  const unsigned version = database_version_of(file);
  const auto& mi = db.model_info();
  if (json) {
    std::printf("%s\n  {\"file\": %s, \"format\": \"database\", \"version\": %u, \"segments\": %zu, \"clips\": %zu, "
                "\"bits\": %zu, \"channels\": [",
                first ? "" : ",", json_string(file).c_str(), version, db.size(), db.clip_count(),
                db.channels() * db.bits_per_channel());
    for (std::size_t c = 0; c < db.channels(); ++c) {
      std::printf("%s%s", c ? ", " : "", json_string(db.channel_names()[c]).c_str());
    }
    std::printf("], \"layout\": %s, \"features\": %s, \"model_fingerprint\": \"%s\", \"memory_bytes\": %zu, "
                "\"mapped_bytes\": %zu",
                json_string(mi.layout).c_str(), json_string(mi.features).c_str(), hex32(mi.model_checksum).c_str(),
                db.memory_bytes(), db.mapped_bytes());
    if (verify) std::printf(", \"verified\": true");
    std::printf("}");
  } else {
    if (verify) std::printf("%s: OK (checksum and contents verified)\n", file.c_str());
    std::printf("%s: deepsig database (format %u), %zu segments in %zu clips, %zu x %zu-bit signatures; model: layout "
                "%s, features %s, fingerprint %s; %zu bytes in memory",
                file.c_str(), version, db.size(), db.clip_count(), db.channels(), db.bits_per_channel(),
                mi.layout.c_str(), mi.features.c_str(), hex32(mi.model_checksum).c_str(), db.memory_bytes());
    if (db.is_mapped()) std::printf(", %zu bytes mapped", db.mapped_bytes());
    std::printf("\n");
  }
  first = false;
}

}  // namespace

int cmd_info(const Args& a) {
  if (a.positional.empty()) throw usage_error("info needs at least one FILE");
  const bool json = a.flag("json");
  const bool verify = a.flag("verify");  // databases: check the whole file, checksum included
  const double fps = fps_option(a);
  const std::optional<fs::path> asf = asf_option(a);
  int status = 0;
  bool first = true;
  AsfCache cache;
  // A given --asf is read once: if it is bad, its error is printed once and each AMC that
  // needed it is named as skipped (instead of the same error once per AMC).
  bool asf_failed = false;
  if (asf && std::any_of(a.positional.begin(), a.positional.end(),
                         [](const std::string& f) { return lower_extension(f) == "amc"; })) {
    try {
      cache.emplace(*asf, deepsig::read_asf(*asf));
    } catch (const deepsig::error& e) {
      print_error(e);
      asf_failed = true;
      status = 2;
    }
  }
  if (json) std::printf("[");
  for (const std::string& file : a.positional) {
    try {
      if (asf_failed && lower_extension(file) == "amc") {
        std::fflush(stdout);
        std::fprintf(stderr, "%s: error: skipped: its skeleton %s could not be read (see above)\n", file.c_str(),
                     asf->string().c_str());
        continue;
      }
      const std::string magic = magic_of(file);
      if (magic == deepsig::kModelMagic) {
        info_model(file, json, first);
        continue;
      }
      if (magic == deepsig::kDatabaseMagic) {
        info_database(file, json, verify, first);
        continue;
      }
      const Loaded l = load_clip(file, asf, fps, cache);
      const auto& m = l.clip.motion;
      const auto& s = l.clip.skeleton;
      if (json) {
        // json_number: never inf or NaN in the JSON (null instead), whatever the file says.
        std::printf("%s\n  {\"file\": %s, \"format\": \"%s\", \"frames\": %zu, \"fps\": %s, "
                    "\"bones\": %zu, \"dofs\": %zu, \"duration\": %s",
                    first ? "" : ",", json_string(file).c_str(), l.format.c_str(), m.frames(), json_number(m.fps()).c_str(),
                    s.bone_count(), s.dof_count(), json_number(m.duration()).c_str());
        if (!l.asf.empty()) std::printf(", \"asf\": %s", json_string(l.asf.string()).c_str());
        std::printf("}");
        first = false;
      } else {
        std::printf("%s: %s, %zu frames at %.6g fps (%.2f s), %zu bones, %zu DOFs", file.c_str(), l.format.c_str(),
                    m.frames(), m.fps(), m.duration(), s.bone_count(), s.dof_count());
        if (!l.asf.empty()) std::printf(", skeleton %s", l.asf.string().c_str());
        std::printf("\n");
      }
    } catch (const deepsig::error& e) {
      print_error(e);
      status = 2;
    } catch (const std::bad_alloc&) {
      std::fflush(stdout);
      std::fprintf(stderr, "%s: error: out of memory\n", file.c_str());
      status = 2;
    }
  }
  if (json) std::printf("%s]\n", first ? "" : "\n");
  return status;
}

namespace {

// Where a joint's definition, or a part of it, starts in the BVH text: the `skip`-th
// ROOT / JOINT / End keyword of the HIERARCHY (joint indices follow the file's order), then
// for Part::offset / Part::channels the OFFSET / CHANNELS keyword of that block. Line and
// column 1-based; nullopt when not found.
std::optional<std::pair<std::size_t, std::size_t>> bvh_joint_position(std::string_view text, std::size_t joint,
                                                                       deepsig::conversion_error::Part part) {
  using Part = deepsig::conversion_error::Part;
  auto same = [](std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
    return true;
  };
  std::size_t line = 1, line_start = 0, seen = 0;
  bool found = false;
  bool name_next = false;  // the token after ROOT / JOINT is a name, even "End"
  std::pair<std::size_t, std::size_t> at{0, 0};
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      ++i;
      ++line;
      line_start = i;
      continue;
    }
    if (c == ' ' || c == '\t' || c == '{' || c == '}') {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < text.size() && text[j] != ' ' && text[j] != '\t' && text[j] != '\n' && text[j] != '\r' &&
           text[j] != '{' && text[j] != '}')
      ++j;
    const std::string_view tok = text.substr(i, j - i);
    const std::pair<std::size_t, std::size_t> here{line, i - line_start + 1};
    if (name_next) {
      name_next = false;
    } else if (same(tok, "MOTION")) {
      break;
    } else if (same(tok, "ROOT") || same(tok, "JOINT") || same(tok, "End")) {
      if (found) break;  // the next joint: the part was not in this block
      name_next = !same(tok, "End");
      if (seen++ == joint) {
        found = true;
        at = here;
        if (part == Part::joint) return at;
      }
    } else if (found && ((part == Part::offset && same(tok, "OFFSET")) ||
                         (part == Part::channels && same(tok, "CHANNELS")))) {
      return here;
    }
    i = j;
  }
  if (found) return at;
  return std::nullopt;
}

// Where bone `name` is named in ASF text (the value of its `name` line).
std::optional<std::pair<std::size_t, std::size_t>> asf_bone_position(std::string_view text, std::string_view name) {
  std::size_t line = 1;
  for (std::size_t i = 0; i <= text.size();) {
    std::size_t end = text.find_first_of("\r\n", i);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view l = text.substr(i, end - i);
    const std::size_t k = l.find_first_not_of(" \t");
    if (k != std::string_view::npos && l.size() >= k + 5 && (l.substr(k, 4) == "name" || l.substr(k, 4) == "NAME") &&
        (l[k + 4] == ' ' || l[k + 4] == '\t')) {
      const std::size_t v = l.find_first_not_of(" \t", k + 4);
      if (v != std::string_view::npos) {
        std::size_t ve = l.find_first_of(" \t", v);
        if (ve == std::string_view::npos) ve = l.size();
        if (l.substr(v, ve - v) == name) return std::pair<std::size_t, std::size_t>{line, v + 1};
      }
    }
    if (end >= text.size()) break;
    i = end + ((text[end] == '\r' && end + 1 < text.size() && text[end + 1] == '\n') ? 2 : 1);
    ++line;
  }
  return std::nullopt;
}

// A conversion_error as the parsers report errors: `file:line:col: error: ...` at the joint in
// the file its skeleton came from (`source_file` for Side::source, `target_file` for
// Side::target), or `file: error: ...` when the position is unknown.
[[noreturn]] void throw_in_file(const deepsig::conversion_error& e, const fs::path& source_file,
                                const deepsig::Skeleton& source, const std::optional<fs::path>& target_file,
                                const deepsig::Skeleton* target) {
  using Side = deepsig::conversion_error::Side;
  const bool on_target = e.skeleton() == Side::target && target_file && target != nullptr;
  const fs::path file = on_target ? *target_file : source_file;
  std::string message = e.what();
  if (on_target) message += " (the BVH's joints must carry the names of this ASF's bones)";
  if (e.joint() != deepsig::conversion_error::kNoJoint) {
    std::optional<std::pair<std::size_t, std::size_t>> pos;
    try {
      const std::string text = deepsig::read_file(file);
      if (on_target) {
        if (e.joint() < target->joint_count()) pos = asf_bone_position(text, target->joint(e.joint()).name);
      } else if (lower_extension(file) == "bvh" && e.joint() < source.joint_count()) {
        pos = bvh_joint_position(text, e.joint(), e.part());
      }
    } catch (const deepsig::error&) {
      // The file was read a moment ago; if it cannot be read now, report without a position.
    }
    if (pos) throw deepsig::parse_error(file.string(), pos->first, pos->second, message);
  }
  throw deepsig::error(file.string() + ": error: " + message);
}

// What a writer (write_asf, write_amc, write_bvh) rejects, reported for the file it was for.
[[noreturn]] void throw_unwritable(const fs::path& out, const deepsig::error& e) {
  throw deepsig::error(out.string() + ": error: cannot write it: " + std::string(e.what()));
}

std::string count_files(const std::vector<std::string>& files) {
  std::string s = std::to_string(files.size()) + (files.size() == 1 ? " file" : " files");
  for (std::size_t i = 0; i < files.size(); ++i) s.append(i == 0 ? ": '" : ", '").append(files[i]).append("'");
  return s;
}

}  // namespace

int cmd_convert(const Args& a) {
  if (a.positional.size() != 2) {
    throw usage_error("convert needs IN and OUT, got " + count_files(a.positional));
  }
  const double fps = fps_option(a);
  const std::optional<fs::path> asf = asf_option(a);
  const bool force = a.flag("force");
  const fs::path in = a.positional[0];
  const fs::path out = a.positional[1];
  std::optional<fs::path> onto;
  if (const auto v = a.value("onto")) onto = fs::path(*v);
  AsfCache cache;
  const std::string to = lower_extension(out);
  if (onto && to != "bvh") {
    throw deepsig::error(out.string() + ": error: --onto puts the motion on the BVH rig " + onto->string() +
                         ", so OUT must be a .bvh file");
  }
  const Loaded l = load_clip(in, asf, fps, cache);
  if (to != "bvh" && to != "amc") {
    std::fprintf(stderr, "%s: error: cannot write '.%s' files (use .bvh or .amc)\n", out.string().c_str(), to.c_str());
    return 1;
  }
  // The file each skeleton's joints are defined in, for errors that point at a joint.
  const fs::path source_file = l.format == "amc" ? l.asf : in;
  if (onto) {
    // Back onto a given BVH rig (typically the one the motion was converted from): its
    // joints, offsets, channels and rotation orders, the motion re-expressed by transfer_motion.
    const deepsig::Clip rig = deepsig::read_bvh(*onto);
    deepsig::TransferReport report;
    deepsig::Motion moved;
    try {
      moved = deepsig::transfer_motion(l.clip.skeleton, l.clip.motion, rig.skeleton, &report);
    } catch (const deepsig::conversion_error& e) {
      if (e.skeleton() != deepsig::conversion_error::Side::target) {
        throw_in_file(e, source_file, l.clip.skeleton, std::nullopt, nullptr);
      }
      const std::string message =
          std::string(e.what()) + " (the rig's joints must carry the names of the input's joints)";
      if (e.joint() < rig.skeleton.joint_count()) {
        if (const auto pos = bvh_joint_position(deepsig::read_file(*onto), e.joint(), e.part())) {
          throw deepsig::parse_error(onto->string(), pos->first, pos->second, message);
        }
      }
      throw deepsig::error(onto->string() + ": error: " + message);
    }
    if (report.max_residual_degrees > 0.01) {
      std::fprintf(stderr,
                   "deepsig: warning: %s cannot express all of the motion: up to %.3g degrees of joint '%s' "
                   "(frame %zu) are lost\n",
                   onto->string().c_str(), report.max_residual_degrees, report.worst_joint.c_str(),
                   report.worst_frame + 1);
    }
    for (const std::string& j : report.unmatched_joints) {
      std::fprintf(stderr, "deepsig: warning: joint '%s' moves but %s has no such joint; its motion is dropped\n",
                   j.c_str(), onto->string().c_str());
    }
    std::string bytes;
    try {
      bytes = deepsig::write_bvh(rig.skeleton, moved);
    } catch (const deepsig::error& e) {
      throw_unwritable(out, e);
    }
    deepsig::write_file_atomic(out, bytes);
    std::printf("wrote %s (%zu frames, %zu DOFs) on the rig of %s\n", out.string().c_str(), moved.frames(),
                moved.dofs(), onto->string().c_str());
    return 0;
  }
  if (to == "bvh") {
    deepsig::Clip bvh;
    try {
      bvh = l.format == "bvh" ? l.clip : deepsig::asf_to_bvh(l.clip.skeleton, l.clip.motion);
    } catch (const deepsig::conversion_error& e) {
      throw_in_file(e, source_file, l.clip.skeleton, std::nullopt, nullptr);
    }
    std::string bytes;
    try {
      bytes = deepsig::write_bvh(bvh.skeleton, bvh.motion);
    } catch (const deepsig::error& e) {
      throw_unwritable(out, e);
    }
    deepsig::write_file_atomic(out, bytes);
    std::printf("wrote %s (%zu frames, %zu DOFs)\n", out.string().c_str(), bvh.motion.frames(), bvh.motion.dofs());
    return 0;
  }

  // .amc: the motion and, beside it, the ASF it needs (OUT with the extension .asf).
  deepsig::Clip amc;
  std::optional<deepsig::Skeleton> given;
  try {
    if (l.format == "bvh" && asf) {
      // Back onto a given ASF (typically the one the BVH was made from): its own DOFs and
      // axes, so the AMC fits that skeleton.
      given = deepsig::read_asf(*asf);
      deepsig::TransferReport report;
      amc = deepsig::bvh_to_asf(l.clip.skeleton, l.clip.motion, *given, &report);
      if (report.max_residual_degrees > 0.01) {
        std::fprintf(stderr,
                     "deepsig: warning: %s cannot express all of the motion: up to %.3g degrees "
                     "of joint '%s' (frame %zu) are lost\n",
                     asf->string().c_str(), report.max_residual_degrees, report.worst_joint.c_str(),
                     report.worst_frame + 1);
      }
      for (const std::string& j : report.unmatched_joints) {
        std::fprintf(stderr, "deepsig: warning: joint '%s' moves but %s has no such bone; its motion is dropped\n",
                     j.c_str(), asf->string().c_str());
      }
    } else {
      amc = l.format == "bvh" ? deepsig::bvh_to_asf(l.clip.skeleton, l.clip.motion) : l.clip;
    }
  } catch (const deepsig::conversion_error& e) {
    throw_in_file(e, in, l.clip.skeleton, asf, given ? &*given : nullptr);
  }
  // What deepsig writes, deepsig reads: an AMC file needs at least one frame (read_amc rejects
  // one without), so a clip without frames is refused before anything is written.
  if (amc.motion.frames() == 0) {
    throw deepsig::error(in.string() + ": error: " +
                         (l.format == "asf" ? std::string("an ASF alone has no motion")
                                            : std::string("the clip has no frames")) +
                         ", and an AMC file needs at least one frame (nothing was written)");
  }
  fs::path asf_out = out;
  asf_out.replace_extension(".asf");
  std::string asf_bytes, amc_bytes;
  try {
    asf_bytes = deepsig::write_asf(amc.skeleton);
  } catch (const deepsig::error& e) {
    throw_unwritable(asf_out, e);
  }
  try {
    amc_bytes = deepsig::write_amc(amc.skeleton, amc.motion);
  } catch (const deepsig::error& e) {
    throw_unwritable(out, e);
  }
  // An existing OUT.asf may be the skeleton of other AMC files in that folder (dir/02.asf for
  // every dir/02_*.amc): it is kept when it holds the same skeleton (compared as deepsig reads
  // it, so a CMU file is not rewritten in deepsig's layout), and replaced only with --force
  // when it holds another one.
  bool write_asf = true;
  std::error_code ec;
  if (fs::exists(asf_out, ec)) {
    bool same = false;
    try {
      same = deepsig::write_asf(deepsig::read_asf(asf_out)) == asf_bytes;
    } catch (const deepsig::error&) {
      same = false;  // unreadable or not writable as ASF: it differs
    }
    if (same) {
      write_asf = false;
    } else if (!force) {
      throw deepsig::error(asf_out.string() + ": error: exists and holds another skeleton, which other AMC " +
                           "files beside it may use; nothing was written (pass --force to replace it)");
    }
  }
  if (write_asf) {
    // Both files or neither (see write_files_atomic).
    const std::vector<deepsig::FileWrite> files{{asf_out, asf_bytes}, {out, amc_bytes}};
    deepsig::write_files_atomic(files);
    std::printf("wrote %s and %s (%zu frames, %zu DOFs)\n", out.string().c_str(), asf_out.string().c_str(),
                amc.motion.frames(), amc.motion.dofs());
  } else {
    deepsig::write_file_atomic(out, amc_bytes);
    std::printf("wrote %s (%zu frames, %zu DOFs) for the skeleton already in %s\n", out.string().c_str(),
                amc.motion.frames(), amc.motion.dofs(), asf_out.string().c_str());
  }
  return 0;
}

}  // namespace cli
