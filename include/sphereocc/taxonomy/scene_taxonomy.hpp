// The Spheriverse scene taxonomy (paper appendix "Scene Taxonomy" and table
// "Sequence distribution across train, eval (validation), and test"; docs/spec.md §6):
// 13 fine-grained scene categories in 5 major categories, with the number of
// sequences of each in each split.
//
// Fine ids 1..13 are the paper's (its numbered circles). Major ids are our
// choice: 1..5 in the order of the fine ids they hold (Urban 1–2, Expressway
// 3–4, Functional 5–6, Structural 7–9, Rural 10–13). `short_name` is the
// major category's name in the scene-wise benchmark tables (Urban, Expre.,
// Funct., Struc., Rural); its colour is the paper's shading of its numbered
// circles. Fine names are the split table's, with its en dash ("urban--rural")
// written as a hyphen.
#pragma once

#include <array>
#include <optional>
#include <string_view>

#include "sphereocc/taxonomy/colour.hpp"
#include "sphereocc/taxonomy/detail/lookup.hpp"

namespace sphereocc {

enum class split { train, eval, test };

struct scene_category {
  int id;
  std::string_view name;
  std::string_view short_name;
  rgb_unit colour;
};

struct scene {
  int id;
  std::string_view name;
  int category;                  // id of its major category
  std::array<int, 3> sequences;  // per split: train, eval, test

  constexpr int sequences_in(split s) const { return sequences[static_cast<std::size_t>(s)]; }
};

inline constexpr std::array<scene_category, 5> scene_categories{{
    {1, "Urban Core and Mixed-Use Zones", "Urban", {0.82, 0.89, 0.94}},
    {2, "Expressway Corridors and Peri-urban Areas", "Expre.", {0.83, 0.93, 0.86}},
    {3, "Functional and Restricted Operational Areas", "Funct.", {0.85, 0.84, 0.93}},
    {4, "Structurally Constrained Transportation Areas", "Struc.", {1.00, 0.95, 0.79}},
    {5, "Rural and Natural Passage Environments", "Rural", {0.99, 0.90, 0.84}},
}};

inline constexpr std::array<scene, 13> scenes{{
    {1, "central functional zone", 1, {39, 11, 4}},
    {2, "mixed residential-commercial districts", 1, {80, 22, 9}},
    {3, "cross-regional expressway corridors", 2, {79, 23, 11}},
    {4, "urban-rural interface zones", 2, {9, 3, 0}},
    {5, "waterfront areas", 3, {10, 3, 0}},
    {6, "construction zones", 3, {9, 3, 0}},
    {7, "elevated bridge environments", 4, {2, 2, 0}},
    {8, "underground confined environments", 4, {8, 2, 0}},
    {9, "multi-level structural spaces", 4, {97, 27, 12}},
    {10, "rural roads", 5, {74, 22, 16}},
    {11, "forest tracks", 5, {24, 6, 1}},
    {12, "village access lanes", 5, {10, 4, 0}},
    {13, "farm field tracks", 5, {16, 6, 0}},
}};

inline constexpr int num_scene_categories = static_cast<int>(scene_categories.size());
inline constexpr int num_scenes = static_cast<int>(scenes.size());

// Throws std::out_of_range for an id outside the table (both below).
constexpr const scene& scene_by_id(int id) { return detail::row_by_id(scenes, id, "scene"); }
constexpr const scene_category& scene_category_by_id(int id) {
  return detail::row_by_id(scene_categories, id, "scene category");
}

// Returns: the id of the fine scene with this name (ASCII case ignored), or nullopt.
constexpr std::optional<int> scene_by_name(std::string_view name) {
  return detail::id_by_name(scenes, name, &scene::name);
}

// Returns: the id of the major category with this name or short name (ASCII
// case ignored), or nullopt.
constexpr std::optional<int> scene_category_by_name(std::string_view name) {
  return detail::id_by_name(scene_categories, name, &scene_category::name, &scene_category::short_name);
}

// Returns: the number of sequences of a split (457, 134, 53).
constexpr int sequences_in(split s) {
  int n = 0;
  for (const auto& f : scenes) n += f.sequences_in(s);
  return n;
}

}  // namespace sphereocc
