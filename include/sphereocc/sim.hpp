// Synthetic sensors and scenes: procedural scenes, ray casting, ERP rendering,
// LiDAR sweeps and whole simulated frames with their files.
#pragma once

#include "sphereocc/sim/frame.hpp"
#include "sphereocc/sim/lidar.hpp"
#include "sphereocc/sim/random.hpp"
#include "sphereocc/sim/raycast.hpp"
#include "sphereocc/sim/render.hpp"
#include "sphereocc/sim/scene.hpp"
#include "sphereocc/sim/scene_builder.hpp"
#include "sphereocc/sim/sweep.hpp"
#include "sphereocc/sim/synthetic_scene.hpp"
