// SphereOcc's configuration: every knob of docs/spec.md §4, the same fields (and
// JSON) as the PyTorch reference's Config (tools/reference/sphereocc_ref/
// config.py), so that a weights file's "sphereocc_config" metadata says
// which network it holds.
//
// Conventions: grid levels are (X, Y, Z) voxel counts, finest first, over
// point_cloud_range = (x_min, y_min, z_min, x_max, y_max, z_max) in metres;
// the decoder output is twice the finest level per axis; images are W × H.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "sphereocc/detail/json.hpp"

namespace sphereocc::model {

class config_error : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

using level3 = std::array<std::int64_t, 3>;

struct config {
  // Backbone: "resnet" (mmdet ResNet, caffe style, frozen BN, DCNv2) or
  // "internimage" (OpenGVLab InternImage, DCNv3); three outputs at strides 8, 16, 32.
  std::string backbone = "resnet";
  // Preprocessing: the channel order of the network input ("bgr" or "rgb")
  // and the per-channel mean and std in that order: input = (pixel − mean) / std.
  std::string pixel_order = "bgr";
  std::array<double, 3> pixel_mean{103.530, 116.280, 123.675};
  std::array<double, 3> pixel_std{1, 1, 1};
  // ResNet: C3–C5.
  int depth = 101;
  std::int64_t stem_channels = 64;
  std::int64_t base_channels = 64;
  std::array<bool, 4> stage_with_dcn{false, false, true, true};
  // InternImage (upstream's knobs; no layer_scale is off, post_norm drops the
  // stage-output norms); out_indices pick the three levels the FPN takes.
  std::int64_t internimage_channels = 64;
  std::vector<std::int64_t> internimage_depths{4, 4, 18, 4};
  std::vector<std::int64_t> internimage_groups{4, 8, 16, 32};
  double internimage_mlp_ratio = 4;
  std::optional<double> internimage_layer_scale;
  bool internimage_post_norm = true;
  double internimage_offset_scale = 1;
  std::vector<std::int64_t> internimage_out_indices{1, 2, 3};
  // Input image and camera (docs/spec.md §1).
  std::int64_t image_width = 2496;
  std::int64_t image_height = 512;
  double phi_min = -0.815;
  double phi_max = std::numbers::pi / 2;
  // Content (W_img, H_img) of a right/bottom zero-padded input; with
  // upstream_normalisation the reference points are normalised by the
  // content but sample the padded map, as upstream does.
  std::optional<std::array<std::int64_t, 2>> content_size;
  bool upstream_normalisation = true;
  // Voxel grids (docs/spec.md §3).
  std::array<double, 6> point_cloud_range{-50, -50, -5, 50, 50, 3};
  std::vector<level3> grid_levels{{100, 100, 8}, {50, 50, 4}, {25, 25, 2}};
  // Neck and lifting.
  std::int64_t fpn_channels = 512;
  std::vector<std::int64_t> embed_dims{64, 128, 256};
  std::vector<std::int64_t> ffn_dims{128, 256, 512};
  std::vector<std::int64_t> num_layers{1, 3, 6};
  std::vector<std::int64_t> num_points{2, 4, 8};
  std::int64_t num_heads = 8;
  std::int64_t num_cams = 6;            // rows of cams_embeds (row 0 used)
  std::int64_t num_feature_levels = 4;  // rows of level_embeds (row 0 used)
  std::int64_t gn_groups = 16;
  // CSRR.
  bool csrr = true;
  std::int64_t csrr_dims = 16;
  std::int64_t csrr_kernel = 1;
  std::vector<level3> csrr_regions{{5, 5, 2}, {5, 5, 2}, {5, 5, 2}};
  // SER.
  bool ser = true;
  std::string ser_descriptor = "rtz";  // "rtz" [ρ, z, sin θ, cos θ] or "xyz" [x, y, z]
  // Padding of the lifting and SER samplers: "zeros" or "wrap_x".
  std::string padding = "zeros";
  // Decoder (upstream OccHead) and heads.
  std::vector<std::int64_t> conv_input{256, 256, 128, 128, 64, 64, 64};
  std::vector<std::int64_t> conv_output{256, 128, 128, 64, 64, 64, 32};
  std::vector<std::int64_t> upsample_strides{1, 2, 1, 2, 1, 2, 1};
  std::vector<std::int64_t> out_indices{0, 2, 4, 6};
  std::int64_t num_classes = 10;  // C + 1, class 0 = empty

