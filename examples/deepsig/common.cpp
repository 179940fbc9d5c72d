// The `deepsig` command: shared helpers (see cli.hpp).
#include "cli.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <set>

#if defined(_WIN32)
#include <io.h>
#define DEEPSIG_CLI_ISATTY(fd) _isatty(fd)
#define DEEPSIG_CLI_FILENO(f) _fileno(f)
#else
#include <unistd.h>
#define DEEPSIG_CLI_ISATTY(fd) isatty(fd)
#define DEEPSIG_CLI_FILENO(f) fileno(f)
#endif

namespace cli {

std::optional<std::string> Args::value(const std::string& name) const {
  const auto it = options.find(name);
  if (it == options.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

std::string Args::value_or(const std::string& name, const std::string& fallback) const {
  return value(name).value_or(fallback);
}

std::vector<std::string> Args::values(const std::string& name) const {
  const auto it = options.find(name);
  return it == options.end() ? std::vector<std::string>{} : it->second;
}

double Args::number(const std::string& name, double fallback, double lo, double hi) const {
  const auto v = value(name);
  if (!v) return fallback;
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(v->c_str(), &end);
  // errno is ERANGE for an overflow and for a result too small to be a normal double
  // (4e-320): both are refused, whatever the bounds, as are inf and nan (not within them).
  if (end == v->c_str() || *end != '\0' || errno != 0 || !std::isfinite(x) || !(x >= lo && x <= hi)) {
    throw usage_error("--" + name + " needs a number from " + json_number(lo) + " to " + json_number(hi) +
                      ", got '" + *v + "'");
  }
  return x;
}

std::size_t Args::count(const std::string& name, std::size_t fallback, std::size_t lo, std::size_t hi) const {
  const auto v = value(name);
  if (!v) return fallback;
  std::size_t x = 0;
  const auto r = std::from_chars(v->data(), v->data() + v->size(), x);
  if (r.ec != std::errc{} || r.ptr != v->data() + v->size() || x < lo || x > hi) {
    throw usage_error("--" + name + " needs a whole number from " + std::to_string(lo) + " to " + std::to_string(hi) +
                      ", got '" + *v + "'");
  }
  return x;
}

Args parse_args(int argc, char** argv, int first, const std::vector<std::string>& with_value,
                const std::vector<std::string>& flags) {
  Args a;
  auto has = [](const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
  };
  // The option name of `s` ("--fps=3" -> "fps", "-o" -> "output"), or "" when `s` is not an
  // option (a positional argument, a lone "-", a negative number such as "-3" is not one of
  // the options and so is a value).
  auto option_name = [](const std::string& s, std::optional<std::string>* inline_value) {
    if (!(s.size() > 1 && s[0] == '-')) return std::string();
    std::string name = s.substr(s[1] == '-' ? 2 : 1);
    if (name == "o") name = "output";
    if (const auto eq = name.find('='); eq != std::string::npos) {
      if (inline_value != nullptr) *inline_value = name.substr(eq + 1);
      name.resize(eq);
    }
    return name;
  };
  for (int i = first; i < argc; ++i) {
    std::string s = argv[i];
    if (s.size() > 1 && s[0] == '-') {
      std::optional<std::string> inline_value;
      const std::string name = option_name(s, &inline_value);
      if (has(with_value, name)) {
        if (!inline_value) {
          if (i + 1 >= argc) throw usage_error("option '" + s + "' needs a value");
          // `--asf --json x.amc`: the next argument is another option, so the value is missing
          // (rather than an ASF called "--json"); `--asf=--json` still passes such a value.
          const std::string next = argv[i + 1];
          const std::string next_name = option_name(next, nullptr);
          if (!next_name.empty() && (has(with_value, next_name) || has(flags, next_name))) {
            throw usage_error("option '" + s + "' needs a value (found option '" + next + "' instead)");
          }
          inline_value = argv[++i];
        }
        a.options[name].push_back(*inline_value);
      } else if (has(flags, name)) {
        if (inline_value) throw usage_error("option '--" + name + "' takes no value, got '" + s + "'");
        a.options[name];
      } else {
        throw usage_error("unknown option '" + s + "'");
      }
    } else {
      a.positional.push_back(s);
    }
  }
  return a;
}

std::size_t utf8_sequence_length(std::string_view s, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  if (c < 0x80) return 1;
  // RFC 3629: lead byte, then continuation bytes 80..BF, with the second byte's range
  // narrowed so that overlong forms, surrogates (U+D800..DFFF) and code points above
  // U+10FFFF are not valid.
  std::size_t n = 0;
  unsigned char lo = 0x80, hi = 0xBF;
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;  // 80..C1 (continuation or overlong lead), F5..FF
  }
  if (s.size() - i < n) return 0;
  if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k)
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  return n;
}

std::string json_string(std::string_view s) {
  std::string out = "\"";
  out.reserve(s.size() + 2);
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
      ++i;
    } else if (c == '\n') {
      out += "\\n";
      ++i;
    } else if (c == '\t') {
      out += "\\t";
      ++i;
    } else if (c == '\r') {
      out += "\\r";
      ++i;
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
      out += buf;
      ++i;
    } else if (const std::size_t n = utf8_sequence_length(s, i); n > 0) {
      out.append(s.substr(i, n));  // printable ASCII or a whole valid UTF-8 sequence, as is
      i += n;
    } else {
      out += "\\ufffd";  // a byte that is not part of valid UTF-8
      ++i;
    }
  }
  return out + "\"";
}

