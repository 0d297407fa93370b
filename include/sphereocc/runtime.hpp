// The tensor-graph runtime: tensors, graph building, planning, execution.
#pragma once

#include "sphereocc/runtime/executor.hpp"
#include "sphereocc/runtime/graph.hpp"
#include "sphereocc/runtime/ops.hpp"
#include "sphereocc/runtime/planner.hpp"
#include "sphereocc/runtime/tensor.hpp"
