#include <catch2/catch.hpp>

#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "io_test_support.hpp"
#include "sphereocc/io/png.hpp"
#include "support/python_oracle.hpp"

namespace io = sphereocc::io;
using sphereocc::test::require_io_error;
using sphereocc::test::to_bytes;

namespace {

void check_pixels(const io::image& im, const sphereocc::test::oracle_array& expected) {
  REQUIRE(expected.shape.size() == 3);
  CHECK(im.height == static_cast<std::size_t>(expected.shape[0]));
  CHECK(im.width == static_cast<std::size_t>(expected.shape[1]));
  CHECK(im.channels == static_cast<std::size_t>(expected.shape[2]));
  CHECK(im.pixels == expected.as<std::uint8_t>());
}

void put_be32(std::string& s, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) s += static_cast<char>((v >> shift) & 0xff);
}

// A chunk with its length and CRC, built here with zlib's crc32 directly.
std::string chunk(const std::string& type, const std::string& data) {
  std::string out;
  put_be32(out, static_cast<std::uint32_t>(data.size()));
  const std::string body = type + data;
  out += body;
  put_be32(out, static_cast<std::uint32_t>(
                    crc32(0, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()))));
  return out;
}

std::string ihdr(std::uint32_t width, std::uint32_t height, int depth = 8, int colour = 2, int compression = 0,
                 int filter = 0, int interlace = 0) {
  std::string data;
  put_be32(data, width);
  put_be32(data, height);
  for (const int b : {depth, colour, compression, filter, interlace}) data += static_cast<char>(b);
  return chunk("IHDR", data);
}

std::string zlib_compress(const std::string& raw) {
  std::string out(compressBound(raw.size()), '\0');
  uLongf size = out.size();
  REQUIRE(compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(raw.data()), raw.size(),
                    6) == Z_OK);
  out.resize(size);
  return out;
}

const std::string signature = "\x89PNG\r\n\x1a\n";

// Unfiltered rows (filter byte 0) of a 4 × 3 RGB image, pixel value = index.
std::string raw_rows(std::size_t rows = 3, int filter = 0) {
  std::string raw;
  for (std::size_t y = 0; y < rows; ++y) {
    raw += static_cast<char>(filter);
    for (int i = 0; i < 12; ++i) raw += static_cast<char>(y * 12 + static_cast<std::size_t>(i));
  }
  return raw;
}

std::string png_of(const std::string& chunks) { return signature + chunks; }

}  // namespace

TEST_CASE("read_png reads what Pillow writes; write_png writes what Pillow reads") {
  const int seed = 1;
  INFO("oracle seed " << seed);
  sphereocc::test::scratch_dir dir;
  const auto oracle = sphereocc::test::run_oracle_into("io_image_oracle.py", seed, dir);
  const auto count = oracle.at("counts").as<std::int64_t>()[0];
  REQUIRE(count >= 28);
  std::vector<io::image> images;
  for (std::int64_t k = 0; k < count; ++k) {
    INFO("png_" << k);
    images.push_back(io::read_png(dir / ("png_" + std::to_string(k) + ".png")));
    check_pixels(images.back(), oracle.at("png_pixels_" + std::to_string(k)));
    io::write_png(dir / ("ours_" + std::to_string(k) + ".png"), images.back());
    // Our own reader agrees with our writer, too.
    CHECK(io::read_png(dir / ("ours_" + std::to_string(k) + ".png")).pixels == images.back().pixels);
  }
  const auto check = sphereocc::test::run_python_oracle("tools/io_image_oracle.py", "--check " + dir.path().string());
  for (std::int64_t k = 0; k < count; ++k) {
    INFO("ours_" << k);
    check_pixels(images[static_cast<std::size_t>(k)], check.at("check_ours_" + std::to_string(k)));
  }
}

TEST_CASE("parse_png accepts ancillary chunks, empty IDATs, split IDATs and a PLTE in RGB") {
  const std::string data = zlib_compress(raw_rows());
  const auto png = png_of(ihdr(4, 3) + chunk("gAMA", std::string(4, '\1')) + chunk("PLTE", std::string(6, '\0')) +
                          chunk("IDAT", "") + chunk("IDAT", data.substr(0, 5)) + chunk("IDAT", data.substr(5)) +
                          chunk("tEXt", "k\0v") + chunk("IEND", ""));
  const auto im = io::parse_png(to_bytes(png), "ok.png");
  CHECK(im.width == 4);
  CHECK(im.height == 3);
  CHECK(im.channels == 3);
  for (std::size_t i = 0; i < im.pixels.size(); ++i) CHECK(im.pixels[i] == i);
}

