// `deepsig reconstruct` (repair one body channel of a clip from the database, paper section 4.3)
// and `deepsig eval reconstruction` (remove a channel from held-out clips, repair it, and
// measure the error against baselines in the same run).
#include "cli.hpp"
#include "query_shared.hpp"

#include <deepsig/viz/html.hpp>
#include <deepsig/viz/stick.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <set>

namespace cli {

namespace {

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The database's clips (database_clip), each bound to the model's layout when first needed.
class DatabaseClips {
 public:
  DatabaseClips(const deepsig::MotionDatabase& db, const deepsig::Model& model, std::optional<fs::path> asf)
      : db_(db), model_(model), asf_(std::move(asf)) {}

  deepsig::DonorClip donor(std::uint32_t clip) {
    const deepsig::Clip& c = database_clip(db_, clip, asf_, clips_, cache_, "cannot repair from the database");
    auto it = bound_.find(clip);
    if (it == bound_.end()) {
      try {
        it = bound_.emplace(clip, std::make_unique<deepsig::BoundLayout>(model_.layout(), c.skeleton, false)).first;
      } catch (const deepsig::error& err) {
        throw input_error("cannot repair from the database: clip " + db_.clip(clip).path + " does not fit the model (" +
                          err.what() + ")");
      }
    }
    return {&c.motion, it->second.get(), &c.skeleton};
  }

