// Perspective (pinhole) views of an ERP image, and their way back.
//
// A view is oriented by orientation(yaw, pitch, roll) of rotation.hpp: it
// looks along its forward axis, which points at azimuth yaw and elevation
// pitch. Its image keeps the ERP image's handedness, so a view looks as the
// same region of the ERP image does (as in py360convert): columns grow toward
// the view's +y axis (growing θ, like ERP columns), rows toward its −z axis
// (down). Roll turns the view about its forward axis, its +y axis (the way
// columns grow) toward its up axis.
// Pixel (row i, column j) has its centre at (j + 0.5, i + 0.5) and the ray,
// in the view's frame,
//   (1, a, −b),  a = (2 (j + 0.5) / w − 1) · tan(h_fov / 2),
//               b = (2 (i + 0.5) / h − 1) · tan(v_fov / 2),
// so the image spans exactly h_fov × v_fov between its outer edges.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>

#include "sphereocc/spherical_image/detail/remap.hpp"
#include "sphereocc/spherical_image/erp_range.hpp"
#include "sphereocc/spherical_image/rotation.hpp"

namespace sphereocc {

// A perspective view: size, fields of view and orientation (radians).
// Invariant (checked by validate()): width, height > 0; fields of view in
// (0, π); angles finite.
struct perspective_camera {
  std::size_t width = 1024;
  std::size_t height = 1024;
  double h_fov = std::numbers::pi / 2;
  double v_fov = std::numbers::pi / 2;
  double yaw = 0;
  double pitch = 0;
  double roll = 0;

  // Throws std::invalid_argument when the invariant does not hold.
  void validate() const {
    if (width == 0 || height == 0)
      throw std::invalid_argument("perspective_camera: size " + std::to_string(width) + "x" + std::to_string(height) +
                                  " is not positive");
    for (double fov : {h_fov, v_fov})
      if (!(fov > 0 && fov < std::numbers::pi))
        throw std::invalid_argument("perspective_camera: field of view " + std::to_string(fov) +
                                    " rad is outside (0, pi)");
    (void)rotation();
  }
  // Returns: orientation(yaw, pitch, roll), the view's axes in the world.
  Eigen::Matrix3d rotation() const { return orientation(yaw, pitch, roll); }
};

namespace detail {

// Rays of a perspective view's pixels (see the header), turned by `rotation`.
struct perspective_rays {
  float su, sv, tan_h, tan_v;  // a = u · su − tan_h, b = v · sv − tan_v
  rotation3 rotation;

  perspective_rays(const perspective_camera& c, const Eigen::Matrix3d& r)
      : su(static_cast<float>(2 * std::tan(c.h_fov / 2) / static_cast<double>(c.width))),
        sv(static_cast<float>(2 * std::tan(c.v_fov / 2) / static_cast<double>(c.height))),
        tan_h(static_cast<float>(std::tan(c.h_fov / 2))),
        tan_v(static_cast<float>(std::tan(c.v_fov / 2))),
        rotation(rotation3::from(r)) {}

  template <class B>
  struct at {
    B su, sv, tan_h, tan_v;
    rotation3 r;
    explicit at(const perspective_rays& s) : su(s.su), sv(s.sv), tan_h(s.tan_h), tan_v(s.tan_v), r(s.rotation) {}
    xyz<B> operator()(B u, B v) const { return r(xyz<B>{B(1), u * su - tan_h, tan_v - v * sv}); }
  };
};

// Lookup in a perspective view: covered where the ray points ahead of the view
// and meets its image inside [0, w) × [0, h).
struct perspective_lookup {
  float width, height, half_w_per_tan, half_h_per_tan;
  rotation3 to_view;  // Rᵀ: world → view frame

  explicit perspective_lookup(const perspective_camera& c)
      : width(static_cast<float>(c.width)),
        height(static_cast<float>(c.height)),
        half_w_per_tan(static_cast<float>(static_cast<double>(c.width) / (2 * std::tan(c.h_fov / 2)))),
        half_h_per_tan(static_cast<float>(static_cast<double>(c.height) / (2 * std::tan(c.v_fov / 2)))),
        to_view(rotation3::from(c.rotation().transpose())) {}

