// Hostile weight values: a frozen BatchNorm whose running variances are all
// negative or NaN is a weights_error naming it (not another exception);
// NaN, ±Inf and huge values anywhere else are used as they are, and the
// network still runs into labels of its classes.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "io/io_test_support.hpp"
#include "sphereocc/io/safetensors.hpp"
#include "sphereocc/model/sphereocc.hpp"

using namespace sphereocc;

namespace {

// The weights of `file` with every element of tensor `name` set to `value`.
rt::weight_store with_values(const io::safetensors_file& file, const std::string& name, float value) {
  std::vector<std::vector<std::byte>> copies;
  std::vector<io::tensor_view> views;
  for (const auto& t : file.tensors()) {
    copies.emplace_back(t.data.begin(), t.data.end());
    if (t.name == name)
      for (std::size_t i = 0; i + sizeof value <= copies.back().size(); i += sizeof value)
        std::memcpy(copies.back().data() + i, &value, sizeof value);
    views.push_back({t.name, t.dtype, t.shape, copies.back(), {}});
  }
  REQUIRE(file.find(name));
  return rt::weight_store(io::parse_safetensors(io::serialize_safetensors(views, file.metadata()), "hostile"));
}

// Returns: the labels of one run on a fixed image.
std::vector<std::uint8_t> run_once(rt::weight_store& weights) {
  model::network net(model::network::config_of(weights), weights);
  const auto& c = net.configuration();
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(c.image_width * c.image_height * 3));
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>(i * 37 % 251);
  return net.run(net.preprocess(rgb, c.image_width, c.image_height, 3)).labels;
}

}  // namespace

TEST_CASE("hostile weight values: bad BatchNorm variances are rejected, other values run", "[model][weights]") {
  test::scratch_dir dir;
  test::run_python("tools/model_fuzz_corpus.py", dir.path().string());
  for (const char* seed : {"resnet_dcn", "internimage"}) {
    INFO(seed);
    const auto file = io::read_safetensors(dir / (std::string(seed) + ".safetensors"));
    rt::weight_store plain(io::read_safetensors(dir / (std::string(seed) + ".safetensors")));
    const std::size_t voxels = run_once(plain).size();
    const auto classes = model::network::config_of(plain).num_classes;
    if (std::string(seed) == "resnet_dcn") {
      for (const float var : {-1.0f, std::numeric_limits<float>::quiet_NaN()}) {
        auto weights = with_values(file, "img_backbone.bn1.running_var", var);
        CHECK_THROWS_AS(run_once(weights), rt::weights_error);
        CHECK_THROWS_WITH(run_once(weights), Catch::Contains("'img_backbone.bn1.running_var'") &&
                                                 Catch::Contains("negative or NaN variance"));
      }
    }
    // A tensor of each kind of layer in turn, entirely hostile: the offsets
    // and attention weights of every sampler (DCN, DCNv3, the lifting's
    // deformable attention, SER), CSRR's saliency, convolutions.
    const std::string attention = "pts_bbox_head.transformer.0.encoder.layers.0.attentions.0.deformable_attention.";
    std::vector<std::string> names{"img_neck.fpn_convs.0.conv.weight",   attention + "sampling_offsets.bias",
                                   attention + "attention_weights.bias", "pts_bbox_head.ser.0.sampling_offsets.bias",
                                   "pts_bbox_head.csrr.0.saliency.bias", "pts_bbox_head.occ.0.weight"};
    names.push_back(std::string(seed) == "resnet_dcn" ? "img_backbone.layer4.0.conv2.conv_offset.bias"
                                                      : "img_backbone.levels.0.blocks.0.dcn.offset.bias");
    for (const auto& name : names) {
      for (const float v : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(), 1e30f}) {
        INFO(name << " = " << v);
        auto weights = with_values(file, name, v);
        const auto labels = run_once(weights);
        CHECK(labels.size() == voxels);
        for (const auto l : labels) REQUIRE(l < classes);
      }
    }
  }
}
