// The samplers of sampling/ as graph ops (custom ops of runtime/graph.hpp).
//
// Layouts are the runtime's: value maps channels-last [S][M·D] with S the
// rows of every level (row-major over (y, x) within a level), sampling
// locations [Q][M][L][P][2] normalised (x, y) ∈ [0, 1], attention weights
// [Q][M][L][P]; output [Q][M·D]. The semantics (mmcv's, with optional
// wrap_x) and edge cases are those of sampling/deformable_attention.hpp.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "sphereocc/runtime/graph.hpp"
#include "sphereocc/sampling/deformable_attention.hpp"

namespace sphereocc::rt {

// Multi-scale deformable attention over `levels` of `value`, `heads` heads.
// Throws graph_error naming the node for inconsistent shapes.
inline node_id deformable_attention(graph& g, node_id value, node_id locations, node_id weights,
                                    std::vector<attention_level> levels, std::int64_t heads,
                                    sampling_padding padding, std::string name) {
  const auto fail = [&](const std::string& what) {
    throw graph_error("graph: node '" + name + "' (deformable_attention): " + what);
  };
  for (auto id : {value, locations, weights})
    if (id >= g.nodes().size()) fail("an input is missing or dangling");
  const auto& sv = g.at(value).shape;
  const auto& sl = g.at(locations).shape;
  const auto& sw = g.at(weights).shape;
  const auto L = static_cast<std::int64_t>(levels.size());
  if (sv.rank() != 2 || heads < 1 || sv[1] % heads) fail("value " + sv.str() + " is not [S][heads · D]");
  if (sl.rank() != 5 || sl[1] != heads || sl[2] != L || sl[4] != 2)
    fail("locations " + sl.str() + " are not [Q][" + std::to_string(heads) + "][" + std::to_string(L) + "][P][2]");
  if (sw.rank() != 4 || sw[0] != sl[0] || sw[1] != heads || sw[2] != L || sw[3] != sl[3])
    fail("weights " + sw.str() + " do not match locations " + sl.str());
  std::int64_t rows = 0;
  for (const auto& l : levels) rows = std::max(rows, l.start + l.height * l.width);
  if (rows > sv[0]) fail("the levels need " + std::to_string(rows) + " value rows, value has " + std::to_string(sv[0]));
  padding.validate();

  deformable_attention_shape s;
  s.queries = sl[0];
  s.heads = heads;
  s.head_dim = sv[1] / heads;
  s.points = sl[3];
  s.value_rows = sv[0];
  custom_op op;
  op.kind = "deformable_attention";
  // Per sample and channel: 4 bilinear taps (multiply, add) and the weighting.
  op.flops = s.queries * heads * L * s.points * s.head_dim * 10;
  op.run = [s, levels, padding](std::span<const tensor* const> in, tensor& out, thread_pool& pool, std::span<float>) {
    multi_scale_deformable_attention<float>(in[0]->values<float>(), levels, in[1]->values<float>(),
                                            in[2]->values<float>(), out.values<float>(), s, padding, pool);
  };
  return g.custom(std::move(op), {value, locations, weights}, shape{s.queries, sv[1]}, std::move(name));
}

}  // namespace sphereocc::rt
