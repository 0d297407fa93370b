// Synthetic sensors and scenes.
#pragma once

#include "sphereocc/sim/lidar.hpp"
