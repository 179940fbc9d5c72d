// `deepsig query`: the segments of a database most like the segments of a file (paper 4.2).
#include "query_shared.hpp"

#include <deepsig/viz/html.hpp>
#include <deepsig/viz/stick.hpp>

#include <charconv>
#include <cstdio>

namespace cli {

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t at = s.find(sep, start);
    out.push_back(s.substr(start, at == std::string::npos ? std::string::npos : at - start));
    if (at == std::string::npos) break;
    start = at + 1;
  }
  return out;
}

// "A:B" (1-based, inclusive) as a 0-based range.
deepsig::FrameRange parse_frames(const std::string& s, std::size_t frames, const std::string& file) {
  const auto colon = s.find(':');
  std::uint64_t a = 0, b = 0;
  auto num = [](const std::string& t, std::uint64_t& v) {
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    return r.ec == std::errc{} && r.ptr == t.data() + t.size();
  };
  if (colon == std::string::npos || !num(s.substr(0, colon), a) || !num(s.substr(colon + 1), b)) {
    throw usage_error("--frames needs A:B (1-based frame numbers), got '" + s + "'");
  }
  if (a < 1 || b < a || b > frames) {
    throw input_error("--frames " + s + " is not inside " + file + " (frames 1-" + std::to_string(frames) + ")");
  }
  return deepsig::FrameRange{static_cast<std::uint32_t>(a - 1), static_cast<std::uint32_t>(b - 1)};
}

}  // namespace

std::string clip_frames(const std::string& path, deepsig::FrameRange r) {
  return fs::path(path).filename().string() + " frames " + std::to_string(r.first + 1) + "-" + std::to_string(r.last + 1);
}

const deepsig::Clip& database_clip(const deepsig::MotionDatabase& db, std::uint32_t id, const std::optional<fs::path>& asf,
                                   std::map<std::uint32_t, deepsig::Clip>& clips, AsfCache& asfs,
                                   const std::string& purpose) {
  if (const auto it = clips.find(id); it != clips.end()) return it->second;
  const deepsig::ClipInfo& info = db.clip(id);
  // An AMC finds its ASF beside it, as when it was indexed; --asf is the fallback (index --asf).
  std::optional<fs::path> use_asf;
  if (asf && lower_extension(info.path) == "amc" && !deepsig::find_asf_for_amc(info.path)) use_asf = asf;
  Loaded l;
  try {
    l = load_clip(info.path, use_asf, info.fps > 0.0 ? info.fps : 120.0, asfs);
  } catch (const deepsig::error& e) {
    std::string why = e.what();
    for (char& ch : why)
      if (ch == '\n' || ch == '\r') ch = ' ';
    throw input_error(purpose + ": clip " + info.path + " of the database cannot be read (" + why + ")");
  }
  // Every segment db.segment() returns lies inside the info.frames the database records (the
  // library checks it: load_database at open, a mapped database on each segment(), see "Trust"
  // in index/database.hpp), so callers can cut the clip at them once the file on disk still has
  // exactly those frames. That the file has not changed since indexing is this command's
  // concern, not the database's.
  if (l.clip.motion.frames() != info.frames) {
    throw input_error(purpose + ": " + info.path + " has " + std::to_string(l.clip.motion.frames()) +
                      " frames, the database indexed " + std::to_string(info.frames) + " (changed since indexing?)");
  }
  return clips.emplace(id, std::move(l.clip)).first->second;
}

void check_database_model(const deepsig::MotionDatabase& db, const deepsig::Model& model, const std::string& db_path,
                          const std::string& model_path) {
  const std::uint32_t fp = deepsig::model_fingerprint(model);
  const auto& mi = db.model_info();
  if (mi.model_checksum != fp || mi.layout != model.layout().name ||
      db.channels() != model.channels() || db.bits_per_channel() != model.bits_per_channel()) {
    throw input_error(db_path + " was indexed with another model (layout " + mi.layout + ", " + mi.features +
                      " features, fingerprint " + hex32(mi.model_checksum) + "); " + model_path + " is layout " +
                      model.layout().name + ", " + std::string(deepsig::feature_kind_name(model.features().kind)) +
                      " features, fingerprint " + hex32(fp));
  }
}

