// The Eigen entry points of geometry (geometry/point_set.hpp,
// geometry/erp_batch.hpp): a 3 × N point set gives exactly what the span
// overload gives, whatever its strides; a pose is checked against the
// long-double oracle; rays back from pixels against erp_to_ray.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "geometry/reference.hpp"
#include "sphereocc/geometry/erp_batch.hpp"
#include "sphereocc/geometry/point_set.hpp"

using namespace sphereocc;
using test::ld;

namespace {

template <class S>
points3<S> as_columns(const test::point_set<S>& p) {
  points3<S> m(3, static_cast<Eigen::Index>(p.size()));
  for (std::size_t i = 0; i < p.size(); ++i) m.col(static_cast<Eigen::Index>(i)) << p.x[i], p.y[i], p.z[i];
  return m;
}

template <class S>
struct projected {
  std::vector<S> u, v;
  std::vector<std::uint8_t> valid;
  explicit projected(std::size_t n) : u(n), v(n), valid(n) {}
};

// A pose from a fixed seed: a random unit quaternion and a translation of up to 20 m.
template <class S>
pose3<S> random_pose(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss;
  Eigen::Quaterniond q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
  q.normalize();
  pose3<double> t = pose3<double>::Identity();
  t.translate(Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)) * 10.0);
  t.rotate(q);
  return t.cast<S>();
}

}  // namespace

TEMPLATE_TEST_CASE("xyz_to_erp over an Eigen point set equals the span overload bit for bit", "[point_set]", float,
                   double) {
  using S = TestType;
  const auto camera = erp_camera::spheriverse();
  // Lengths around the block and batch sizes, adversarial points included.
  for (const std::size_t n : {0, 1, 15, 511, 512, 513, 2000}) {
    auto p = test::random_points<S>(n, 7 + n);
    const auto odd = test::adversarial_points<S>();
    for (std::size_t i = 0; i < odd.size() && p.size() < n + 300; ++i) p.push(odd.x[i], odd.y[i], odd.z[i]);
    const auto m = as_columns(p);
    projected<S> want(p.size()), packed(p.size()), strided(p.size());
    xyz_to_erp<S>(camera, p.x, p.y, p.z, want.u, want.v, want.valid);
    xyz_to_erp<S>(camera, m, packed.u, packed.v, packed.valid);
    // The top rows of a 4 × N cloud (x, y, z, intensity): outer stride 4, read in place.
    Eigen::Matrix<S, 4, Eigen::Dynamic> cloud(4, m.cols());
    cloud.template topRows<3>() = m;
    cloud.row(3).setConstant(S(0.5));
    xyz_to_erp<S>(camera, cloud.template topRows<3>(), strided.u, strided.v, strided.valid);
    INFO("n = " << p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      INFO("point " << i << " (" << p.x[i] << ", " << p.y[i] << ", " << p.z[i] << ")");
      REQUIRE(packed.valid[i] == want.valid[i]);
      REQUIRE(strided.valid[i] == want.valid[i]);
      if (!want.valid[i]) continue;
      REQUIRE(packed.u[i] == want.u[i]);
      REQUIRE(packed.v[i] == want.v[i]);
      REQUIRE(strided.u[i] == want.u[i]);
      REQUIRE(strided.v[i] == want.v[i]);
    }
  }
}

