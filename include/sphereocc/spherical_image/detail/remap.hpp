// The one loop behind every 360° operation but ERP resampling: for each output
// pixel, the ray through its centre (a "rays" stage), the point of the source
// image that ray meets (a "lookup" stage), then an interpolated sample there.
//
// Stages are structs of parameters with a nested `template <class B> struct
// at`, built once per thread and called on xsimd batches of float (or on
// float without SIMD): rays: at<B>(u, v) → xyz<B> for the continuous output
// coordinates of pixel centres; lookups: at<B>(xyz<B>) → source_point<B>.
// Coordinates are computed a row at a time in batches, then each pixel is
// sampled by a scalar loop specialised on the interpolation and on 1, 3 or 4
// channels (any other count runs the same body with a run-time count).
// Rows are split over the thread pool; every output pixel is computed alone,
// so results do not depend on the thread count.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/detail/simd.hpp"
#include "sphereocc/geometry/erp.hpp"
#include "sphereocc/geometry/spherical.hpp"
#include "sphereocc/spherical_image/image_view.hpp"
#include "sphereocc/spherical_image/interpolation.hpp"

namespace sphereocc::detail {

#if SPHEREOCC_HAS_SIMD
using lane_batch = xsimd::batch<float>;
inline constexpr std::size_t lane_count = lane_batch::size;
#else
using lane_batch = float;
inline constexpr std::size_t lane_count = 1;
#endif

template <class B>
inline B load_lanes(const float* p) {
  if constexpr (std::is_same_v<B, float>) return *p;
  else return B::load_unaligned(p);
}

template <class B>
inline void store_lanes(const B& b, float* p) {
  if constexpr (std::is_same_v<B, float>) *p = b;
  else b.store_unaligned(p);
}

// Returns: lane i holds i.
template <class B>
inline B lane_iota() {
  alignas(64) static constexpr float iota[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  static_assert(lane_count <= 16);
  return load_lanes<B>(iota);
}

// A rotation as a row-major 3 × 3 float matrix, applied to batches.
struct rotation3 {
  std::array<float, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};

  static rotation3 from(const Eigen::Matrix3d& r) {
    rotation3 out;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        out.m[3 * static_cast<std::size_t>(i) + static_cast<std::size_t>(j)] = static_cast<float>(r(i, j));
    return out;
  }

  template <class B>
  xyz<B> operator()(const xyz<B>& d) const {
    return {B(m[0]) * d.x + B(m[1]) * d.y + B(m[2]) * d.z, B(m[3]) * d.x + B(m[4]) * d.y + B(m[5]) * d.z,
            B(m[6]) * d.x + B(m[7]) * d.y + B(m[8]) * d.z};
  }
};

// Where the ray of an output pixel meets the source: continuous pixel-index
// coordinates (source pixel i centred at i), the cube face (0 for other
// sources), and covered = 1 where the source sees the ray, else 0 (x, y are
// then 0, a safe place to read).
template <class B>
struct source_point {
  B x, y, face, covered;
};

// Rays of ERP pixels: the ray of geometry/erp.hpp through (u, v), turned by
// `rotation`.
struct erp_rays {
  erp_camera camera;
  rotation3 rotation;

  template <class B>
  struct at {
    erp_projector<B> k;
    rotation3 r;
    explicit at(const erp_rays& s) : k(s.camera), r(s.rotation) {}
    xyz<B> operator()(B u, B v) const {
      const auto s = erp_to_spherical(k, u, v);
      return r(spherical_to_xyz(s.azimuth, s.elevation, B(1)));
    }
  };
};

// Whether an ERP camera's top or bottom edge is a pole (within float rounding
// of π/2): rows beyond it continue on the other side of the sphere.
inline bool top_is_pole(const erp_camera& c) { return c.phi_max >= std::numbers::pi / 2 - 1e-9; }
inline bool bottom_is_pole(const erp_camera& c) { return c.phi_min <= -std::numbers::pi / 2 + 1e-9; }

// Lookup in an ERP source: the pixel of geometry/erp.hpp; covered where the
// ray's elevation lies in the camera's range.
struct erp_lookup {
  erp_camera camera;

