// Projects a synthetic 128-beam LiDAR sweep into the Spheriverse ERP image and
// writes the image as a binary PPM, points coloured by range.
//
// The scene is a toy, enough to see the geometry: flat ground 1.8 m below the
// sensor, a round wall at 30 m and a ring of poles at 12 m.
// Usage: lidar_to_erp [out.ppm]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <span>
#include <vector>

#include <sphereocc/sphereocc.hpp>

namespace {

using namespace sphereocc;

// Distance along unit ray d to the first surface of the toy scene.
double cast(const xyz<double>& d) {
  double t = std::numeric_limits<double>::infinity();
  if (d.z < 0) t = -1.8 / d.z;
  const double rho = std::hypot(d.x, d.y);
  if (rho > 0) t = std::min(t, 30.0 / rho);
  for (int k = 0; k < 12; ++k) {  // poles of radius 0.3 m on a 12 m circle
    const double a = k * std::numbers::pi / 6, cx = 12 * std::cos(a), cy = 12 * std::sin(a);
    // |t·d_xy − c|² = 0.09, the nearer root.
    const double b = d.x * cx + d.y * cy, c = cx * cx + cy * cy - 0.09, disc = b * b - rho * rho * c;
    if (rho > 0 && disc >= 0) {
      const double hit = (b - std::sqrt(disc)) / (rho * rho);
      if (hit > 0 && std::abs(hit * d.z) < 4) t = std::min(t, hit);
    }
  }
  return t;
}

// A blue → green → red ramp over [0, 30] m.
void colour(double range, unsigned char* rgb) {
  const double s = std::clamp(range / 30.0, 0.0, 1.0);
  rgb[0] = static_cast<unsigned char>(255 * std::clamp(2 * s - 1, 0.0, 1.0));
  rgb[1] = static_cast<unsigned char>(255 * (1 - std::abs(2 * s - 1)));
  rgb[2] = static_cast<unsigned char>(255 * std::clamp(1 - 2 * s, 0.0, 1.0));
}

}  // namespace

int main(int argc, char** argv) {
  const char* out = argc > 1 ? argv[1] : "lidar_erp.ppm";
  const sim::lidar_pattern lidar;
  const auto camera = erp_camera::spheriverse();

  std::vector<float> x, y, z, range;
  for (const auto& d : lidar.directions()) {
    const double t = cast(d);
    x.push_back(static_cast<float>(t * d.x));
    y.push_back(static_cast<float>(t * d.y));
    z.push_back(static_cast<float>(t * d.z));
    range.push_back(static_cast<float>(t));
  }
  std::vector<float> u(x.size()), v(x.size());
  std::vector<std::uint8_t> valid(x.size());

  // Timed over as many sweeps as fit in 0.2 s, at least one.
  int repeats = 0;
  const auto start = std::chrono::steady_clock::now();
  do {
    xyz_to_erp<float>(camera, x, y, z, u, v, valid);
    ++repeats;
  } while (std::chrono::steady_clock::now() - start < std::chrono::milliseconds(200));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / repeats;

  const auto w = static_cast<std::size_t>(camera.width), h = static_cast<std::size_t>(camera.height);
  std::vector<unsigned char> image(w * h * 3, 0);
  std::size_t seen = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!valid[i]) continue;
    ++seen;
    const auto col = static_cast<std::size_t>(u[i]), row = static_cast<std::size_t>(v[i]);
    colour(range[i], &image[(row * w + col) * 3]);
  }
  std::ofstream file(out, std::ios::binary);
  file << "P6\n" << w << ' ' << h << "\n255\n";
  file.write(reinterpret_cast<const char*>(image.data()), static_cast<std::streamsize>(image.size()));
  if (!file) {
    std::fprintf(stderr, "lidar_to_erp: cannot write %s\n", out);
    return 1;
  }
  std::printf("projected %zu LiDAR points (%zu beams x %zu columns) into a %zu x %zu ERP image\n", x.size(),
              lidar.beams, lidar.columns(), w, h);
  std::printf("  %zu points in the camera's field of view\n", seen);
  std::printf("  projection: %.3f ms per sweep, %.1f million points/s (one thread)\n", seconds * 1e3,
              static_cast<double>(x.size()) / seconds / 1e6);
  std::printf("  wrote %s\n", out);
  return 0;
}
