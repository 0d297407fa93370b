// The random numbers of the scene generator: xoshiro256** (Blackman and
// Vigna, 2018) seeded by splitmix64, and the few draws it needs, all computed
// from the raw 64-bit outputs with exact or IEEE-rounded arithmetic. The
// std:: distributions are not used because their results are
// implementation-defined: a seed must give the same scene with every standard
// library.
#pragma once

#include <cstdint>
#include <stdexcept>

namespace sphereocc::sim {

// Returns: the next output of the splitmix64 generator whose state is `state`,
// advancing it (Vigna's reference splitmix64.c).
constexpr std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

class rng {
 public:
  // The state is four splitmix64 outputs of `seed`, as the xoshiro authors
  // recommend; every seed (0 included) gives a non-zero state.
  explicit constexpr rng(std::uint64_t seed) {
    for (auto& word : s_) word = splitmix64(seed);
  }

  // Returns: a generator with exactly this state (the reference code's test
  // vectors start from one). Precondition: not all four words are 0.
  static constexpr rng from_state(std::uint64_t s0, std::uint64_t s1, std::uint64_t s2, std::uint64_t s3) {
    rng r(0);
    r.s_[0] = s0;
    r.s_[1] = s1;
    r.s_[2] = s2;
    r.s_[3] = s3;
    return r;
  }

  // Returns: the next 64 raw bits (the reference xoshiro256starstar.c).
  constexpr std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Returns: a double in [0, 1): the top 53 bits times 2^-53 (exact).
  constexpr double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  // Returns: lo + (hi − lo) · uniform(), in [lo, hi] (hi only by rounding).
  constexpr double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  // Returns: an integer in [lo, hi]: the high 64 bits of next() · (hi − lo + 1)
  // (Lemire's multiply-shift without rejection; the bias is below
  // (hi − lo + 1) / 2^64, invisible at the ranges a scene uses).
  // Throws std::invalid_argument when lo > hi.
  constexpr int between(int lo, int hi) {
    if (lo > hi) throw std::invalid_argument("rng::between: lo > hi");
    const std::uint64_t n = static_cast<std::uint64_t>(static_cast<std::int64_t>(hi) - lo) + 1;
    return static_cast<int>(lo + static_cast<std::int64_t>(mul_high(next(), n)));
  }

  // Returns: true with probability p (uniform() < p).
  constexpr bool chance(double p) { return uniform() < p; }

  // Returns: −1 or +1 with equal probability.
  constexpr double sign() { return (next() >> 63) ? 1.0 : -1.0; }

 private:
  // The high 64 bits of the 128-bit product a · b, from 32-bit halves.
  static constexpr std::uint64_t mul_high(std::uint64_t a, std::uint64_t b) {
    const std::uint64_t a0 = a & 0xffffffffu, a1 = a >> 32, b0 = b & 0xffffffffu, b1 = b >> 32;
    const std::uint64_t low = a0 * b0, mid1 = a1 * b0, mid2 = a0 * b1;
    const std::uint64_t carry = ((low >> 32) + (mid1 & 0xffffffffu) + (mid2 & 0xffffffffu)) >> 32;
    return a1 * b1 + (mid1 >> 32) + (mid2 >> 32) + carry;
  }
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4]{};
};

}  // namespace sphereocc::sim
