// Shared helpers of the sampler tests: oracle runs cached per process, layout
// transposes, and the error measure every comparison uses.
//
// Error measure: |ours − reference| / magnitude, where magnitude is the same
// operation applied to |inputs| (the sum of |weight · value| over the taps),
// the scale that bounds the rounding of a sum of products. A NaN in the
// reference must be NaN in ours, ±Inf must be equal, and anything else counts
// as an infinite error.
#pragma once

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

#include "support/python_oracle.hpp"

namespace sphereocc::test {

// The accuracy required of the samplers against PyTorch, relative to
// the magnitude above: 1e-5 in float; 1e-12 in double.
template <class T>
inline constexpr double sampler_rtol = std::is_same_v<T, float> ? 1e-5 : 1e-12;

template <class T>
inline const char* dtype_flag() {
  return std::is_same_v<T, float> ? "f4" : "f8";
}

// Returns: the oracle's arrays for (script, args), run once per process.
inline const oracle_result& cached_oracle(const std::string& script, const std::string& args) {
  static std::map<std::string, oracle_result> cache;
  const std::string key = script + " " + args;
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, run_python_oracle(script, args)).first;
  return it->second;
}

// Returns: the arrays of tools/<script> --seed seed --dtype <T's>, run once
// per process.
template <class T>
const oracle_result& sampler_oracle(const std::string& script, int seed) {
  return cached_oracle("tools/" + script, "--seed " + std::to_string(seed) + " --dtype " + dtype_flag<T>());
}

inline const oracle_array& array_of(const oracle_result& r, const std::string& name) {
  const auto it = r.find(name);
  if (it == r.end()) throw std::runtime_error("oracle: no array named " + name);
  return it->second;
}

// Returns: the oracle's array `name` converted to T.
template <class T>
std::vector<T> oracle_values(const oracle_result& r, const std::string& name) {
  return array_of(r, name).template as<T>();
}

// [N, A, B] → [N, B, A]: to_channels_last(v, n, c, p) turns [N, C, P] into
// [N, P, C]; to_channels_first(v, n, c, p) turns it back.
template <class T>
std::vector<T> transpose_inner(const std::vector<T>& v, std::int64_t n, std::int64_t a, std::int64_t b) {
  std::vector<T> out(v.size());
  for (std::int64_t k = 0; k < n; ++k)
    for (std::int64_t i = 0; i < a; ++i)
      for (std::int64_t j = 0; j < b; ++j) out[(k * b + j) * a + i] = v[(k * a + i) * b + j];
  return out;
}

template <class T>
std::vector<T> to_channels_last(const std::vector<T>& v, std::int64_t n, std::int64_t c, std::int64_t p) {
  return transpose_inner(v, n, c, p);
}

template <class T>
std::vector<T> to_channels_first(const std::vector<T>& v, std::int64_t n, std::int64_t c, std::int64_t p) {
  return transpose_inner(v, n, p, c);
}

struct comparison {
  double max_error = 0;  // worst |ours − ref| / magnitude
  std::size_t worst = 0;
  std::size_t compared = 0;
};

// Returns: the error measure above over all elements; a size mismatch or a
// NaN / Inf disagreement is an infinite error. mag empty: exact comparison.
template <class T>
comparison compare_to_reference(const std::vector<T>& ours, const std::vector<double>& ref,
                                const std::vector<double>& mag) {
  comparison c;
  constexpr double inf = std::numeric_limits<double>::infinity();
  if (ours.size() != ref.size() || (!mag.empty() && mag.size() != ref.size())) return {inf, 0, 0};
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const double a = static_cast<double>(ours[i]), b = ref[i];
    double e;
    if (std::isnan(b) || std::isinf(b)) {
      e = (std::isnan(b) ? std::isnan(a) : a == b) ? 0 : inf;
    } else if (!std::isfinite(a)) {
      e = inf;
    } else if (mag.empty()) {
      e = a == b ? 0 : inf;
    } else {
      const double scale = std::max(mag[i], std::numeric_limits<double>::min());
      e = std::abs(a - b) / scale;
    }
    if (e > c.max_error || (std::isinf(e) && !std::isinf(c.max_error))) {
      c.max_error = e;
      c.worst = i;
    }
    ++c.compared;
  }
  return c;
}

// CHECKs ours against the reference (error measure above, bound
// sampler_rtol<T>), reporting the worst element on failure.
// Returns: the worst error, for the accuracy summary the tests print.
template <class T>
double check_against(const std::vector<T>& ours, const std::vector<double>& ref, const std::vector<double>& mag) {
  const auto cmp = compare_to_reference(ours, ref, mag);
  INFO("worst element " << cmp.worst << ": ours " << (cmp.worst < ours.size() ? double(ours[cmp.worst]) : 0.0)
                        << ", reference " << (cmp.worst < ref.size() ? ref[cmp.worst] : 0.0));
  CHECK(cmp.compared == ref.size());
  CHECK(cmp.max_error <= sampler_rtol<T>);
  return cmp.max_error;
}

// Returns: mag widened for a wrap reference computed on a map tiled `tiles`
// times: moving the grid to the centre tile by a float64 division puts the
// reference's own pixel coordinate up to 4 ulp(tiles · W) off, which shifts a
// sample by at most that times the difference of two taps (≤ 2 max |input|).
template <class T>
std::vector<double> with_tiling_shift(std::vector<double> mag, const std::vector<T>& input, std::int64_t width,
                                      std::int64_t tiles = 5) {
  double max_abs = 0;
  for (const T v : input) max_abs = std::max(max_abs, std::abs(static_cast<double>(v)));
  const double shift =
      4 * std::numeric_limits<double>::epsilon() * static_cast<double>(tiles) * static_cast<double>(width);
  for (auto& m : mag) m += 2 * max_abs * shift / sampler_rtol<T>;
  return mag;
}

}  // namespace sphereocc::test
