// deepsig: the binary "deep signature" of a motion segment (Wang & Neff 2015, sections 3.4, 4.1
// and 4.2).
//
// A signature is the concatenation of one `Bits`-bit code per body channel; the paper's is five
// channels of 32 bits, 160 bits or 20 bytes (`Signature160`). Retrieval compares signatures by
// Hamming distance, optionally restricted to some channels with a mask or weighted per channel
// (paper eq. 5).
//
// Data layout: Channels * Bits bits packed into uint64 words. Signature bit i is bit (i % 64) of
// word (i / 64); channel c owns bits [c * Bits, (c + 1) * Bits), and bit j of channel c's code is
// signature bit c * Bits + j. Unused high bits of the last word are always zero (every operation
// keeps them so), which makes count(), == and hamming() plain word loops. `bytes()` serializes in
// little-endian order: byte k holds bits 8k..8k+7, bit 8k in its lowest position.
//
// The member names and semantics mirror std::bitset<Channels * Bits> (size, count, test, set,
// reset, flip, operator[], ^ & | ~, ==, to_string with the highest bit first); test(), set(pos),
// reset(pos) and flip(pos) throw std::out_of_range like bitset's. Unlike std::bitset before
// C++23, everything is constexpr, so channel masks are compile-time constants.
#pragma once

#include <array>
#include <bit>
#include <bitset>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "deepsig/config.hpp"

DEEPSIG_BEGIN_NAMESPACE

template <std::size_t Channels, std::size_t Bits>
class Signature {
  static_assert(Channels > 0 && Bits > 0, "a signature needs at least one channel of one bit");

 public:
  static constexpr std::size_t kChannels = Channels;
  static constexpr std::size_t kBitsPerChannel = Bits;
  static constexpr std::size_t kBits = Channels * Bits;
  static constexpr std::size_t kWords = (kBits + 63) / 64;
  /// The type of one channel's code: uint64 when it fits, std::bitset<Bits> otherwise.
  using ChannelCode = std::conditional_t<(Bits <= 64), std::uint64_t, std::bitset<Bits>>;

  /// All bits zero.
  constexpr Signature() noexcept = default;

  /// Number of bits, Channels * Bits.
  [[nodiscard]] static constexpr std::size_t size() noexcept { return kBits; }
  /// Number of set bits. O(words).
  [[nodiscard]] constexpr std::size_t count() const noexcept {
    std::size_t n = 0;
    for (const std::uint64_t w : words_) n += static_cast<std::size_t>(std::popcount(w));
    return n;
  }
  [[nodiscard]] constexpr bool any() const noexcept { return count() != 0; }
  [[nodiscard]] constexpr bool none() const noexcept { return count() == 0; }
  [[nodiscard]] constexpr bool all() const noexcept { return count() == kBits; }

  /// Bit `pos`; throws std::out_of_range if pos >= size().
  [[nodiscard]] constexpr bool test(std::size_t pos) const {
    check(pos, "test");
    return (*this)[pos];
  }
  /// Bit `pos` without a range check (DEEPSIG_ASSERT in debug builds). Read-only: use set().
  [[nodiscard]] constexpr bool operator[](std::size_t pos) const noexcept {
    DEEPSIG_ASSERT(pos < kBits);
    return ((words_[pos / 64] >> (pos % 64)) & 1u) != 0;
  }

  /// Sets every bit.
  constexpr Signature& set() noexcept {
    for (auto& w : words_) w = ~std::uint64_t{0};
    trim();
    return *this;
  }
  /// Sets bit `pos` to `value`; throws std::out_of_range if pos >= size().
  constexpr Signature& set(std::size_t pos, bool value = true) {
    check(pos, "set");
    const std::uint64_t bit = std::uint64_t{1} << (pos % 64);
    if (value) {
      words_[pos / 64] |= bit;
    } else {
      words_[pos / 64] &= ~bit;
    }
    return *this;
  }
  /// Clears every bit.
  constexpr Signature& reset() noexcept {
    for (auto& w : words_) w = 0;
    return *this;
  }
  /// Clears bit `pos`; throws std::out_of_range if pos >= size().
  constexpr Signature& reset(std::size_t pos) { return set(pos, false); }
  /// Flips every bit.
  constexpr Signature& flip() noexcept {
    for (auto& w : words_) w = ~w;
    trim();
    return *this;
  }
  /// Flips bit `pos`; throws std::out_of_range if pos >= size().
  constexpr Signature& flip(std::size_t pos) {
    check(pos, "flip");
    words_[pos / 64] ^= std::uint64_t{1} << (pos % 64);
    return *this;
  }

