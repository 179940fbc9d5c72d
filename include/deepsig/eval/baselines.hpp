// deepsig: baselines for the retrieval evaluation, on the same per-channel segment vectors as
// the deep encoder (learn/encoder.hpp, Wang & Neff section 3.4).
//
// Binary codes (compared by Hamming distance, like deep signatures):
//   SimHashCoder    random hyperplanes (Charikar, STOC 2002): bit = (w . x > 0) with w Gaussian,
//                   so for two inputs at angle theta, P(bit differs) = theta / pi;
//   PcaSignCoder    the leading principal directions of the training data: bit = sign of the
//                   projection (the classic "PCA hashing" baseline of learned binary codes).
// Real-valued and trivial rankings:
//   EuclideanDistance  on the concatenated standardized channel vectors;
//   RandomDistance     a seeded random distance per pair (the chance level of every metric).
//
// Inputs: a set of segments is a list of channels, each a MatrixView<const float> of
// segments x features (row r of every channel is segment r). Coders are fit on a training set,
// then encode any set with the same channel shapes. Both standardize each column with the
// training mean and standard deviation first (learn/standardize.hpp; constant columns get
// std 1 and map to 0), exactly as the deep encoder does, so the comparison is on equal inputs.
//
// Code layout: one code per segment, `words_per_code()` uint32 words, laid out like
// Signature<C, B>::words() but in 32-bit words: channel c's bit j is code bit c * B + j, which is
// bit (i % 32) of word (i / 32); unused high bits of the last word are zero. `to_signatures`
// converts to Signature<C, B> when C and B are compile-time constants.
//
// Errors: shape mismatches between the data and the coder (channel count, rows, columns, the
// size of the output) and impossible requests (0 bits, more PCA bits than features, no
// training rows, non-finite values) throw deepsig::training_error with a message naming the
// channel, as the deep encoder does.
#pragma once

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/index/signature.hpp"
#include "deepsig/learn/standardize.hpp"
#include "deepsig/math/matrix.hpp"
#include "deepsig/math/random.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Shared machinery of the projection coders: per channel a standardizer and `bits` directions
/// (rows of a bits x features matrix); code bit j of channel c is (direction_j . x_std > 0).
class ProjectionCoder {
 public:
  /// Number of channels fitted (0 before fit).
  [[nodiscard]] std::size_t channels() const noexcept { return standardizers_.size(); }
  /// Bits per channel.
  [[nodiscard]] std::size_t bits_per_channel() const noexcept { return bits_; }
  /// uint32 words per code: ceil(channels() * bits_per_channel() / 32).
  [[nodiscard]] std::size_t words_per_code() const noexcept { return (channels() * bits_ + 31) / 32; }
  /// Features (columns) of channel c. c < channels() (asserted).
  [[nodiscard]] std::size_t features(std::size_t c) const noexcept { return directions(c).cols(); }
  /// The training statistics of channel c.
  [[nodiscard]] const Standardizer& standardizer(std::size_t c) const noexcept {
    DEEPSIG_ASSERT(c < channels());
    return standardizers_[c];
  }
  /// The bits x features projection directions of channel c (row j gives code bit j).
  [[nodiscard]] MatrixView<const float> directions(std::size_t c) const noexcept {
    DEEPSIG_ASSERT(c < channels());
    return directions_[c].view();
  }

  /// Encodes the segments of `channels` (same channel count and columns as the training data,
  /// same rows in every channel) into out_words, n x words_per_code() words row after row
  /// (layout in the header comment). out_words.size() must be n * words_per_code(). Throws
  /// training_error on any shape mismatch or if the coder is not fitted. O(n * features * bits);
  /// allocates one block of at most 256 standardized rows and their projections.
  void encode(std::span<const MatrixView<const float>> channels, std::span<std::uint32_t> out_words) const;
  /// The same, returning the words (n * words_per_code()).
  [[nodiscard]] std::vector<std::uint32_t> encode(std::span<const MatrixView<const float>> channels) const;

 protected:
  // Validates the training channels (non-empty, same rows, bits >= 1) and fits the
  // standardizers; `where` names the coder in messages.
  void fit_inputs(std::span<const MatrixView<const float>> channels, std::size_t bits, const char* where);

  std::vector<Standardizer> standardizers_;
  std::vector<Matrix<float>> directions_;
  std::size_t bits_ = 0;
};

