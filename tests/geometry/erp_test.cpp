#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "geometry/reference.hpp"
#include "sphereocc/geometry/erp.hpp"
#include "sphereocc/geometry/erp_batch.hpp"

using namespace sphereocc;
using test::ld;

namespace {

template <class S>
struct projected {
  std::vector<S> u, v;
  std::vector<std::uint8_t> valid;
};

template <class S>
projected<S> project_span(const erp_camera& c, const test::point_set<S>& p) {
  projected<S> out{std::vector<S>(p.size()), std::vector<S>(p.size()), std::vector<std::uint8_t>(p.size())};
  xyz_to_erp<S>(c, p.x, p.y, p.z, out.u, out.v, out.valid);
  return out;
}

template <class S>
projected<S> project_scalar(const erp_camera& c, const test::point_set<S>& p) {
  projected<S> out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto q = xyz_to_erp(c, p.x[i], p.y[i], p.z[i]);
    out.u.push_back(q.u);
    out.v.push_back(q.v);
    out.valid.push_back(q.valid);
  }
  return out;
}

ld circular_pixel_distance(ld a, ld b, ld width) {
  const ld d = std::fmod(std::abs(a - b), width);
  return std::min(d, width - d);
}

}  // namespace

TEMPLATE_TEST_CASE("xyz_to_erp matches the long-double oracle at native resolution", "[erp]", float, double) {
  using S = TestType;
  const auto camera = erp_camera::spheriverse_native();
  auto p = test::random_points<S>(1'000'000, 42);
  const auto adversarial = test::adversarial_points<S>();
  for (std::size_t i = 0; i < adversarial.size(); ++i) p.push(adversarial.x[i], adversarial.y[i], adversarial.z[i]);
  const ld width = static_cast<ld>(camera.width), height = static_cast<ld>(camera.height);

  for (const auto& [path, out] :
       {std::pair{"scalar", project_scalar(camera, p)}, std::pair{"span", project_span(camera, p)}}) {
    ld worst_u = 0, worst_v = 0;
    std::size_t seen = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto ref = test::reference_erp(camera, p.x[i], p.y[i], p.z[i]);
      const bool origin = p.x[i] == 0 && p.y[i] == 0 && p.z[i] == 0;
      INFO(path << " path, seed 42, point " << i << " = (" << p.x[i] << ", " << p.y[i] << ", " << p.z[i]
                << "), reference (" << ref.u << ", " << ref.v << "), got (" << out.u[i] << ", " << out.v[i] << ")");
      REQUIRE(out.u[i] >= 0);
      REQUIRE(out.u[i] < camera.width);
      // Validity may differ only within the error bound of the FoV edges.
      const ld margin = max_xyz_to_erp_error_px<S>;
      if (!origin && ref.v >= margin && ref.v < height - margin) REQUIRE(out.valid[i] == 1);
      if (origin || ref.v < -margin || ref.v >= height + margin) REQUIRE(out.valid[i] == 0);
      if (origin) continue;
      worst_u = std::max(worst_u, circular_pixel_distance(out.u[i], ref.u, width));
      worst_v = std::max(worst_v, std::abs(out.v[i] - ref.v));
      seen += out.valid[i];
    }
    WARN(path << ": " << seen << " points in view; worst u error " << worst_u << " px, v error " << worst_v << " px at "
              << camera.width << " x " << camera.height);
    CHECK(worst_u <= max_xyz_to_erp_error_px<S>);
    CHECK(worst_v <= max_xyz_to_erp_error_px<S>);
  }
}

TEMPLATE_TEST_CASE("erp_to_spherical and spherical_to_erp invert each other", "[erp]", float, double) {
  using S = TestType;
  const auto camera = erp_camera::spheriverse_native();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u_dist(0, static_cast<double>(camera.width));
  std::uniform_real_distribution<double> v_dist(0, static_cast<double>(camera.height));
  double worst = 0;
  for (int i = 0; i < 200'000; ++i) {
    const S u = static_cast<S>(u_dist(rng)), v = static_cast<S>(v_dist(rng));
    const auto s = erp_to_spherical(camera, u, v);
    const auto back = spherical_to_erp(camera, s.azimuth, s.elevation);
    worst = std::max({worst, static_cast<double>(circular_pixel_distance(back.u, u, static_cast<ld>(camera.width))),
                      std::abs(static_cast<double>(back.v) - static_cast<double>(v))});
  }
  INFO("seed 11: worst round-trip error " << worst << " px");
  CHECK(worst <= max_erp_roundtrip_error_px<S>);
}