TEST_CASE("parse_png rejects hostile and unsupported files with a clear error") {
  const std::string idat = chunk("IDAT", zlib_compress(raw_rows()));
  const std::string iend = chunk("IEND", "");
  const std::string good = png_of(ihdr(4, 3) + idat + iend);
  REQUIRE_NOTHROW(io::parse_png(to_bytes(good), "good.png"));
  std::string bad_crc = good;
  bad_crc[8 + 8 + 3] ^= 1;  // a byte of IHDR's width
  std::string huge_length = good;
  huge_length[33] = '\x80';  // IDAT's length field: 2^31 + ...

  const std::vector<sphereocc::test::bad_input<io::image_limits>> cases{
      {"empty file", "", "bad signature: not a PNG file"},
      {"truncated signature", signature.substr(0, 5), "bad signature"},
      {"a JPEG", "\xff\xd8\xff\xe0", "bad signature"},
      {"signature only", signature, "no IEND chunk: the file is truncated"},
      {"first chunk not IHDR", png_of(idat + iend), "first chunk is 'IDAT', not IHDR"},
      {"IHDR too short", png_of(chunk("IHDR", std::string(12, '\0')) + idat + iend), "IHDR chunk of 12 bytes, not 13"},
      {"16-bit", png_of(ihdr(4, 3, 16) + idat + iend), "bit depth 16 is not supported (only 8)"},
      {"4-bit grey", png_of(ihdr(4, 3, 4, 0) + idat + iend), "bit depth 4 is not supported"},
      {"palette", png_of(ihdr(4, 3, 8, 3) + idat + iend), "palette images (colour type 3) are not supported"},
      {"colour type 5", png_of(ihdr(4, 3, 8, 5) + idat + iend), "invalid colour type 5"},
      {"interlaced", png_of(ihdr(4, 3, 8, 2, 0, 0, 1) + idat + iend), "interlaced (Adam7) images are not supported"},
      {"interlace method 2", png_of(ihdr(4, 3, 8, 2, 0, 0, 2) + idat + iend), "unknown interlace method 2"},
      {"compression method 1", png_of(ihdr(4, 3, 8, 2, 1) + idat + iend), "unknown compression method 1"},
      {"filter method 1", png_of(ihdr(4, 3, 8, 2, 0, 1) + idat + iend), "unknown filter method 1"},
      {"zero width", png_of(ihdr(0, 3) + idat + iend), "width is 0"},
      {"oversized width", png_of(ihdr(40000, 3) + idat + iend), "width 40000 exceeds the limit of 32768"},
      {"oversized height", png_of(ihdr(4, 0x7fffffff) + idat + iend), "height 2147483647 exceeds the limit"},
      {"over the byte cap",
       png_of(ihdr(100, 100) + idat + iend),
       "exceed the limit of 1000 (image_limits::max_bytes)",
       {1 << 15, 1000}},
      {"bad CRC", bad_crc, "bad CRC in chunk 'IHDR' at offset 8"},
      {"truncated chunk", good.substr(0, good.size() - 20), "chunk 'IDAT' at offset 33 is truncated"},
      {"truncated chunk header", good.substr(0, 33 + 6), "chunk at offset 33 is truncated"},
      {"chunk length over 2^31 - 1", huge_length, "declares a length over 2^31 - 1"},
      {"invalid chunk type", png_of(ihdr(4, 3) + chunk("ID1T", "") + idat + iend), "invalid chunk type at offset 33"},
      {"unknown critical chunk", png_of(ihdr(4, 3) + chunk("ABCD", "") + idat + iend), "unknown critical chunk 'ABCD'"},
      {"second IHDR", png_of(ihdr(4, 3) + ihdr(4, 3) + idat + iend), "second IHDR chunk"},
      {"IDATs not consecutive", png_of(ihdr(4, 3) + idat + chunk("tEXt", "a") + idat + iend),
       "IDAT chunks are not consecutive"},
      {"no IDAT", png_of(ihdr(4, 3) + iend), "no IDAT chunk"},
      {"no IEND", png_of(ihdr(4, 3) + idat), "no IEND chunk: the file is truncated"},
      {"IEND not empty", png_of(ihdr(4, 3) + idat + chunk("IEND", "x")), "IEND chunk is not empty"},
      {"bytes after IEND", good + "junk", "4 bytes after the IEND chunk"},
      {"PLTE in grey", png_of(ihdr(4, 3, 8, 0) + chunk("PLTE", "abc") + idat + iend), "PLTE chunk in a grey image"},
      {"PLTE after IDAT", png_of(ihdr(4, 3) + idat + chunk("PLTE", "abc") + iend), "PLTE chunk after IDAT"},
      {"rows missing", png_of(ihdr(4, 3) + chunk("IDAT", zlib_compress(raw_rows(2))) + iend),
       "image data: inflates to 26 bytes, not 39"},
      {"image data cut short", png_of(ihdr(4, 3) + chunk("IDAT", zlib_compress(raw_rows()).substr(0, 10)) + iend),
       "image data: deflate stream ends early"},
      {"rows in excess", png_of(ihdr(4, 3) + chunk("IDAT", zlib_compress(raw_rows(4))) + iend),
       "image data: inflates to more than 39 bytes"},
      {"not a zlib stream", png_of(ihdr(4, 3) + chunk("IDAT", "\x12\x34\x56\x78") + iend),
       "image data: malformed deflate stream"},
      {"bad Adler-32",
       png_of(ihdr(4, 3) +
              chunk("IDAT",
                    [] {
                      auto z = zlib_compress(raw_rows());
                      z.back() ^= 1;
                      return z;
                    }()) +
              iend),
       "image data: malformed deflate stream (zlib: incorrect data check)"},
      {"bad filter type", png_of(ihdr(4, 3) + chunk("IDAT", zlib_compress(raw_rows(3, 5))) + iend),
       "bad filter type 5 in row 0"},
  };
  sphereocc::test::require_rejected(cases, "bad.png",
                                    [](const auto& c) { return io::parse_png(c.bytes, "bad.png", c.limits); });
}

