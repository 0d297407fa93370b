// Views of interleaved images of any sample type and channel count: what the
// 360° operations read and write.
//
// Layout: that of io::image (io/image.hpp), row-major interleaved, the sample
// of channel c at column x of row y (y = 0 the top row) at
// data[(y · width + x) · channels + c]. Pixel (row y, column x) covers the
// continuous coordinates [x, x + 1) × [y, y + 1) and has its centre at
// (x + 0.5, y + 0.5), as the ERP camera of geometry/erp.hpp.
// A view may be a window of a larger image: row_stride samples from one row to
// the next (0 means packed rows, width · channels).
// Samples: std::uint8_t (0 to 255), std::uint16_t, float or double; any
// channel count ≥ 1.
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "sphereocc/io/image.hpp"

namespace sphereocc {

// A sample type the 360° operations read and write.
template <class T>
concept pixel_sample =
    std::same_as<std::remove_const_t<T>, std::uint8_t> || std::same_as<std::remove_const_t<T>, std::uint16_t> ||
    std::floating_point<std::remove_const_t<T>>;

// A non-owning view of width × height pixels of `channels` samples each.
template <pixel_sample T>
struct image_view {
  T* data = nullptr;
  std::size_t width = 0;
  std::size_t height = 0;
  std::size_t channels = 0;
  std::size_t row_stride = 0;

  bool empty() const { return width == 0 || height == 0; }
  std::size_t stride() const { return row_stride ? row_stride : width * channels; }
  T* pixel(std::size_t row, std::size_t column) const { return data + row * stride() + column * channels; }

  // Returns: the w × h window whose top-left pixel is (row, column).
  // Precondition: the window lies inside the view.
  image_view window(std::size_t row, std::size_t column, std::size_t w, std::size_t h) const {
    return {pixel(row, column), w, h, channels, stride()};
  }

  operator image_view<const T>() const
    requires(!std::is_const_v<T>)
  {
    return {data, width, height, channels, row_stride};
  }
};

// An image that owns its samples, of the layout above.
template <pixel_sample T>
struct image_buffer {
  std::size_t width = 0;
  std::size_t height = 0;
  std::size_t channels = 0;
  std::vector<T> pixels;

  image_buffer() = default;
  image_buffer(std::size_t w, std::size_t h, std::size_t c) : width(w), height(h), channels(c), pixels(w * h * c) {}

  image_view<T> view() { return {pixels.data(), width, height, channels}; }
  image_view<const T> view() const { return {pixels.data(), width, height, channels}; }
};

// Returns: a view of an 8-bit io::image.
inline image_view<std::uint8_t> view(io::image& im) { return {im.pixels.data(), im.width, im.height, im.channels}; }
inline image_view<const std::uint8_t> view(const io::image& im) {
  return {im.pixels.data(), im.width, im.height, im.channels};
}

// Returns: an io::image of w × h × c zero samples.
inline io::image make_image(std::size_t w, std::size_t h, std::size_t c) {
  return {w, h, c, std::vector<std::uint8_t>(w * h * c)};
}

namespace detail {
// Throws std::invalid_argument naming `what` when `v` has no pixels, no
// channels or no data.
template <class T>
void check_view(const image_view<T>& v, const char* what) {
  if (v.empty() || v.channels == 0 || v.data == nullptr)
    throw std::invalid_argument(std::string(what) + ": image of " + std::to_string(v.width) + " x " +
                                std::to_string(v.height) + " x " + std::to_string(v.channels) + " has no samples");
}

// Throws std::invalid_argument when a and b differ in channel count.
template <class A, class B>
void check_channels(const image_view<A>& a, const image_view<B>& b, const char* what) {
  if (a.channels != b.channels)
    throw std::invalid_argument(std::string(what) + ": input has " + std::to_string(a.channels) + " channels, output " +
                                std::to_string(b.channels));
}
}  // namespace detail

}  // namespace sphereocc
