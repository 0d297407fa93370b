// Occupancy and BEV mapping metrics: protocols, confusion matrices,
// partitions, accumulators and their JSON form.
#pragma once

#include "sphereocc/metrics/bev_accumulator.hpp"
#include "sphereocc/metrics/confusion_matrix.hpp"
#include "sphereocc/metrics/occupancy_accumulator.hpp"
#include "sphereocc/metrics/partitions.hpp"
#include "sphereocc/metrics/protocol.hpp"
#include "sphereocc/metrics/report.hpp"
#include "sphereocc/metrics/serialize.hpp"