/// SimHash (random-hyperplane LSH, Charikar 2002): per channel `bits_per_channel` hyperplanes
/// through the origin of the standardized feature space, entries i.i.d. N(0, 1) from
/// Rng(derive_seed(seed, c)), hyperplane after hyperplane (all features of hyperplane 0, then
/// hyperplane 1, ...). The hyperplanes depend only on the seed and the shapes; the training data
/// supplies the standardization. Same seed and data, same codes, on every platform (the normal
/// draws are portable, see math/random.hpp; the projections are float GEMMs, deterministic per
/// build).
class SimHashCoder : public ProjectionCoder {
 public:
  /// Fits the standardizers on `channels` (rows = training segments) and draws the hyperplanes.
  /// Throws training_error if there are no channels or rows, the channels' rows differ,
  /// bits_per_channel == 0, or a value is not finite (the coder is then unchanged).
  /// O(n * features); allocates bits x features floats per channel.
  void fit(std::span<const MatrixView<const float>> channels, std::size_t bits_per_channel, std::uint64_t seed);
};

/// PCA-sign codes: per channel, the `bits_per_channel` leading eigenvectors (descending
/// eigenvalue) of the covariance of the standardized training data, computed in double with
/// symmetric_eigen (math/eigen.hpp); bit j = (projection of the standardized input on
/// eigenvector j > 0). The standardized data is centred, so this is the sign of the centred
/// projection. Each eigenvector's sign is fixed (largest |component| positive), so the same data
/// gives the same codes.
/// Rank deficiency: when a channel has fewer non-degenerate directions than bits (for example
/// fewer training segments than bits, or many constant columns), the remaining bits use the next
/// eigenvectors, whose eigenvalues are (near) zero: directions without training variance. Those
/// bits are deterministic but carry no learned structure; eigenvalues(c) shows how many are
/// meaningful.
class PcaSignCoder : public ProjectionCoder {
 public:
  /// Fits on `channels`. Throws training_error as SimHashCoder::fit, and if bits_per_channel
  /// exceeds a channel's feature count (the coder is then unchanged); deepsig::error if the
  /// eigensolver fails (the coder is then left unfitted). O(n * f^2 + f^3) per channel of f
  /// features: about 1 s for 2000 segments x 750 features on one core (covariance GEMM plus
  /// the eigensolver's 0.4 s; tests/eval/test_baselines.cpp prints it). Allocates about three
  /// f x f double matrices per channel, one at a time.
  void fit(std::span<const MatrixView<const float>> channels, std::size_t bits_per_channel);
  /// The eigenvalues (variances along the directions) of channel c, descending.
  [[nodiscard]] std::span<const double> eigenvalues(std::size_t c) const noexcept {
    DEEPSIG_ASSERT(c < eigenvalues_.size());
    return eigenvalues_[c];
  }

 private:
  void fit_directions(std::span<const MatrixView<const float>> channels, std::size_t bits_per_channel);

  std::vector<std::vector<double>> eigenvalues_;
};

/// Converts the codes of a ProjectionCoder (words_per_code() words each) to signatures.
/// Throws training_error unless the coder has C channels of B bits and words.size() is a
/// multiple of words_per_code(). Allocates the result.
template <std::size_t C, std::size_t B>
[[nodiscard]] std::vector<Signature<C, B>> to_signatures(const ProjectionCoder& coder,
                                                         std::span<const std::uint32_t> words);

/// Encodes straight to signatures: to_signatures<C, B>(coder, coder.encode(channels)).
template <std::size_t C, std::size_t B>
[[nodiscard]] std::vector<Signature<C, B>> encode_signatures(const ProjectionCoder& coder,
                                                             std::span<const MatrixView<const float>> channels) {
  const std::vector<std::uint32_t> words = coder.encode(channels);
  return to_signatures<C, B>(coder, words);
}

/// Hamming distance between codes i and j of a packed code array (words_per_code words each),
/// as a DistanceFunction for evaluate_leave_one_out (eval/metrics.hpp). Views the words: they
/// must outlive the object. O(words_per_code).
struct CodeHammingDistance {
  std::span<const std::uint32_t> words;
  std::size_t words_per_code = 0;
  [[nodiscard]] double operator()(std::size_t i, std::size_t j) const noexcept {
    DEEPSIG_ASSERT((i + 1) * words_per_code <= words.size() && (j + 1) * words_per_code <= words.size());
    const std::uint32_t* a = words.data() + i * words_per_code;
    const std::uint32_t* b = words.data() + j * words_per_code;
    int d = 0;
    for (std::size_t w = 0; w < words_per_code; ++w) d += std::popcount(a[w] ^ b[w]);
    return static_cast<double>(d);
  }
};

