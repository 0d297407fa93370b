#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "geometry/reference.hpp"
#include "sphereocc/geometry/descriptors.hpp"

using namespace sphereocc;
using test::ld;

namespace {
// docs/spec.md §2 literally, in long double: θ from atan2, sin and cos of it.
struct reference_descriptor {
  ld x, y, z, rho, sin_theta, cos_theta;
};

reference_descriptor reference(const descriptor_scaling& k, ld x, ld y, ld z) {
  const ld theta = test::reference_spherical(x, y, z).azimuth;
  const ld half = k.half_extent_x;
  return {x / half,        y / half,       2 * (z - k.z_min) / (k.z_max - k.z_min) - 1, std::hypot(x, y) / half,
          std::sin(theta), std::cos(theta)};
}
}  // namespace

TEMPLATE_TEST_CASE("descriptors match docs/spec.md §2 evaluated in long double", "[descriptors]", float, double) {
  using S = TestType;
  const descriptor_scaling k;
  const auto p = test::random_points<S>(100'000, 3);
  const ld tolerance = 8 * std::numeric_limits<S>::epsilon();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto ref = reference(k, p.x[i], p.y[i], p.z[i]);
    const auto c = xyz_to_csrr(k, p.x[i], p.y[i], p.z[i]);
    const auto t = xyz_to_rtz(k, p.x[i], p.y[i], p.z[i]);
    const auto e = xyz_to_cartesian_descriptor(k, p.x[i], p.y[i], p.z[i]);
    const ld want_c[] = {ref.x, ref.y, ref.sin_theta, ref.cos_theta, ref.z, ref.rho};
    const ld want_t[] = {ref.rho, ref.z, ref.sin_theta, ref.cos_theta};
    const ld want_e[] = {ref.x, ref.y, ref.z};
    INFO("seed 3, point " << i << " = (" << p.x[i] << ", " << p.y[i] << ", " << p.z[i] << ")");
    // Errors relative to the magnitude of each component, at least 1.
    auto close = [&](ld got, ld want) { return std::abs(got - want) <= tolerance * std::max(ld(1), std::abs(want)); };
    for (int d = 0; d < 6; ++d) REQUIRE(close(c[d], want_c[d]));
    for (int d = 0; d < 4; ++d) REQUIRE(close(t[d], want_t[d]));
    for (int d = 0; d < 3; ++d) REQUIRE(close(e[d], want_e[d]));
  }
}

TEMPLATE_TEST_CASE("descriptors of degenerate points", "[descriptors]", float, double) {
  using S = TestType;
  const descriptor_scaling k{40.0, -1.0, 5.4};
  SECTION("on the z axis theta is 0") {
    for (S zero : {S(0), -S(0)}) {
      const auto c = xyz_to_csrr(k, zero, -zero, S(2.2));
      CHECK(c[2] == 0);
      CHECK(c[3] == 1);
      CHECK(c[5] == 0);
      CHECK(c[4] == Approx(0.0).margin(1e-6));  // 2.2 is the middle of [-1, 5.4]
    }
  }
  SECTION("z_min and z_max map to -1 and 1") {
    CHECK(xyz_to_rtz(k, S(1), S(1), S(-1))[1] == Approx(-1));
    CHECK(xyz_to_rtz(k, S(1), S(1), S(5.4))[1] == Approx(1));
  }
  SECTION("NaN or Inf anywhere makes every component NaN") {
    for (S bad : {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity()}) {
      for (S v : xyz_to_csrr(k, bad, S(1), S(1))) CHECK(std::isnan(v));
      for (S v : xyz_to_rtz(k, S(1), S(1), -bad)) CHECK(std::isnan(v));
      for (S v : xyz_to_cartesian_descriptor(k, S(1), bad, S(1))) CHECK(std::isnan(v));
    }
  }
#if SPHEREOCC_HAS_SIMD
  SECTION("a batch gives each lane the scalar result") {
    using B = xsimd::batch<S>;
    S xs[B::size], ys[B::size], zs[B::size];
    for (std::size_t l = 0; l < B::size; ++l) {
      xs[l] = S(l) - S(3);
      ys[l] = S(2) * S(l) - S(5);
      zs[l] = S(0.5) * S(l);
    }
    xs[1] = ys[1] = 0;
    const auto c = xyz_to_csrr(k, B::load_unaligned(xs), B::load_unaligned(ys), B::load_unaligned(zs));
    for (std::size_t l = 0; l < B::size; ++l) {
      const auto s = xyz_to_csrr(k, xs[l], ys[l], zs[l]);
      for (int d = 0; d < 6; ++d) CHECK(c[d].get(l) == Approx(s[d]).epsilon(2 * std::numeric_limits<S>::epsilon()));
    }
  }
#endif
}

TEST_CASE("descriptor_scaling validates", "[descriptors]") {
  CHECK_NOTHROW(descriptor_scaling{}.validate());
  CHECK_THROWS_AS((descriptor_scaling{0.0}.validate()), std::invalid_argument);
  CHECK_THROWS_AS((descriptor_scaling{std::numeric_limits<double>::infinity()}.validate()), std::invalid_argument);
  CHECK_THROWS_AS((descriptor_scaling{50, 3, 3}.validate()), std::invalid_argument);
  CHECK_THROWS_AS((descriptor_scaling{50, std::nan(""), 3}.validate()), std::invalid_argument);
}
