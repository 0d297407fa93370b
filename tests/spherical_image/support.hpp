// Shared by the spherical_image tests: cases of the numpy reference
// (tools/spherical_image_oracle.py) and the agreement check against it.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include <catch2/catch.hpp>

#include "sphereocc/spherical_image.hpp"
#include "support/python_oracle.hpp"

namespace sphereocc::test {

// Agreement with the reference where it is comparable: one 8-bit level (the
// rounding of a float sum against a double one), 1e-5 on float.
template <class T>
inline constexpr double oracle_tolerance = std::is_same_v<T, std::uint8_t> ? 1.0 : 1e-5;

// Worst angle between a sampled ray and the ray the conventions give, in
// source pixels: bilinear interpolation of unit rays errs by about Δ² / 8,
// 0.003 px at 256 columns; measured 0.016 px with float coordinates.
inline constexpr double max_ray_error_px = 0.02;

template <class T>
struct oracle_case {
  image_buffer<T> input, expected;
  std::vector<std::uint8_t> comparable;
  oracle_result arrays;
};

template <class T>
image_buffer<T> buffer_of(const oracle_array& a) {
  image_buffer<T> b(static_cast<std::size_t>(a.shape[1]), static_cast<std::size_t>(a.shape[0]),
                    static_cast<std::size_t>(a.shape[2]));
  b.pixels = a.template as<T>();
  return b;
}

// Runs the reference on `args` (its command line after the script name).
template <class T>
oracle_case<T> reference(const std::string& args) {
  const std::string dtype = std::is_same_v<T, std::uint8_t> ? " dtype=u1" : " dtype=f4";
  oracle_case<T> c;
  c.arrays = run_python_oracle("tools/spherical_image_oracle.py", args + dtype);
  c.input = buffer_of<T>(c.arrays.at("input"));
  c.expected = buffer_of<T>(c.arrays.at("output"));
  c.comparable = c.arrays.at("comparable").template as<std::uint8_t>();
  return c;
}

// Checks ours against the reference on its comparable pixels, which must be
// at least `min_share` of all.
template <class T>
void check_agrees(const image_buffer<T>& ours, const oracle_case<T>& c, double min_share = 0.5) {
  INFO("reference: " << c.expected.width << "x" << c.expected.height << "x" << c.expected.channels);
  REQUIRE(ours.width == c.expected.width);
  REQUIRE(ours.height == c.expected.height);
  REQUIRE(ours.channels == c.expected.channels);
  double worst = 0;
  std::size_t compared = 0, worst_at = 0;
  for (std::size_t p = 0; p < c.comparable.size(); ++p) {
    if (!c.comparable[p]) continue;
    ++compared;
    for (std::size_t ch = 0; ch < ours.channels; ++ch) {
      const std::size_t k = p * ours.channels + ch;
      const double d = std::abs(static_cast<double>(ours.pixels[k]) - static_cast<double>(c.expected.pixels[k]));
      if (!(d <= worst)) {
        worst = d;
        worst_at = p;
      }
    }
  }
  INFO("worst at pixel row " << worst_at / ours.width << " column " << worst_at % ours.width);
  CHECK(static_cast<double>(compared) >= min_share * static_cast<double>(c.comparable.size()));
  CHECK(worst <= oracle_tolerance<T>);
}

// Returns: a float ERP image whose pixel holds the unit ray of its centre
// (geometry's erp_to_ray in double), to read back where samples came from.
inline image_buffer<float> ray_image(std::size_t w, std::size_t h, erp_range range = erp_range::full_sphere()) {
  image_buffer<float> im(w, h, 3);
  const auto camera = range.camera(w, h);
  for (std::size_t i = 0; i < h; ++i)
    for (std::size_t j = 0; j < w; ++j) {
      const auto d = erp_to_ray(camera, static_cast<double>(j) + 0.5, static_cast<double>(i) + 0.5);
      float* p = im.view().pixel(i, j);
      p[0] = static_cast<float>(d.x), p[1] = static_cast<float>(d.y), p[2] = static_cast<float>(d.z);
    }
  return im;
}

// Returns: the angle between the (normalised) sampled ray at pixel (i, j) of
// `im` and the exact ray e, in radians.
inline double ray_angle(const image_buffer<float>& im, std::size_t i, std::size_t j, const Eigen::Vector3d& e) {
  const float* p = im.view().pixel(i, j);
  const Eigen::Vector3d s(p[0], p[1], p[2]);
  return std::atan2(s.cross(e).norm(), s.dot(e));
}

}  // namespace sphereocc::test