std::string json_number(double v, int precision) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", precision, v);
  return buf;
}

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%08x", static_cast<unsigned>(v));
  return buf;
}

std::string lower_extension(const fs::path& p) {
  std::string e = p.extension().string();
  if (!e.empty() && e[0] == '.') e.erase(0, 1);
  for (char& c : e) c = static_cast<char>((c >= 'A' && c <= 'Z') ? c - 'A' + 'a' : c);
  return e;
}

namespace {
const deepsig::Skeleton& cached_asf(const fs::path& path, AsfCache& cache) {
  auto it = cache.find(path);
  if (it == cache.end()) it = cache.emplace(path, deepsig::read_asf(path)).first;
  return it->second;
}
}  // namespace

Loaded load_clip(const fs::path& path, const std::optional<fs::path>& asf, double fps, AsfCache& cache) {
  const std::string ext = lower_extension(path);
  // The callers check --fps (Args::number); this keeps 1 / fps a usable frame time for any
  // caller: positive and finite, with a finite rate (not 1 / 4e-320).
  if (!(fps > 0.0) || !std::isfinite(fps) || !std::isfinite(1.0 / fps)) {
    throw usage_error("--fps must be a positive number with a finite frame time, got " + json_number(fps));
  }
  Loaded out;
  if (ext == "bvh") {
    out.format = "bvh";
    out.clip = deepsig::read_bvh(path);
  } else if (ext == "amc") {
    out.format = "amc";
    if (asf) {
      out.asf = *asf;
    } else if (auto found = deepsig::find_asf_for_amc(path)) {
      out.asf = *found;
    } else {
      throw deepsig::io_error(path.string() +
                              ": error: no ASF found for this AMC (looked in its folder and in a "
                              "sibling asf/ folder for the longest '_'-separated prefix of its "
                              "name); pass --asf FILE");
    }
    out.clip.skeleton = cached_asf(out.asf, cache);
    out.clip.motion = deepsig::read_amc(path, out.clip.skeleton, 1.0 / fps);
  } else if (ext == "asf") {
    out.format = "asf";
    out.clip.skeleton = cached_asf(path, cache);
    out.clip.motion = deepsig::Motion(0, out.clip.skeleton.dof_count(), 1.0 / fps);
  } else {
    throw deepsig::io_error(path.string() + ": error: unknown file type '." + ext +
                            "' (expected .amc, .asf or .bvh)");
  }
  return out;
}

std::vector<fs::path> collect_motion_files(const std::vector<std::string>& inputs) {
  std::vector<fs::path> out;
  for (const std::string& in : inputs) {
    const fs::path p(in);
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<fs::path> found;
      for (auto it = fs::recursive_directory_iterator(p, fs::directory_options::skip_permission_denied, ec);
           !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        const std::string ext = lower_extension(it->path());
        if (it->is_regular_file(ec) && (ext == "amc" || ext == "bvh")) found.push_back(it->path());
      }
      std::sort(found.begin(), found.end());
      out.insert(out.end(), found.begin(), found.end());
    } else if (fs::exists(p, ec)) {
      out.push_back(p);
    } else {
      throw usage_error("'" + in + "' does not exist");
    }
  }
  return out;
}

std::string SegmentSpec::describe() const {
  switch (kind) {
    case Kind::automatic: return "auto";
    case Kind::clip: return "clip";
    case Kind::windows: {
      if (seconds) return text;
      std::string out = "windows:";
      out.append(std::to_string(static_cast<std::size_t>(length)));
      out.append(":").append(std::to_string(static_cast<std::size_t>(hop)));
      return out;
    }
    case Kind::table: return table.string();
  }
  return "?";
}

SegmentSpec::Frames SegmentSpec::window_frames(double fps) const {
  if (!seconds) return {static_cast<std::size_t>(length), static_cast<std::size_t>(hop)};
  // The rounding eval retrieval --match-segments has always used: a window has motion in it
  // (two frames at least), a hop moves on.
  auto frames = [fps](double v, double least) {
    const double f = (std::max)(least, std::round(v * fps));
    return f >= 4294967295.0 ? std::size_t{4294967295u} : static_cast<std::size_t>(f);
  };
  return {frames(length, 2.0), frames(hop, 1.0)};
}