  template <class B>
  struct at {
    erp_projector<B> k;
    B v_low, v_high;
    explicit at(const erp_lookup& s)
        : k(s.camera),
          v_low(top_is_pole(s.camera) ? -std::numeric_limits<float>::infinity() : 0.0f),
          v_high(bottom_is_pole(s.camera) ? std::numeric_limits<float>::infinity()
                                          : static_cast<float>(s.camera.height)) {}
    source_point<B> operator()(const xyz<B>& d) const {
      const auto s = xyz_to_spherical(d.x, d.y, d.z);
      const auto p = spherical_to_erp(k, s.azimuth, s.elevation);
      const auto covered = is_finite(p.u) && p.v >= v_low && p.v < v_high;
      const B zero(0), half(0.5f);
      return {select(covered, p.u - half, zero), select(covered, p.v - half, zero), zero, select(covered, B(1), zero)};
    }
  };
};

// Taps of an ordinary image: beyond an edge, the edge pixel.
template <class T>
struct planar_source {
  image_view<const T> image;

  bool inside(int, std::int64_t r0, std::int64_t c0, int k) const {
    return r0 >= 0 && c0 >= 0 && r0 + k <= static_cast<std::int64_t>(image.height) &&
           c0 + k <= static_cast<std::int64_t>(image.width);
  }
  const T* direct(int, std::int64_t r, std::int64_t c) const {
    return image.pixel(static_cast<std::size_t>(r), static_cast<std::size_t>(c));
  }
  const T* tap(int, std::int64_t r, std::int64_t c) const {
    return direct(0, std::clamp<std::int64_t>(r, 0, static_cast<std::int64_t>(image.height) - 1),
                  std::clamp<std::int64_t>(c, 0, static_cast<std::int64_t>(image.width) - 1));
  }
};

// Taps of an ERP source: columns wrap; rows above a polar top edge continue
// down the opposite meridian (row −1 − r, column + W/2: exact for even W, half
// a pixel off for odd W), likewise below a polar bottom edge; rows beyond a
// non-polar edge repeat the edge row.
template <class T>
struct erp_source : planar_source<T> {
  bool pole_top = true, pole_bottom = true;

  erp_source(image_view<const T> im, const erp_camera& c)
      : planar_source<T>{im}, pole_top(top_is_pole(c)), pole_bottom(bottom_is_pole(c)) {}

