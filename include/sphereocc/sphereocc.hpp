// Everything sphereocc offers, one umbrella header per area.
#pragma once

#include "sphereocc/geometry.hpp"
#include "sphereocc/sim.hpp"
