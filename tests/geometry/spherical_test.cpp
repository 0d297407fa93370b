#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>

#include "geometry/reference.hpp"
#include "sphereocc/geometry/spherical.hpp"

using namespace sphereocc;
using test::ld;

namespace {

template <class S>
struct spherical_arrays {
  std::vector<S> azimuth, elevation, range;
};

// Scalar path on every point.
template <class S>
spherical_arrays<S> scalar_path(const test::point_set<S>& p) {
  spherical_arrays<S> out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto s = xyz_to_spherical(p.x[i], p.y[i], p.z[i]);
    out.azimuth.push_back(s.azimuth);
    out.elevation.push_back(s.elevation);
    out.range.push_back(s.range);
  }
  return out;
}

// SIMD path (the scalar path again without SIMD): whole batches, the tail
// padded with ones.
template <class S>
spherical_arrays<S> simd_path(const test::point_set<S>& p) {
#if SPHEREOCC_HAS_SIMD
  using B = xsimd::batch<S>;
  constexpr std::size_t w = B::size;
  spherical_arrays<S> out;
  for (std::size_t i = 0; i < p.size(); i += w) {
    S bx[w], by[w], bz[w], a[w], e[w], r[w];
    for (std::size_t l = 0; l < w; ++l) {
      const bool in = i + l < p.size();
      bx[l] = in ? p.x[i + l] : S(1);
      by[l] = in ? p.y[i + l] : S(1);
      bz[l] = in ? p.z[i + l] : S(1);
    }
    const auto s = xyz_to_spherical(B::load_unaligned(bx), B::load_unaligned(by), B::load_unaligned(bz));
    s.azimuth.store_unaligned(a);
    s.elevation.store_unaligned(e);
    s.range.store_unaligned(r);
    for (std::size_t l = 0; l < w && i + l < p.size(); ++l) {
      out.azimuth.push_back(a[l]);
      out.elevation.push_back(e[l]);
      out.range.push_back(r[l]);
    }
  }
  return out;
#else
  return scalar_path(p);
#endif
}

template <class S>
bool same_or_both_nan(S a, S b) {
  return (std::isnan(a) && std::isnan(b)) || a == b;
}

template <class S>
test::point_set<S> accuracy_points() {
  auto p = test::random_points<S>(1'000'000, 20261214);
  const auto adversarial = test::adversarial_points<S>();
  for (std::size_t i = 0; i < adversarial.size(); ++i) p.push(adversarial.x[i], adversarial.y[i], adversarial.z[i]);
  return p;
}

}  // namespace

TEMPLATE_TEST_CASE("xyz_to_spherical matches the long-double oracle within its bound", "[spherical]", float, double) {
  using S = TestType;
  const auto p = accuracy_points<S>();
  const ld eps = std::numeric_limits<S>::epsilon();
  for (const auto& [path, out] : {std::pair{"scalar", scalar_path(p)}, std::pair{"simd", simd_path(p)}}) {
    ld worst_azimuth = 0, worst_elevation = 0, worst_range = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto ref = test::reference_spherical(p.x[i], p.y[i], p.z[i]);
      worst_azimuth = std::max(worst_azimuth, test::angle_distance(out.azimuth[i], ref.azimuth) / eps);
      worst_elevation = std::max(worst_elevation, std::abs(out.elevation[i] - ref.elevation) / eps);
      // Subnormal ranges carry fewer bits than ε promises.
      if (ref.range >= std::numeric_limits<S>::min() && std::isfinite(static_cast<S>(ref.range)))
        worst_range = std::max(worst_range, std::abs(out.range[i] - ref.range) / (ref.range * eps));
      REQUIRE(out.azimuth[i] < std::numbers::pi_v<S>);
      REQUIRE(out.azimuth[i] >= -std::numbers::pi_v<S>);
    }
    INFO(path << " path, " << p.size() << " points, seed 20261214: worst azimuth " << worst_azimuth
              << " eps, elevation " << worst_elevation << " eps, range " << worst_range << " eps");
    CHECK(worst_azimuth <= max_xyz_to_spherical_angle_error_eps);
    CHECK(worst_elevation <= max_xyz_to_spherical_angle_error_eps);
    CHECK(worst_range <= max_spherical_range_error_eps);
    WARN(path << ": worst azimuth " << worst_azimuth << " eps, elevation " << worst_elevation << " eps, range "
              << worst_range << " eps");
  }
}

TEMPLATE_TEST_CASE("SIMD lanes agree with the scalar path", "[spherical][simd]", float, double) {
  using S = TestType;
  const auto p = accuracy_points<S>();
  const auto scalar = scalar_path(p);
  const auto simd = simd_path(p);
  const ld eps = std::numeric_limits<S>::epsilon();
  ld worst = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    INFO("point " << i << " = (" << p.x[i] << ", " << p.y[i] << ", " << p.z[i] << ")");
    REQUIRE(std::isnan(scalar.azimuth[i]) == std::isnan(simd.azimuth[i]));
    if (std::isnan(scalar.azimuth[i])) continue;
    worst = std::max(worst, test::angle_distance(scalar.azimuth[i], simd.azimuth[i]) / eps);
    worst = std::max(worst, std::abs(ld(scalar.elevation[i]) - ld(simd.elevation[i])) / eps);
    if (scalar.range[i] >= std::numeric_limits<S>::min() && std::isfinite(scalar.range[i]))
      worst = std::max(worst, std::abs(ld(scalar.range[i]) - ld(simd.range[i])) / (scalar.range[i] * eps));
  }
  WARN("worst SIMD vs scalar difference: " << worst << " eps");
  CHECK(worst <= max_simd_vs_scalar_error_eps);
}