  std::size_t levels() const { return grid_levels.size(); }
  bool bottleneck() const { return depth == 50 || depth == 101; }
  std::vector<std::int64_t> stage_blocks() const {
    switch (depth) {
      case 18: return {2, 2, 2, 2};
      case 34:
      case 50: return {3, 4, 6, 3};
      case 101: return {3, 4, 23, 3};
    }
    throw config_error("config: depth " + std::to_string(depth) + " is not one of 18, 34, 50, 101");
  }
  bool internimage() const { return backbone == "internimage"; }
  // Returns: the channels of the three backbone outputs (C3, C4, C5).
  std::array<std::int64_t, 3> backbone_channels() const {
    if (internimage()) {
      const auto& o = internimage_out_indices;
      return {internimage_channels << o[0], internimage_channels << o[1], internimage_channels << o[2]};
    }
    const std::int64_t e = bottleneck() ? 4 : 1;
    return {base_channels * 2 * e, base_channels * 4 * e, base_channels * 8 * e};
  }
  level3 output_size() const { return {2 * grid_levels[0][0], 2 * grid_levels[0][1], 2 * grid_levels[0][2]}; }

  // Throws config_error naming the first knob out of range or inconsistent
  // (the reference's rules, in its order).
  void validate() const;

  // Returns: an estimate of the bytes of float32 activations a forward pass
  // of this configuration holds: the backbone's and FPN's maps (three maps
  // per stage live at once), each level's volumes with their sampling
  // offsets, weights and geometry, the decoder's volumes stage by stage
  // with their heads, and the levels' camera and feature-level embeddings
  // (num_cams and num_feature_levels size nothing else). Computed in
  // double, so absurd sizes give a huge number, never an overflow; within a
  // small factor of the executor's plan, which is checked exactly afterwards
  // (model::network, docs/model.md).
  // Precondition: validate() passed.
  double estimated_bytes() const;

  // docs/spec.md §4 defaults: ResNet-101-DCN, 2496 × 512, 200 × 200 × 16, CSRR and SER on.
  static config baseline() { return {}; }
  // The paper's final SphereOcc: baseline() with InternImage-T (channels 64,
  // depths 4-4-18-4, groups 4-8-16-32, mlp_ratio 4, offset_scale 1,
  // layer_scale off, post_norm on, no head; the FPN takes levels 1–3) and
  // ImageNet RGB normalisation.
  static config sphereocc() {
    config c;
    c.backbone = "internimage";
    set_imagenet_rgb(c);
    return c;
  }
  // The CI parity configuration of the reference (config.py tiny()).
  static config tiny() {
    config c;
    c.depth = 50;
    c.stem_channels = c.base_channels = 16;
    c.image_width = 256;
    c.image_height = 64;
    c.phi_min = -0.5;
    c.point_cloud_range = {-20, -20, -5, 20, 20, 3};
    c.grid_levels = {{20, 20, 4}, {10, 10, 2}, {5, 5, 1}};
    c.fpn_channels = 64;
    c.embed_dims = {16, 32, 64};
    c.ffn_dims = {32, 64, 128};
    c.csrr_regions = {{5, 5, 2}, {5, 5, 2}, {5, 5, 1}};
    c.conv_input = {64, 32, 32, 16, 16, 16, 16};
    c.conv_output = {32, 32, 16, 16, 16, 16, 16};
    return c;
  }
  // tiny() with an InternImage backbone (config.py tiny_sphereocc()):
  // channels 16, depths 1-1-2-1, groups 2-4-8-16, ImageNet RGB input.
  static config tiny_sphereocc() {
    config c = tiny();
    c.backbone = "internimage";
    set_imagenet_rgb(c);
    c.internimage_channels = 16;
    c.internimage_depths = {1, 1, 2, 1};
    c.internimage_groups = {2, 4, 8, 16};
    return c;
  }
  // Returns: the preset of that name (sphereocc, baseline, full = baseline,
  // tiny, tiny_sphereocc), or nullopt.
  static std::optional<config> preset(std::string_view name) {
    if (name == "sphereocc") return sphereocc();
    if (name == "baseline" || name == "full") return baseline();
    if (name == "tiny") return tiny();
    if (name == "tiny_sphereocc") return tiny_sphereocc();
    return std::nullopt;
  }

