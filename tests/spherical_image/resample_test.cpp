#include "sphereocc/spherical_image/resample.hpp"

#include <cmath>
#include <cstdint>
#include <string>

#include <catch2/catch.hpp>

#include "spherical_image/support.hpp"

using namespace sphereocc;
using sphereocc::test::check_agrees;
using sphereocc::test::reference;

namespace {
const std::string full = "in_min=-1.5707963267948966 in_max=1.5707963267948966 ";
const std::string net_out = "out_min=-0.815 out_max=1.5707963267948966 ";
}  // namespace

TEST_CASE("resample_erp agrees with the numpy reference", "[spherical_image][resample]") {
  auto run = [&]<class T>(T, const std::string& args, erp_range in_range, erp_range out_range, std::size_t ow,
                          std::size_t oh, image_interpolation mode) {
    const auto c = reference<T>("resample " + args);
    image_buffer<T> out(ow, oh, c.input.channels);
    resample_erp<T>(c.input.view(), in_range, out.view(), out_range, mode);
    check_agrees(out, c);
  };
  const auto sphere = erp_range::full_sphere(), net = erp_range::spheriverse();
  SECTION("full sphere to the network camera, area filter, 8-bit RGB") {
    run(std::uint8_t{}, "w=320 h=160 c=3 ow=156 oh=32 mode=bilinear seed=31 " + full + net_out, sphere, net, 156, 32,
        image_interpolation::bilinear);
  }
  SECTION("full sphere to the network camera, nearest, float") {
    run(float{}, "w=320 h=160 c=2 ow=156 oh=32 mode=nearest seed=32 " + full + net_out, sphere, net, 156, 32,
        image_interpolation::nearest);
  }
  SECTION("network camera up to the full sphere, bicubic, float") {
    run(float{},
        "w=64 h=32 c=3 ow=160 oh=96 mode=bicubic seed=33 in_min=-0.815 in_max=1.5707963267948966 "
        "out_min=-1.5707963267948966 out_max=1.5707963267948966",
        net, sphere, 160, 96, image_interpolation::bicubic);
  }
  SECTION("full sphere to the network camera, area filter, 8-bit RGBA") {
    run(std::uint8_t{}, "w=330 h=170 c=4 ow=150 oh=40 mode=bilinear seed=35 " + full + net_out, sphere, net, 150, 40,
        image_interpolation::bilinear);
  }
  SECTION("full sphere to the network camera, area filter, float of 5 channels") {
    run(float{}, "w=250 h=130 c=5 ow=101 oh=28 mode=bicubic seed=36 " + full + net_out, sphere, net, 101, 28,
        image_interpolation::bicubic);
  }
  SECTION("downsampling one axis, upsampling the other, 8-bit grey") {
    run(std::uint8_t{}, "w=96 h=48 c=1 ow=40 oh=100 mode=bilinear seed=34 " + full + net_out, sphere, net, 40, 100,
        image_interpolation::bilinear);
  }
}

TEST_CASE("the area filter keeps a constant image constant", "[spherical_image][resample]") {
  image_buffer<float> in(577, 289, 3), out(250, 51, 3);
  in.pixels.assign(in.pixels.size(), 0.75f);
  resample_erp<float>(in.view(), erp_range::full_sphere(), out.view(), erp_range::spheriverse());
  for (float v : out.pixels) REQUIRE(std::abs(v - 0.75f) < 1e-6f);
}

TEST_CASE("resample degenerate input", "[spherical_image][resample]") {
  image_buffer<float> a(32, 16, 3), b(16, 8, 3), empty;
  CHECK_THROWS_AS(resample_erp<float>(a.view(), {0.5, 0.1}, b.view(), {}), std::invalid_argument);
  CHECK_THROWS_AS(resample_erp<float>(empty.view(), {}, b.view(), {}), std::invalid_argument);
  // Output rows outside the input's range are zeros.
  a.pixels.assign(a.pixels.size(), 1.0f);
  resample_erp<float>(a.view(), erp_range::spheriverse(), b.view(), erp_range::full_sphere());
  CHECK(b.view().pixel(0, 0)[0] == 1.0f);
  CHECK(b.view().pixel(7, 0)[0] == 0.0f);
}
