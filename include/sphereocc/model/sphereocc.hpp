// SphereOcc's forward pass (docs/spec.md §4) on the runtime: ERP image → four
// occupancy logits and the labels of the finest.
//
// Weights are read by upstream SurroundOcc's state_dict names (mmdet ResNet
// or InternImage (model/internimage.hpp, selected by config.backbone), FPN,
// OccHead, PerceptionTransformer, OccEncoder, OccLayer, mmcv FFN),
// CSRR under pts_bbox_head.csrr.{l}, SER under pts_bbox_head.ser.{l}
// (docs/reference.md lists every name and shape). They are converted to the
// runtime's layouts once, at load: frozen BN folded into its convolution,
// conv weights tap-major, linear weights transposed, 3-D convolutions
// reordered for the runtime's [Z][Y][X][C] volumes (a Conv3d over PyTorch's
// (X, Y, Z) volume is the same convolution over (Z, Y, X) with its kernel
// axes reversed).
//
// Node names are the PyTorch module names, so the profile reads like the
// state_dict, and `stage_of` groups them into the paper's stages.
//
// Thread safety: a network runs one input at a time (its executor's rule);
// networks of their own may run at once from any threads on the default
// pool, with the outputs of serial runs (tests/concurrency).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/model/config.hpp"
#include "sphereocc/model/geometry.hpp"
#include "sphereocc/model/internimage.hpp"
#include "sphereocc/runtime.hpp"
#include "sphereocc/runtime/sampler_ops.hpp"
#include "sphereocc/runtime/torch_layout.hpp"
#include "sphereocc/runtime/weights.hpp"

namespace sphereocc::model {

class model_error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct run_result {
  std::array<rt::tensor, 4> logits;  // [C+1][X][Y][Z] per decoder stage, coarsest first
  std::vector<std::uint8_t> labels;  // [X][Y][Z] argmax of logits[3] (ties: the smaller class)
  // With dump_blocks: the reference's dump names; with keep_gates:
  // "csrr_gate.<level>". Runtime layouts.
  std::map<std::string, rt::tensor> blocks;
};

// How far `other` is from `reference`, two runs of one network on one input
// (bf16 against float, say): the finest logits' largest difference scaled by
// the reference's largest magnitude (NaN anywhere gives NaN), and the share
// of voxels with the same label (0 for empty results). Throws
// std::invalid_argument when the results differ in size.
struct agreement {
  double logits_error = 0, labels_same = 0;
};
inline agreement compare(const run_result& reference, const run_result& other) {
  const auto a = reference.logits[3].values<float>();
  const auto b = other.logits[3].values<float>();
  if (a.size() != b.size() || reference.labels.size() != other.labels.size())
    throw std::invalid_argument("compare: the two results differ in size");
  double scale = 0, worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    scale = std::max(scale, static_cast<double>(std::abs(a[i])));
    const double d = std::abs(static_cast<double>(b[i]) - a[i]);
    worst = std::isnan(d) ? d : std::max(worst, d);
  }
  std::size_t same = 0;
  for (std::size_t i = 0; i < reference.labels.size(); ++i) same += reference.labels[i] == other.labels[i];
  return {worst / std::max(scale, 1e-30),
          static_cast<double>(same) / static_cast<double>(std::max<std::size_t>(reference.labels.size(), 1))};
}

struct options {
  // Keep every block boundary (backbone.c3, fpn.p0, transfer.v0, lifting.0,
  // csrr.0, ser.0, decoder.0, ...) as a graph output, for parity tests.
  bool dump_blocks = false;
  // Keep the CSRR gain G = N · up(softmax(AvgPool_r(S))) of every level as
  // the output "csrr_gate.<level>", [1][Z][Y][X][1], for the gate map.
  bool keep_gates = false;
  // The most bytes a network may need: checked against the configuration's
  // estimate (config::estimated_bytes) before anything is built, then
  // against the executor's exact plan before it allocates.
  std::uint64_t max_bytes = default_max_bytes;
  static constexpr std::uint64_t default_max_bytes = std::uint64_t{32} << 30;  // 32 GiB
  // The precision of the direct convolutions', transposed convolutions' and
  // linear layers' products (rt::executor): float, or bf16 where
  // rt::kernels::bf16_supported(). The accuracy bf16 costs is in
  // docs/model.md.
  rt::kernels::precision precision = rt::kernels::precision::f32;
};

