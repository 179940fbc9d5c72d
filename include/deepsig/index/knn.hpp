// deepsig: exact Hamming k-nearest-neighbour search over any range of signatures (the reference
// semantics of the retrieval in Wang & Neff 2015, section 4.2).
//
// These generic algorithms accept any random-access, sized range whose elements are
// `Signature<C, B>` (a std::vector, a std::span, a std::array...). Element i of the range has id i.
// Every function compares the query with every element (brute force, O(n * words)), so they are
// the plain reference that the blocked database scan (index/database.hpp) is tested against; they
// are fast enough for thousands of signatures.
//
// Result order is deterministic and the same in every function and in MotionDatabase: distance
// ascending, then id ascending. A k larger than the range returns the whole range.
//
// Distances: `knn` and `radius_search` use the Hamming distance (optionally restricted to the
// bits set in a mask, paper section 4.2 "ignore channels"), an integer stored in a double;
// `weighted_knn` uses paper eq. 5, sum over channels of w[c] * HD_c, accumulated in channel order
// exactly as `weighted_hamming` does.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <ranges>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/index/signature.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// One search result: the id of a signature (its position in the range, or a segment id of a
/// MotionDatabase) and its distance to the query. Ordered by (distance, id).
struct Neighbor {
  std::uint32_t id = 0;
  double distance = 0.0;

  friend bool operator==(const Neighbor&, const Neighbor&) = default;
};

/// The result order: distance ascending, then id ascending.
[[nodiscard]] constexpr bool neighbor_less(const Neighbor& a, const Neighbor& b) noexcept {
  return a.distance < b.distance || (a.distance == b.distance && a.id < b.id);
}

namespace detail {
template <class T>
struct IsSignature : std::false_type {};
template <std::size_t C, std::size_t B>
struct IsSignature<Signature<C, B>> : std::true_type {};
}  // namespace detail

/// A random-access, sized range of Signature<C, B> (ids are positions, so at most 2^32 elements).
template <class R>
concept SignatureRange = std::ranges::random_access_range<R> && std::ranges::sized_range<R> &&
                         detail::IsSignature<std::remove_cvref_t<std::ranges::range_value_t<R>>>::value;

/// The signature type of a SignatureRange.
template <SignatureRange R>
using RangeSignature = std::remove_cvref_t<std::ranges::range_value_t<R>>;

namespace detail {

// Keeps the k best (distance, id) pairs in result order. O(n log k); allocates n neighbours.
inline std::vector<Neighbor> select_k(std::vector<Neighbor> all, std::size_t k) {
  if (k < all.size()) {
    std::partial_sort(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(k), all.end(), neighbor_less);
    all.resize(k);
  } else {
    std::sort(all.begin(), all.end(), neighbor_less);
  }
  return all;
}

template <SignatureRange R, class Distance>
std::vector<Neighbor> all_distances(const R& range, Distance&& distance) {
  const auto n = static_cast<std::size_t>(std::ranges::size(range));
  if (n > std::numeric_limits<std::uint32_t>::max()) {
    throw std::length_error("deepsig::knn: more than 2^32 - 1 signatures");
  }
  std::vector<Neighbor> out;
  out.reserve(n);
  auto it = std::ranges::begin(range);
  for (std::size_t i = 0; i < n; ++i, ++it) {
    out.push_back({static_cast<std::uint32_t>(i), distance(*it)});
  }
  return out;
}

}  // namespace detail

/// The k signatures of `range` nearest to `query` in Hamming distance, in result order
/// (distance, then id). k = 0 gives an empty result; k >= size gives every element sorted.
/// O(n * words + n log k); allocates O(n). Throws std::length_error beyond 2^32 - 1 elements.
template <SignatureRange R>
[[nodiscard]] std::vector<Neighbor> knn(const R& range, const RangeSignature<R>& query, std::size_t k) {
  return detail::select_k(detail::all_distances(range,
                                                [&](const RangeSignature<R>& s) {
                                                  return static_cast<double>(hamming(s, query));
                                                }),
                          k);
}

/// As knn(), counting only the bits set in `mask` (a channel mask is an OR of
/// Signature::channel_mask(c)).
template <SignatureRange R>
[[nodiscard]] std::vector<Neighbor> knn(const R& range, const RangeSignature<R>& query, std::size_t k,
                                        const RangeSignature<R>& mask) {
  return detail::select_k(detail::all_distances(range,
                                                [&](const RangeSignature<R>& s) {
                                                  return static_cast<double>(hamming(s, query, mask));
                                                }),
                          k);
}

/// The k nearest signatures under the weighted distance of paper eq. 5 (weighted_hamming):
/// sum over channels of weights[c] * HD_c. A weight of 0 ignores a channel. Same order and
/// complexity as knn().
template <SignatureRange R>
[[nodiscard]] std::vector<Neighbor> weighted_knn(const R& range, const RangeSignature<R>& query, std::size_t k,
                                                 const std::array<double, RangeSignature<R>::kChannels>& weights) {
  return detail::select_k(detail::all_distances(range,
                                                [&](const RangeSignature<R>& s) {
                                                  return weighted_hamming(s, query, weights);
                                                }),
                          k);
}

/// Every signature within Hamming distance `radius` of `query` (distance <= radius), in result
/// order. O(n * words + m log m) for m results; allocates O(n).
template <SignatureRange R>
[[nodiscard]] std::vector<Neighbor> radius_search(const R& range, const RangeSignature<R>& query,
                                                  std::size_t radius) {
  std::vector<Neighbor> all = detail::all_distances(
      range, [&](const RangeSignature<R>& s) { return static_cast<double>(hamming(s, query)); });
  std::erase_if(all, [&](const Neighbor& nb) { return nb.distance > static_cast<double>(radius); });
  std::sort(all.begin(), all.end(), neighbor_less);
  return all;
}

/// As radius_search(), counting only the bits set in `mask`.
template <SignatureRange R>
[[nodiscard]] std::vector<Neighbor> radius_search(const R& range, const RangeSignature<R>& query,
                                                  std::size_t radius, const RangeSignature<R>& mask) {
  std::vector<Neighbor> all = detail::all_distances(
      range, [&](const RangeSignature<R>& s) { return static_cast<double>(hamming(s, query, mask)); });
  std::erase_if(all, [&](const Neighbor& nb) { return nb.distance > static_cast<double>(radius); });
  std::sort(all.begin(), all.end(), neighbor_less);
  return all;
}

DEEPSIG_END_NAMESPACE
