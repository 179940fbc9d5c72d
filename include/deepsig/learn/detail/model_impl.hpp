// deepsig: implementation of learn/model.hpp. Include learn/model.hpp instead.
#pragma once

#include <bit>
#include <cmath>
#include <utility>

#include "deepsig/learn/detail/train_channels.hpp"
#include "deepsig/learn/model.hpp"

DEEPSIG_BEGIN_NAMESPACE

inline Model::Model(LayoutSpec layout, FeatureSpec features, std::vector<std::size_t> layers)
    : layout_(std::move(layout)), features_(features), layers_(std::move(layers)) {
  layout_.validate();
  if (layers_.empty()) throw error("model: needs at least one layer");
  for (const std::size_t h : layers_)
    if (h == 0) throw error("model: every layer needs at least one hidden unit");
  if (features_.frames == 0) throw error("model: segments need at least one frame");
  if (features_.kind != FeatureKind::angles && features_.kind != FeatureKind::positions) {
    throw error("model: unknown feature kind");
  }
  if (features_.kind == FeatureKind::positions && !layout_.has_joints()) {
    throw error("model: layout '" + layout_.name + "' lists no joints, so it cannot use positions features");
  }
  for (std::size_t c = 0; c < layout_.channels.size(); ++c) {
    const std::size_t n = channel_input_size(layout_, features_, c);
    standardizers_.emplace_back(n);
    stacks_.emplace_back(n, std::span<const std::size_t>(layers_));
  }
  repack();
}

inline std::vector<std::size_t> Model::input_sizes() const {
  std::vector<std::size_t> s;
  for (const RbmStack& st : stacks_) s.push_back(st.input_size());
  return s;
}

inline std::string Model::layers_string() const {
  std::string s;
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    if (i != 0) s += '-';
    s += std::to_string(layers_[i]);
  }
  return s;
}

inline void Model::repack() {
  packed_.assign(stacks_.size(), {});
  for (std::size_t c = 0; c < stacks_.size(); ++c) {
    const RbmStack& st = stacks_[c];
    packed_[c].resize(st.layer_count());
    packed_[c][0].pack(st.bottom().weights());
    for (std::size_t l = 1; l < st.layer_count(); ++l) packed_[c][l].pack(st.upper(l).weights());
  }
}

inline void Model::set_format_version(std::uint32_t v) {
  if (v != kModelFormatVersion2 && v != kModelFormatVersion3 && v != kModelFormatVersion4) {
    throw error("model: format version " + std::to_string(v) + " cannot hold a Model (2, 3 or 4)");
  }
  format_version_ = v;
}

inline void Model::set_training_kernel_set(std::string name) {
  if (name.size() > 255) throw error("model: a kernel set name of " + std::to_string(name.size()) + " bytes");
  training_kernel_set_ = std::move(name);
}

inline void Model::set_size_joints(std::vector<std::string> joints) {
  LayoutSpec lay = layout_;
  lay.size_joints = std::move(joints);
  lay.validate();
  layout_ = std::move(lay);
}

inline void Model::set_denoiser(SignatureDenoiser d) {
  if (!d.empty() && (d.channels() != channels() || d.bits_per_channel() != bits_per_channel())) {
    throw shape_error("model: a denoiser for " + std::to_string(d.channels()) + " channels of " +
                      std::to_string(d.bits_per_channel()) + " bits does not fit signatures of " +
                      std::to_string(channels()) + " channels of " + std::to_string(bits_per_channel()) + " bits");
  }
  denoiser_ = std::move(d);
}

inline void Model::set_channel(std::size_t c, Standardizer st, RbmStack stack) {
  if (c >= stacks_.size()) throw error("model: no channel " + std::to_string(c));
  if (st.size() != stacks_[c].input_size() || stack.input_size() != stacks_[c].input_size() ||
      stack.layer_count() != layers_.size()) {
    throw error("model: channel " + std::to_string(c) + " parameters have the wrong shape");
  }
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    if (stack.hidden_size(l) != layers_[l]) throw error("model: channel " + std::to_string(c) + " layer sizes differ");
  }
  standardizers_[c] = std::move(st);
  stacks_[c] = std::move(stack);
  packed_.resize(stacks_.size());
  packed_[c].resize(stacks_[c].layer_count());
  packed_[c][0].pack(stacks_[c].bottom().weights());
  for (std::size_t l = 1; l < stacks_[c].layer_count(); ++l) packed_[c][l].pack(stacks_[c].upper(l).weights());
}

