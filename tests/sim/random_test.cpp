#include <catch2/catch.hpp>

#include <cstdint>
#include <stdexcept>

#include "sphereocc/sim/random.hpp"

using namespace sphereocc::sim;

TEST_CASE("splitmix64 and xoshiro256** give the reference implementations' outputs", "[random]") {
  // splitmix64.c from seed 1234567, and xoshiro256starstar.c from the state
  // {1, 2, 3, 4}: the published test vectors (also checked by the rand_xoshiro crate).
  std::uint64_t state = 1234567;
  for (const std::uint64_t expected : {6457827717110365317ull, 3203168211198807973ull, 9817491932198370423ull,
                                       4593380528125082431ull, 16408922859458223821ull})
    CHECK(splitmix64(state) == expected);
  auto r = rng::from_state(1, 2, 3, 4);
  for (const std::uint64_t expected :
       {11520ull, 0ull, 1509978240ull, 1215971899390074240ull, 1216172134540287360ull, 607988272756665600ull,
        16172922978634559625ull, 8476171486693032832ull, 10595114339597558777ull, 2904607092377533576ull})
    CHECK(r.next() == expected);
}

TEST_CASE("the draws stay in their ranges and cover them", "[random]") {
  rng r(42);
  double lo = 1, hi = 0;
  int counts[7] = {};
  int signs = 0;
  for (int i = 0; i < 100000; ++i) {
    const double u = r.uniform();
    REQUIRE(u >= 0);
    REQUIRE(u < 1);
    lo = std::min(lo, u), hi = std::max(hi, u);
    const int k = r.between(-3, 3);
    REQUIRE(k >= -3);
    REQUIRE(k <= 3);
    ++counts[k + 3];
    const double x = r.uniform(-2.5, 7.5);
    REQUIRE(x >= -2.5);
    REQUIRE(x <= 7.5);
    signs += r.sign() > 0;
  }
  CHECK(lo < 1e-4);
  CHECK(hi > 1 - 1e-4);
  // Each of the 7 values about 1/7 of the time (binomial σ ≈ 110 of 14286).
  for (const int c : counts) CHECK(std::abs(c - 100000 / 7) < 700);
  CHECK(std::abs(signs - 50000) < 800);
  CHECK(r.between(5, 5) == 5);
  CHECK_THROWS_AS(r.between(2, 1), std::invalid_argument);
}

TEST_CASE("a seed gives one sequence; different seeds give different ones", "[random]") {
  rng a(7), b(7), c(8), zero(0);
  bool differs = false;
  for (int i = 0; i < 16; ++i) {
    const auto x = a.next();
    CHECK(x == b.next());
    differs |= x != c.next();
    CHECK(zero.next() != 0);  // seed 0 is a valid, non-degenerate state
  }
  CHECK(differs);
}