  const T* tap(int, std::int64_t r, std::int64_t c) const {
    const auto w = static_cast<std::int64_t>(this->image.width), h = static_cast<std::int64_t>(this->image.height);
    if (r < 0) {
      if (pole_top) {
        r = -1 - r;
        c += w / 2;
      } else {
        r = 0;
      }
    }
    if (r >= h) {
      if (pole_bottom) {
        r = 2 * h - 1 - r;
        c += w / 2;
      } else {
        r = h - 1;
      }
    }
    r = std::clamp<std::int64_t>(r, 0, h - 1);
    c %= w;
    if (c < 0) c += w;
    return this->direct(0, r, c);
  }
};

// Calls f(std::integral_constant<std::size_t, C>) with C = channels for 1, 3
// and 4 channels, C = 0 (a run-time count) otherwise.
template <class F>
inline void dispatch_channels(std::size_t channels, F&& f) {
  switch (channels) {
    case 1: return f(std::integral_constant<std::size_t, 1>{});
    case 3: return f(std::integral_constant<std::size_t, 3>{});
    case 4: return f(std::integral_constant<std::size_t, 4>{});
    default: return f(std::integral_constant<std::size_t, 0>{});
  }
}

// Calls f(std::integral_constant<image_interpolation, I>) with I = mode.
template <class F>
inline void dispatch_interpolation(image_interpolation mode, F&& f) {
  switch (mode) {
    case image_interpolation::nearest:
      return f(std::integral_constant<image_interpolation, image_interpolation::nearest>{});
    case image_interpolation::bilinear:
      return f(std::integral_constant<image_interpolation, image_interpolation::bilinear>{});
    case image_interpolation::bicubic:
      return f(std::integral_constant<image_interpolation, image_interpolation::bicubic>{});
  }
  throw std::invalid_argument("interpolation: unknown mode " + to_string(mode));
}

// Writes the interpolated sample of `source` at (x, y) on `face` to out.
// Precondition: x, y finite, |x|, |y| < 2^24; acc holds `channels` floats.
template <image_interpolation I, std::size_t C, class Source, class T>
inline void sample_pixel(const Source& source, int face, float x, float y, T* out, std::size_t channels, float* acc) {
  constexpr int k = taps_per_axis<I>;
  const std::size_t nc = C ? C : channels;
  float wx[k], wy[k];
  const std::int64_t c0 = axis_weights<I>(x, wx), r0 = axis_weights<I>(y, wy);
  for (std::size_t ch = 0; ch < nc; ++ch) acc[ch] = 0;
  if (source.inside(face, r0, c0, k)) {
    for (int r = 0; r < k; ++r) {
      const auto* p = source.direct(face, r0 + r, c0);
      for (int c = 0; c < k; ++c) {
        const float w = wy[r] * wx[c];
        for (std::size_t ch = 0; ch < nc; ++ch)
          acc[ch] += w * static_cast<float>(p[static_cast<std::size_t>(c) * nc + ch]);
      }
    }
  } else {
    for (int r = 0; r < k; ++r)
      for (int c = 0; c < k; ++c) {
        const auto* p = source.tap(face, r0 + r, c0 + c);
        const float w = wy[r] * wx[c];
        for (std::size_t ch = 0; ch < nc; ++ch) acc[ch] += w * static_cast<float>(p[ch]);
      }
  }
  for (std::size_t ch = 0; ch < nc; ++ch) out[ch] = to_sample<T>(acc[ch]);
}

#if SPHEREOCC_HAS_SIMD && (XSIMD_WITH_AVX512F || XSIMD_WITH_AVX2)
// Returns: lane l holds the 4 bytes at base + offset[l] (unaligned).
inline xsimd::batch<std::int32_t> gather_words(const std::uint8_t* base, const xsimd::batch<std::int32_t>& offset) {
#if XSIMD_WITH_AVX512F
  return _mm512_i32gather_epi32(offset, base, 1);
#else
  return _mm256_i32gather_epi32(reinterpret_cast<const int*>(base), offset, 1);
#endif
}

// Bilinear samples of an 8-bit image of C ≤ 4 channels for the lane_count
// pixels at xs, ys, lane by lane as sample_pixel computes them (the same
// weights, taps and rounding; the sums may differ in the last bit of float).
// One 4-byte gather per tap reads all of a pixel's channels at once.
// Returns: false, writing nothing, unless every lane is covered and all its
// taps and the bytes they read lie inside the image.
template <std::size_t C>
inline bool bilinear_lanes(const image_view<const std::uint8_t>& im, const float* xs, const float* ys,
                           const float* cover, std::uint8_t* out) {
  using B = lane_batch;
  using I = xsimd::batch<std::int32_t>;
  static_assert(I::size == B::size && C >= 1 && C <= 4);
  const B x = B::load_unaligned(xs), y = B::load_unaligned(ys);
  const B fx = xsimd::floor(x), fy = xsimd::floor(y);
  const auto stride = static_cast<std::int32_t>(im.stride());
  // The last byte a gather may read: the image's last sample.
  const auto last = static_cast<float>((im.height - 1) * im.stride() + im.width * C);
  const auto ok = B::load_unaligned(cover) != B(0) && fx >= B(0) && fy >= B(0) &&
                  fx + B(1) < B(static_cast<float>(im.width)) && fy + B(1) < B(static_cast<float>(im.height)) &&
                  (fy + B(1)) * B(static_cast<float>(stride)) + (fx + B(1)) * B(float(C)) + B(4.0f) <= B(last);
  if (!xsimd::all(ok)) return false;
  const B tx = x - fx, ty = y - fy, one(1);
  const B w[4] = {(one - ty) * (one - tx), (one - ty) * tx, ty * (one - tx), ty * tx};
  const I base = xsimd::to_int(fy) * I(stride) + xsimd::to_int(fx) * I(static_cast<std::int32_t>(C));
  const std::int32_t delta[4] = {0, static_cast<std::int32_t>(C), stride, stride + static_cast<std::int32_t>(C)};
  B acc[C];
  for (std::size_t ch = 0; ch < C; ++ch) acc[ch] = B(0);
  for (int t = 0; t < 4; ++t) {
    const I word = gather_words(im.data, base + I(delta[t]));
    for (std::size_t ch = 0; ch < C; ++ch)
      acc[ch] = xsimd::fma(w[t], xsimd::to_float((word >> static_cast<int>(8 * ch)) & I(0xFF)), acc[ch]);
  }
  alignas(64) std::int32_t lanes[C][lane_count];
  for (std::size_t ch = 0; ch < C; ++ch)
    xsimd::to_int(xsimd::min(xsimd::max(acc[ch] + B(0.5f), B(0)), B(255))).store_aligned(lanes[ch]);
  for (std::size_t l = 0; l < lane_count; ++l)
    for (std::size_t ch = 0; ch < C; ++ch) out[l * C + ch] = static_cast<std::uint8_t>(lanes[ch][l]);
  return true;
}
#endif

// For every pixel of `out`: the sample of `source` where `lookup` puts the ray
// `rays` gives its centre, or zeros where the source does not cover it.
// covered, when not null, receives out.width · out.height bytes, 1 where
// covered and 0 elsewhere.
// Precondition: out and the source have the same channel count.
template <class Rays, class Lookup, class Source, class T>
void remap(const Rays& rays, const Lookup& lookup, const Source& source, image_view<T> out, image_interpolation mode,
           std::uint8_t* covered, thread_pool& pool) {
  dispatch_interpolation(mode, [&](auto i) {
    dispatch_channels(out.channels, [&](auto c) {
      constexpr image_interpolation I = decltype(i)::value;
      constexpr std::size_t C = decltype(c)::value;
      pool.parallel_for(out.height, [&](std::size_t begin, std::size_t end) {
        using B = lane_batch;
        const std::size_t n = (out.width + lane_count - 1) / lane_count * lane_count;
        std::vector<float> xs(n), ys(n), faces(n), cover(n), acc(out.channels);
        const typename Rays::template at<B> ray(rays);
        const typename Lookup::template at<B> look(lookup);
        const B iota = lane_iota<B>();
        for (std::size_t row = begin; row < end; ++row) {
          const B v(static_cast<float>(row) + 0.5f);
          for (std::size_t j = 0; j < n; j += lane_count) {
            const auto p = look(ray(B(static_cast<float>(j) + 0.5f) + iota, v));
            store_lanes(p.x, &xs[j]);
            store_lanes(p.y, &ys[j]);
            store_lanes(p.face, &faces[j]);
            store_lanes(p.covered, &cover[j]);
          }
          T* o = out.pixel(row, 0);
          std::size_t j = 0;
#if SPHEREOCC_HAS_SIMD && (XSIMD_WITH_AVX512F || XSIMD_WITH_AVX2)
          // 8-bit bilinear from one image (not a cubemap): lanes at a time
          // where they allow it, the scalar loop for the others.
          if constexpr (I == image_interpolation::bilinear && std::is_same_v<T, std::uint8_t> && C != 0 &&
                        requires { source.image; }) {
            for (; j + lane_count <= out.width; j += lane_count)
              if (!bilinear_lanes<C>(source.image, &xs[j], &ys[j], &cover[j], o + j * C))
                for (std::size_t l = j; l < j + lane_count; ++l) {
                  T* px = o + l * C;
                  if (cover[l] != 0) sample_pixel<I, C>(source, 0, xs[l], ys[l], px, C, acc.data());
                  else std::fill(px, px + C, T(0));
                }
          }
#endif
          for (; j < out.width; ++j) {
            T* px = o + j * out.channels;
            if (cover[j] != 0)
              sample_pixel<I, C>(source, static_cast<int>(faces[j]), xs[j], ys[j], px, out.channels, acc.data());
            else std::fill(px, px + out.channels, T(0));
          }
          if (covered)
            for (std::size_t j = 0; j < out.width; ++j) covered[row * out.width + j] = cover[j] != 0;
        }
      });
    });
  });
}

}  // namespace sphereocc::detail
