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
// Horizontally every output reads the same number of consecutive input
// pixels, ceil(W_in / W_out) + 1 for the area filter: where its footprint
// covers one pixel fewer, it also reads the next pixel, with weight 0 (so a
// NaN or ±Inf there reaches it, as through a bilinear tap of weight 0).
// Vertically an output row reads exactly its footprint's rows.
//
// Implementation, per output row: a vertical pass sums its input rows into a
// line of floats, lane_count samples at a time with the sums in registers;
// the line gets copies of the pixels the columns wrap to on either side, so
// that a horizontal pass reads every output's taps as consecutive pixels
// (3 or 4 channels as one batch of four floats per tap, other counts a
// channel at a time); the sums then become samples. Rows are split over the
// thread pool, so results do not depend on the thread count.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "sphereocc/spherical_image/detail/remap.hpp"
#include "sphereocc/spherical_image/erp_range.hpp"

namespace sphereocc {

namespace detail {

// Returns: the lane_count samples at p as floats. (xsimd 8 converts 8- and
// 16-bit loads through memory a lane at a time; SSE2, AVX2 and AVX-512 widen
// them in registers.)
template <class T>
inline lane_batch load_floats(const T* p) {
#if SPHEREOCC_HAS_SIMD
  constexpr bool u8 = std::is_same_v<T, std::uint8_t>, u16 = std::is_same_v<T, std::uint16_t>;
  [[maybe_unused]] const auto* bytes = reinterpret_cast<const void*>(p);
#if XSIMD_WITH_AVX512F
  if constexpr (u8)
    return _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm_loadu_si128(static_cast<const __m128i*>(bytes))));
  else if constexpr (u16)
    return _mm512_cvtepi32_ps(_mm512_cvtepu16_epi32(_mm256_loadu_si256(static_cast<const __m256i*>(bytes))));
  else
#elif XSIMD_WITH_AVX2
  if constexpr (u8)
    return _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(static_cast<const __m128i*>(bytes))));
  else if constexpr (u16)
    return _mm256_cvtepi32_ps(_mm256_cvtepu16_epi32(_mm_loadu_si128(static_cast<const __m128i*>(bytes))));
  else
#elif XSIMD_WITH_SSE2 && !XSIMD_WITH_AVX
  if constexpr (u8) {
    std::int32_t word;
    std::memcpy(&word, bytes, 4);
    const __m128i zero = _mm_setzero_si128();
    return _mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128(word), zero), zero));
  } else if constexpr (u16) {
    return _mm_cvtepi32_ps(
        _mm_unpacklo_epi16(_mm_loadl_epi64(static_cast<const __m128i*>(bytes)), _mm_setzero_si128()));
  } else
#endif
    return lane_batch::load_unaligned(p);
#else
  return static_cast<float>(*p);
#endif
}

// Returns: a · b + c, fused for batches.
inline lane_batch fused_madd(const lane_batch& a, const lane_batch& b, const lane_batch& c) {
#if SPHEREOCC_HAS_SIMD
  return xsimd::fma(a, b, c);
#else
  return a * b + c;
#endif
}

// line[k] = Σ_t w[t] · rows[t][k] for k < n, t < count, summed in order of t:
// the vertical pass, 4 · lane_count samples at a time with their sums in
// registers while every tap row adds to them.
template <class T>
inline void weighted_rows(float* line, const T* const* rows, const float* w, int count, std::size_t n) {
  constexpr std::size_t batches = 4, step = batches * lane_count;
  std::size_t k = 0;
  for (; k + step <= n; k += step) {
    lane_batch acc[batches];
    for (auto& a : acc) a = lane_batch(0.0f);
    for (int t = 0; t < count; ++t) {
      const lane_batch wt(w[t]);
      const T* row = rows[t] + k;
      for (std::size_t b = 0; b < batches; ++b) acc[b] = fused_madd(wt, load_floats(row + b * lane_count), acc[b]);
    }
    for (std::size_t b = 0; b < batches; ++b) store_lanes(acc[b], line + k + b * lane_count);
  }
  for (; k < n; ++k) {
    float acc = 0;
    for (int t = 0; t < count; ++t) acc += w[t] * static_cast<float>(rows[t][k]);
    line[k] = acc;
  }
}

#if SPHEREOCC_HAS_SIMD
// Four floats: one pixel of up to four channels in the horizontal pass.
using pixel_batch = xsimd::make_sized_batch_t<float, 4>;
#endif

// out[j · n + ch] = Σ_t w[j · taps + t] · line[(first[j] + t) · n + ch] for
// j < width, t < taps, ch < n: the horizontal pass over a line whose taps are
// all inside it. A compile-time C (0: n at run time) lets the sums stay in
// registers; 3 and 4 channels sum a pixel as one batch of four floats, so
// the line and out must have a float to spare beyond their last pixel (a
// pixel's batch is stored whole, then overwritten by the next pixel's).
template <std::size_t C>
inline void filter_row(const float* __restrict line, const float* __restrict w, const std::size_t* __restrict first,
                       int taps, std::size_t width, std::size_t n, float* __restrict out) {
#if SPHEREOCC_HAS_SIMD
  if constexpr ((C == 3 || C == 4) && !std::is_void_v<pixel_batch>) {
    using P = pixel_batch;
    for (std::size_t j = 0; j < width; ++j, w += taps) {
      const float* p = line + first[j] * C;
      P acc = P(w[0]) * P::load_unaligned(p);
      for (int t = 1; t < taps; ++t) {
        const P x = P::load_unaligned(p + static_cast<std::size_t>(t) * C);
#if XSIMD_WITH_FMA3_AVX
        acc = _mm_fmadd_ps(P(w[t]), x, acc);
#else
        acc = xsimd::fma(P(w[t]), x, acc);
#endif
      }
      acc.store_unaligned(out + j * C);
    }
    return;
  }
#endif
  const std::size_t m = C ? C : n;
  for (std::size_t j = 0; j < width; ++j, w += taps) {
    const float* p = line + first[j] * m;
    float* acc = out + j * m;
    for (std::size_t ch = 0; ch < m; ++ch) acc[ch] = 0;
    for (int t = 0; t < taps; ++t)
      for (std::size_t ch = 0; ch < m; ++ch) acc[ch] += w[t] * p[static_cast<std::size_t>(t) * m + ch];
  }
}