TEST_CASE("every PNG filter type decodes as the specification says") {
  // One RGB row pair per filter type, filtered here by the specification's formulas.
  for (int type = 0; type <= 4; ++type) {
    INFO("filter " << type);
    const int width = 5, bpp = 3, stride = width * bpp;
    std::vector<int> up(stride), row(stride);
    for (int i = 0; i < stride; ++i) up[i] = (i * 37) % 256, row[i] = (i * 91 + 13) % 256;
    std::string raw(1, '\0');
    for (const int v : up) raw += static_cast<char>(v);
    raw += static_cast<char>(type);
    for (int i = 0; i < stride; ++i) {
      const int a = i >= bpp ? row[i - bpp] : 0, b = up[i], c = i >= bpp ? up[i - bpp] : 0;
      const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
      const int paeth = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      const int predicted[] = {0, a, b, (a + b) / 2, paeth};
      raw += static_cast<char>((row[i] - predicted[type]) & 0xff);
    }
    const auto im = io::parse_png(
        to_bytes(png_of(ihdr(width, 2) + chunk("IDAT", zlib_compress(raw)) + chunk("IEND", ""))), "f.png");
    for (int i = 0; i < stride; ++i) CHECK(im.pixels[static_cast<std::size_t>(stride + i)] == row[i]);
  }
}

TEST_CASE("write_png refuses an inconsistent image; read_png names the file") {
  sphereocc::test::scratch_dir dir;
  const auto path = dir / "x.png";
  require_io_error(
      [&] {
        io::write_png(path, {2, 2, 3, std::vector<std::uint8_t>(11)});
      },
      path.string(), "cannot hold 11 bytes");
  require_io_error(
      [&] {
        io::write_png(path, {2, 2, 5, std::vector<std::uint8_t>(20)});
      },
      path.string(), "cannot hold");
  require_io_error([&] { io::write_png(path, {0, 2, 1, {}}); }, path.string(), "cannot hold");
  CHECK_FALSE(std::filesystem::exists(path));
  require_io_error([&] { (void)io::read_png(path); }, path.string(), "cannot open");
}
