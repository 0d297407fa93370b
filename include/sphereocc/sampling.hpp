// Samplers: bilinear / nearest grid sampling with the 360° wrap, the DCNv3
// core, multi-scale deformable attention, modulated deformable convolution,
// CSRR's region gate.
#pragma once

#include "sphereocc/sampling/dcnv3.hpp"
#include "sphereocc/sampling/deformable_attention.hpp"
#include "sphereocc/sampling/deformable_conv.hpp"
#include "sphereocc/sampling/feature_map.hpp"
#include "sphereocc/sampling/grid_sample.hpp"
#include "sphereocc/sampling/padding.hpp"
#include "sphereocc/sampling/region_gate.hpp"
