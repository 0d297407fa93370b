// An RGB8 canvas to draw pictures on, and the layout of several canvases.
//
// Pixels: column x to the right, row y down, (0, 0) the top-left pixel;
// interleaved 8-bit R, G, B, row-major, as io::image with 3 channels.
// Coordinates of the drawing calls are signed: whatever falls outside the
// canvas is clipped, so callers need not clip first.
// Colours are 8-bit sRGB triples (rgb8 of taxonomy/colour.hpp); blending
// mixes the stored values linearly, with no gamma.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>

#include "sphereocc/io/image.hpp"
#include "sphereocc/io/png.hpp"
#include "sphereocc/taxonomy/colour.hpp"

namespace sphereocc::viz {

// The colours the pictures share (our choice: light text on a dark ground,
// so that the paper's class colours, mostly mid-tones, all stand out).
namespace colours {
inline constexpr rgb8 background{24, 24, 28};  // around and between panels
inline constexpr rgb8 empty{44, 44, 52};       // an empty BEV column
inline constexpr rgb8 ignore{104, 104, 104};   // label 255
inline constexpr rgb8 no_data{128, 128, 128};  // a map bin without data
inline constexpr rgb8 text{232, 232, 232};
inline constexpr rgb8 unlabelled{255, 255, 255};  // a LiDAR point of label 0
}  // namespace colours

// The largest width or height of a canvas: io::image_limits' default, so
// that every canvas can be written and read back as a PNG.
inline constexpr std::int64_t max_canvas_dimension = static_cast<std::int64_t>(io::image_limits{}.max_dimension);

class canvas {
 public:
  // A width × height canvas filled with `fill`.
  // Throws std::invalid_argument unless 1 ≤ width, height ≤ max_canvas_dimension.
  canvas(std::int64_t width, std::int64_t height, rgb8 fill = colours::background) {
    if (width < 1 || height < 1 || width > max_canvas_dimension || height > max_canvas_dimension)
      throw std::invalid_argument("viz::canvas: size " + std::to_string(width) + " x " + std::to_string(height) +
                                  " is not in [1, " + std::to_string(max_canvas_dimension) + "]");
    image_.width = static_cast<std::size_t>(width);
    image_.height = static_cast<std::size_t>(height);
    image_.channels = 3;
    image_.pixels.resize(image_.width * image_.height * 3);
    fill_rect(0, 0, width, height, fill);
  }

  // A canvas holding an image as io's readers return it: grey (+ alpha) is
  // replicated to R, G, B; alpha is dropped.
  // Throws std::invalid_argument when the image breaks io::image's invariant
  // (a zero dimension, channels outside 1..4, a pixel count that does not
  // match) or a dimension exceeds max_canvas_dimension.
  explicit canvas(const io::image& im) {
    try {
      io::detail::check_image("viz::canvas", im);
    } catch (const io::io_error& e) {
      throw std::invalid_argument(e.what());
    }
    *this = canvas(static_cast<std::int64_t>(im.width), static_cast<std::int64_t>(im.height));
    const std::size_t c = im.channels, n = im.width * im.height;
    if (c == 3) {
      image_.pixels = im.pixels;
      return;
    }
    for (std::size_t p = 0; p < n; ++p)
      for (std::size_t k = 0; k < 3; ++k) image_.pixels[3 * p + k] = im.pixels[c * p + (c >= 3 ? k : 0)];
  }

  std::int64_t width() const { return static_cast<std::int64_t>(image_.width); }
  std::int64_t height() const { return static_cast<std::int64_t>(image_.height); }
  bool contains(std::int64_t x, std::int64_t y) const { return x >= 0 && y >= 0 && x < width() && y < height(); }

  // Returns: the colour of pixel (x, y).
  // Throws std::out_of_range outside the canvas.
  rgb8 at(std::int64_t x, std::int64_t y) const {
    if (!contains(x, y))
      throw std::out_of_range("viz::canvas: pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                              ") is outside the " + std::to_string(width()) + " x " + std::to_string(height()) +
                              " canvas");
    const auto* p = &image_.pixels[offset(x, y)];
    return {p[0], p[1], p[2]};
  }

  // Sets pixel (x, y); nothing outside the canvas.
  void set(std::int64_t x, std::int64_t y, rgb8 c) {
    if (!contains(x, y)) return;
    auto* p = &image_.pixels[offset(x, y)];
    p[0] = c.r, p[1] = c.g, p[2] = c.b;
  }

  // Mixes c into pixel (x, y): round((1 − α) · old + α · c) per channel, α
  // clamped into [0, 1]; nothing for a NaN α or outside the canvas.
  void blend(std::int64_t x, std::int64_t y, rgb8 c, double alpha) {
    if (!contains(x, y) || std::isnan(alpha)) return;
    alpha = std::clamp(alpha, 0.0, 1.0);
    const rgb8 old = at(x, y);
    const auto mix = [&](std::uint8_t a, std::uint8_t b) {
      return static_cast<std::uint8_t>(std::lround((1 - alpha) * a + alpha * b));
    };
    set(x, y, {mix(old.r, c.r), mix(old.g, c.g), mix(old.b, c.b)});
  }

