// Cubemaps: six 90° perspective faces of the sphere, to and from ERP images.
//
// Faces, in py360convert's order and names F R B L U D, are the perspective
// views of perspective.hpp (square, 90° × 90°) with these orientations:
//   F front  yaw 0,     pitch 0     looks along +x (θ = 0, the ERP centre)
//   R right  yaw π/2,   pitch 0     looks along +y (θ = π/2), the face to the
//                                   right of F in the ERP image
//   B back   yaw π,     pitch 0     looks along −x
//   L left   yaw −π/2,  pitch 0     looks along −y (θ = −π/2)
//   U up     yaw 0,     pitch π/2   looks along +z; its bottom edge meets F's top
//   D down   yaw 0,     pitch −π/2  looks along −z; its top edge meets F's bottom
// So each face looks as its region of the ERP image does, the horizontal
// faces upright, U and D with F's side toward F. (R and L are named after
// their place in the ERP image; docs/spec.md §1 has θ grow toward +y, the
// vehicle's left.)
// Layouts (as py360convert names them):
//   horizon  one n × 6n image, faces F R B L U D from left to right;
//   dice     one 4n × 3n cross: U above F, then L F R B in the middle row,
//            D below F; the six other cells are zeros;
//   list     six n × n images in the order F R B L U D;
//   dict     six images by face name (cube_face, or the letters F R B L U D).
// Sampling a face near its edge continues on the neighbouring face: a tap
// beyond the edge reads the neighbour's pixel nearest to the tap's ray.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "sphereocc/core/enum_names.hpp"
#include "sphereocc/spherical_image/detail/remap.hpp"
#include "sphereocc/spherical_image/erp_range.hpp"
#include "sphereocc/spherical_image/perspective.hpp"

namespace sphereocc {

enum class cube_face { front, right, back, left, up, down };

// The faces in layout order F R B L U D.
inline constexpr std::array<cube_face, 6> cube_faces = {cube_face::front, cube_face::right, cube_face::back,
                                                        cube_face::left,  cube_face::up,    cube_face::down};

// Returns: the face's letter, F R B L U or D.
constexpr char face_letter(cube_face f) { return "FRBLUD"[static_cast<int>(f)]; }

// Returns: the face of letter F R B L U or D.
// Throws std::invalid_argument for any other letter.
inline cube_face face_from_letter(char letter) {
  for (auto f : cube_faces)
    if (face_letter(f) == letter) return f;
  throw std::invalid_argument(std::string("cube_face: unknown letter '") + letter + "' (F R B L U D)");
}

enum class cube_layout { horizon, dice, list, dict };

constexpr auto enum_names(cube_layout) {
  using namespace std::string_view_literals;
  return std::array{std::pair{cube_layout::horizon, "horizon"sv}, std::pair{cube_layout::dice, "dice"sv},
                    std::pair{cube_layout::list, "list"sv}, std::pair{cube_layout::dict, "dict"sv}};
}

inline std::string to_string(cube_layout l) {
  if (const auto name = name_of(l); !name.empty()) return std::string(name);
  return "cube_layout(" + std::to_string(static_cast<int>(l)) + ")";
}

// Throws std::invalid_argument for a name other than horizon, dice, list, dict.
inline cube_layout cube_layout_from_string(std::string_view name) {
  if (const auto l = enum_from_name<cube_layout>(name)) return *l;
  throw std::invalid_argument("cube_layout: unknown name '" + std::string(name) + "' (" +
                              enum_name_list<cube_layout>() + ")");
}

// Returns: the perspective view of face f at n × n pixels (see the header).
inline perspective_camera face_camera(cube_face f, std::size_t n) {
  constexpr double q = std::numbers::pi / 2;
  constexpr double yaw[] = {0, q, 2 * q, -q, 0, 0}, pitch[] = {0, 0, 0, 0, q, -q};
  const auto i = static_cast<std::size_t>(f);
  return {n, n, q, q, yaw[i], pitch[i], 0};
}

// Returns: the (column, row) of face f's cell in the dice layout, in faces.
constexpr std::array<std::size_t, 2> dice_cell(cube_face f) {
  constexpr std::size_t column[] = {1, 2, 3, 0, 1, 1}, row[] = {1, 1, 1, 1, 0, 2};
  return {column[static_cast<int>(f)], row[static_cast<int>(f)]};
}

// Returns: the six faces (in F R B L U D order) as windows of one image in
// the horizon (n × 6n) or dice (4n × 3n) layout.
// Throws std::invalid_argument for the list and dict layouts (six images,
// not one) and when the image's size is not that of the layout.
template <pixel_sample T>
std::array<image_view<T>, 6> cube_face_views(image_view<T> image, cube_layout layout) {
  std::size_t n = 0;
  bool fits = false;
  if (layout == cube_layout::horizon) {
    n = image.height;
    fits = n > 0 && image.width == 6 * n;
  } else if (layout == cube_layout::dice) {
    n = image.height / 3;
    fits = n > 0 && image.height == 3 * n && image.width == 4 * n;
  } else {
    throw std::invalid_argument("cube_face_views: the " + to_string(layout) + " layout is six images, not one");
  }
  if (!fits)
    throw std::invalid_argument("cube_face_views: a " + std::to_string(image.width) + "x" +
                                std::to_string(image.height) + " image is not a " + to_string(layout) + " cubemap");
  std::array<image_view<T>, 6> faces;
  for (auto f : cube_faces) {
    const auto i = static_cast<std::size_t>(f);
    const auto cell = layout == cube_layout::horizon ? std::array<std::size_t, 2>{i, 0} : dice_cell(f);
    faces[i] = image.window(cell[1] * n, cell[0] * n, n, n);
  }
  return faces;
}

namespace detail {

// Lookup in a cubemap: the face the ray leaves the cube through (the largest
// |component|; ties go to x, then y) and the point on it.
struct cube_lookup {
  float n;