/// Paper eq. 5 over packed codes: the sum over channels of weights[c] times the Hamming
/// distance of channel c's bits (channels of `bits_per_channel` bits back to back, as in the
/// code layout above), as a DistanceFunction for evaluate_leave_one_out. A weight of 0 leaves
/// the channel out (a channel mask). Views the words: they must outlive the object. Throws
/// deepsig::error if bits_per_channel is 0, the channels do not fit in words_per_code words, or
/// a weight is negative or not finite. O(words_per_code + channels) per distance.
class WeightedCodeDistance {
 public:
  WeightedCodeDistance(std::span<const std::uint32_t> words, std::size_t words_per_code, std::size_t bits_per_channel,
                       std::span<const double> weights);
  [[nodiscard]] double operator()(std::size_t i, std::size_t j) const noexcept {
    DEEPSIG_ASSERT((i + 1) * words_per_code_ <= words_.size() && (j + 1) * words_per_code_ <= words_.size());
    const std::uint32_t* a = words_.data() + i * words_per_code_;
    const std::uint32_t* b = words_.data() + j * words_per_code_;
    double d = 0.0;
    for (const Part& p : parts_) d += p.weight * static_cast<double>(std::popcount((a[p.word] ^ b[p.word]) & p.mask));
    return d;
  }

 private:
  struct Part {  // the bits of one channel inside one word
    std::size_t word;
    std::uint32_t mask;
    double weight;
  };
  std::span<const std::uint32_t> words_;
  std::size_t words_per_code_ = 0;
  std::vector<Part> parts_;
};

/// Euclidean distance between two vectors, accumulated in double. Sizes equal (asserted).
/// O(size), no allocation.
[[nodiscard]] inline double euclidean_distance(std::span<const float> a, std::span<const float> b) noexcept {
  DEEPSIG_ASSERT(a.size() == b.size());
  double acc = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double d = static_cast<double>(a[k]) - static_cast<double>(b[k]);
    acc += d * d;
  }
  return std::sqrt(acc);
}

/// Fits one standardizer per channel on `channels` (training rows). Throws training_error as
/// Standardizer::fit does, or if the channels' rows differ.
[[nodiscard]] inline std::vector<Standardizer> fit_standardizers(std::span<const MatrixView<const float>> channels);

/// The segments of `channels` as rows of one matrix: the channels' columns side by side (channel
/// 0 first), each standardized by standardizers[c]; an empty `standardizers` leaves the values
/// raw. Throws training_error if the channels' rows differ, or the standardizers do not match
/// the channels in number or columns. Allocates rows x (sum of columns) floats.
[[nodiscard]] inline Matrix<float> concatenate_channels(std::span<const MatrixView<const float>> channels,
                                                        std::span<const Standardizer> standardizers = {});

/// Euclidean distance between rows i and j of a matrix (for example concatenate_channels()),
/// as a DistanceFunction. Views the matrix: it must outlive the object.
struct EuclideanDistance {
  MatrixView<const float> rows;
  [[nodiscard]] double operator()(std::size_t i, std::size_t j) const noexcept {
    return euclidean_distance(rows.row(i), rows.row(j));
  }
};

/// The random-ranking baseline: a distance uniform in [0, 1) (53 bits) for every unordered pair,
/// a hash of (seed, min(i, j), max(i, j)), so it is symmetric, deterministic, needs no storage
/// and can be called from any thread. Ties have probability about n^2 * 2^-53.
struct RandomDistance {
  std::uint64_t seed = 0;
  [[nodiscard]] double operator()(std::size_t i, std::size_t j) const noexcept {
    const std::uint64_t lo = i < j ? i : j, hi = i < j ? j : i;
    std::uint64_t s = derive_seed(derive_seed(seed, lo), hi);
    return static_cast<double>(splitmix64(s) >> 11) * 0x1.0p-53;
  }
};

/// A RandomDistance with the given seed: random_distance(seed)(i, j).
[[nodiscard]] inline RandomDistance random_distance(std::uint64_t seed) noexcept { return RandomDistance{seed}; }

DEEPSIG_END_NAMESPACE

#include "deepsig/eval/detail/baselines_impl.hpp"