SegmentSpec parse_segment_spec(const std::string& s, const std::string& flag) {
  SegmentSpec spec;
  spec.text = s;
  if (s == "auto") return spec;
  if (s == "clip") {
    spec.kind = SegmentSpec::Kind::clip;
    return spec;
  }
  if (s.rfind("windows:", 0) == 0) {
    spec.kind = SegmentSpec::Kind::windows;
    auto fail = [&](const char* why) {
      std::string m = flag;
      m.append(" must be windows:LEN:HOP with LEN and HOP whole frame counts (1 to 1000000) or both seconds with an s "
               "suffix (windows:1s:0.25s), got '");
      m.append(s).append("'");
      if (why != nullptr) m.append(" (").append(why).append(")");
      return usage_error(m);
    };
    const std::string rest = s.substr(8);
    const auto colon = rest.find(':');
    const std::string len = rest.substr(0, colon);
    const std::string hop = colon == std::string::npos ? len : rest.substr(colon + 1);
    int in_seconds = 0;
    auto parse = [&](std::string t, double& v) {
      const bool sec = !t.empty() && t.back() == 's';
      if (sec) t.pop_back();
      in_seconds += sec ? 1 : 0;
      const char* b = t.data();
      const char* e = t.data() + t.size();
      if (sec) {
        const auto r = std::from_chars(b, e, v);
        if (r.ec != std::errc{} || r.ptr != e) throw fail(nullptr);
        if (!(v > 0.0) || !(v <= 1e6)) throw fail("seconds must be positive, at most 1000000");
        return;
      }
      std::size_t n = 0;
      const auto r = std::from_chars(b, e, n);
      if (r.ec == std::errc{} && r.ptr == e) {
        if (n == 0 || n > 1000000) throw fail("frame counts are 1 to 1000000");
        v = static_cast<double>(n);
        return;
      }
      double x = 0.0;
      const auto rx = std::from_chars(b, e, x);
      if (rx.ec == std::errc{} && rx.ptr == e && std::isfinite(x) && x != std::floor(x)) {
        throw fail("a frame count is a whole number; seconds take an s suffix");
      }
      throw fail(nullptr);
    };
    parse(len, spec.length);
    parse(hop, spec.hop);
    if (in_seconds == 1) throw fail("LEN and HOP both in seconds or both in frames");
    spec.seconds = in_seconds == 2;
    return spec;
  }
  if (lower_extension(s) == "tsv") {
    spec.kind = SegmentSpec::Kind::table;
    spec.table = s;
    return spec;
  }
  std::string m = flag;
  m.append(" must be auto, clip, windows:LEN:HOP (frames, or seconds: windows:1s:0.25s) or a .tsv file, got '");
  m.append(s).append("'");
  throw usage_error(m);
}

std::vector<deepsig::FrameRange> cut(const deepsig::Motion& m, const deepsig::BoundLayout& bound, const SegmentSpec& spec) {
  switch (spec.kind) {
    case SegmentSpec::Kind::automatic: return deepsig::auto_segments(m, deepsig::velocity_weights(bound));
    case SegmentSpec::Kind::clip: return deepsig::whole_clip(m.frames());
    case SegmentSpec::Kind::windows: {
      const SegmentSpec::Frames w = spec.window_frames(m.fps());
      return deepsig::fixed_windows(m.frames(), w.length, w.hop);
    }
    case SegmentSpec::Kind::table: break;
  }
  return {};
}

Progress::Progress() : tty_(DEEPSIG_CLI_ISATTY(DEEPSIG_CLI_FILENO(stderr)) != 0) {}

void Progress::update(const std::string& line, bool plain) {
  if (tty_) {
    std::string l = line;
    if (l.size() < last_width_) l.append(last_width_ - l.size(), ' ');
    std::fprintf(stderr, "\r%s", l.c_str());
    std::fflush(stderr);
    last_width_ = line.size();
  } else if (plain) {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
}

void Progress::done(const std::string& line) {
  if (tty_ && last_width_ > 0) {
    std::fprintf(stderr, "\r%s\r", std::string(last_width_, ' ').c_str());
    last_width_ = 0;
  }
  std::fprintf(stderr, "%s\n", line.c_str());
}

std::string format_seconds(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const auto t = static_cast<long long>(std::llround(s));
  char buf[32];
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", t / 3600, (t / 60) % 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lld:%02lld", t / 60, t % 60);
  }
  return buf;
}