  // Returns: the preset of that name, or the configuration in that JSON file
  // (at most 1 MiB). Throws config_error naming the file when it cannot be
  // read, is malformed or invalid.
  static config load(const std::string& name_or_path);
  // Returns: "ResNet-101" or "InternImage (channels 64, depths 4-4-18-4)".
  std::string backbone_name() const {
    if (!internimage()) return "ResNet-" + std::to_string(depth);
    std::string d;
    for (const auto n : internimage_depths) {
      if (!d.empty()) d += '-';
      d += std::to_string(n);
    }
    return "InternImage (channels " + std::to_string(internimage_channels) + ", depths " + d + ")";
  }

  // Returns: the configuration in a JSON object with the reference's keys
  // (unknown keys are an error; absent keys keep their defaults).
  // Throws config_error naming the key, or for an invalid configuration.
  static config from_json(std::string_view text);
  // Returns: the configuration as a JSON object with the reference's keys
  // (sorted, as the reference writes them); from_json reads it back.
  std::string to_json() const;

 private:
  static void set_imagenet_rgb(config& c) {
    c.pixel_order = "rgb";
    c.pixel_mean = {123.675, 116.28, 103.53};
    c.pixel_std = {58.395, 57.12, 57.375};
  }
  void validate_internimage() const;
};

inline void config::validate_internimage() const {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw config_error("config: " + what);
  };
  const auto& d = internimage_depths;
  const auto& g = internimage_groups;
  // The widest level has channels · 2^(levels − 1) channels, its MLP that
  // times mlp_ratio: at most 2^40 each, so that no product of them
  // overflows before the memory estimate refuses the size.
  constexpr double widest = 0x1p40;
  need(internimage_channels > 0 && internimage_channels % 2 == 0 && internimage_channels <= (std::int64_t{1} << 24),
       "internimage_channels must be positive, even and at most 2^24");
  need(d.size() >= 3 && g.size() == d.size() && d.size() < 16,
       "internimage_depths and internimage_groups need one entry per level");
  const double top = std::ldexp(static_cast<double>(internimage_channels), static_cast<int>(d.size()) - 1);
  for (const auto n : d) need(n >= 1, "internimage_depths must be positive");
  for (std::size_t i = 0; i < g.size(); ++i)
    need(g[i] >= 1 && (internimage_channels << i) % g[i] == 0, "internimage_groups[" + std::to_string(i) +
                                                                   "] = " + std::to_string(g[i]) +
                                                                   " does not divide the level's channels");
  need(std::isfinite(internimage_mlp_ratio) && internimage_mlp_ratio > 0 &&
           static_cast<double>(internimage_channels) * internimage_mlp_ratio >= 1 &&
           top * internimage_mlp_ratio <= widest,
       "internimage_mlp_ratio must be positive and give 1 to 2^40 hidden channels");
  need(!internimage_layer_scale || std::isfinite(*internimage_layer_scale),
       "internimage_layer_scale must be finite or null");
  need(std::isfinite(internimage_offset_scale), "internimage_offset_scale must be finite");
  const auto& o = internimage_out_indices;
  need(o.size() == 3 && o[0] >= 1 && o[1] == o[0] + 1 && o[2] == o[1] + 1 && o[2] < static_cast<std::int64_t>(d.size()),
       "internimage_out_indices must be 3 consecutive levels from level 1 on (strides 8, 16, 32)");
}

