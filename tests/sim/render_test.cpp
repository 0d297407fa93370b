#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <numbers>

#include "sphereocc/geometry/fov.hpp"
#include "sphereocc/sim/render.hpp"
#include "sphereocc/sim/scene.hpp"

using namespace sphereocc;
using namespace sphereocc::sim;

namespace {
using ld = long double;

// The unit ray through pixel (i, j), written from docs/spec.md §1 directly in long
// double (not through geometry/erp.hpp).
std::array<ld, 3> pixel_ray(const erp_camera& c, std::size_t i, std::size_t j) {
  const ld pi = std::numbers::pi_v<ld>;
  const ld theta = (static_cast<ld>(j) + 0.5L) / static_cast<ld>(c.width) * 2 * pi - pi;
  const ld phi = static_cast<ld>(c.phi_max) -
                 (static_cast<ld>(i) + 0.5L) / static_cast<ld>(c.height) * (static_cast<ld>(c.phi_max) - c.phi_min);
  return {std::cos(phi) * std::cos(theta), std::cos(phi) * std::sin(theta), std::sin(phi)};
}
}  // namespace

TEST_CASE(
    "render_erp: a sphere's silhouette, its Lambert shading, ground and sky, against docs/spec.md §1 in long double",
    "[render]") {
  const ld R = 2;
  synthetic_scene s;
  s.ground_z = -1.8;
  s.ground_label = classes::road;
  s.primitives.push_back({shape::ellipsoid, classes::vehicle, {10, 0, 0.5}, {2, 2, 2}, 0});
  const raycaster rc(s);
  render_options o;
  for (const erp_camera camera : {erp_camera{256, 96}, erp_camera{97, 41, -0.5, 1.2}}) {
    INFO("camera " << camera.width << "x" << camera.height);
    const rendering r = render_erp(rc, camera, o);
    REQUIRE(r.image.width == static_cast<std::size_t>(camera.width));
    REQUIRE(r.image.height == static_cast<std::size_t>(camera.height));
    REQUIRE(r.image.channels == 3);
    REQUIRE(r.classes.size() == r.image.width * r.image.height);
    const ld sun_n = std::sqrt(ld(0.4) * 0.4 + ld(0.3) * 0.3 + ld(0.87) * 0.87);
    const ld sun[3] = {-0.4L / sun_n, 0.3L / sun_n, 0.87L / sun_n};
    int sphere_pixels = 0;
    for (std::size_t i = 0; i < r.image.height; ++i)
      for (std::size_t j = 0; j < r.image.width; ++j) {
        const auto d = pixel_ray(camera, i, j);
        const std::uint8_t* rgb = &r.image.pixels[3 * (i * r.image.width + j)];
        const std::uint8_t cls = r.classes[i * r.image.width + j];
        INFO("pixel " << i << ", " << j);
        // The sphere: |c|² − (c·d)² < R² in front of the camera.
        const ld c[3] = {10, 0, 0.5};
        const ld cd = c[0] * d[0] + c[1] * d[1] + c[2] * d[2];
        const ld miss2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] - cd * cd;
        if (cd > 0 && std::abs(miss2 - R * R) < 1e-9L) continue;  // on the silhouette
        if (cd > 0 && miss2 < R * R) {
          ++sphere_pixels;
          REQUIRE(cls == classes::vehicle);
          const ld t = cd - std::sqrt(R * R - miss2);
          ld n[3], dot = 0;
          for (int k = 0; k < 3; ++k) n[k] = (t * d[k] - c[k]) / R, dot += n[k] * sun[k];
          const ld k = 0.35L + 0.65L * std::max<ld>(0, dot);
          const rgb8 a = unified_class_by_id(classes::vehicle).colour;
          // Rounding of a value within 1e-9 of a half is either way.
          CHECK(std::abs(rgb[0] - static_cast<ld>(a.r) * k) <= 0.5L + 1e-9L);
          CHECK(std::abs(rgb[1] - static_cast<ld>(a.g) * k) <= 0.5L + 1e-9L);
          CHECK(std::abs(rgb[2] - static_cast<ld>(a.b) * k) <= 0.5L + 1e-9L);
        } else if (d[2] < -1e-12L) {
          REQUIRE(cls == classes::road);
          const rgb8 a = unified_class_by_id(classes::road).colour;
          const ld k = 0.35L + 0.65L * sun[2];  // the ground's normal is +z
          CHECK(std::abs(rgb[0] - static_cast<ld>(a.r) * k) <= 0.5L + 1e-9L);
        } else if (d[2] > 1e-12L) {
          REQUIRE(cls == 0);
          const ld a = std::clamp<ld>(d[2], 0, 1);  // sin φ
          CHECK(std::abs(rgb[0] - (198 + a * (86 - 198))) <= 0.5L + 1e-9L);
          CHECK(std::abs(rgb[2] - (232 + a * (204 - 232))) <= 0.5L + 1e-9L);
        }
      }
    CHECK(sphere_pixels > 10);
  }
}

