// File formats: .npy/.npz arrays, Occ3D labels, ego pose files, point clouds, safetensors
// weights, PNG and PPM images. The .npz, Occ3D and PNG readers need zlib
// (link ZLIB::ZLIB); the others need nothing beyond the C++ library and POSIX.
#pragma once

#include "sphereocc/io/ego_poses.hpp"
#include "sphereocc/io/error.hpp"
#include "sphereocc/io/file.hpp"
#include "sphereocc/io/image.hpp"
#include "sphereocc/io/npy.hpp"
#include "sphereocc/io/npz.hpp"
#include "sphereocc/io/occ3d.hpp"
#include "sphereocc/io/png.hpp"
#include "sphereocc/io/point_cloud.hpp"
#include "sphereocc/io/ppm.hpp"
#include "sphereocc/io/read_image.hpp"
#include "sphereocc/io/safetensors.hpp"