inline void config::validate() const {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw config_error("config: " + what);
  };
  need(backbone == "resnet" || backbone == "internimage",
       "backbone '" + backbone + "' is not one of ['resnet', 'internimage']");
  need(pixel_order == "bgr" || pixel_order == "rgb", "pixel_order '" + pixel_order + "' is not bgr or rgb");
  for (int i = 0; i < 3; ++i)
    need(std::isfinite(pixel_mean[i]) && std::isfinite(pixel_std[i]) && pixel_std[i] > 0,
         "pixel_mean and pixel_std need 3 finite values, std positive");
  if (internimage()) validate_internimage();
  stage_blocks();
  need(bottleneck() || !(stage_with_dcn[0] || stage_with_dcn[1] || stage_with_dcn[2] || stage_with_dcn[3]),
       "DCN needs a Bottleneck ResNet (depth 50 or 101)");
  need(stem_channels > 0 && base_channels > 0, "stem/base channels must be positive");
  need(image_width > 0 && image_height > 0 && image_width % 32 == 0 && image_height % 32 == 0,
       "image " + std::to_string(image_width) + "x" + std::to_string(image_height) +
           " must be positive multiples of 32");
  need(-std::numbers::pi / 2 <= phi_min && phi_min < phi_max && phi_max <= std::numbers::pi / 2,
       "need -pi/2 <= phi_min < phi_max <= pi/2");
  if (content_size) {
    const auto [w, h] = *content_size;
    need(0 < w && w <= image_width && 0 < h && h <= image_height, "content_size must fit the image");
    need(padding == "zeros" || (w == image_width && h == image_height),
         "wrap_x needs the content to fill the image width (no padding)");
  }
  for (int a = 0; a < 3; ++a)
    need(point_cloud_range[a] < point_cloud_range[a + 3], "point_cloud_range needs min < max");
  const std::size_t n = levels();
  need(n == 3, "the decoder of docs/spec.md §4 takes exactly 3 grid levels");
  need(embed_dims.size() == n && ffn_dims.size() == n && num_layers.size() == n && num_points.size() == n &&
           csrr_regions.size() == n,
       "embed_dims, ffn_dims, num_layers, num_points, csrr_regions need one entry per grid level");
  for (std::size_t l = 1; l < n; ++l)
    for (int a = 0; a < 3; ++a)
      need(grid_levels[l - 1][a] % 2 == 0 && grid_levels[l][a] == grid_levels[l - 1][a] / 2,
           "grid level " + std::to_string(l) + " must be half of level " + std::to_string(l - 1));
  for (std::size_t l = 0; l < n; ++l) {
    const auto L = std::to_string(l);
    need(num_heads > 0 && embed_dims[l] % num_heads == 0, "embed_dims[" + L + "] is not divisible by the heads");
    need(gn_groups > 0 && embed_dims[l] % gn_groups == 0, "embed_dims[" + L + "] is not divisible by gn_groups");
    need(num_layers[l] >= 1 && num_points[l] >= 1, "level " + L + " needs layers and points");
    for (int a = 0; a < 3; ++a)
      need(csrr_regions[l][a] >= 1 && grid_levels[l][a] % csrr_regions[l][a] == 0,
           "csrr_regions[" + L + "] does not divide level " + L);
  }
  need(csrr_kernel % 2 == 1 && csrr_kernel > 0, "csrr_kernel must be odd");
  need(ser_descriptor == "rtz" || ser_descriptor == "xyz", "ser_descriptor '" + ser_descriptor + "' is not rtz or xyz");
  need(padding == "zeros" || padding == "wrap_x", "padding '" + padding + "' is not zeros or wrap_x");
  const std::size_t k = conv_output.size();
  need(k == 7 && conv_input.size() == k && upsample_strides.size() == k,
       "conv_input, conv_output, upsample_strides need 7 entries");
  need(out_indices == std::vector<std::int64_t>{0, 2, 4, 6}, "out_indices must be (0, 2, 4, 6)");
  need(conv_input[0] == embed_dims[2], "conv_input[0] must equal embed_dims[2]");
  for (std::size_t i = 1; i < k; ++i)
    need(conv_input[i] == conv_output[i - 1],
         "conv_input[" + std::to_string(i) + "] != conv_output[" + std::to_string(i - 1) + "]");
  need(conv_output[1] == embed_dims[1] && conv_output[3] == embed_dims[0],
       "the skips need conv_output[1] == embed_dims[1] and conv_output[3] == embed_dims[0]");
  int doubling = 0;
  for (std::size_t i = 0; i < k; ++i) {
    need(conv_output[i] % gn_groups == 0, "conv_output not divisible by gn_groups");
    need(upsample_strides[i] == 1 || upsample_strides[i] == 2, "upsample_strides must hold 1s and 2s");
    doubling += upsample_strides[i] == 2;
  }
  need(doubling == 3, "upsample_strides must hold three 2s");
  need(num_classes >= 2, "num_classes must be at least 2");
  // The labels are uint8 and 255 is the protocols' ignore label.
  need(num_classes <= 255, "num_classes must be at most 255 (the labels are uint8, 255 means ignore)");
  // Sizes the reference's rules leave unchecked: negative ones would give
  // negative shapes and a meaningless memory estimate.
  need(fpn_channels > 0 && csrr_dims > 0 && num_cams > 0 && num_feature_levels > 0, "channel counts must be positive");
  for (const auto* dims : {&embed_dims, &ffn_dims, &conv_input, &conv_output})
    for (const std::int64_t d : *dims) need(d > 0, "channel counts must be positive");
  for (const auto& g : grid_levels)
    for (const std::int64_t n : g) need(n > 0, "grid levels must be positive");
}

