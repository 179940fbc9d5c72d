// `deepsig eval retrieval`, `eval correlation` and `eval match`: how good the signatures are, measured
// on labelled data against the baselines a reviewer asks for (docs/evaluation.md).
#include "cli.hpp"
#include "query_shared.hpp"

#include <deepsig/index/match.hpp>
#include <deepsig/viz/svg.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <set>
#include <thread>

namespace cli {

namespace {

// The column names of a TSV's header line.
std::vector<std::string> tsv_columns(const fs::path& path) {
  const std::string text = deepsig::read_file(path);
  // The readers' own start (skips a UTF-8 byte order mark, refuses UTF-16 with a clear error).
  const std::size_t start = deepsig::text_start(text, path.string());
  const std::size_t end = text.find_first_of("\r\n", start);
  const std::string header = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
  std::vector<std::string> cols;
  std::size_t at = 0;
  for (;;) {
    const std::size_t tab = header.find('\t', at);
    std::string c = header.substr(at, tab == std::string::npos ? std::string::npos : tab - at);
    while (!c.empty() && c.back() == ' ') c.pop_back();
    while (!c.empty() && c.front() == ' ') c.erase(0, 1);
    cols.push_back(c);
    if (tab == std::string::npos) break;
    at = tab + 1;
  }
  return cols;
}

bool has(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }

// The evaluated set: segments with features, labels and groups.
struct EvalSet {
  deepsig::FeatureSet features;        // the model's features (resampled segments)
  std::vector<std::vector<float>> raw; // per segment: frames x dims, the same features at 30 fps
  std::size_t raw_dims = 0;
  std::vector<deepsig::FrameRange> ranges;  // per segment, in its clip
  std::vector<int> labels;
  std::vector<int> groups;
  std::vector<std::string> label_names;
  std::size_t clips = 0;
  std::string protocol;
  // "Each clip one segment" only: every evaluated segment's automatic segments (the cuts of
  // its clip inside its range, or the range itself when none fits), for clip matching.
  // Segment i's parts are rows part_first[i] .. part_first[i + 1] - 1 of `parts`.
  deepsig::FeatureSet parts;
  std::vector<std::size_t> part_first{0};
};

// How clip matching (the deep-match and euclidean-match rows of eval retrieval) cuts each
// evaluated clip into the parts it aligns (--match-segments): the clip's automatic segments (the
// default), or overlapping windows "windows:LEN:HOP" (SegmentSpec: frames, or seconds with an
// "s" suffix, windows:1s:0.25s being the same times at any frame rate). Windows cover the whole
// clip (deepsig::covering_windows): the last one ends at its last frame, and a clip shorter
// than one window is one part. A part is at least 2 frames long.
SegmentSpec parse_match_segments(const std::string& s) {
  if (s != "auto" && s.rfind("windows:", 0) != 0) {
    std::string m = "--match-segments must be auto or windows:LEN:HOP (frames, or seconds with an s suffix: "
                    "windows:1s:0.25s), got '";
    m.append(s).append("'");
    throw usage_error(m);
  }
  return parse_segment_spec(s, "--match-segments");
}

// The parts of `range` (a clip at `fps`) for a windows spec, as above.
std::vector<deepsig::FrameRange> match_parts_of(deepsig::FrameRange range, double fps, const SegmentSpec& spec) {
  const SegmentSpec::Frames w = spec.window_frames(fps);
  std::vector<deepsig::FrameRange> out =
      deepsig::covering_windows(range.last - range.first + 1, (std::max)(std::size_t{2}, w.length), w.hop);
  for (deepsig::FrameRange& r : out) {
    r.first += range.first;
    r.last += range.first;
  }
  return out;
}

// How clip matching compares two clips' part sequences (Hamming distance between parts):
// "dtw" (the default): DTW over the two whole sequences, divided by the two lengths;
// "subsequence": open-begin, open-end DTW of the shorter sequence inside the longer one
// (the better of both directions for equal lengths), divided by the query's length plus the
// length of the matched run, so a short clip matches the part of a long one that it repeats;
// "mean-min": for each part the Hamming distance to the nearest part of the other clip,
// averaged over each clip and the two averages averaged (order-free, not DTW).
enum class MatchCost { dtw, subsequence, mean_min };

MatchCost parse_match_cost(const std::string& s) {
  if (s == "dtw") return MatchCost::dtw;
  if (s == "subsequence") return MatchCost::subsequence;
  if (s == "mean-min") return MatchCost::mean_min;
  throw usage_error("--match-cost must be dtw, subsequence or mean-min, got '" + s + "'");
}

// The frame rate of the "raw frames" of the DTW baseline (see docs/evaluation.md).
constexpr double kDtwFps = 30.0;

// Appends one segment's features and its raw-frame sequence.
void add_segment(EvalSet& set, deepsig::FeatureExtractor& fx, const deepsig::LayoutSpec& layout,
                 const deepsig::FeatureSpec& spec, const deepsig::Skeleton& skeleton, const deepsig::Motion& m,
                 deepsig::FrameRange r) {
  const std::vector<std::span<float>> row = set.features.add_row();
  fx.extract(m, r, row);
  set.ranges.push_back(r);
  const double seconds = static_cast<double>(r.last - r.first) / m.fps();
  deepsig::FeatureSpec raw_spec = spec;
  raw_spec.frames = static_cast<std::uint32_t>((std::max)(2.0, std::round(seconds * kDtwFps) + 1.0));
  deepsig::FeatureExtractor raw_fx(layout, raw_spec, skeleton);
  std::vector<std::vector<float>> ch(raw_fx.channels());
  std::vector<std::span<float>> spans;
  for (std::size_t c = 0; c < ch.size(); ++c) {
    ch[c].resize(raw_fx.input_size(c));
    spans.emplace_back(ch[c]);
  }
  raw_fx.extract(m, r, spans);
  std::size_t dims = 0;
  for (std::size_t c = 0; c < ch.size(); ++c) dims += ch[c].size() / raw_spec.frames;
  set.raw_dims = dims;
  std::vector<float> seq;
  seq.reserve(dims * raw_spec.frames);
  for (std::size_t f = 0; f < raw_spec.frames; ++f) {
    for (std::size_t c = 0; c < ch.size(); ++c) {
      const std::size_t w = ch[c].size() / raw_spec.frames;
      seq.insert(seq.end(), ch[c].begin() + static_cast<std::ptrdiff_t>(f * w),
                 ch[c].begin() + static_cast<std::ptrdiff_t>((f + 1) * w));
    }
  }
  set.raw.push_back(std::move(seq));
}

int label_id(EvalSet& set, const std::string& name) {
  for (std::size_t i = 0; i < set.label_names.size(); ++i)
    if (set.label_names[i] == name) return static_cast<int>(i);
  set.label_names.push_back(name);
  return static_cast<int>(set.label_names.size() - 1);
}

EvalSet build_eval_set(const fs::path& labels, const deepsig::Model& model, const deepsig::LayoutSpec& layout,
                       const std::optional<fs::path>& asf, double fps, Progress& progress,
                       const SegmentSpec& match_parts = {}) {
  const std::vector<std::string> cols = tsv_columns(labels);
  deepsig::SegmentTableOptions opt;
  if (!has(cols, "file") && has(cols, "trial")) {
    // The CMU mocap6 table names trials: ../../amc/<trial>.amc from labels/mocap6/.
    opt.file_column = "trial";
    opt.file_prefix = "../../amc/";
    opt.file_suffix = ".amc";
  }
  if (!has(cols, "label") && has(cols, "class")) opt.label_column = "class";
  const bool segments = has(cols, opt.start_column) && has(cols, opt.end_column);
  const std::vector<deepsig::SegmentRow> rows = deepsig::read_segment_table(labels, opt);
  EvalSet set;
  set.features = deepsig::FeatureSet(model.input_sizes());
  set.parts = deepsig::FeatureSet(model.input_sizes());
  set.protocol = segments ? "automatic segments labelled by majority overlap, the query's own trial excluded"
                          : "each clip one segment";
  std::vector<fs::path> files;
  for (const deepsig::SegmentRow& r : rows)
    if (std::find(files.begin(), files.end(), r.file) == files.end()) files.push_back(r.file);
  AsfCache cache;
  for (std::size_t fi = 0; fi < files.size(); ++fi) {
    // --asf stands in only for clips without an ASF of their own (CMU subject 13).
    const bool own = lower_extension(files[fi]) != "amc" || deepsig::find_asf_for_amc(files[fi]).has_value();
    const Loaded l = load_clip(files[fi], own ? std::nullopt : asf, fps, cache);
    deepsig::FeatureExtractor fx(layout, model.features(), l.clip.skeleton);
    const deepsig::Motion& m = l.clip.motion;
    if (!segments) {
      const std::vector<deepsig::FrameRange> cuts = cut(m, fx.bound(), SegmentSpec{});
      for (const deepsig::SegmentRow& r : rows) {
        if (r.file != files[fi]) continue;
        const deepsig::FrameRange range = deepsig::check_range(r, m.frames());
        add_segment(set, fx, layout, model.features(), l.clip.skeleton, m, range);
        set.labels.push_back(label_id(set, r.label));
        set.groups.push_back(static_cast<int>(set.groups.size()));
        // Its parts: the automatic cuts of the clip that lie inside the range, or windows.
        std::size_t parts = 0;
        if (match_parts.kind == SegmentSpec::Kind::windows) {
          for (const deepsig::FrameRange& c : match_parts_of(range, m.fps(), match_parts)) {
            fx.extract(m, c, set.parts.add_row());
            ++parts;
          }
        }
        for (const deepsig::FrameRange& c : cuts) {
          if (match_parts.kind != SegmentSpec::Kind::automatic) break;
          if (c.first < range.first || c.last > range.last) continue;
          fx.extract(m, c, set.parts.add_row());
          ++parts;
        }
        if (parts == 0) fx.extract(m, range, set.parts.add_row());
        set.part_first.push_back(set.parts.rows());
      }
    } else {
      const std::vector<deepsig::FrameRange> cuts = cut(m, fx.bound(), SegmentSpec{});
      for (const deepsig::FrameRange& c : cuts) {
        // Majority overlap: the label covering most of the segment's frames.
        std::string best;
        std::uint32_t best_overlap = 0;
        for (const deepsig::SegmentRow& r : rows) {
          if (r.file != files[fi]) continue;
          const deepsig::FrameRange rr = deepsig::check_range(r, m.frames());
          const std::uint32_t lo = (std::max)(rr.first, c.first), hi = (std::min)(rr.last, c.last);
          const std::uint32_t overlap = hi >= lo ? hi - lo + 1 : 0;
          if (overlap > best_overlap) {
            best_overlap = overlap;
            best = r.label;
          }
        }
        add_segment(set, fx, layout, model.features(), l.clip.skeleton, m, c);
        set.labels.push_back(best_overlap > 0 ? label_id(set, best) : -1);
        set.groups.push_back(static_cast<int>(fi));
      }
    }
    progress.update("eval: [" + std::to_string(fi + 1) + "/" + std::to_string(files.size()) + "] " + files[fi].string() +
                        ", " + std::to_string(set.features.rows()) + " segments",
                    fi + 1 == files.size());
  }
  set.clips = files.size();
  return set;
}

// The raw frames of every segment, each dimension standardized over all frames of all segments.
std::vector<std::vector<float>> standardized_raw(const EvalSet& set) {
  const std::size_t d = set.raw_dims;
  std::vector<double> mean(d, 0.0), var(d, 0.0);
  std::size_t frames = 0;
  for (const auto& s : set.raw) {
    for (std::size_t i = 0; i < s.size(); ++i) mean[i % d] += s[i];
    frames += s.size() / d;
  }
  for (double& x : mean) x /= static_cast<double>(frames);
  for (const auto& s : set.raw)
    for (std::size_t i = 0; i < s.size(); ++i) var[i % d] += (s[i] - mean[i % d]) * (s[i] - mean[i % d]);
  std::vector<std::vector<float>> z = set.raw;
  for (auto& s : z)
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double sd = std::sqrt(var[i % d] / static_cast<double>(frames));
      s[i] = static_cast<float>(sd > 0 ? (s[i] - mean[i % d]) / sd : 0.0);
    }
  return z;
}

// The symmetric n x n matrix of distance(i, j), computed once per pair i < j on `threads`
// threads (rows handed out one at a time); the diagonal is 0.
template <class Distance>
std::vector<double> pairwise_matrix(std::size_t n, unsigned threads, Distance&& distance) {
  std::vector<double> out(n * n, 0.0);
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i = next++; i < n; i = next++)
      for (std::size_t j = i + 1; j < n; ++j) out[i * n + j] = out[j * n + i] = distance(i, j);
  };
  {
    std::vector<std::jthread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
  }
  return out;
}

