// Binary Netpbm images: PPM (P6, RGB) and PGM (P5, grey), maxval 255.
//
// Format: the magic "P6" (or "P5"), whitespace, width, whitespace, height,
// whitespace, maxval, exactly one whitespace character, then width · height ·
// channels bytes, rows top to bottom. '#' starts a comment that runs to the
// end of its line, anywhere in the header before maxval.
// Rejected with an io_error naming the file: other magics (ASCII P3, P1-P4,
// PAM P7), maxval other than 255 (16-bit samples), a zero width or height or
// one over image_limits, a malformed header, and pixel data shorter or longer
// than the header declares (several images in one file are not supported).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "sphereocc/io/detail/bytes.hpp"
#include "sphereocc/io/error.hpp"
#include "sphereocc/io/file.hpp"
#include "sphereocc/io/image.hpp"

namespace sphereocc::io {

// Parses a whole binary PPM or PGM file held in memory; `name` names it in errors.
// Returns: a 3-channel (P6) or 1-channel (P5) image.
// Throws: io_error "<name>: <problem>" for everything the header comment lists.
inline image parse_ppm(std::span<const std::byte> bytes, const std::string& name, const image_limits& limits = {}) {
  const std::string_view text = detail::as_chars(bytes);
  const auto fail = [&](const std::string& problem) { throw io_error(name, problem); };
  if (text.size() < 2 || text[0] != 'P' || (text[1] != '6' && text[1] != '5')) {
    fail("not a binary PPM or PGM file (need magic P6 or P5)");
  }
  const std::size_t channels = text[1] == '6' ? 3 : 1;
  std::size_t at = 2;
  const auto is_space = [](char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
  };
  const auto number = [&](const char* what) {
    bool separated = false;
    while (at < text.size() && (is_space(text[at]) || text[at] == '#')) {
      if (text[at] == '#') {
        while (at < text.size() && text[at] != '\n') ++at;
      } else {
        ++at;
      }
      separated = true;
    }
    if (!separated) fail(std::string("no whitespace before the ") + what);
    const std::size_t start = at;
    std::uint64_t value = 0;
    while (at < text.size() && text[at] >= '0' && text[at] <= '9') {
      if (at - start == 19) fail(std::string(what) + " is too large");  // 19 digits always fit in 64 bits
      value = value * 10 + static_cast<std::uint64_t>(text[at++] - '0');
    }
    if (at == start) fail(std::string("malformed header: expected the ") + what);
    return value;
  };
  const auto width = number("width"), height = number("height"), maxval = number("maxval");
  if (at >= text.size() || !is_space(text[at])) fail("malformed header: no whitespace after maxval");
  ++at;
  if (maxval != 255) fail("maxval " + std::to_string(maxval) + " is not supported (only 255)");
  detail::check_image_size(name, width, height, channels, limits);
  const std::size_t size = width * height * channels;
  if (bytes.size() - at != size) {
    fail("pixel data is " + std::to_string(bytes.size() - at) + " bytes, " +
         (bytes.size() - at < size ? "shorter" : "longer") + " than the " + std::to_string(size) + " bytes declared");
  }
  image im{width, height, channels, {}};
  const auto pixels = bytes.subspan(at);
  im.pixels.resize(size);
  std::transform(pixels.begin(), pixels.end(), im.pixels.begin(),
                 [](std::byte b) { return static_cast<std::uint8_t>(b); });
  return im;
}

// Reads a binary PPM or PGM file (memory-mapped while it is parsed).
// Returns, Throws: as parse_ppm, with the path as the name; also io_error
// when the file cannot be opened or is not a regular file.
inline image read_ppm(const std::filesystem::path& path, const image_limits& limits = {}) {
  const mapped_file file(path);
  return parse_ppm(file.bytes(), path.string(), limits);
}

// Writes `im` as binary PPM (3 channels) or PGM (1 channel), maxval 255.
// Throws: io_error naming the file when `im` breaks image's invariant, has 2
// or 4 channels, or the file cannot be written.
inline void write_ppm(const std::filesystem::path& path, const image& im) {
  detail::check_image(path.string(), im);
  if (im.channels != 1 && im.channels != 3) {
    throw io_error(path.string(), std::to_string(im.channels) + "-channel images have no PPM or PGM form");
  }
  const std::string header = std::string(im.channels == 3 ? "P6" : "P5") + "\n" + std::to_string(im.width) + " " +
                             std::to_string(im.height) + "\n255\n";
  const std::array<std::span<const std::byte>, 2> pieces{std::as_bytes(std::span(header)),
                                                         std::as_bytes(std::span(im.pixels))};
  write_file(path, pieces);
}

}  // namespace sphereocc::io
