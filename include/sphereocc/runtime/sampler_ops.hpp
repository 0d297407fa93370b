// The samplers of sampling/ as graph ops (custom ops of runtime/graph.hpp).
//
// grid_sample: x [N][H][W][C] (channels-last), grid [N][H_o][W_o][2] of
// PyTorch's normalised (x, y) ∈ [−1, 1] → [N][H_o][W_o][C], the semantics and
// edge cases of sampling/grid_sample.hpp (bilinear or nearest; zeros,
// border, reflection or wrap_x padding; both align_corners).
// deformable_attention: layouts are the runtime's: value maps channels-last [S][M·D] with S the
// rows of every level (row-major over (y, x) within a level), sampling
// locations [Q][M][L][P][2] normalised (x, y) ∈ [0, 1], attention weights
// [Q][M][L][P]; output [Q][M·D]. The semantics (mmcv's, with optional
// wrap_x) and edge cases are those of sampling/deformable_attention.hpp.
// dcnv3: x [N][H][W][C], offset [N][H_o][W_o][G·P·2], mask [N][H_o][W_o][G·P]
// → [N][H_o][W_o][C], InternImage's dcnv3_core_pytorch with optional wrap_x
// (sampling/dcnv3.hpp).
#pragma once

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "sphereocc/runtime/graph.hpp"
#include "sphereocc/sampling/dcnv3.hpp"
#include "sphereocc/sampling/deformable_attention.hpp"
#include "sphereocc/sampling/deformable_conv.hpp"
#include "sphereocc/sampling/grid_sample.hpp"