  /// Channel c's code: bit j of the result is bit c * Bits + j. c < Channels (asserted).
  [[nodiscard]] constexpr ChannelCode channel(std::size_t c) const noexcept {
    DEEPSIG_ASSERT(c < Channels);
    if constexpr (Bits <= 64) {
      return extract(c * Bits);
    } else {
      ChannelCode out;
      for (std::size_t j = 0; j < Bits; ++j) out.set(j, (*this)[c * Bits + j]);
      return out;
    }
  }
  /// Replaces channel c's code (bits of `code` above Bits are ignored). c < Channels (asserted).
  constexpr Signature& set_channel(std::size_t c, const ChannelCode& code) noexcept {
    DEEPSIG_ASSERT(c < Channels);
    for (std::size_t j = 0; j < Bits; ++j) {
      bool bit = false;
      if constexpr (Bits <= 64) {
        bit = ((code >> j) & 1u) != 0;
      } else {
        bit = code.test(j);
      }
      const std::size_t pos = c * Bits + j;
      const std::uint64_t mask = std::uint64_t{1} << (pos % 64);
      words_[pos / 64] = bit ? (words_[pos / 64] | mask) : (words_[pos / 64] & ~mask);
    }
    return *this;
  }

  /// A signature with exactly channel c's bits set (for masked Hamming distances). constexpr,
  /// so `constexpr auto arms = Sig::channel_mask(0) | Sig::channel_mask(1);` is a constant.
  [[nodiscard]] static constexpr Signature channel_mask(std::size_t c) noexcept {
    DEEPSIG_ASSERT(c < Channels);
    Signature m;
    for (std::size_t j = 0; j < Bits; ++j) {
      const std::size_t pos = c * Bits + j;
      m.words_[pos / 64] |= std::uint64_t{1} << (pos % 64);
    }
    return m;
  }

  constexpr Signature& operator^=(const Signature& o) noexcept {
    for (std::size_t i = 0; i < kWords; ++i) words_[i] ^= o.words_[i];
    return *this;
  }
  constexpr Signature& operator&=(const Signature& o) noexcept {
    for (std::size_t i = 0; i < kWords; ++i) words_[i] &= o.words_[i];
    return *this;
  }
  constexpr Signature& operator|=(const Signature& o) noexcept {
    for (std::size_t i = 0; i < kWords; ++i) words_[i] |= o.words_[i];
    return *this;
  }
  [[nodiscard]] constexpr Signature operator~() const noexcept { return Signature(*this).flip(); }
  friend constexpr Signature operator^(Signature a, const Signature& b) noexcept { return a ^= b; }
  friend constexpr Signature operator&(Signature a, const Signature& b) noexcept { return a &= b; }
  friend constexpr Signature operator|(Signature a, const Signature& b) noexcept { return a |= b; }
  friend constexpr bool operator==(const Signature&, const Signature&) noexcept = default;

  /// The storage words (bit i in word i / 64); unused high bits are zero.
  [[nodiscard]] constexpr const std::array<std::uint64_t, kWords>& words() const noexcept {
    return words_;
  }
  /// Builds a signature from words; bits beyond size() are cleared.
  [[nodiscard]] static constexpr Signature from_words(const std::array<std::uint64_t, kWords>& w) noexcept {
    Signature s;
    s.words_ = w;
    s.trim();
    return s;
  }

  /// "0"/"1" characters, highest bit first (as std::bitset::to_string). Allocates.
  [[nodiscard]] std::string to_string(char zero = '0', char one = '1') const {
    std::string out(kBits, zero);
    for (std::size_t i = 0; i < kBits; ++i) {
      if ((*this)[i]) out[kBits - 1 - i] = one;
    }
    return out;
  }
  /// Lower-case hex digits, highest bits first: the same number as to_string() in base 16,
  /// ceil(size() / 4) digits. Allocates.
  [[nodiscard]] std::string to_hex() const {
    constexpr std::size_t digits = (kBits + 3) / 4;
    std::string out(digits, '0');
    for (std::size_t d = 0; d < digits; ++d) {
      unsigned v = 0;
      for (std::size_t b = 0; b < 4; ++b) {
        const std::size_t pos = d * 4 + b;
        if (pos < kBits && (*this)[pos]) v |= 1u << b;
      }
      out[digits - 1 - d] = "0123456789abcdef"[v];
    }
    return out;
  }

  /// Serialization: size() / 8 bytes, little-endian (byte k = bits 8k..8k+7). Needs size() % 8 == 0.
  [[nodiscard]] constexpr std::array<std::uint8_t, kBits / 8> bytes() const noexcept
    requires(kBits % 8 == 0)
  {
    std::array<std::uint8_t, kBits / 8> out{};
    for (std::size_t k = 0; k < out.size(); ++k) {
      out[k] = static_cast<std::uint8_t>(words_[k / 8] >> (8 * (k % 8)));
    }
    return out;
  }
  /// The inverse of bytes(). `in.size()` must be size() / 8 (asserted).
  [[nodiscard]] static constexpr Signature from_bytes(std::span<const std::uint8_t> in) noexcept
    requires(kBits % 8 == 0)
  {
    DEEPSIG_ASSERT(in.size() == kBits / 8);
    Signature s;
    for (std::size_t k = 0; k < kBits / 8 && k < in.size(); ++k) {
      s.words_[k / 8] |= static_cast<std::uint64_t>(in[k]) << (8 * (k % 8));
    }
    return s;
  }

