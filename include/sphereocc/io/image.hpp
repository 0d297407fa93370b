// 8-bit images as the PNG and PPM readers return them and the writers take them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sphereocc/io/detail/bytes.hpp"
#include "sphereocc/io/error.hpp"

namespace sphereocc::io {

// Row-major interleaved 8-bit pixels: the sample of channel c at column x of
// row y (y = 0 the top row) is pixels[(y · width + x) · channels + c].
// Channels: 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA.
struct image {
  std::size_t width = 0;
  std::size_t height = 0;
  std::size_t channels = 0;
  std::vector<std::uint8_t> pixels;
};

// Caps on what an image file may make a reader allocate (our choice: the
// Spheriverse ERP images, 5188 × 1979 RGB, fit with room to spare).
struct image_limits {
  std::size_t max_dimension = 1 << 15;           // 32768 pixels of width or height
  std::size_t max_bytes = std::size_t{1} << 30;  // 1 GiB of pixels
};

namespace detail {

// Throws: io_error naming `file` when width or height is 0 or over the cap
// or width · height · channels exceeds limits.max_bytes.
inline void check_image_size(const std::string& file, std::uint64_t width, std::uint64_t height, std::uint64_t channels,
                             const image_limits& limits) {
  for (const auto& [value, what] : {std::pair{width, "width"}, std::pair{height, "height"}}) {
    if (value == 0) throw io_error(file, std::string(what) + " is 0");
    if (value > limits.max_dimension) {
      throw io_error(file, std::string(what) + " " + std::to_string(value) + " exceeds the limit of " +
                               std::to_string(limits.max_dimension) + " (image_limits::max_dimension)");
    }
  }
  const auto pixels = checked_mul(width, height);
  const auto bytes = pixels ? checked_mul(*pixels, channels) : std::nullopt;
  if (!bytes || *bytes > limits.max_bytes) {
    throw io_error(file, std::to_string(width) + " x " + std::to_string(height) + " x " + std::to_string(channels) +
                             " bytes exceed the limit of " + std::to_string(limits.max_bytes) +
                             " (image_limits::max_bytes)");
  }
}

// Throws: io_error naming `file` when `im` breaks image's invariant: a
// dimension is 0, channels is not 1 to 4, or pixels.size() is not
// width · height · channels.
inline void check_image(const std::string& file, const image& im) {
  const auto pixels = checked_mul(im.width, im.height);
  const auto bytes = pixels ? checked_mul(*pixels, im.channels) : std::nullopt;
  if (im.width == 0 || im.height == 0 || im.channels < 1 || im.channels > 4 || bytes != im.pixels.size()) {
    throw io_error(file, "image of " + std::to_string(im.width) + " x " + std::to_string(im.height) + " x " +
                             std::to_string(im.channels) + " cannot hold " + std::to_string(im.pixels.size()) +
                             " bytes");
  }
}

}  // namespace detail

}  // namespace sphereocc::io
