// `deepsig train` and `deepsig index`.
#include "cli.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <thread>

namespace cli {

namespace {

std::optional<fs::path> asf_option(const Args& a) {
  if (const auto v = a.value("asf")) return fs::path(*v);
  return std::nullopt;
}

std::string required(const Args& a, const std::string& name, const std::string& what) {
  const auto v = a.value(name);
  if (!v) throw usage_error(a.command + " needs --" + name + " " + what);
  return *v;
}

// Work of one epoch of layer l of channel c, proportional to its products (visible x hidden).
double epoch_cost(const deepsig::Model& m, std::size_t c, std::size_t l) {
  const double v = static_cast<double>(l == 0 ? m.input_size(c) : m.layers()[l - 1]);
  return v * static_cast<double>(m.layers()[l]);
}

// --kernels SET: train with exactly that kernel set (math/cpu.hpp), as DEEPSIG_MAX_ISA=SET would,
// so that a model can be trained again, bit for bit, on another machine: the sets round
// differently and training grows the difference into another model. Refused, before any work,
// when the CPU cannot run the set or DEEPSIG_MAX_ISA caps it below.
void use_kernel_set(const std::string& name) {
  deepsig::KernelSet want{};
  if (!deepsig::parse_kernel_set(name.c_str(), want)) {
    throw usage_error("--kernels must be baseline, avx2 or avx512, got '" + name + "'");
  }
  if (!deepsig::kernel_set_supported(want)) {
    throw input_error("--kernels " + name + ": this CPU (or this build) cannot run the " + name + " kernels");
  }
  (void)deepsig::set_max_kernel_set(want);
  const deepsig::KernelSet got = deepsig::active_kernel_set();
  if (got != want) {
    const char* env = std::getenv("DEEPSIG_MAX_ISA");
    throw input_error("--kernels " + name + ": DEEPSIG_MAX_ISA=" + std::string(env ? env : "") + " caps the kernel set at " +
                      deepsig::kernel_set_name(got) + "; unset it or ask for " + deepsig::kernel_set_name(got));
  }
}

}  // namespace

int cmd_train(const Args& a_in) {
  Args a = a_in;
  a.command = "train";
  const fs::path output = required(a, "output", "MODEL (-o MODEL)");
  const std::string kind_name = a.value_or("features", "positions");
  const auto kind = deepsig::parse_feature_kind(kind_name);
  if (!kind) throw usage_error("--features must be angles or positions, got '" + kind_name + "'");
  // The defaults are the variant that retrieves best in docs/evaluation.md: positions features,
  // overlapping windows as training segments, 50 epochs of CD-1 and 10 of fine-tuning. The
  // paper's recipe is --features angles --segments auto --finetune 0.
  const SegmentSpec segments = parse_segment_spec(a.value_or("segments", "windows:120:30"));
  if (a.positional.empty() && segments.kind != SegmentSpec::Kind::table) {
    throw usage_error("train needs DATA (files or folders)");
  }
  const auto epochs = static_cast<std::uint32_t>(a.count("epochs", 50, 1, 100000));
  const auto finetune = static_cast<std::uint32_t>(a.count("finetune", 10, 0, 100000));
  const auto denoiser_epochs = static_cast<std::uint32_t>(a.count("denoiser-epochs", 100, 0, 100000));
  const std::uint64_t seed = a.count("seed", 1, 0, ~std::size_t{0});
  const unsigned hw = (std::max)(1u, std::thread::hardware_concurrency());
  const auto threads = static_cast<unsigned>(a.count("threads", hw, 1, 1024));
  const double fps = a.number("fps", 120.0, 1e-6, 1e6);
  if (const auto k = a.value("kernels")) use_kernel_set(*k);

  // The CMU layout, or the user's rig from --layout FILE (docs/layout.md); the model records it.
  const deepsig::LayoutSpec layout = a.value("layout") ? deepsig::read_layout_file(*a.value("layout"))
                                                       : deepsig::make_layout_spec<deepsig::CmuLayout>();
  const deepsig::FeatureSpec features{*kind, 50};
  Progress progress;
  const auto start = std::chrono::steady_clock::now();
  Corpus corpus = build_corpus(a.positional, segments, layout, features, asf_option(a), fps, progress);
  if (corpus.features.rows() == 0) {
    throw input_error("no training segments (" + std::to_string(corpus.failed) + " files could not be used)");
  }
  progress.done("train: " + std::to_string(corpus.features.rows()) + " segments from " +
                std::to_string(corpus.clips.size()) + " clips (" + segments.describe() + " segments, " + kind_name +
                " features)" + (corpus.failed ? ", " + std::to_string(corpus.failed) + " files skipped" : ""));

  deepsig::Model model(layout, features, {200, 128, 64, 32});
  deepsig::EncoderTrainOptions opt;
  opt.seed = seed;
  opt.threads = threads;
  opt.layers.gaussian.epochs = epochs;
  opt.layers.bernoulli.epochs = epochs;
  opt.finetune.epochs = finetune;

  // Progress: the fraction of all epochs' work done, weighted by each layer's cost.
  // A fine-tuning epoch runs every layer forward and backward twice (encoder and decoder):
  // about 1.5 CD-1 epochs of every layer.
  double total = 0.0;
  std::vector<double> ft_cost(model.channels(), 0.0);
  for (std::size_t c = 0; c < model.channels(); ++c) {
    for (std::size_t l = 0; l < model.layers().size(); ++l) {
      total += epoch_cost(model, c, l) * epochs;
      ft_cost[c] += 1.5 * epoch_cost(model, c, l);
    }
    total += ft_cost[c] * finetune;
  }
  double done = 0.0;
  const auto train_start = std::chrono::steady_clock::now();
  const auto views = corpus.features.views();
  const deepsig::EncoderTrainReport report = model.train(views, opt, [&](const deepsig::EpochStats& s) {
    const bool fine_tuning = s.layer >= model.layers().size();
    done += fine_tuning ? ft_cost[s.channel] : epoch_cost(model, s.channel, s.layer);
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - train_start).count();
    const double left = done > 0.0 ? elapsed * (total - done) / done : 0.0;
    char buf[256];
    const std::string stage = fine_tuning ? std::string("fine-tuning")
                                          : "layer " + std::to_string(s.layer + 1) + "/" + std::to_string(model.layers().size());
    std::snprintf(buf, sizeof buf, "train: channel %s %s epoch %u/%u  reconstruction %.4f  %3.0f%%  %s left",
                  model.layout().channels[s.channel].name.c_str(), stage.c_str(), s.epoch, s.epochs,
                  s.reconstruction_error, 100.0 * done / total, format_seconds(left).c_str());
    progress.update(buf, s.epoch == s.epochs);
    return true;
  });
  // Model::train is transactional: a training_error propagates before anything is written, and
  // a stopped run leaves the model untrained. This callback never stops, but never write a
  // model that did not finish.
  if (report.stopped || !model.trained()) {
    throw deepsig::training_error("training did not finish; " + output.string() + " was not written");
  }
  // The top RBM that repairs a channel (paper section 4.3), trained on the training segments'
  // signatures (learn/denoiser.hpp).
  if (denoiser_epochs > 0) {
    const auto t_dn = std::chrono::steady_clock::now();
    std::vector<std::uint32_t> words(corpus.features.rows() * model.words_per_signature());
    model.encode(views, words);
    deepsig::SignatureDenoiser denoiser(model.channels(), model.bits_per_channel(), 128);
    deepsig::DenoiserTrainOptions dopt;
    dopt.epochs = denoiser_epochs;
    dopt.seed = seed ^ 0x70B5EED5ull;
    (void)denoiser.train(words, dopt, [&](const deepsig::EpochStats& s) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "train: denoiser epoch %u/%u  wrong bits in the removed channel %.3f", s.epoch,
                    s.epochs, s.reconstruction_error);
      progress.update(buf, s.epoch == s.epochs);
      return true;
    });
    model.set_denoiser(std::move(denoiser));
    char buf[200];
    std::snprintf(buf, sizeof buf, "train: denoiser (%zu-128 top RBM) trained in %s", model.signature_bits(),
                  format_seconds(std::chrono::duration<double>(std::chrono::steady_clock::now() - t_dn).count()).c_str());
    progress.done(buf);
  }
  deepsig::save_model(model, output);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  char buf[512];
  std::snprintf(buf, sizeof buf, "wrote %s: layout %s, %s features x %u frames, layers %s (%zu-bit signatures), "
                "%u epochs + %u fine-tuning, seed %llu, %zu segments, %s",
                output.string().c_str(), layout.name.c_str(), kind_name.c_str(), features.frames,
                model.layers_string().c_str(), model.signature_bits(), epochs, finetune,
                static_cast<unsigned long long>(seed),
                corpus.features.rows(), format_seconds(secs).c_str());
  progress.done(buf);
  return corpus.failed ? 2 : 0;
}