inline double config::estimated_bytes() const {
  const double pixels = static_cast<double>(image_width) * static_cast<double>(image_height);
  const double expansion = bottleneck() ? 4 : 1;
  // Input, stem (stride 2) and its pooled map (stride 4).
  double floats = pixels * (3 + static_cast<double>(stem_channels) * (1.0 / 4 + 1.0 / 16));
  // Stage s at stride 4 · 2^s with base · expansion · 2^s channels; FPN at strides 8, 16, 32.
  for (int s = 0; s < 4; ++s)
    floats += 3 * pixels * static_cast<double>(base_channels) * expansion * std::pow(2.0, s) / std::pow(4.0, s + 2);
  for (int s = 0; s < 3; ++s) floats += 2 * pixels * static_cast<double>(fpn_channels) / std::pow(4.0, s + 3);
  auto voxels = [](const level3& g) {
    return static_cast<double>(g[0]) * static_cast<double>(g[1]) * static_cast<double>(g[2]);
  };
  for (std::size_t l = 0; l < levels(); ++l) {
    const double d = static_cast<double>(embed_dims[l]), f = static_cast<double>(ffn_dims[l]);
    const double samples = static_cast<double>(num_heads) * static_cast<double>(num_points[l]);
    floats += voxels(grid_levels[l]) *
              (6 * d + f + 3 * samples + 3 * static_cast<double>(num_points[l]) + static_cast<double>(num_classes));
    // The level's camera and feature-level embeddings, whose counts no
    // activation reflects.
    floats += (static_cast<double>(num_cams) + static_cast<double>(num_feature_levels)) * d;
  }
  // Decoder: from the coarsest level, each stride-2 deblock doubling every axis.
  double at = voxels(grid_levels.back());
  for (std::size_t i = 0; i < conv_output.size(); ++i) {
    if (upsample_strides[i] == 2) at *= 8;
    floats += at * (2 * static_cast<double>(conv_output[i]) + static_cast<double>(num_classes));
  }
  return 4 * floats;
}

