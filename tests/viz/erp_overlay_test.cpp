// viz/erp_overlay.hpp: points land where geometry/erp.hpp projects them.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "sphereocc/geometry/erp.hpp"
#include "sphereocc/geometry/spherical.hpp"
#include "sphereocc/viz/erp_overlay.hpp"
#include "support.hpp"

namespace viz = sphereocc::viz;
using sphereocc::erp_camera;
using sphereocc::rgb8;
using sphereocc::test::require_invalid;

namespace {
constexpr rgb8 ground{0, 0, 0};
const erp_camera camera{360, 120, -0.815, std::numbers::pi / 2};

// The pixels of c that differ from `ground`.
std::vector<std::pair<std::int64_t, std::int64_t>> changed(const viz::canvas& c) {
  std::vector<std::pair<std::int64_t, std::int64_t>> out;
  for (std::int64_t y = 0; y < c.height(); ++y)
    for (std::int64_t x = 0; x < c.width(); ++x)
      if (c.at(x, y) != ground) out.emplace_back(x, y);
  return out;
}
}  // namespace

TEST_CASE("a point at a known direction lands on the pixel xyz_to_erp gives") {
  const viz::canvas image(camera.width, camera.height, ground);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> azimuth(-std::numbers::pi, std::numbers::pi), elevation(-0.8, 1.5),
      range(0.5, 80);
  for (int trial = 0; trial < 200; ++trial) {
    const double th = azimuth(rng), ph = elevation(rng), r = range(rng);
    const auto p = sphereocc::spherical_to_xyz(th, ph, r);
    const std::vector<float> xyz{static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
    const std::uint8_t label = static_cast<std::uint8_t>(1 + trial % 9);
    const auto e = sphereocc::xyz_to_erp(camera, double(xyz[0]), double(xyz[1]), double(xyz[2]));
    INFO("seed 11, trial " << trial << ": theta " << th << " phi " << ph << " -> u " << e.u << " v " << e.v);
    REQUIRE(e.valid);
    const auto out = viz::overlay_points(image, camera, xyz, 3, std::span(&label, 1), {.radius = 0});
    CHECK(out.drawn == 1);
    const auto px = changed(out.image);
    REQUIRE(px.size() == 1);
    CHECK(px[0].first == static_cast<std::int64_t>(std::floor(e.u)));
    CHECK(px[0].second == static_cast<std::int64_t>(std::floor(e.v)));
    CHECK(out.image.at(px[0].first, px[0].second) == viz::label_colour(label));
  }
  // Straight ahead is the centre column; the horizon row follows the camera.
  const std::vector<float> ahead{10, 0, 0};
  const auto out = viz::overlay_points(image, camera, ahead, 3, {}, {.radius = 0});
  const auto px = changed(out.image);
  REQUIRE(px.size() == 1);
  CHECK(px[0].first == 180);
  CHECK(px[0].second ==
        static_cast<std::int64_t>(std::floor(std::numbers::pi / 2 / (std::numbers::pi / 2 + 0.815) * 120)));
  CHECK(out.image.at(180, px[0].second) == viz::colours::unlabelled);
}

TEST_CASE("a dot is a (2r + 1)^2 square that wraps horizontally and clips vertically") {
  const viz::canvas image(camera.width, camera.height, ground);
  // θ just above -π: column 0, so the dot reaches into column W - 1.
  const double th = -std::numbers::pi + 0.2 * std::numbers::pi / 180;
  const std::vector<float> p{static_cast<float>(20 * std::cos(th)), static_cast<float>(20 * std::sin(th)), 0};
  const std::uint8_t label = 5;
  const auto out = viz::overlay_points(image, camera, p, 3, std::span(&label, 1), {.radius = 2});
  const auto e = sphereocc::xyz_to_erp(camera, double(p[0]), double(p[1]), double(p[2]));
  REQUIRE(static_cast<std::int64_t>(e.u) == 0);
  const auto row = static_cast<std::int64_t>(e.v);
  const auto px = changed(out.image);
  CHECK(px.size() == 25);
  for (const std::int64_t col : {358, 359, 0, 1, 2})
    for (std::int64_t y = row - 2; y <= row + 2; ++y) CHECK(out.image.at(col, y) == viz::label_colour(5));
  // At the bottom edge only the rows inside are drawn.
  const double low = camera.phi_min + 1e-4;
  const std::vector<float> q{static_cast<float>(10 * std::cos(low)), 0, static_cast<float>(10 * std::sin(low))};
  const auto bottom = viz::overlay_points(image, camera, q, 3, {}, {.radius = 1});
  CHECK(bottom.drawn == 1);
  CHECK(changed(bottom.image).size() == 6);
}

TEST_CASE("nearer points cover farther ones whatever the input order; depth shading darkens with range") {
  const viz::canvas image(camera.width, camera.height, ground);
  // Two points on one ray, 5 m (Vehicle) and 50 m (Building).
  for (const bool near_first : {true, false}) {
    std::vector<float> p{5, 1, 0.5f, 50, 10, 5};
    std::vector<std::uint8_t> labels{2, 4};
    if (!near_first) {
      std::swap_ranges(p.begin(), p.begin() + 3, p.begin() + 3);
      std::swap(labels[0], labels[1]);
    }
    const auto out = viz::overlay_points(image, camera, p, 3, labels);
    const auto e = sphereocc::xyz_to_erp(camera, 5.0, 1.0, 0.5);
    CHECK(out.image.at(static_cast<std::int64_t>(e.u), static_cast<std::int64_t>(e.v)) == viz::label_colour(2));
  }
  const std::vector<float> far{30, 0, 0, 0, 90, 0};  // 30 m: factor 0.7; 90 m: clamped at 0.4
  const std::vector<std::uint8_t> labels{9, 9};
  const auto shaded = viz::overlay_points(image, camera, far, 3, labels, {.radius = 0, .depth_shade = true});
  const rgb8 c = viz::label_colour(9);
  const auto scaled = [&](double f) {
    return rgb8{static_cast<std::uint8_t>(std::lround(f * c.r)), static_cast<std::uint8_t>(std::lround(f * c.g)),
                static_cast<std::uint8_t>(std::lround(f * c.b))};
  };
  const auto a = sphereocc::xyz_to_erp(camera, 30.0, 0.0, 0.0), b = sphereocc::xyz_to_erp(camera, 0.0, 90.0, 0.0);
  CHECK(shaded.image.at(static_cast<std::int64_t>(a.u), static_cast<std::int64_t>(a.v)) == scaled(0.7));
  CHECK(shaded.image.at(static_cast<std::int64_t>(b.u), static_cast<std::int64_t>(b.v)) == scaled(0.4));
}

TEST_CASE("points off the image, outside a reduced FoV or not finite are skipped and counted") {
  const viz::canvas image(camera.width, camera.height, ground);
  constexpr float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::vector<float> p{
      10,  0,    0,   // drawn
      0,   0,    0,   // the origin: no direction
      1,   0,    -5,  // below the lower edge (-78.7° < -46.7°)
      nan, 0,    0,   // not finite
      0,   inf,  0,   // not finite
      -10, 0.1f, 0,   // behind: drawn without a reduced FoV
  };
  const auto all = viz::overlay_points(image, camera, p, 3, {});
  CHECK(all.drawn == 2);
  CHECK(all.outside == 2);
  CHECK(all.non_finite == 2);
  const auto front = viz::overlay_points(image, camera, p, 3, {}, {.fov = sphereocc::reduced_fov{180.0, 136.7}});
  CHECK(front.drawn == 1);
  CHECK(front.outside == 3);
  CHECK(front.non_finite == 2);
  // Extra floats per point (KITTI's reflectance) are ignored.
  const std::vector<float> kitti{10, 0, 0, 0.9f, 0, 10, 0, 0.1f};
  CHECK(viz::overlay_points(image, camera, kitti, 4, {}).drawn == 2);
  // Fading darkens the image only, not the points.
  const viz::canvas grey(camera.width, camera.height, {200, 100, 51});
  const std::uint8_t vehicle = 2;
  const std::vector<float> one{10, 0, 0};
  const auto faded = viz::overlay_points(grey, camera, one, 3, std::span(&vehicle, 1), {.radius = 0, .fade = 0.5});
  const auto e = sphereocc::xyz_to_erp(camera, 10.0, 0.0, 0.0);
  CHECK(faded.image.at(0, 0) == rgb8{100, 50, 26});
  CHECK(faded.image.at(static_cast<std::int64_t>(e.u), static_cast<std::int64_t>(e.v)) == viz::label_colour(2));
  // Greyscale: Rec. 709 luma of (200, 100, 51) = 117.6 -> 118, then faded by half -> 59.
  const auto greyed =
      viz::overlay_points(grey, camera, one, 3, std::span(&vehicle, 1), {.radius = 0, .fade = 0.5, .greyscale = true});
  CHECK(greyed.image.at(0, 0) == rgb8{59, 59, 59});
  CHECK(greyed.image.at(static_cast<std::int64_t>(e.u), static_cast<std::int64_t>(e.v)) == viz::label_colour(2));
  CHECK(viz::overlay_points(grey, camera, {}, 3, {}, {.greyscale = true}).image.at(3, 2) == rgb8{118, 118, 118});
  // No points: the image unchanged.
  const auto none = viz::overlay_points(image, camera, {}, 3, {});
  CHECK(none.drawn == 0);
  CHECK(none.image.image().pixels == image.image().pixels);
}

TEST_CASE("mismatched or malformed input is rejected with a clear message") {
  const viz::canvas image(camera.width, camera.height, ground);
  const std::vector<float> p{1, 2, 3, 4, 5, 6};
  const std::vector<std::uint8_t> one{1}, bad{1, 10};
  erp_camera other = camera;
  other.width = 200;
  require_invalid([&] { viz::overlay_points(image, other, p, 3, {}); },
                  "the camera is 200 x 120 but the image 360 x 120");
  other = camera;
  other.phi_min = 2;
  require_invalid([&] { viz::overlay_points(image, other, p, 3, {}); }, "phi_min");
  require_invalid([&] { viz::overlay_points(image, camera, p, 2, {}); }, "floats_per_point 2 is below 3");
  require_invalid([&] { viz::overlay_points(image, camera, p, 4, {}); }, "6 floats are not records of 4");
  require_invalid([&] { viz::overlay_points(image, camera, p, 3, one); }, "1 labels for 2 points");
  require_invalid([&] { viz::overlay_points(image, camera, p, 3, bad); }, "label 10 of point 1");
  require_invalid([&] { viz::overlay_points(image, camera, p, 3, {}, {.radius = -1}); }, "radius -1");
  require_invalid([&] { viz::overlay_points(image, camera, p, 3, {}, {.depth_shade = true, .shade_range = 0}); },
                  "shade_range");
  require_invalid([&] { viz::overlay_points(image, camera, p, 3, {}, {.fade = 1.5}); }, "fade 1.5");
  require_invalid([&] { viz::overlay_points(image, camera, p, 3, {}, {.fade = std::nan("")}); }, "fade nan");
}
