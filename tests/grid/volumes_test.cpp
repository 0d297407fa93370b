#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "sphereocc/grid/volumes.hpp"

using namespace sphereocc;
using ld = long double;

TEMPLATE_TEST_CASE("voxel centres in dense and query order", "[volumes]", float, double) {
  const voxel_grid<> grid({6, 5, 4}, {{-3.3, 1.0, -2.0}, {2.7, 6.5, 2.0}});
  const auto dense = voxel_centres<TestType>(grid, voxel_order::dense);
  const auto query = voxel_centres<TestType>(grid, voxel_order::query);
  REQUIRE(dense.size() == 3 * 120);
  REQUIRE(query.size() == 3 * 120);
  const ld tolerance = 2 * std::numeric_limits<TestType>::epsilon() * 4;
  grid.for_each_voxel([&](const voxel_index& v) {
    const auto f = static_cast<std::size_t>(grid.flat_index(v));
    const auto q = static_cast<std::size_t>(grid.query_index(v));
    const std::int64_t idx[3] = {v.i, v.j, v.k};
    for (int a = 0; a < 3; ++a) {
      const ld want =
          ld(grid.range().min[a]) + (idx[a] + 0.5L) * (ld(grid.range().max[a]) - grid.range().min[a]) / grid.extent(a);
      REQUIRE(std::abs(dense[3 * f + a] - want) <= tolerance);
      REQUIRE(query[3 * q + a] == dense[3 * f + a]);
    }
  });
}

TEMPLATE_TEST_CASE("descriptor volumes are channel-first and match docs/spec.md §2", "[volumes]", float, double) {
  const occupancy_grid grid;
  const descriptor_scaling k = descriptor_scaling_of(grid);
  CHECK(k.half_extent_x == 50.0);
  CHECK(k.z_min == -5.0);
  CHECK(k.z_max == 3.0);
  const auto level = grid.network_level<0>();
  const auto n = static_cast<std::size_t>(level.size());
  const unsigned seed = 21;
  std::mt19937_64 rng(seed);
  for (const auto kind : {descriptor_kind::csrr, descriptor_kind::rtz, descriptor_kind::cartesian}) {
    const auto volume = descriptor_volume<TestType>(level, kind);
    const std::size_t channels = descriptor_channels(kind);
    REQUIRE(volume.size() == channels * n);
    std::uniform_int_distribution<std::size_t> pick(0, n - 1);
    for (int trial = 0; trial < 2000; ++trial) {
      const std::size_t flat = pick(rng);
      const auto v = level.from_flat_index(static_cast<std::int64_t>(flat));
      // docs/spec.md §2 in long double at the voxel centre min + (i + 0.5) · 1 m.
      const ld x = -50 + (v.i + 0.5L), y = -50 + (v.j + 0.5L), z = -5 + (v.k + 0.5L);
      const ld rho = std::hypot(x, y), sx = x / 50, sy = y / 50, sz = (z + 1) / 4, sr = rho / 50;
      const ld st = y / rho, ct = x / rho;
      std::vector<ld> want;
      if (kind == descriptor_kind::csrr) want = {sx, sy, st, ct, sz, sr};
      else if (kind == descriptor_kind::rtz) want = {sr, sz, st, ct};
      else want = {sx, sy, sz};
      INFO("seed " << seed << ", voxel (" << v.i << ", " << v.j << ", " << v.k << ")");
      for (std::size_t c = 0; c < channels; ++c)
        REQUIRE(std::abs(volume[c * n + flat] - want[c]) <= 4 * std::numeric_limits<TestType>::epsilon());
    }
  }
  CHECK_THROWS(descriptor_volume<float>(grid, descriptor_kind::rtz, descriptor_scaling{0.0, -5, 3}));
}
