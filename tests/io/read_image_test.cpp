// io::read_image picks the reader by extension; io::rgb_samples drops alpha.
#include <catch2/catch.hpp>

#include <cstdint>
#include <random>

#include "io_test_support.hpp"
#include "sphereocc/io/read_image.hpp"

using namespace sphereocc;

namespace {

io::image random_image(std::size_t w, std::size_t h, std::size_t channels, std::uint32_t seed) {
  std::mt19937 rng(seed);
  io::image im{w, h, channels, std::vector<std::uint8_t>(w * h * channels)};
  for (auto& v : im.pixels) v = static_cast<std::uint8_t>(rng());
  return im;
}

}  // namespace

TEST_CASE("read_image reads PNG and PPM by extension, in any case", "[io][image]") {
  test::scratch_dir dir;
  const io::image im = random_image(7, 5, 3, 11);
  io::write_png(dir.path() / "a.png", im);
  io::write_ppm(dir.path() / "b.PPM", im);
  for (const char* name : {"a.png", "b.PPM"}) {
    const io::image back = io::read_image(dir.path() / name);
    CHECK(back.width == 7);
    CHECK(back.height == 5);
    CHECK(back.pixels == im.pixels);
  }
  test::require_io_error([&] { (void)io::read_image(dir.path() / "c.jpg"); }, (dir.path() / "c.jpg").string(),
                         "not a .png or .ppm file");
  test::require_io_error([&] { (void)io::read_image(dir.path() / "missing.png"); },
                         (dir.path() / "missing.png").string(), "");
}

TEST_CASE("rgb_samples keeps RGB, drops alpha and refuses grey", "[io][image]") {
  const io::image rgba = random_image(4, 3, 4, 5);
  const auto rgb = io::rgb_samples(rgba, "x.png");
  REQUIRE(rgb.size() == 4 * 3 * 3);
  for (std::size_t p = 0; p < 12; ++p)
    for (std::size_t c = 0; c < 3; ++c) CHECK(rgb[p * 3 + c] == rgba.pixels[p * 4 + c]);
  const io::image three = random_image(2, 2, 3, 6);
  CHECK(io::rgb_samples(three, "y.png") == three.pixels);
  test::require_io_error([&] { (void)io::rgb_samples(random_image(2, 2, 1, 7), "grey.png"); }, "grey.png",
                         "has 1 channels");
  CHECK(io::rgb_samples(io::image{0, 0, 3, {}}, "empty.png").empty());
}
