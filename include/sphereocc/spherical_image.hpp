// 360° image operations: cubemaps, perspective views, rotation and
// resampling of ERP images (docs/spherical_images.md).
#pragma once

#include "sphereocc/spherical_image/cubemap.hpp"
#include "sphereocc/spherical_image/erp_range.hpp"
#include "sphereocc/spherical_image/image_view.hpp"
#include "sphereocc/spherical_image/interpolation.hpp"
#include "sphereocc/spherical_image/perspective.hpp"
#include "sphereocc/spherical_image/resample.hpp"
#include "sphereocc/spherical_image/rotation.hpp"