deepsig::QueryOptions parse_distance_options(const Args& a, const deepsig::Model& model) {
  deepsig::QueryOptions q;
  if (const auto ch = a.value("channels")) {
    q.channel_mask = 0;
    for (const std::string& name : split(*ch, ',')) {
      const std::size_t c = model.layout().find_channel(name);
      if (c == model.channels()) {
        std::string known;
        for (const auto& x : model.layout().channels) {
          if (!known.empty()) known += ", ";
          known += x.name;
        }
        throw input_error("--channels: no channel '" + name + "' in layout " + model.layout().name + " (channels: " +
                          known + ")");
      }
      q.channel_mask |= std::uint64_t{1} << c;
    }
  }
  if (const auto w = a.value("weights")) {
    for (const std::string& t : split(*w, ',')) {
      char* end = nullptr;
      const double x = std::strtod(t.c_str(), &end);
      if (t.empty() || *end != '\0' || !(x >= 0.0 && x < 1e9)) {
        throw input_error("--weights needs non-negative numbers, got '" + t + "'");
      }
      q.weights.push_back(x);
    }
    if (q.weights.size() != model.channels()) {
      throw input_error("--weights needs " + std::to_string(model.channels()) + " numbers (one per channel), got " +
                        std::to_string(q.weights.size()));
    }
  }
  return q;
}

EncodedFile encode_file(const Args& a, const std::string& file, const deepsig::Model& model, bool allow_frames) {
  const double fps = a.number("fps", 120.0, 1e-6, 1e6);
  AsfCache cache;
  const std::optional<fs::path> asf = a.value("asf") ? std::optional<fs::path>(*a.value("asf")) : std::nullopt;
  EncodedFile out;
  out.loaded = load_clip(file, asf, fps, cache);
  const deepsig::Clip& clip = out.loaded.clip;
  deepsig::FeatureExtractor fx(input_layout(a, model), model.features(), clip.skeleton);
  if (const auto fr = a.value("frames"); fr && allow_frames) {
    out.ranges.push_back(parse_frames(*fr, clip.motion.frames(), file));
  } else {
    const SegmentSpec spec = parse_segment_spec(a.value_or("segments", "auto"));
    if (spec.kind == SegmentSpec::Kind::table) throw usage_error(a.command + " --segments must be auto, clip or windows");
    out.ranges = cut(clip.motion, fx.bound(), spec);
    if (out.ranges.empty()) out.ranges = deepsig::whole_clip(clip.motion.frames());
  }
  if (out.ranges.empty()) throw input_error(file + " has no frames");
  deepsig::FeatureSet set(fx.input_sizes());
  fx.extract_all(clip.motion, out.ranges, set);
  out.signatures.resize(out.ranges.size() * model.words_per_signature());
  const auto views = set.views();
  model.encode(views, out.signatures);
  return out;
}