inline EncoderTrainReport Model::train(std::span<const MatrixView<const float>> data, const EncoderTrainOptions& options,
                                       const ProgressCallback& progress) {
  std::vector<MatrixRowSource> sources;
  sources.reserve(data.size());
  for (const MatrixView<const float>& m : data) sources.emplace_back(m);
  std::vector<RowSource*> pointers;
  for (MatrixRowSource& s : sources) pointers.push_back(&s);
  return train(std::span<RowSource* const>(pointers), options, progress);
}

inline EncoderTrainReport Model::train(std::span<RowSource* const> data, const EncoderTrainOptions& options,
                                       const ProgressCallback& progress) {
  const std::size_t channels = stacks_.size();
  if (data.size() != channels) {
    throw training_error("model: " + std::to_string(data.size()) + " channels of training data, the model has " +
                         std::to_string(channels));
  }
  if (channels == 0) throw training_error("model: no channels");
  for (std::size_t c = 0; c < channels; ++c) {
    if (data[c] == nullptr) throw training_error("model: no training data for channel " + std::to_string(c));
  }
  if (options.threads > 1) detail::check_distinct_sources(data);
  const std::size_t n = data[0]->rows();
  if (n == 0) throw training_error("model: no training segments");
  for (std::size_t c = 0; c < channels; ++c) {
    const std::string& name = layout_.channels[c].name;
    if (data[c]->cols() != input_size(c)) {
      throw training_error("channel '" + name + "': training data has " + std::to_string(data[c]->cols()) +
                           " columns, expected " + std::to_string(input_size(c)));
    }
    if (data[c]->rows() != n) {
      throw training_error("channel '" + name + "': " + std::to_string(data[c]->rows()) + " segments, channel '" +
                           layout_.channels[0].name + "' has " + std::to_string(n));
    }
  }
  // Train into copies: a stop or an exception leaves the model as it was.
  std::vector<Standardizer> st = standardizers_;
  std::vector<RbmStack> stacks = stacks_;
  const std::vector<StackTrainReport> reports =
      detail::train_channels(channels, options.threads, progress, [&](std::size_t c, const ProgressCallback& serialized) {
        // No standardized copy: the source is read (and standardized) a batch at a time.
        st[c].fit(*data[c]);
        StandardizedRowSource standardized(*data[c], st[c]);
        Rng rng(derive_seed(options.seed, c));
        const std::string name = "channel '" + layout_.channels[c].name + "'";
        StackTrainReport r = stacks[c].train(standardized, options.layers, rng, c, name, serialized);
        if (r.stopped || options.finetune.epochs == 0) return r;
        // Beyond the paper: fine-tune the unrolled stack as an autoencoder (learn/finetune.hpp).
        // Its epochs are reported as layer `layers_.size()` of the channel.
        const std::size_t ft_layer = layers_.size();
        const FinetuneReport ft = finetune_autoencoder(
            stacks[c], standardized, options.finetune, rng, [&](std::uint32_t epoch, double loss) {
              EpochStats s;
              s.channel = c;
              s.layer = ft_layer;
              s.epoch = epoch;
              s.epochs = options.finetune.epochs;
              s.reconstruction_error = loss;
              r.epochs.push_back(s);
              return serialized(s);
            });
        r.stopped = r.stopped || ft.stopped;
        return r;
      });
  EncoderTrainReport report;
  for (const auto& r : reports) {
    report.epochs.insert(report.epochs.end(), r.epochs.begin(), r.epochs.end());
    report.stopped = report.stopped || r.stopped;
  }
  // Commit only a finished run: a stop leaves the model as it was, like an exception.
  if (report.stopped) return report;
  standardizers_ = std::move(st);
  stacks_ = std::move(stacks);
  options_ = options;
  trained_ = true;
  training_kernel_set_ = kernel_set_name(active_kernel_set());
  denoiser_ = SignatureDenoiser();
  repack();
  return report;
}

inline void Model::encode(std::span<const MatrixView<const float>> inputs, std::span<std::uint32_t> out) const {
  ModelWorkspace work;
  encode(inputs, out, work);
}