// Pairwise distances of clip matching: clips i and j as the sequences of their parts (rows
// part_first[i] .. of set.parts), compared as MatchCost says with part_distance(x, y) (x, y
// rows of set.parts) as the cell cost.
template <class PartDistance>
std::vector<double> clip_match_matrix(const EvalSet& set, MatchCost match_cost, unsigned threads,
                                      const PartDistance& part_distance) {
  const std::size_t n = set.part_first.size() - 1;
  return pairwise_matrix(n, threads, [&](std::size_t i, std::size_t j) {
    const std::size_t a0 = set.part_first[i], b0 = set.part_first[j];
    const std::size_t na = set.part_first[i + 1] - a0, nb = set.part_first[j + 1] - b0;
    switch (match_cost) {
      case MatchCost::dtw: break;
      case MatchCost::subsequence: {
        // The shorter sequence (q) inside the longer (t).
        auto inside = [&](std::size_t q0, std::size_t nq, std::size_t t0, std::size_t nt) {
          const deepsig::SubsequenceMatch mm = deepsig::dtw_subsequence(
              nq, nt, [&](std::size_t x, std::size_t y) { return part_distance(q0 + x, t0 + y); });
          return mm.cost / static_cast<double>(nq + mm.end - mm.begin + 1);
        };
        if (na < nb) return inside(a0, na, b0, nb);
        if (nb < na) return inside(b0, nb, a0, na);
        return (std::min)(inside(a0, na, b0, nb), inside(b0, nb, a0, na));
      }
      case MatchCost::mean_min: {
        auto mean_min = [&](std::size_t p0, std::size_t np, std::size_t q0, std::size_t nq) {
          double sum = 0.0;
          for (std::size_t x = 0; x < np; ++x) {
            double best = std::numeric_limits<double>::infinity();
            for (std::size_t y = 0; y < nq; ++y) best = (std::min)(best, part_distance(p0 + x, q0 + y));
            sum += best;
          }
          return sum / static_cast<double>(np);
        };
        return 0.5 * (mean_min(a0, na, b0, nb) + mean_min(b0, nb, a0, na));
      }
    }
    auto cost = [&](std::size_t x, std::size_t y) { return part_distance(a0 + x, b0 + y); };
    return deepsig::dtw(na, nb, cost).cost / static_cast<double>(na + nb);
  });
}

