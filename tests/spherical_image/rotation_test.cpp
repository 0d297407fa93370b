#include "sphereocc/spherical_image/rotation.hpp"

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
// Worst |ERP − rotate(rotate(ERP, R), Rᵀ)| on the reference's smooth float
// image at 128 × 64, bilinear both ways.
constexpr double max_rotation_roundtrip_error = 1e-3;
}  // namespace

TEST_CASE("rotate_erp agrees with the numpy reference", "[spherical_image][rotation]") {
  auto run = [&]<class T>(T, const std::string& args, image_interpolation mode) {
    const auto c = reference<T>("rotate w=128 h=64 yaw=0.9 pitch=-0.5 roll=0.3 " + args);
    image_buffer<T> out(128, 64, c.input.channels);
    rotate_erp<T>(c.input.view(), out.view(), 0.9, -0.5, 0.3, mode);
    check_agrees(out, c);
  };
  SECTION("8-bit RGB bilinear") { run(std::uint8_t{}, "c=3 mode=bilinear seed=21", image_interpolation::bilinear); }
  SECTION("8-bit grey nearest") { run(std::uint8_t{}, "c=1 mode=nearest seed=22", image_interpolation::nearest); }
  SECTION("float RGBA bicubic") { run(float{}, "c=4 mode=bicubic seed=23", image_interpolation::bicubic); }
}

TEST_CASE("orientation: forward at azimuth yaw, elevation pitch", "[spherical_image][rotation]") {
  for (double yaw : {-2.0, 0.0, 0.4, 3.0})
    for (double pitch : {-1.2, 0.0, 0.7}) {
      const Eigen::Vector3d f = orientation(yaw, pitch, 0.5) * Eigen::Vector3d::UnitX();
      CHECK((f - Eigen::Vector3d(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch)))
                .norm() < 1e-12);
    }
  // Roll turns the left axis toward up.
  CHECK((orientation(0, 0, 0.5) * Eigen::Vector3d::UnitY()).z() > 0.4);
  CHECK_THROWS_AS(orientation(std::numeric_limits<double>::infinity(), 0, 0), std::invalid_argument);
}

TEST_CASE("a yaw of k columns shifts the image k columns toward growing u", "[spherical_image][rotation]") {
  const auto c = reference<std::uint8_t>("rotate w=128 h=64 c=3 yaw=0 pitch=0 roll=0 mode=nearest seed=24");
  image_buffer<std::uint8_t> out(128, 64, 3);
  const int k = 5;
  rotate_erp<std::uint8_t>(c.input.view(), out.view(), 2 * std::numbers::pi * k / 128, 0, 0,
                           image_interpolation::nearest);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < 64; ++i)
    for (std::size_t j = 0; j < 128; ++j)
      differ += !std::equal(out.view().pixel(i, (j + k) % 128), out.view().pixel(i, (j + k) % 128) + 3,
                            c.input.view().pixel(i, j));
  CHECK(differ == 0);
}

TEST_CASE("rotated pixels read the input along Rᵀ d", "[spherical_image][rotation]") {
  const auto rays = sphereocc::test::ray_image(256, 128);
  const Eigen::Matrix3d r = orientation(-1.1, 0.6, 0.8);
  image_buffer<float> out(256, 128, 3);
  rotate_erp<float>(rays.view(), out.view(), r);
  double worst = 0;
  const erp_camera camera{256, 128, -std::numbers::pi / 2, std::numbers::pi / 2};
  for (std::size_t i = 0; i < 128; ++i)
    for (std::size_t j = 0; j < 256; ++j) {
      const auto d = erp_to_ray(camera, j + 0.5, i + 0.5);
      worst = std::max(worst, sphereocc::test::ray_angle(out, i, j, r.transpose() * Eigen::Vector3d(d.x, d.y, d.z)));
    }
  CHECK(worst <= sphereocc::test::max_ray_error_px * 2 * std::numbers::pi / 256);
}

TEST_CASE("rotate then rotate back", "[spherical_image][rotation]") {
  const auto c = reference<float>("rotate w=128 h=64 c=3 yaw=0 pitch=0 roll=0 mode=bilinear seed=25");
  const Eigen::Matrix3d r = orientation(0.8, -0.4, 1.2);
  image_buffer<float> turned(128, 64, 3), back(128, 64, 3);
  rotate_erp<float>(c.input.view(), turned.view(), r);
  rotate_erp<float>(turned.view(), back.view(), Eigen::Matrix3d(r.transpose()));
  double worst = 0;
  for (std::size_t k = 0; k < back.pixels.size(); ++k)
    worst = std::max(worst, static_cast<double>(std::abs(back.pixels[k] - c.input.pixels[k])));
  CHECK(worst <= max_rotation_roundtrip_error);
  CHECK(worst > 0);
}

TEST_CASE("rotation degenerate input", "[spherical_image][rotation]") {
  image_buffer<float> a(32, 16, 3), b(32, 16, 3), grey(32, 16, 1), empty;
  Eigen::Matrix3d mirror = Eigen::Matrix3d::Identity();
  mirror(1, 1) = -1;
  CHECK_THROWS_AS(rotate_erp<float>(a.view(), b.view(), mirror), std::invalid_argument);
  CHECK_THROWS_AS(rotate_erp<float>(a.view(), b.view(), Eigen::Matrix3d(2 * Eigen::Matrix3d::Identity())),
                  std::invalid_argument);
  CHECK_THROWS_AS(rotate_erp<float>(a.view(), grey.view(), 0, 0, 0), std::invalid_argument);
  CHECK_THROWS_AS(rotate_erp<float>(empty.view(), b.view(), 0, 0, 0), std::invalid_argument);
  CHECK_THROWS_AS(rotate_erp<float>(a.view(), b.view(), std::numeric_limits<double>::quiet_NaN(), 0, 0),
                  std::invalid_argument);
}
