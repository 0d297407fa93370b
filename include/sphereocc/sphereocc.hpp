// Everything sphereocc offers, one umbrella header per area.
#pragma once

#include "sphereocc/geometry.hpp"
#include "sphereocc/io.hpp"
#include "sphereocc/runtime.hpp"
#include "sphereocc/sim.hpp"