// Pairwise distances of the DTW baseline: per-frame Euclidean cost on the standardized raw
// frames, summed along the best path and divided by the two lengths (so long segments are not
// penalized for their length).
std::vector<double> dtw_matrix(const EvalSet& set, unsigned threads) {
  const std::size_t d = set.raw_dims;
  const std::vector<std::vector<float>> z = standardized_raw(set);
  return pairwise_matrix(set.raw.size(), threads, [&](std::size_t i, std::size_t j) {
    const std::size_t a = z[i].size() / d, b = z[j].size() / d;
    return deepsig::dtw_frames(z[i].data(), a, z[j].data(), b, d).cost / static_cast<double>(a + b);
  });
}

struct MethodScores {
  std::string name;
  deepsig::RetrievalScores scores;
  double seconds = 0.0;
};

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Per channel, the squared Euclidean distances between the rows of its standardized block
// (rows.cols() split into blocks of widths[c] columns, in order): channels x rows x rows floats.
// The learned Euclidean rows weight them: d(i, j) = sqrt(sum_c w_c D_c(i, j)).
struct ChannelSquares {
  std::size_t rows = 0;
  std::vector<std::vector<float>> squares;
  [[nodiscard]] double operator()(std::span<const double> w, std::size_t i, std::size_t j) const {
    double sum = 0.0;
    for (std::size_t c = 0; c < squares.size(); ++c) sum += w[c] * squares[c][i * rows + j];
    return std::sqrt(sum);
  }
};

ChannelSquares channel_squares(const deepsig::Matrix<float>& rows, std::span<const std::size_t> widths,
                               unsigned threads) {
  ChannelSquares out;
  out.rows = rows.rows();
  std::size_t offset = 0;
  for (const std::size_t f : widths) {
    const std::vector<double> d = pairwise_matrix(out.rows, threads, [&](std::size_t i, std::size_t j) {
      const double e = deepsig::euclidean_distance(rows.row(i).subspan(offset, f), rows.row(j).subspan(offset, f));
      return e * e;
    });
    out.squares.emplace_back(d.begin(), d.end());
    offset += f;
  }
  return out;
}

// Weights as "1,0.5,2" (with separator sep), each in the shortest form that reads back exactly.
std::string weight_list(const std::vector<double>& w, const char* sep) {
  std::string out;
  for (std::size_t c = 0; c < w.size(); ++c) {
    char buf[32] = {};
    for (int p = 1; p <= 17; ++p) {
      std::snprintf(buf, sizeof buf, "%.*g", p, w[c]);
      if (std::strtod(buf, nullptr) == w[c]) break;
    }
    out += (c ? sep : "") + std::string(buf);
  }
  return out;
}

