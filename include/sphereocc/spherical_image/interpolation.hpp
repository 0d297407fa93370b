// Interpolation of the 360° operations: which source pixels one output pixel
// reads, and with what weights.
//
// Coordinates: continuous pixel-index coordinates, the centre of source pixel
// i at i (the image_view coordinate minus 0.5). On each axis a sample at p
// reads
//   nearest   pixel floor(p + 0.5) (halves round up);
//   bilinear  pixels floor(p) and floor(p) + 1, weights 1 − t and t,
//             t = p − floor(p);
//   bicubic   pixels floor(p) − 1 … floor(p) + 2, Keys' cubic convolution
//             with a = −0.75 (OpenCV's and PyTorch's bicubic).
// 2-D samples take the product of the two axes' weights. Which pixel a tap
// outside the image reads is the source's rule: the ERP wraps in u and crosses
// the poles (detail/remap.hpp), cube faces continue on their neighbours,
// other images repeat their border pixels.
// Output: float and double samples are the weighted sums as they are (bicubic
// may overshoot, NaN samples spread to every output that reads them);
// integer samples are rounded half up and clamped to their range.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "sphereocc/core/enum_names.hpp"

namespace sphereocc {

// (sampling/grid_sample.hpp has its own `interpolation` of PyTorch's two modes.)
enum class image_interpolation { nearest, bilinear, bicubic };

constexpr auto enum_names(image_interpolation) {
  using namespace std::string_view_literals;
  return std::array{std::pair{image_interpolation::nearest, "nearest"sv},
                    std::pair{image_interpolation::bilinear, "bilinear"sv},
                    std::pair{image_interpolation::bicubic, "bicubic"sv}};
}

inline std::string to_string(image_interpolation i) {
  if (const auto name = name_of(i); !name.empty()) return std::string(name);
  return "interpolation(" + std::to_string(static_cast<int>(i)) + ")";
}

// Returns: the interpolation named `name` (nearest, bilinear, bicubic).
// Throws std::invalid_argument for any other name.
inline image_interpolation interpolation_from_string(std::string_view name) {
  if (const auto i = enum_from_name<image_interpolation>(name)) return *i;
  throw std::invalid_argument("interpolation: unknown name '" + std::string(name) + "' (" +
                              enum_name_list<image_interpolation>() + ")");
}

// Keys' cubic convolution parameter of the bicubic kernel.
inline constexpr float bicubic_a = -0.75f;

namespace detail {

// Taps per axis of an interpolation.
template <image_interpolation I>
inline constexpr int taps_per_axis = I == image_interpolation::nearest    ? 1
                                     : I == image_interpolation::bilinear ? 2
                                                                          : 4;

// Writes the weights of the taps of coordinate p on one axis into w.
// Returns: the index of the first tap.
// Precondition: p finite with |p| < 2^24.
template <image_interpolation I>
inline std::int64_t axis_weights(float p, float* w) {
  if constexpr (I == image_interpolation::nearest) {
    w[0] = 1;
    return static_cast<std::int64_t>(std::floor(p + 0.5f));
  } else {
    const float f = std::floor(p);
    const float t = p - f;
    if constexpr (I == image_interpolation::bilinear) {
      w[0] = 1 - t;
      w[1] = t;
      return static_cast<std::int64_t>(f);
    } else {
      constexpr float a = bicubic_a;
      // |x| ≤ 1: (a + 2)|x|³ − (a + 3)|x|² + 1; 1 < |x| < 2: a|x|³ − 5a|x|² + 8a|x| − 4a.
      const float t1 = t + 1, s = 1 - t, s1 = s + 1;
      w[0] = ((a * t1 - 5 * a) * t1 + 8 * a) * t1 - 4 * a;
      w[1] = ((a + 2) * t - (a + 3)) * t * t + 1;
      w[2] = ((a + 2) * s - (a + 3)) * s * s + 1;
      w[3] = ((a * s1 - 5 * a) * s1 + 8 * a) * s1 - 4 * a;
      return static_cast<std::int64_t>(f) - 1;
    }
  }
}

// Returns: the weighted sum v as a sample of type T (see the header).
template <class T>
inline T to_sample(float v) {
  if constexpr (std::is_floating_point_v<T>) {
    return static_cast<T>(v);
  } else {
    constexpr float top = static_cast<float>(std::numeric_limits<T>::max());
    // NaN cannot arise from integer samples. min/max rather than std::clamp,
    // and through int32 (T is 8 or 16 bits): branch-free vminss/vmaxss and
    // one signed conversion, where a direct float → unsigned cast branches.
    return static_cast<T>(static_cast<std::int32_t>(std::min(std::max(v + 0.5f, 0.0f), top)));
  }
}

}  // namespace detail

}  // namespace sphereocc