TEMPLATE_TEST_CASE("erp_to_ray gives unit rays that project back to their pixel", "[erp]", float, double) {
  using S = TestType;
  const erp_camera camera{640, 256, -0.815, std::numbers::pi / 2};
  for (std::int64_t i = 0; i < camera.height; i += 5) {
    for (std::int64_t j = 0; j < camera.width; j += 7) {
      const S u = static_cast<S>(j) + S(0.5), v = static_cast<S>(i) + S(0.5);
      const auto ray = erp_to_ray(camera, u, v);
      INFO("pixel (" << i << ", " << j << ")");
      CHECK(std::hypot(ray.x, ray.y, ray.z) == Approx(1).epsilon(4 * std::numeric_limits<S>::epsilon()));
      const auto back = xyz_to_erp(camera, ray.x, ray.y, ray.z);
      CHECK(back.valid);
      CHECK(back.u == Approx(u).margin(max_erp_roundtrip_error_px<S>));
      CHECK(back.v == Approx(v).margin(max_erp_roundtrip_error_px<S>));
    }
  }
}

TEMPLATE_TEST_CASE("ERP edge cases have their documented results", "[erp]", float, double) {
  using S = TestType;
  const auto camera = erp_camera::spheriverse();
  const S width = static_cast<S>(camera.width), height = static_cast<S>(camera.height);
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  const S horizon_v = static_cast<S>(camera.phi_max / camera.vertical_fov() * camera.height);

  SECTION("the heading is the centre column, -x the left edge") {
    CHECK(xyz_to_erp(camera, S(5), S(0), S(0)).u == width / 2);
    CHECK(xyz_to_erp(camera, S(-5), S(0), S(0)).u == 0);
    CHECK(xyz_to_erp(camera, S(-5), -S(0), S(0)).u == 0);
    CHECK(xyz_to_erp(camera, S(0), S(5), S(0)).u == Approx(0.75 * camera.width));
  }
  SECTION("the origin has no direction and is not valid") {
    const auto p = xyz_to_erp(camera, S(0), -S(0), S(0));
    CHECK_FALSE(p.valid);
    CHECK(p.u == width / 2);
    CHECK(p.v == Approx(horizon_v));
  }
  SECTION("the zenith is the top edge (valid), the nadir below the image (invalid)") {
    const auto up = xyz_to_erp(camera, S(0), S(0), S(1));
    CHECK(up.valid);
    CHECK(up.v == Approx(0).margin(1e-4));
    const auto down = xyz_to_erp(camera, S(0), S(0), S(-1));
    CHECK_FALSE(down.valid);
    CHECK(down.v > height);
  }
  SECTION("points below phi_min are not valid") {
    const S phi = static_cast<S>(camera.phi_min) - S(0.01);
    const auto p = xyz_to_erp(camera, std::cos(phi), S(0), std::sin(phi));
    CHECK_FALSE(p.valid);
    CHECK(p.v > height);
    const S inside = static_cast<S>(camera.phi_min) + S(0.01);
    CHECK(xyz_to_erp(camera, std::cos(inside), S(0), std::sin(inside)).valid);
  }
  SECTION("NaN and Inf give NaN pixels that are not valid") {
    for (auto [x, y, z] : {std::tuple{nan, S(1), S(1)}, std::tuple{S(1), inf, S(1)}, std::tuple{S(1), S(1), -inf}}) {
      const auto p = xyz_to_erp(camera, x, y, z);
      CHECK(std::isnan(p.u));
      CHECK(std::isnan(p.v));
      CHECK_FALSE(p.valid);
    }
    CHECK(std::isnan(erp_to_spherical(camera, nan, S(1)).azimuth));
    CHECK(std::isnan(erp_to_spherical(camera, inf, S(1)).azimuth));
    CHECK(std::isnan(spherical_to_erp(camera, inf, S(0)).u));
  }
  SECTION("u = W is u = 0: theta = -pi; u is periodic") {
    CHECK(erp_to_spherical(camera, width, S(1)).azimuth == -std::numbers::pi_v<S>);
    CHECK(erp_to_spherical(camera, S(0), S(1)).azimuth == -std::numbers::pi_v<S>);
    CHECK(erp_to_spherical(camera, width + S(3), S(1)).azimuth == Approx(erp_to_spherical(camera, S(3), S(1)).azimuth));
    CHECK(erp_to_spherical(camera, S(-3), S(1)).azimuth ==
          Approx(erp_to_spherical(camera, width - S(3), S(1)).azimuth));
    CHECK(spherical_to_erp(camera, std::numbers::pi_v<S>, S(0)).u == 0);
    CHECK(spherical_to_erp(camera, std::nextafter(std::numbers::pi_v<S>, S(0)), S(0)).u < width);
    CHECK(spherical_to_erp(camera, S(3) * std::numbers::pi_v<S>, S(0)).u == Approx(0).margin(1e-3));
  }
  SECTION("normalised coordinates are pixels over the image size") {
    const auto p = xyz_to_erp(camera, S(3), S(-2), S(0.5));
    const auto s = xyz_to_erp_normalized(camera, S(3), S(-2), S(0.5));
    CHECK(s.u == Approx(p.u / width));
    CHECK(s.v == Approx(p.v / height));
    const auto native = xyz_to_erp_normalized(erp_camera::spheriverse_native(), S(3), S(-2), S(0.5));
    CHECK(native.u == Approx(s.u).epsilon(1e-5));
    CHECK(native.v == Approx(s.v).epsilon(1e-5));
  }
}

