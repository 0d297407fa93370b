// Text on a canvas with the built-in 5 × 8 bitmap font (viz/detail/font_data.hpp).
//
// Metrics at scale s (every font pixel an s × s block): a glyph is 5s wide
// and 8s high (7s above and including the baseline, 1s of descender) and
// advances 6s; a string of n characters is a box of (6n − 1)s × 8s, its
// top-left pixel at the (x, y) given to draw_text.
// One line only: every byte outside printable ASCII (32..126), including
// '\n' and the bytes of UTF-8 sequences, is drawn as '?'.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "sphereocc/viz/canvas.hpp"
#include "sphereocc/viz/detail/font_data.hpp"

namespace sphereocc::viz {

inline constexpr std::int64_t glyph_width = 5, glyph_height = 8, glyph_advance = 6;
// The height of capitals and digits (rows above and including the baseline).
inline constexpr std::int64_t cap_height = 7;

struct text_size {
  std::int64_t width, height;
  friend constexpr bool operator==(const text_size&, const text_size&) = default;
};

namespace detail {
inline void check_scale(std::int64_t scale, const char* what) {
  if (scale < 1 || scale > 64)
    throw std::invalid_argument(std::string(what) + ": text scale " + std::to_string(scale) + " is not in [1, 64]");
}
}  // namespace detail

// Returns: the box text covers at `scale`: (6n − 1)·scale × 8·scale, and
// 0 × 8·scale for empty text.
// Throws std::invalid_argument unless 1 ≤ scale ≤ 64.
inline text_size measure_text(std::string_view text, std::int64_t scale = 1) {
  detail::check_scale(scale, "viz::measure_text");
  const auto n = static_cast<std::int64_t>(text.size());
  return {n == 0 ? 0 : (glyph_advance * n - 1) * scale, glyph_height * scale};
}

// Draws text with its box's top-left pixel at (x, y), ink only (the
// background shows between strokes), clipped to the canvas.
// Throws std::invalid_argument unless 1 ≤ scale ≤ 64.
inline void draw_text(canvas& c, std::int64_t x, std::int64_t y, std::string_view text, rgb8 colour = colours::text,
                      std::int64_t scale = 1) {
  detail::check_scale(scale, "viz::draw_text");
  for (const char ch : text) {
    const auto code = static_cast<unsigned char>(ch);
    const auto& rows = detail::font_rows[(code >= 32 && code <= 126 ? code : '?') - 32];
    for (std::int64_t r = 0; r < glyph_height; ++r)
      for (std::int64_t col = 0; col < glyph_width; ++col)
        if (rows[static_cast<std::size_t>(r)] >> (glyph_width - 1 - col) & 1)
          c.fill_rect(x + col * scale, y + r * scale, scale, scale, colour);
    x += glyph_advance * scale;
  }
}

// Returns: a canvas holding only text, `padding` pixels of background on
// every side: (measured width + 2·padding) × (8·scale + 2·padding), at
// least 1 pixel wide.
// Throws std::invalid_argument for a scale outside [1, 64] or padding < 0.
inline canvas text_canvas(std::string_view text, rgb8 colour = colours::text, std::int64_t scale = 1,
                          std::int64_t padding = 0, rgb8 background = colours::background) {
  if (padding < 0) throw std::invalid_argument("viz::text_canvas: negative padding " + std::to_string(padding));
  const text_size box = measure_text(text, scale);
  canvas out(std::max<std::int64_t>(box.width + 2 * padding, 1), box.height + 2 * padding, background);
  draw_text(out, padding, padding, text, colour, scale);
  return out;
}

// Returns: c with `title` centred above it, 4 pixels apart (vstack).
// Throws std::invalid_argument for a scale outside [1, 64].
inline canvas titled(const canvas& c, std::string_view title, std::int64_t scale = 1) {
  const canvas parts[] = {text_canvas(title, colours::text, scale), c};
  return vstack(parts, 4);
}

}  // namespace sphereocc::viz
