#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "sphereocc/grid/voxel_grid.hpp"

using namespace sphereocc;

// Every member of the grid templates compiles.
template class sphereocc::voxel_grid<200, 200, 16>;
template class sphereocc::voxel_grid<>;
template class sphereocc::voxel_grid<dynamic_extent, 200, 16>;

namespace {
constexpr double inf_v = std::numeric_limits<double>::infinity();
constexpr double nan_v = std::numeric_limits<double>::quiet_NaN();
}  // namespace

TEST_CASE("grid construction checks extents and range", "[voxel_grid]") {
  const grid_range r = surroundocc_range;
  CHECK_NOTHROW(voxel_grid<>({3, 4, 5}, r));
  CHECK_THROWS_WITH(voxel_grid<>({0, 4, 5}, r), Catch::Contains("not positive"));
  CHECK_THROWS_WITH(voxel_grid<>({3, -4, 5}, r), Catch::Contains("not positive"));
  CHECK_THROWS_WITH((voxel_grid<dynamic_extent, 200, 16>({7, 199, 16}, r)), Catch::Contains("static extent 200"));
  CHECK_THROWS_WITH(voxel_grid<>({1 << 30, 1 << 30, 1 << 30}, r), Catch::Contains("overflows"));
  for (double bad : {nan_v, inf_v, -inf_v}) {
    grid_range b = r;
    b.max[1] = bad;
    CHECK_THROWS_WITH(voxel_grid<>({3, 4, 5}, b), Catch::Contains("axis 1"));
  }
  grid_range empty = r;
  empty.max[2] = empty.min[2];
  CHECK_THROWS_WITH(voxel_grid<>({3, 4, 5}, empty), Catch::Contains("min < max"));
  CHECK_THROWS_WITH(voxel_grid<>::from_voxel_size({3, 4, 5}, {0, 0, 0}, {1, 0, 1}), Catch::Contains("voxel size"));
  CHECK_THROWS_WITH(voxel_grid<>::from_voxel_size({3, 4, 5}, {0, 0, 0}, {1, nan_v, 1}), Catch::Contains("voxel size"));

  const auto g = voxel_grid<>::from_voxel_size({200, 200, 16}, {-40, -40, -1}, {0.4, 0.4, 0.4});
  CHECK(g.same_as(occ3d_grid()));
  CHECK(occupancy_grid(g).same_as(g));
  CHECK_THROWS(voxel_grid<100, 100, 8>(g));
}

TEST_CASE("world_to_voxel range-checks the integer index", "[voxel_grid]") {
  const occupancy_grid grid;
  SECTION("a coordinate below max that rounds onto the max edge is outside") {
    // (x + 50) / 0.5 rounds to 200 for the largest double below 50: a check of
    // the coordinate (x < 50) would accept it and write past the end.
    const double x = std::nextafter(50.0, 0.0);
    REQUIRE(x < 50.0);
    CHECK(grid.index_on(0, x) == -1);
    CHECK_FALSE(grid.world_to_voxel(x, 0, 0));
    CHECK_FALSE(grid.world_to_voxel(0, 0, std::nextafter(3.0, 0.0)));
    CHECK(grid.world_to_voxel(std::nextafter(x, 0.0), 0, 0)->i == 199);
  }
  SECTION("edges: min is inside, max is outside") {
    CHECK(grid.world_to_voxel(-50, -50, -5) == voxel_index{0, 0, 0});
    CHECK_FALSE(grid.world_to_voxel(50, 0, 0));
    CHECK_FALSE(grid.world_to_voxel(std::nextafter(-50.0, -100.0), 0, 0));
    CHECK(grid.world_to_voxel(0, 0, 0) == voxel_index{100, 100, 10});
  }
  SECTION("NaN, ±Inf and huge values are outside, never cast") {
    for (double bad : {nan_v, inf_v, -inf_v, 1e300, -1e300, 9.3e18, -9.3e18}) {
      CHECK_FALSE(grid.world_to_voxel(bad, 0, 0));
      CHECK_FALSE(grid.world_to_voxel(0, bad, 0));
      CHECK_FALSE(grid.world_to_voxel(0, 0, bad));
    }
  }
  SECTION("float input: 39.9999962f in a [-40, 40) grid lands in voxel 199") {
    // In float arithmetic (x + 40) / 0.4 is 200; the index is computed in double.
    const float x = 39.9999962f;
    CHECK(occ3d_grid().world_to_voxel(x, 0, 0)->i == 199);
  }
}