// out[k] = to_sample<T>(sums[k]) for k < n (restrict: T may be a char type,
// which may alias anything, and the loop must still vectorise). With AVX2,
// 8-bit samples 32 at a time: a vectorised to_sample must keep only the low
// byte of each int32, which costs three times the saturating packs that are
// exact here, the sums being clamped to [0, 255] first.
template <class T>
inline void to_samples(const float* __restrict sums, T* __restrict out, std::size_t n) {
  std::size_t k = 0;
#if SPHEREOCC_HAS_SIMD && XSIMD_WITH_AVX2
  if constexpr (std::is_same_v<T, std::uint8_t>) {
    const auto sample = [](const float* p) {
      const __m256 v = _mm256_add_ps(_mm256_loadu_ps(p), _mm256_set1_ps(0.5f));
      return _mm256_cvttps_epi32(_mm256_min_ps(_mm256_max_ps(v, _mm256_setzero_ps()), _mm256_set1_ps(255.0f)));
    };
    // The packs interleave the 128-bit halves; the permutation puts the bytes back in order.
    const __m256i order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
    for (; k + 32 <= n; k += 32) {
      const __m256i low = _mm256_packs_epi32(sample(sums + k), sample(sums + k + 8));
      const __m256i high = _mm256_packs_epi32(sample(sums + k + 16), sample(sums + k + 24));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + k),
                          _mm256_permutevar8x32_epi32(_mm256_packus_epi16(low, high), order));
    }
  }
#endif
  for (; k < n; ++k) out[k] = to_sample<T>(sums[k]);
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
  const std::size_t nc = in.channels, n = in.width * nc;
  // The vertical pass writes a line of floats: `left` pixels, the W pixels of
  // the input's width, `right` pixels, then a float to spare. The pixels
  // before and after the W are copies of the ones the columns wrap to, so
  // that every output's horizontal taps are consecutive pixels of the line.
  std::int64_t low = 0, high = w;
  for (std::size_t j = 0; j < out.width; ++j) {
    low = std::min(low, columns.first[j]);
    high = std::max(high, columns.first[j] + columns.stride);
  }
  const auto left = static_cast<std::size_t>(-low), right = static_cast<std::size_t>(high - w);
  std::vector<std::size_t> column_start(out.width);
  for (std::size_t j = 0; j < out.width; ++j) column_start[j] = static_cast<std::size_t>(columns.first[j] - low);
  // Rows beyond a pole are read shifted by W/2 columns: line sample k reads
  // their sample (k + W/2 · nc) mod n, a run up to `split` and one after it.
  const auto half = static_cast<std::size_t>(w / 2) * nc, split = n - half;

  detail::dispatch_channels(nc, [&](auto channels) {
    constexpr std::size_t C = decltype(channels)::value;
    pool.parallel_for(out.height, [&](std::size_t begin, std::size_t end) {
      std::vector<float> line((left + in.width + right) * nc + 1), sums(out.width * nc + 1);
      float* inside = line.data() + left * nc;
      // Each tap row's start in the line's two runs.
      std::vector<const T*> before(static_cast<std::size_t>(rows.stride)), after(before.size());
      for (std::size_t o = begin; o < end; ++o) {
        T* dst = out.pixel(o, 0);
        const double centre = v0 + static_cast<double>(o) * sv;
        if (!((centre >= 0 || pole_top) && (centre < static_cast<double>(h) || pole_bottom))) {
          std::fill_n(dst, out.width * nc, T(0));
          continue;
        }
        // Vertical pass into the line (every filter has a tap).
        const auto count = static_cast<std::size_t>(rows.count[o]);
        for (std::size_t t = 0; t < count; ++t) {
          std::int64_t r = rows.first[o] + static_cast<std::int64_t>(t);
          const bool shifted = (r < 0 && pole_top) || (r >= h && pole_bottom);
          if (r < 0) r = pole_top ? -1 - r : 0;
          if (r >= h) r = pole_bottom ? 2 * h - 1 - r : h - 1;
          const T* src = in.pixel(static_cast<std::size_t>(std::clamp<std::int64_t>(r, 0, h - 1)), 0);
          before[t] = shifted ? src + half : src;
          after[t] = shifted ? src : src + split;
        }
        const float* wt = &rows.weight[o * static_cast<std::size_t>(rows.stride)];
        detail::weighted_rows(inside, before.data(), wt, rows.count[o], split);
        detail::weighted_rows(inside + split, after.data(), wt, rows.count[o], half);
        // The wrapped columns on either side, then the horizontal pass and the samples.
        for (std::size_t c = 0; c < left; ++c)
          std::copy_n(inside + (in.width - 1 - (c % in.width)) * nc, nc, inside - (c + 1) * nc);
        for (std::size_t c = 0; c < right; ++c) std::copy_n(inside + (c % in.width) * nc, nc, inside + n + c * nc);
        detail::filter_row<C>(line.data(), columns.weight.data(), column_start.data(), columns.stride, out.width, nc,
                              sums.data());
        detail::to_samples(sums.data(), dst, out.width * nc);
      }
    });
  });
}

}  // namespace sphereocc