int eval_retrieval(const Args& a) {
  const auto model_path = a.value("model");
  const auto labels = a.value("labels");
  if (!model_path || !labels) throw usage_error("eval retrieval needs --model MODEL and --labels LABELS.tsv");
  const double fps = a.number("fps", 120.0, 1e-6, 1e6);
  const unsigned hw = (std::max)(1u, std::thread::hardware_concurrency());
  const auto threads = static_cast<unsigned>(a.count("threads", hw, 1, 1024));
  const std::uint64_t seed = a.count("seed", 1, 0, ~std::size_t{0});
  const bool json = a.flag("json");
  const deepsig::Model model = deepsig::read_model(*model_path);
  if (!model.trained()) throw input_error(*model_path + " is not a trained model");
  Progress progress;
  const std::optional<fs::path> asf = a.value("asf") ? std::optional<fs::path>(*a.value("asf")) : std::nullopt;
  const deepsig::LayoutSpec layout = input_layout(a, model);  // read once: the set and the --fit data
  const SegmentSpec match_parts = parse_match_segments(a.value_or("match-segments", "auto"));
  const MatchCost match_cost = parse_match_cost(a.value_or("match-cost", "dtw"));
  const EvalSet set = build_eval_set(*labels, model, layout, asf, fps, progress, match_parts);
  const std::size_t n = set.features.rows();
  if (n < 2) throw input_error(*labels + ": fewer than two segments to evaluate");
  if ((a.value("match-segments") || a.value("match-cost")) && set.part_first.size() != n + 1)
    throw usage_error("--match-segments and --match-cost apply to clip matching, which needs each clip one segment "
                      "(a table without start_frame and end_frame)");
  const auto views = set.features.views();

  // Baselines are fitted on --fit DATA (auto segments) when given, else on the evaluated set.
  deepsig::FeatureSet fit_set;
  std::string fitted_on = "the evaluated set";
  if (!a.values("fit").empty()) {
    const SegmentSpec fit_spec = parse_segment_spec(a.value_or("segments", "auto"));
    Corpus fit = build_corpus(a.values("fit"), fit_spec, layout, model.features(), std::nullopt, fps, progress);
    fit_set = std::move(fit.features);
    fitted_on = std::to_string(fit_set.rows()) + " segments (" + fit_spec.describe() + ") of the --fit data";
  }
  const auto fit_views = fit_set.rows() > 0 ? fit_set.views() : views;

  std::vector<MethodScores> methods;
  auto timed = [&](const std::string& name, auto&& scores_fn) {
    const auto t = std::chrono::steady_clock::now();
    progress.update("eval: " + name + "...", false);
    MethodScores m{name, scores_fn(), 0.0};
    m.seconds = since(t);
    methods.push_back(std::move(m));
  };
  const std::size_t bits = model.bits_per_channel();
  // --channels and --weights (as for query and match) change the deep codes' distance, eq. 5;
  // the baselines ignore them.
  const deepsig::QueryOptions distance = parse_distance_options(a, model);
  const std::vector<double> weights = deepsig::channel_weights(distance, model.channels());
  const std::size_t words = model.words_per_signature();
  std::vector<std::uint32_t> codes(n * words);
  model.encode(views, codes);
  timed("deep", [&] {
    return deepsig::evaluate_leave_one_out(n, deepsig::WeightedCodeDistance{codes, words, bits, weights}, set.labels,
                                           set.groups, threads);
  });
  // --learn-weights: the same rankings with channel weights learned from the labels, each query
  // ranked with weights chosen without it (eval/weights.hpp); the weights chosen on the whole set
  // are printed for use with query and match.
  const bool learn = a.flag("learn-weights");
  std::vector<std::pair<std::string, deepsig::LearnedWeights>> learned;
  auto learned_row = [&](const std::string& name, auto&& matrix_for) {
    timed(name, [&] {
      learned.emplace_back(name, deepsig::learn_channel_weights(n, weights, matrix_for, set.labels, set.groups,
                                                                deepsig::WeightSearch{}, threads));
      return learned.back().second.nested;
    });
  };
  std::vector<std::size_t> widths;
  for (const auto& v : views) widths.push_back(v.cols());
  if (learn) {
    // Every learned row keeps n x n matrices (and euclidean-match-learned one parts x parts
    // matrix of floats per channel: 384 MB for 6 channels at the limit).
    constexpr std::size_t kMaxLearned = 4000;
    if (n > kMaxLearned || set.parts.rows() > kMaxLearned)
      throw usage_error("--learn-weights keeps a distance matrix per channel: at most " + std::to_string(kMaxLearned) +
                        " segments and clip-matching parts, got " + std::to_string((std::max)(n, set.parts.rows())));
    learned_row("deep-learned", [&](std::span<const double> w) {
      const deepsig::WeightedCodeDistance dist{codes, words, bits, w};
      return pairwise_matrix(n, threads, [&](std::size_t i, std::size_t j) { return dist(i, j); });
    });
  }
  std::vector<deepsig::Standardizer> standardizers;
  for (std::size_t c = 0; c < model.channels(); ++c) standardizers.push_back(model.standardizer(c));
  if (set.part_first.size() == n + 1) {
    // Clip matching (index/match.hpp): each evaluated clip is the sequence of its parts'
    // signatures (its automatic segments, or windows with --match-segments); two clips compare
    // by DTW over them with the Hamming distance as the cell cost, divided by the two lengths
    // as the dtw baseline does (or as --match-cost says: MatchCost above).
    std::vector<std::uint32_t> part_codes(set.parts.rows() * words);
    model.encode(set.parts.views(), part_codes);
    timed("deep-match", [&] {
      const std::vector<double> d = clip_match_matrix(set, match_cost, threads,
                                                      deepsig::WeightedCodeDistance{part_codes, words, bits, weights});
      return deepsig::evaluate_leave_one_out(n, std::span<const double>(d), set.labels, set.groups, threads);
    });
    if (learn) {
      learned_row("deep-match-learned", [&](std::span<const double> w) {
        return clip_match_matrix(set, match_cost, threads, deepsig::WeightedCodeDistance{part_codes, words, bits, w});
      });
    }
    // Its baseline: the same parts and the same alignment, with the Euclidean distance between
    // the parts' standardized feature vectors (as in the euclidean row) instead of the Hamming
    // distance between their signatures. It tells the codes' share apart from the alignment's.
    const deepsig::Matrix<float> part_rows = deepsig::concatenate_channels(set.parts.views(), standardizers);
    timed("euclidean-match", [&] {
      const std::vector<double> d =
          clip_match_matrix(set, match_cost, threads, deepsig::EuclideanDistance{part_rows.view()});
      return deepsig::evaluate_leave_one_out(n, std::span<const double>(d), set.labels, set.groups, threads);
    });
    if (learn) {
      const ChannelSquares squares = channel_squares(part_rows, widths, threads);
      learned_row("euclidean-match-learned", [&](std::span<const double> w) {
        return clip_match_matrix(set, match_cost, threads,
                                 [&](std::size_t x, std::size_t y) { return squares(w, x, y); });
      });
    }
  }
  timed("simhash", [&] {
    deepsig::SimHashCoder coder;
    coder.fit(fit_views, bits, seed);
    const std::vector<std::uint32_t> w = coder.encode(views);
    return deepsig::evaluate_leave_one_out(n, deepsig::CodeHammingDistance{w, coder.words_per_code()}, set.labels,
                                           set.groups, threads);
  });
  timed("pcasign", [&] {
    deepsig::PcaSignCoder coder;
    coder.fit(fit_views, bits);
    const std::vector<std::uint32_t> w = coder.encode(views);
    return deepsig::evaluate_leave_one_out(n, deepsig::CodeHammingDistance{w, coder.words_per_code()}, set.labels,
                                           set.groups, threads);
  });
  const deepsig::Matrix<float> rows = deepsig::concatenate_channels(views, standardizers);
  timed("euclidean", [&] {
    return deepsig::evaluate_leave_one_out(n, deepsig::EuclideanDistance{rows.view()}, set.labels, set.groups, threads);
  });
  if (learn) {
    const ChannelSquares squares = channel_squares(rows, widths, threads);
    learned_row("euclidean-learned", [&](std::span<const double> w) {
      return pairwise_matrix(n, threads, [&](std::size_t i, std::size_t j) { return squares(w, i, j); });
    });
  }
  timed("dtw", [&] {
    const std::vector<double> d = dtw_matrix(set, threads);
    return deepsig::evaluate_leave_one_out(n, std::span<const double>(d), set.labels, set.groups, threads);
  });
  timed("random", [&] {
    return deepsig::evaluate_leave_one_out(n, deepsig::random_distance(seed), set.labels, set.groups, threads);
  });
  const bool matched = set.part_first.size() == n + 1;
  const std::string match_cost_name = a.value_or("match-cost", "dtw");
  progress.done("eval: " + std::to_string(n) + " segments of " + std::to_string(set.clips) + " clips, " +
                std::to_string(set.label_names.size()) + " labels (" + set.protocol + "); baselines fitted on " +
                fitted_on +
                (matched ? "; clip matching over " + std::to_string(set.parts.rows()) + " parts (" +
                               match_parts.describe() + " segments, " + match_cost_name + ")"
                         : ""));

  if (json) {
    std::printf("{\"labels\": %s, \"model\": %s, \"features\": \"%s\", \"segments\": %zu, \"classes\": %zu, "
                "\"protocol\": %s, ",
                json_string(*labels).c_str(), json_string(*model_path).c_str(),
                std::string(deepsig::feature_kind_name(model.features().kind)).c_str(), n, set.label_names.size(),
                json_string(set.protocol).c_str());
    if (matched)
      std::printf("\"match_segments\": %s, \"match_cost\": %s, \"match_parts\": %zu, ",
                  json_string(match_parts.describe()).c_str(), json_string(match_cost_name).c_str(), set.parts.rows());
    if (learn) {
      std::printf("\"learned_weights\": {");
      for (std::size_t i = 0; i < learned.size(); ++i) {
        std::printf("%s\"%s\": {\"weights\": [%s], \"choices\": %zu, \"matrices\": %zu}", i ? ", " : "",
                    learned[i].first.c_str(), weight_list(learned[i].second.weights, ", ").c_str(),
                    learned[i].second.chosen.size(), learned[i].second.matrices);
      }
      std::printf("}, ");
    }
    std::printf("\"methods\": [");
    for (std::size_t i = 0; i < methods.size(); ++i) {
      const auto& m = methods[i];
      std::printf("%s{\"name\": \"%s\", \"p_at_1\": %.6f, \"p_at_7\": %.6f, \"map\": %.6f, \"queries\": %zu, "
                  "\"seconds\": %.3f, \"per_label\": [",
                  i ? ", " : "", m.name.c_str(), m.scores.p_at_1, m.scores.p_at_7, m.scores.map, m.scores.queries,
                  m.seconds);
      for (std::size_t l = 0; l < m.scores.per_label.size(); ++l) {
        const deepsig::LabelScores& ls = m.scores.per_label[l];
        std::printf("%s{\"label\": %s, \"queries\": %zu, \"p_at_1\": %.6f, \"p_at_7\": %.6f, \"map\": %.6f}",
                    l ? ", " : "", json_string(set.label_names[static_cast<std::size_t>(ls.label)]).c_str(), ls.queries,
                    ls.p_at_1, ls.p_at_7, ls.map);
      }
      std::printf("]}");
    }
    std::printf("]}\n");
  } else {
    int name_width = 10;  // the longest method name, at least 10
    for (const auto& m : methods) name_width = (std::max)(name_width, static_cast<int>(m.name.size()));
    std::printf("%-*s %6s %6s %6s %8s %9s\n", name_width, "method", "P@1", "P@7", "mAP", "queries", "seconds");
    for (const auto& m : methods) {
      std::printf("%-*s %6.3f %6.3f %6.3f %8zu %9.2f\n", name_width, m.name.c_str(), m.scores.p_at_1, m.scores.p_at_7,
                  m.scores.map, m.scores.queries, m.seconds);
    }
    for (const auto& [name, lw] : learned) {
      // The weights to pass to query or match (--weights), and how stable the held-out choice was.
      std::printf("\n%s: weights %s chosen on all %zu queries", name.c_str(), weight_list(lw.weights, ",").c_str(),
                  lw.nested.queries);
      if (!lw.chosen.empty()) {
        std::printf("; the held-out queries chose %zu different weights (%s for %zu of them)", lw.chosen.size(),
                    weight_list(lw.chosen.front().first, ",").c_str(), lw.chosen.front().second);
      }
    }
    if (!learned.empty()) std::printf("\n");
    if (a.flag("per-label")) {
      // P@7 of each label (rows) for each method (columns): which contents a method misses.
      std::size_t width = 5;
      for (const std::string& name : set.label_names) width = (std::max)(width, name.size());
      std::printf("\nP@7 per label\n%-*s %7s", static_cast<int>(width), "label", "queries");
      // A column per method, as wide as its name (at least 10).
      auto column = [](const MethodScores& m) { return (std::max)(10, static_cast<int>(m.name.size())); };
      for (const auto& m : methods) std::printf(" %*s", column(m), m.name.c_str());
      std::printf("\n");
      for (std::size_t l = 0; l < methods.front().scores.per_label.size(); ++l) {
        const deepsig::LabelScores& first = methods.front().scores.per_label[l];
        std::printf("%-*s %7zu", static_cast<int>(width), set.label_names[static_cast<std::size_t>(first.label)].c_str(),
                    first.queries);
        for (const auto& m : methods) std::printf(" %*.3f", column(m), m.scores.per_label[l].p_at_7);
        std::printf("\n");
      }
    }
  }
  return 0;
}

