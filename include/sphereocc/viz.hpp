// Pictures: an RGB8 canvas with text, class colours and legends, the ERP
// image with LiDAR points, bird's-eye views of occupancy grids, the CSRR
// gate map; written as PNG through io (link ZLIB::ZLIB).
#pragma once

#include "sphereocc/viz/bev.hpp"
#include "sphereocc/viz/canvas.hpp"
#include "sphereocc/viz/erp_overlay.hpp"
#include "sphereocc/viz/font.hpp"
#include "sphereocc/viz/gate_map.hpp"
#include "sphereocc/viz/palette.hpp"
