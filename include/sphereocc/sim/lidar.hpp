// The beam pattern of a spinning multi-beam LiDAR.
//
// Frame: the LiDAR frame of geometry/spherical.hpp (x forward, y left, z up).
// Beam b has elevation min + b · (max − min) / (beams − 1), bottom beam first;
// azimuth column a has θ = −π + a · step, so a sweep starts behind the sensor
// and turns counter-clockwise seen from above. Ray (b, a) is index
// a · beams + b: one firing of all beams after another, as a sensor emits
// them. Defaults: 128 beams over [−25°, +15°], 0.2° steps → 1800 columns,
// 230,400 rays per sweep.
#pragma once

#include <cmath>
#include <cstddef>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "sphereocc/geometry/spherical.hpp"

namespace sphereocc::sim {

struct lidar_pattern {
  std::size_t beams = 128;
  double min_elevation_deg = -25.0;
  double max_elevation_deg = 15.0;
  double azimuth_step_deg = 0.2;

  // Throws std::invalid_argument unless beams ≥ 1, the step divides 360° into
  // whole columns (within 1e-9), and −90 ≤ min ≤ max ≤ 90 (min = max only for
  // one beam).
  void validate() const {
    const double columns = 360.0 / azimuth_step_deg;
    if (beams == 0) throw std::invalid_argument("lidar_pattern: no beams");
    if (!(azimuth_step_deg > 0) || std::abs(columns - std::round(columns)) > 1e-9)
      throw std::invalid_argument("lidar_pattern: the azimuth step must divide 360 degrees");
    if (!(min_elevation_deg >= -90 && min_elevation_deg <= max_elevation_deg && max_elevation_deg <= 90) ||
        (beams > 1 && min_elevation_deg == max_elevation_deg))
      throw std::invalid_argument("lidar_pattern: elevations must satisfy -90 <= min < max <= 90");
  }

  std::size_t columns() const { return static_cast<std::size_t>(std::lround(360.0 / azimuth_step_deg)); }
  std::size_t rays() const { return beams * columns(); }

  double elevation(std::size_t beam) const {
    if (beams == 1) return min_elevation_deg * std::numbers::pi / 180;
    const double t = static_cast<double>(beam) / static_cast<double>(beams - 1);
    return (min_elevation_deg + t * (max_elevation_deg - min_elevation_deg)) * std::numbers::pi / 180;
  }
  double azimuth(std::size_t column) const {
    return -std::numbers::pi + static_cast<double>(column) * azimuth_step_deg * std::numbers::pi / 180;
  }

  // Returns: the unit direction of every ray, in ray order.
  std::vector<xyz<double>> directions() const {
    validate();
    std::vector<xyz<double>> out;
    out.reserve(rays());
    for (std::size_t a = 0; a < columns(); ++a)
      for (std::size_t b = 0; b < beams; ++b) out.push_back(spherical_to_xyz(azimuth(a), elevation(b), 1.0));
    return out;
  }
};

}  // namespace sphereocc::sim
