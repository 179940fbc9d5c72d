// deepsig: implementation of learn/model_io.hpp. Included at the end of model_io.hpp; do not include
// directly.
#pragma once

#include "deepsig/learn/model_io.hpp"

DEEPSIG_BEGIN_NAMESPACE

namespace detail {

inline constexpr std::size_t kMaxModelName = 255;
inline constexpr std::size_t kMaxModelChannels = 64;
inline constexpr std::size_t kMaxModelLayers = 32;

// The shape fields of a model, as stored.
struct ModelShape {
  std::string layout;
  std::vector<std::uint32_t> channel_dofs;
  std::uint32_t frames = 0;
  std::vector<std::uint32_t> layers;
  std::uint32_t bits = 0;
  friend bool operator==(const ModelShape&, const ModelShape&) = default;
};

inline std::string describe_shape(const ModelShape& s) {
  std::string out;
  for (std::size_t i = 0; i < s.layers.size(); ++i) {
    if (i != 0) out += '-';
    out += std::to_string(s.layers[i]);
  }
  if (s.layers.empty()) out += "(none)";
  out += " for layout '" + s.layout + "' (";
  for (std::size_t i = 0; i < s.channel_dofs.size(); ++i) {
    if (i != 0) out += ',';
    out += std::to_string(s.channel_dofs[i]);
  }
  out += " DOFs x " + std::to_string(s.frames) + " frames)";
  if (!s.layers.empty() && s.bits != s.layers.back()) out += " with " + std::to_string(s.bits) + "-bit channels";
  return out;
}

template <ModelEncoder E>
ModelShape shape_of() {
  using L = typename E::LayoutType;
  using Ls = typename E::LayersType;
  ModelShape s;
  s.layout = std::string(std::string_view(L::name));
  for (const ChannelDef& c : L::channels) s.channel_dofs.push_back(c.size);
  s.frames = static_cast<std::uint32_t>(E::kFrames);
  for (const std::size_t v : Ls::values) s.layers.push_back(static_cast<std::uint32_t>(v));
  s.bits = static_cast<std::uint32_t>(E::kBitsPerChannel);
  return s;
}

inline void write_options(BinaryWriter& w, const RbmTrainOptions& o) {
  w.put_u32(o.epochs);
  w.put_u32(o.batch_size);
  w.put_u8(o.learning_rate.has_value() ? 1 : 0);
  w.put_f32(o.learning_rate.value_or(0.0f));
  w.put_f32(o.momentum_initial);
  w.put_f32(o.momentum_final);
  w.put_u32(o.momentum_switch_epoch);
  w.put_f32(o.weight_decay);
  w.put_u32(o.cd_k);
  w.put_f32(o.init_stddev);
  w.put_u32(o.threads);
  w.put_u8(o.monitor_log_likelihood ? 1 : 0);
  w.put_f32(o.divergence_bound);
}

inline std::uint8_t read_flag(BinaryReader& r, std::string_view what) {
  const std::size_t at = r.position();
  const std::uint8_t v = r.u8(what);
  if (v > 1) r.fail(at, std::string(what) + " must be 0 or 1, not " + std::to_string(v));
  return v;
}

// A finite float option (the settings must be usable to train again).
inline float read_option_f32(BinaryReader& r, std::string_view what) {
  const std::size_t at = r.position();
  const float v = r.f32(what);
  if (!std::isfinite(v)) r.fail(at, std::string(what) + " is not finite");
  return v;
}

inline RbmTrainOptions read_options(BinaryReader& r) {
  RbmTrainOptions o;
  o.epochs = r.u32("epochs");
  o.batch_size = r.u32("batch size");
  const bool has_rate = read_flag(r, "learning rate flag") != 0;
  const std::size_t rate_at = r.position();
  const float rate = read_option_f32(r, "learning rate");
  if (has_rate) {
    o.learning_rate = rate;
  } else if (std::bit_cast<std::uint32_t>(rate) != 0) {
    // Only one encoding per model, so that loading and saving reproduces the bytes exactly.
    r.fail(rate_at, "learning rate is set although its flag says default");
  }
  o.momentum_initial = read_option_f32(r, "initial momentum");
  o.momentum_final = read_option_f32(r, "final momentum");
  o.momentum_switch_epoch = r.u32("momentum switch epoch");
  o.weight_decay = read_option_f32(r, "weight decay");
  o.cd_k = r.u32("cd_k");
  o.init_stddev = read_option_f32(r, "init stddev");
  o.threads = r.u32("threads");
  o.monitor_log_likelihood = read_flag(r, "monitor flag") != 0;
  o.divergence_bound = read_option_f32(r, "divergence bound");
  return o;
}

template <VisibleUnits V>
void write_rbm(BinaryWriter& w, const Rbm<V>& rbm) {
  w.put_u32(V::file_tag);
  w.put_u32(static_cast<std::uint32_t>(rbm.visible()));
  w.put_u32(static_cast<std::uint32_t>(rbm.hidden()));
  for (std::size_t i = 0; i < rbm.visible(); ++i) w.put_f32_array(rbm.weights().row(i));
  w.put_f32_array(rbm.visible_bias());
  w.put_f32_array(rbm.hidden_bias());
}

inline void check_finite(BinaryReader& r, std::size_t at, std::span<const float> values, const std::string& what) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) r.fail(at, what + " value " + std::to_string(i) + " is not finite");
  }
}

