// Point sets and poses as Eigen types, the vocabulary PCL, Open3D and Sophus
// users already pass around.
// Point set: a 3 × N matrix, one point (x, y, z) a column, metres, in the
// frame the function names (Eigen::Matrix3Xf / Matrix3Xd; PCL's
// getMatrixXfMap().topRows<3>() and a std::vector<Eigen::Vector3d> mapped
// with Eigen::Map bind to it without a copy, any other 3 × N expression is
// copied once into the Ref's temporary).
// Pose: an isometry b_from_a that maps points of frame a into frame b,
// p_b = R p_a + t (Eigen::Isometry3f / Isometry3d).
// Frames: the world/LiDAR frame of docs/spec.md §1 (x forward, y left, z up).
#pragma once

#include <concepts>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sphereocc {

template <std::floating_point S>
using points3 = Eigen::Matrix<S, 3, Eigen::Dynamic>;

// A read-only view of any 3 × N point set with contiguous columns.
template <std::floating_point S>
using points3_ref = Eigen::Ref<const points3<S>>;

template <std::floating_point S>
using pose3 = Eigen::Transform<S, 3, Eigen::Isometry>;

}  // namespace sphereocc
