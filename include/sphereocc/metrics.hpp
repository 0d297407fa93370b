// Occupancy and BEV mapping metrics: protocols, confusion matrices,
// partitions, accumulators and their JSON form; RayIoU; nuScenes 3D detection
// metrics; the scenes file of an evaluation.
#pragma once

#include "sphereocc/metrics/bev_accumulator.hpp"
#include "sphereocc/metrics/confusion_matrix.hpp"
#include "sphereocc/metrics/detection_accumulator.hpp"
#include "sphereocc/metrics/detection_box.hpp"
#include "sphereocc/metrics/detection_config.hpp"
#include "sphereocc/metrics/detection_json.hpp"
#include "sphereocc/metrics/occupancy_accumulator.hpp"
#include "sphereocc/metrics/partitions.hpp"
#include "sphereocc/metrics/protocol.hpp"
#include "sphereocc/metrics/ray_casting.hpp"
#include "sphereocc/metrics/rayiou_accumulator.hpp"
#include "sphereocc/metrics/rayiou_report.hpp"
#include "sphereocc/metrics/rayiou_serialize.hpp"
#include "sphereocc/metrics/report.hpp"
#include "sphereocc/metrics/scene_file.hpp"
#include "sphereocc/metrics/serialize.hpp"
#include "sphereocc/metrics/temporal_origins.hpp"
