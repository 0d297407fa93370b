// How the pictures colour values, and the keys that explain it: class
// colours and their legend, a continuous colour map and its colour bar.
//
// Labels are those of the label volumes (taxonomy/semantic_hierarchy.hpp):
// 0 empty, 1..9 the unified classes in the paper's colours, 255 ignore.
// The colour map is a viridis-like ramp (dark violet → blue → green →
// yellow): nine anchors of our own table, linearly interpolated in sRGB.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sphereocc/taxonomy/semantic_hierarchy.hpp"
#include "sphereocc/viz/canvas.hpp"
#include "sphereocc/viz/font.hpp"

namespace sphereocc::viz {

// Returns: whether `label` is one the pictures know: 0, 1..9 or 255.
constexpr bool is_known_label(int label) {
  return label == empty_label || label == ignore_label || (label >= 1 && label <= num_unified_classes);
}

namespace detail {
inline void check_label(int label, const char* what) {
  if (!is_known_label(label))
    throw std::invalid_argument(std::string(what) + ": label " + std::to_string(label) +
                                " is not 0 (empty), 1..9 (a unified class) or 255 (ignore)");
}
}  // namespace detail

// Returns: the colour of a label: the paper's colour of unified class 1..9,
// colours::empty for 0, colours::ignore for 255.
// Throws std::invalid_argument for any other label.
inline rgb8 label_colour(int label) {
  detail::check_label(label, "viz::label_colour");
  if (label == empty_label) return colours::empty;
  if (label == ignore_label) return colours::ignore;
  return unified_class_by_id(label).colour;
}

// Returns: the legend's name of a label: the unified class's name (the
// paper's table), "empty" for 0, "ignore" for 255.
// Throws std::invalid_argument for any other label.
inline std::string_view label_name(int label) {
  detail::check_label(label, "viz::label_name");
  if (label == empty_label) return "empty";
  if (label == ignore_label) return "ignore";
  return unified_class_by_id(label).name;
}

// Returns: c darkened by f: every channel times f, rounded; f is clamped
// into [0, 1] and NaN taken as 0 (black). The shading of depth and height.
inline rgb8 scale_colour(rgb8 c, double f) {
  f = std::isnan(f) ? 0.0 : std::clamp(f, 0.0, 1.0);
  const auto scale = [f](std::uint8_t v) { return static_cast<std::uint8_t>(std::lround(f * v)); };
  return {scale(c.r), scale(c.g), scale(c.b)};
}

// The nine unified classes, the legend's default.
inline constexpr std::array<int, 9> all_classes{1, 2, 3, 4, 5, 6, 7, 8, 9};

// Legend geometry at text scale s: one row per entry, rows legend_row·s
// apart; a 7s × 7s swatch (the capitals' height) at x = 0 and the name at
// x = 11s, both at the row's top.
inline constexpr std::int64_t legend_row = 11, legend_text_x = 11;

struct legend_entry {
  rgb8 colour;
  std::string_view name;
};

// Returns: the legend of `entries`, in the order given:
// (11s + the longest name's width) × ((11·n − 3)·s) pixels.
// Throws std::invalid_argument when entries is empty or scale is outside [1, 64].
inline canvas legend(std::span<const legend_entry> entries, std::int64_t scale = 1) {
  if (entries.empty()) throw std::invalid_argument("viz::legend: no entries to list");
  std::int64_t text_width = 0;
  for (const auto& e : entries) text_width = std::max(text_width, measure_text(e.name, scale).width);
  const auto n = static_cast<std::int64_t>(entries.size());
  canvas out(legend_text_x * scale + text_width, (legend_row * n - 3) * scale);
  for (std::int64_t r = 0; r < n; ++r) {
    const auto& e = entries[static_cast<std::size_t>(r)];
    out.fill_rect(0, r * legend_row * scale, cap_height * scale, cap_height * scale, e.colour);
    draw_text(out, legend_text_x * scale, r * legend_row * scale, e.name, colours::text, scale);
  }
  return out;
}

// Returns: the legend of labels (label_colour, label_name), in the order
// given (repeats are listed again).
// Throws std::invalid_argument when labels is empty, a label is unknown
// (see label_colour), or scale is outside [1, 64].
inline canvas class_legend(std::span<const int> labels, std::int64_t scale = 1) {
  if (labels.empty()) throw std::invalid_argument("viz::class_legend: no labels to list");
  std::vector<legend_entry> entries;
  for (const int l : labels) entries.push_back({label_colour(l), label_name(l)});
  return legend(entries, scale);
}

// Returns: the colour map at t: t clamped into [0, 1], 0 the darkest anchor,
// 1 the brightest; colours::no_data for NaN.
inline rgb8 colour_map(double t) {
  static constexpr std::array<rgb8, 9> anchors{{{68, 1, 84},
                                                {72, 40, 120},
                                                {62, 74, 137},
                                                {49, 104, 142},
                                                {38, 130, 142},
                                                {31, 158, 137},
                                                {53, 183, 121},
                                                {109, 205, 89},
                                                {253, 231, 37}}};
  if (std::isnan(t)) return colours::no_data;
  const double p = std::clamp(t, 0.0, 1.0) * (anchors.size() - 1);
  const auto i = std::min(static_cast<std::size_t>(p), anchors.size() - 2);
  const double f = p - static_cast<double>(i);
  const auto mix = [f](std::uint8_t a, std::uint8_t b) {
    return static_cast<std::uint8_t>(std::lround(a + f * (b - a)));
  };
  const rgb8 a = anchors[i], b = anchors[i + 1];
  return {mix(a.r, b.r), mix(a.g, b.g), mix(a.b, b.b)};
}

// Returns: a value as the pictures print it: printf's %.3g, "nan", "inf",
// "-inf".
inline std::string format_value(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}

// The colour bar's bar width, pixels.
inline constexpr std::int64_t colour_bar_width = 12;

// Returns: a vertical colour bar `height` pixels high: the bar (12 pixels
// wide) with row r coloured colour_map(1 − (r + 0.5) / height), so max is at
// the top, and the labels format_value(max) at the top and
// format_value(min) at the bottom, 4 pixels to its right. Non-finite or
// reversed limits are printed as they are (the bar does not depend on them).
// Throws std::invalid_argument when height < 8·scale (no room for a label)
// or scale is outside [1, 64].
inline canvas colour_bar(std::int64_t height, double min, double max, std::int64_t scale = 1) {
  detail::check_scale(scale, "viz::colour_bar");
  if (height < glyph_height * scale)
    throw std::invalid_argument("viz::colour_bar: height " + std::to_string(height) + " is below one text line");
  const std::string top = format_value(max), bottom = format_value(min);
  const std::int64_t text = std::max(measure_text(top, scale).width, measure_text(bottom, scale).width);
  canvas out(colour_bar_width + 4 + text, height);
  for (std::int64_t r = 0; r < height; ++r)
    out.fill_rect(0, r, colour_bar_width, 1,
                  colour_map(1 - (static_cast<double>(r) + 0.5) / static_cast<double>(height)));
  draw_text(out, colour_bar_width + 4, 0, top, colours::text, scale);
  draw_text(out, colour_bar_width + 4, height - glyph_height * scale, bottom, colours::text, scale);
  return out;
}

}  // namespace sphereocc::viz
