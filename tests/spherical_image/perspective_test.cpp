#include "sphereocc/spherical_image/perspective.hpp"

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
const perspective_camera cam{40, 24, 1.6, 1.1, 0.7, 0.3, -0.4};
const std::string view_args = "pw=40 ph=24 hfov=1.6 vfov=1.1 yaw=0.7 pitch=0.3 roll=-0.4 ";
}  // namespace

TEST_CASE("erp_to_perspective agrees with the numpy reference", "[spherical_image][perspective]") {
  auto run = [&]<class T>(T, const std::string& args, image_interpolation mode) {
    const auto c = reference<T>("e2p w=128 h=64 " + view_args + args);
    image_buffer<T> out(cam.width, cam.height, c.input.channels);
    erp_to_perspective<T>(c.input.view(), out.view(), cam, mode);
    check_agrees(out, c);
  };
  SECTION("8-bit RGBA bilinear") { run(std::uint8_t{}, "c=4 mode=bilinear seed=11", image_interpolation::bilinear); }
  SECTION("8-bit RGB nearest") { run(std::uint8_t{}, "c=3 mode=nearest seed=12", image_interpolation::nearest); }
  SECTION("float RGB bicubic") { run(float{}, "c=3 mode=bicubic seed=13", image_interpolation::bicubic); }
  SECTION("float grey bilinear") { run(float{}, "c=1 mode=bilinear seed=14", image_interpolation::bilinear); }
}

TEST_CASE("perspective_to_erp agrees with the numpy reference, mask included", "[spherical_image][perspective]") {
  auto run = [&]<class T>(T, const std::string& args, image_interpolation mode) {
    const auto c = reference<T>("p2e w=40 h=24 ow=128 oh=64 " + view_args + args);
    image_buffer<T> out(128, 64, c.input.channels);
    std::vector<std::uint8_t> covered(128 * 64);
    perspective_to_erp<T>(c.input.view(), cam, out.view(), covered, mode);
    check_agrees(out, c, 0.6);
    const auto expected = c.arrays.at("covered").template as<std::uint8_t>();
    std::size_t differ = 0, seen = 0;
    for (std::size_t p = 0; p < covered.size(); ++p) {
      seen += expected[p];
      if (c.comparable[p]) differ += covered[p] != expected[p];
    }
    CHECK(differ == 0);
    CHECK(seen > 200);  // the view covers a real part of the sphere
  };
  SECTION("8-bit RGB bilinear") { run(std::uint8_t{}, "c=3 mode=bilinear seed=15", image_interpolation::bilinear); }
  SECTION("float, 2 channels, bicubic") { run(float{}, "c=2 mode=bicubic seed=16", image_interpolation::bicubic); }
}

TEST_CASE("perspective pixels look along R (1, a, -b)", "[spherical_image][perspective]") {
  const auto rays = sphereocc::test::ray_image(512, 256);
  image_buffer<float> out(cam.width, cam.height, 3);
  erp_to_perspective<float>(rays.view(), out.view(), cam);
  // R and (a, b) from the stated convention, in double: forward at azimuth yaw
  // and elevation pitch, then roll about it.
  const Eigen::Matrix3d r = Eigen::AngleAxisd(cam.yaw, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(-cam.pitch, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(cam.roll, Eigen::Vector3d::UnitX()).toRotationMatrix();
  CHECK((r * Eigen::Vector3d::UnitX() -
         Eigen::Vector3d(std::cos(0.3) * std::cos(0.7), std::cos(0.3) * std::sin(0.7), std::sin(0.3)))
            .norm() < 1e-12);
  double worst = 0;
  for (std::size_t i = 0; i < cam.height; ++i)
    for (std::size_t j = 0; j < cam.width; ++j) {
      const double a = (2 * (j + 0.5) / cam.width - 1) * std::tan(cam.h_fov / 2);
      const double b = (2 * (i + 0.5) / cam.height - 1) * std::tan(cam.v_fov / 2);
      worst = std::max(worst, sphereocc::test::ray_angle(out, i, j, (r * Eigen::Vector3d(1, a, -b)).normalized()));
    }
  CHECK(worst <= sphereocc::test::max_ray_error_px * 2 * std::numbers::pi / 512);
}

TEST_CASE("perspective degenerate input", "[spherical_image][perspective]") {
  image_buffer<float> erp(64, 32, 3), out(16, 16, 3);
  perspective_camera v{16, 16};
  CHECK_NOTHROW(erp_to_perspective<float>(erp.view(), out.view(), v));
  auto bad = v;
  bad.h_fov = std::numbers::pi;
  CHECK_THROWS_AS(erp_to_perspective<float>(erp.view(), out.view(), bad), std::invalid_argument);
  bad = v;
  bad.yaw = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(erp_to_perspective<float>(erp.view(), out.view(), bad), std::invalid_argument);
  bad = v;
  bad.width = 17;
  CHECK_THROWS_AS(erp_to_perspective<float>(erp.view(), out.view(), bad), std::invalid_argument);
  std::vector<std::uint8_t> mask(5);
  CHECK_THROWS_AS(perspective_to_erp<float>(out.view(), v, erp.view(), mask), std::invalid_argument);
  CHECK_THROWS_AS(erp_to_perspective<float>(erp.view(), out.view(), v, image_interpolation::bilinear, {1.0, 0.5}),
                  std::invalid_argument);
  // A view of the whole panorama's bottom, from a camera that stops at
  // −0.815: rows below its range are zeros, rows inside are not.
  erp.pixels.assign(erp.pixels.size(), 1.0f);
  v.pitch = -0.8;
  erp_to_perspective<float>(erp.view(), out.view(), v, image_interpolation::bilinear, erp_range::spheriverse());
  CHECK(out.view().pixel(0, 8)[0] == 1.0f);
  CHECK(out.view().pixel(15, 8)[0] == 0.0f);
}