// Average ranks (ties share the mean rank), for Spearman's coefficient.
std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<std::size_t> idx(v.size());
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  std::sort(idx.begin(), idx.end(), [&](std::size_t x, std::size_t y) { return v[x] < v[y]; });
  std::vector<double> r(v.size());
  for (std::size_t i = 0; i < idx.size();) {
    std::size_t j = i;
    while (j < idx.size() && v[idx[j]] == v[idx[i]]) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + j - 1) + 1.0;
    for (std::size_t k = i; k < j; ++k) r[idx[k]] = mean_rank;
    i = j;
  }
  return r;
}

double pearson(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0.0;
}

int eval_correlation(const Args& a, const std::vector<std::string>& data) {
  const auto model_path = a.value("model");
  if (!model_path || data.empty()) throw usage_error("eval correlation needs --model MODEL and DATA");
  const double fps = a.number("fps", 120.0, 1e-6, 1e6);
  const std::size_t count = a.count("count", 2000, 2, 100000);
  const std::uint64_t seed = a.count("seed", 1, 0, ~std::size_t{0});
  const unsigned hw = (std::max)(1u, std::thread::hardware_concurrency());
  const auto threads = static_cast<unsigned>(a.count("threads", hw, 1, 1024));
  const bool json = a.flag("json");
  const deepsig::Model model = deepsig::read_model(*model_path);
  Progress progress;
  Corpus corpus = build_corpus(data, SegmentSpec{}, input_layout(a, model), model.features(), std::nullopt, fps, progress);
  const std::size_t total = corpus.features.rows();
  if (total < 2) throw input_error("fewer than two segments in DATA");
  // A seeded sample of `count` segments (all of them if there are fewer).
  std::vector<std::size_t> pick(total);
  std::iota(pick.begin(), pick.end(), std::size_t{0});
  deepsig::Rng rng(seed);
  for (std::size_t i = total - 1; i > 0; --i) std::swap(pick[i], pick[rng.below(i + 1)]);
  pick.resize((std::min)(count, total));
  std::sort(pick.begin(), pick.end());
  const std::size_t n = pick.size();
  deepsig::FeatureSet sample(model.input_sizes());
  for (const std::size_t p : pick) {
    const auto row = sample.add_row();
    for (std::size_t c = 0; c < model.channels(); ++c) {
      const auto src = corpus.features.row(c, p);
      std::copy(src.begin(), src.end(), row[c].begin());
    }
  }
  const auto views = sample.views();
  const std::size_t words = model.words_per_signature();
  std::vector<std::uint32_t> sig(n * words);
  model.encode(views, sig);
  // Per-frame vectors of the standardized features: frames x (all channels' widths).
  const std::size_t frames = model.features().frames;
  std::vector<std::size_t> width(model.channels());
  std::size_t dims = 0;
  for (std::size_t c = 0; c < model.channels(); ++c) dims += width[c] = model.input_size(c) / frames;
  std::vector<float> seq(n * frames * dims);
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t off = 0;
    for (std::size_t c = 0; c < model.channels(); ++c) {
      const auto row = views[c].row(i);
      const auto& st = model.standardizer(c);
      for (std::size_t f = 0; f < frames; ++f)
        for (std::size_t k = 0; k < width[c]; ++k) {
          const std::size_t col = f * width[c] + k;
          seq[(i * frames + f) * dims + off + k] = (row[col] - st.mean()[col]) / st.stddev()[col];
        }
      off += width[c];
    }
  }
  const std::size_t pairs = n * (n - 1) / 2;
  std::vector<double> ham(pairs), dtw(pairs);
  const std::size_t band = (std::max)(std::size_t{1}, frames / 10);
  std::atomic<std::size_t> next{0};
  const auto t0 = std::chrono::steady_clock::now();
  auto work = [&] {
    for (std::size_t i = next++; i < n; i = next++) {
      std::size_t p = i * n - i * (i + 1) / 2;  // index of pair (i, i + 1)
      for (std::size_t j = i + 1; j < n; ++j, ++p) {
        int h = 0;
        for (std::size_t w = 0; w < words; ++w) h += std::popcount(sig[i * words + w] ^ sig[j * words + w]);
        ham[p] = h;
        deepsig::DtwOptions o;
        o.band = band;
        dtw[p] = deepsig::dtw_frames(seq.data() + i * frames * dims, frames, seq.data() + j * frames * dims, frames, dims, o)
                     .cost;
      }
    }
  };
  {
    std::vector<std::jthread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
  }
  const double p = pearson(ham, dtw);
  const double s = pearson(ranks(ham), ranks(dtw));
  if (const auto svg = a.value("svg")) {
    // The first (up to) 200 sampled segments, in corpus order, coloured by clip along the edges:
    // PATH gets the Hamming matrix, PATH_dtw.svg (same folder) the DTW one (figure 4).
    const std::size_t shown = (std::min)(n, std::size_t{200});
    std::vector<double> hm(shown * shown, 0.0), dm(shown * shown, 0.0);
    for (std::size_t i = 0; i < shown; ++i)
      for (std::size_t j = i + 1; j < shown; ++j) {
        const std::size_t q = i * n - i * (i + 1) / 2 + (j - i - 1);
        hm[i * shown + j] = hm[j * shown + i] = ham[q];
        dm[i * shown + j] = dm[j * shown + i] = dtw[q];
      }
    std::vector<std::size_t> clip_of(total);
    for (std::size_t c = 0, at = 0; c < corpus.clips.size(); ++c)
      for (std::size_t k = 0; k < corpus.clips[c].segments.size() && at < total; ++k) clip_of[at++] = c;
    deepsig::MatrixSvgOptions mo;
    mo.cell = (std::max)(std::size_t{2}, (std::min)(std::size_t{10}, 400 / shown));
    for (std::size_t i = 0; i < shown; ++i) mo.labels.push_back(static_cast<int>(clip_of[pick[i]]));
    mo.title = "Hamming distance of the signatures, " + std::to_string(shown) + " segments (dark = near)";
    const fs::path hp(*svg);
    deepsig::write_file_atomic(hp, deepsig::distance_matrix_svg(hm, shown, mo));
    mo.title = "DTW distance of the segments' feature frames, the same " + std::to_string(shown) + " segments";
    const fs::path dp = hp.parent_path() / (hp.stem().string() + "_dtw" + hp.extension().string());
    deepsig::write_file_atomic(dp, deepsig::distance_matrix_svg(dm, shown, mo));
    progress.done("eval correlation: wrote " + hp.string() + " and " + dp.string());
  }
  progress.done("eval correlation: " + std::to_string(n) + " segments (of " + std::to_string(total) + "), " +
                std::to_string(pairs) + " pairs, DTW band " + std::to_string(band) + " frames, " +
                format_seconds(since(t0)));
  if (json) {
    std::printf("{\"segments\": %zu, \"pairs\": %zu, \"pearson\": %.6f, \"spearman\": %.6f}\n", n, pairs, p, s);
  } else {
    std::printf("Pearson %.3f, Spearman %.3f between signature Hamming distance and DTW distance over %zu pairs of %zu "
                "segments\n",
                p, s, pairs, n);
  }
  return 0;
}

