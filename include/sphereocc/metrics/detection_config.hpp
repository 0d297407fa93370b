// The configuration of the nuScenes 3D detection protocol (nuscenes-devkit,
// python-sdk/nuscenes/eval/detection/configs/detection_cvpr_2019.json and
// evaluate.py): the classes with their evaluation ranges and undefined TP
// errors, the matching thresholds, the precision and recall floors, the NDS
// weight.
//
// Units: metres (ranges, thresholds), radians (orientation period).
// Two class sets: nuScenes' 10 detection classes (the default) and the
// object classes of the Spheriverse taxonomy (unified classes 1..3,
// taxonomy/semantic_hierarchy.hpp), whose attributes are the taxonomy's
// fine-grained attributes of each class.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sphereocc/taxonomy/semantic_hierarchy.hpp"

namespace sphereocc {

// The five TP errors, in the devkit's TP_METRICS order.
enum class tp_error { translation, scale, orientation, velocity, attribute };
inline constexpr int num_tp_errors = 5;
inline constexpr std::string_view tp_error_names[num_tp_errors] = {"trans_err", "scale_err", "orient_err", "vel_err",
                                                                   "attr_err"};

struct detection_class {
  std::string name;
  double range;  // boxes whose centre is this far from the ego position or farther are dropped
  // Orientation is compared modulo this period: π for barrier (symmetric), 2π otherwise.
  double orientation_period = 2 * std::numbers::pi;
  // false: this TP error is undefined for the class (NaN, left out of the
  // class mean): traffic_cone has no orientation, velocity and attribute,
  // barrier no velocity and attribute.
  bool has_orientation = true, has_velocity = true, has_attribute = true;

  bool defines(tp_error e) const {
    return e == tp_error::orientation ? has_orientation
           : e == tp_error::velocity  ? has_velocity
           : e == tp_error::attribute ? has_attribute
                                      : true;
  }
  bool operator==(const detection_class&) const = default;
};

struct detection_config {
  std::string name;  // "nuscenes" or "taxonomy", or the caller's
  std::vector<detection_class> classes;
  std::vector<std::string> attribute_names;          // the attributes a box may carry ('' = none)
  std::vector<double> dist_ths{0.5, 1.0, 2.0, 4.0};  // centre-distance thresholds of the APs
  double dist_th_tp = 2.0;                           // the threshold of the TP errors, one of dist_ths
  double min_recall = 0.1, min_precision = 0.1;
  int max_boxes_per_sample = 500;  // more predictions in one sample are an error
  double mean_ap_weight = 5;       // NDS = (w · mAP + Σ TP scores) / (w + 5)

  bool operator==(const detection_config&) const = default;