namespace sphereocc::rt {

// PyTorch's grid_sample of x at the grid's points.
// Throws graph_error naming the node for inconsistent shapes or an
// unsupported padding.
inline node_id grid_sample(graph& g, node_id x, node_id grid, grid_sample_options options, std::string name) {
  const auto fail = [&](const std::string& what) { fail_node(name, "grid_sample", what); };
  for (auto id : {x, grid})
    if (id >= g.nodes().size()) fail("an input is missing or dangling");
  const auto& sx = g.at(x).shape;
  const auto& sg = g.at(grid).shape;
  if (sx.rank() != 4) fail("x " + sx.str() + " is not [N][H][W][C]");
  if (sg.rank() != 4 || sg[0] != sx[0] || sg[3] != 2)
    fail("grid " + sg.str() + " is not [" + std::to_string(sx[0]) + "][H_o][W_o][2]");
  try {
    options.padding.validate();
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
  options.layout = channel_layout::channels_last;
  const feature_map_shape map{sx[0], sx[3], sx[1], sx[2]};
  const std::int64_t out_h = sg[1], out_w = sg[2];
  custom_op op;
  op.kind = "grid_sample";
  // Per point and channel: 4 taps (multiply, add).
  op.flops = sx[0] * out_h * out_w * sx[3] * (options.mode == interpolation::bilinear ? 8 : 0);
  op.run = [map, out_h, out_w, options](std::span<const tensor* const> in, tensor& out, thread_pool& pool,
                                        std::span<float>) {
    sphereocc::grid_sample<float>(in[0]->values<float>(), map, in[1]->values<float>(), out_h, out_w,
                                  out.values<float>(), options, pool);
  };
  return g.custom(std::move(op), {x, grid}, shape{sx[0], out_h, out_w, sx[3]}, std::move(name));
}

// Multi-scale deformable attention over `levels` of `value`, `heads` heads.
// Throws graph_error naming the node for inconsistent shapes.
inline node_id deformable_attention(graph& g, node_id value, node_id locations, node_id weights,
                                    std::vector<attention_level> levels, std::int64_t heads, sampling_padding padding,
                                    std::string name) {
  const auto fail = [&](const std::string& what) { fail_node(name, "deformable_attention", what); };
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
  op.run = [s, levels = std::move(levels), padding](std::span<const tensor* const> in, tensor& out, thread_pool& pool,
                                                    std::span<float>) {
    multi_scale_deformable_attention<float>(in[0]->values<float>(), levels, in[1]->values<float>(),
                                            in[2]->values<float>(), out.values<float>(), s, padding, pool);
  };
  return g.custom(std::move(op), {value, locations, weights}, shape{s.queries, sv[1]}, std::move(name));
}

// Modulated deformable convolution (DCNv2; sampling/deformable_conv.hpp,
// mmcv semantics): x [N][H][W][C_in], offset [N][H_o][W_o][2·K·G] with (Δy,
// Δx) of tap k, deform group g at channels (g·K + k)·2 + {0, 1}, mask
// [N][H_o][W_o][K·G] (after the sigmoid), weight [C_out][kH][kW][C_in/g]
// (OHWI), bias [C_out] or no_node → [N][H_o][W_o][C_out].
// Throws graph_error naming the node for inconsistent shapes.
inline node_id modulated_deform_conv(graph& g, node_id x, node_id offset, node_id mask, node_id weight, node_id bias,
                                     std::string name, deformable_conv_params p) {
  const auto fail = [&](const std::string& what) { fail_node(name, "modulated_deform_conv", what); };
  for (auto id : {x, offset, mask, weight})
    if (id >= g.nodes().size()) fail("an input is missing or dangling");
  if (bias != no_node && bias >= g.nodes().size()) fail("the bias is dangling");
  const auto& sx = g.at(x).shape;
  const auto& sw = g.at(weight).shape;
  if (sx.rank() != 4 || sw.rank() != 4) fail("needs x [N][H][W][C] and weight [C_out][kH][kW][C_in/g]");
  p.out_channels = sw[0];
  p.kernel_h = sw[1];
  p.kernel_w = sw[2];
  const feature_map_shape in{sx[0], sx[3], sx[1], sx[2]};
  sphereocc::detail::conv_geometry geo;
  try {
    geo = sphereocc::detail::conv_shape(in, p, "modulated_deform_conv");
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
  if (sw[3] * p.groups != sx[3]) fail("weight " + sw.str() + " does not match the input channels of " + sx.str());
  const std::int64_t taps = geo.taps;
  if (!(g.at(offset).shape == shape{sx[0], geo.out_h, geo.out_w, 2 * taps * p.deform_groups}))
    fail("offset is " + g.at(offset).shape.str() + ", needs [" + std::to_string(sx[0]) + ", " +
         std::to_string(geo.out_h) + ", " + std::to_string(geo.out_w) + ", " +
         std::to_string(2 * taps * p.deform_groups) + "]");
  if (!(g.at(mask).shape == shape{sx[0], geo.out_h, geo.out_w, taps * p.deform_groups}))
    fail("mask is " + g.at(mask).shape.str());
  if (bias != no_node && !(g.at(bias).shape == shape{p.out_channels})) fail("bias is " + g.at(bias).shape.str());

  custom_op op;
  op.kind = "modulated_deform_conv";
  op.flops = 2 * sx[0] * geo.out_h * geo.out_w * taps * (sx[3] / p.groups) * p.out_channels;
  // The kernel's workspace for T threads (packed weights plus a column block
  // per thread) is at most T times its one-thread size.
  op.scratch_floats_per_thread = deformable_conv_workspace_size<float>(in, p, 1);
  const bool has_bias = bias != no_node;
  op.run = [in, p, has_bias](std::span<const tensor* const> ins, tensor& out, thread_pool& pool,
                             std::span<float> scratch) {
    deformable_conv2d<float>(ins[0]->values<float>(), in, ins[1]->values<float>(), ins[2]->values<float>(),
                             ins[3]->values<float>(), has_bias ? ins[4]->values<float>() : std::span<const float>{},
                             out.values<float>(), p, scratch, pool);
  };
  std::vector<node_id> inputs{x, offset, mask, weight};
  if (has_bias) inputs.push_back(bias);
  return g.custom(std::move(op), std::move(inputs), shape{sx[0], geo.out_h, geo.out_w, p.out_channels},
                  std::move(name));
}

// The DCNv3 core of x at its offsets, weighted by mask (the softmax already
// taken).
// Throws graph_error naming the node for inconsistent shapes or parameters.
inline node_id dcnv3(graph& g, node_id x, node_id offset, node_id mask, const dcnv3_params& p, std::string name) {
  const auto fail = [&](const std::string& what) { fail_node(name, "dcnv3", what); };
  for (auto id : {x, offset, mask})
    if (id >= g.nodes().size()) fail("an input is missing or dangling");
  const auto& sx = g.at(x).shape;
  if (sx.rank() != 4) fail("x " + sx.str() + " is not [N][H][W][C]");
  const feature_map_shape in{sx[0], sx[3], sx[1], sx[2]};
  dcnv3_geometry geo;
  try {
    geo = dcnv3_output_shape(in, p);
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
  const std::int64_t gp = p.groups * geo.points;
  const shape want_offset{sx[0], geo.out_h, geo.out_w, 2 * gp}, want_mask{sx[0], geo.out_h, geo.out_w, gp};
  if (!(g.at(offset).shape == want_offset))
    fail("offset is " + g.at(offset).shape.str() + ", needs " + want_offset.str());
  if (!(g.at(mask).shape == want_mask)) fail("mask is " + g.at(mask).shape.str() + ", needs " + want_mask.str());
  custom_op op;
  op.kind = "dcnv3";
  // Per sample and channel: 4 taps (multiply, add).
  op.flops = sx[0] * geo.out_h * geo.out_w * gp * (sx[3] / p.groups) * 8;
  op.run = [in, p](std::span<const tensor* const> ins, tensor& out, thread_pool& pool, std::span<float>) {
    dcnv3_core<float>(ins[0]->values<float>(), in, ins[1]->values<float>(), ins[2]->values<float>(),
                      out.values<float>(), p, pool);
  };
  return g.custom(std::move(op), {x, offset, mask}, shape{sx[0], geo.out_h, geo.out_w, sx[3]}, std::move(name));
}

}  // namespace sphereocc::rt
