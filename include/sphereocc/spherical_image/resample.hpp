// Resampling between ERP cameras: other sizes and other elevation ranges,
// e.g. a full-sphere panorama to the network camera of docs/spec.md §1
// (elevations [−0.815, π/2], 2496 × 512) and back.
//
// Both images share θ: column u of the output is column u · W_in / W_out of
// the input. Rows map through elevation: output row centre v has elevation
// φ = φ_max,out − v · (φ_max,out − φ_min,out) / H_out, read at input row
// coordinate (φ_max,in − φ) / (φ_max,in − φ_min,in) · H_in. Each axis is
// filtered on its own (the map is separable):
// - where an output pixel spans more than one input pixel on an axis
//   (downsampling) and the mode is bilinear or bicubic, the area filter: the
//   output pixel is the mean of the input over its footprint, each input
//   pixel weighted by its overlap with it (OpenCV's INTER_AREA);
// - otherwise the interpolation of interpolation.hpp at the pixel centre.
// Nearest never averages, so label images stay labels.
// Taps beyond the input wrap in u and cross the poles as erp_source does; an
// output row whose centre lies outside the input's elevation range is zeros.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "sphereocc/spherical_image/detail/remap.hpp"
#include "sphereocc/spherical_image/erp_range.hpp"

namespace sphereocc {

namespace detail {

// line[k] = w · row[k] (first) or line[k] += w · row[k] for k < n
// (restrict: T may be a char type, which may alias anything, and the loop
// must still vectorise).
template <class T>
inline void accumulate(float* __restrict line, const T* __restrict row, float w, std::size_t n, bool first) {
  if (first)
    for (std::size_t k = 0; k < n; ++k) line[k] = w * static_cast<float>(row[k]);
  else
    for (std::size_t k = 0; k < n; ++k) line[k] += w * static_cast<float>(row[k]);
}

// acc[ch] = Σ_t w[t] · line[offset[t] + ch] for t < count, ch < n: one
// output pixel of the horizontal pass. restrict and a compile-time C (0: n
// at run time) let the sums stay in registers.
template <std::size_t C>
inline void filter_pixel(const float* __restrict line, const float* __restrict w, const std::size_t* __restrict offset,
                         int count, std::size_t n, float* __restrict acc) {
  const std::size_t m = C ? C : n;
  for (std::size_t ch = 0; ch < m; ++ch) acc[ch] = 0;
  for (int t = 0; t < count; ++t)
    for (std::size_t ch = 0; ch < m; ++ch) acc[ch] += w[t] * line[offset[t] + ch];
}

// The taps of every output index on one axis: output o reads input indices
// first[o] + t with weights weight[o · stride + t], t < count[o].
struct axis_filter {
  std::vector<std::int64_t> first;
  std::vector<int> count;
  std::vector<float> weight;
  int stride = 0;
};

// Returns: the filter of an axis whose output index o has its centre at input
// coordinate centre0 + o · step (continuous coordinates, input pixel k over
// [k, k + 1)), for n outputs (see the header).
inline axis_filter make_axis_filter(double centre0, double step, std::size_t n, image_interpolation mode) {
  axis_filter f;
  f.first.resize(n);
  f.count.resize(n);
  const bool area = step > 1 && mode != image_interpolation::nearest;
  f.stride = area                                    ? static_cast<int>(std::ceil(step)) + 1
             : mode == image_interpolation::nearest  ? 1
             : mode == image_interpolation::bilinear ? 2
                                                     : 4;
  f.weight.assign(n * static_cast<std::size_t>(f.stride), 0.0f);
  for (std::size_t o = 0; o < n; ++o) {
    const double centre = centre0 + static_cast<double>(o) * step;
    float* w = &f.weight[o * static_cast<std::size_t>(f.stride)];
    if (area) {
      const double lo = centre - step / 2, hi = centre + step / 2;
      const auto k0 = static_cast<std::int64_t>(std::floor(lo));
      const auto k1 = static_cast<std::int64_t>(std::ceil(hi));
      f.first[o] = k0;
      f.count[o] = static_cast<int>(k1 - k0);
      for (std::int64_t k = k0; k < k1; ++k)
        w[k - k0] = static_cast<float>((std::min(hi, double(k + 1)) - std::max(lo, double(k))) / step);
    } else {
      const auto p = static_cast<float>(centre - 0.5);
      dispatch_interpolation(mode, [&](auto i) { f.first[o] = axis_weights<decltype(i)::value>(p, w); });
      f.count[o] = f.stride;
    }
  }
  return f;
}

}  // namespace detail

// Writes to `out` (elevation range out_range) the ERP image `in` (elevation
// range in_range) resampled as the header says.
// Precondition: in and out do not overlap.
// Throws std::invalid_argument when an image is empty, the channel counts
// differ or a range is invalid.
template <pixel_sample T>
void resample_erp(image_view<const T> in, erp_range in_range, image_view<T> out, erp_range out_range,
                  image_interpolation mode = image_interpolation::bilinear, thread_pool& pool = default_pool()) {
  detail::check_view(in, "resample_erp");
  detail::check_view(out, "resample_erp");
  detail::check_channels(in, out, "resample_erp");
  const auto in_camera = in_range.camera(in.width, in.height);
  in_camera.validate();
  out_range.camera(out.width, out.height).validate();

  const double su = static_cast<double>(in.width) / static_cast<double>(out.width);
  const auto columns = detail::make_axis_filter(su / 2, su, out.width, mode);
  const double in_rad = (in_range.phi_max - in_range.phi_min) / static_cast<double>(in.height);
  const double out_rad = (out_range.phi_max - out_range.phi_min) / static_cast<double>(out.height);
  const double sv = out_rad / in_rad;
  const double v0 = (in_range.phi_max - (out_range.phi_max - out_rad / 2)) / in_rad;
  const auto rows = detail::make_axis_filter(v0, sv, out.height, mode);
  const bool pole_top = detail::top_is_pole(in_camera), pole_bottom = detail::bottom_is_pole(in_camera);
  const auto w = static_cast<std::int64_t>(in.width), h = static_cast<std::int64_t>(in.height);
  const std::size_t nc = in.channels;
  // The horizontal taps' offsets into a line, wrapped once here rather than per pixel.
  std::vector<std::size_t> column_offset(columns.weight.size());
  for (std::size_t j = 0; j < out.width; ++j)
    for (int t = 0; t < columns.count[j]; ++t) {
      std::int64_t c = (columns.first[j] + t) % w;
      column_offset[j * static_cast<std::size_t>(columns.stride) + static_cast<std::size_t>(t)] =
          static_cast<std::size_t>(c < 0 ? c + w : c) * nc;
    }

  detail::dispatch_channels(nc, [&](auto channels) {
    constexpr std::size_t C = decltype(channels)::value;
    pool.parallel_for(out.height, [&](std::size_t begin, std::size_t end) {
      std::vector<float> line(in.width * nc), spill(C ? 0 : nc);
      std::array<float, C ? C : 1> sums{};
      float* acc = C ? sums.data() : spill.data();
      for (std::size_t o = begin; o < end; ++o) {
        T* dst = out.pixel(o, 0);
        const double centre = v0 + static_cast<double>(o) * sv;
        if (!((centre >= 0 || pole_top) && (centre < static_cast<double>(h) || pole_bottom))) {
          for (std::size_t j = 0; j < out.width; ++j) std::fill_n(dst + j * nc, nc, T(0));
          continue;
        }
        // Vertical pass into one input-wide line of floats (every filter has a tap).
        for (int t = 0; t < rows.count[o]; ++t) {
          const float wt = rows.weight[o * static_cast<std::size_t>(rows.stride) + static_cast<std::size_t>(t)];
          std::int64_t r = rows.first[o] + t, shift = 0;
          if (r < 0) r = pole_top ? (shift = w / 2, -1 - r) : 0;
          if (r >= h) r = pole_bottom ? (shift = w / 2, 2 * h - 1 - r) : h - 1;
          r = std::clamp<std::int64_t>(r, 0, h - 1);
          const T* src = in.pixel(static_cast<std::size_t>(r), 0);
          // Output column c reads input column (c + shift) mod W: two runs.
          const auto split = static_cast<std::size_t>(w - shift) * nc;
          detail::accumulate(line.data(), src + static_cast<std::size_t>(shift) * nc, wt, split, t == 0);
          detail::accumulate(line.data() + split, src, wt, line.size() - split, t == 0);
        }
        // Horizontal pass, wrapping.
        const std::size_t n = C ? C : nc;
        for (std::size_t j = 0; j < out.width; ++j) {
          const std::size_t k = j * static_cast<std::size_t>(columns.stride);
          detail::filter_pixel<C>(line.data(), &columns.weight[k], &column_offset[k], columns.count[j], n, acc);
          for (std::size_t ch = 0; ch < n; ++ch) dst[j * n + ch] = detail::to_sample<T>(acc[ch]);
        }
      }
    });
  });
}

}  // namespace sphereocc
