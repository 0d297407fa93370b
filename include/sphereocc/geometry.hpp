// Spherical and ERP geometry: coordinates, the ERP camera, descriptors, FoVs.
#pragma once

#include "sphereocc/geometry/descriptors.hpp"
#include "sphereocc/geometry/erp.hpp"
#include "sphereocc/geometry/erp_batch.hpp"
#include "sphereocc/geometry/fov.hpp"
#include "sphereocc/geometry/spherical.hpp"