inline void Model::encode(std::span<const MatrixView<const float>> inputs, std::span<std::uint32_t> out,
                          ModelWorkspace& work) const {
  const std::size_t channels = stacks_.size();
  if (inputs.size() != channels) {
    throw shape_error("model: " + std::to_string(inputs.size()) + " input channels, the model has " +
                      std::to_string(channels));
  }
  const std::size_t n = channels == 0 ? 0 : inputs[0].rows();
  const std::size_t words = words_per_signature();
  if (out.size() != n * words) {
    throw shape_error("model: output has " + std::to_string(out.size()) + " words, " + std::to_string(n) +
                      " signatures need " + std::to_string(n * words));
  }
  for (std::size_t c = 0; c < channels; ++c) {
    if (inputs[c].rows() != n || inputs[c].cols() != input_size(c)) {
      throw shape_error("model: channel '" + layout_.channels[c].name + "' input is " +
                        std::to_string(inputs[c].rows()) + " x " + std::to_string(inputs[c].cols()) + ", expected " +
                        std::to_string(n) + " x " + std::to_string(input_size(c)));
    }
  }
  std::fill(out.begin(), out.end(), 0u);
  if (n == 0) return;
  const std::size_t chunk = (std::min)(kEncodeChunk, n);
  std::size_t widest = 0;
  for (std::size_t c = 0; c < channels; ++c) widest = (std::max)(widest, input_size(c));
  if (work.standardized.rows() < chunk || work.standardized.cols() != widest) work.standardized.resize(chunk, widest);
  const std::size_t layers = layers_.size();
  work.layers.resize(layers);
  for (std::size_t l = 0; l < layers; ++l) {
    if (work.layers[l].rows() < chunk || work.layers[l].cols() != layers_[l]) work.layers[l].resize(chunk, layers_[l]);
  }
  const std::size_t bits = bits_per_channel();
  for (std::size_t c = 0; c < channels; ++c) {
    const RbmStack& st = stacks_[c];
    for (std::size_t start = 0; start < n; start += chunk) {
      const std::size_t rows = (std::min)(chunk, n - start);
      const MatrixView<float> x = work.standardized.view().block(0, 0, rows, input_size(c));
      standardizers_[c].apply(inputs[c].rows_range(start, rows), x);
      st.bottom().hidden_probabilities(x, packed_[c][0], work.layers[0].view().rows_range(0, rows));
      for (std::size_t l = 1; l < layers; ++l) {
        st.upper(l).hidden_probabilities(work.layers[l - 1].view().rows_range(0, rows), packed_[c][l],
                                         work.layers[l].view().rows_range(0, rows));
      }
      const MatrixView<const float> top = work.layers[layers - 1].view().rows_range(0, rows);
      for (std::size_t r = 0; r < rows; ++r) {
        std::uint32_t* sig = out.data() + (start + r) * words;
        const auto p = top.row(r);
        for (std::size_t j = 0; j < bits; ++j) {
          const std::size_t bit = c * bits + j;
          sig[bit / 32] |= static_cast<std::uint32_t>(p[j] > 0.5f) << (bit % 32);
        }
      }
    }
  }
}

// ---- files ---------------------------------------------------------------------------------

namespace detail {
inline constexpr std::size_t kMaxLayoutEntries = 4096;
inline constexpr std::uint32_t kMaxModelFrames = 10000;
inline constexpr std::uint32_t kMaxLayerSize = 1u << 16;
}  // namespace detail

namespace detail {
inline constexpr std::size_t kModelHeaderBytes = 24;  // magic, version, size, CRC
inline constexpr std::uint32_t kMaxModelSections = 16;
inline constexpr std::uint32_t kMaxDenoiserHidden = 1u << 16;

inline bool model_has_sections(const Model& m) noexcept {
  return !m.training_kernel_set().empty() || m.has_denoiser() || !m.layout().size_joints.empty();
}

inline void write_section(BinaryWriter& w, std::string_view tag, const std::string& payload) {
  w.put_bytes(tag);
  w.put_u64(payload.size());
  w.put_bytes(payload);
}

inline std::string denoiser_payload(const SignatureDenoiser& d) {
  BinaryWriter p;
  p.put_u32(static_cast<std::uint32_t>(d.channels()));
  p.put_u32(static_cast<std::uint32_t>(d.bits_per_channel()));
  p.put_u32(static_cast<std::uint32_t>(d.hidden()));
  const DenoiserTrainOptions& o = d.options();
  p.put_u32(o.epochs);
  p.put_u32(o.batch_size);
  p.put_f32(o.learning_rate);
  p.put_f32(o.momentum_initial);
  p.put_f32(o.momentum_final);
  p.put_u32(o.momentum_switch_epoch);
  p.put_f32(o.weight_decay);
  p.put_f32(o.init_stddev);
  p.put_f32(o.corrupt_fraction);
  p.put_u64(o.seed);
  p.put_u8(d.trained() ? 1 : 0);
  write_rbm(p, d.rbm());
  return p.take();
}

}  // namespace detail