TEST_CASE("erp_camera validates its invariant", "[erp]") {
  CHECK_NOTHROW(erp_camera::spheriverse().validate());
  CHECK(erp_camera::spheriverse_native().width == 5188);
  CHECK(erp_camera::spheriverse_native().height == 1979);
  CHECK(erp_camera::spheriverse().vertical_fov() * 180 / std::numbers::pi == Approx(136.70).margin(0.01));
  CHECK_THROWS_WITH((erp_camera{0, 512}.validate()), Catch::Contains("not positive"));
  CHECK_THROWS_WITH((erp_camera{64, -1}.validate()), Catch::Contains("not positive"));
  CHECK_THROWS_WITH((erp_camera{64, 32, 0.5, 0.4}.validate()), Catch::Contains("phi_min < phi_max"));
  CHECK_THROWS_WITH((erp_camera{64, 32, -2.0, 0.4}.validate()), Catch::Contains("phi_min"));
  CHECK_THROWS((erp_camera{64, 32, std::nan(""), 0.4}.validate()));
}

TEMPLATE_TEST_CASE("the span entry points", "[erp][span]", float, double) {
  using S = TestType;
  const auto camera = erp_camera::spheriverse();
  auto p = test::random_points<S>(64, 5);
  p.x[3] = std::numeric_limits<S>::quiet_NaN();

  SECTION("agree with the scalar template within the SIMD bound, NaN included") {
    const auto span = project_span(camera, p);
    const auto scalar = project_scalar(camera, p);
    for (std::size_t i = 0; i < p.size(); ++i) {
      INFO("seed 5, point " << i);
      CHECK(span.valid[i] == scalar.valid[i]);
      if (i == 3) {
        CHECK(std::isnan(span.u[i]));
        continue;
      }
      CHECK(circular_pixel_distance(span.u[i], scalar.u[i], static_cast<ld>(camera.width)) <=
            max_xyz_to_erp_error_px<S>);
      CHECK(span.v[i] == Approx(scalar.v[i]).margin(max_xyz_to_erp_error_px<S>));
    }
  }
  SECTION("give every element the same result wherever it sits (tail included)") {
    const auto full = project_span(camera, p);
    for (std::size_t n : {0u, 1u, 5u, 17u, 37u, 63u}) {
      test::point_set<S> head;
      for (std::size_t i = 0; i < n; ++i) head.push(p.x[i], p.y[i], p.z[i]);
      const auto part = project_span(camera, head);
      for (std::size_t i = 0; i < n; ++i) {
        INFO("n = " << n << ", i = " << i);
        CHECK((part.u[i] == full.u[i] || (std::isnan(part.u[i]) && std::isnan(full.u[i]))));
        CHECK((part.v[i] == full.v[i] || (std::isnan(part.v[i]) && std::isnan(full.v[i]))));
        CHECK(part.valid[i] == full.valid[i]);
      }
    }
  }
  SECTION("normalised span output is the pixel output over the size") {
    const auto pixels = project_span(camera, p);
    std::vector<S> sx(p.size()), sy(p.size());
    std::vector<std::uint8_t> valid(p.size());
    xyz_to_erp_normalized<S>(camera, p.x, p.y, p.z, sx, sy, valid);
    for (std::size_t i = 4; i < p.size(); ++i) {
      CHECK(sx[i] == Approx(pixels.u[i] / static_cast<S>(camera.width)));
      CHECK(valid[i] == pixels.valid[i]);
    }
  }
  SECTION("reject spans of different lengths") {
    std::vector<S> u(p.size()), v(p.size() - 1);
    std::vector<std::uint8_t> valid(p.size());
    CHECK_THROWS_AS(xyz_to_erp<S>(camera, p.x, p.y, p.z, u, v, valid), std::invalid_argument);
  }
}