  // Fills the w × h rectangle with top-left pixel (x, y), clipped to the
  // canvas; nothing when w or h ≤ 0.
  void fill_rect(std::int64_t x, std::int64_t y, std::int64_t w, std::int64_t h, rgb8 c) {
    const std::int64_t x0 = std::max<std::int64_t>(x, 0), y0 = std::max<std::int64_t>(y, 0);
    const std::int64_t x1 = std::min(x + std::max<std::int64_t>(w, 0), width());
    const std::int64_t y1 = std::min(y + std::max<std::int64_t>(h, 0), height());
    for (std::int64_t yy = y0; yy < y1; ++yy)
      for (auto *p = &image_.pixels[offset(x0, yy)], *end = p + 3 * (x1 - x0); p != end; p += 3)
        p[0] = c.r, p[1] = c.g, p[2] = c.b;
  }

  // Copies `src` with its top-left pixel at (x, y), clipped to this canvas.
  void draw(const canvas& src, std::int64_t x, std::int64_t y) {
    const std::int64_t x0 = std::max<std::int64_t>(x, 0), x1 = std::min(x + src.width(), width());
    const std::int64_t y0 = std::max<std::int64_t>(y, 0), y1 = std::min(y + src.height(), height());
    if (x0 >= x1) return;
    for (std::int64_t yy = y0; yy < y1; ++yy)
      std::copy_n(&src.image_.pixels[src.offset(x0 - x, yy - y)], 3 * (x1 - x0), &image_.pixels[offset(x0, yy)]);
  }

  // The pixels as an RGB io::image, for io::write_png and io::encode_png.
  const io::image& image() const { return image_; }

 private:
  std::size_t offset(std::int64_t x, std::int64_t y) const {
    return (static_cast<std::size_t>(y) * image_.width + static_cast<std::size_t>(x)) * 3;
  }

  io::image image_;
};

enum class axis { horizontal, vertical };
// Where a part sits across the stacking direction: at the top or left edge, or centred.
enum class alignment { start, centre };

// Returns: the parts side by side (horizontal: left to right) or one above
// the other (vertical: top to bottom), `gap` pixels of background between
// neighbours and none around; across the stacking direction each part is at
// offset 0 (start) or floor((size − part size) / 2) (centre).
// Throws std::invalid_argument when parts is empty, gap < 0, or the result
// would exceed max_canvas_dimension.
inline canvas stack(std::span<const canvas> parts, axis direction, std::int64_t gap = 8,
                    alignment align = alignment::centre, rgb8 background = colours::background) {
  if (parts.empty()) throw std::invalid_argument("viz::stack: no canvases to stack");
  if (gap < 0) throw std::invalid_argument("viz::stack: negative gap " + std::to_string(gap));
  const bool across = direction == axis::horizontal;
  std::int64_t along = gap * static_cast<std::int64_t>(parts.size() - 1), thick = 0;
  for (const canvas& p : parts) {
    along += across ? p.width() : p.height();
    thick = std::max(thick, across ? p.height() : p.width());
  }
  if (along > max_canvas_dimension)
    throw std::invalid_argument("viz::stack: the stacked size " + std::to_string(along) + " exceeds " +
                                std::to_string(max_canvas_dimension));
  canvas out(across ? along : thick, across ? thick : along, background);
  std::int64_t at = 0;
  for (const canvas& p : parts) {
    const std::int64_t offset = align == alignment::start ? 0 : (thick - (across ? p.height() : p.width())) / 2;
    if (across) {
      out.draw(p, at, offset);
      at += p.width() + gap;
    } else {
      out.draw(p, offset, at);
      at += p.height() + gap;
    }
  }
  return out;
}

inline canvas hstack(std::span<const canvas> parts, std::int64_t gap = 8, alignment align = alignment::centre) {
  return stack(parts, axis::horizontal, gap, align);
}
inline canvas vstack(std::span<const canvas> parts, std::int64_t gap = 8, alignment align = alignment::centre) {
  return stack(parts, axis::vertical, gap, align);
}

// Returns: c with a border of `margin` pixels of `background` on every side.
// Throws std::invalid_argument when margin < 0 or the result is too large.
inline canvas pad(const canvas& c, std::int64_t margin, rgb8 background = colours::background) {
  if (margin < 0) throw std::invalid_argument("viz::pad: negative margin " + std::to_string(margin));
  canvas out(c.width() + 2 * margin, c.height() + 2 * margin, background);
  out.draw(c, margin, margin);
  return out;
}

// Writes c as an RGB PNG file with io's writer.
// Throws: io::io_error naming the file when it cannot be written.
inline void write_png(const std::filesystem::path& path, const canvas& c) { io::write_png(path, c.image()); }

}  // namespace sphereocc::viz