inline std::uint32_t model_file_version(const Model& m) noexcept {
  return detail::model_has_sections(m) ? kModelFormatVersion4 : m.format_version();
}

namespace detail {
// The bytes of the file, and where the encoder's part (the fingerprint's range) ends.
inline std::string serialize_model_impl(const Model& m, std::size_t& encoder_end);
}  // namespace detail

inline std::string serialize_model(const Model& m) {
  std::size_t end = 0;
  return detail::serialize_model_impl(m, end);
}

inline std::string detail::serialize_model_impl(const Model& m, std::size_t& encoder_end) {
  BinaryWriter w;
  const std::uint32_t version = model_file_version(m);
  const bool sections = version == kModelFormatVersion4;
  put_file_header(w, kModelMagic, version);
  const LayoutSpec& lay = m.layout();
  w.put_string(lay.name);
  w.put_u32(static_cast<std::uint32_t>(lay.channels.size()));
  for (const ChannelSpecRt& ch : lay.channels) {
    w.put_string(ch.name);
    w.put_u32(static_cast<std::uint32_t>(ch.dofs.size()));
    for (const DofSpec& d : ch.dofs) {
      w.put_string(d.bone);
      w.put_u8(static_cast<std::uint8_t>(d.kind));
    }
    for (const float x : ch.velocity_weights) w.put_f32(x);
    w.put_u32(static_cast<std::uint32_t>(ch.joints.size()));
    for (const std::string& j : ch.joints) w.put_string(j);
  }
  w.put_u8(static_cast<std::uint8_t>(m.features().kind));
  w.put_u32(m.features().frames);
  w.put_u32(static_cast<std::uint32_t>(m.layers().size()));
  for (const std::size_t l : m.layers()) w.put_u32(static_cast<std::uint32_t>(l));
  detail::write_options(w, m.options().layers.gaussian);
  detail::write_options(w, m.options().layers.bernoulli);
  w.put_u64(m.options().seed);
  w.put_u32(m.options().threads);
  const FinetuneOptions& ft = m.options().finetune;
  w.put_u32(ft.epochs);
  w.put_u32(ft.batch_size);
  w.put_f32(ft.learning_rate);
  w.put_f32(ft.momentum);
  w.put_f32(ft.weight_decay);
  w.put_f32(ft.code_noise_stddev);
  w.put_u8(m.trained() ? 1 : 0);
  for (std::size_t c = 0; c < m.channels(); ++c) {
    const Standardizer& st = m.standardizer(c);
    w.put_u32(static_cast<std::uint32_t>(st.size()));
    w.put_f32_array(st.mean());
    w.put_f32_array(st.stddev());
    const RbmStack& stack = m.stack(c);
    detail::write_rbm(w, stack.bottom());
    for (std::size_t l = 1; l < stack.layer_count(); ++l) detail::write_rbm(w, stack.upper(l));
  }
  encoder_end = w.bytes().size();
  if (sections) {
    const bool kset = !m.training_kernel_set().empty();
    const std::vector<std::string>& size_joints = m.layout().size_joints;
    w.put_u32((kset ? 1u : 0u) + (size_joints.empty() ? 0u : 1u) + (m.has_denoiser() ? 1u : 0u));
    if (kset) {
      BinaryWriter p;
      p.put_string(m.training_kernel_set());
      detail::write_section(w, "KSET", p.take());
    }
    if (!size_joints.empty()) {
      BinaryWriter p;
      p.put_u32(static_cast<std::uint32_t>(size_joints.size()));
      for (const std::string& j : size_joints) p.put_string(j);
      detail::write_section(w, "SIZE", p.take());
    }
    if (m.has_denoiser()) detail::write_section(w, "TRBM", detail::denoiser_payload(m.denoiser()));
  }
  std::string bytes = w.take();
  seal_file(bytes);
  return bytes;
}

