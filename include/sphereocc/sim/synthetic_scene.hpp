// A synthetic outdoor scene: a ground plane with labelled surface patches
// plus solid primitives, each carrying a unified class id 1..9 (docs/spec.md §6).
//
// Frame: the LiDAR frame of geometry/spherical.hpp (x forward, y left, z up,
// metres) with its origin at the sensor. By default the LiDAR and the ERP
// camera share that origin (our choice: the paper calibrates the camera to the
// LiDAR; a common centre makes a point's pixel exact); sim/sweep.hpp and
// sim/render.hpp also take other poses. The ground is the plane
// z = −sensor_height (1.8 m by default), so the scene lies mostly inside
// docs/spec.md §3's grid range [−50, 50]² × [−5, 3], whose top is 4.8 m above ground.
//
// Primitives, unit shapes scaled by their half extents (hx, hy, hz) along
// their own axes, rotated by `yaw` (radians, counter-clockwise seen from
// above) about z and moved to `centre`:
// - box:       the cube [−1, 1]³,
// - cylinder:  x² + y² ≤ 1, |z| ≤ 1 (vertical axis),
// - ellipsoid: the unit ball.
// Ground patches are yaw-rotated rectangles on the ground; a ground point
// takes the label of the last patch containing it, else ground_label.
// sim/scene.hpp generates such scenes from a seed.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sphereocc/core/enum_names.hpp"
#include "sphereocc/geometry/spherical.hpp"
#include "sphereocc/taxonomy/scene_taxonomy.hpp"
#include "sphereocc/taxonomy/semantic_hierarchy.hpp"

namespace sphereocc::sim {

// The unified class ids (docs/spec.md §6), looked up by name in the taxonomy's table.
namespace classes {
namespace detail {
constexpr std::uint8_t id(std::string_view name) {
  const auto id = unified_class_by_name(name);
  if (!id) throw std::invalid_argument("sim::classes: no unified class is named " + std::string(name));
  return static_cast<std::uint8_t>(*id);
}
}  // namespace detail
inline constexpr std::uint8_t pedestrian = detail::id("Pedestrian");
inline constexpr std::uint8_t vehicle = detail::id("Vehicle");
inline constexpr std::uint8_t cyclist = detail::id("Cyclist");
inline constexpr std::uint8_t building = detail::id("Building");
inline constexpr std::uint8_t vegetation = detail::id("Vegetation");
inline constexpr std::uint8_t pole_barrier = detail::id("Pole & Barrier");
inline constexpr std::uint8_t road = detail::id("Road");
inline constexpr std::uint8_t surface = detail::id("Surface");
inline constexpr std::uint8_t other = detail::id("Other");
}  // namespace classes

// The five major categories; scene_kind_category gives the taxonomy's id.
enum class scene_kind { urban, expressway, functional, structural, rural };

inline constexpr std::array<scene_kind, 5> scene_kinds{
    scene_kind::urban, scene_kind::expressway, scene_kind::functional, scene_kind::structural, scene_kind::rural};

// Our names, lower case, the command line's spelling.
constexpr auto enum_names(scene_kind) {
  using namespace std::string_view_literals;
  return std::array{std::pair{scene_kind::urban, "urban"sv}, std::pair{scene_kind::expressway, "expressway"sv},
                    std::pair{scene_kind::functional, "functional"sv},
                    std::pair{scene_kind::structural, "structural"sv}, std::pair{scene_kind::rural, "rural"sv}};
}

// Returns: the id of the kind's major category in taxonomy/scene_taxonomy.hpp.
constexpr int scene_kind_category(scene_kind k) {
  constexpr std::array<std::string_view, 5> short_names{"Urban", "Expre.", "Funct.", "Struc.", "Rural"};
  const auto category = scene_category_by_name(short_names[static_cast<std::size_t>(k)]);
  if (!category) throw std::invalid_argument("scene_kind_category: the taxonomy has no such category");
  return *category;
}

// Returns: the kind named by our name ("urban", ...), or by the taxonomy's
// name or short name of a major category ("Expre.", "Rural and Natural
// Passage Environments", ...), ASCII case ignored; nullopt for anything else.
constexpr std::optional<scene_kind> scene_kind_by_name(std::string_view name) {
  for (const scene_kind k : scene_kinds)
    if (sphereocc::detail::equal_ignoring_case(name_of(k), name)) return k;
  if (const auto id = scene_category_by_name(name))
    for (const scene_kind k : scene_kinds)
      if (scene_kind_category(k) == *id) return k;
  return std::nullopt;
}

enum class shape : std::uint8_t { box, cylinder, ellipsoid };

// A solid primitive (see the header for the unit shapes).
struct primitive {
  shape kind = shape::box;
  std::uint8_t label = 0;  // unified class 1..9
  xyz<double> centre{0, 0, 0};
  xyz<double> half{1, 1, 1};  // half extents along the primitive's own axes, > 0
  double yaw = 0;             // radians about +z
};

// A rectangle on the ground: centre (x, y), half extents along its own axes,
// rotated by yaw.
struct ground_patch {
  double x = 0, y = 0;
  double half_x = 1, half_y = 1;
  double yaw = 0;
  std::uint8_t label = 0;
};

struct synthetic_scene {
  std::uint64_t seed = 0;
  scene_kind kind = scene_kind::urban;
  double ground_z = -1.8;  // the ground plane, metres in the sensor frame
  std::uint8_t ground_label = classes::surface;
  std::vector<ground_patch> patches;  // later patches win
  std::vector<primitive> primitives;

