// Orientations from yaw, pitch and roll, and rotation of ERP images.
//
// Frame: docs/spec.md §1, right-handed, x forward, y left, z up.
//   yaw    about +z, positive counter-clockwise seen from above: +x turns
//          toward +y, the direction of growing azimuth θ, so of growing u
//          (toward the right in the ERP image).
//   pitch  positive raises the forward axis: +x turns toward +z.
//   roll   about the forward axis, right-handed: +y turns toward +z.
// orientation(yaw, pitch, roll) = Rz(yaw) · Ry(−pitch) · Rx(roll): roll
// first, then pitch, then yaw, about the fixed axes; its columns are where
// the forward, left and up axes of the oriented frame point. Forward goes to
// (cos pitch cos yaw, cos pitch sin yaw, sin pitch), azimuth yaw and
// elevation pitch.
//
// Rotating an ERP image by R moves the content seen along direction d to
// direction R · d: output(d) = input(Rᵀ · d). A yaw of α alone shifts the
// image by α / 2π · W columns toward growing u.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sphereocc/spherical_image/detail/remap.hpp"
#include "sphereocc/spherical_image/erp_range.hpp"

namespace sphereocc {

// Returns: Rz(yaw) · Ry(−pitch) · Rx(roll), angles in radians.
// Throws std::invalid_argument when an angle is NaN or ±Inf.
inline Eigen::Matrix3d orientation(double yaw, double pitch, double roll) {
  if (!std::isfinite(yaw) || !std::isfinite(pitch) || !std::isfinite(roll))
    throw std::invalid_argument("orientation: yaw, pitch and roll must be finite, got " + std::to_string(yaw) + ", " +
                                std::to_string(pitch) + ", " + std::to_string(roll));
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  return (AngleAxisd(yaw, Vector3d::UnitZ()) * AngleAxisd(-pitch, Vector3d::UnitY()) *
          AngleAxisd(roll, Vector3d::UnitX()))
      .toRotationMatrix();
}

namespace detail {
// Throws std::invalid_argument unless r is a rotation within 1e-6.
inline void check_rotation(const Eigen::Matrix3d& r) {
  if (!r.allFinite() || !(r * r.transpose()).isIdentity(1e-6) || std::abs(r.determinant() - 1) > 1e-6)
    throw std::invalid_argument("rotate_erp: the matrix is not a rotation (orthonormal, determinant 1)");
}
}  // namespace detail

// Writes to `out` the ERP image `in` rotated by r (see the header), both of
// elevation range `range`; out may have another size than in (it is sampled
// at its own pixel centres). Pixels whose source direction lies outside the
// range are zeros.
// Precondition: in and out do not overlap.
// Throws std::invalid_argument when either image is empty, the channel counts
// differ, the range is invalid or r is not a rotation.
template <pixel_sample T>
void rotate_erp(image_view<const T> in, image_view<T> out, const Eigen::Matrix3d& r,
                image_interpolation mode = image_interpolation::bilinear, erp_range range = erp_range::full_sphere(),
                thread_pool& pool = default_pool()) {
  detail::check_view(in, "rotate_erp");
  detail::check_view(out, "rotate_erp");
  detail::check_channels(in, out, "rotate_erp");
  detail::check_rotation(r);
  const auto in_camera = range.camera(in.width, in.height), out_camera = range.camera(out.width, out.height);
  in_camera.validate();
  detail::remap(detail::erp_rays{out_camera, detail::rotation3::from(r.transpose())}, detail::erp_lookup{in_camera},
                detail::erp_source<T>(in, in_camera), out, mode, nullptr, pool);
}

// The same with r = orientation(yaw, pitch, roll), on full-sphere images.
template <pixel_sample T>
void rotate_erp(image_view<const T> in, image_view<T> out, double yaw, double pitch, double roll,
                image_interpolation mode = image_interpolation::bilinear) {
  rotate_erp(in, out, orientation(yaw, pitch, roll), mode);
}

}  // namespace sphereocc
