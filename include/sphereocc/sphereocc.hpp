// Everything sphereocc offers, one umbrella header per area.
#pragma once

#include "sphereocc/core.hpp"
#include "sphereocc/geometry.hpp"
#include "sphereocc/grid.hpp"
#include "sphereocc/io.hpp"
#include "sphereocc/metrics.hpp"
#include "sphereocc/model.hpp"
#include "sphereocc/runtime.hpp"
#include "sphereocc/sampling.hpp"
#include "sphereocc/sim.hpp"
#include "sphereocc/spherical_image.hpp"
#include "sphereocc/taxonomy.hpp"
#include "sphereocc/viz.hpp"