  // Returns: the label of the ground at (x, y): the last patch containing it
  // (boundaries included), else ground_label. NaN coordinates are in no patch.
  // cos and sin of each patch's yaw are computed here; a raycaster caches them.
  std::uint8_t ground_label_at(double x, double y) const;

  // Throws std::invalid_argument, naming the primitive or patch, when a label
  // is outside 1..9, a half extent is not finite and positive, a centre or
  // yaw is not finite, or ground_z is not finite.
  void validate() const;
};

struct scene_options {
  double sensor_height = 1.8;  // metres above the ground; > 0
  double clearance = 3.0;      // metres of free space around the sensor's vertical axis; ≥ 0
};

inline std::uint8_t synthetic_scene::ground_label_at(double x, double y) const {
  for (auto p = patches.rbegin(); p != patches.rend(); ++p) {
    const double c = std::cos(p->yaw), s = std::sin(p->yaw), dx = x - p->x, dy = y - p->y;
    if (std::abs(c * dx + s * dy) <= p->half_x && std::abs(-s * dx + c * dy) <= p->half_y) return p->label;
  }
  return ground_label;
}

inline void synthetic_scene::validate() const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  const auto check_label = [](std::uint8_t label, const std::string& what) {
    if (label < 1 || label > num_unified_classes)
      throw std::invalid_argument("scene: " + what + " has label " + std::to_string(label) + ", not a class 1..9");
  };
  if (!std::isfinite(ground_z)) throw std::invalid_argument("scene: ground_z is not finite");
  check_label(ground_label, "the ground");
  for (std::size_t i = 0; i < patches.size(); ++i) {
    const auto& p = patches[i];
    check_label(p.label, "patch " + std::to_string(i));
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.yaw) || !positive(p.half_x) ||
        !positive(p.half_y))
      throw std::invalid_argument("scene: patch " + std::to_string(i) + " has a non-finite or non-positive size");
  }
  for (std::size_t i = 0; i < primitives.size(); ++i) {
    const auto& p = primitives[i];
    check_label(p.label, "primitive " + std::to_string(i));
    if (!std::isfinite(p.centre.x) || !std::isfinite(p.centre.y) || !std::isfinite(p.centre.z) ||
        !std::isfinite(p.yaw) || !positive(p.half.x) || !positive(p.half.y) || !positive(p.half.z))
      throw std::invalid_argument("scene: primitive " + std::to_string(i) +
                                  " has a non-finite centre or yaw or a half extent that is not finite and positive");
  }
}

}  // namespace sphereocc::sim
