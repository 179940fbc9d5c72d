// deepsig: implementation of learn/encoder.hpp. Included at the end of encoder.hpp; do not include
// directly.
#pragma once

#include <optional>

#include "deepsig/learn/detail/train_channels.hpp"
#include "deepsig/learn/encoder.hpp"

DEEPSIG_BEGIN_NAMESPACE

template <SkeletonLayout Layout, std::size_t Frames, LayerSizeList Layers>
MultiChannelEncoder<Layout, Frames, Layers>::MultiChannelEncoder() {
  for (std::size_t c = 0; c < kChannels; ++c) {
    standardizers_[c] = Standardizer(input_size(c));
    stacks_[c] = Stack(input_size(c));
  }
}

template <SkeletonLayout Layout, std::size_t Frames, LayerSizeList Layers>
EncoderTrainReport MultiChannelEncoder<Layout, Frames, Layers>::train(const ChannelInputs& data,
                                                                      const EncoderTrainOptions& options,
                                                                      const ProgressCallback& progress) {
  std::array<std::optional<MatrixRowSource>, kChannels> sources;
  ChannelSources pointers{};
  for (std::size_t c = 0; c < kChannels; ++c) pointers[c] = &sources[c].emplace(data[c]);
  return train(pointers, options, progress);
}

template <SkeletonLayout Layout, std::size_t Frames, LayerSizeList Layers>
EncoderTrainReport MultiChannelEncoder<Layout, Frames, Layers>::train(const ChannelSources& data,
                                                                      const EncoderTrainOptions& options,
                                                                      const ProgressCallback& progress) {
  for (std::size_t c = 0; c < kChannels; ++c) {
    if (data[c] == nullptr) {
      throw training_error("channel '" + std::string(Layout::channels[c].name) + "': no training data");
    }
  }
  if (options.threads > 1) detail::check_distinct_sources(std::span<RowSource* const>(data));
  const std::size_t n = data[0]->rows();
  if (n == 0) throw training_error("encoder: no training segments");
  for (std::size_t c = 0; c < kChannels; ++c) {
    const std::string name(Layout::channels[c].name);
    if (data[c]->cols() != input_size(c)) {
      throw training_error("channel '" + name + "': training data has " + std::to_string(data[c]->cols()) +
                           " columns, expected " + std::to_string(input_size(c)) + " (" +
                           std::to_string(Frames) + " frames x " + std::to_string(channel_size<Layout>(c)) +
                           " DOFs)");
    }
    if (data[c]->rows() != n) {
      throw training_error("channel '" + name + "': " + std::to_string(data[c]->rows()) +
                           " segments, channel '" + std::string(Layout::channels[0].name) + "' has " +
                           std::to_string(n));
    }
  }

  // Train into copies and commit only when every channel finished: a stop or an exception
  // leaves the encoder as it was.
  std::array<Standardizer, kChannels> st = standardizers_;
  std::array<Stack, kChannels> stacks = stacks_;
  const std::vector<StackTrainReport> reports = detail::train_channels(
      kChannels, options.threads, progress, [&](std::size_t c, const ProgressCallback& serialized) {
        st[c].fit(*data[c]);
        StandardizedRowSource standardized(*data[c], st[c]);  // no standardized copy
        Rng rng(derive_seed(options.seed, c));
        const std::string name = "channel '" + std::string(Layout::channels[c].name) + "'";
        return stacks[c].train(standardized, options.layers, rng, c, name, serialized);
      });
  EncoderTrainReport report;
  for (const auto& r : reports) {
    report.epochs.insert(report.epochs.end(), r.epochs.begin(), r.epochs.end());
    report.stopped = report.stopped || r.stopped;
  }
  if (report.stopped) return report;
  standardizers_ = std::move(st);
  stacks_ = std::move(stacks);
  options_ = options;
  trained_ = true;
  return report;
}

