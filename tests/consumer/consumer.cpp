// A program a user of sphereocc would write: include the umbrella header and
// project one point. Exits non-zero if the projection is wrong.
#include <cmath>
#include <cstdio>

#include <sphereocc/sphereocc.hpp>

int main() {
  const auto camera = sphereocc::erp_camera::spheriverse();
  // Straight ahead on the horizon: the centre column, row φ_max / FoV · H.
  const auto p = sphereocc::xyz_to_erp(camera, 10.0, 0.0, 0.0);
  const double v = camera.phi_max / camera.vertical_fov() * static_cast<double>(camera.height);
  std::printf("u = %.6f, v = %.6f\n", p.u, p.v);
  return p.valid && std::abs(p.u - 0.5 * static_cast<double>(camera.width)) < 1e-9 &&
                 std::abs(p.v - v) < 1e-9
             ? 0
             : 1;
}