template <VisibleUnits V>
void read_rbm(BinaryReader& r, Rbm<V>& rbm, const std::string& where) {
  std::size_t at = r.position();
  const std::uint32_t tag = r.u32("unit tag");
  if (tag != V::file_tag) {
    r.fail(at, where + " has unit tag " + std::to_string(tag) + ", expected " + std::to_string(V::file_tag) +
                   " (" + std::string(V::name) + ")");
  }
  at = r.position();
  const std::uint32_t nv = r.u32("visible units");
  const std::uint32_t nh = r.u32("hidden units");
  if (nv != rbm.visible() || nh != rbm.hidden()) {
    r.fail(at, where + " is " + std::to_string(nv) + "x" + std::to_string(nh) + ", expected " +
                   std::to_string(rbm.visible()) + "x" + std::to_string(rbm.hidden()));
  }
  // Sizes equal the (already allocated) model's, and are checked against the bytes left.
  r.require(static_cast<std::size_t>(nv) * nh + nv + nh, 4, where + " parameters");
  at = r.position();
  for (std::size_t i = 0; i < nv; ++i) r.f32_array(rbm.weights().row(i), "weights");
  r.f32_array(rbm.visible_bias(), "visible bias");
  r.f32_array(rbm.hidden_bias(), "hidden bias");
  for (std::size_t i = 0; i < nv; ++i) check_finite(r, at, rbm.weights().row(i), where + " weight row " + std::to_string(i));
  check_finite(r, at, rbm.visible_bias(), where + " visible bias");
  check_finite(r, at, rbm.hidden_bias(), where + " hidden bias");
}


// Formats 2 and 3 (the run-time Model's fields), defined in learn/detail/model_impl.hpp.
template <ModelEncoder E>
std::string serialize_encoder_v3(const E& encoder);
template <ModelEncoder E>
E parse_encoder_v3(std::string_view bytes, const std::string& file);

}  // namespace detail

template <ModelEncoder E>
std::string describe_model_shape() {
  return detail::describe_shape(detail::shape_of<E>());
}

template <ModelEncoder E>
std::string serialize_model(const E& encoder) {
  if (encoder.format_version() != kModelFormatVersion) return detail::serialize_encoder_v3(encoder);
  const detail::ModelShape shape = detail::shape_of<E>();
  BinaryWriter w;
  put_file_header(w, kModelMagic, kModelFormatVersion);
  w.put_string(shape.layout);
  w.put_u32(static_cast<std::uint32_t>(shape.channel_dofs.size()));
  for (const auto d : shape.channel_dofs) w.put_u32(d);
  w.put_u32(shape.frames);
  w.put_u32(static_cast<std::uint32_t>(shape.layers.size()));
  for (const auto l : shape.layers) w.put_u32(l);
  w.put_u32(shape.bits);
  detail::write_options(w, encoder.options().layers.gaussian);
  detail::write_options(w, encoder.options().layers.bernoulli);
  w.put_u64(encoder.options().seed);
  w.put_u32(encoder.options().threads);
  for (std::size_t c = 0; c < E::kChannels; ++c) {
    const Standardizer& st = encoder.standardizer(c);
    w.put_u32(static_cast<std::uint32_t>(st.size()));
    w.put_f32_array(st.mean());
    w.put_f32_array(st.stddev());
    const auto& stack = encoder.stack(c);
    detail::write_rbm(w, stack.bottom());
    for (std::size_t l = 1; l < E::Stack::kLayers; ++l) detail::write_rbm(w, stack.upper(l));
  }
  std::string bytes = w.take();
  seal_file(bytes);
  return bytes;
}

