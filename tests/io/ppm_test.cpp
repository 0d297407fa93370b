#include <catch2/catch.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "io_test_support.hpp"
#include "sphereocc/io/ppm.hpp"
#include "support/python_oracle.hpp"

namespace io = sphereocc::io;
using sphereocc::test::require_io_error;
using sphereocc::test::to_bytes;

TEST_CASE("read_ppm reads what Pillow writes; write_ppm writes what Pillow reads") {
  const int seed = 2;
  INFO("oracle seed " << seed);
  sphereocc::test::scratch_dir dir;
  const auto oracle = sphereocc::test::run_oracle_into("io_image_oracle.py", seed, dir);
  const auto count = oracle.at("counts").as<std::int64_t>()[1];
  REQUIRE(count == 3);
  std::vector<io::image> images;
  for (std::int64_t k = 0; k < count; ++k) {
    const auto& expected = oracle.at("ppm_pixels_" + std::to_string(k));
    const std::string suffix = expected.shape[2] == 3 ? ".ppm" : ".pgm";
    INFO("ppm_" << k << suffix);
    images.push_back(io::read_ppm(dir / ("ppm_" + std::to_string(k) + suffix)));
    const auto& im = images.back();
    CHECK(im.height == static_cast<std::size_t>(expected.shape[0]));
    CHECK(im.width == static_cast<std::size_t>(expected.shape[1]));
    CHECK(im.channels == static_cast<std::size_t>(expected.shape[2]));
    CHECK(im.pixels == expected.as<std::uint8_t>());
    io::write_ppm(dir / ("ours_" + std::to_string(k) + suffix), im);
  }
  const auto check = sphereocc::test::run_python_oracle("tools/io_image_oracle.py", "--check " + dir.path().string());
  for (std::int64_t k = 0; k < count; ++k) {
    INFO("ours_" << k);
    CHECK(check.at("check_ours_" + std::to_string(k)).as<std::uint8_t>() == images[static_cast<std::size_t>(k)].pixels);
  }
}

TEST_CASE("parse_ppm accepts comments and any whitespace in the header") {
  const auto im = io::parse_ppm(to_bytes("P6 # a comment\n2\t# another\r\n1\n# last\n255\rabcdef"), "c.ppm");
  CHECK(im.width == 2);
  CHECK(im.height == 1);
  CHECK(im.channels == 3);
  CHECK(im.pixels == std::vector<std::uint8_t>{'a', 'b', 'c', 'd', 'e', 'f'});
  CHECK(io::parse_ppm(to_bytes("P5\n1 1\n255\n\n"), "g.pgm").pixels == std::vector<std::uint8_t>{'\n'});
}

TEST_CASE("parse_ppm rejects hostile and unsupported files with a clear error") {
  const std::vector<sphereocc::test::bad_input<io::image_limits>> cases{
      {"empty file", "", "not a binary PPM or PGM file"},
      {"ASCII PPM", "P3\n1 1\n255\n1 2 3\n", "not a binary PPM or PGM file"},
      {"PAM", "P7\nWIDTH 1\n", "not a binary PPM or PGM file"},
      {"no whitespace after the magic", "P61 1\n255\nabc", "no whitespace before the width"},
      {"truncated header", "P6\n3", "no whitespace before the height"},
      {"letters for the height", "P6\n3 x\n255\nabc", "malformed header: expected the height"},
      {"no whitespace after maxval", "P6\n1 1\n255", "no whitespace after maxval"},
      {"16-bit", "P6\n1 1\n65535\nabcdef", "maxval 65535 is not supported (only 255)"},
      {"maxval 15", "P6\n1 1\n15\nabc", "maxval 15 is not supported"},
      {"zero width", "P6\n0 1\n255\n", "width is 0"},
      {"oversized height", "P5\n1 40000\n255\n", "height 40000 exceeds the limit of 32768"},
      {"over the byte cap",
       "P6\n100 100\n255\n",
       "exceed the limit of 1000 (image_limits::max_bytes)",
       {1 << 15, 1000}},
      {"20-digit width", "P6\n12345678901234567890 1\n255\n", "width is too large"},
      {"data too short", "P6\n2 1\n255\nabcde", "pixel data is 5 bytes, shorter than the 6 bytes declared"},
      {"data too long", "P6\n2 1\n255\nabcdefg", "pixel data is 7 bytes, longer than the 6 bytes declared"},
      {"two images", "P5\n1 1\n255\naP5\n1 1\n255\nb", "longer than the 1 bytes declared"},
  };
  sphereocc::test::require_rejected(cases, "bad.ppm",
                                    [](const auto& c) { return io::parse_ppm(c.bytes, "bad.ppm", c.limits); });
}

TEST_CASE("write_ppm refuses images PPM cannot hold") {
  sphereocc::test::scratch_dir dir;
  const auto path = dir / "x.ppm";
  require_io_error(
      [&] {
        io::write_ppm(path, {1, 1, 4, {1, 2, 3, 4}});
      },
      path.string(), "4-channel images have no PPM");
  require_io_error([&] { io::write_ppm(path, {2, 1, 3, {1, 2, 3}}); }, path.string(), "cannot hold 3 bytes");
  CHECK_FALSE(std::filesystem::exists(path));
  require_io_error([&] { (void)io::read_ppm(path); }, path.string(), "cannot open");
}
