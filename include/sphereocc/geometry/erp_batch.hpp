// Projection of whole point sets: spans of x, y, z in (structure of
// arrays), or an Eigen 3 × N point set with an optional pose
// (geometry/point_set.hpp); spans of u, v and validity out. Conventions are
// those of geometry/erp.hpp.
//
// The work runs in full xsimd batches of the widest instruction set the
// translation unit is compiled for; the tail is padded into one more batch,
// so every element goes through the same instructions and the result does not
// depend on where an element sits in the span. Without SIMD
// (SPHEREOCC_HAS_SIMD == 0) it is a scalar loop over the same template.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>

#include "sphereocc/detail/simd.hpp"
#include "sphereocc/geometry/erp.hpp"
#include "sphereocc/geometry/point_set.hpp"

namespace sphereocc {

namespace detail {
inline void check_same_size(std::size_t n, std::initializer_list<std::size_t> sizes, const char* what) {
  for (auto s : sizes)
    if (s != n) throw std::invalid_argument(std::string(what) + ": spans differ in length");
}

// Projects every point with `camera`, in batches (or scalars), storing u, v, valid.
template <std::floating_point S>
void project_points(const erp_camera& camera, std::span<const S> x, std::span<const S> y, std::span<const S> z,
                    std::span<S> u, std::span<S> v, std::span<std::uint8_t> valid, const char* what) {
  const std::size_t n = x.size();
  check_same_size(n, {y.size(), z.size(), u.size(), v.size(), valid.size()}, what);
#if SPHEREOCC_HAS_SIMD
  using B = xsimd::batch<S>;
  constexpr std::size_t w = B::size;
  const erp_projector<B> k(camera);
  auto run = [&](const S* px, const S* py, const S* pz, S* pu, S* pv, std::uint8_t* pvalid) {
    const auto p = xyz_to_erp(k, B::load_unaligned(px), B::load_unaligned(py), B::load_unaligned(pz));
    p.u.store_unaligned(pu);
    p.v.store_unaligned(pv);
    // Masks to 0/1 integers, then narrowed by a fixed-length loop the compiler
    // vectorises: batch_bool's own store to bool goes lane by lane and cost a
    // third of the projection's time.
    using I = xsimd::as_integer_t<S>;
    alignas(64) I lanes[w];
    xsimd::to_int(xsimd::select(p.valid, B(1), B(0))).store_aligned(lanes);
    for (std::size_t l = 0; l < w; ++l) pvalid[l] = static_cast<std::uint8_t>(lanes[l]);
  };
  std::size_t i = 0;
  for (; i + w <= n; i += w) run(&x[i], &y[i], &z[i], &u[i], &v[i], &valid[i]);
  if (i < n) {
    const std::size_t rest = n - i;
    S bx[w] = {}, by[w] = {}, bz[w] = {}, bu[w], bv[w];
    std::uint8_t bvalid[w];
    std::copy_n(&x[i], rest, bx);
    std::copy_n(&y[i], rest, by);
    std::copy_n(&z[i], rest, bz);
    run(bx, by, bz, bu, bv, bvalid);
    std::copy_n(bu, rest, &u[i]);
    std::copy_n(bv, rest, &v[i]);
    std::copy_n(bvalid, rest, &valid[i]);
  }
#else
  const erp_projector<S> k(camera);
  for (std::size_t i = 0; i < n; ++i) {
    const auto p = xyz_to_erp(k, x[i], y[i], z[i]);
    u[i] = p.u;
    v[i] = p.v;
    valid[i] = p.valid;
  }
#endif
}
}  // namespace detail

// For every i: (u[i], v[i], valid[i]) = xyz_to_erp(camera, x[i], y[i], z[i]),
// valid as 0 or 1. Empty spans do nothing.
// Throws std::invalid_argument when the spans differ in length.
template <std::floating_point S>
void xyz_to_erp(const erp_camera& camera, std::span<const S> x, std::span<const S> y, std::span<const S> z,
                std::span<S> u, std::span<S> v, std::span<std::uint8_t> valid) {
  detail::project_points(camera, x, y, z, u, v, valid, "xyz_to_erp");
}

// The same as xyz_to_erp over spans, giving normalised coordinates s = (u / W, v / H).
template <std::floating_point S>
void xyz_to_erp_normalized(const erp_camera& camera, std::span<const S> x, std::span<const S> y, std::span<const S> z,
                           std::span<S> sx, std::span<S> sy, std::span<std::uint8_t> valid) {
  detail::project_points(normalized(camera), x, y, z, sx, sy, valid, "xyz_to_erp_normalized");
}

namespace detail {
// Projects the columns of `points`, mapped by `pose` when given, in blocks
// deinterleaved into structure-of-arrays scratch on the stack.
template <std::floating_point S>
void project_point_set(const erp_camera& camera, const pose3<S>* pose, points3_ref<S> points, std::span<S> u,
                       std::span<S> v, std::span<std::uint8_t> valid, const char* what) {
  const auto n = static_cast<std::size_t>(points.cols());
  check_same_size(n, {u.size(), v.size(), valid.size()}, what);
  constexpr std::size_t block = 512;
  S x[block], y[block], z[block];
  for (std::size_t begin = 0; begin < n; begin += block) {
    const std::size_t m = std::min(block, n - begin);
    for (std::size_t i = 0; i < m; ++i) {
      const auto c = static_cast<Eigen::Index>(begin + i);
      const Eigen::Matrix<S, 3, 1> p = pose ? Eigen::Matrix<S, 3, 1>(*pose * points.col(c)) : points.col(c);
      x[i] = p.x(), y[i] = p.y(), z[i] = p.z();
    }
    project_points(camera, std::span<const S>(x, m), std::span<const S>(y, m), std::span<const S>(z, m),
                   u.subspan(begin, m), v.subspan(begin, m), valid.subspan(begin, m), what);
  }
}
}  // namespace detail

// For every column i of the 3 × N point set: (u[i], v[i], valid[i]) =
// xyz_to_erp(camera, x, y, z), exactly as the span overload computes them.
// Throws std::invalid_argument when u, v or valid do not have N elements.
template <std::floating_point S>
void xyz_to_erp(const erp_camera& camera, points3_ref<S> points, std::span<S> u, std::span<S> v,
                std::span<std::uint8_t> valid) {
  detail::project_point_set<S>(camera, nullptr, points, u, v, valid, "xyz_to_erp");
}

// The same for points given in another frame a: each column is first mapped
// into the camera's frame by camera_from_a (p_cam = R p_a + t).
// NaN or ±Inf in the pose or a point gives valid = 0 for the points it reaches.
template <std::floating_point S>
void xyz_to_erp(const erp_camera& camera, const pose3<S>& camera_from_a, points3_ref<S> points, std::span<S> u,
                std::span<S> v, std::span<std::uint8_t> valid) {
  detail::project_point_set<S>(camera, &camera_from_a, points, u, v, valid, "xyz_to_erp");
}

// Returns: the 3 × N unit rays erp_to_ray(camera, u[i], v[i]) as columns.
// NaN or ±Inf coordinates give the ray erp_to_ray gives them (NaN components).
// Throws std::invalid_argument when u and v differ in length.
template <std::floating_point S>
points3<S> erp_to_rays(const erp_camera& camera, std::span<const S> u, std::span<const S> v) {
  detail::check_same_size(u.size(), {v.size()}, "erp_to_rays");
  points3<S> rays(3, static_cast<Eigen::Index>(u.size()));
  for (std::size_t i = 0; i < u.size(); ++i) {
    const auto r = erp_to_ray(camera, u[i], v[i]);
    rays.col(static_cast<Eigen::Index>(i)) << r.x, r.y, r.z;
  }
  return rays;
}

}  // namespace sphereocc
