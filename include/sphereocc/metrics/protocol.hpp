// Named evaluation protocols of semantic occupancy (docs/spec.md §5), because the
// field's numbers differ by protocol.
//
//   surroundocc  labels 0..C (0 = empty, 1..C classes), GT 255 ignored;
//                mIoU over classes 1..C; GeoIoU = occupied (≠ 0) vs empty;
//                SurroundOcc's `evaluation_semantic` and its dataset's
//                `evaluate`. C = 9 for Spheriverse.
//   occ3d        labels 0..17 (0..16 classes, 17 = free), GT 255 ignored,
//                voxels outside the camera mask ignored; mIoU = nanmean over
//                classes 0..16 (Occ3D's `Metric_mIoU`); GeoIoU (our addition:
//                Occ3D reports none) = occupied (≠ 17) vs free.
// Both: a class whose IoU has a zero denominator (absent from ground truth
// and prediction alike) has IoU NaN and is left out of the mean. That is
// Occ3D's nanmean; SurroundOcc's np.mean would turn the whole mIoU into NaN,
// which we do not reproduce (docs/metrics.md).
// Label 255 in a prediction is accepted as "occupied, no class": it counts as
// occupied for GeoIoU and matches no class. Any other label outside the
// protocol's range is an error.
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sphereocc/core/enum_names.hpp"
#include "sphereocc/taxonomy/semantic_hierarchy.hpp"

namespace sphereocc {

enum class protocol { surroundocc, occ3d };

constexpr auto enum_names(protocol) {
  using namespace std::string_view_literals;
  return std::array{std::pair{protocol::surroundocc, "surroundocc"sv}, std::pair{protocol::occ3d, "occ3d"sv}};
}

struct protocol_spec {
  protocol kind = protocol::surroundocc;
  int num_labels = 10;          // valid labels 0..num_labels − 1, and 255
  std::uint8_t free_label = 0;  // empty (surroundocc) or free (occ3d)
  int first_class = 1;          // the classes averaged into mIoU
  int last_class = 9;
  std::vector<std::string> class_names;  // of first_class..last_class

  int num_classes() const { return last_class - first_class + 1; }
  friend bool operator==(const protocol_spec&, const protocol_spec&) = default;
};

// Occ3D-nuScenes' class names, labels 0..16 (17 is free), in Occ3D's order
// (its metric_util.py class_names).
inline const std::vector<std::string>& occ3d_class_names() {
  static const std::vector<std::string> names = {
      "others",     "barrier",    "bicycle",      "bus",     "car",       "construction_vehicle",
      "motorcycle", "pedestrian", "traffic_cone", "trailer", "truck",     "driveable_surface",
      "other_flat", "sidewalk",   "terrain",      "manmade", "vegetation"};
  return names;
}

// Returns: the surroundocc protocol with C classes; their names are the
// Spheriverse benchmark names when C = 9, else "class 1".."class C".
// Throws std::invalid_argument unless 1 ≤ C ≤ 253 (labels 0..C, and 255).
inline protocol_spec surroundocc_protocol(int num_classes = num_unified_classes) {
  if (num_classes < 1 || num_classes > 253)
    throw std::invalid_argument("surroundocc protocol: " + std::to_string(num_classes) +
                                " classes is outside [1, 253]");
  protocol_spec p{protocol::surroundocc, num_classes + 1, 0, 1, num_classes, {}};
  for (int c = 1; c <= num_classes; ++c)
    p.class_names.push_back(num_classes == num_unified_classes ? std::string(unified_class_by_id(c).benchmark_name)
                                                               : "class " + std::to_string(c));
  return p;
}

// Returns: the occ3d protocol (18 labels, 17 = free, classes 0..16).
inline protocol_spec occ3d_protocol() { return {protocol::occ3d, 18, 17, 0, 16, occ3d_class_names()}; }

// Returns: the protocol named "surroundocc" (with num_classes) or "occ3d".
// Throws std::invalid_argument for another name.
inline protocol_spec protocol_by_name(std::string_view name, int num_classes = num_unified_classes) {
  if (const auto p = enum_from_name<protocol>(name))
    return *p == protocol::surroundocc ? surroundocc_protocol(num_classes) : occ3d_protocol();
  throw std::invalid_argument("unknown protocol '" + std::string(name) + "' (" + enum_name_list<protocol>() + ")");
}

// Returns: the occ3d label of a surroundocc label of the Spheriverse
// classes, for evaluating Spheriverse volumes under the occ3d protocol (our
// choice: each unified class goes to the nearest Occ3D-nuScenes class):
// 0 empty → 17 free; Pedestrian → pedestrian, Vehicle → car, Bike → bicycle,
// Building → manmade, Vegetation → vegetation, Pillar → barrier, Road →
// driveable_surface, Surface → sidewalk, Others → others; 255 stays 255.
// Throws std::out_of_range for any other label.
inline std::uint8_t unified_to_occ3d(std::uint8_t label) {
  static constexpr std::string_view nearest[num_unified_classes] = {
      "pedestrian", "car", "bicycle", "manmade", "vegetation", "barrier", "driveable_surface", "sidewalk", "others"};
  if (label == 0) return 17;
  if (label == 255) return 255;
  if (label > num_unified_classes)
    throw std::out_of_range("unified_to_occ3d: label " + std::to_string(label) + " is not 0..9 or 255");
  const auto& names = occ3d_class_names();
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == nearest[label - 1]) return static_cast<std::uint8_t>(i);
  throw std::logic_error("unified_to_occ3d: no Occ3D class " + std::string(nearest[label - 1]));
}

}  // namespace sphereocc
