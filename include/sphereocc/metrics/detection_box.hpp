// 3D boxes of the nuScenes detection protocol and the devkit's box
// comparisons (nuscenes-devkit python-sdk/nuscenes/eval/common/utils.py:
// center_distance, velocity_l2, yaw_diff / angle_diff, scale_iou,
// quaternion_yaw; detection/utils.py attr_acc).
//
// Frame: the boxes of one sample and its ego position share one right-handed
// frame, z up, metres (nuScenes' global frame, or the ego/LiDAR frame of
// docs/spec.md §1 with the ego at the origin). Yaw: radians, counter-
// clockwise about +z from +x, the heading of the box's x (length) axis.
// Size: [width, length, height] (nuScenes' wlh); the comparisons below only
// use it as a set of three extents. Velocity: [vx, vy] m/s; NaN = unknown.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <span>

namespace sphereocc {

struct detection_box {
  std::array<double, 3> translation{};  // centre
  std::array<double, 3> size{};         // w, l, h
  double yaw = 0;
  std::array<double, 2> velocity{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  int label = 0;              // index of the class in detection_config::classes
  double score = -1;          // predictions: the detection score (the devkit's default is -1)
  int attribute = -1;         // index in detection_config::attribute_names; -1 = none
  std::int64_t num_pts = -1;  // LiDAR + radar points in a ground-truth box; 0 drops the box, -1 = unknown
};

// One sample (frame): its ground truth and predictions.
struct detection_sample {
  std::span<const detection_box> gt, pred;
  // The sample's position in the results file: ties in score are ranked as
  // the devkit ranks them, the later sample and the later box first.
  std::int64_t order = 0;
  std::optional<int> scene;                 // fine scene 1..13 (taxonomy/scene_taxonomy.hpp)
  std::array<double, 3> ego_translation{};  // the ego position the class ranges are measured from
};

// Returns: the yaw of the rotation by the quaternion (w, x, y, z), the
// heading of the rotated +x axis: atan2(2(xy + wz), w² + x² − y² − z²)
// (pyquaternion normalises first; the ratio does not depend on the norm).
// Precondition: q is not zero (a zero quaternion gives atan2(0, 0) = 0).
inline double quaternion_yaw(const std::array<double, 4>& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return std::atan2(2 * (x * y + w * z), w * w + x * x - y * y - z * z);
}

// Returns: the distance of the box centres on the ground plane (x, y).
// NaN or Inf in a centre gives NaN or Inf, which matches nothing.
inline double center_distance(const detection_box& gt, const detection_box& pred) {
  const double dx = pred.translation[0] - gt.translation[0], dy = pred.translation[1] - gt.translation[1];
  return std::sqrt(dx * dx + dy * dy);
}

// Returns: |v_pred − v_gt| (x, y); NaN when either velocity is unknown (the
// TP error means skip NaN).
inline double velocity_l2(const detection_box& gt, const detection_box& pred) {
  const double dx = pred.velocity[0] - gt.velocity[0], dy = pred.velocity[1] - gt.velocity[1];
  return std::sqrt(dx * dx + dy * dy);
}

// Returns: the devkit's angle_diff(x, y, period): (x − y + p/2) mod p − p/2
// with Python's float modulo (the result takes the sign of p), shifted by
// −2π when above π. In [−p/2, p/2) for p ≤ 2π.
inline double angle_diff(double x, double y, double period) {
  double m = std::fmod(x - y + period / 2, period);
  if (m != 0 && (m < 0) != (period < 0)) m += period;
  if (m == 0) m = std::copysign(0.0, period);
  double diff = m - period / 2;
  if (diff > std::numbers::pi) diff -= 2 * std::numbers::pi;
  return diff;
}

// Returns: |angle_diff(yaw_gt, yaw_pred, period)|, in [0, π] (the devkit's yaw_diff).
inline double yaw_diff(const detection_box& gt, const detection_box& pred, double period) {
  return std::abs(angle_diff(gt.yaw, pred.yaw, period));
}

// Returns: the IoU of the two boxes aligned at one centre and orientation:
// Π min(s_gt, s_pred) / (Π s_gt + Π s_pred − Π min).
// Precondition: every extent positive and finite (the readers check it).
inline double scale_iou(const detection_box& gt, const detection_box& pred) {
  double vg = 1, vp = 1, vi = 1;
  for (int k = 0; k < 3; ++k) {
    vg *= gt.size[k];
    vp *= pred.size[k];
    vi *= std::min(gt.size[k], pred.size[k]);
  }
  return vi / (vg + vp - vi);
}

// Returns: 1 when the attributes agree, 0 when not, NaN when the ground
// truth has no attribute (left out of the attribute error): the devkit's attr_acc.
inline double attribute_accuracy(const detection_box& gt, const detection_box& pred) {
  if (gt.attribute < 0) return std::numeric_limits<double>::quiet_NaN();
  return gt.attribute == pred.attribute ? 1.0 : 0.0;
}

// Returns: the distance of the centre from the ego position on the ground
// plane (the devkit's ego_dist of add_center_dist's ego_translation).
inline double ego_distance(const detection_box& b, const std::array<double, 3>& ego) {
  const double dx = b.translation[0] - ego[0], dy = b.translation[1] - ego[1];
  return std::sqrt(dx * dx + dy * dy);
}

}  // namespace sphereocc