TEMPLATE_TEST_CASE("degenerate points have their documented results on every path", "[spherical]", float, double) {
  using S = TestType;
  constexpr S zero = 0, inf = std::numeric_limits<S>::infinity(), nan = std::numeric_limits<S>::quiet_NaN();
  constexpr S pi = std::numbers::pi_v<S>;
  test::point_set<S> p;
  struct expected {
    S azimuth, elevation, range;
  };
  std::vector<expected> want;
  // The origin, all eight sign combinations of zero.
  for (S sx : {zero, -zero})
    for (S sy : {zero, -zero})
      for (S sz : {zero, -zero}) {
        p.push(sx, sy, sz);
        want.push_back({0, 0, 0});
      }
  // The poles, with every sign of the horizontal zeros.
  for (S sx : {zero, -zero})
    for (S sy : {zero, -zero}) {
      p.push(sx, sy, S(2));
      want.push_back({0, pi / 2, 2});
      p.push(sx, sy, S(-2));
      want.push_back({0, -pi / 2, 2});
    }
  // θ = ±π on the negative x axis is −π whichever the sign of y's zero.
  p.push(-1, zero, 0);
  want.push_back({-pi, 0, 1});
  p.push(-1, -zero, 0);
  want.push_back({-pi, 0, 1});
  // Non-finite coordinates anywhere: everything NaN.
  for (S bad : {nan, inf, -inf}) {
    p.push(bad, 1, 1);
    p.push(1, bad, 1);
    p.push(1, 1, bad);
    for (int k = 0; k < 3; ++k) want.push_back({nan, nan, nan});
  }
  for (const auto& out : {scalar_path(p), simd_path(p)}) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      INFO("point " << i << " = (" << p.x[i] << ", " << p.y[i] << ", " << p.z[i] << ")");
      CHECK(same_or_both_nan(out.azimuth[i], want[i].azimuth));
      CHECK(same_or_both_nan(out.elevation[i], want[i].elevation));
      CHECK(same_or_both_nan(out.range[i], want[i].range));
    }
  }
}

TEMPLATE_TEST_CASE("elevation is never NaN for finite input", "[spherical]", float, double) {
  using S = TestType;
  // z² subnormal or zero while x, y are tiny: asin(z / r) of a naive
  // implementation sees a ratio above 1 here.
  test::point_set<S> p;
  for (S m : {std::numeric_limits<S>::denorm_min(), S(1e-30f), S(1e-23f), S(1e-20f)})
    for (S f : {S(1), S(1e-3), S(1e3)}) p.push(m * f, m, m * f);
  for (const auto& out : {scalar_path(p), simd_path(p)})
    for (std::size_t i = 0; i < p.size(); ++i) {
      INFO("point " << i << " = (" << p.x[i] << ", " << p.y[i] << ", " << p.z[i] << ")");
      CHECK_FALSE(std::isnan(out.elevation[i]));
      CHECK(std::abs(out.elevation[i] - test::reference_spherical(p.x[i], p.y[i], p.z[i]).elevation) <=
            max_xyz_to_spherical_angle_error_eps * std::numeric_limits<S>::epsilon());
    }
}

TEST_CASE("range overflows to +Inf only when |p| does", "[spherical]") {
  const float big = std::numeric_limits<float>::max();
  CHECK(std::isinf(xyz_to_spherical(big, big, big).range));
  CHECK(xyz_to_spherical(big, 0.0f, 0.0f).range == big);
  CHECK(xyz_to_spherical(big, big, big).elevation == Approx(std::asin(1 / std::sqrt(3.0))));
}

TEMPLATE_TEST_CASE("spherical_to_xyz inverts xyz_to_spherical within its bound", "[spherical]", float, double) {
  using S = TestType;
  const auto p = test::random_points<S>(200'000, 7);
  const ld eps = std::numeric_limits<S>::epsilon();
  ld worst = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto s = xyz_to_spherical(p.x[i], p.y[i], p.z[i]);
    const auto q = spherical_to_xyz(s.azimuth, s.elevation, s.range);
    const ld norm = test::reference_spherical(p.x[i], p.y[i], p.z[i]).range;
    for (auto [a, b] : {std::pair{q.x, p.x[i]}, std::pair{q.y, p.y[i]}, std::pair{q.z, p.z[i]}})
      worst = std::max(worst, std::abs(ld(a) - ld(b)) / (norm * eps));
  }
  INFO("seed 7: worst round-trip error " << worst << " eps of |p|");
  CHECK(worst <= max_spherical_roundtrip_error_eps);
}

TEMPLATE_TEST_CASE("horizontal_range neither underflows nor overflows", "[spherical]", float, double) {
  using S = TestType;
  using lim = std::numeric_limits<S>;
  for (S m : {lim::min(), S(1e-20f), S(1), S(1e19f), lim::max() / 2}) {
    INFO("m = " << m);
    CHECK(horizontal_range(m, m) == Approx(static_cast<double>(m) * std::sqrt(2.0)).epsilon(4 * lim::epsilon()));
  }
  CHECK(std::isinf(horizontal_range(lim::max(), lim::max())));
  CHECK(std::isnan(horizontal_range(lim::quiet_NaN(), S(1))));
  CHECK(std::isnan(horizontal_range(S(1), lim::infinity())));
  CHECK(horizontal_range(S(0), -S(0)) == S(0));
}
