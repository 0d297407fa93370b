// Quick start: a LiDAR point in the 360° image, many points at once on SIMD
// lanes, and the voxel of the 200 × 200 × 16 occupancy grid that holds it.
// Frame: x forward, y left, z up, metres; pixels (u, v) from the image's
// top-left corner, the ego heading at the centre column.
#include <cstdio>
#include <vector>

#include <sphereocc/geometry.hpp>
#include <sphereocc/grid.hpp>

int main() {
  namespace so = sphereocc;
  const auto camera = so::erp_camera::spheriverse();  // 2496 × 512, 136.7° vertical field of view

  const auto p = so::xyz_to_erp(camera, 10.0, 2.0, -1.0);
  std::printf("(10, 2, -1) m: pixel (%.4f, %.4f), %s\n", p.u, p.v, p.valid ? "in view" : "out of view");

  // Spans in, spans out: the same maths on xsimd batches.
  std::vector<float> x{10, -5, 1}, y{2, 5, 0}, z{-1, 0, -5}, u(3), v(3);
  std::vector<std::uint8_t> valid(3);
  so::xyz_to_erp<float>(camera, x, y, z, u, v, valid);
  for (std::size_t i = 0; i < x.size(); ++i)
    std::printf("(%g, %g, %g) m: pixel (%.4f, %.4f), %s\n", x[i], y[i], z[i], u[i], v[i],
                valid[i] ? "in view" : "out of view");

  const so::occupancy_grid grid;  // voxel_grid<200, 200, 16>, 0.5 m over [-50, 50]² × [-5, 3] m
  if (const auto voxel = grid.world_to_voxel(10.0, 2.0, -1.0))
    std::printf("(10, 2, -1) m: voxel (%lld, %lld, %lld)\n", static_cast<long long>(voxel->i),
                static_cast<long long>(voxel->j), static_cast<long long>(voxel->k));
  return 0;
}