// `eval match` (paper section 4.2, figure 5, on the CMU exercise trials): every run of at least
// two consecutive segments with one label in a trial is a query (or, with --query-segments L,
// every window of L such segments); its best-matching run of
// segments in the other trials (deepsig::match_clips, subsequence DTW with Hamming cost) is
// correct when the majority label of the matched segments is the query's. The baseline in the
// same run is subsequence DTW on the raw frames (the features at 30 fps, standardized) of the
// query against each other trial; the matched frames' majority label decides. "random" is the
// exact expectation of picking one segment of the other trials uniformly.
int eval_match(const Args& a) {
  const auto model_path = a.value("model");
  const auto labels = a.value("labels");
  if (!model_path || !labels) throw usage_error("eval match needs --model MODEL and --labels LABELS.tsv");
  const double fps = a.number("fps", 120.0, 1e-6, 1e6);
  const bool json = a.flag("json");
  // Queries: maximal runs of at least --min-segments (default 2) same-label segments, or with
  // --query-segments L every window of L consecutive same-label segments (many more queries).
  const bool windows = a.value("query-segments").has_value();
  const std::size_t min_run = windows ? a.count("query-segments", 2, 1, 1000) : a.count("min-segments", 2, 1, 1000);
  const deepsig::Model model = deepsig::read_model(*model_path);
  if (!model.trained()) throw input_error(*model_path + " is not a trained model");
  Progress progress;
  const std::optional<fs::path> asf = a.value("asf") ? std::optional<fs::path>(*a.value("asf")) : std::nullopt;
  const EvalSet set = build_eval_set(*labels, model, input_layout(a, model), asf, fps, progress);
  if (set.protocol.rfind("automatic", 0) != 0)
    throw input_error(*labels + ": eval match needs a table of labelled frame ranges (start_frame, end_frame)");
  const std::size_t n = set.features.rows();

  // The database: every segment's signature, one clip per trial (segments in frame order).
  const std::size_t words = model.words_per_signature();
  std::vector<std::uint32_t> sigs(n * words);
  const auto views = set.features.views();
  auto t0 = std::chrono::steady_clock::now();
  model.encode(views, sigs);
  const double encode_seconds = since(t0);
  std::vector<std::string> names;
  for (const auto& c : model.layout().channels) names.push_back(c.name);
  deepsig::MotionDatabase db(model.channels(), model.bits_per_channel(), names);
  std::vector<std::size_t> clip_first;  // first segment of each clip in the eval set
  for (std::size_t s = 0; s < n;) {
    std::size_t e = s;
    while (e < n && set.groups[e] == set.groups[s]) ++e;
    clip_first.push_back(s);
    (void)db.add_clip(deepsig::ClipInfo{"trial" + std::to_string(set.groups[s]), 120.0, set.ranges[e - 1].last + 1},
                      std::span<const deepsig::FrameRange>(set.ranges.data() + s, e - s),
                      std::span<const std::uint32_t>(sigs.data() + s * words, (e - s) * words));
    s = e;
  }
  clip_first.push_back(n);

  // Queries: maximal runs of >= min_run consecutive segments of one trial with one label.
  struct Query {
    std::size_t first, last;  // eval-set segment indices, inclusive
    std::uint32_t clip;
    int label;
  };
  std::vector<Query> queries;
  for (std::size_t c = 0; c + 1 < clip_first.size(); ++c) {
    for (std::size_t s = clip_first[c]; s < clip_first[c + 1];) {
      std::size_t e = s;
      while (e + 1 < clip_first[c + 1] && set.labels[e + 1] == set.labels[s]) ++e;
      if (set.labels[s] >= 0 && e - s + 1 >= min_run) {
        if (!windows) {
          queries.push_back({s, e, static_cast<std::uint32_t>(c), set.labels[s]});
        } else {
          for (std::size_t w = s; w + min_run - 1 <= e; ++w)
            queries.push_back({w, w + min_run - 1, static_cast<std::uint32_t>(c), set.labels[s]});
        }
      }
      s = e + 1;
    }
  }
  // Only queries whose label occurs in another trial can be answered correctly.
  std::erase_if(queries, [&](const Query& q) {
    for (std::size_t s = 0; s < n; ++s)
      if (set.labels[s] == q.label && set.groups[s] != set.groups[q.first]) return false;
    return true;
  });
  if (queries.empty()) throw input_error(*labels + ": no query run of " + std::to_string(min_run) + " segments has a label found in another trial");

  auto majority = [&](const std::vector<std::size_t>& weight_per_label) {
    return static_cast<int>(std::max_element(weight_per_label.begin(), weight_per_label.end()) - weight_per_label.begin());
  };
  const std::size_t classes = set.label_names.size();

  // deep: match_clips over the signatures.
  std::size_t deep_ok = 0;
  t0 = std::chrono::steady_clock::now();
  for (const Query& q : queries) {
    deepsig::MatchOptions mo;
    mo.k = 1;
    mo.exclude_clip = q.clip;
    const auto hits = deepsig::match_clips(
        db, std::span<const std::uint32_t>(sigs.data() + q.first * words, (q.last - q.first + 1) * words), mo);
    std::vector<std::size_t> votes(classes, 0);
    for (std::uint32_t id = hits.at(0).first_segment; id <= hits[0].last_segment; ++id)
      if (set.labels[id] >= 0) ++votes[static_cast<std::size_t>(set.labels[id])];
    if (majority(votes) == q.label) ++deep_ok;
  }
  const double deep_seconds = since(t0) + encode_seconds * static_cast<double>(queries.size()) / static_cast<double>(n);

  // dtw: subsequence DTW on the standardized raw frames, the query's segments' frames against
  // each other trial's frames (segments concatenated in order).
  const std::vector<std::vector<float>> z = standardized_raw(set);
  const std::size_t d = set.raw_dims;
  std::vector<std::vector<float>> trial_frames(clip_first.size() - 1);
  std::vector<std::vector<int>> trial_frame_labels(clip_first.size() - 1);
  for (std::size_t c = 0; c + 1 < clip_first.size(); ++c) {
    for (std::size_t s = clip_first[c]; s < clip_first[c + 1]; ++s) {
      trial_frames[c].insert(trial_frames[c].end(), z[s].begin(), z[s].end());
      trial_frame_labels[c].insert(trial_frame_labels[c].end(), z[s].size() / d, set.labels[s]);
    }
  }
  std::size_t dtw_ok = 0;
  t0 = std::chrono::steady_clock::now();
  for (std::size_t qi = 0; qi < queries.size(); ++qi) {
    const Query& q = queries[qi];
    std::vector<float> qf;
    for (std::size_t s = q.first; s <= q.last; ++s) qf.insert(qf.end(), z[s].begin(), z[s].end());
    const std::size_t qn = qf.size() / d;
    double best = std::numeric_limits<double>::infinity();
    std::size_t best_clip = 0, best_begin = 0, best_end = 0;
    for (std::size_t c = 0; c < trial_frames.size(); ++c) {
      if (c == q.clip) continue;
      const std::vector<float>& tf = trial_frames[c];
      const std::size_t tn = tf.size() / d;
      auto cost = [&](std::size_t i, std::size_t j) {
        double sum = 0.0;
        for (std::size_t k = 0; k < d; ++k) {
          const double x = static_cast<double>(qf[i * d + k]) - tf[j * d + k];
          sum += x * x;
        }
        return std::sqrt(sum);
      };
      deepsig::SubsequenceOptions so;
      so.abandon_above = best;
      const deepsig::SubsequenceMatch m = deepsig::dtw_subsequence(qn, tn, cost, so);
      if (m.cost < best) {
        best = m.cost;
        best_clip = c;
        best_begin = m.begin;
        best_end = m.end;
      }
    }
    std::vector<std::size_t> votes(classes, 0);
    for (std::size_t f = best_begin; f <= best_end; ++f)
      if (trial_frame_labels[best_clip][f] >= 0) ++votes[static_cast<std::size_t>(trial_frame_labels[best_clip][f])];
    if (majority(votes) == q.label) ++dtw_ok;
    progress.update("eval: dtw " + std::to_string(qi + 1) + "/" + std::to_string(queries.size()), false);
  }
  const double dtw_seconds = since(t0);

  // random: the chance that one segment drawn uniformly from the other trials has the label.
  double random = 0.0;
  for (const Query& q : queries) {
    std::size_t same = 0, total = 0;
    for (std::size_t s = 0; s < n; ++s) {
      if (set.groups[s] == set.groups[q.first]) continue;
      ++total;
      if (set.labels[s] == q.label) ++same;
    }
    random += static_cast<double>(same) / static_cast<double>(total);
  }
  random /= static_cast<double>(queries.size());
  std::size_t query_segments = 0;
  for (const Query& q : queries) query_segments += q.last - q.first + 1;
  progress.done("eval: " + std::to_string(queries.size()) + " queries (" +
                (windows ? "windows of " + std::to_string(min_run) : "runs of >= " + std::to_string(min_run)) +
                " segments, " + std::to_string(query_segments) + " segments in all) over " + std::to_string(n) +
                " segments of " + std::to_string(db.clip_count()) + " trials, " + std::to_string(classes) + " labels");
  const double nq = static_cast<double>(queries.size());
  struct Row {
    const char* name;
    double accuracy, seconds;
  };
  const Row rows[] = {{"deep", static_cast<double>(deep_ok) / nq, deep_seconds},
                      {"dtw", static_cast<double>(dtw_ok) / nq, dtw_seconds},
                      {"random", random, 0.0}};
  if (json) {
    std::printf("{\"labels\": %s, \"model\": %s, \"queries\": %zu, \"segments\": %zu, \"methods\": [",
                json_string(*labels).c_str(), json_string(*model_path).c_str(), queries.size(), n);
    for (std::size_t i = 0; i < 3; ++i)
      std::printf("%s{\"name\": \"%s\", \"accuracy\": %.6f, \"seconds\": %.3f}", i ? ", " : "", rows[i].name,
                  rows[i].accuracy, rows[i].seconds);
    std::printf("]}\n");
  } else {
    std::printf("%-8s %9s %8s %9s\n", "method", "accuracy", "queries", "seconds");
    for (const Row& r : rows) std::printf("%-8s %9.3f %8zu %9.3f\n", r.name, r.accuracy, queries.size(), r.seconds);
  }
  return 0;
}

}  // namespace

