// `deepsig info` and `deepsig convert`.
#include "cli.hpp"

#include <cstdio>

namespace cli {

namespace {

double fps_option(const Args& a) { return a.number("fps", 120.0, 1e-6, 1e6); }

std::optional<fs::path> asf_option(const Args& a) {
  if (const auto v = a.value("asf")) return fs::path(*v);
  return std::nullopt;
}

// The first 8 bytes of a file (empty if it cannot be read or is shorter).
std::string magic_of(const fs::path& p) {
  std::FILE* f = std::fopen(p.string().c_str(), "rb");
  if (f == nullptr) return {};
  char buf[8];
  const std::size_t n = std::fread(buf, 1, 8, f);
  std::fclose(f);
  return n == 8 ? std::string(buf, 8) : std::string();
}

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%08x", static_cast<unsigned>(v));
  return buf;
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
  if (json) {
    std::printf("%s\n  {\"file\": %s, \"format\": \"model\", \"version\": 2, \"layout\": %s, \"channels\": [", first ? "" : ",",
                json_string(file).c_str(), json_string(m.layout().name).c_str());
    for (std::size_t c = 0; c < m.channels(); ++c) {
      std::printf("%s%s", c ? ", " : "", json_string(m.layout().channels[c].name).c_str());
    }
    std::printf("], \"features\": \"%s\", \"frames\": %u, \"layers\": \"%s\", \"bits\": %zu, \"trained\": %s, "
                "\"seed\": %llu, \"fingerprint\": \"%s\"}",
                std::string(deepsig::feature_kind_name(m.features().kind)).c_str(), m.features().frames,
                m.layers_string().c_str(), m.signature_bits(), m.trained() ? "true" : "false",
                static_cast<unsigned long long>(m.options().seed), hex32(fp).c_str());
  } else {
    std::printf("%s: deepsig model (format 2), layout %s: %s; features %s x %u frames; layers %s, %zu-bit "
                "signatures; %s, seed %llu, %u epochs (Gaussian layer) / %u (binary), fine-tuning %u epochs; "
                "fingerprint %s\n",
                file.c_str(), m.layout().name.c_str(), channel_list(m).c_str(),
                std::string(deepsig::feature_kind_name(m.features().kind)).c_str(), m.features().frames,
                m.layers_string().c_str(), m.signature_bits(), m.trained() ? "trained" : "untrained",
                static_cast<unsigned long long>(m.options().seed), m.options().layers.gaussian.epochs,
                m.options().layers.bernoulli.epochs, m.options().finetune.epochs, hex32(fp).c_str());
  }
  first = false;
}

void info_database(const std::string& file, bool json, bool& first) {
  const deepsig::MotionDatabase db = deepsig::load_database(file);
  const auto& mi = db.model_info();
  if (json) {
    std::printf("%s\n  {\"file\": %s, \"format\": \"database\", \"version\": 1, \"segments\": %zu, \"clips\": %zu, "
                "\"bits\": %zu, \"channels\": [",
                first ? "" : ",", json_string(file).c_str(), db.size(), db.clip_count(),
                db.channels() * db.bits_per_channel());
    for (std::size_t c = 0; c < db.channels(); ++c) {
      std::printf("%s%s", c ? ", " : "", json_string(db.channel_names()[c]).c_str());
    }
    std::printf("], \"layout\": %s, \"features\": %s, \"model_fingerprint\": \"%s\", \"memory_bytes\": %zu}",
                json_string(mi.layout).c_str(), json_string(mi.features).c_str(), hex32(mi.model_checksum).c_str(),
                db.memory_bytes());
  } else {
    std::printf("%s: deepsig database (format 1), %zu segments in %zu clips, %zu x %zu-bit signatures; model: layout "
                "%s, features %s, fingerprint %s; %zu bytes in memory\n",
                file.c_str(), db.size(), db.clip_count(), db.channels(), db.bits_per_channel(), mi.layout.c_str(),
                mi.features.c_str(), hex32(mi.model_checksum).c_str(), db.memory_bytes());
  }
  first = false;
}

}  // namespace

int cmd_info(const Args& a) {
  if (a.positional.empty()) throw usage_error("info needs at least one FILE");
  const bool json = a.flag("json");
  const double fps = fps_option(a);
  const std::optional<fs::path> asf = asf_option(a);
  int status = 0;
  bool first = true;
  AsfCache cache;
  if (json) std::printf("[");
  for (const std::string& file : a.positional) {
    try {
      const std::string magic = magic_of(file);
      if (magic == deepsig::kModelMagic) {
        info_model(file, json, first);
        continue;
      }
      if (magic == deepsig::kDatabaseMagic) {
        info_database(file, json, first);
        continue;
      }
      const Loaded l = load_clip(file, asf, fps, cache);
      const auto& m = l.clip.motion;
      const auto& s = l.clip.skeleton;
      if (json) {
        std::printf("%s\n  {\"file\": %s, \"format\": \"%s\", \"frames\": %zu, \"fps\": %.6g, "
                    "\"bones\": %zu, \"dofs\": %zu, \"duration\": %.6g",
                    first ? "" : ",", json_string(file).c_str(), l.format.c_str(), m.frames(), m.fps(),
                    s.bone_count(), s.dof_count(), m.duration());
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
    }
  }
  if (json) std::printf("%s]\n", first ? "" : "\n");
  return status;
}

int cmd_convert(const Args& a) {
  if (a.positional.size() != 2) throw usage_error("convert needs IN and OUT");
  const double fps = fps_option(a);
  const std::optional<fs::path> asf = asf_option(a);
  const fs::path in = a.positional[0];
  const fs::path out = a.positional[1];
  AsfCache cache;
  const Loaded l = load_clip(in, asf, fps, cache);
  const std::string to = lower_extension(out);
  if (to == "bvh") {
    const deepsig::Clip bvh = l.format == "bvh" ? l.clip : deepsig::asf_to_bvh(l.clip.skeleton, l.clip.motion);
    deepsig::save_bvh(out, bvh.skeleton, bvh.motion);
    std::printf("wrote %s (%zu frames, %zu DOFs)\n", out.string().c_str(), bvh.motion.frames(), bvh.motion.dofs());
  } else if (to == "amc") {
    deepsig::Clip amc;
    if (l.format == "bvh" && asf) {
      // Back onto a given ASF (typically the one the BVH was made from): its own DOFs and
      // axes, so the AMC fits that skeleton.
      deepsig::TransferReport report;
      amc = deepsig::bvh_to_asf(l.clip.skeleton, l.clip.motion, deepsig::read_asf(*asf), &report);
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
    fs::path asf_out = out;
    asf_out.replace_extension(".asf");
    deepsig::save_asf(asf_out, amc.skeleton);
    deepsig::save_amc(out, amc.skeleton, amc.motion);
    std::printf("wrote %s and %s (%zu frames, %zu DOFs)\n", out.string().c_str(), asf_out.string().c_str(),
                amc.motion.frames(), amc.motion.dofs());
  } else {
    std::fprintf(stderr, "%s: error: cannot write '.%s' files (use .bvh or .amc)\n", out.string().c_str(), to.c_str());
    return 1;
  }
  return 0;
}

}  // namespace cli