 private:
  const deepsig::MotionDatabase& db_;
  const deepsig::Model& model_;
  std::optional<fs::path> asf_;
  AsfCache cache_;
  std::map<std::uint32_t, deepsig::Clip> clips_;
  std::map<std::uint32_t, std::unique_ptr<deepsig::BoundLayout>> bound_;
};

std::size_t channel_index(const deepsig::Model& model, const std::string& name) {
  std::string names;
  for (std::size_t c = 0; c < model.channels(); ++c) {
    if (model.layout().channels[c].name == name) return c;
    names += (c ? ", " : "") + model.layout().channels[c].name;
  }
  throw input_error("unknown channel '" + name + "' (the model's channels: " + names + ")");
}

// Donors averaged per piece (docs/reconstruction.md: the measured choice).
constexpr std::size_t kDefaultDonors = 3;
constexpr std::size_t kDefaultShortlist = 20;  // candidates the signatures find for DTW reranking

enum class Method { denoiser, reranked, hamming, features, mean_pose, removed };

const char* method_name(Method m) {
  switch (m) {
    case Method::denoiser: return "top RBM + Hamming (paper)";
    case Method::reranked: return "top RBM, DTW-reranked";
    case Method::hamming: return "masked Hamming, no top RBM";
    case Method::features: return "Euclidean on healthy features";
    case Method::mean_pose: return "database mean pose";
    case Method::removed: return "removed (zeros)";
  }
  return "?";
}

const char* method_key(Method m) {
  switch (m) {
    case Method::denoiser: return "denoiser";
    case Method::reranked: return "reranked";
    case Method::hamming: return "hamming";
    case Method::features: return "features";
    case Method::mean_pose: return "mean_pose";
    case Method::removed: return "removed";
  }
  return "?";
}

// The clip cut into pieces covering every frame, and the pieces' signatures and features.
struct Pieces {
  std::vector<deepsig::FrameRange> ranges;
  std::vector<std::uint32_t> signatures;
  deepsig::FeatureSet features;
};

Pieces cut_pieces(const deepsig::Model& model, const deepsig::Clip& clip, const deepsig::FeatureExtractor& fx,
                  const SegmentSpec& spec) {
  Pieces p;
  p.ranges = deepsig::cover_frames(cut(clip.motion, fx.bound(), spec), clip.motion.frames());
  p.features = deepsig::FeatureSet(fx.input_sizes());
  deepsig::FeatureExtractor ex = fx;
  ex.extract_all(clip.motion, p.ranges, p.features);
  p.signatures.resize(p.ranges.size() * model.words_per_signature());
  const auto views = p.features.views();
  model.encode(views, p.signatures);
  return p;
}

// The repairable DOF columns of channel c: not the root's (see index/repair.hpp).
std::vector<std::uint32_t> repaired_columns(const deepsig::BoundLayout& bound, const deepsig::Skeleton& s, std::size_t c) {
  std::vector<std::uint32_t> cols;
  for (const std::uint32_t d : bound.channel_dofs(c)) {
    if (s.dof_joint(d) != bound.root_joint()) cols.push_back(d);
  }
  return cols;
}

std::string parse_method(const Args& a, const deepsig::Model& model, const std::string& model_path) {
  const std::string m = a.value_or("method", "denoiser");
  if (m != "denoiser" && m != "hamming") throw usage_error("--method must be denoiser or hamming, got '" + m + "'");
  if (m == "denoiser" && !model.has_denoiser()) {
    throw input_error(model_path + " has no denoiser (the top RBM): train the model with this version of deepsig "
                      "(`deepsig train`, --denoiser-epochs > 0), or repair with --method hamming");
  }
  return m;
}

deepsig::TransplantOptions transplant_options(const Args& a) {
  deepsig::TransplantOptions t;
  t.blend_frames = a.count("blend", 12, 0, 100000);
  if (a.value("band")) t.band = a.count("band", 0, 0, 1000000);
  return t;
}

}  // namespace

int cmd_reconstruct(const Args& a) {
  const auto db_path = a.value("db");
  const auto model_path = a.value("model");
  const auto channel_name = a.value("channel");
  const auto out_opt = a.value("output");
  if (!db_path || !model_path) throw usage_error("reconstruct needs --db DB and --model MODEL");
  if (!channel_name) throw usage_error("reconstruct needs --channel NAME (the channel to repair)");
  if (!out_opt) throw usage_error("reconstruct needs -o OUT.amc or OUT.bvh");
  if (a.positional.size() != 1) throw usage_error("reconstruct needs exactly one FILE");
  const fs::path in = a.positional[0];
  const fs::path out = *out_opt;
  const bool json = a.flag("json");

  const deepsig::Model model = deepsig::read_model(*model_path);
  // Mapped, as in query (query.cpp); MotionDatabase::segment checks the donors' frame ranges.
  const deepsig::MotionDatabase db = deepsig::map_database(*db_path);
  check_database_model(db, model, *db_path, *model_path);
  const std::size_t channel = channel_index(model, *channel_name);
  const std::string method = parse_method(a, model, *model_path);
  const SegmentSpec spec = parse_segment_spec(a.value_or("segments", "auto"));
  if (spec.kind == SegmentSpec::Kind::table) throw usage_error("reconstruct --segments must be auto, clip or windows");
  const deepsig::TransplantOptions topt = transplant_options(a);
  const std::optional<fs::path> asf = a.value("asf") ? std::optional<fs::path>(*a.value("asf")) : std::nullopt;
  const double fps = a.number("fps", 120.0, 1e-6, 1e6);

  const std::string in_ext = lower_extension(in), out_ext = lower_extension(out);
  if (out_ext != "amc" && out_ext != "bvh") throw usage_error("reconstruct writes .amc or .bvh, not '" + out.string() + "'");
  AsfCache cache;
  const Loaded l = load_clip(in, asf, fps, cache);
  if (l.format != out_ext) {
    throw usage_error("reconstruct writes the input's format: " + in.string() + " is ." + l.format + ", so OUT must be ." +
                      l.format + " (use deepsig convert afterwards)");
  }
  const auto t0 = std::chrono::steady_clock::now();
  const deepsig::FeatureExtractor fx(model.layout(), model.features(), l.clip.skeleton);
  if (repaired_columns(fx.bound(), l.clip.skeleton, channel).empty()) {
    // A path channel (deepsig layout --path-channel) holds only the root's DOFs, which a repair
    // keeps: they are where this clip's actor stands.
    throw input_error("channel '" + *channel_name + "' holds only the root's DOFs (" +
                      l.clip.skeleton.joint(fx.bound().root_joint()).name +
                      "), which a repair keeps as the clip's own position and heading: nothing to repair");
  }
  const Pieces pieces = cut_pieces(model, l.clip, fx, spec);
  // The clip itself may be in the database: it must not repair itself.
  std::error_code ec;
  const fs::path self = fs::weakly_canonical(in, ec);
  std::set<std::uint32_t> own_clips;
  for (std::size_t c = 0; c < db.clip_count(); ++c) {
    std::error_code ec2;
    if (fs::weakly_canonical(db.clip(c).path, ec2) == self) own_clips.insert(static_cast<std::uint32_t>(c));
  }
  const auto accept = [&](std::uint32_t seg) { return own_clips.count(db.segment(seg).clip) == 0; };
  deepsig::DonorOptions dopt;
  dopt.complete.seed = a.count("seed", 1, 0, ~std::size_t{0});
  const std::size_t donor_count = a.count("donors", kDefaultDonors, 1, 1000);
  const std::size_t shortlist = a.count("shortlist", kDefaultShortlist, 0, 100000);
  dopt.count = std::max(donor_count, shortlist);
  std::vector<std::vector<deepsig::Donor>> donors =
      deepsig::find_donors(db, pieces.signatures, channel, method == "denoiser" ? &model.denoiser() : nullptr, dopt, accept);
  DatabaseClips clips(db, model, asf);
  if (shortlist > 0) {
    // The signatures' shortlist reranked by DTW on the healthy channels (docs/reconstruction.md).
    deepsig::rerank_donors(l.clip.motion, fx.bound(), l.clip.skeleton, channel, pieces.ranges, donors,
                           [&](std::uint32_t c) { return clips.donor(c); }, donor_count, topt.band);
  }
  dopt.count = donor_count;
  deepsig::Motion repaired = l.clip.motion;
  deepsig::transplant_channel(repaired, fx.bound(), l.clip.skeleton, channel, pieces.ranges, donors,
                              [&](std::uint32_t c) { return clips.donor(c); }, topt);
  const double secs = since(t0);

  if (out_ext == "bvh") {
    deepsig::write_file_atomic(out, deepsig::write_bvh(l.clip.skeleton, repaired));
  } else {
    const std::string amc = deepsig::write_amc(l.clip.skeleton, repaired);
    if (deepsig::find_asf_for_amc(out)) {
      deepsig::write_file_atomic(out, amc);
    } else {
      // No skeleton beside OUT: write it too, so that OUT opens as it is (both files or neither).
      fs::path asf_out = out;
      asf_out.replace_extension(".asf");
      const std::string asf_text = deepsig::write_asf(l.clip.skeleton);  // FileWrite only views its bytes
      const std::vector<deepsig::FileWrite> files{{asf_out, asf_text}, {out, amc}};
      deepsig::write_files_atomic(files);
    }
  }
  // Pictures: the repaired clip drawn over the original (the paper's figure 12), and a page that
  // plays both side by side.
  const auto stick = a.value("stick");
  const auto html = a.value("html");
  if (stick || html) {
    const deepsig::FrameRange all{0, static_cast<std::uint32_t>(repaired.frames() - 1)};
    const std::string name = in.filename().string();
    const std::vector<deepsig::StickClip> rows{
        {&l.clip.skeleton, &l.clip.motion, all, "original: " + clip_frames(in.string(), all)},
        {&l.clip.skeleton, &repaired, all, *channel_name + " repaired (" + method + "): " + clip_frames(out.string(), all)}};
    const std::string title = "deepsig reconstruct: " + *channel_name + " of " + name;
    if (stick) {
      deepsig::StickSvgOptions so;
      so.title = title;
      so.poses = 8;
      deepsig::write_file_atomic(*stick, deepsig::stick_overlay_svg(rows[0], rows[1], so));
      std::fprintf(stderr, "reconstruct: wrote %s\n", stick->c_str());
    }
    if (html) {
      deepsig::HtmlPageOptions po;
      po.title = title;
      const std::vector<deepsig::HtmlSection> sections{{title, rows}};
      deepsig::write_file_atomic(*html, deepsig::motion_html(sections, po));
      std::fprintf(stderr, "reconstruct: wrote %s\n", html->c_str());
    }
  }
  const std::size_t words = model.words_per_signature();
  if (json) {
    std::printf("{\"file\": %s, \"output\": %s, \"channel\": %s, \"method\": \"%s\", \"seconds\": %s, \"pieces\": [",
                json_string(in.string()).c_str(), json_string(out.string()).c_str(), json_string(*channel_name).c_str(),
                method.c_str(), json_number(secs).c_str());
    for (std::size_t p = 0; p < donors.size(); ++p) {
      std::printf("%s\n  {\"start_frame\": %u, \"end_frame\": %u, \"signature\": \"", p ? "," : "",
                  pieces.ranges[p].first + 1, pieces.ranges[p].last + 1);
      for (std::size_t w = 0; w < words; ++w) std::printf("%s", hex32(pieces.signatures[p * words + w]).c_str());
      std::printf("\", \"donors\": [");
      for (std::size_t i = 0; i < donors[p].size(); ++i) {
        const deepsig::Donor& d = donors[p][i];
        std::printf("%s{\"segment\": %u, \"clip\": %s, \"start_frame\": %u, \"end_frame\": %u, \"distance\": %s}",
                    i ? ", " : "", d.segment, json_string(db.clip(d.clip).path).c_str(), d.range.first + 1,
                    d.range.last + 1, json_number(d.distance).c_str());
      }
      std::printf("]}");
    }
    std::printf("\n]}\n");
  } else {
    std::printf("repaired channel %s of %s (%zu frames, %zu pieces, %zu donors each, %s), %s:\n", channel_name->c_str(),
                in.string().c_str(), repaired.frames(), donors.size(), dopt.count, method.c_str(),
                format_seconds(secs).c_str());
    for (std::size_t p = 0; p < donors.size(); ++p) {
      std::printf("  frames %5u-%-5u <-", pieces.ranges[p].first + 1, pieces.ranges[p].last + 1);
      for (std::size_t i = 0; i < donors[p].size(); ++i) {
        const deepsig::Donor& d = donors[p][i];
        std::printf("%s %s %u-%u (%g)", i ? "," : "", fs::path(db.clip(d.clip).path).filename().string().c_str(),
                    d.range.first + 1, d.range.last + 1, d.distance);
      }
      std::printf("\n");
    }
    std::printf("wrote %s\n", out.string().c_str());
  }
  return 0;
}

// ---- eval reconstruction ---------------------------------------------------------------------

int eval_reconstruction(const Args& a, const std::vector<std::string>& data) {
  const auto db_path = a.value("db");
  const auto model_path = a.value("model");
  if (!db_path || !model_path) throw usage_error("eval reconstruction needs --model MODEL and --db DB");
  if (data.empty()) throw usage_error("eval reconstruction needs held-out DATA (clips in neither the database nor training)");
  const bool json = a.flag("json");
  const deepsig::Model model = deepsig::read_model(*model_path);
  // Mapped, as in query (query.cpp); MotionDatabase::segment checks the donors' frame ranges.
  const deepsig::MotionDatabase db = deepsig::map_database(*db_path);
  check_database_model(db, model, *db_path, *model_path);
  if (!model.has_denoiser()) {
    throw input_error(*model_path + " has no denoiser (the top RBM); train it with this version of deepsig");
  }
  std::vector<std::size_t> channels;
  const std::string which = a.value_or("channel", "all");
  if (which == "all") {
    for (std::size_t c = 0; c < model.channels(); ++c) channels.push_back(c);
  } else {
    channels.push_back(channel_index(model, which));
  }
  const SegmentSpec spec = parse_segment_spec(a.value_or("segments", "auto"));
  if (spec.kind == SegmentSpec::Kind::table) throw usage_error("eval reconstruction --segments must be auto, clip or windows");
  const deepsig::TransplantOptions topt = transplant_options(a);
  const std::optional<fs::path> asf = a.value("asf") ? std::optional<fs::path>(*a.value("asf")) : std::nullopt;
  const double fps = a.number("fps", 120.0, 1e-6, 1e6);
  const std::size_t limit = a.count("limit", 1000000, 1, 1000000);
  const std::size_t donor_count = a.count("donors", kDefaultDonors, 1, 1000);
  const std::size_t shortlist = a.count("shortlist", kDefaultShortlist, 1, 100000);

  // Held-out means held out: a clip of the database cannot be a test clip.
  std::set<fs::path> in_db;
  for (std::size_t c = 0; c < db.clip_count(); ++c) {
    std::error_code ec;
    in_db.insert(fs::weakly_canonical(db.clip(c).path, ec));
  }
  std::vector<fs::path> files = collect_motion_files(data);
  if (files.size() > limit) files.resize(limit);
  for (const fs::path& f : files) {
    std::error_code ec;
    if (in_db.count(fs::weakly_canonical(f, ec))) {
      throw input_error(f.string() + " is in the database " + *db_path + "; eval reconstruction needs held-out clips");
    }
  }

  // The baselines' data: every database segment's standardized features, and the mean pose.
  Progress progress;
  DatabaseClips clips(db, model, asf);
  const auto t_prep = std::chrono::steady_clock::now();
  std::vector<deepsig::FeatureSet> db_features;  // per database clip
  std::vector<std::uint32_t> db_first;           // first segment id per clip
  // Circular mean per skeleton DOF column, keyed by the layout's (channel, position): sums of
  // sin and cos over every database frame.
  std::vector<std::vector<double>> sin_sum(model.channels()), cos_sum(model.channels());
  for (std::size_t c = 0; c < model.channels(); ++c) {
    sin_sum[c].assign(model.layout().channels[c].dofs.size(), 0.0);
    cos_sum[c].assign(model.layout().channels[c].dofs.size(), 0.0);
  }
  for (std::size_t clip = 0; clip < db.clip_count(); ++clip) {
    const deepsig::DonorClip e = clips.donor(static_cast<std::uint32_t>(clip));
    deepsig::FeatureExtractor fx(model.layout(), model.features(), *e.skeleton);
    const auto [first, count] = db.clip_segments(clip);  // the first id and the number of segments
    std::vector<deepsig::FrameRange> ranges;
    for (std::uint32_t s = first; s < first + count; ++s) ranges.push_back({db.segment(s).first, db.segment(s).last});
    deepsig::FeatureSet set(fx.input_sizes());
    fx.extract_all(*e.motion, ranges, set);
    db_features.push_back(std::move(set));
    db_first.push_back(first);
    const deepsig::Motion& m = *e.motion;
    for (std::size_t c = 0; c < model.channels(); ++c) {
      const auto cols = e.bound->channel_dofs(c);
      for (std::size_t k = 0; k < cols.size(); ++k) {
        for (std::size_t f = 0; f < m.frames(); ++f) {
          const double r = m(f, cols[k]) * (3.14159265358979323846 / 180.0);
          sin_sum[c][k] += std::sin(r);
          cos_sum[c][k] += std::cos(r);
        }
      }
    }
    progress.update("eval: read database clip " + std::to_string(clip + 1) + "/" + std::to_string(db.clip_count()),
                    clip + 1 == db.clip_count());
  }
  const double prep_seconds = since(t_prep);

  const std::vector<Method> methods{Method::denoiser, Method::reranked, Method::hamming, Method::features, Method::mean_pose, Method::removed};
  struct Cell {
    double sum = 0.0;
    std::size_t count = 0;
    double seconds = 0.0;
  };
  // cells[channel][method]
  std::vector<std::vector<Cell>> cells(model.channels(), std::vector<Cell>(methods.size()));
  std::size_t used = 0, frames_total = 0, failed = 0;
  AsfCache cache;
  for (std::size_t fi = 0; fi < files.size(); ++fi) {
    const fs::path& file = files[fi];
    Loaded l;
    try {
      l = load_clip(file, asf, fps, cache);
    } catch (const deepsig::error& e) {
      std::fprintf(stderr, "%s\n", e.what());
      ++failed;
      continue;
    }
    const deepsig::Clip& clip = l.clip;
    const deepsig::FeatureExtractor fx(model.layout(), model.features(), clip.skeleton);
    ++used;
    frames_total += clip.motion.frames();
    for (const std::size_t channel : channels) {
      const std::vector<std::uint32_t> cols = repaired_columns(fx.bound(), clip.skeleton, channel);
      // The channel removed: its DOFs zero in every frame (a marker set that was lost).
      deepsig::Clip broken = clip;
      for (std::size_t f = 0; f < broken.motion.frames(); ++f)
        for (const std::uint32_t d : cols) broken.motion(f, d) = 0.0;
      const auto t_cut = std::chrono::steady_clock::now();
      const Pieces pieces = cut_pieces(model, broken, fx, spec);
      const double cut_seconds = since(t_cut);
      for (std::size_t mi = 0; mi < methods.size(); ++mi) {
        const Method method = methods[mi];
        const auto t0 = std::chrono::steady_clock::now();
        deepsig::Motion out = broken.motion;
        if (method == Method::denoiser || method == Method::reranked || method == Method::hamming) {
          deepsig::DonorOptions dopt;
          dopt.count = method == Method::reranked ? std::max(shortlist, donor_count) : donor_count;
          auto donors = deepsig::find_donors(db, pieces.signatures, channel,
                                             method == Method::hamming ? nullptr : &model.denoiser(), dopt);
          if (method == Method::reranked) {
            deepsig::rerank_donors(broken.motion, fx.bound(), clip.skeleton, channel, pieces.ranges, donors,
                                   [&](std::uint32_t c) { return clips.donor(c); }, donor_count, topt.band);
          }
          deepsig::transplant_channel(out, fx.bound(), clip.skeleton, channel, pieces.ranges, donors,
                                      [&](std::uint32_t c) { return clips.donor(c); }, topt);
        } else if (method == Method::features) {
          // Nearest database segment by Euclidean distance between the standardized features of
          // the healthy channels (the model's features: what a system without signatures uses).
          std::vector<std::vector<deepsig::Donor>> donors;
          for (std::size_t p = 0; p < pieces.ranges.size(); ++p) {
            // The donor_count nearest, kept sorted; `best` is the largest kept distance once full.
            std::vector<std::pair<double, std::uint32_t>> near;
            double best = std::numeric_limits<double>::infinity();
            for (std::size_t dc = 0; dc < db_features.size(); ++dc) {
              const deepsig::FeatureSet& set = db_features[dc];
              for (std::size_t r = 0; r < set.rows(); ++r) {
                double dist = 0.0;
                for (std::size_t c = 0; c < model.channels() && dist < best; ++c) {
                  if (c == channel) continue;
                  const auto qa = pieces.features.row(c, p);
                  const auto qb = set.row(c, r);
                  const auto& st = model.standardizer(c);
                  for (std::size_t i = 0; i < qa.size(); ++i) {
                    const double x = (static_cast<double>(qa[i]) - qb[i]) / st.stddev()[i];
                    dist += x * x;
                  }
                }
                if (dist < best) {
                  const std::uint32_t seg = db_first[dc] + static_cast<std::uint32_t>(r);
                  near.insert(std::upper_bound(near.begin(), near.end(), std::make_pair(dist, seg)), {dist, seg});
                  if (near.size() > donor_count) near.pop_back();
                  if (near.size() == donor_count) best = near.back().first;
                }
              }
            }
            std::vector<deepsig::Donor> list;
            for (const auto& [dist, seg] : near) {
              const deepsig::SegmentInfo info = db.segment(seg);
              list.push_back({seg, info.clip, {info.first, info.last}, std::sqrt(dist)});
            }
            donors.push_back(std::move(list));
          }
          deepsig::transplant_channel(out, fx.bound(), clip.skeleton, channel, pieces.ranges, donors,
                                      [&](std::uint32_t c) { return clips.donor(c); }, topt);
        } else if (method == Method::mean_pose) {
          const auto all_cols = fx.bound().channel_dofs(channel);
          for (std::size_t k = 0; k < all_cols.size(); ++k) {
            if (clip.skeleton.dof_joint(all_cols[k]) == fx.bound().root_joint()) continue;
            const double mean = std::atan2(sin_sum[channel][k], cos_sum[channel][k]) * (180.0 / 3.14159265358979323846);
            for (std::size_t f = 0; f < out.frames(); ++f) out(f, all_cols[k]) = mean;
          }
        }
        Cell& cell = cells[channel][mi];
        cell.seconds += since(t0) + (method == Method::removed || method == Method::mean_pose ? 0.0 : cut_seconds);
        for (std::size_t f = 0; f < out.frames(); ++f) {
          for (const std::uint32_t d : cols) {
            if (!deepsig::is_rotation(clip.skeleton.dof_kind(d))) continue;
            double diff = std::fmod(out(f, d) - clip.motion(f, d) + 180.0, 360.0);
            if (diff < 0.0) diff += 360.0;
            cell.sum += std::abs(diff - 180.0);
            ++cell.count;
          }
        }
      }
    }
    progress.update("eval: repaired " + std::to_string(fi + 1) + "/" + std::to_string(files.size()) + " clips",
                    fi + 1 == files.size());
  }
  if (used == 0) throw input_error("none of the held-out clips could be read");

  if (json) {
    std::printf("{\"clips\": %zu, \"frames\": %zu, \"database_segments\": %zu, \"donors\": %zu, \"shortlist\": %zu, "
                "\"blend_frames\": %zu, \"database_read_seconds\": %s, \"channels\": [",
                used, frames_total, db.size(), donor_count, std::max(shortlist, donor_count), topt.blend_frames,
                json_number(prep_seconds).c_str());
    for (std::size_t i = 0; i < channels.size(); ++i) {
      const std::size_t c = channels[i];
      std::printf("%s\n  {\"channel\": %s, \"methods\": [", i ? "," : "", json_string(model.layout().channels[c].name).c_str());
      for (std::size_t mi = 0; mi < methods.size(); ++mi) {
        const Cell& cell = cells[c][mi];
        std::printf("%s{\"method\": \"%s\", \"error_degrees\": %s, \"values\": %zu, \"seconds\": %s}", mi ? ", " : "",
                    method_key(methods[mi]), json_number(cell.count ? cell.sum / static_cast<double>(cell.count) : 0.0).c_str(),
                    cell.count, json_number(cell.seconds).c_str());
      }
      std::printf("]}");
    }
    std::printf("\n]}\n");
  } else {
    std::printf("reconstruction of a removed channel: %zu held-out clips (%zu frames), database of %zu segments, "
                "%zu donors per piece (reranked from the signatures' %zu nearest), mean absolute error in degrees "
                "per DOF per frame (paper: 12.26 for the left arm)\n",
                used, frames_total, db.size(), donor_count, std::max(shortlist, donor_count));
    std::printf("%-12s", "channel");
    for (const Method m : methods) std::printf(" %30s", method_name(m));
    std::printf("\n");
    for (const std::size_t c : channels) {
      std::printf("%-12s", model.layout().channels[c].name.c_str());
      for (std::size_t mi = 0; mi < methods.size(); ++mi) {
        const Cell& cell = cells[c][mi];
        std::printf(" %30.2f", cell.count ? cell.sum / static_cast<double>(cell.count) : 0.0);
      }
      std::printf("\n");
    }
    std::printf("%-12s", "seconds");
    for (std::size_t mi = 0; mi < methods.size(); ++mi) {
      double s = 0.0;
      for (const std::size_t c : channels) s += cells[c][mi].seconds;
      std::printf(" %30.2f", s);
    }
    std::printf("\n(reading and featurizing the database for the baselines: %.2f s)\n", prep_seconds);
  }
  return failed ? 2 : 0;
}

}  // namespace cli
