// The 7 classes of BEV semantic mapping (paper appendix "Training and
// Evaluation Settings" and the BEV table; docs/spec.md §5): Participant (Person +
// Vehicle + Bike), Building, Vegetation, Pillar, Road, Surface, Others.
//
// Ids 1..7 in the order of the paper's BEV table; 0 is background. Colours:
// the paper's \definecolor{bevdynamic} … {bevother} (RGB).
#pragma once

#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "sphereocc/taxonomy/colour.hpp"
#include "sphereocc/taxonomy/detail/lookup.hpp"
#include "sphereocc/taxonomy/semantic_hierarchy.hpp"

namespace sphereocc {

struct bev_class {
  int id;
  std::string_view name;
  rgb8 colour;
};

inline constexpr std::array<bev_class, 7> bev_classes{{
    {1, "Participant", {255, 167, 38}},
    {2, "Building", {126, 87, 194}},
    {3, "Vegetation", {67, 160, 71}},
    {4, "Pillar", {141, 110, 99}},
    {5, "Road", {84, 110, 122}},
    {6, "Surface", {176, 190, 197}},
    {7, "Others", {236, 64, 122}},
}};

inline constexpr int num_bev_classes = static_cast<int>(bev_classes.size());

// Throws std::out_of_range for an id outside 1..7.
constexpr const bev_class& bev_class_by_id(int id) { return detail::row_by_id(bev_classes, id, "BEV class"); }

// Returns: the id of the BEV class with this name (ASCII case ignored), or nullopt.
constexpr std::optional<int> bev_class_by_name(std::string_view name) {
  return detail::id_by_name(bev_classes, name, &bev_class::name);
}

// Returns: the BEV class of a unified class: 1, 2, 3 → 1 (Participant), then
// 4..9 → 2..7 in order; 0 (empty) → 0.
// Throws std::out_of_range for anything else.
constexpr int unified_to_bev(int unified) {
  if (unified == 0) return 0;
  if (unified < 1 || unified > num_unified_classes)
    throw std::out_of_range("unified class " + std::to_string(unified) + " has no BEV class");
  return unified <= 3 ? 1 : unified - 2;
}

}  // namespace sphereocc