namespace detail {

template <class T>
struct is_optional : std::false_type {};
template <class T>
struct is_optional<std::optional<T>> : std::true_type {};

// The plural noun of an array element in messages: "expected 3 numbers".
template <class T>
constexpr const char* json_plural() {
  if constexpr (std::is_same_v<T, bool>) return "booleans";
  else if constexpr (std::is_integral_v<T>) return "integers";
  else if constexpr (std::is_floating_point_v<T>) return "numbers";
  else return "values";
}

// Reads a configuration member of type T from JSON: booleans, integers
// (checked against T's range), numbers (null reads as NaN), strings, lists,
// fixed-size lists (exactly N entries) and optionals (null is absent).
// Throws sphereocc::detail::json_error for a value of another form.
template <class T>
void read_member(const sphereocc::detail::json_value& v, T& out) {
  if constexpr (is_optional<T>::value) {
    if (v.is_null()) out.reset();
    else read_member(v, out.emplace());
  } else if constexpr (std::is_same_v<T, bool>) {
    out = v.as<bool>("a boolean");
  } else if constexpr (std::is_integral_v<T>) {
    out = v.integer<T>();
  } else if constexpr (std::is_floating_point_v<T>) {
    out = v.real();
  } else if constexpr (std::is_same_v<T, std::string>) {
    out = v.string();
  } else if constexpr (requires { std::tuple_size<T>::value; }) {
    const auto& a = v.array();
    if (a.size() != out.size())
      throw sphereocc::detail::json_error("expected " + std::to_string(out.size()) + " " +
                                          json_plural<typename T::value_type>());
    for (std::size_t i = 0; i < a.size(); ++i) read_member(a[i], out[i]);
  } else {
    T values;
    for (const auto& x : v.array()) read_member(x, values.emplace_back());
    out = std::move(values);
  }
}

// Returns: the JSON form of a configuration member, the inverse of read_member
// (an absent optional is null, lists are arrays).
template <class T>
sphereocc::detail::json_value member_json(const T& value) {
  if constexpr (is_optional<T>::value) {
    return value ? member_json(*value) : sphereocc::detail::json_value();
  } else if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::string>) {
    return sphereocc::detail::json_value(value);
  } else {
    sphereocc::detail::json_array a;
    for (const auto& x : value) a.push_back(member_json(x));
    return sphereocc::detail::json_value(std::move(a));
  }
}

// A JSON key and the member it names.
template <class T>
struct config_key {
  std::string_view name;
  T config::*member;
};
template <class T>
config_key(std::string_view, T config::*) -> config_key<T>;

}  // namespace detail

