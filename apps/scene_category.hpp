// What the programs that make a synthetic scene share: the --category option,
// by our name of a major category or by the taxonomy's (sim::scene_kind_by_name).
#pragma once

#include <string>

#include <sphereocc/sim/synthetic_scene.hpp>

#include "cli.hpp"

namespace sphereocc::cli {

inline option category_option() {
  return text("--category", "C",
              "the scene's major category: " + enum_name_list<sim::scene_kind>() + ", or the taxonomy's name of one",
              std::string(name_of(sim::scene_kind::urban)));
}

// Returns: the --category value, or exits as a usage error.
inline sim::scene_kind category_of(const arguments& a) {
  return *a.convert("--category", sim::scene_kind_by_name,
                    "a major category (" + enum_name_list<sim::scene_kind>() + ")");
}

}  // namespace sphereocc::cli
