// The paper's taxonomies: semantic classes (33 → 14 → 9), BEV classes, scenes.
#pragma once

#include "sphereocc/taxonomy/bev_classes.hpp"
#include "sphereocc/taxonomy/colour.hpp"
#include "sphereocc/taxonomy/scene_taxonomy.hpp"
#include "sphereocc/taxonomy/semantic_hierarchy.hpp"
