// The geometry oracle: paper eq. 1–2 evaluated literally in long double
// (θ = atan2(y, x), φ = asin(z / r)), independent of the library's scaled
// atan2 formulation, plus the point sets the accuracy tests run on.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "sphereocc/geometry/erp.hpp"

namespace sphereocc::test {

using ld = long double;
inline constexpr ld pi_ld = std::numbers::pi_v<ld>;

struct reference_direction {
  ld azimuth, elevation, range;
};

inline reference_direction reference_spherical(ld x, ld y, ld z) {
  const ld r = std::sqrt(x * x + y * y + z * z);
  ld theta = (x == 0 && y == 0) ? 0 : std::atan2(y, x);
  if (theta >= pi_ld) theta -= 2 * pi_ld;
  // asin is ill-conditioned near ±1: there the same angle is taken as
  // acos(ρ / r), which is well-conditioned, so the oracle keeps its 64 bits.
  const ld ratio = r == 0 ? 0 : z / r;
  const ld phi =
      std::abs(ratio) < ld(0.7) ? std::asin(ratio) : std::copysign(std::acos(std::sqrt(x * x + y * y) / r), ratio);
  return {theta, phi, r};
}

struct reference_pixel {
  ld u, v;
};

inline reference_pixel reference_erp(const erp_camera& c, ld x, ld y, ld z) {
  const auto s = reference_spherical(x, y, z);
  return {(s.azimuth + pi_ld) / (2 * pi_ld) * static_cast<ld>(c.width),
          (static_cast<ld>(c.phi_max) - s.elevation) / (static_cast<ld>(c.phi_max) - static_cast<ld>(c.phi_min)) *
              static_cast<ld>(c.height)};
}

// The shortest distance between two angles, in radians.
inline ld angle_distance(ld a, ld b) {
  const ld d = std::fmod(std::abs(a - b), 2 * pi_ld);
  return std::min(d, 2 * pi_ld - d);
}

template <class S>
struct point_set {
  std::vector<S> x, y, z;
  void push(S px, S py, S pz) {
    x.push_back(px);
    y.push_back(py);
    z.push_back(pz);
  }
  std::size_t size() const { return x.size(); }
};

// n points in random directions at ranges log-uniform in [1e-3, 1e3] m, from
// a fixed seed.
template <class S>
point_set<S> random_points(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> log_range(-3, 3);
  point_set<S> p;
  for (std::size_t i = 0; i < n; ++i) {
    const double gx = gauss(rng), gy = gauss(rng), gz = gauss(rng);
    const double scale = std::pow(10.0, log_range(rng)) / std::sqrt(gx * gx + gy * gy + gz * gz);
    p.push(static_cast<S>(gx * scale), static_cast<S>(gy * scale), static_cast<S>(gz * scale));
  }
  return p;
}

// Finite points that break naive formulas: axes and poles with every sign of
// zero, ±x-axis neighbours of θ = ±π, magnitudes from the smallest subnormal
// to the largest finite value, and mixtures of them.
template <class S>
point_set<S> adversarial_points() {
  using lim = std::numeric_limits<S>;
  const S magnitudes[] = {lim::denorm_min(), S(1e-40f), lim::min(), S(1e-20),       S(1e-10),  S(0.5), S(1), S(3),
                          S(1e10),           S(1e19),   S(1e30),    lim::max() / 4, lim::max()};
  const S signs_of_zero[] = {S(0), -S(0)};
  point_set<S> p;
  for (S m : magnitudes) {
    for (S sign : {S(1), S(-1)}) {
      const S a = sign * m;
      for (S z0 : signs_of_zero) {
        for (S y0 : signs_of_zero) {
          p.push(a, y0, z0);
          p.push(y0, a, z0);
          p.push(y0, z0, a);
        }
      }
      for (S b : magnitudes) {
        p.push(a, b, a);
        p.push(b, a, -b);
        p.push(-a, std::nextafter(S(0), sign), b);
        p.push(-b, -std::nextafter(S(0), sign), a);
        p.push(a, S(1e-7) * b, b);
      }
    }
  }
  return p;
}

}  // namespace sphereocc::test
