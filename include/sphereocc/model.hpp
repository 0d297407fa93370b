// SphereOcc: configuration, per-level geometry, the network, parameter counts.
#pragma once

#include "sphereocc/model/config.hpp"
#include "sphereocc/model/geometry.hpp"
#include "sphereocc/model/parameters.hpp"
#include "sphereocc/model/sphereocc.hpp"
