#include "sphereocc/spherical_image/cubemap.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <catch2/catch.hpp>

#include "spherical_image/support.hpp"

using namespace sphereocc;
using sphereocc::test::check_agrees;
using sphereocc::test::reference;

namespace {

// Worst |ERP − cube_to_erp(erp_to_cube(ERP))| of the smooth float image of
// the reference (values in [0.1, 0.9], varying by ~0.02 per pixel at
// 128 × 64), faces of W / 4 pixels, bilinear both ways.
constexpr double max_cube_roundtrip_error = 2e-3;

template <class T>
image_buffer<T> e2c_horizon(const image_buffer<T>& erp, std::size_t n, image_interpolation mode) {
  image_buffer<T> horizon(6 * n, n, erp.channels);
  erp_to_cube<T>(erp.view(), cube_face_views(horizon.view(), cube_layout::horizon), mode);
  return horizon;
}

template <class T>
std::array<image_view<const T>, 6> const_faces(const image_buffer<T>& horizon) {
  return cube_face_views(horizon.view(), cube_layout::horizon);
}

}  // namespace

TEST_CASE("erp_to_cube agrees with the numpy reference", "[spherical_image][cubemap]") {
  const std::string size = "w=128 h=64 face=32 ";
  SECTION("8-bit RGB bilinear") {
    const auto c = reference<std::uint8_t>("e2c " + size + "c=3 mode=bilinear seed=1");
    check_agrees(e2c_horizon(c.input, 32, image_interpolation::bilinear), c);
  }
  SECTION("8-bit grey nearest") {
    const auto c = reference<std::uint8_t>("e2c " + size + "c=1 mode=nearest seed=2");
    check_agrees(e2c_horizon(c.input, 32, image_interpolation::nearest), c);
  }
  SECTION("8-bit RGBA bicubic") {
    const auto c = reference<std::uint8_t>("e2c " + size + "c=4 mode=bicubic seed=3");
    check_agrees(e2c_horizon(c.input, 32, image_interpolation::bicubic), c);
  }
  SECTION("float, 2 channels, bilinear") {
    const auto c = reference<float>("e2c " + size + "c=2 mode=bilinear seed=4");
    check_agrees(e2c_horizon(c.input, 32, image_interpolation::bilinear), c);
  }
  SECTION("float, 5 channels, bicubic") {
    const auto c = reference<float>("e2c " + size + "c=5 mode=bicubic seed=5");
    check_agrees(e2c_horizon(c.input, 32, image_interpolation::bicubic), c);
  }
}

TEST_CASE("cube_to_erp agrees with the numpy reference", "[spherical_image][cubemap]") {
  const std::string size = "c2e w=192 h=32 ow=128 oh=64 ";
  SECTION("8-bit RGB bilinear") {
    const auto c = reference<std::uint8_t>(size + "c=3 mode=bilinear seed=6");
    image_buffer<std::uint8_t> out(128, 64, 3);
    cube_to_erp<std::uint8_t>(const_faces(c.input), out.view(), image_interpolation::bilinear);
    check_agrees(out, c);
  }
  SECTION("8-bit RGB nearest") {
    const auto c = reference<std::uint8_t>(size + "c=3 mode=nearest seed=7");
    image_buffer<std::uint8_t> out(128, 64, 3);
    cube_to_erp<std::uint8_t>(const_faces(c.input), out.view(), image_interpolation::nearest);
    check_agrees(out, c);
  }
  SECTION("float grey bicubic") {
    const auto c = reference<float>(size + "c=1 mode=bicubic seed=8");
    image_buffer<float> out(128, 64, 1);
    cube_to_erp<float>(const_faces(c.input), out.view(), image_interpolation::bicubic);
    check_agrees(out, c, 0.4);
  }
}

TEST_CASE("cube faces look where docs/spherical_images.md says", "[spherical_image][cubemap]") {
  // Each face pixel samples the ERP of rays; its ray must be the face's
  // (1, a, −b) turned to the face, written out per face here.
  const std::size_t n = 24;
  const auto rays = sphereocc::test::ray_image(256, 128);
  const auto horizon = e2c_horizon(rays, n, image_interpolation::bilinear);
  const double pixel = 2 * std::numbers::pi / 256;
  double worst = 0;
  for (std::size_t f = 0; f < 6; ++f)
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) {
        const double a = 2 * (j + 0.5) / n - 1, b = 2 * (i + 0.5) / n - 1;
        const Eigen::Vector3d e[] = {{1, a, -b}, {-a, 1, -b}, {-1, -a, -b}, {a, -1, -b}, {b, a, 1}, {-b, a, -1}};
        worst = std::max(worst, sphereocc::test::ray_angle(horizon, i, f * n + j, e[f].normalized()));
      }
  CHECK(worst <= sphereocc::test::max_ray_error_px * pixel);
}