namespace detail {

inline SignatureDenoiser read_denoiser(BinaryReader& r, const Model& m, std::size_t end) {
  std::size_t at = r.position();
  const std::uint32_t channels = r.u32("denoiser channels");
  const std::uint32_t bits = r.u32("denoiser bits per channel");
  if (channels != m.channels() || bits != m.bits_per_channel()) {
    r.fail(at, "the denoiser is for " + std::to_string(channels) + " channels of " + std::to_string(bits) +
                   " bits, the model's signatures have " + std::to_string(m.channels()) + " of " +
                   std::to_string(m.bits_per_channel()));
  }
  at = r.position();
  const std::uint32_t hidden = r.u32("denoiser hidden units");
  if (hidden == 0 || hidden > kMaxDenoiserHidden) {
    r.fail(at, "denoiser hidden units " + std::to_string(hidden) + " is not 1-" + std::to_string(kMaxDenoiserHidden));
  }
  const double floats = static_cast<double>(channels) * bits * hidden + channels * bits + hidden;
  if (floats * 4.0 > static_cast<double>(end - r.position())) {
    r.fail(at, "truncated: the denoiser's shape needs " + std::to_string(static_cast<unsigned long long>(floats * 4.0)) +
                   " bytes of parameters, its section holds " + std::to_string(end - r.position()));
  }
  DenoiserTrainOptions o;
  o.epochs = r.u32("denoiser epochs");
  o.batch_size = r.u32("denoiser batch size");
  o.learning_rate = read_option_f32(r, "denoiser learning rate");
  o.momentum_initial = read_option_f32(r, "denoiser initial momentum");
  o.momentum_final = read_option_f32(r, "denoiser final momentum");
  o.momentum_switch_epoch = r.u32("denoiser momentum switch epoch");
  o.weight_decay = read_option_f32(r, "denoiser weight decay");
  o.init_stddev = read_option_f32(r, "denoiser init stddev");
  o.corrupt_fraction = read_option_f32(r, "denoiser corrupt fraction");
  o.seed = r.u64("denoiser seed");
  const bool trained = read_flag(r, "denoiser trained flag") != 0;
  SignatureDenoiser d(channels, bits, hidden);
  BernoulliRbm rbm(static_cast<std::size_t>(channels) * bits, hidden);
  read_rbm(r, rbm, "the denoiser");
  d.set_parameters(std::move(rbm), o, trained);
  return d;
}

inline void read_model_sections(BinaryReader& r, Model& m) {
  std::size_t at = r.position();
  const std::uint32_t count = r.u32("section count");
  if (count > kMaxModelSections) {
    r.fail(at, std::to_string(count) + " sections (at most " + std::to_string(kMaxModelSections) + ")");
  }
  bool seen_kset = false, seen_size = false, seen_trbm = false;
  for (std::uint32_t i = 0; i < count; ++i) {
    at = r.position();
    const std::string tag(r.bytes(4, "section tag"));
    const std::uint64_t size = r.u64("section size");
    if (size > r.remaining()) {
      r.fail(at, "section '" + tag + "' claims " + std::to_string(size) + " bytes, only " +
                     std::to_string(r.remaining()) + " remain");
    }
    const std::size_t end = r.position() + static_cast<std::size_t>(size);
    if (tag == "KSET" && !seen_kset) {
      seen_kset = true;
      m.set_training_kernel_set(std::string(r.string(255, "kernel set")));
    } else if (tag == "SIZE" && !seen_size) {
      seen_size = true;
      const std::size_t count_at = r.position();
      const std::uint32_t joints = r.u32("size joint count");
      if (joints != 2) r.fail(count_at, "the size section names " + std::to_string(joints) + " joints, not 2");
      std::vector<std::string> names;
      for (std::uint32_t k = 0; k < joints; ++k) names.emplace_back(r.string(kMaxModelName, "size joint"));
      try {
        m.set_size_joints(std::move(names));
      } catch (const error& e) {
        r.fail(count_at, std::string("invalid size joints: ") + e.what());
      }
    } else if (tag == "TRBM" && !seen_trbm) {
      seen_trbm = true;
      m.set_denoiser(read_denoiser(r, m, end));
    } else if (tag == "KSET" || tag == "SIZE" || tag == "TRBM") {
      r.fail(at, "section '" + tag + "' appears twice");
    } else {
      std::string shown;
      for (const char ch : tag) shown += (ch >= 32 && ch < 127) ? ch : '?';
      r.fail(at, "unknown section '" + shown + "' (written by a newer deepsig?)");
    }
    if (r.position() > end) r.fail(at, "section '" + tag + "' is shorter than its content");
    if (r.position() < end) {
      r.fail(r.position(), "section '" + tag + "' has " + std::to_string(end - r.position()) +
                               " bytes its content does not account for");
    }
  }
}

}  // namespace detail