int cmd_query(const Args& a) {
  const auto db_path = a.value("db");
  const auto model_path = a.value("model");
  if (!db_path || !model_path) throw usage_error("query needs --db DB and --model MODEL");
  if (a.positional.size() != 1) throw usage_error("query needs exactly one FILE");
  const std::string file = a.positional[0];
  const bool json = a.flag("json");
  const std::size_t k = a.count("k", 7, 1, 1000000);

  const deepsig::Model model = deepsig::read_model(*model_path);
  // Mapped, not loaded: the query pages in what it touches (a format-1 file is loaded). The
  // checksum is not verified (`info --verify` does); a damaged header or a truncated file is
  // still a format_error, and MotionDatabase::segment checks each frame range it hands out.
  const deepsig::MotionDatabase db = deepsig::map_database(*db_path);
  check_database_model(db, model, *db_path, *model_path);
  const deepsig::QueryOptions q = parse_distance_options(a, model);
  const bool use_radius = a.value("radius").has_value();
  const double radius = a.number("radius", 0.0, 0.0, 1e12);

  const EncodedFile enc = encode_file(a, file, model, true);
  const std::vector<deepsig::FrameRange>& ranges = enc.ranges;
  const std::vector<std::uint32_t>& sigs = enc.signatures;
  const std::size_t words = model.words_per_signature();

  // Per query segment: its neighbours (reused by --svg, --html and --stick) and how many are shown.
  std::vector<std::vector<deepsig::Neighbor>> all_hits;
  std::vector<std::size_t> all_shown;
  all_hits.reserve(ranges.size());
  for (std::size_t s = 0; s < ranges.size(); ++s) {
    const std::span<const std::uint32_t> query(sigs.data() + s * words, words);
    all_hits.push_back(use_radius ? db.radius(query, radius, q) : db.knn(query, k, q));
    all_shown.push_back(use_radius && a.value("k") ? (std::min)(all_hits.back().size(), k) : all_hits.back().size());
  }

  // --html and --stick: each query segment and its (at most k) best results as stick figures.
  // The result clips are read back from the paths the database holds, before anything is
  // printed, so a clip that cannot be read is one error line and no partial output.
  const auto html = a.value("html");
  const auto stick = a.value("stick");
  if (html || stick) {
    std::map<std::uint32_t, deepsig::Clip> clips;
    AsfCache asfs;
    const std::optional<fs::path> asf = a.value("asf") ? std::optional<fs::path>(*a.value("asf")) : std::nullopt;
    std::vector<deepsig::HtmlSection> sections;
    std::vector<deepsig::StickClip> rows;
    const deepsig::Clip& self = enc.loaded.clip;
    for (std::size_t s = 0; s < ranges.size(); ++s) {
      deepsig::HtmlSection sec;
      sec.heading = "query " + clip_frames(file, ranges[s]) + " (segment " + std::to_string(s + 1) + " of " +
                    std::to_string(ranges.size()) + ")";
      sec.clips.push_back({&self.skeleton, &self.motion, ranges[s], "query: " + clip_frames(file, ranges[s])});
      for (std::size_t r = 0; r < (std::min)(all_shown[s], k); ++r) {
        const deepsig::SegmentInfo seg = db.segment(all_hits[s][r].id);
        const deepsig::Clip& c = database_clip(db, seg.clip, asf, clips, asfs, "cannot draw the results");
        char dist[32];
        std::snprintf(dist, sizeof dist, "%g", all_hits[s][r].distance);
        const deepsig::FrameRange fr{seg.first, seg.last};
        sec.clips.push_back({&c.skeleton, &c.motion, fr,
                             "rank " + std::to_string(r + 1) + ", distance " + dist + ": " + clip_frames(db.clip(seg.clip).path, fr)});
      }
      rows.insert(rows.end(), sec.clips.begin(), sec.clips.end());
      sections.push_back(std::move(sec));
    }
    const std::string title = "deepsig query: " + fs::path(file).filename().string();
    if (html) {
      deepsig::HtmlPageOptions po;
      po.title = title;
      deepsig::write_file_atomic(*html, deepsig::motion_html(sections, po));
      std::fprintf(stderr, "query: wrote %s (%zu panels)\n", html->c_str(), rows.size());
    }
    if (stick) {
      deepsig::StickSvgOptions so;
      so.title = title;
      deepsig::write_file_atomic(*stick, deepsig::stick_svg(rows, so));
      std::fprintf(stderr, "query: wrote %s (%zu rows of stick figures)\n", stick->c_str(), rows.size());
    }
  }

  std::string out_json = "{\"file\": " + json_string(file) + ", \"queries\": [";
  std::string all_results;
  for (std::size_t s = 0; s < ranges.size(); ++s) {
    const std::span<const std::uint32_t> query(sigs.data() + s * words, words);
    const std::vector<deepsig::Neighbor>& hits = all_hits[s];
    const std::size_t shown = all_shown[s];
    if (json) {
      out_json += std::string(s ? ", " : "") + "{\"start_frame\": " + std::to_string(ranges[s].first + 1) +
                  ", \"end_frame\": " + std::to_string(ranges[s].last + 1) + ", \"signature\": \"";
      for (std::size_t w = words; w-- > 0;) out_json += hex32(sigs[s * words + w]);
      out_json += "\", \"results\": [";
    } else {
      std::printf("%squery %s frames %u-%u (segment %zu of %zu): %zu results", s ? "\n" : "", file.c_str(),
                  ranges[s].first + 1, ranges[s].last + 1, s + 1, ranges.size(), shown);
      if (use_radius) std::printf(" within distance %g", radius);
      std::printf("\n");
      std::printf("%4s %8s ", "rank", "distance");
      for (const auto& ch : model.layout().channels) std::printf(" %9.9s", ch.name.c_str());
      std::printf("  %s\n", "clip frames");
    }
    for (std::size_t r = 0; r < shown; ++r) {
      const deepsig::SegmentInfo seg = db.segment(hits[r].id);
      const std::vector<std::uint32_t> cd = db.channel_distances(query, hits[r].id);
      const std::string& clip = db.clip(seg.clip).path;
      if (json) {
        std::string item = "{\"rank\": " + std::to_string(r + 1) + ", \"distance\": ";
        char num[64];
        std::snprintf(num, sizeof num, "%.17g", hits[r].distance);
        item += num;
        item += ", \"channel_distances\": [";
        for (std::size_t c = 0; c < cd.size(); ++c) {
          if (c != 0) item += ", ";
          item += std::to_string(cd[c]);
        }
        item += "], \"clip\": " + json_string(clip) + ", \"start_frame\": " + std::to_string(seg.first + 1) +
                ", \"end_frame\": " + std::to_string(seg.last + 1) + ", \"segment\": " + std::to_string(hits[r].id);
        if (r != 0) out_json += ", ";
        out_json += item;
        out_json += "}";
        if (!all_results.empty()) all_results += ", ";
        all_results += item;
        all_results += ", \"query\": " + std::to_string(s) + "}";
      } else {
        std::printf("%4zu %8.6g ", r + 1, hits[r].distance);
        for (const std::uint32_t d : cd) std::printf(" %9u", d);
        std::printf("  %s %u-%u\n", clip.c_str(), seg.first + 1, seg.last + 1);
      }
    }
    if (json) out_json += "]}";
  }
  if (json) std::printf("%s], \"results\": [%s]}\n", out_json.c_str(), all_results.c_str());
  if (const auto svg = a.value("svg")) {
    // Each query segment's signature above those of its (up to 7) best results (figures 1, 7).
    std::vector<std::vector<std::uint32_t>> keep;
    std::vector<std::string> captions;
    for (std::size_t s = 0; s < ranges.size(); ++s) {
      const std::span<const std::uint32_t> query(sigs.data() + s * words, words);
      keep.emplace_back(query.begin(), query.end());
      captions.push_back("query " + clip_frames(file, ranges[s]));
      const std::vector<deepsig::Neighbor>& hits = all_hits[s];
      for (std::size_t r = 0; r < (std::min)(hits.size(), std::size_t{7}); ++r) {
        const deepsig::SegmentInfo seg = db.segment(hits[r].id);
        keep.push_back(db.signature_words(hits[r].id));
        char dist[32];
        std::snprintf(dist, sizeof dist, "%g", hits[r].distance);
        captions.push_back("  rank " + std::to_string(r + 1) + ", distance " + dist + ": " +
                           clip_frames(db.clip(seg.clip).path, deepsig::FrameRange{seg.first, seg.last}));
      }
    }
    std::vector<deepsig::SignatureImage> images;
    for (std::size_t i = 0; i < keep.size(); ++i) images.push_back({keep[i], captions[i]});
    deepsig::SignatureSvgOptions so;
    for (const auto& ch : model.layout().channels) so.channel_names.push_back(ch.name);
    so.title = "deepsig query: " + fs::path(file).filename().string();
    deepsig::write_file_atomic(*svg, deepsig::signature_svg(images, model.channels(), model.bits_per_channel(), so));
    std::fprintf(stderr, "query: wrote %s (%zu signatures)\n", svg->c_str(), images.size());
  }
  return 0;
}

}  // namespace cli