// The paper's stage of a node name: backbone, fpn, transfer, lifting.<l>,
// csrr, ser, decoder (deblocks, heads and the logits' layout change), other.
inline std::string stage_of(const std::string& node) {
  auto starts = [&](const char* p) { return node.rfind(p, 0) == 0; };
  if (starts("img_backbone")) return "backbone";
  if (starts("img_neck")) return "fpn";
  if (starts("pts_bbox_head.transfer_conv")) return "transfer";
  if (starts("pts_bbox_head.transformer.")) return "lifting." + node.substr(26, node.find('.', 26) - 26);
  if (starts("pts_bbox_head.csrr")) return "csrr";
  if (starts("pts_bbox_head.ser")) return "ser";
  if (starts("pts_bbox_head.deblocks") || starts("pts_bbox_head.occ") || starts("logits")) return "decoder";
  return "other";
}

class network {
 public:
  // Builds the graph of `c` from `weights`.
  // Throws config_error for an invalid config, model_error when the
  // configuration's estimated memory exceeds o.max_bytes (before any
  // allocation it sizes), rt::weights_error naming the tensor for a missing,
  // mis-shaped or unexpected weight or a BatchNorm variance below 0 or NaN,
  // std::length_error when the executor's plan exceeds o.max_bytes, and
  // std::runtime_error for o.precision bf16 where the CPU has no AVX-512 BF16.
  // Other weight values (NaN, ±Inf, huge) are used as they are.
  network(const config& c, rt::weight_store& weights, options o = {}, thread_pool& pool = default_pool())
      : config_(c), options_(o) {
    config_.validate();
    const double estimate = config_.estimated_bytes();
    if (!(estimate <= static_cast<double>(options_.max_bytes)))
      throw model_error("the configuration needs about " + std::to_string(estimate / double(1 << 30)) +
                        " GiB, more than the limit of " + std::to_string(double(options_.max_bytes) / double(1 << 30)) +
                        " GiB (options::max_bytes)");
    build(weights);
    weights.check_all_used();
    // The graph now holds every weight it converted (all but the per-channel
    // parameters) as its own copy, and the executor packs those again and
    // releases the graph's copy: the file's pages, the converted copies and
    // the packed ones are never all resident at once.
    weights.release_resident();
    executor_ =
        std::make_unique<rt::executor>(graph_, pool, options_.max_bytes, rt::release_packed, options_.precision);
  }
  // Non-copyable and non-movable: the executor refers to this object's graph.
  // Hold networks by std::unique_ptr to move them.
  network(const network&) = delete;
  network& operator=(const network&) = delete;
  ~network() = default;

  // Returns: the configuration stored in a weights file's metadata
  // ("sphereocc_config", written by the reference).
  // Throws model_error when the file has none.
  static config config_of(const rt::weight_store& weights) {
    const auto it = weights.metadata().find("sphereocc_config");
    if (it == weights.metadata().end())
      throw model_error(weights.file_name() + ": no \"sphereocc_config\" metadata; pass the configuration");
    return config::from_json(it->second);
  }

  // Returns: where the weights' values come from ("sphereocc_provenance",
  // written by the reference: "untrained: seeded initialisation (seed N)",
  // "converted from <checkpoint>", or by tools/train "trained on synthetic
  // scenes (...), N iterations, commit C, seed S; not the paper's weights"),
  // or "unknown" when the file does not say.
  static std::string provenance_of(const rt::weight_store& weights) {
    const auto it = weights.metadata().find("sphereocc_provenance");
    return it == weights.metadata().end() ? "unknown" : it->second;
  }
  // Returns: whether the weights are known to be trained (converted from a
  // checkpoint or trained by tools/train); the demo and the CLI say plainly
  // when they are not, and print the provenance either way.
  static bool trained(const rt::weight_store& weights) {
    const std::string p = provenance_of(weights);
    return p.rfind("converted", 0) == 0 || p.rfind("trained on synthetic scenes", 0) == 0;
  }

  const config& configuration() const { return config_; }

