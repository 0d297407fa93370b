// InternImage's DCNv3 module (ops_dcnv3/modules/dcnv3.py, class DCNv3) on
// the runtime, from weights under upstream's state_dict names:
//
//   x      [N][H][W][C]                                   (channels-last, as upstream)
//   value  = input_proj(x)                                input_proj.{weight [C][C], bias [C]}
//   x1     = GELU(LayerNorm(dwconv(x)))                   dw_conv.0.{weight [C][1][k][k], bias [C]}:
//                                                         depthwise, stride 1, padding (k − 1) / 2;
//                                                         dw_conv.1.1.{weight, bias} [C], eps 1e-6
//                                                         (build_norm_layer); GELU exact (nn.GELU())
//   offset = offset(x1)                                   offset.{weight [G·P·2][C], bias}
//   mask   = softmax over each group's P points of mask(x1)   mask.{weight [G·P][C], bias}
//   out    = output_proj(dcnv3_core(value, offset, mask)) output_proj.{weight [C][C], bias [C]}
//
// with P = kernel² − remove_center. (dw_conv.1.0 is upstream's
// to_channels_last, without parameters; DCNv3_pytorch is the same module with
// the PyTorch core.) center_feature_scale (off in every InternImage
// configuration) is not supported and rejected. The core may wrap
// horizontally (sampling/dcnv3.hpp); upstream's is zeros.
#pragma once

#include <cstdint>
#include <string>

#include "sphereocc/model/config.hpp"
#include "sphereocc/runtime/graph.hpp"
#include "sphereocc/runtime/sampler_ops.hpp"
#include "sphereocc/runtime/torch_layout.hpp"
#include "sphereocc/runtime/weights.hpp"
#include "sphereocc/sampling/dcnv3.hpp"

namespace sphereocc::model {

// The arguments of upstream's DCNv3(...), InternImage-T's defaults.
struct dcnv3_module_config {
  std::int64_t channels = 64;
  std::int64_t groups = 4;
  std::int64_t kernel_size = 3;
  std::int64_t dw_kernel_size = 3;
  std::int64_t pad = 1;
  std::int64_t dilation = 1;
  double offset_scale = 1.0;
  bool remove_center = false;
  bool center_feature_scale = false;
  sampling_padding padding = sampling_padding::zeros();
};

// Adds the module on x [N][H][W][channels] to g, weights `prefix.<name>` from
// w (prefix empty: the bare names), node names the same.
// Returns: the output [N][H][W][channels].
// Throws config_error for center_feature_scale, an even dw_kernel_size, or a
// kernel, pad and dilation whose core output is not H × W (the module's
// offsets are computed at the input's size); rt::weights_error naming the
// tensor for a missing or mis-shaped weight; rt::graph_error for an x that is
// not [N][H][W][channels] or parameters the core rejects.
inline rt::node_id dcnv3_module(rt::graph& g, rt::weight_store& w, rt::node_id x, const std::string& prefix,
                                const dcnv3_module_config& c) {
  const std::string p = prefix.empty() ? "" : prefix + ".";
  if (c.center_feature_scale) throw config_error("config: " + p + "DCNv3: center_feature_scale is not supported");
  if (c.dw_kernel_size < 1 || c.dw_kernel_size % 2 == 0)
    throw config_error("config: " + p + "DCNv3: dw_kernel_size " + std::to_string(c.dw_kernel_size) + " is not odd");
  const rt::shape sx = g.at(x).shape;  // a copy: adding nodes moves the graph's node storage
  if (sx.rank() != 4 || sx[3] != c.channels)
    throw rt::graph_error("graph: " + p + "DCNv3: input " + sx.str() + " is not [N][H][W][" +
                          std::to_string(c.channels) + "]");
  dcnv3_params core;
  core.groups = c.groups;
  core.kernel_h = core.kernel_w = c.kernel_size;
  core.pad_h = core.pad_w = c.pad;
  core.dilation_h = core.dilation_w = c.dilation;
  core.offset_scale = c.offset_scale;
  core.remove_center = c.remove_center;
  core.padding = c.padding;
  try {
    const auto geo = dcnv3_output_shape({sx[0], sx[3], sx[1], sx[2]}, core);
    if (geo.out_h != sx[1] || geo.out_w != sx[2])
      throw config_error("config: " + p + "DCNv3: kernel " + std::to_string(c.kernel_size) + ", pad " +
                         std::to_string(c.pad) + " and dilation " + std::to_string(c.dilation) +
                         " do not keep the input's size");
  } catch (const config_error&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw rt::graph_error("graph: " + p + "DCNv3: " + e.what());
  }
  const std::int64_t C = c.channels, points = c.kernel_size * c.kernel_size - (c.remove_center ? 1 : 0);
  const std::int64_t k = c.dw_kernel_size;
  const auto constant = [&](rt::tensor t, const std::string& name) {
    t.set_name(name);
    return g.constant(std::move(t));
  };
  const auto param = [&](const std::string& name, const rt::shape& s) { return constant(w.get(name, s), name); };
  const auto linear = [&](rt::node_id in, const std::string& name, std::int64_t n) {
    const std::string q = p + name;
    return g.linear(in, constant(rt::linear_weight_from_torch(w.get(q + ".weight", {n, C})), q + ".weight"),
                    param(q + ".bias", {n}), q);
  };

  const rt::node_id value = linear(x, "input_proj", C);
  // dw_conv: [C][1][k][k] → [k][k][1][C], depthwise.
  const std::string dw = p + "dw_conv.0";
  rt::node_id x1 = g.conv(x, constant(rt::conv_weight_from_torch(w.get(dw + ".weight", {C, 1, k, k})), dw + ".weight"),
                          param(dw + ".bias", {C}), {{1, 1}, {k / 2, k / 2}, {1, 1}, C}, dw);
  const std::string ln = p + "dw_conv.1.1";
  x1 = g.layer_norm(x1, param(ln + ".weight", {C}), param(ln + ".bias", {C}), 1e-6f, ln);
  x1 = g.gelu(x1, p + "dw_conv.2");
  const rt::node_id offset = linear(x1, "offset", c.groups * points * 2);
  rt::node_id mask = linear(x1, "mask", c.groups * points);
  // [N][H][W][G·P] → [N][H][W][G][P], softmax over P, back.
  mask = g.reshape(mask, {sx[0], sx[1], sx[2], c.groups, points}, p + "mask.view");
  mask = g.reshape(g.softmax(mask, p + "mask.softmax"), {sx[0], sx[1], sx[2], c.groups * points}, p + "mask.flat");
  const rt::node_id sampled = rt::dcnv3(g, value, offset, mask, core, p + "core");
  return linear(sampled, "output_proj", C);
}

}  // namespace sphereocc::model