  template <class B>
  struct at {
    B width, height, kw, kh;
    rotation3 r;
    explicit at(const perspective_lookup& s)
        : width(s.width), height(s.height), kw(s.half_w_per_tan), kh(s.half_h_per_tan), r(s.to_view) {}
    source_point<B> operator()(const xyz<B>& d) const {
      const auto c = r(d);
      const B zero(0), half(0.5f);
      const auto ahead = c.x > zero;
      const B inv = B(1) / select(ahead, c.x, B(1));
      // u = (a / tan_h + 1) · w / 2 with a = c.y / c.x; likewise v with b = −c.z / c.x.
      const B u = c.y * inv * kw + width * half, v = height * half - c.z * inv * kh;
      const auto covered = ahead && u >= zero && u < width && v >= zero && v < height;
      return {select(covered, u - half, zero), select(covered, v - half, zero), zero, select(covered, B(1), zero)};
    }
  };
};

}  // namespace detail

// Writes to `out` the perspective view `view` of the ERP image `in` of
// elevation range `range`; view.width and view.height must be out's size.
// Pixels whose ray leaves the range are zeros.
// Throws std::invalid_argument when an image is empty, the channel counts or
// the view's size and out's differ, or the view or range is invalid.
template <pixel_sample T>
void erp_to_perspective(image_view<const T> in, image_view<T> out, const perspective_camera& view,
                        image_interpolation mode = image_interpolation::bilinear,
                        erp_range range = erp_range::full_sphere(), thread_pool& pool = default_pool()) {
  detail::check_view(in, "erp_to_perspective");
  detail::check_view(out, "erp_to_perspective");
  detail::check_channels(in, out, "erp_to_perspective");
  view.validate();
  if (out.width != view.width || out.height != view.height)
    throw std::invalid_argument("erp_to_perspective: the view is " + std::to_string(view.width) + "x" +
                                std::to_string(view.height) + ", the output image " + std::to_string(out.width) + "x" +
                                std::to_string(out.height));
  const auto camera = range.camera(in.width, in.height);
  camera.validate();
  detail::remap(detail::perspective_rays(view, view.rotation()), detail::erp_lookup{camera},
                detail::erp_source<T>(in, camera), out, mode, nullptr, pool);
}

// Writes to the ERP image `out` of elevation range `range` the perspective
// image `in` seen by `view` (of in's size), zeros where the view does not
// see; covered, when not empty, receives out.width · out.height bytes, 1
// where the view sees the pixel centre's ray and 0 elsewhere.
// Throws std::invalid_argument as erp_to_perspective, and when covered is
// neither empty nor of out's pixel count.
template <pixel_sample T>
void perspective_to_erp(image_view<const T> in, const perspective_camera& view, image_view<T> out,
                        std::span<std::uint8_t> covered = {}, image_interpolation mode = image_interpolation::bilinear,
                        erp_range range = erp_range::full_sphere(), thread_pool& pool = default_pool()) {
  detail::check_view(in, "perspective_to_erp");
  detail::check_view(out, "perspective_to_erp");
  detail::check_channels(in, out, "perspective_to_erp");
  view.validate();
  if (in.width != view.width || in.height != view.height)
    throw std::invalid_argument("perspective_to_erp: the view is " + std::to_string(view.width) + "x" +
                                std::to_string(view.height) + ", the input image " + std::to_string(in.width) + "x" +
                                std::to_string(in.height));
  if (!covered.empty() && covered.size() != out.width * out.height)
    throw std::invalid_argument("perspective_to_erp: the mask has " + std::to_string(covered.size()) + " bytes for " +
                                std::to_string(out.width * out.height) + " pixels");
  const auto camera = range.camera(out.width, out.height);
  camera.validate();
  detail::remap(detail::erp_rays{camera, {}}, detail::perspective_lookup(view), detail::planar_source<T>{in}, out, mode,
                covered.empty() ? nullptr : covered.data(), pool);
}

}  // namespace sphereocc
