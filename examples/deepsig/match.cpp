// `deepsig match`: the clips of a database that best match a whole query clip, compared as
// sequences of segment signatures by DTW with Hamming cost per segment pair (paper section 4.2,
// figure 5; index/match.hpp).
#include "query_shared.hpp"

#include <deepsig/viz/html.hpp>

#include <cstdio>

namespace cli {

namespace {

// The database clip that is the query file itself (same file after resolving the path), if any.
std::optional<std::uint32_t> same_clip(const deepsig::MotionDatabase& db, const std::string& file) {
  std::error_code ec;
  const fs::path want = fs::weakly_canonical(file, ec);
  for (std::size_t c = 0; c < db.clip_count(); ++c) {
    const std::string& path = db.clip(c).path;
    std::error_code ec2;
    const fs::path have = fs::weakly_canonical(path, ec2);
    if (path == file || (!ec && !ec2 && have == want)) return static_cast<std::uint32_t>(c);
  }
  return std::nullopt;
}

}  // namespace

int cmd_match(const Args& a) {
  const auto db_path = a.value("db");
  const auto model_path = a.value("model");
  if (!db_path || !model_path) throw usage_error("match needs --db DB and --model MODEL");
  if (a.positional.size() != 1) throw usage_error("match needs exactly one FILE");
  const std::string file = a.positional[0];
  const bool json = a.flag("json");

  const deepsig::Model model = deepsig::read_model(*model_path);
  // Mapped, as in query (query.cpp): match reads every signature once, but never parses them up front.
  const deepsig::MotionDatabase db = deepsig::map_database(*db_path);
  check_database_model(db, model, *db_path, *model_path);
  deepsig::MatchOptions opt;
  opt.k = a.count("k", 5, 1, 1000000);
  opt.distance = parse_distance_options(a, model);
  opt.subsequence = !a.flag("whole");
  if (a.value("band")) {
    if (opt.subsequence) throw usage_error("--band applies to --whole matching only");
    opt.band = a.count("band", 0, 0, 1000000);
  }
  if (a.flag("exclude-self")) {
    opt.exclude_clip = same_clip(db, file);
  }

  const EncodedFile enc = encode_file(a, file, model, false);
  const std::vector<deepsig::ClipMatch> hits = deepsig::match_clips(db, enc.signatures, opt);
  const std::size_t n = enc.ranges.size();
  const std::uint32_t frames = static_cast<std::uint32_t>(enc.loaded.clip.motion.frames());

  if (const auto html = a.value("html")) {
    // The whole query clip and each result's matched run of segments, as animated stick figures;
    // written before the results are printed, so a clip that cannot be read is the only output.
    std::map<std::uint32_t, deepsig::Clip> clips;
    AsfCache asfs;
    const std::optional<fs::path> asf = a.value("asf") ? std::optional<fs::path>(*a.value("asf")) : std::nullopt;
    const std::string name = fs::path(file).filename().string();
    deepsig::HtmlSection sec;
    sec.heading = "match " + name + " frames 1-" + std::to_string(frames) + " (" + std::to_string(n) + " segments, " +
                  (opt.subsequence ? "best run of segments in each clip" : "whole clips") + ")";
    const deepsig::Clip& self = enc.loaded.clip;
    sec.clips.push_back({&self.skeleton, &self.motion, {0, frames - 1}, "query: " + name + " frames 1-" + std::to_string(frames)});
    for (std::size_t r = 0; r < hits.size(); ++r) {
      const deepsig::ClipMatch& h = hits[r];
      const deepsig::FrameRange fr{db.segment(h.first_segment).first, db.segment(h.last_segment).last};
      const deepsig::Clip& c = database_clip(db, h.clip, asf, clips, asfs, "cannot draw the results");
      sec.clips.push_back({&c.skeleton, &c.motion, fr,
                           "rank " + std::to_string(r + 1) + ", cost " + json_number(h.cost) + ": " +
                               clip_frames(db.clip(h.clip).path, fr)});
    }
    deepsig::HtmlPageOptions po;
    po.title = "deepsig match: " + name;
    const std::size_t panels = sec.clips.size();
    deepsig::write_file_atomic(*html, deepsig::motion_html(std::span<const deepsig::HtmlSection>(&sec, 1), po));
    std::fprintf(stderr, "match: wrote %s (%zu panels)\n", html->c_str(), panels);
  }

  if (json) {
    std::string out = "{\"file\": " + json_string(file) + ", \"mode\": \"" +
                      std::string(opt.subsequence ? "subsequence" : "whole") + "\", \"segments\": [";
    for (std::size_t s = 0; s < n; ++s) {
      out += std::string(s ? ", " : "") + "{\"start_frame\": " + std::to_string(enc.ranges[s].first + 1) +
             ", \"end_frame\": " + std::to_string(enc.ranges[s].last + 1) + "}";
    }
    out += "], \"results\": [";
    for (std::size_t r = 0; r < hits.size(); ++r) {
      const deepsig::ClipMatch& h = hits[r];
      out += std::string(r ? ", " : "") + "{\"rank\": " + std::to_string(r + 1) + ", \"cost\": " + json_number(h.cost, 17) +
             ", \"clip\": " + json_string(db.clip(h.clip).path) +
             ", \"start_frame\": " + std::to_string(db.segment(h.first_segment).first + 1) +
             ", \"end_frame\": " + std::to_string(db.segment(h.last_segment).last + 1) +
             ", \"first_segment\": " + std::to_string(h.first_segment) +
             ", \"last_segment\": " + std::to_string(h.last_segment) + ", \"pairs\": [";
      for (std::size_t p = 0; p < h.pairs.size(); ++p) {
        out += std::string(p ? ", " : "") + "[" + std::to_string(h.pairs[p].first) + ", " +
               std::to_string(h.pairs[p].second) + "]";
      }
      out += "]}";
    }
    std::printf("%s]}\n", out.c_str());
    return 0;
  }
  std::printf("match %s frames 1-%u (%zu segments, %s) against %zu clips: %zu results\n", file.c_str(), frames, n,
              opt.subsequence ? "best run of segments in each clip" : "whole clips", db.clip_count(), hits.size());
  std::printf("%4s %10s %9s  %s\n", "rank", "cost", "per pair", "clip frames (segments)");
  for (std::size_t r = 0; r < hits.size(); ++r) {
    const deepsig::ClipMatch& h = hits[r];
    const deepsig::SegmentInfo first = db.segment(h.first_segment), last = db.segment(h.last_segment);
    std::printf("%4zu %10.6g %9.4g  %s %u-%u (%u-%u)\n", r + 1, h.cost, h.cost / static_cast<double>(h.pairs.size()),
                db.clip(h.clip).path.c_str(), first.first + 1, last.last + 1, h.first_segment, h.last_segment);
  }
  return 0;
}

}  // namespace cli