void print_error(const std::exception& e) {
  std::fflush(stdout);
  if (dynamic_cast<const usage_error*>(&e) != nullptr || dynamic_cast<const input_error*>(&e) != nullptr) {
    std::fprintf(stderr, "deepsig: error: %s\n", e.what());
  } else {
    std::fprintf(stderr, "%s\n", e.what());
  }
}

Corpus build_corpus(const std::vector<std::string>& inputs, const SegmentSpec& spec, const deepsig::LayoutSpec& layout,
                    const deepsig::FeatureSpec& features, const std::optional<fs::path>& asf, double fps,
                    Progress& progress) {
  Corpus corpus;
  std::vector<std::size_t> sizes;
  for (std::size_t c = 0; c < layout.channel_count(); ++c) sizes.push_back(deepsig::channel_input_size(layout, features, c));
  corpus.features = deepsig::FeatureSet(std::move(sizes));
  // The files and, for a table, each file's rows.
  std::vector<fs::path> files;
  std::map<fs::path, std::vector<deepsig::SegmentRow>> rows;
  if (spec.kind == SegmentSpec::Kind::table) {
    const std::vector<deepsig::SegmentRow> table = deepsig::read_segment_table(spec.table);
    std::set<fs::path> wanted;
    for (const std::string& in : inputs) wanted.insert(fs::weakly_canonical(in));
    for (const deepsig::SegmentRow& r : table) {
      if (!wanted.empty() && wanted.count(fs::weakly_canonical(r.file)) == 0) continue;
      if (rows.count(r.file) == 0) files.push_back(r.file);
      rows[r.file].push_back(r);
    }
  } else {
    files = collect_motion_files(inputs);
  }
  AsfCache cache;
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < files.size(); ++i) {
    const fs::path& file = files[i];
    try {
      const Loaded l = load_clip(file, asf, fps, cache);
      deepsig::FeatureExtractor fx(layout, features, l.clip.skeleton);
      Corpus::ClipEntry e;
      e.path = file;
      e.fps = l.clip.motion.fps();
      e.frames = static_cast<std::uint32_t>(l.clip.motion.frames());
      if (spec.kind == SegmentSpec::Kind::table) {
        for (const deepsig::SegmentRow& r : rows[file]) {
          e.segments.push_back(deepsig::check_range(r, l.clip.motion.frames()));
          e.labels.push_back(r.label);
        }
      } else {
        e.segments = cut(l.clip.motion, fx.bound(), spec);
        e.labels.assign(e.segments.size(), std::string());
      }
      fx.extract_all(l.clip.motion, e.segments, corpus.features);
      corpus.clips.push_back(std::move(e));
    } catch (const deepsig::error& err) {
      progress.done(err.what());
      ++corpus.failed;
    }
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    progress.update("reading [" + std::to_string(i + 1) + "/" + std::to_string(files.size()) + "] " + file.string() + ": " +
                        std::to_string(corpus.features.rows()) + " segments so far, " + format_seconds(elapsed),
                    (i + 1) % 25 == 0 || i + 1 == files.size());
  }
  return corpus;
}

deepsig::LayoutSpec input_layout(const Args& a, const deepsig::Model& model) {
  const std::optional<std::string> path = a.value("layout");
  if (!path) return model.layout();
  deepsig::LayoutSpec spec = deepsig::read_layout_file(*path);
  const deepsig::LayoutSpec& own = model.layout();
  const deepsig::FeatureSpec& features = model.features();
  if (spec.channel_count() != own.channel_count()) {
    throw input_error(*path + ": layout " + spec.name + " has " + std::to_string(spec.channel_count()) +
                      " channels, the model's layout " + own.name + " has " + std::to_string(own.channel_count()));
  }
  const bool positions = features.kind == deepsig::FeatureKind::positions;
  if (positions && !spec.has_joints()) {
    throw input_error(*path + ": the model uses positions features, so every channel of the layout needs a joints line");
  }
  for (std::size_t c = 0; c < spec.channel_count(); ++c) {
    const std::size_t got = deepsig::channel_input_size(spec, features, c);
    const std::size_t want = deepsig::channel_input_size(own, features, c);
    if (got != want) {
      const std::size_t n = positions ? spec.channels[c].joints.size() : spec.channels[c].dofs.size();
      const std::size_t m = positions ? own.channels[c].joints.size() : own.channels[c].dofs.size();
      throw input_error(*path + ": channel '" + spec.channels[c].name + "' has " + std::to_string(n) +
                        (positions ? " joints" : " DOFs") + ", but the model's channel '" + own.channels[c].name +
                        "' has " + std::to_string(m) + " (" + std::to_string(got) + " against " + std::to_string(want) +
                        " inputs)");
    }
  }
  return spec;
}

}  // namespace cli
