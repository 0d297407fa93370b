// The stage of each node name, as the per-stage timings report them.
#include <catch2/catch.hpp>

#include "sphereocc/model/sphereocc.hpp"

using sphereocc::model::stage_of;

TEST_CASE("node names map to the paper's stages", "[model]") {
  CHECK(stage_of("img_backbone.conv1") == "backbone");
  CHECK(stage_of("img_backbone.layer3.22.conv2.offset") == "backbone");
  CHECK(stage_of("img_neck.fpn_convs.0") == "fpn");
  CHECK(stage_of("pts_bbox_head.transfer_conv.1.0") == "transfer");
  CHECK(stage_of("pts_bbox_head.transformer.0.encoder.layers.0.attentions.0") == "lifting.0");
  CHECK(stage_of("pts_bbox_head.transformer.2.value") == "lifting.2");
  CHECK(stage_of("pts_bbox_head.csrr.1.softmax") == "csrr");
  CHECK(stage_of("pts_bbox_head.ser.0.msda") == "ser");
  CHECK(stage_of("pts_bbox_head.deblocks.6.0") == "decoder");
  CHECK(stage_of("pts_bbox_head.occ.3") == "decoder");
  CHECK(stage_of("logits.3") == "decoder");
  CHECK(stage_of("image") == "other");
  CHECK(stage_of("") == "other");
}
