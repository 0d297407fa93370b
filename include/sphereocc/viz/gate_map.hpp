// The CSRR gate map (paper appendix, "Multi-scale CSRR response
// visualization"): a per-voxel volume averaged over height and binned by
// azimuth × horizontal range around the ego, drawn as a heat map.
//
// Input: a float volume over a voxel_grid in dense order [x][y][z] (z
// fastest) or query order [z][y][x] (x fastest; the model's
// "csrr_gate.<level>" output, [1][Z][Y][X][1]): the gate G_l = N_l ·
// upsample(A_l) of docs/spec.md §4 at level l's grid, or any other per-voxel
// response such as |F̄_l − F_l|.
// Binning (docs/spec.md §1 angles), column (i, j) with centre (x, y):
//   value  the mean of its finite voxels (NaN and ±Inf skipped, counted);
//          a column with none is left out
//   θ = atan2(y, x), bin a = floor((θ + π) / (2π) · A), θ = π taken as −π
//   ρ = hypot(x, y), bin r = floor(ρ / max_range · R); ρ ≥ max_range left out
//   bin (a, r) holds the mean of its columns' values; NaN when it has none.
// Layouts of the heat map, p = pixels per bin:
//   rectangular: A·p × R·p; bin a is pixel columns [a·p, (a + 1)·p), θ = −π
//     at the left edge and 0 (ego heading) at the centre, like the ERP image;
//     range grows upwards: bin r is rows [(R − 1 − r)·p, (R − r)·p).
//   polar: a disc of radius R·p pixels in a 2R·p square, oriented like
//     viz/bev.hpp (+x up, +y left, ego at the centre), as the paper's figure;
//     a pixel shows the bin of its centre; outside the disc is background.
// Colours: colour_map((v − min) / (max − min)), min and max over the
// non-empty bins unless given; 0.5 when max = min; empty bins colours::no_data.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/grid/volumes.hpp"
#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/viz/canvas.hpp"
#include "sphereocc/viz/font.hpp"
#include "sphereocc/viz/palette.hpp"