TEMPLATE_TEST_CASE("xyz_to_erp with a pose matches the long-double oracle", "[point_set]", float, double) {
  using S = TestType;
  const auto camera = erp_camera::spheriverse();
  const auto p = test::random_points<S>(3000, 11);
  const auto m = as_columns(p);
  for (const std::uint64_t seed : {1, 2, 3}) {
    const auto pose = random_pose<S>(seed);
    projected<S> got(p.size());
    xyz_to_erp<S>(camera, pose, m, got.u, got.v, got.valid);
    const Eigen::Matrix<ld, 4, 4> t = pose.matrix().template cast<ld>();
    // The transform itself rounds in S: its error, relative to the point's
    // distance from the camera, bounds the angle error it causes.
    const ld eps = std::numeric_limits<S>::epsilon();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Eigen::Matrix<ld, 4, 1> q = t * Eigen::Matrix<ld, 4, 1>(p.x[i], p.y[i], p.z[i], 1);
      const ld r = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
      const ld scale = std::abs(t(0, 3)) + std::abs(t(1, 3)) + std::abs(t(2, 3)) +
                       std::sqrt(ld(p.x[i]) * p.x[i] + ld(p.y[i]) * p.y[i] + ld(p.z[i]) * p.z[i]);
      const ld angle_bound = 8 * eps * scale / r;  // radians
      const auto ref = test::reference_erp(camera, q[0], q[1], q[2]);
      INFO("seed " << seed << " point " << i);
      const ld v_bound = max_xyz_to_erp_error_px<S> + angle_bound * camera.height / (camera.phi_max - camera.phi_min);
      // Points whose oracle pixel sits within the bound of the edge may go either way.
      if (std::abs(ref.v) < v_bound || std::abs(ref.v - camera.height) < v_bound) continue;
      const bool in_view = ref.v > 0 && ref.v < camera.height;
      REQUIRE(bool(got.valid[i]) == in_view);
      if (!in_view) continue;
      const ld du = std::abs(ld(got.u[i]) - ref.u);
      const ld u_error = std::min(du, camera.width - du);  // across the seam
      // Near the poles the azimuth of a nearly vertical ray is ill-conditioned.
      const ld rho = std::sqrt(q[0] * q[0] + q[1] * q[1]);
      if (rho > 1e-3L * r)
        REQUIRE(u_error <= max_xyz_to_erp_error_px<S> + angle_bound * r / rho * camera.width / (2 * test::pi_ld));
      REQUIRE(std::abs(ld(got.v[i]) - ref.v) <= v_bound);
    }
  }
}

TEMPLATE_TEST_CASE("xyz_to_erp with a non-finite pose marks every point invalid", "[point_set]", float, double) {
  using S = TestType;
  const auto m = as_columns(test::random_points<S>(100, 5));
  for (const S bad : {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity()}) {
    pose3<S> pose = pose3<S>::Identity();
    pose.translation().x() = bad;
    projected<S> got(100);
    xyz_to_erp<S>(erp_camera::spheriverse(), pose, m, got.u, got.v, got.valid);
    for (const auto ok : got.valid) REQUIRE(ok == 0);
  }
}

TEMPLATE_TEST_CASE("Eigen xyz_to_erp rejects spans of the wrong length", "[point_set]", float, double) {
  using S = TestType;
  const points3<S> m = points3<S>::Zero(3, 4);
  std::vector<S> u(4), v(3);
  std::vector<std::uint8_t> valid(4);
  REQUIRE_THROWS_AS(xyz_to_erp<S>(erp_camera::spheriverse(), m, u, v, valid), std::invalid_argument);
  REQUIRE_THROWS_AS(erp_to_rays<S>(erp_camera::spheriverse(), u, v), std::invalid_argument);
}

TEMPLATE_TEST_CASE("erp_to_rays gives erp_to_ray of every pixel, NaN for NaN", "[point_set]", float, double) {
  using S = TestType;
  const auto camera = erp_camera::spheriverse();
  std::mt19937_64 rng(3);
  // Pixel centres and between them, half a pixel away from the poles and the seam (as erp_test).
  std::uniform_real_distribution<double> uu(0.5, camera.width - 0.5), vv(0.5, camera.height - 0.5);
  std::vector<S> u, v;
  for (int i = 0; i < 500; ++i) u.push_back(S(uu(rng))), v.push_back(S(vv(rng)));
  u.push_back(std::numeric_limits<S>::quiet_NaN()), v.push_back(S(1));
  const auto rays = erp_to_rays<S>(camera, u, v);
  REQUIRE(rays.cols() == static_cast<Eigen::Index>(u.size()));
  for (std::size_t i = 0; i + 1 < u.size(); ++i) {
    const auto r = erp_to_ray(camera, u[i], v[i]);
    const auto c = static_cast<Eigen::Index>(i);
    REQUIRE(rays(0, c) == r.x);
    REQUIRE(rays(1, c) == r.y);
    REQUIRE(rays(2, c) == r.z);
    // And back: the ray projects to its pixel.
    const auto back = xyz_to_erp(camera, rays(0, c), rays(1, c), rays(2, c));
    REQUIRE(std::abs(back.u - u[i]) <= max_erp_roundtrip_error_px<S>);
    REQUIRE(std::abs(back.v - v[i]) <= max_erp_roundtrip_error_px<S>);
  }
  REQUIRE(std::isnan(rays(0, rays.cols() - 1)));
  REQUIRE(erp_to_rays<S>(camera, {}, {}).cols() == 0);
}