int cmd_index(const Args& a_in) {
  Args a = a_in;
  a.command = "index";
  const fs::path model_path = required(a, "model", "MODEL");
  const fs::path output = required(a, "output", "DB (-o DB)");
  const SegmentSpec segments = parse_segment_spec(a.value_or("segments", "auto"));
  if (a.positional.empty() && segments.kind != SegmentSpec::Kind::table) throw usage_error("index needs DATA");
  const double fps = a.number("fps", 120.0, 1e-6, 1e6);
  const deepsig::Model model = deepsig::read_model(model_path);
  if (!model.trained()) throw input_error(model_path.string() + " is not a trained model");

  Progress progress;
  const auto start = std::chrono::steady_clock::now();
  Corpus corpus = build_corpus(a.positional, segments, input_layout(a, model), model.features(), asf_option(a), fps, progress);
  const std::size_t words = model.words_per_signature();
  std::vector<std::uint32_t> sigs(corpus.features.rows() * words);
  const auto views = corpus.features.views();
  model.encode(views, sigs);

  std::vector<std::string> names;
  for (const auto& ch : model.layout().channels) names.push_back(ch.name);
  deepsig::MotionDatabase db(model.channels(), model.bits_per_channel(), names);
  db.set_model_info({model.layout().name, std::string(deepsig::feature_kind_name(model.features().kind)),
                     deepsig::model_fingerprint(model)});
  std::size_t row = 0;
  for (const Corpus::ClipEntry& e : corpus.clips) {
    const std::span<const std::uint32_t> w(sigs.data() + row * words, e.segments.size() * words);
    db.add_clip(deepsig::ClipInfo{e.path.string(), e.fps, e.frames}, e.segments, w);
    row += e.segments.size();
  }
  db.shrink_to_fit();
  deepsig::save_database(db, output);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  progress.done("wrote " + output.string() + ": " + std::to_string(db.size()) + " segments from " +
                std::to_string(db.clip_count()) + " clips (" + segments.describe() + " segments), " +
                std::to_string(db.memory_bytes()) + " bytes in memory, " + format_seconds(secs) +
                (corpus.failed ? ", " + std::to_string(corpus.failed) + " files skipped" : ""));
  return corpus.failed ? 2 : 0;
}

}  // namespace cli