TEST_CASE("world_to_voxel agrees with the voxel bounds in long double", "[voxel_grid]") {
  const unsigned seed = 11;
  std::mt19937_64 rng(seed);
  const auto grid = voxel_grid<>({37, 23, 5}, {{-7.3, 2.1, -1.7}, {11.9, 9.4, 0.3}});
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (int n = 0; n < 200'000; ++n) {
    std::array<double, 3> p;
    for (int a = 0; a < 3; ++a) {
      const double lo = grid.range().min[a], hi = grid.range().max[a];
      p[a] = lo + (hi - lo) * (0.5 + u(rng));
    }
    INFO("seed " << seed << ", point " << n << " = (" << p[0] << ", " << p[1] << ", " << p[2] << ")");
    const auto v = grid.world_to_voxel(p[0], p[1], p[2]);
    // Away from voxel faces (by 1e-9 voxels) the index is floor of the exact
    // quotient, and a point outside the box on any axis is outside.
    bool inside = true, near_face = false;
    std::int64_t want[3];
    for (int a = 0; a < 3; ++a) {
      using ld = long double;
      const ld t = (ld(p[a]) - ld(grid.range().min[a])) / ld(grid.voxel_size()[a]);
      const ld f = std::floor(t);
      near_face = near_face || t - f < 1e-9L || f + 1 - t < 1e-9L;
      inside = inside && f >= 0 && f < grid.extent(a);
      want[a] = static_cast<std::int64_t>(f);
    }
    if (near_face) continue;
    REQUIRE(v.has_value() == inside);
    if (inside) REQUIRE(*v == voxel_index{want[0], want[1], want[2]});
  }
}

TEST_CASE("voxel centres map back to their voxels", "[voxel_grid]") {
  for (const auto& grid : {voxel_grid<>(occupancy_grid()), voxel_grid<>(occ3d_grid()),
                           voxel_grid<>({7, 9, 3}, {{-1e-3, 5, -3}, {1e-3, 9, 1e4}})}) {
    std::int64_t bad = 0;
    grid.for_each_voxel([&](const voxel_index& v) {
      const auto c = grid.voxel_centre(v);
      if (grid.world_to_voxel(c[0], c[1], c[2]) != v) ++bad;
    });
    CHECK(bad == 0);
  }
  const occupancy_grid g;
  CHECK(g.voxel_centre({100, 100, 10}) == std::array<double, 3>{0.25, 0.25, 0.25});
}

TEST_CASE("flat and query indices of dynamic grids", "[voxel_grid]") {
  const unsigned seed = 5;
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 20; ++trial) {
    std::uniform_int_distribution<std::int64_t> e(1, 17);
    const std::array<std::int64_t, 3> ext{e(rng), e(rng), e(rng)};
    INFO("seed " << seed << ", extents " << ext[0] << "×" << ext[1] << "×" << ext[2]);
    const voxel_grid<> grid(ext, surroundocc_range);
    std::int64_t flat = 0;
    grid.for_each_voxel([&](const voxel_index& v) {
      REQUIRE(grid.flat_index(v) == flat);
      REQUIRE(grid.from_flat_index(flat) == v);
      REQUIRE(grid.query_index(v) == (v.k * ext[1] + v.j) * ext[0] + v.i);
      REQUIRE(grid.from_query_index(grid.query_index(v)) == v);
      ++flat;
    });
    std::int64_t q = 0;
    grid.for_each_voxel_query_order([&](const voxel_index& v) { REQUIRE(grid.query_index(v) == q++); });
    CHECK(flat == grid.size());
    CHECK(q == grid.size());
  }
}

TEST_CASE("network levels at run time", "[voxel_grid]") {
  const voxel_grid<> grid(occupancy_grid{});
  const std::array<std::int64_t, 3> want[] = {{100, 100, 8}, {50, 50, 4}, {25, 25, 2}};
  for (int l = 0; l < network_levels; ++l) {
    const auto level = grid.network_level(l);
    CHECK(level.extents() == want[l]);
    CHECK(level.range() == grid.range());
    CHECK(level.voxel_size()[0] == 0.5 * (2 << l));
  }
  CHECK_THROWS_WITH(grid.network_level(3), Catch::Contains("not in [0, 3)"));
  CHECK_THROWS_WITH(grid.network_level(-1), Catch::Contains("not in [0, 3)"));
  CHECK_THROWS_WITH(voxel_grid<>({6, 6, 6}, surroundocc_range).network_level(1), Catch::Contains("does not divide"));
  CHECK_THROWS_WITH(grid.coarsened(0), Catch::Contains("does not divide"));
}