TEST_CASE("cube layouts: dice holds the horizon's faces in its cross", "[spherical_image][cubemap]") {
  const auto c = reference<std::uint8_t>("e2c w=64 h=32 face=8 c=3 mode=bilinear seed=9");
  const auto horizon = e2c_horizon(c.input, 8, image_interpolation::bilinear);
  image_buffer<std::uint8_t> dice(32, 24, 3);
  erp_to_cube<std::uint8_t>(c.input.view(), cube_face_views(dice.view(), cube_layout::dice));
  const auto faces = cube_face_views(horizon.view(), cube_layout::horizon);
  std::size_t nonzero_outside = 0;
  for (std::size_t i = 0; i < 24; ++i)
    for (std::size_t j = 0; j < 32; ++j) {
      const std::size_t col = j / 8, row = i / 8;
      const std::uint8_t* d = dice.view().pixel(i, j);
      bool in_cell = false;
      for (auto f : cube_faces) {
        if (dice_cell(f)[0] != col || dice_cell(f)[1] != row) continue;
        in_cell = true;
        const std::uint8_t* h = faces[static_cast<std::size_t>(f)].pixel(i % 8, j % 8);
        REQUIRE(std::equal(d, d + 3, h));
      }
      if (!in_cell) nonzero_outside += d[0] + d[1] + d[2] != 0;
    }
  CHECK(nonzero_outside == 0);
  // py360convert's cross: U above F, L F R B in the middle row, D below F.
  CHECK(dice_cell(cube_face::up) == std::array<std::size_t, 2>{1, 0});
  CHECK(dice_cell(cube_face::left) == std::array<std::size_t, 2>{0, 1});
  CHECK(dice_cell(cube_face::back) == std::array<std::size_t, 2>{3, 1});
  CHECK(dice_cell(cube_face::down) == std::array<std::size_t, 2>{1, 2});
  for (auto f : cube_faces) CHECK(face_from_letter(face_letter(f)) == f);
  for (auto l : {cube_layout::horizon, cube_layout::dice, cube_layout::list, cube_layout::dict})
    CHECK(cube_layout_from_string(to_string(l)) == l);
}

TEST_CASE("ERP to cube to ERP round trip", "[spherical_image][cubemap]") {
  const auto c = reference<float>("e2c w=128 h=64 face=32 c=3 mode=bilinear seed=10");
  const auto horizon = e2c_horizon(c.input, 32, image_interpolation::bilinear);
  image_buffer<float> back(128, 64, 3);
  cube_to_erp<float>(const_faces(horizon), back.view());
  double worst = 0;
  for (std::size_t k = 0; k < back.pixels.size(); ++k)
    worst = std::max(worst, static_cast<double>(std::abs(back.pixels[k] - c.input.pixels[k])));
  CHECK(worst <= max_cube_roundtrip_error);
  CHECK(worst > 0);  // the round trip interpolates: exact equality would mean it did nothing
}

TEST_CASE("cubemap degenerate input", "[spherical_image][cubemap]") {
  image_buffer<float> erp(64, 32, 3), horizon(48, 8, 3), wrong(40, 8, 3), empty;
  SECTION("an empty input or mismatched faces throw") {
    CHECK_THROWS_AS(erp_to_cube<float>(empty.view(), cube_face_views(horizon.view(), cube_layout::horizon)),
                    std::invalid_argument);
    CHECK_THROWS_AS(cube_face_views(wrong.view(), cube_layout::horizon), std::invalid_argument);
    CHECK_THROWS_AS(cube_face_views(horizon.view(), cube_layout::list), std::invalid_argument);
    image_buffer<float> grey(48, 8, 1);
    CHECK_THROWS_AS(erp_to_cube<float>(erp.view(), cube_face_views(grey.view(), cube_layout::horizon)),
                    std::invalid_argument);
    CHECK_THROWS_AS(face_from_letter('X'), std::invalid_argument);
    CHECK_THROWS_AS(cube_layout_from_string("cross"), std::invalid_argument);
  }
  SECTION("a NaN sample spreads only to the outputs that read it") {
    erp.pixels[(16 * 64 + 32) * 3] = std::numeric_limits<float>::quiet_NaN();  // in F's view
    erp_to_cube<float>(erp.view(), cube_face_views(horizon.view(), cube_layout::horizon));
    std::size_t nan = 0;
    for (float v : horizon.pixels) nan += std::isnan(v);
    CHECK(nan >= 1);
    CHECK(nan <= 4);
  }
}