template <ModelEncoder E>
E parse_model(std::string_view bytes, const std::string& file) {
  BinaryReader r(bytes, file);
  bool v1 = true;
  (void)read_file_header(r, bytes, kModelMagic, "model", [&](std::uint32_t version) {
    if (version == 2 || version == kModelFormatVersion3) {
      v1 = false;
    } else if (version != kModelFormatVersion) {
      r.fail(8, "unsupported model format version " + std::to_string(version) + " (this build reads versions 1 to " +
                    std::to_string(kModelFormatVersion3) + ")");
    }
  });
  if (!v1) return detail::parse_encoder_v3<E>(bytes, file);
  std::size_t at = r.position();

  detail::ModelShape shape;
  shape.layout = std::string(r.string(detail::kMaxModelName, "layout name"));
  const std::size_t channels = r.count(4, detail::kMaxModelChannels, "channel count");
  for (std::size_t c = 0; c < channels; ++c) shape.channel_dofs.push_back(r.u32("channel DOF count"));
  shape.frames = r.u32("frames");
  const std::size_t layers = r.count(4, detail::kMaxModelLayers, "layer count");
  for (std::size_t l = 0; l < layers; ++l) shape.layers.push_back(r.u32("layer size"));
  shape.bits = r.u32("signature bits");
  const detail::ModelShape expected = detail::shape_of<E>();
  if (shape != expected) {
    throw format_error(file, "model has layers " + detail::describe_shape(shape) + ", this encoder expects " +
                                 detail::describe_shape(expected));
  }

  EncoderTrainOptions options;
  options.layers.gaussian = detail::read_options(r);
  options.layers.bernoulli = detail::read_options(r);
  options.seed = r.u64("seed");
  options.threads = r.u32("channel threads");

  E encoder;  // sized by its type; the shape check above guarantees the file matches
  encoder.set_options(options);
  encoder.set_format_version(kModelFormatVersion);
  encoder.set_trained(true);  // version 1 does not say; such files were written after training
  for (std::size_t c = 0; c < E::kChannels; ++c) {
    const std::string channel = "channel " + std::to_string(c) + " ('" +
                                std::string(E::LayoutType::channels[c].name) + "')";
    at = r.position();
    const std::size_t n = r.count(8, E::input_size(c), channel + " input size");
    if (n != E::input_size(c)) {
      r.fail(at, channel + " has " + std::to_string(n) + " inputs, expected " + std::to_string(E::input_size(c)));
    }
    std::vector<float> mean(n), stddev(n);
    at = r.position();
    r.f32_array(mean, "means");
    r.f32_array(stddev, "standard deviations");
    try {
      encoder.standardizer(c) = Standardizer(std::move(mean), std::move(stddev));
    } catch (const training_error& e) {
      r.fail(at, channel + " " + e.what());
    }
    auto& stack = encoder.stack(c);
    detail::read_rbm(r, stack.bottom(), channel + " layer 0");
    for (std::size_t l = 1; l < E::Stack::kLayers; ++l) {
      detail::read_rbm(r, stack.upper(l), channel + " layer " + std::to_string(l));
    }
  }
  r.expect_end("the last layer");
  return encoder;
}

template <ModelEncoder E>
void save_model(const E& encoder, const std::filesystem::path& path) {
  write_file_atomic(path, serialize_model(encoder));
}

template <ModelEncoder E>
E load_model(const std::filesystem::path& path) {
  const std::string bytes = read_file(path);
  return parse_model<E>(bytes, path.string());
}

DEEPSIG_END_NAMESPACE
