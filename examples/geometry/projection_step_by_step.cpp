// The projection maths of a 360° camera, one unit at a time, each step
// printed: a point to spherical coordinates and to an ERP pixel; a span of
// points at once on SIMD lanes; rays back from pixels; the CSRR and RTZ
// descriptors of a voxel centre; a reduced field-of-view mask.
//
// Frames (docs/geometry.md): x forward, y left, z up, metres; azimuth
// θ = atan2(y, x) ∈ [-π, π), elevation φ = asin(z / r); pixel (u, v) from the
// image's top-left corner, θ = 0 at the centre column.
#include <cmath>
#include <cstdio>
#include <vector>

#include <sphereocc/geometry.hpp>
#include <sphereocc/grid.hpp>

namespace so = sphereocc;

int main() {
  const auto camera = so::erp_camera::spheriverse();  // 2496 x 512, φ ∈ [-0.815, π/2]

  std::printf("1. one point\n");
  const double x = 10, y = 2, z = -1;
  const so::spherical<double> s = so::xyz_to_spherical(x, y, z);
  const auto p = so::xyz_to_erp(camera, x, y, z);
  std::printf("   (%g, %g, %g) m: azimuth %.9f rad, elevation %.9f rad, range %.9f m\n", x, y, z, s.azimuth,
              s.elevation, s.range);
  std::printf("   pixel u %.6f, v %.6f, %s\n", p.u, p.v, p.valid ? "seen" : "not seen");

  // The span overload runs the same template on xsimd batches of floats.
  std::printf("2. a span of points, %zu float lanes (%s)\n", xsimd::batch<float>::size, xsimd::default_arch::name());
  const std::size_t n = 1000;
  std::vector<float> xs(n), ys(n), zs(n), us(n), vs(n);
  std::vector<std::uint8_t> seen(n);
  for (std::size_t i = 0; i < n; ++i) {  // a helix of radius 20 m around the sensor, from 30 m below it to 30 m above
    xs[i] = 20.0f * std::cos(0.1f * static_cast<float>(i));
    ys[i] = 20.0f * std::sin(0.1f * static_cast<float>(i));
    zs[i] = -30.0f + 0.06f * static_cast<float>(i);
  }
  so::xyz_to_erp<float>(camera, xs, ys, zs, us, vs, seen);
  std::size_t count = 0;
  for (const auto v : seen) count += v;
  for (std::size_t i : {0, 1, 999})
    std::printf("   point %zu: (%.6f, %.6f, %.6f) -> u %.4f, v %.4f\n", i, xs[i], ys[i], zs[i], us[i], vs[i]);
  std::printf("   %zu of %zu seen\n", count, n);

  std::printf("3. rays back from pixel centres\n");
  for (const auto& [u, v] : {std::pair{1248.5, 100.5}, std::pair{0.5, 300.5}, std::pair{2000.5, 511.5}}) {
    const so::xyz<double> ray = so::erp_to_ray(camera, u, v);                   // a unit vector
    const auto back = so::xyz_to_erp(camera, 7 * ray.x, 7 * ray.y, 7 * ray.z);  // any range gives the same pixel
    std::printf("   pixel (%.1f, %.1f): ray (%.9f, %.9f, %.9f), back at (%.6f, %.6f)\n", u, v, ray.x, ray.y, ray.z,
                back.u, back.v);
  }

  std::printf("4. descriptors of a voxel centre of the 200 x 200 x 16 grid\n");
  const so::occupancy_grid grid;
  const auto c = grid.voxel_centre({150, 120, 5});
  const so::descriptor_scaling scaling;  // x, y, ρ / 50 m; z from [-5, 3] m to [-1, 1]
  const auto csrr = so::xyz_to_csrr(scaling, c[0], c[1], c[2]);
  const auto rtz = so::xyz_to_rtz(scaling, c[0], c[1], c[2]);
  std::printf("   centre (%g, %g, %g) m\n", c[0], c[1], c[2]);
  std::printf("   CSRR [x, y, sin, cos, z, rho] = [%.9f, %.9f, %.9f, %.9f, %.9f, %.9f]\n", csrr[0], csrr[1], csrr[2],
              csrr[3], csrr[4], csrr[5]);
  std::printf("   RTZ [rho, z, sin, cos] = [%.9f, %.9f, %.9f, %.9f]\n", rtz[0], rtz[1], rtz[2], rtz[3]);

  std::printf("5. a reduced field of view: 180 deg horizontal, 76.7 deg vertical (the lower part)\n");
  const so::erp_camera small{72, 24, camera.phi_min, camera.phi_max};
  const auto mask = so::fov_mask(small, {180.0, 76.7});  // H x W, 1 = kept
  std::size_t kept = 0;
  for (std::int64_t i = 0; i < small.height; ++i) {
    std::printf("   ");
    for (std::int64_t j = 0; j < small.width; ++j) {
      kept += mask[i * small.width + j];
      std::putchar(mask[i * small.width + j] ? '#' : '.');
    }
    std::putchar('\n');
  }
  std::printf("   %zu of %zu pixels kept\n", kept, mask.size());
  return 0;
}
