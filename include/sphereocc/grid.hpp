// Voxel grids: index maths, voxelisation, sparse ↔ dense, per-voxel volumes.
#pragma once

#include "sphereocc/grid/sparse.hpp"
#include "sphereocc/grid/volumes.hpp"
#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/grid/voxelize.hpp"
