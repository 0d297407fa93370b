// The InternImage backbone (OpenGVLab InternImage, DCNv3) on the runtime
// graph, reading weights by upstream's state_dict names under
// "img_backbone." (docs/reference.md lists them):
//
//   patch_embed: conv1 (3×3 s2, C/2, bias) → norm1.1 → GELU → conv2 (3×3 s2,
//     C, bias) → norm2.1
//   levels.{i}.blocks.{j}: post_norm  x + γ1·norm1.0(dcn(x)), x + γ2·norm2.0(mlp(x))
//                          otherwise  x + γ1·dcn(norm1.0(x)), x + γ2·mlp(norm2.0(x))
//     (γ only with layer_scale; mlp = fc2(GELU(fc1)); dcn = model/dcnv3.hpp)
//   levels.{i}.norm.0 (without post_norm), then levels.{i}.downsample: conv
//     (3×3 s2, 2C, no bias) → norm.1, on every level but the last.
// Every LayerNorm has eps 1e-6, GELU is the erf form. Feature maps are
// [1][H][W][C] throughout, the runtime's layout and upstream's channels-last.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "sphereocc/model/config.hpp"
#include "sphereocc/model/dcnv3.hpp"
#include "sphereocc/runtime.hpp"
#include "sphereocc/runtime/torch_layout.hpp"
#include "sphereocc/runtime/weights.hpp"

namespace sphereocc::model {

class internimage_builder {
 public:
  // dump(node, name) sees the stem ("backbone.stem") and every block
  // ("backbone.level<i>.block<j>").
  using dump_fn = std::function<void(rt::node_id, const std::string&)>;

  // Precondition: c.validate() passed and c.internimage().
  internimage_builder(rt::graph& g, rt::weight_store& w, const config& c, dump_fn dump)
      : g_(g), w_(w), c_(c), dump_(std::move(dump)) {}

  // Returns: the outputs of the levels in internimage_out_indices (before
  // their downsample), [1][H/2^(i+2)][W/2^(i+2)][C·2^i].
  // Throws rt::weights_error naming a missing or mis-shaped weight.
  std::array<rt::node_id, 3> build(rt::node_id image) {
    const std::int64_t c = c_.internimage_channels;
    const std::string stem = "img_backbone.patch_embed";
    rt::node_id x = conv(image, stem + ".conv1", c / 2, true);
    x = g_.gelu(layer_norm(x, stem + ".norm1.1"), stem + ".act");
    x = layer_norm(conv(x, stem + ".conv2", c, true), stem + ".norm2.1");
    dump_(x, "backbone.stem");
    std::array<rt::node_id, 3> out{};
    const std::size_t levels = c_.internimage_depths.size();
    for (std::size_t i = 0; i < levels; ++i) {
      const std::string p = "img_backbone.levels." + std::to_string(i);
      const std::int64_t channels = c << i;
      for (std::int64_t j = 0; j < c_.internimage_depths[i]; ++j) {
        x = block(x, p + ".blocks." + std::to_string(j), channels, c_.internimage_groups[i]);
        dump_(x, "backbone.level" + std::to_string(i) + ".block" + std::to_string(j));
      }
      if (!c_.internimage_post_norm) x = layer_norm(x, p + ".norm.0");
      for (std::size_t k = 0; k < 3; ++k)
        if (c_.internimage_out_indices[k] == static_cast<std::int64_t>(i)) out[k] = x;
      if (i + 1 < levels)
        x = layer_norm(conv(x, p + ".downsample.conv", 2 * channels, false), p + ".downsample.norm.1");
    }
    return out;
  }

 private:
  rt::node_id param(const std::string& name, const rt::shape& s) {
    rt::tensor t = w_.get(name, s);
    t.set_name(name);
    return g_.constant(std::move(t));
  }

  // A 3×3 stride-2 Conv2d, padding 1.
  rt::node_id conv(rt::node_id x, const std::string& name, std::int64_t c_out, bool bias) {
    const std::int64_t c_in = g_.at(x).shape.back();
    rt::tensor w = rt::conv_weight_from_torch(w_.get(name + ".weight", {c_out, c_in, 3, 3}));
    w.set_name(name + ".weight");
    return g_.conv(x, g_.constant(std::move(w)), bias ? param(name + ".bias", {c_out}) : rt::no_node,
                   {{2, 2}, {1, 1}, {1, 1}, 1}, name);
  }

  rt::node_id layer_norm(rt::node_id x, const std::string& name) {
    const std::int64_t c = g_.at(x).shape.back();
    return g_.layer_norm(x, param(name + ".weight", {c}), param(name + ".bias", {c}), 1e-6f, name);
  }

  rt::node_id linear(rt::node_id x, const std::string& name, std::int64_t n) {
    const std::int64_t k = g_.at(x).shape.back();
    rt::tensor w = rt::linear_weight_from_torch(w_.get(name + ".weight", {n, k}));
    w.set_name(name + ".weight");
    return g_.linear(x, g_.constant(std::move(w)), param(name + ".bias", {n}), name);
  }

  // The residual branch's value times γ (layer_scale) or as it is.
  rt::node_id scaled(rt::node_id branch, const std::string& gamma, std::int64_t channels) {
    if (!c_.internimage_layer_scale) return branch;
    return g_.mul(branch, param(gamma, {channels}), gamma + ".mul");
  }

  rt::node_id block(rt::node_id x, const std::string& p, std::int64_t channels, std::int64_t group) {
    const bool post = c_.internimage_post_norm;
    dcnv3_module_config dcn_config;
    dcn_config.channels = channels;
    dcn_config.groups = group;
    dcn_config.offset_scale = c_.internimage_offset_scale;
    auto dcn = [&](rt::node_id in) { return dcnv3_module(g_, w_, in, p + ".dcn", dcn_config); };
    auto mlp = [&](rt::node_id in) {
      const auto hidden = static_cast<std::int64_t>(static_cast<double>(channels) * c_.internimage_mlp_ratio);
      const rt::node_id h = g_.gelu(linear(in, p + ".mlp.fc1", hidden), p + ".mlp.act");
      return linear(h, p + ".mlp.fc2", channels);
    };
    const rt::node_id a = post ? layer_norm(dcn(x), p + ".norm1.0") : dcn(layer_norm(x, p + ".norm1.0"));
    x = g_.add(x, scaled(a, p + ".gamma1", channels), p + ".add1");
    const rt::node_id b = post ? layer_norm(mlp(x), p + ".norm2.0") : mlp(layer_norm(x, p + ".norm2.0"));
    return g_.add(x, scaled(b, p + ".gamma2", channels), p + ".add2");
  }

  rt::graph& g_;
  rt::weight_store& w_;
  const config& c_;
  dump_fn dump_;
};

}  // namespace sphereocc::model