// The configuration's JSON keys, one per member, declared once: from_json
// reads them and to_json writes them in this order, the reference's
// (json.dumps with sort_keys).
inline constexpr std::tuple config_keys{
    detail::config_key{"backbone", &config::backbone},
    detail::config_key{"base_channels", &config::base_channels},
    detail::config_key{"content_size", &config::content_size},
    detail::config_key{"conv_input", &config::conv_input},
    detail::config_key{"conv_output", &config::conv_output},
    detail::config_key{"csrr", &config::csrr},
    detail::config_key{"csrr_dims", &config::csrr_dims},
    detail::config_key{"csrr_kernel", &config::csrr_kernel},
    detail::config_key{"csrr_regions", &config::csrr_regions},
    detail::config_key{"depth", &config::depth},
    detail::config_key{"embed_dims", &config::embed_dims},
    detail::config_key{"ffn_dims", &config::ffn_dims},
    detail::config_key{"fpn_channels", &config::fpn_channels},
    detail::config_key{"gn_groups", &config::gn_groups},
    detail::config_key{"grid_levels", &config::grid_levels},
    detail::config_key{"image_height", &config::image_height},
    detail::config_key{"image_width", &config::image_width},
    detail::config_key{"internimage_channels", &config::internimage_channels},
    detail::config_key{"internimage_depths", &config::internimage_depths},
    detail::config_key{"internimage_groups", &config::internimage_groups},
    detail::config_key{"internimage_layer_scale", &config::internimage_layer_scale},
    detail::config_key{"internimage_mlp_ratio", &config::internimage_mlp_ratio},
    detail::config_key{"internimage_offset_scale", &config::internimage_offset_scale},
    detail::config_key{"internimage_out_indices", &config::internimage_out_indices},
    detail::config_key{"internimage_post_norm", &config::internimage_post_norm},
    detail::config_key{"num_cams", &config::num_cams},
    detail::config_key{"num_classes", &config::num_classes},
    detail::config_key{"num_feature_levels", &config::num_feature_levels},
    detail::config_key{"num_heads", &config::num_heads},
    detail::config_key{"num_layers", &config::num_layers},
    detail::config_key{"num_points", &config::num_points},
    detail::config_key{"out_indices", &config::out_indices},
    detail::config_key{"padding", &config::padding},
    detail::config_key{"phi_max", &config::phi_max},
    detail::config_key{"phi_min", &config::phi_min},
    detail::config_key{"pixel_mean", &config::pixel_mean},
    detail::config_key{"pixel_order", &config::pixel_order},
    detail::config_key{"pixel_std", &config::pixel_std},
    detail::config_key{"point_cloud_range", &config::point_cloud_range},
    detail::config_key{"ser", &config::ser},
    detail::config_key{"ser_descriptor", &config::ser_descriptor},
    detail::config_key{"stage_with_dcn", &config::stage_with_dcn},
    detail::config_key{"stem_channels", &config::stem_channels},
    detail::config_key{"upsample_strides", &config::upsample_strides},
    detail::config_key{"upstream_normalisation", &config::upstream_normalisation},
};
static_assert(std::apply(
                  [](const auto&... key) {
                    const std::array names{key.name...};
                    return std::ranges::adjacent_find(names, std::ranges::greater_equal{}) == names.end();
                  },
                  config_keys),
              "config_keys must be sorted and unique, as the reference writes them");

inline config config::from_json(std::string_view text) {
  using sphereocc::detail::json_error;
  sphereocc::detail::json_value doc;
  try {
    doc = sphereocc::detail::parse_json(text);
  } catch (const json_error& e) {
    throw config_error(std::string("config: malformed JSON: ") + e.what());
  }
  const sphereocc::detail::json_object* members = nullptr;
  try {
    members = &doc.as<sphereocc::detail::json_object>("an object");
  } catch (const json_error& e) {
    throw config_error(std::string("config: ") + e.what());
  }
  config c;
  for (const auto& member : *members) {
    // Not a structured binding: clang before 16 cannot capture one in a lambda.
    const std::string& key = member.first;
    const sphereocc::detail::json_value& v = member.second;
    const bool known = std::apply(
        [&](const auto&... k) {
          try {
            return ((k.name == key && (detail::read_member(v, c.*k.member), true)) || ...);
          } catch (const json_error& e) {
            throw config_error("config: key \"" + key + "\": " + e.what());
          }
        },
        config_keys);
    if (!known) throw config_error("config: unknown key \"" + key + "\"");
  }
  c.validate();
  return c;
}

inline config config::load(const std::string& name_or_path) {
  if (auto c = preset(name_or_path)) return *c;
  std::ifstream in(name_or_path, std::ios::binary);
  if (!in)
    throw config_error("config: '" + name_or_path +
                       "' is neither a preset (sphereocc, baseline, full, tiny, tiny_sphereocc) nor a readable file");
  constexpr std::size_t max_bytes = 1 << 20;
  std::string text(max_bytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > max_bytes) throw config_error(name_or_path + ": config file larger than 1 MiB");
  try {
    return from_json(text);
  } catch (const config_error& e) {
    throw config_error(name_or_path + ": " + e.what());
  }
}

inline std::string config::to_json() const {
  sphereocc::detail::json_object o;
  std::apply([&](const auto&... k) { (o.emplace_back(k.name, detail::member_json(this->*k.member)), ...); },
             config_keys);
  std::string out;
  sphereocc::detail::write_json(sphereocc::detail::json_value(std::move(o)), out);
  return out;
}

}  // namespace sphereocc::model