int cmd_eval(const Args& a) {
  if (a.positional.empty()) throw usage_error("eval needs 'retrieval', 'correlation', 'match' or 'reconstruction'");
  const std::string what = a.positional[0];
  if (what != "retrieval") {
    for (const char* only : {"channels", "weights", "match-segments", "match-cost", "per-label", "learn-weights"}) {
      if (a.value(only) || a.flag(only)) throw usage_error(std::string("--").append(only).append(" applies to eval retrieval only"));
    }
  }
  if (what == "retrieval") {
    if (a.positional.size() != 1) throw usage_error("eval retrieval takes no DATA (use --labels)");
    return eval_retrieval(a);
  }
  if (what == "correlation") {
    return eval_correlation(a, std::vector<std::string>(a.positional.begin() + 1, a.positional.end()));
  }
  if (what == "match") {
    if (a.positional.size() != 1) throw usage_error("eval match takes no DATA (use --labels)");
    return eval_match(a);
  }
  if (what == "reconstruction") {
    // Repair copies joint angles between clips of the database's rig; another rig's layout
    // would map them onto the wrong joints.
    if (a.value("layout")) throw usage_error("eval reconstruction does not take --layout (the model's layout is used)");
    return eval_reconstruction(a, std::vector<std::string>(a.positional.begin() + 1, a.positional.end()));
  }
  throw usage_error("eval needs 'retrieval', 'correlation', 'match' or 'reconstruction', got '" + what + "'");
}

}  // namespace cli