namespace sphereocc::viz {

namespace detail {
// The bins of the header comment; the heat map's polar layout uses the same ones.
inline std::int64_t azimuth_bin(double theta, std::int64_t bins) {
  const auto a = static_cast<std::int64_t>(
      std::floor((theta + std::numbers::pi) / (2 * std::numbers::pi) * static_cast<double>(bins)));
  return a >= bins ? 0 : a;  // θ = π is θ = −π
}
inline std::int64_t range_bin(double rho, double max_range, std::int64_t bins) {
  return static_cast<std::int64_t>(std::floor(rho / max_range * static_cast<double>(bins)));
}
}  // namespace detail

struct gate_binning {
  std::int64_t azimuth_bins = 72;  // 5° each
  std::int64_t range_bins = 40;
  // Metres, > 0; 0 picks the distance of the grid's farthest corner from the
  // z axis, so that every column falls in a bin.
  double max_range = 0;
  voxel_order order = voxel_order::dense;  // the gate volume's layout (grid/volumes.hpp)
};

struct gate_bins {
  std::int64_t azimuth_bins = 0, range_bins = 0;
  double max_range = 0;
  std::vector<double> mean = {};           // [range_bins][azimuth_bins]; NaN where columns is 0
  std::vector<std::int64_t> columns = {};  // columns averaged into each bin
  std::int64_t non_finite = 0;             // voxels skipped as NaN or ±Inf
  std::int64_t beyond = 0;                 // columns with a value and ρ ≥ max_range
};

// Returns: the binned, height-averaged gate (see the header comment).
// Throws std::invalid_argument when gate.size() is not grid.size(), a bin
// count is not in [1, 4096], or max_range is negative, NaN or ±Inf.
inline gate_bins bin_gate(std::span<const float> gate, const voxel_grid<>& grid, const gate_binning& binning = {}) {
  const std::string what = "viz::bin_gate: ";
  if (static_cast<std::int64_t>(gate.size()) != grid.size())
    throw std::invalid_argument(what + std::to_string(gate.size()) + " values for a grid of " +
                                std::to_string(grid.extent(0)) + " x " + std::to_string(grid.extent(1)) + " x " +
                                std::to_string(grid.extent(2)) + " = " + std::to_string(grid.size()) + " voxels");
  for (const std::int64_t n : {binning.azimuth_bins, binning.range_bins})
    if (n < 1 || n > 4096)
      throw std::invalid_argument(what + "bin count " + std::to_string(n) + " is not in [1, 4096]");
  if (!(std::isfinite(binning.max_range) && binning.max_range >= 0))
    throw std::invalid_argument(what + "max_range " + std::to_string(binning.max_range) + " is not finite and >= 0");

  const auto& r = grid.range();
  const double corner =
      std::hypot(std::max(std::abs(r.min[0]), std::abs(r.max[0])), std::max(std::abs(r.min[1]), std::abs(r.max[1])));
  gate_bins out{binning.azimuth_bins, binning.range_bins, binning.max_range > 0 ? binning.max_range : corner};
  const auto bins = static_cast<std::size_t>(out.azimuth_bins * out.range_bins);
  std::vector<double> sum(bins, 0.0);
  out.columns.assign(bins, 0);
  const std::int64_t z = grid.extent(2);
  for (std::int64_t i = 0; i < grid.extent(0); ++i)
    for (std::int64_t j = 0; j < grid.extent(1); ++j) {
      double column_sum = 0;
      std::int64_t finite = 0;
      for (std::int64_t k = 0; k < z; ++k) {
        const voxel_index v{i, j, k};
        const float g = gate[static_cast<std::size_t>(binning.order == voxel_order::dense ? grid.flat_index(v)
                                                                                          : grid.query_index(v))];
        if (std::isfinite(g)) {
          column_sum += g;
          ++finite;
        }
      }
      out.non_finite += z - finite;
      if (finite == 0) continue;
      const auto centre = grid.voxel_centre({i, j, 0});
      const double rho = std::hypot(centre[0], centre[1]);
      const std::int64_t rb = detail::range_bin(rho, out.max_range, out.range_bins);
      if (rb >= out.range_bins) {
        ++out.beyond;
        continue;
      }
      const std::int64_t ab = detail::azimuth_bin(std::atan2(centre[1], centre[0]), out.azimuth_bins);
      const auto b = static_cast<std::size_t>(rb * out.azimuth_bins + ab);
      sum[b] += column_sum / static_cast<double>(finite);
      ++out.columns[b];
    }
  out.mean.resize(bins);
  for (std::size_t b = 0; b < bins; ++b)
    out.mean[b] =
        out.columns[b] > 0 ? sum[b] / static_cast<double>(out.columns[b]) : std::numeric_limits<double>::quiet_NaN();
  return out;
}

enum class gate_layout { rectangular, polar };

struct gate_map_options {
  gate_layout layout = gate_layout::rectangular;
  std::int64_t bin_pixels = 6;  // p, ≥ 1
  // The colour scale's ends; nullopt: the smallest and largest bin means.
  std::optional<double> min = std::nullopt, max = std::nullopt;
  std::string title = "CSRR gate, mean over height";
  std::int64_t text_scale = 1;
};

// Returns: the colour scale's ends for these bins and options: options.min
// and options.max where given, else the extremes of the non-empty bins;
// both NaN when every bin is empty and no end is given.
inline std::pair<double, double> gate_scale(const gate_bins& bins, const gate_map_options& options = {}) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const double v : bins.mean)
    if (!std::isnan(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (std::isinf(lo)) lo = hi = std::numeric_limits<double>::quiet_NaN();
  return {options.min.value_or(lo), options.max.value_or(hi)};
}

namespace detail {
inline void check_bins(const gate_bins& bins, const gate_map_options& options, const std::string& what) {
  const auto n = static_cast<std::size_t>(std::max<std::int64_t>(bins.azimuth_bins, 0) *
                                          std::max<std::int64_t>(bins.range_bins, 0));
  if (bins.azimuth_bins < 1 || bins.range_bins < 1 || bins.mean.size() != n || !(bins.max_range > 0))
    throw std::invalid_argument(what + ": the bins are malformed (" + std::to_string(bins.azimuth_bins) + " x " +
                                std::to_string(bins.range_bins) + " bins, " + std::to_string(bins.mean.size()) +
                                " means, max_range " + std::to_string(bins.max_range) + ")");
  const std::int64_t p = options.bin_pixels, side = std::max(bins.azimuth_bins, 2 * bins.range_bins);
  if (p < 1 || side > max_canvas_dimension / p)
    throw std::invalid_argument(what + ": bin_pixels " + std::to_string(p) + " is below 1 or makes the map over " +
                                std::to_string(max_canvas_dimension) + " pixels");
}
}  // namespace detail

// Returns: the heat map of the bins alone, in the layout asked (header comment).
// Throws std::invalid_argument when bin_pixels < 1, the map would exceed
// max_canvas_dimension, or the bins are malformed (sizes not matching).
inline canvas gate_heatmap(const gate_bins& bins, const gate_map_options& options = {}) {
  detail::check_bins(bins, options, "viz::gate_heatmap");
  const auto [lo, hi] = gate_scale(bins, options);
  const auto colour = [&, lo = lo, hi = hi](std::int64_t a, std::int64_t r) {
    const double v = bins.mean[static_cast<std::size_t>(r * bins.azimuth_bins + a)];
    if (std::isnan(v)) return colours::no_data;
    return colour_map(hi == lo ? 0.5 : (v - lo) / (hi - lo));
  };
  const std::int64_t p = options.bin_pixels, a_n = bins.azimuth_bins, r_n = bins.range_bins;
  if (options.layout == gate_layout::rectangular) {
    canvas out(a_n * p, r_n * p);
    for (std::int64_t r = 0; r < r_n; ++r)
      for (std::int64_t a = 0; a < a_n; ++a) out.fill_rect(a * p, (r_n - 1 - r) * p, p, p, colour(a, r));
    return out;
  }
  const std::int64_t radius = r_n * p;
  canvas out(2 * radius, 2 * radius);
  const double metres_per_pixel = bins.max_range / static_cast<double>(radius);
  for (std::int64_t py = 0; py < 2 * radius; ++py)
    for (std::int64_t px = 0; px < 2 * radius; ++px) {
      // Pixel centre → (x, y): up is +x, left is +y.
      const double x = (static_cast<double>(radius - py) - 0.5) * metres_per_pixel;
      const double y = (static_cast<double>(radius - px) - 0.5) * metres_per_pixel;
      const std::int64_t r = detail::range_bin(std::hypot(x, y), bins.max_range, r_n);
      if (r < r_n) out.set(px, py, colour(detail::azimuth_bin(std::atan2(y, x), a_n), r));
    }
  return out;
}

// Returns: the gate map figure: the title, the heat map with labelled axes
// (rectangular: azimuth ticks at −180, −90, 0, 90, 180° below, range ticks
// 0, max/2, max on the left; polar: a caption stating orientation and
// radius) and a colour bar with the scale's min and max on the right.
// Throws std::invalid_argument as gate_heatmap, or for a text scale outside [1, 64].
inline canvas gate_map(const gate_bins& bins, const gate_map_options& options = {}) {
  const canvas map = gate_heatmap(bins, options);
  const auto [lo, hi] = gate_scale(bins, options);
  const std::int64_t ts = options.text_scale, line = glyph_height * ts, tick = 3 * ts;
  canvas body = map;
  if (options.layout == gate_layout::rectangular) {
    // Left margin for the range ticks, bottom margin for the azimuth ticks and the axis name.
    const std::string r_labels[] = {format_value(bins.max_range), format_value(bins.max_range / 2), "0"};
    std::int64_t left = measure_text("range (m)", ts).width;
    for (const auto& s : r_labels) left = std::max(left, measure_text(s, ts).width + tick + 2 * ts);
    const std::int64_t top = line + 4 * ts, w = map.width(), h = map.height();
    const canvas bar = colour_bar(std::max(h, 2 * line), lo, hi, ts);
    const std::string axis = "azimuth (deg): 0 ahead (+x), 90 left (+y)";
    const std::int64_t axis_width = measure_text(axis, ts).width;
    body = canvas(std::max(left + w + 8 + bar.width(), axis_width),
                  top + std::max(h, 2 * line) + tick + 2 * line + 6 * ts);
    body.draw(map, left, top);
    body.draw(bar, left + w + 8, top);
    draw_text(body, 0, 0, "range (m)", colours::text, ts);
    for (int t = 0; t < 3; ++t) {
      const std::int64_t y = top + (t == 2 ? h - 1 : t * h / 2);
      body.fill_rect(left - tick, y, tick, ts, colours::text);
      const auto size = measure_text(r_labels[t], ts);
      draw_text(body, left - tick - 2 * ts - size.width,
                std::clamp<std::int64_t>(y - cap_height * ts / 2, 0, top + h - line), r_labels[t], colours::text, ts);
    }
    for (int t = 0; t < 5; ++t) {
      const std::int64_t x = left + std::min<std::int64_t>(t * w / 4, w - 1);
      body.fill_rect(x, top + h, ts, tick, colours::text);
      const std::string label = std::to_string(-180 + 90 * t);
      const auto size = measure_text(label, ts);
      draw_text(body, std::clamp<std::int64_t>(x - size.width / 2, 0, body.width() - size.width),
                top + h + tick + 2 * ts, label, colours::text, ts);
    }
    draw_text(body, std::clamp<std::int64_t>(left + (w - axis_width) / 2, 0, body.width() - axis_width),
              top + h + tick + line + 4 * ts, axis, colours::text, ts);
  } else {
    const canvas parts[] = {map, colour_bar(std::max(map.height(), 2 * line), lo, hi, ts)};
    const canvas with_bar = hstack(parts, 8, alignment::start);
    const canvas rows[] = {with_bar, text_canvas("up: +x (ahead), left: +y; radius 0 .. " +
                                                     format_value(bins.max_range) + " m; azimuth 0 = up, 90 = left",
                                                 colours::text, ts)};
    body = vstack(rows, 8);
  }
  return pad(titled(body, options.title, ts), 8);
}

}  // namespace sphereocc::viz
