// The benchmark sweep: the default 128-beam pattern (230,400 rays) with ranges
// r_i = 2 + 60 · ((i · 7919) mod 1000) / 1000 m, a formula bench/peers/
// geometry_erp.py repeats so that both sides project the same points.
#pragma once

#include <vector>

#include "sphereocc/sim/lidar.hpp"

namespace sphereocc::bench {

struct sweep {
  std::vector<float> x, y, z;
};

inline sweep benchmark_sweep() {
  sweep s;
  const auto rays = sim::lidar_pattern{}.directions();
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const double r = 2.0 + 60.0 * static_cast<double>((i * 7919) % 1000) / 1000.0;
    s.x.push_back(static_cast<float>(r * rays[i].x));
    s.y.push_back(static_cast<float>(r * rays[i].y));
    s.z.push_back(static_cast<float>(r * rays[i].z));
  }
  return s;
}

}  // namespace sphereocc::bench