TEST_CASE("render_erp: reduced FoV zeroes the masked pixels; threads do not change the bytes", "[render]") {
  const synthetic_scene s = generate_scene(4, scene_kind::urban);
  const raycaster rc(s);
  const erp_camera camera{312, 64};
  thread_pool one(1), two(2), three(3);
  const rendering full = render_erp(rc, camera, {}, one);
  CHECK(full.image.pixels == render_erp(rc, camera, {}, two).image.pixels);
  CHECK(full.classes == render_erp(rc, camera, {}, three).classes);
  for (const reduced_fov fov : {reduced_fov{180, 76.7}, reduced_fov{120, 46.7}, reduced_fov{360, 136.7}}) {
    render_options o;
    o.fov = fov;
    const rendering r = render_erp(rc, camera, o, two);
    const auto mask = fov_mask(camera, fov);
    std::size_t kept = 0;
    for (std::size_t p = 0; p < mask.size(); ++p) {
      kept += mask[p];
      for (int c = 0; c < 3; ++c) REQUIRE(r.image.pixels[3 * p + c] == (mask[p] ? full.image.pixels[3 * p + c] : 0));
      REQUIRE(r.classes[p] == (mask[p] ? full.classes[p] : 0));
    }
    if (fov.horizontal_deg < 360) CHECK(kept < mask.size());
    else CHECK(kept == mask.size());
  }
}

TEST_CASE("render_erp rejects invalid cameras and options", "[render]") {
  const raycaster rc(synthetic_scene{});
  CHECK_THROWS_AS(render_erp(rc, erp_camera{0, 10}), std::invalid_argument);
  CHECK_THROWS_AS(render_erp(rc, erp_camera{10, 10, 1.0, 0.5}), std::invalid_argument);
  render_options o;
  o.sun = {0, 0, 0};
  CHECK_THROWS_WITH(render_erp(rc, erp_camera{8, 4}, o), Catch::Contains("sun"));
  o.sun = {0, std::nan(""), 1};
  CHECK_THROWS_WITH(render_erp(rc, erp_camera{8, 4}, o), Catch::Contains("sun"));
  o = {};
  o.ambient = 1.5;
  CHECK_THROWS_WITH(render_erp(rc, erp_camera{8, 4}, o), Catch::Contains("ambient"));
  o = {};
  o.fov = reduced_fov{0, 50};
  CHECK_THROWS_AS(render_erp(rc, erp_camera{8, 4}, o), std::invalid_argument);
  // A 1 × 1 image is one ray, straight back at (θ, φ) = (0, mid-FoV).
  const rendering tiny = render_erp(rc, erp_camera{1, 1});
  CHECK(tiny.classes.size() == 1);
  CHECK(tiny.classes[0] == 0);  // mid-FoV is 21.7° up: sky
}