template <SkeletonLayout Layout, std::size_t Frames, LayerSizeList Layers>
void MultiChannelEncoder<Layout, Frames, Layers>::encode(const ChannelInputs& inputs,
                                                         std::span<SignatureType> out) const {
  EncoderWorkspace work;
  encode(inputs, out, work);
}

template <SkeletonLayout Layout, std::size_t Frames, LayerSizeList Layers>
void MultiChannelEncoder<Layout, Frames, Layers>::encode(const ChannelInputs& inputs, std::span<SignatureType> out,
                                                         EncoderWorkspace& work) const {
  const std::size_t n = out.size();
  // Checked in every build before anything is written: a short view would be read past its
  // end, a wrong width would encode whatever the buffers held.
  for (std::size_t c = 0; c < kChannels; ++c) {
    if (inputs[c].rows() != n || inputs[c].cols() != input_size(c)) {
      throw shape_error("MultiChannelEncoder::encode: channel '" + std::string(Layout::channels[c].name) +
                        "' input is " + std::to_string(inputs[c].rows()) + " x " + std::to_string(inputs[c].cols()) +
                        ", expected " + std::to_string(n) + " x " + std::to_string(input_size(c)) + " (" +
                        std::to_string(n) + " signatures, " + std::to_string(Frames) + " frames x " +
                        std::to_string(channel_size<Layout>(c)) + " DOFs)");
    }
  }
  constexpr std::size_t max_input = Frames * kMaxChannelSize<Layout>;
  if (work.standardized.rows() != kEncodeChunk || work.standardized.cols() != max_input) {
    work.standardized.resize(kEncodeChunk, max_input);
  }
  if (work.top.rows() != kEncodeChunk || work.top.cols() != kBitsPerChannel) {
    work.top.resize(kEncodeChunk, kBitsPerChannel);
  }
  for (std::size_t c = 0; c < kChannels; ++c) {
    for (std::size_t start = 0; start < n; start += kEncodeChunk) {
      const std::size_t rows = (std::min)(kEncodeChunk, n - start);
      const MatrixView<float> x = work.standardized.view().block(0, 0, rows, input_size(c));
      const MatrixView<float> p = work.top.view().rows_range(0, rows);
      standardizers_[c].apply(inputs[c].rows_range(start, rows), x);
      stacks_[c].top_probabilities(x, p, work.stack);
      for (std::size_t r = 0; r < rows; ++r) {
        typename SignatureType::ChannelCode code{};
        const auto pr = p.row(r);
        for (std::size_t j = 0; j < kBitsPerChannel; ++j) {
          if constexpr (kBitsPerChannel <= 64) {
            code |= static_cast<std::uint64_t>(pr[j] > 0.5f) << j;
          } else {
            code.set(j, pr[j] > 0.5f);
          }
        }
        out[start + r].set_channel(c, code);
      }
    }
  }
}

template <SkeletonLayout Layout, std::size_t Frames, LayerSizeList Layers>
auto MultiChannelEncoder<Layout, Frames, Layers>::encode_one(
    const std::array<std::span<const float>, kChannels>& segment) const -> SignatureType {
  EncoderWorkspace work;
  return encode_one(segment, work);
}

template <SkeletonLayout Layout, std::size_t Frames, LayerSizeList Layers>
auto MultiChannelEncoder<Layout, Frames, Layers>::encode_one(
    const std::array<std::span<const float>, kChannels>& segment, EncoderWorkspace& work) const -> SignatureType {
  ChannelInputs views;
  for (std::size_t c = 0; c < kChannels; ++c) {
    if (segment[c].size() != input_size(c)) {
      throw shape_error("MultiChannelEncoder::encode_one: channel '" + std::string(Layout::channels[c].name) +
                        "' has " + std::to_string(segment[c].size()) + " values, expected " +
                        std::to_string(input_size(c)));
    }
    views[c] = MatrixView<const float>(segment[c].data(), 1, segment[c].size(), segment[c].size());
  }
  SignatureType s;
  encode(views, std::span<SignatureType>(&s, 1), work);
  return s;
}

DEEPSIG_END_NAMESPACE