  template <class B>
  struct at {
    B n_half;
    explicit at(const cube_lookup& s) : n_half(s.n / 2) {}
    source_point<B> operator()(const xyz<B>& d) const {
      using std::abs;
      const B ax = abs(d.x), ay = abs(d.y), az = abs(d.z), zero(0), half(0.5f), one(1);
      const auto is_x = ax >= ay && ax >= az;
      const auto is_y = !is_x && ay >= az;
      // (forward, a, b) of face f: c = R_fᵀ d gives a = c.y / c.x, b = −c.z / c.x.
      const B forward = select(is_x, ax, select(is_y, ay, az));
      const B a = select(is_x, select(d.x > zero, d.y, -d.y), select(is_y, select(d.y > zero, -d.x, d.x), d.y));
      const B b = select(is_x || is_y, -d.z, select(d.z > zero, d.x, -d.x));
      const B face = select(is_x, select(d.x > zero, B(0), B(2)),
                            select(is_y, select(d.y > zero, B(1), B(3)), select(d.z > zero, B(4), B(5))));
      const auto covered = forward > zero && is_finite(forward);
      const B inv = one / select(covered, forward, one);
      return {select(covered, (a * inv + one) * n_half - half, zero),
              select(covered, (b * inv + one) * n_half - half, zero), select(covered, face, zero),
              select(covered, one, zero)};
    }
  };
};

// Taps of a cubemap: beyond a face's edge, the nearest pixel of the face the
// tap's ray meets.
template <class T>
struct cube_source {
  std::array<image_view<const T>, 6> faces;
  std::int64_t n;
  std::array<rotation3, 6> to_world;

  explicit cube_source(const std::array<image_view<const T>, 6>& f)
      : faces(f), n(static_cast<std::int64_t>(f[0].width)) {
    for (auto face : cube_faces)
      to_world[static_cast<std::size_t>(face)] = rotation3::from(face_camera(face, 1).rotation());
  }

  bool inside(int, std::int64_t r0, std::int64_t c0, int k) const {
    return r0 >= 0 && c0 >= 0 && r0 + k <= n && c0 + k <= n;
  }
  const T* direct(int face, std::int64_t r, std::int64_t c) const {
    return faces[static_cast<std::size_t>(face)].pixel(static_cast<std::size_t>(r), static_cast<std::size_t>(c));
  }
  const T* tap(int face, std::int64_t r, std::int64_t c) const {
    if (inside(face, r, c, 1)) return direct(face, r, c);
    const float scale = 2.0f / static_cast<float>(n);
    const float a = (static_cast<float>(c) + 0.5f) * scale - 1, b = (static_cast<float>(r) + 0.5f) * scale - 1;
    const auto p = cube_lookup::at<float>(cube_lookup{static_cast<float>(n)})(
        to_world[static_cast<std::size_t>(face)](xyz<float>{1, a, -b}));
    auto nearest = [&](float q) {
      return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(q + 0.5f)), 0, n - 1);
    };
    return direct(static_cast<int>(p.face), nearest(p.y), nearest(p.x));
  }
};

template <class T>
void check_faces(const std::array<image_view<T>, 6>& faces, const char* what) {
  for (const auto& f : faces) {
    check_view(f, what);
    if (f.width != faces[0].width || f.height != faces[0].width || f.channels != faces[0].channels)
      throw std::invalid_argument(std::string(what) + ": faces must be square, of one size and channel count");
  }
}

}  // namespace detail

// Writes the six faces (F R B L U D order, n × n each) of the ERP image `in`
// of elevation range `range`; zeros where a face's ray leaves the range.
// Throws std::invalid_argument when an image is empty, the faces are not
// square or differ in size, the channel counts differ, or the range is
// invalid.
template <pixel_sample T>
void erp_to_cube(image_view<const T> in, const std::array<image_view<T>, 6>& faces,
                 image_interpolation mode = image_interpolation::bilinear, erp_range range = erp_range::full_sphere(),
                 thread_pool& pool = default_pool()) {
  detail::check_view(in, "erp_to_cube");
  detail::check_faces(faces, "erp_to_cube");
  detail::check_channels(in, faces[0], "erp_to_cube");
  const auto camera = range.camera(in.width, in.height);
  camera.validate();
  for (auto f : cube_faces) {
    const auto& face = faces[static_cast<std::size_t>(f)];
    const auto view = face_camera(f, face.width);
    detail::remap(detail::perspective_rays(view, view.rotation()), detail::erp_lookup{camera},
                  detail::erp_source<T>(in, camera), face, mode, nullptr, pool);
  }
}

// Writes to the ERP image `out` of elevation range `range` the sphere the six
// faces show (F R B L U D order).
// Throws std::invalid_argument as erp_to_cube.
template <pixel_sample T>
void cube_to_erp(const std::array<image_view<const T>, 6>& faces, image_view<T> out,
                 image_interpolation mode = image_interpolation::bilinear, erp_range range = erp_range::full_sphere(),
                 thread_pool& pool = default_pool()) {
  detail::check_faces(faces, "cube_to_erp");
  detail::check_view(out, "cube_to_erp");
  detail::check_channels(faces[0], out, "cube_to_erp");
  const auto camera = range.camera(out.width, out.height);
  camera.validate();
  detail::remap(detail::erp_rays{camera, {}}, detail::cube_lookup{static_cast<float>(faces[0].width)},
                detail::cube_source<T>(faces), out, mode, nullptr, pool);
}

}  // namespace sphereocc
