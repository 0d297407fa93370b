// The Spheriverse semantic hierarchy (paper appendix, table "Mapping from
// fine-grained attributes to intermediate and unified semantic classes";
// docs/spec.md §6): 33 fine-grained attributes → 14 intermediate classes → 9 unified
// classes, with the paper's share of annotated points (percent) at each level
// and the class colours of its figures.
//
// Ids are the paper's: fine 1..33, intermediate 1..14, unified 1..9. In label
// volumes 0 is empty (no class) and 255 is ignore; neither is a class here.
// Names: `name` is the table's; `benchmark_name` is the unified class's name
// in the benchmark tables (Person, Bike and Pillar for Pedestrian, Cyclist and
// Pole & Barrier). The paper's figure of angular class composition lists
// Surface as 7 and Road as 8; the table, the benchmark tables and docs/spec.md §6 give
// 7 Road, 8 Surface, which is what this header holds.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "sphereocc/taxonomy/colour.hpp"
#include "sphereocc/taxonomy/detail/lookup.hpp"

namespace sphereocc {

inline constexpr std::uint8_t empty_label = 0;
inline constexpr std::uint8_t ignore_label = 255;

struct fine_attribute {
  int id;
  std::string_view name;
  int intermediate;  // id of its intermediate class
  double percent;    // share of annotated points, %
};

struct intermediate_class {
  int id;
  std::string_view name;
  int unified;  // id of its unified class
  double percent;
};

struct unified_class {
  int id;
  std::string_view name;
  std::string_view benchmark_name;
  double percent;
  rgb8 colour;
};

inline constexpr std::array<fine_attribute, 33> fine_attributes{{
    {1, "Pedestrian", 1, 0.0520},
    {2, "Passenger vehicle", 2, 9.6620},
    {3, "Heavy vehicle", 2, 0.2452},
    {4, "Construction vehicle", 2, 0.1033},
    {5, "Moving bicycle", 3, 0.0015},
    {6, "Stationary bicycle", 3, 0.0066},
    {7, "Bicycle group", 3, 0.0015},
    {8, "Moving motorcycle", 3, 0.0559},
    {9, "Stationary motorcycle", 3, 0.0828},
    {10, "Motorcycle group", 3, 0.0028},
    {11, "Other cyclist", 3, 0.0731},
    {12, "Permanent building", 4, 15.7269},
    {13, "Temporary building", 4, 0.0885},
    {14, "Bridge", 5, 0.2767},
    {15, "Tunnel", 6, 1.2082},
    {16, "Advertising object", 12, 0.3067},
    {17, "Art object", 12, 0.0298},
    {18, "Functional object", 12, 0.2073},
    {19, "Other man-made object", 12, 0.0364},
    {20, "Pavilion", 13, 0.1526},
    {21, "Vegetation", 7, 26.6991},
    {22, "Bollard", 11, 2.4379},
    {23, "Fence", 11, 3.7391},
    {24, "Curb", 11, 0.4326},
    {25, "Other barrier", 11, 0.0099},
    {26, "Pole", 8, 0.7695},
    {27, "Drivable road", 9, 28.4774},
    {28, "Non-drivable road", 9, 2.4416},
    {29, "Vegetated surface", 10, 0.9616},
    {30, "Farmland", 10, 1.5752},
    {31, "Gravel", 10, 0.1357},
    {32, "Other surface", 10, 0.1277},
    {33, "Other", 14, 3.8728},
}};

inline constexpr std::array<intermediate_class, 14> intermediate_classes{{
    {1, "Pedestrian", 1, 0.0520},
    {2, "Vehicle", 2, 10.0105},
    {3, "Cyclist", 3, 0.2242},
    {4, "Building", 4, 15.8154},
    {5, "Bridge", 4, 0.2767},
    {6, "Tunnel", 4, 1.2082},
    {7, "Vegetation", 5, 26.6991},
    {8, "Pole", 6, 0.7695},
    {9, "Road", 7, 30.9190},
    {10, "Surface", 8, 2.8002},
    {11, "Barrier", 6, 6.6195},
    {12, "Man-made", 4, 0.5802},
    {13, "Pavilion", 4, 0.1526},
    {14, "Other", 9, 3.8728},
}};

// Colours: the paper's \definecolor{nperson} … {nothers} (RGB).
inline constexpr std::array<unified_class, 9> unified_classes{{
    {1, "Pedestrian", "Person", 0.0520, {156, 39, 176}},
    {2, "Vehicle", "Vehicle", 10.0105, {255, 167, 38}},
    {3, "Cyclist", "Bike", 0.2242, {66, 133, 244}},
    {4, "Building", "Building", 18.0318, {126, 87, 194}},
    {5, "Vegetation", "Vegetation", 26.6991, {67, 160, 71}},
    {6, "Pole & Barrier", "Pillar", 7.3890, {141, 110, 99}},
    {7, "Road", "Road", 30.9190, {84, 110, 122}},
    {8, "Surface", "Surface", 2.8002, {176, 190, 197}},
    {9, "Other", "Others", 3.8728, {236, 64, 122}},
}};

inline constexpr int num_unified_classes = static_cast<int>(unified_classes.size());

// Throws std::out_of_range for an id outside the table (all three below).
constexpr const fine_attribute& fine_attribute_by_id(int id) {
  return detail::row_by_id(fine_attributes, id, "fine-grained attribute");
}
constexpr const intermediate_class& intermediate_class_by_id(int id) {
  return detail::row_by_id(intermediate_classes, id, "intermediate class");
}
constexpr const unified_class& unified_class_by_id(int id) {
  return detail::row_by_id(unified_classes, id, "unified class");
}

// Returns: the unified class of a fine-grained attribute.
// Throws std::out_of_range for an id outside 1..33.
constexpr int fine_to_unified(int fine) {
  return intermediate_class_by_id(fine_attribute_by_id(fine).intermediate).unified;
}

// Returns: the id of the unified class with this paper or benchmark name
// (ASCII case ignored), or nullopt.
constexpr std::optional<int> unified_class_by_name(std::string_view name) {
  return detail::id_by_name(unified_classes, name, &unified_class::name, &unified_class::benchmark_name);
}

// Replaces fine-grained attribute ids by unified class ids in place; empty (0)
// and ignore (255) stay.
// Throws std::invalid_argument naming the first position whose label is none
// of those; labels is unchanged then.
inline void fine_to_unified_labels(std::span<std::uint8_t> labels) {
  constexpr std::uint8_t invalid = 254;  // no fine id maps to it
  constexpr auto table = [invalid] {
    std::array<std::uint8_t, 256> t{};
    t.fill(invalid);
    for (const auto& f : fine_attributes)
      t[static_cast<std::size_t>(f.id)] = static_cast<std::uint8_t>(fine_to_unified(f.id));
    t[empty_label] = empty_label;
    t[ignore_label] = ignore_label;
    return t;
  }();
  for (std::size_t p = 0; p < labels.size(); ++p)
    if (table[labels[p]] == invalid)
      throw std::invalid_argument("fine_to_unified_labels: label " + std::to_string(labels[p]) + " at position " +
                                  std::to_string(p) + " is not a fine-grained attribute id (1..33), 0 or 255");
  for (auto& l : labels) l = table[l];
}

}  // namespace sphereocc
