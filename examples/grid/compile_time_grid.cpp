// A grid fixed at compile time, voxel_grid<200, 200, 16> (the output grid of
// SurroundOcc and SphereOcc), checked by the compiler, then used to voxelise
// a labelled LiDAR sweep into SurroundOcc-format ground truth.
//
//   compile_time_grid SWEEP.bin SWEEP.label OUT.npy [--nuscenes]
//
// SWEEP.bin: float32 records of 4 values (KITTI: x, y, z, reflectance) or,
// with --nuscenes, 5 (x, y, z, intensity, ring), in the LiDAR frame (x
// forward, y left, z up, metres). SWEEP.label: one uint32 per point
// (SemanticKITTI's layout), the lower 16 bits a unified class 1..9, 0 for
// empty or 255 for ignore. OUT.npy: int64 (N, 4) rows [i, j, k, label] of the
// occupied voxels, SurroundOcc's file form (an ignored voxel is written as 0).
#include <array>
#include <cstdio>
#include <cstring>
#include <span>
#include <type_traits>

#include <sphereocc/grid.hpp>
#include <sphereocc/io.hpp>

namespace so = sphereocc;

// The extents are part of the type; the range and voxel size are values
// (SurroundOcc's [-50, 50]² × [-5, 3] m by default), still known at compile time.
using grid_type = so::voxel_grid<200, 200, 16>;
constexpr grid_type grid;

// What the compiler checks: a static grid stores no extents, and its index
// maths is constexpr (a mistake here is a compile error, not a wrong file).
static_assert(grid_type::is_static && sizeof(grid_type) == sizeof(so::grid_range) + 3 * sizeof(double));
static_assert(grid.extents() == std::array<std::int64_t, 3>{200, 200, 16} && grid.size() == 640'000);
static_assert(grid.voxel_size() == std::array<double, 3>{0.5, 0.5, 0.5});
static_assert(grid.voxel_centre({100, 100, 10}) == std::array<double, 3>{0.25, 0.25, 0.25});
static_assert(grid.flat_index({1, 2, 3}) == (1 * 200 + 2) * 16 + 3);  // dense [x][y][z], z fastest
static_assert(grid.from_flat_index(grid.size() - 1) == so::voxel_index{199, 199, 15});
// The network's levels keep static extents: 100×100×8 at 1 m, 50×50×4, 25×25×2.
static_assert(std::is_same_v<decltype(grid.network_level<0>()), so::voxel_grid<100, 100, 8>>);
static_assert(std::is_same_v<decltype(grid.network_level<2>()), so::voxel_grid<25, 25, 2>>);

int main(int argc, char** argv) {
  const bool nuscenes = argc == 5 && std::strcmp(argv[4], "--nuscenes") == 0;
  if (argc != 4 && !nuscenes) {
    std::fprintf(stderr, "usage: compile_time_grid SWEEP.bin SWEEP.label OUT.npy [--nuscenes]\n");
    return 2;
  }
  try {
    // Reading checks the file's size against whole records; values are not
    // checked (NaN and Inf points are counted and dropped by voxelize).
    const std::size_t per_point = nuscenes ? so::io::nuscenes_floats_per_point : so::io::kitti_floats_per_point;
    const so::io::point_cloud cloud = so::io::read_point_cloud_bin(argv[1], per_point);
    const std::vector<std::uint16_t> labels = so::io::read_point_labels(argv[2]);
    if (labels.size() != cloud.size()) {
      std::fprintf(stderr, "compile_time_grid: %s has %zu points, %s %zu labels\n", argv[1], cloud.size(), argv[2],
                   labels.size());
      return 1;
    }

    // Each voxel takes the most frequent label of its points (ties: the
    // smaller id); ignored points (255) do not vote; points outside the grid
    // are dropped and counted. Labels above 255 are an error.
    const so::voxelization v = so::voxelize(grid, std::span<const float>(cloud.values), cloud.floats_per_point,
                                            std::span<const std::uint16_t>(labels));
    std::printf("%zu points: %lld in the grid, %lld outside, %lld not finite\n", cloud.size(),
                static_cast<long long>(v.in_grid), static_cast<long long>(v.outside),
                static_cast<long long>(v.non_finite));

    // Dense [x][y][z] labels → SurroundOcc's sparse rows, written as .npy.
    const std::vector<std::int64_t> rows = so::dense_to_sparse(grid, std::span<const std::uint8_t>(v.labels));
    const std::int64_t shape[] = {static_cast<std::int64_t>(rows.size() / 4), 4};
    so::io::write_npy<std::int64_t>(argv[3], shape, rows);
    std::printf("%lld occupied voxels of %lld written to %s\n", static_cast<long long>(shape[0]),
                static_cast<long long>(grid.size()), argv[3]);

    // Reading the file back as SurroundOcc's loader does gives the volume again.
    const so::io::npy_array back = so::io::read_npy(argv[3]);
    const auto dense = so::sparse_to_dense(grid, back.values<std::int64_t>());
    std::printf("read back: %s\n", dense == v.labels ? "the same volume" : "A DIFFERENT VOLUME");
    return dense == v.labels ? 0 : 1;
  } catch (const so::io::io_error& e) {  // unreadable or malformed file
    std::fprintf(stderr, "compile_time_grid: %s\n", e.what());
  } catch (const std::invalid_argument& e) {  // a label above 255
    std::fprintf(stderr, "compile_time_grid: %s: %s\n", argv[2], e.what());
  }
  return 1;
}