inline Model parse_model_bytes(std::string_view bytes, const std::string& file) {
  BinaryReader r(bytes, file);
  std::uint32_t file_version = kModelFormatVersion2;
  (void)read_file_header(r, bytes, kModelMagic, "model", [&](std::uint32_t version) {
    if (version == kModelFormatVersion) {
      r.fail(8, "a format version 1 model: it does not describe its layout's DOFs and features, so only a program "
                "compiled with its MultiChannelEncoder type can load it (deepsig::load_model<Encoder>); retrain it "
                "with this version to use it here");
    }
    if (version != kModelFormatVersion2 && version != kModelFormatVersion3 && version != kModelFormatVersion4) {
      r.fail(8, "unsupported model format version " + std::to_string(version) + " (this build reads versions 1 to 4)");
    }
    file_version = version;
  });
  std::size_t at = r.position();

  LayoutSpec lay;
  lay.name = std::string(r.string(detail::kMaxModelName, "layout name"));
  const std::size_t channels = r.count(4, detail::kMaxModelChannels, "channel count");
  for (std::size_t c = 0; c < channels; ++c) {
    ChannelSpecRt ch;
    ch.name = std::string(r.string(detail::kMaxModelName, "channel name"));
    const std::size_t dofs = r.count(5, detail::kMaxLayoutEntries, "DOF count");
    for (std::size_t k = 0; k < dofs; ++k) {
      DofSpec d;
      d.bone = std::string(r.string(detail::kMaxModelName, "bone name"));
      at = r.position();
      const std::uint8_t kind = r.u8("DOF kind");
      if (kind > 5) r.fail(at, "DOF kind " + std::to_string(kind) + " is not one of 0-5 (tx ty tz rx ry rz)");
      d.kind = static_cast<DofKind>(kind);
      ch.dofs.push_back(std::move(d));
    }
    at = r.position();
    ch.velocity_weights.resize(dofs);
    r.f32_array(ch.velocity_weights, "velocity weights");
    const std::size_t joints = r.count(4, detail::kMaxLayoutEntries, "joint count");
    for (std::size_t k = 0; k < joints; ++k) ch.joints.emplace_back(r.string(detail::kMaxModelName, "joint name"));
    lay.channels.push_back(std::move(ch));
  }
  at = r.position();
  try {
    lay.validate();
  } catch (const error& e) {
    r.fail(at, std::string("invalid layout: ") + e.what());
  }
  FeatureSpec features;
  at = r.position();
  const std::uint8_t kind = r.u8("feature kind");
  if (kind != 1 && kind != 2) r.fail(at, "feature kind " + std::to_string(kind) + " is not 1 (angles) or 2 (positions)");
  features.kind = static_cast<FeatureKind>(kind);
  at = r.position();
  features.frames = r.u32("frames");
  if (features.frames == 0 || features.frames > detail::kMaxModelFrames) {
    r.fail(at, "frames per segment is " + std::to_string(features.frames) + ", not 1-" +
                   std::to_string(detail::kMaxModelFrames));
  }
  if (features.kind == FeatureKind::positions && !lay.has_joints()) {
    r.fail(at, "positions features but the layout lists no joints");
  }
  at = r.position();
  const std::size_t nlayers = r.count(4, detail::kMaxModelLayers, "layer count");
  if (nlayers == 0) r.fail(at, "the model has no layers");
  std::vector<std::size_t> layers;
  for (std::size_t l = 0; l < nlayers; ++l) {
    at = r.position();
    const std::uint32_t h = r.u32("layer size");
    if (h == 0 || h > detail::kMaxLayerSize) {
      r.fail(at, "layer size " + std::to_string(h) + " is not 1-" + std::to_string(detail::kMaxLayerSize));
    }
    layers.push_back(h);
  }
  // Every parameter must fit in the bytes left before the model is allocated.
  at = r.position();
  double floats = 0.0;
  for (std::size_t c = 0; c < lay.channels.size(); ++c) {
    const double n = static_cast<double>(channel_input_size(lay, features, c));
    double v = n;
    floats += 2.0 * n;
    for (const std::size_t h : layers) {
      floats += v * static_cast<double>(h) + v + static_cast<double>(h);
      v = static_cast<double>(h);
    }
  }
  if (floats * 4.0 > static_cast<double>(r.remaining())) {
    r.fail(at, "truncated: the model's shape needs " + std::to_string(static_cast<unsigned long long>(floats * 4.0)) +
                   " bytes of parameters, only " + std::to_string(r.remaining()) + " remain");
  }
  EncoderTrainOptions options;
  options.layers.gaussian = detail::read_options(r);
  options.layers.bernoulli = detail::read_options(r);
  options.seed = r.u64("seed");
  options.threads = r.u32("channel threads");
  options.finetune.epochs = r.u32("fine-tuning epochs");
  options.finetune.batch_size = r.u32("fine-tuning batch size");
  options.finetune.learning_rate = detail::read_option_f32(r, "fine-tuning learning rate");
  options.finetune.momentum = detail::read_option_f32(r, "fine-tuning momentum");
  options.finetune.weight_decay = detail::read_option_f32(r, "fine-tuning weight decay");
  options.finetune.code_noise_stddev = detail::read_option_f32(r, "fine-tuning code noise");
  const bool trained = detail::read_flag(r, "trained flag") != 0;

  Model m(std::move(lay), features, std::move(layers));
  m.set_options(options);
  m.set_trained(trained);
  m.set_format_version(file_version);
  for (std::size_t c = 0; c < m.channels(); ++c) {
    const std::string channel = "channel " + std::to_string(c) + " ('" + m.layout().channels[c].name + "')";
    at = r.position();
    const std::size_t n = r.count(8, m.input_size(c), channel + " input size");
    if (n != m.input_size(c)) {
      r.fail(at, channel + " has " + std::to_string(n) + " inputs, expected " + std::to_string(m.input_size(c)));
    }
    std::vector<float> mean(n), stddev(n);
    at = r.position();
    r.f32_array(mean, "means");
    r.f32_array(stddev, "standard deviations");
    Standardizer st;
    try {
      st = Standardizer(std::move(mean), std::move(stddev));
    } catch (const training_error& e) {
      r.fail(at, channel + " " + e.what());
    }
    RbmStack stack(m.input_size(c), std::span<const std::size_t>(m.layers()));
    detail::read_rbm(r, stack.bottom(), channel + " layer 0");
    for (std::size_t l = 1; l < stack.layer_count(); ++l) {
      detail::read_rbm(r, stack.upper(l), channel + " layer " + std::to_string(l));
    }
    m.set_channel(c, std::move(st), std::move(stack));
  }
  if (file_version == kModelFormatVersion4) {
    detail::read_model_sections(r, m);
    r.expect_end("the last section");
  } else {
    r.expect_end("the last layer");
  }
  return m;
}