  /// A 64-bit hash of the bits (for hash tables keyed by signature, paper section 4.1).
  /// Each word goes through the splitmix64 finalizer (a bijection with full avalanche) before
  /// it is chained in, so no two words' bits can cancel (the boost-style combine this replaced
  /// gave the one-bit signatures of bits 62 and 124 the same hash).
  [[nodiscard]] constexpr std::uint64_t hash() const noexcept {
    auto mix = [](std::uint64_t z) {
      z ^= z >> 30;
      z *= 0xBF58476D1CE4E5B9ull;
      z ^= z >> 27;
      z *= 0x94D049BB133111EBull;
      return z ^ (z >> 31);
    };
    std::uint64_t h = mix(0x9E3779B97F4A7C15ull ^ kBits);
    std::uint64_t i = 0;
    for (const std::uint64_t w : words_) h = mix(h ^ mix(w + ++i * 0x9E3779B97F4A7C15ull));
    return h;
  }

 private:
  constexpr void trim() noexcept {
    if constexpr (kBits % 64 != 0) words_[kWords - 1] &= (std::uint64_t{1} << (kBits % 64)) - 1;
  }
  static constexpr void check(std::size_t pos, const char* what) {
    if (pos >= kBits) [[unlikely]] {
      throw_out_of_range(what);
    }
  }
  [[noreturn]] static void throw_out_of_range(const char* what) {
    throw std::out_of_range(std::string("deepsig::Signature::") + what + ": position out of range");
  }
  // Bits [first, first + Bits) as a uint64 (Bits <= 64), crossing at most one word boundary.
  [[nodiscard]] constexpr std::uint64_t extract(std::size_t first) const noexcept {
    const std::size_t w = first / 64;
    const std::size_t sh = first % 64;
    std::uint64_t v = words_[w] >> sh;
    if (sh != 0 && sh + Bits > 64 && w + 1 < kWords) v |= words_[w + 1] << (64 - sh);
    if constexpr (Bits < 64) v &= (std::uint64_t{1} << Bits) - 1;
    return v;
  }

  std::array<std::uint64_t, kWords> words_{};
};

/// The paper's signature: five channels (left arm, right arm, left leg, right leg, torso) of 32
/// bits. 160 bits stored in three words: 24 bytes in memory, 20 bytes serialized.
using Signature160 = Signature<5, 32>;
static_assert(sizeof(Signature160) == 24, "Signature160 is three uint64 words");
static_assert(std::is_trivially_copyable_v<Signature160>);

/// Number of differing bits. O(words), no allocation.
template <std::size_t C, std::size_t B>
[[nodiscard]] constexpr std::size_t hamming(const Signature<C, B>& a, const Signature<C, B>& b) noexcept {
  std::size_t n = 0;
  for (std::size_t i = 0; i < Signature<C, B>::kWords; ++i) {
    n += static_cast<std::size_t>(std::popcount(a.words()[i] ^ b.words()[i]));
  }
  return n;
}

/// Number of differing bits among those set in `mask` (paper section 4.2: ignore channels).
template <std::size_t C, std::size_t B>
[[nodiscard]] constexpr std::size_t hamming(const Signature<C, B>& a, const Signature<C, B>& b,
                                            const Signature<C, B>& mask) noexcept {
  std::size_t n = 0;
  for (std::size_t i = 0; i < Signature<C, B>::kWords; ++i) {
    n += static_cast<std::size_t>(std::popcount((a.words()[i] ^ b.words()[i]) & mask.words()[i]));
  }
  return n;
}

/// Hamming distance of channel c alone. c < C (asserted).
template <std::size_t C, std::size_t B>
[[nodiscard]] constexpr std::size_t channel_hamming(const Signature<C, B>& a, const Signature<C, B>& b,
                                                    std::size_t c) noexcept {
  if constexpr (B <= 64) {
    return static_cast<std::size_t>(std::popcount(a.channel(c) ^ b.channel(c)));
  } else {
    return (a.channel(c) ^ b.channel(c)).count();
  }
}

/// Weighted Hamming distance, paper eq. 5: sum over channels of w[c] * HD(a_c, b_c).
/// A weight of 0 ignores a channel. O(C), no allocation.
template <std::size_t C, std::size_t B>
[[nodiscard]] constexpr double weighted_hamming(const Signature<C, B>& a, const Signature<C, B>& b,
                                                const std::array<double, C>& weights) noexcept {
  double d = 0.0;
  for (std::size_t c = 0; c < C; ++c) {
    d += weights[c] * static_cast<double>(channel_hamming(a, b, c));
  }
  return d;
}

DEEPSIG_END_NAMESPACE

/// Hashing support so signatures can key std::unordered_map (paper section 4.1).
template <std::size_t C, std::size_t B>
struct std::hash<deepsig::Signature<C, B>> {
  std::size_t operator()(const deepsig::Signature<C, B>& s) const noexcept {
    return static_cast<std::size_t>(s.hash());
  }
};
