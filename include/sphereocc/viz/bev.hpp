// Bird's-eye views of occupancy grids: each column's highest occupied
// voxel in the paper's colours, GT and prediction side by side.
//
// Input: dense labels [x][y][z] (z fastest, grid/voxel_grid.hpp's dense
// order), uint8: 0 empty, 1..9 the unified classes, 255 ignore.
// Column (i, j) shows the label of its highest voxel with a class (1..9);
// a column without one shows ignore (255) if it holds an ignored voxel and
// empty (0) otherwise.
// Image axes (LiDAR frame: x forward, y left, z up), s = pixels per voxel:
//   +x (forward) points up the image:   column i is rows [(X − 1 − i)·s, (X − i)·s)
//   +y (left) points to the image left: column j is pixel columns [(Y − 1 − j)·s, (Y − j)·s)
// so the view is from above with the ego heading up, and for a grid
// symmetric about the sensor the ego is at the image centre. The ego, the
// point (x, y) = (0, 0), is marked with a white cross when it lies in the grid.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/viz/canvas.hpp"
#include "sphereocc/viz/font.hpp"
#include "sphereocc/viz/palette.hpp"

namespace sphereocc::viz {

struct bev_options {
  std::int64_t scale = 2;     // pixels per voxel, ≥ 1
  bool height_shade = false;  // class colours × (0.55 + 0.45 · k / (Z − 1)), k the top voxel's height index
  bool mark_ego = true;
};

// The top view of a label volume: per column (i, j), at i·Y + j, the label
// shown and the height index k of the highest class voxel (−1 if none).
struct bev_columns {
  std::vector<std::uint8_t> label;
  std::vector<std::int64_t> height;
};

// Returns: the top-left pixel of voxel column (i, j) in a BEV of `grid` at
// `scale` pixels per voxel (see the header comment).
constexpr std::array<std::int64_t, 2> bev_pixel(const voxel_grid<>& grid, std::int64_t i, std::int64_t j,
                                                std::int64_t scale) {
  return {(grid.extent(1) - 1 - j) * scale, (grid.extent(0) - 1 - i) * scale};
}

namespace detail {
inline void check_labels(std::span<const std::uint8_t> labels, const voxel_grid<>& grid, const std::string& what) {
  if (static_cast<std::int64_t>(labels.size()) != grid.size())
    throw std::invalid_argument(what + ": " + std::to_string(labels.size()) + " labels for a grid of " +
                                std::to_string(grid.extent(0)) + " x " + std::to_string(grid.extent(1)) + " x " +
                                std::to_string(grid.extent(2)) + " = " + std::to_string(grid.size()) + " voxels");
  for (std::size_t v = 0; v < labels.size(); ++v)
    if (!is_known_label(labels[v]))
      throw std::invalid_argument(what + ": label " + std::to_string(labels[v]) + " at dense index " +
                                  std::to_string(v) + " is not 0..9 or 255");
}

inline void check_scale_and_size(const voxel_grid<>& grid, std::int64_t scale, const std::string& what) {
  if (scale < 1 || grid.extent(0) > max_canvas_dimension / scale || grid.extent(1) > max_canvas_dimension / scale)
    throw std::invalid_argument(what + ": scale " + std::to_string(scale) + " is below 1 or makes the image over " +
                                std::to_string(max_canvas_dimension) + " pixels");
}
}  // namespace detail

// Returns: the top view of dense labels over grid (see the header comment).
// Throws std::invalid_argument when labels.size() is not grid.size() or a
// label is not 0..9 or 255 (the message names its dense index).
inline bev_columns top_view(std::span<const std::uint8_t> labels, const voxel_grid<>& grid) {
  detail::check_labels(labels, grid, "viz::top_view");
  const std::int64_t columns = grid.extent(0) * grid.extent(1), z = grid.extent(2);
  bev_columns out{std::vector<std::uint8_t>(static_cast<std::size_t>(columns), empty_label),
                  std::vector<std::int64_t>(static_cast<std::size_t>(columns), -1)};
  for (std::int64_t c = 0; c < columns; ++c) {
    auto& shown = out.label[static_cast<std::size_t>(c)];
    for (std::int64_t k = z - 1; k >= 0; --k) {
      const std::uint8_t l = labels[static_cast<std::size_t>(c * z + k)];
      if (l != empty_label && l != ignore_label) {
        shown = l;
        out.height[static_cast<std::size_t>(c)] = k;
        break;
      }
      if (l == ignore_label) shown = ignore_label;
    }
  }
  return out;
}

namespace detail {
// Paints one colour per voxel column, then the ego cross.
template <class Colour>
canvas paint_columns(const voxel_grid<>& grid, const bev_options& options, Colour&& colour_of_column) {
  const std::int64_t x = grid.extent(0), y = grid.extent(1), s = options.scale;
  canvas out(y * s, x * s);
  for (std::int64_t i = 0; i < x; ++i)
    for (std::int64_t j = 0; j < y; ++j) {
      const auto p = bev_pixel(grid, i, j, s);
      out.fill_rect(p[0], p[1], s, s, colour_of_column(i * y + j));
    }
  const auto& r = grid.range();
  if (options.mark_ego && r.min[0] <= 0 && 0 < r.max[0] && r.min[1] <= 0 && 0 < r.max[1]) {
    // The ego's continuous image position (y_max / Δy · s, x_max / Δx · s).
    const auto cx = static_cast<std::int64_t>(std::floor(r.max[1] / grid.voxel_size()[1] * static_cast<double>(s)));
    const auto cy = static_cast<std::int64_t>(std::floor(r.max[0] / grid.voxel_size()[0] * static_cast<double>(s)));
    const std::int64_t arm = 2 + s;
    out.fill_rect(cx - arm, cy, 2 * arm + 1, 1, colours::unlabelled);
    out.fill_rect(cx, cy - arm, 1, 2 * arm + 1, colours::unlabelled);
  }
  return out;
}
}  // namespace detail

// Returns: the BEV of dense labels over grid: (Y·s) × (X·s) pixels, each
// voxel column an s × s block of its label's colour (label_colour; empty
// columns colours::empty), orientation as the header comment states.
// Throws std::invalid_argument as top_view, or when scale < 1 or the image
// would exceed max_canvas_dimension.
inline canvas bev(std::span<const std::uint8_t> labels, const voxel_grid<>& grid, const bev_options& options = {}) {
  detail::check_scale_and_size(grid, options.scale, "viz::bev");
  const bev_columns top = top_view(labels, grid);
  const double top_k = static_cast<double>(std::max<std::int64_t>(grid.extent(2) - 1, 1));
  return detail::paint_columns(grid, options, [&](std::int64_t c) {
    const rgb8 colour = label_colour(top.label[static_cast<std::size_t>(c)]);
    const std::int64_t k = top.height[static_cast<std::size_t>(c)];
    if (!options.height_shade || k < 0) return colour;
    return scale_colour(colour, 0.55 + 0.45 * static_cast<double>(k) / top_k);
  });
}

// The agreement of two top views, per column (GT first):
namespace agreement_colours {
inline constexpr rgb8 same{220, 220, 220};     // the same class on top
inline constexpr rgb8 other{229, 57, 53};      // both occupied, different classes on top
inline constexpr rgb8 missed{251, 192, 45};    // GT occupied, prediction empty
inline constexpr rgb8 spurious{30, 136, 229};  // GT empty, prediction occupied
// Both empty: colours::empty; GT ignore (not judged): colours::ignore.
inline constexpr std::array<legend_entry, 4> legend_entries{
    {{same, "same class"}, {other, "other class"}, {missed, "missed"}, {spurious, "spurious"}}};
}  // namespace agreement_colours

// Returns: the agreement panel of GT and prediction over grid, laid out as bev().
// A prediction's ignore (255) counts as empty.
// Throws std::invalid_argument as bev() for either volume.
inline canvas bev_agreement(std::span<const std::uint8_t> gt, std::span<const std::uint8_t> prediction,
                            const voxel_grid<>& grid, const bev_options& options = {}) {
  detail::check_scale_and_size(grid, options.scale, "viz::bev_agreement");
  const bev_columns g = top_view(gt, grid), p = top_view(prediction, grid);
  return detail::paint_columns(grid, options, [&](std::int64_t c) {
    const std::uint8_t a = g.label[static_cast<std::size_t>(c)], b = p.label[static_cast<std::size_t>(c)];
    const bool a_occupied = a != empty_label, b_occupied = b != empty_label && b != ignore_label;
    if (a == ignore_label) return colours::ignore;
    if (!a_occupied) return b_occupied ? agreement_colours::spurious : colours::empty;
    if (!b_occupied) return agreement_colours::missed;
    return a == b ? agreement_colours::same : agreement_colours::other;
  });
}

// One BEV of a figure: its labels and its title.
struct bev_panel {
  std::span<const std::uint8_t> labels;
  std::string_view title;
};

struct bev_figure_options {
  bev_options view = {};
  std::vector<int> legend{all_classes.begin(), all_classes.end()};  // labels listed; empty: no class legend
  bool agreement = false;  // append bev_agreement of panels 0 (GT) and 1 (prediction), with its legend
  std::int64_t text_scale = 1;
};

// Returns: the panels left to right, each titled, 12 pixels apart, then
// (when asked) the agreement panel, then one shared legend; below, a caption
// stating the axes, the ego mark and the voxel size; an 8-pixel border, the
// row and the caption at its left edge. Every panel is a bev() of its labels
// at options.view.
// Throws std::invalid_argument when panels is empty, agreement is asked
// without exactly two panels, or as bev() and class_legend().
inline canvas bev_figure(std::span<const bev_panel> panels, const voxel_grid<>& grid,
                         const bev_figure_options& options = {}) {
  if (panels.empty()) throw std::invalid_argument("viz::bev_figure: no panels");
  if (options.agreement && panels.size() != 2)
    throw std::invalid_argument("viz::bev_figure: the agreement panel needs exactly two panels (GT, prediction), got " +
                                std::to_string(panels.size()));
  const std::int64_t ts = options.text_scale;
  std::vector<canvas> row;
  for (const auto& p : panels) row.push_back(titled(bev(p.labels, grid, options.view), p.title, ts));
  if (options.agreement)
    row.push_back(titled(bev_agreement(panels[0].labels, panels[1].labels, grid, options.view), "agreement", ts));
  std::vector<canvas> keys;
  if (!options.legend.empty()) keys.push_back(class_legend(options.legend, ts));
  if (options.agreement) keys.push_back(legend(agreement_colours::legend_entries, ts));
  if (!keys.empty()) row.push_back(vstack(keys, 12 * ts, alignment::start));
  const auto& d = grid.voxel_size();
  const std::string voxel =
      d[0] == d[1] ? format_value(d[0]) + " m" : format_value(d[0]) + " x " + format_value(d[1]) + " m";
  const std::string caption =
      "up: +x (forward), left: +y; cross: ego; 1 voxel = " + voxel + " = " + std::to_string(options.view.scale) + " px";
  const canvas parts[] = {hstack(row, 12, alignment::start), text_canvas(caption, colours::text, ts)};
  return pad(vstack(parts, 8, alignment::start), 8);
}

}  // namespace sphereocc::viz