inline void save_model(const Model& m, const std::filesystem::path& path) {
  write_file_atomic(path, serialize_model(m));
}

inline Model read_model(const std::filesystem::path& path) {
  const std::string bytes = read_file(path);
  return parse_model_bytes(bytes, path.string());
}

// ---- MultiChannelEncoder files of versions 2 and 3 (learn/model_io.hpp) --------------------

namespace detail {

// "lhumerus.rx lhumerus.ry ...": a channel's DOFs as messages print them.
inline std::string describe_dofs(const std::vector<DofSpec>& dofs) {
  std::string s;
  for (const DofSpec& d : dofs) {
    if (!s.empty()) s += ' ';
    s += d.bone + "." + std::string(dof_name(d.kind));
  }
  return s;
}

// Why a model's layout and features are not the inputs `want` and `frames` (angles) describe,
// naming both sides, or "" when they are.
inline std::string input_mismatch(const LayoutSpec& have, const FeatureSpec& features, const LayoutSpec& want,
                                  std::uint32_t frames) {
  if (have.name != want.name) return "the model is for layout '" + have.name + "', this encoder's is '" + want.name + "'";
  if (have.channels.size() != want.channels.size()) {
    return "the model's layout '" + have.name + "' has " + std::to_string(have.channels.size()) +
           " channels, this encoder's has " + std::to_string(want.channels.size());
  }
  for (std::size_t c = 0; c < want.channels.size(); ++c) {
    const ChannelSpecRt& h = have.channels[c];
    const ChannelSpecRt& w = want.channels[c];
    if (h.name != w.name) {
      return "channel " + std::to_string(c) + " is '" + h.name + "' in the model, '" + w.name + "' in this encoder's layout";
    }
    if (h.dofs != w.dofs) {
      std::size_t k = 0;
      while (k < h.dofs.size() && k < w.dofs.size() && h.dofs[k] == w.dofs[k]) ++k;
      return "channel '" + w.name + "': the model's DOFs are " + describe_dofs(h.dofs) + ", this encoder's layout '" +
             want.name + "' has " + describe_dofs(w.dofs) + " (DOF " + std::to_string(k) + " differs)";
    }
  }
  if (features.kind != FeatureKind::angles || features.frames != frames) {
    return "the model takes " + std::string(feature_kind_name(features.kind)) + " features x " +
           std::to_string(features.frames) + " frames, this encoder angles x " + std::to_string(frames) + " frames";
  }
  // Bit for bit (-0 is not 0), so that the encoder re-serializes the file's exact bytes.
  for (std::size_t c = 0; c < want.channels.size(); ++c) {
    const ChannelSpecRt& h = have.channels[c];
    const ChannelSpecRt& w = want.channels[c];
    bool same = h.joints == w.joints && h.velocity_weights.size() == w.velocity_weights.size();
    for (std::size_t k = 0; same && k < w.velocity_weights.size(); ++k) {
      same = std::bit_cast<std::uint32_t>(h.velocity_weights[k]) == std::bit_cast<std::uint32_t>(w.velocity_weights[k]);
    }
    if (!same) return "channel '" + w.name + "': the model's velocity weights or joints differ from this encoder's layout's";
  }
  return {};
}

template <ModelEncoder E>
std::string serialize_encoder_v3(const E& encoder) {
  using Ls = typename E::LayersType;
  Model m(make_layout_spec<typename E::LayoutType>(),
          FeatureSpec{FeatureKind::angles, static_cast<std::uint32_t>(E::kFrames)},
          std::vector<std::size_t>(Ls::values.begin(), Ls::values.end()));
  for (std::size_t c = 0; c < E::kChannels; ++c) {
    m.set_channel(c, encoder.standardizer(c), static_cast<const RbmStack&>(encoder.stack(c)));
  }
  m.set_options(encoder.options());
  m.set_trained(encoder.trained());
  m.set_format_version(encoder.format_version());
  return serialize_model(m);
}

template <ModelEncoder E>
E parse_encoder_v3(std::string_view bytes, const std::string& file) {
  const Model m = parse_model_bytes(bytes, file);
  using Ls = typename E::LayersType;
  const std::string why =
      input_mismatch(m.layout(), m.features(), make_layout_spec<typename E::LayoutType>(),
                     static_cast<std::uint32_t>(E::kFrames));
  if (!why.empty()) throw format_error(file, why);
  if (m.layers() != std::vector<std::size_t>(Ls::values.begin(), Ls::values.end())) {
    throw format_error(file, "model has layers " + m.layers_string() + ", this encoder expects " + Ls::to_string() +
                                 " (for layout '" + m.layout().name + "')");
  }
  E encoder;
  for (std::size_t c = 0; c < E::kChannels; ++c) {
    encoder.standardizer(c) = m.standardizer(c);
    static_cast<RbmStack&>(encoder.stack(c)) = m.stack(c);
  }
  encoder.set_options(m.options());
  encoder.set_trained(m.trained());
  encoder.set_format_version(m.format_version());
  return encoder;
}

}  // namespace detail

inline std::uint32_t model_fingerprint(const Model& m) {
  std::size_t end = 0;
  const std::string bytes = detail::serialize_model_impl(m, end);
  return crc32(std::string_view(bytes).substr(detail::kModelHeaderBytes, end - detail::kModelHeaderBytes));
}

DEEPSIG_END_NAMESPACE