  // Returns: the mean seconds per run of each stage (stage_of) over the runs
  // the executor's profile holds; empty before the first run.
  std::map<std::string, double> stage_seconds() const {
    std::map<std::string, double> stages;
    const auto& nodes = graph_.nodes();
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const auto& p = executor_->profile()[i];
      if (p.runs) stages[stage_of(nodes[i].name)] += p.seconds / static_cast<double>(p.runs);
    }
    return stages;
  }
  const rt::graph& graph() const { return graph_; }
  rt::executor& executor() { return *executor_; }

  // Runs the network on `input`: [1][H][W][3] float, normalised as the
  // configuration says (preprocess() makes it from an RGB image).
  // Throws model_error for an input of another size or channel count.
  run_result run(const rt::tensor& input) {
    const rt::shape want{1, config_.image_height, config_.image_width, 3};
    if (input.type() != rt::dtype::f32 || !(input.shape() == want))
      throw model_error("input image is " + std::string(name_of(input.type())) + input.shape().str() +
                        ", the network needs f32" + want.str() + " ([N][H][W][" + config_.pixel_order + "])");
    auto outputs = executor_->run({{"image", input}});
    run_result r;
    for (std::size_t s = 0; s < 4; ++s) r.logits[s] = outputs.at("logits." + std::to_string(s));
    const auto& last = r.logits[3];
    const std::int64_t classes = last.shape()[0], voxels = last.numel() / classes;
    const float* v = last.data<float>();
    r.labels.resize(static_cast<std::size_t>(voxels));
    for (std::int64_t i = 0; i < voxels; ++i) {
      std::int64_t best = 0;
      for (std::int64_t k = 1; k < classes; ++k)
        if (v[k * voxels + i] > v[best * voxels + i]) best = k;
      r.labels[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(best);
    }
    for (auto& [name, t] : outputs)
      if (name.rfind("logits.", 0) != 0) r.blocks.emplace(name, std::move(t));
    return r;
  }

  // Returns: [1][H][W][3], the channels in config.pixel_order, (pixel −
  // pixel_mean) / pixel_std in float (the reference's arithmetic), from an
  // interleaved 8-bit RGB image of the network's size. Caffe BGR for the
  // ResNet presets (means 103.530, 116.280, 123.675, std 1), ImageNet RGB
  // for InternImage.
  // Throws model_error for another size or channel count.
  rt::tensor preprocess(std::span<const std::uint8_t> rgb, std::int64_t width, std::int64_t height,
                        std::int64_t channels) const {
    if (width != config_.image_width || height != config_.image_height || channels != 3 ||
        static_cast<std::int64_t>(rgb.size()) != width * height * 3)
      throw model_error("image is " + std::to_string(width) + "x" + std::to_string(height) + "x" +
                        std::to_string(channels) + ", the network needs " + std::to_string(config_.image_width) + "x" +
                        std::to_string(config_.image_height) + " RGB");
    rt::tensor t = rt::tensor::empty(rt::dtype::f32, {1, height, width, 3}, "image");
    float* out = t.data<float>();
    const bool bgr = config_.pixel_order == "bgr";
    float mean[3], std[3];
    for (int c = 0; c < 3; ++c) {
      mean[c] = static_cast<float>(config_.pixel_mean[c]);
      std[c] = static_cast<float>(config_.pixel_std[c]);
    }
    for (std::int64_t p = 0; p < width * height; ++p)
      for (int c = 0; c < 3; ++c)
        out[p * 3 + c] = (static_cast<float>(rgb[p * 3 + (bgr ? 2 - c : c)]) - mean[c]) / std[c];
    return t;
  }

 private:
  using node_id = rt::node_id;
  static constexpr node_id none = rt::no_node;

  // --- weights ---------------------------------------------------------------
  rt::weight_store* w_ = nullptr;

  node_id constant(rt::tensor t, const std::string& name) {
    t.set_name(name);
    return graph_.constant(std::move(t));
  }
  node_id param(const std::string& name, const rt::shape& s) { return constant(w_->get(name, s), name); }
  node_id vector_param(const std::string& name, std::int64_t n) { return param(name, {n}); }
  node_id values_constant(const std::vector<float>& v, const rt::shape& s, const std::string& name) {
    rt::tensor t = rt::tensor::empty(rt::dtype::f32, s, name);
    std::copy(v.begin(), v.end(), t.data<float>());
    return graph_.constant(std::move(t));
  }

  // A frozen BatchNorm's parameters, checked and folded into conv weight w
  // (runtime layout); returns the bias.
  // Throws rt::weights_error naming the file and the BatchNorm for a
  // negative or NaN running_var.
  std::vector<float> fold_bn(rt::tensor& w, const std::string& bn) {
    const std::int64_t c = w.shape().back();
    std::vector<float> bias;
    auto get = [&](const char* n) { return w_->get(bn + "." + n, {c}); };
    const rt::tensor gamma = get("weight"), beta = get("bias"), mean = get("running_mean"), var = get("running_var");
    try {
      rt::fold_batch_norm(w, bias, gamma.values<float>(), beta.values<float>(), mean.values<float>(),
                          var.values<float>(), 1e-5f);
    } catch (const std::invalid_argument& e) {  // sizes were checked by get(): a variance below 0 or NaN
      throw rt::weights_error(w_->file_name() + ": weight '" + bn + ".running_var': " + e.what());
    }
    return bias;
  }

  // A Conv2d [C_out][C_in][k][k] (no bias) followed by frozen BN `bn` (folded
  // into it), plus `residual` when given, then ReLU when `relu`: one node, the
  // addition and the ReLU in its write-back.
  node_id conv_bn(node_id x, const std::string& conv, const std::string& bn, std::int64_t c_out, std::int64_t k,
                  std::int64_t stride, bool relu, node_id residual = rt::no_node) {
    const std::int64_t c_in = graph_.at(x).shape.back();
    rt::tensor w = rt::conv_weight_from_torch(w_->get(conv + ".weight", {c_out, c_in, k, k}));
    const auto bias = fold_bn(w, bn);
    return graph_.conv(x, constant(std::move(w), conv + ".weight"), values_constant(bias, {c_out}, conv + ".bias"),
                       {{stride, stride}, {k / 2, k / 2}, {1, 1}, 1, relu}, conv, residual);
  }

  // A Conv2d with bias (FPN, transfer convs, DCN offsets).
  node_id conv2d(node_id x, const std::string& name, std::int64_t c_out, std::int64_t k) {
    const std::int64_t c_in = graph_.at(x).shape.back();
    return graph_.conv(
        x, constant(rt::conv_weight_from_torch(w_->get(name + ".weight", {c_out, c_in, k, k})), name + ".weight"),
        vector_param(name + ".bias", c_out), {{1, 1}, {k / 2, k / 2}, {1, 1}, 1}, name);
  }

  // PyTorch Conv3d weight [C_out][C_in][kX][kY][kZ] → runtime [kZ][kY][kX][C_in][C_out].
  rt::tensor conv3d_weight(const std::string& name, std::int64_t c_out, std::int64_t c_in, std::int64_t k) {
    rt::tensor w = w_->get(name, {c_out, c_in, k, k, k});
    return rt::detail::permuted(w, {4, 3, 2, 1, 0}, "conv3d_weight");
  }
  node_id conv3d(node_id x, const std::string& name, std::int64_t c_out, std::int64_t k, bool bias) {
    const std::int64_t c_in = graph_.at(x).shape.back();
    return graph_.conv(x, constant(conv3d_weight(name + ".weight", c_out, c_in, k), name + ".weight"),
                       bias ? vector_param(name + ".bias", c_out) : none, {{}, {k / 2, k / 2, k / 2}, {}, 1}, name);
  }
  node_id group_norm(node_id x, const std::string& name) {
    const std::int64_t c = graph_.at(x).shape.back();
    return graph_.group_norm(x, vector_param(name + ".weight", c), vector_param(name + ".bias", c), config_.gn_groups,
                             1e-5f, name);
  }
  node_id linear(node_id x, const std::string& name, std::int64_t n) {
    const std::int64_t k = graph_.at(x).shape.back();
    return graph_.linear(x, constant(rt::linear_weight_from_torch(w_->get(name + ".weight", {n, k})), name + ".weight"),
                         vector_param(name + ".bias", n), name);
  }
  node_id layer_norm(node_id x, const std::string& name) {
    const std::int64_t c = graph_.at(x).shape.back();
    return graph_.layer_norm(x, vector_param(name + ".weight", c), vector_param(name + ".bias", c), 1e-5f, name);
  }

  void dump(node_id x, const std::string& name) {
    if (!options_.dump_blocks) return;
    graph_.output(graph_.reshape(x, graph_.at(x).shape, name + ".out"), name);
  }

  // --- backbone: mmdet ResNet, caffe style ----------------------------------
  node_id dcn(node_id x, const std::string& name, std::int64_t planes, const std::string& bn) {
    // conv_offset: 3×3 conv to 27 channels, chunked (o1, o2, m): the 18
    // offsets (dy, dx per tap) and the 9 mask logits, split into two convs at
    // load so no slicing is needed.
    const std::int64_t c_in = graph_.at(x).shape.back();
    const rt::tensor ow = w_->get(name + ".conv_offset.weight", {27, c_in, 3, 3});
    const rt::tensor ob = w_->get(name + ".conv_offset.bias", {27});
    auto rows = [&](const rt::tensor& t, std::int64_t begin, std::int64_t count, const std::string& n) {
      const std::int64_t row = t.numel() / t.shape()[0];
      std::vector<std::int64_t> dims(t.shape().dims().begin(), t.shape().dims().end());
      dims[0] = count;
      rt::tensor out = rt::tensor::empty(rt::dtype::f32, rt::shape(dims), n);
      std::copy_n(t.data<float>() + begin * row, count * row, out.data<float>());
      return out;
    };
    auto offset_conv = [&](std::int64_t begin, std::int64_t count, const std::string& n) {
      return graph_.conv(x, constant(rt::conv_weight_from_torch(rows(ow, begin, count, n)), n + ".weight"),
                         constant(rows(ob, begin, count, n + ".bias"), n + ".bias"), {{1, 1}, {1, 1}, {1, 1}, 1}, n);
    };
    const node_id offset = offset_conv(0, 18, name + ".conv_offset.offset");
    const node_id mask = graph_.sigmoid(offset_conv(18, 9, name + ".conv_offset.mask"), name + ".mask");
    rt::tensor w = rt::conv_weight_from_torch(w_->get(name + ".weight", {planes, c_in, 3, 3}));
    const auto bias = fold_bn(w, bn);
    // [kH][kW][C_in][C_out] → the sampler's [C_out][kH][kW][C_in]
    rt::tensor ohwi = rt::detail::permuted(w, {3, 0, 1, 2}, "dcn_weight");
    return rt::modulated_deform_conv(graph_, x, offset, mask, constant(std::move(ohwi), name + ".weight"),
                                     values_constant(bias, {planes}, name + ".bias"), name,
                                     {.bf16 = options_.precision == rt::kernels::precision::bf16});
  }

  node_id bottleneck(node_id x, const std::string& p, std::int64_t planes, std::int64_t stride, bool dcn_block,
                     bool downsample) {
    node_id out = conv_bn(x, p + ".conv1", p + ".bn1", planes, 1, stride, true);  // caffe: stride on conv1
    out = dcn_block ? graph_.relu(dcn(out, p + ".conv2", planes, p + ".bn2"), p + ".conv2.relu")
                    : conv_bn(out, p + ".conv2", p + ".bn2", planes, 3, 1, true);
    const node_id identity =
        downsample ? conv_bn(x, p + ".downsample.0", p + ".downsample.1", planes * 4, 1, stride, false) : x;
    return conv_bn(out, p + ".conv3", p + ".bn3", planes * 4, 1, 1, true, identity);
  }

  node_id basic_block(node_id x, const std::string& p, std::int64_t planes, std::int64_t stride, bool downsample) {
    const node_id out = conv_bn(x, p + ".conv1", p + ".bn1", planes, 3, stride, true);
    const node_id identity =
        downsample ? conv_bn(x, p + ".downsample.0", p + ".downsample.1", planes, 1, stride, false) : x;
    return conv_bn(out, p + ".conv2", p + ".bn2", planes, 3, 1, true, identity);
  }

  std::array<node_id, 3> backbone(node_id image) {
    const auto& c = config_;
    if (c.internimage()) {
      internimage_builder ii(graph_, *w_, c, [this](node_id x, const std::string& name) { dump(x, name); });
      const auto out = ii.build(image);
      for (std::size_t i = 0; i < 3; ++i) dump(out[i], "backbone.c" + std::to_string(i + 3));
      return out;
    }
    node_id x = conv_bn(image, "img_backbone.conv1", "img_backbone.bn1", c.stem_channels, 7, 2, true);
    x = graph_.max_pool2d(x, {3, 2, 1}, "img_backbone.maxpool");
    const auto blocks = c.stage_blocks();
    const std::int64_t expansion = c.bottleneck() ? 4 : 1;
    std::int64_t inplanes = c.stem_channels;
    std::array<node_id, 3> out{};
    for (std::size_t i = 0; i < 4; ++i) {
      const std::int64_t planes = c.base_channels << i, stride = i == 0 ? 1 : 2;
      for (std::int64_t b = 0; b < blocks[i]; ++b) {
        const std::string p = "img_backbone.layer" + std::to_string(i + 1) + "." + std::to_string(b);
        const bool down = b == 0 && (stride != 1 || inplanes != planes * expansion);
        const std::int64_t s = b == 0 ? stride : 1;
        x = c.bottleneck() ? bottleneck(x, p, planes, s, c.stage_with_dcn[i], down)
                           : basic_block(x, p, planes, s, down);
        inplanes = planes * expansion;
      }
      if (i >= 1) {
        out[i - 1] = x;
        dump(x, "backbone.c" + std::to_string(i + 2));
      }
    }
    return out;
  }

  // --- neck: FPN -------------------------------------------------------------
  std::array<node_id, 3> fpn(const std::array<node_id, 3>& c) {
    const std::int64_t d = config_.fpn_channels;
    std::array<node_id, 3> lateral{}, out{};
    for (std::size_t i = 0; i < 3; ++i)
      lateral[i] = conv2d(c[i], "img_neck.lateral_convs." + std::to_string(i) + ".conv", d, 1);
    for (std::size_t i = 2; i > 0; --i) {
      const std::string n = "img_neck.top_down." + std::to_string(i);
      lateral[i - 1] = graph_.add(lateral[i - 1], graph_.upsample_nearest(lateral[i], {{2, 2}}, n + ".upsample"), n);
    }
    for (std::size_t i = 0; i < 3; ++i) {
      out[i] = conv2d(lateral[i], "img_neck.fpn_convs." + std::to_string(i) + ".conv", d, 3);
      dump(out[i], "fpn.p" + std::to_string(i));
    }
    return out;
  }

  // --- deformable attention around the reference points -----------------------
  // q [M][D] → offsets and softmax weights → the MSDA of `value` [S][D] (already
  // projected) at reference [M][2] + offset / [W, H].
  node_id attend(node_id q, node_id value, node_id reference, const std::string& p, std::size_t level,
                 std::int64_t height, std::int64_t width) {
    const std::int64_t m = graph_.at(q).shape[0], heads = config_.num_heads, points = config_.num_points[level];
    node_id offsets = graph_.reshape(linear(q, p + ".sampling_offsets", heads * points * 2), {m, heads, 1, points, 2},
                                     p + ".sampling_offsets.view");
    const node_id inv_wh =
        values_constant({1.0f / static_cast<float>(width), 1.0f / static_cast<float>(height)}, {2}, p + ".inv_wh");
    offsets = graph_.mul(offsets, inv_wh, p + ".normalise");
    const node_id locations =
        graph_.add(graph_.reshape(reference, {m, 1, 1, 1, 2}, p + ".reference.view"), offsets, p + ".locations");
    node_id weights = graph_.softmax(graph_.reshape(linear(q, p + ".attention_weights", heads * points),
                                                    {m, heads, points}, p + ".attention_weights.view"),
                                     p + ".softmax");
    weights = graph_.reshape(weights, {m, heads, 1, points}, p + ".weights.view");
    const auto pad = config_.padding == "wrap_x" ? sampling_padding::wrap_x() : sampling_padding::zeros();
    return rt::deformable_attention(graph_, value, locations, weights, {{height, width, 0}}, heads, pad, p + ".msda");
  }

  // --- initial lifting of one level ---------------------------------------------
  node_id lifting(std::size_t l, node_id v, const level_geometry& geo) {
    const auto& c = config_;
    const std::string p = "pts_bbox_head.transformer." + std::to_string(l);
    const std::int64_t d = c.embed_dims[l], n = geo.voxels;
    const auto& vs = graph_.at(v).shape;
    const std::int64_t height = vs[1], width = vs[2];
    // value = V_l flattened + cams_embeds[0] + level_embeds[0]
    const rt::tensor cams = w_->get(p + ".cams_embeds", {c.num_cams, d});
    const rt::tensor lvls = w_->get(p + ".level_embeds", {c.num_feature_levels, d});
    std::vector<float> embed(static_cast<std::size_t>(d));
    for (std::int64_t i = 0; i < d; ++i)
      embed[static_cast<std::size_t>(i)] = cams.data<float>()[i] + lvls.data<float>()[i];
    const node_id value = graph_.add(graph_.reshape(v, {height * width, d}, p + ".value.view"),
                                     values_constant(embed, {d}, p + ".embeds"), p + ".value");
    node_id query = param("pts_bbox_head.volume_embedding." + std::to_string(l) + ".weight", {n, d});
    const std::int64_t m = static_cast<std::int64_t>(geo.visible.size());
    rt::tensor index = rt::tensor::empty(rt::dtype::i64, {m}, p + ".visible");
    std::copy(geo.visible.begin(), geo.visible.end(), index.data<std::int64_t>());
    const node_id visible = graph_.constant(std::move(index));
    std::vector<float> ref_visible;
    for (auto q : geo.visible) {
      ref_visible.push_back(geo.reference[2 * static_cast<std::size_t>(q)]);
      ref_visible.push_back(geo.reference[2 * static_cast<std::size_t>(q) + 1]);
    }
    const node_id reference = values_constant(ref_visible, {m, 2}, p + ".reference_points");
    const auto& [nx, ny, nz] = c.grid_levels[l];
    for (std::int64_t layer = 0; layer < c.num_layers[l]; ++layer) {
      const std::string lp = p + ".encoder.layers." + std::to_string(layer);
      const std::string ap = lp + ".attentions.0";
      // SpatialCrossAttention: visible queries attend; the others get 0;
      // output_proj for all, plus the layer input.
      const node_id projected = linear(value, ap + ".deformable_attention.value_proj", d);
      const node_id attended = attend(graph_.gather_rows(query, visible, ap + ".gather"), projected, reference,
                                      ap + ".deformable_attention", l, height, width);
      const node_id slots = graph_.scatter_rows(attended, visible, n, ap + ".scatter");
      query = graph_.add(linear(slots, ap + ".output_proj", d), query, ap + ".residual");
      query = layer_norm(query, lp + ".norms.0");
      // FFN: Linear → ReLU → Linear, plus the input.
      const node_id hidden = graph_.relu(linear(query, lp + ".ffns.0.layers.0.0", c.ffn_dims[l]), lp + ".ffns.0.relu");
      query = graph_.add(linear(hidden, lp + ".ffns.0.layers.1", d), query, lp + ".ffns.0.residual");
      query = layer_norm(query, lp + ".norms.1");
      // Two Conv3d–GN–ReLU on the volume, plus the queries.
      node_id volume = graph_.reshape(query, {1, nz, ny, nx, d}, lp + ".volume");
      for (int b = 0; b < 2; ++b) {
        const std::string bp = lp + ".deblock." + std::to_string(b);
        volume = graph_.relu(group_norm(conv3d(volume, bp + ".0", d, 3, false), bp + ".1"), bp + ".2");
      }
      query = graph_.add(query, graph_.reshape(volume, {n, d}, lp + ".flat"), lp + ".residual");
    }
    return query;
  }

  // --- CSRR of one level ---------------------------------------------------------
  node_id csrr(std::size_t l, node_id f, const level_geometry& geo) {
    const auto& c = config_;
    const std::string p = "pts_bbox_head.csrr." + std::to_string(l);
    const auto& [nx, ny, nz] = c.grid_levels[l];
    const std::int64_t d = c.embed_dims[l];
    const node_id volume = graph_.reshape(f, {1, nz, ny, nx, d}, p + ".volume");
    const node_id descriptor = values_constant(geo.csrr, {1, nz, ny, nx, 6}, p + ".descriptor");
    // E = ReLU(Conv1×1×1(C)); S = ψ([F; E]).
    const node_id embed =
        graph_.relu(conv3d(descriptor, p + ".coord_embed", c.csrr_dims, 1, true), p + ".coord_embed.relu");
    const node_id score = conv3d(graph_.concat(volume, embed, p + ".concat"), p + ".saliency", 1, c.csrr_kernel, true);
    // G = N · up(softmax(AvgPool_r(S))); F̄ = F + G ⊙ b.
    const auto& r = c.csrr_regions[l];
    const std::vector<std::int64_t> region{r[2], r[1], r[0]};  // (Z, Y, X)
    const node_id pooled = graph_.avg_pool(score, {region, {}}, p + ".regions");
    const auto& ps = graph_.at(pooled).shape;
    const std::int64_t regions = ps.numel();
    const node_id attention =
        graph_.reshape(graph_.softmax(graph_.reshape(pooled, {1, regions}, p + ".regions.flat"), p + ".softmax"), ps,
                       p + ".attention");
    const node_id gain = graph_.mul(graph_.upsample_nearest(attention, {region}, p + ".upsample"),
                                    values_constant({static_cast<float>(regions)}, {1}, p + ".count"), p + ".gain");
    if (options_.keep_gates)
      graph_.output(graph_.reshape(gain, graph_.at(gain).shape, p + ".gain.out"), "csrr_gate." + std::to_string(l));
    const node_id bias = graph_.mul(gain, vector_param(p + ".region_bias", d), p + ".gate");
    return graph_.reshape(graph_.add(volume, bias, p + ".residual"), {geo.voxels, d}, p + ".flat");
  }

  // --- SER of one level ------------------------------------------------------------
  node_id ser(std::size_t l, node_id q, node_id v, const level_geometry& geo) {
    const auto& c = config_;
    const std::string p = "pts_bbox_head.ser." + std::to_string(l);
    const std::int64_t d = c.embed_dims[l], n = geo.voxels;
    const auto& vs = graph_.at(v).shape;
    const std::int64_t height = vs[1], width = vs[2];
    const auto inputs = static_cast<std::int64_t>(geo.ser.size()) / n;
    // q̃ = q + MLP(t), MLP = Linear → SiLU → Linear.
    const node_id t = values_constant(geo.ser, {n, inputs}, p + ".descriptor");
    const node_id mlp =
        linear(graph_.silu(linear(t, p + ".pos_embed.0", d), p + ".pos_embed.1"), p + ".pos_embed.2", d);
    const node_id conditioned = graph_.add(q, mlp, p + ".conditioned");
    // Every voxel re-queries W^v V_l (no embeddings) around its reference point.
    const node_id value = linear(graph_.reshape(v, {height * width, d}, p + ".value.view"), p + ".value_proj", d);
    const node_id reference = values_constant(geo.reference, {n, 2}, p + ".reference_points");
    const node_id evidence = attend(conditioned, value, reference, p, l, height, width);
    return graph_.add(q, linear(evidence, p + ".output_proj", d), p + ".residual");
  }

  // --- the whole graph ---------------------------------------------------------------
  void build(rt::weight_store& weights) {
    w_ = &weights;
    const auto& c = config_;
    const node_id image = graph_.input("image", rt::dtype::f32, {1, c.image_height, c.image_width, 3});
    // Backbone and neck: C3, C4, C5 → P0, P1, P2 (strides 8, 16, 32).
    const auto pyramid = fpn(backbone(image));

    std::array<node_id, 3> levels{};
    for (std::size_t l = 0; l < 3; ++l) {
      const level_geometry geo = make_level_geometry(c, l);
      const auto& [nx, ny, nz] = c.grid_levels[l];
      const std::int64_t d = c.embed_dims[l];
      // Transfer conv: V_l = ReLU(Conv1×1(P_l)).
      const std::string tp = "pts_bbox_head.transfer_conv." + std::to_string(l) + ".0";
      const node_id v =
          graph_.relu(conv2d(pyramid[l], tp, d, 1), "pts_bbox_head.transfer_conv." + std::to_string(l) + ".1");
      dump(v, "transfer.v" + std::to_string(l));
      // Initial lifting, then CSRR and SER.
      node_id f = lifting(l, v, geo);
      dump(f, "lifting." + std::to_string(l));
      if (c.csrr) {
        f = csrr(l, f, geo);
        dump(f, "csrr." + std::to_string(l));
      }
      if (c.ser) {
        f = ser(l, f, v, geo);
        dump(f, "ser." + std::to_string(l));
      }
      levels[l] = graph_.reshape(f, {1, nz, ny, nx, d}, "level." + std::to_string(l));
    }

    // Decoder: seven deblocks from the coarsest level; skips after 1 and 3;
    // heads after 0, 2, 4, 6.
    node_id x = levels[2];
    std::size_t head = 0;
    for (std::size_t i = 0; i < 7; ++i) {
      const std::string p = "pts_bbox_head.deblocks." + std::to_string(i);
      const std::int64_t c_out = c.conv_output[i];
      if (c.upsample_strides[i] == 2) {
        const std::int64_t c_in = graph_.at(x).shape.back();
        // [C_in][C_out][aX][aY][aZ] → [C_in][aZ][aY][aX][C_out]
        rt::tensor w =
            rt::detail::permuted(w_->get(p + ".0.weight", {c_in, c_out, 2, 2, 2}), {0, 4, 3, 2, 1}, "deconv");
        x = graph_.conv_transpose3d(x, constant(std::move(w), p + ".0.weight"), none, p + ".0");
      } else {
        x = conv3d(x, p + ".0", c_out, 3, false);
      }
      x = graph_.relu(group_norm(x, p + ".1"), p + ".2");
      if (i == 1) x = graph_.add(x, levels[1], p + ".skip");
      if (i == 3) x = graph_.add(x, levels[0], p + ".skip");
      dump(x, "decoder." + std::to_string(i));
      if (i % 2 == 0) {
        const std::string hp = "pts_bbox_head.occ." + std::to_string(head);
        const node_id logits = conv3d(x, hp, c.num_classes, 1, false);
        // [1][Z][Y][X][C+1] → PyTorch's (C+1, X, Y, Z)
        const auto& s = graph_.at(logits).shape;
        const node_id flat = graph_.reshape(logits, {s[1], s[2], s[3], s[4]}, hp + ".view");
        graph_.output(graph_.permute(flat, {3, 2, 1, 0}, hp + ".permute"), "logits." + std::to_string(head));
        ++head;
      }
    }
    w_ = nullptr;
  }

  config config_;
  options options_;
  rt::graph graph_;
  std::unique_ptr<rt::executor> executor_;
};

}  // namespace sphereocc::model
