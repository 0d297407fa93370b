// static_asserts of the compile-time grid (grid/voxel_grid.hpp): the index
// maths of voxel_grid<200, 200, 16> is evaluated by the compiler.
#include <catch2/catch.hpp>

#include <type_traits>

#include "sphereocc/grid/voxel_grid.hpp"

namespace {
using namespace sphereocc;

constexpr occupancy_grid grid;

// Extents, size and storage: a static grid stores no extents.
static_assert(occupancy_grid::is_static);
static_assert(!voxel_grid<>::is_static);
static_assert(!voxel_grid<200, dynamic_extent, 16>::is_static);
static_assert(grid.extents() == std::array<std::int64_t, 3>{200, 200, 16});
static_assert(grid.size() == 640'000);
static_assert(sizeof(occupancy_grid) == sizeof(grid_range) + 3 * sizeof(double));
static_assert(sizeof(voxel_grid<>) == sizeof(occupancy_grid) + 3 * sizeof(std::int64_t));

// docs/spec.md §3 default: 0.5 m voxels over [-50, 50]² × [-5, 3].
static_assert(grid.voxel_size() == std::array<double, 3>{0.5, 0.5, 0.5});
static_assert(grid.range() == surroundocc_range);
static_assert(grid.voxel_centre({0, 0, 0}) == std::array<double, 3>{-49.75, -49.75, -4.75});
static_assert(grid.voxel_centre({199, 199, 15}) == std::array<double, 3>{49.75, 49.75, 2.75});
static_assert(occ3d_grid().voxel_size() == std::array<double, 3>{0.4, 0.4, 0.4});

// Dense order: z fastest.
static_assert(grid.flat_index({0, 0, 1}) == 1);
static_assert(grid.flat_index({0, 1, 0}) == 16);
static_assert(grid.flat_index({1, 0, 0}) == 3200);
static_assert(grid.flat_index({199, 199, 15}) == 639'999);
static_assert(grid.from_flat_index(3200 + 16 * 7 + 5) == voxel_index{1, 7, 5});

// Query order: x fastest.
static_assert(grid.query_index({1, 0, 0}) == 1);
static_assert(grid.query_index({0, 1, 0}) == 200);
static_assert(grid.query_index({0, 0, 1}) == 40'000);
static_assert(grid.from_query_index(40'000 * 3 + 200 * 7 + 5) == voxel_index{5, 7, 3});

// Round trips over a whole (small) static grid at compile time.
constexpr bool round_trips() {
  constexpr voxel_grid<4, 3, 2> small;
  bool ok = true;
  std::int64_t flat = 0;
  small.for_each_voxel([&](const voxel_index& v) {
    ok = ok && small.flat_index(v) == flat && small.from_flat_index(flat) == v &&
         small.from_query_index(small.query_index(v)) == v;
    ++flat;
  });
  std::int64_t q = 0;
  small.for_each_voxel_query_order([&](const voxel_index& v) { ok = ok && small.query_index(v) == q++; });
  return ok && flat == small.size() && q == small.size();
}
static_assert(round_trips());

// The network levels keep static extents (docs/spec.md §3: 100×100×8, 50×50×4, 25×25×2).
static_assert(std::is_same_v<decltype(grid.network_level<0>()), voxel_grid<100, 100, 8>>);
static_assert(std::is_same_v<decltype(grid.network_level<2>()), voxel_grid<25, 25, 2>>);
static_assert(grid.network_level<0>().voxel_size()[0] == 1.0);
static_assert(grid.network_level<2>().voxel_size()[2] == 4.0);
static_assert(grid.network_level<1>().range() == grid.range());
static_assert(std::is_same_v<decltype(voxel_grid<>(grid).network_level<1>()), voxel_grid<>>);

// contains() bounds.
static_assert(grid.contains({0, 0, 0}) && grid.contains({199, 199, 15}));
static_assert(!grid.contains({200, 0, 0}) && !grid.contains({0, -1, 0}) && !grid.contains({0, 0, 16}));
}  // namespace

TEST_CASE("the static assertions of the compile-time grid compiled") { SUCCEED(); }