  // Returns: the index of the class with this name, or -1.
  int class_index(std::string_view n) const {
    for (std::size_t c = 0; c < classes.size(); ++c)
      if (classes[c].name == n) return static_cast<int>(c);
    return -1;
  }
  // Returns: the index of the attribute with this name, or -1.
  int attribute_index(std::string_view n) const {
    for (std::size_t a = 0; a < attribute_names.size(); ++a)
      if (attribute_names[a] == n) return static_cast<int>(a);
    return -1;
  }
  // Returns: the index of dist_th_tp in dist_ths.
  std::size_t tp_threshold_index() const {
    return static_cast<std::size_t>(std::find(dist_ths.begin(), dist_ths.end(), dist_th_tp) - dist_ths.begin());
  }
};

// Throws std::invalid_argument naming the problem: no classes or two of one
// name, a range or threshold that is not a positive finite number, more
// than 8 thresholds,
// dist_th_tp not among dist_ths, min_recall outside [0, 1], min_precision
// outside [0, 1) (the devkit's asserts), a period that is not positive and
// finite, max_boxes_per_sample < 1, a negative or non-finite NDS weight, an
// empty or repeated attribute name.
inline void validate(const detection_config& c) {
  auto fail = [&](const std::string& what) { throw std::invalid_argument("detection config " + c.name + ": " + what); };
  auto positive = [](double x) { return std::isfinite(x) && x > 0; };
  if (c.classes.empty()) fail("no classes");
  for (std::size_t i = 0; i < c.classes.size(); ++i) {
    const auto& k = c.classes[i];
    if (k.name.empty() || c.class_index(k.name) != static_cast<int>(i))
      fail("class name '" + k.name + "' is empty or repeated");
    if (!positive(k.range)) fail("class " + k.name + " needs a positive range");
    if (!positive(k.orientation_period)) fail("class " + k.name + " needs a positive orientation period");
  }
  for (std::size_t a = 0; a < c.attribute_names.size(); ++a)
    if (c.attribute_names[a].empty() || c.attribute_index(c.attribute_names[a]) != static_cast<int>(a))
      fail("attribute name '" + c.attribute_names[a] + "' is empty or repeated");
  if (c.dist_ths.empty() || c.dist_ths.size() > 8) fail("needs 1 to 8 distance thresholds");
  for (const double t : c.dist_ths)
    if (!positive(t)) fail("distance thresholds must be positive");
  if (c.tp_threshold_index() == c.dist_ths.size()) fail("dist_th_tp must be one of dist_ths");
  if (!(c.min_recall >= 0 && c.min_recall <= 1)) fail("min_recall must be in [0, 1]");
  if (!(c.min_precision >= 0 && c.min_precision < 1)) fail("min_precision must be in [0, 1)");
  if (c.max_boxes_per_sample < 1) fail("max_boxes_per_sample must be positive");
  if (!(std::isfinite(c.mean_ap_weight) && c.mean_ap_weight >= 0)) fail("mean_ap_weight must be finite and >= 0");
}

// Returns: nuScenes' detection configuration (detection_cvpr_2019.json, the
// classes in the devkit's DETECTION_NAMES order, its ATTRIBUTE_NAMES, and
// evaluate.py's undefined TP errors).
inline detection_config nuscenes_detection_config() {
  constexpr double pi = std::numbers::pi;
  detection_config c;
  c.name = "nuscenes";
  c.classes = {{"car", 50},
               {"truck", 50},
               {"bus", 50},
               {"trailer", 50},
               {"construction_vehicle", 50},
               {"pedestrian", 40},
               {"motorcycle", 40},
               {"bicycle", 40},
               {"traffic_cone", 30, 2 * pi, false, false, false},
               {"barrier", 30, pi, true, false, false}};
  c.attribute_names = {"pedestrian.moving",   "pedestrian.sitting_lying_down",
                       "pedestrian.standing", "cycle.with_rider",
                       "cycle.without_rider", "vehicle.moving",
                       "vehicle.parked",      "vehicle.stopped"};
  return c;
}

// Returns: the Spheriverse object classes, the unified classes Pedestrian,
// Vehicle and Cyclist under their benchmark names (Person, Vehicle, Bike),
// with nuScenes' ranges of the nearest nuScenes class (our choice:
// pedestrian 40 m, car 50 m, bicycle 40 m); every TP error is defined; the
// attributes are the taxonomy's fine-grained attributes of these classes
// ("Passenger vehicle", "Moving bicycle", ...).
inline detection_config taxonomy_detection_config() {
  detection_config c;
  c.name = "taxonomy";
  for (int u = 1; u <= 3; ++u)
    c.classes.push_back({std::string(unified_class_by_id(u).benchmark_name), u == 2 ? 50.0 : 40.0});
  for (const auto& f : fine_attributes)
    if (intermediate_class_by_id(f.intermediate).unified <= 3) c.attribute_names.emplace_back(f.name);
  return c;
}

// Returns: the configuration named "nuscenes" or "taxonomy".
// Throws std::invalid_argument for another name.
inline detection_config detection_config_by_name(std::string_view name) {
  if (name == "nuscenes") return nuscenes_detection_config();
  if (name == "taxonomy") return taxonomy_detection_config();
  throw std::invalid_argument("unknown detection class set '" + std::string(name) + "' (nuscenes or taxonomy)");
}

}  // namespace sphereocc
