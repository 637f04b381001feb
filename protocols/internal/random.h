// Counter-based and sequential random numbers that are the same on every
// platform and standard library (std::uniform_int_distribution and
// std::shuffle are not), so that trial lists and simulated responses are
// byte-for-byte reproducible from their seeds.
#ifndef RELIEF_PROTOCOLS_INTERNAL_RANDOM_H_
#define RELIEF_PROTOCOLS_INTERNAL_RANDOM_H_

#include <cstdint>
#include <initializer_list>
#include <string_view>
#include <utility>
#include <vector>

namespace relief::protocols::internal {

/// SplitMix64's output function (Steele, Lea & Flood 2014): a bijective
/// mixing of 64 bits.
inline uint64_t Mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// Combines keys into one 64-bit key, order-sensitive.
inline uint64_t CombineKeys(std::initializer_list<uint64_t> keys) {
  uint64_t h = 0x243f6a8885a308d3ull;
  for (uint64_t k : keys) h = Mix64(h ^ Mix64(k));
  return h;
}

/// 64-bit FNV-1a of a string (used to turn labels into keys).
inline uint64_t Fnv1a64(std::string_view s) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

/// A uniform double in [0, 1) from the top 53 bits of `bits`.
inline double UnitInterval(uint64_t bits) {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

/// A sequential generator: SplitMix64 over a counter.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}

  uint64_t NextBits() {
    state_ += 0x9e3779b97f4a7c15ull;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }

  /// Uniform integer in [0, n), n >= 1, without modulo bias (rejection).
  uint64_t Below(uint64_t n) {
    const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    uint64_t x;
    do {
      x = NextBits();
    } while (x >= limit);
    return x % n;
  }

  double Uniform() { return UnitInterval(NextBits()); }

  /// Fisher-Yates shuffle.
  template <typename T>
  void Shuffle(std::vector<T>& v) {
    for (size_t i = v.size(); i > 1; --i) {
      const size_t j = static_cast<size_t>(Below(i));
      std::swap(v[i - 1], v[j]);
    }
  }

 private:
  uint64_t state_;
};

}  // namespace relief::protocols::internal

#endif  // RELIEF_PROTOCOLS_INTERNAL_RANDOM_H_
