// The parameter counts of the presets reproduce the paper's: the SurroundOcc
// baseline (ResNet-101-DCN, D = [64, 128, 256]) 90,069,582 = 90.070 M, CSRR
// +1,283 = +0.001 M, SER +326,480 = +0.327 M; the final SphereOcc
// (InternImage-T, post_norm, no layer_scale) 73,141,184 = 73.141 M, with
// CSRR 73,142,467 = 73.142 M, with CSRR and SER 73,468,947 = 73.469 M. The
// reference writes a full-size weights file; the C++ report counts it by
// block, and the C++ network must accept every tensor in it (names and shapes).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "sphereocc/model/parameters.hpp"
#include "sphereocc/model/sphereocc.hpp"
#include "support/python_oracle.hpp"

using namespace sphereocc;

TEST_CASE("the full configuration has the paper's parameter counts", "[model][parameters]") {
  const auto dir = std::filesystem::temp_directory_path() / "sphereocc_parameters_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "full.safetensors";
  test::run_python("tools/reference/sphereocc_ref/run.py", "--config full --seed 1 --write-weights " + path.string());

  rt::weight_store weights(path);
  const auto report = model::count_parameters(weights.file());
  INFO(report.table());
  CHECK(report.blocks.at("pts_bbox_head.csrr") == 1'283);
  CHECK(report.blocks.at("pts_bbox_head.ser") == 326'480);
  CHECK(report.total - report.blocks.at("pts_bbox_head.csrr") - report.blocks.at("pts_bbox_head.ser") == 90'069'582);
  CHECK(report.blocks.count("other") == 0);
  CHECK_THAT(report.table(), Catch::Contains("90.397"));

  // Every tensor of the file is one the network reads, with the shape it expects.
  const auto config = model::network::config_of(weights);
  CHECK(config.to_json() == model::config::baseline().to_json());
  CHECK_NOTHROW(model::network(config, weights));
  std::filesystem::remove_all(dir);
}

TEST_CASE("the sphereocc configuration has the paper's parameter counts", "[model][parameters]") {
  const auto dir = std::filesystem::temp_directory_path() / "sphereocc_parameters_ii_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "sphereocc.safetensors";
  test::run_python("tools/reference/sphereocc_ref/run.py",
                   "--config sphereocc --seed 1 --write-weights " + path.string());

  rt::weight_store weights(path);
  const auto report = model::count_parameters(weights.file());
  INFO(report.table());
  const auto csrr = report.blocks.at("pts_bbox_head.csrr"), ser = report.blocks.at("pts_bbox_head.ser");
  CHECK(csrr == 1'283);
  CHECK(ser == 326'480);
  CHECK(report.total - csrr - ser == 73'141'184);
  CHECK(report.total - ser == 73'142'467);
  CHECK(report.total == 73'468'947);
  CHECK(report.buffers == 0);  // LayerNorms only: no running statistics
  CHECK(report.blocks.count("other") == 0);
  CHECK_THAT(report.table(), Catch::Contains("73.469"));

  const auto config = model::network::config_of(weights);
  CHECK(config.to_json() == model::config::sphereocc().to_json());
  CHECK_NOTHROW(model::network(config, weights));
  std::filesystem::remove_all(dir);
}

TEST_CASE("the loader names the tensor that is missing, mis-shaped or unexpected", "[model][errors]") {
  const auto dir = std::filesystem::temp_directory_path() / "sphereocc_loader_test";
  std::filesystem::create_directories(dir);
  const auto good = dir / "tiny.safetensors";
  test::run_python("tools/reference/sphereocc_ref/run.py", "--config tiny --seed 3 --write-weights " + good.string());
  const auto config = model::config::tiny();
  {
    rt::weight_store weights(good);
    model::network net(config, weights);
    // An image of the wrong size or channel count.
    CHECK_THROWS_WITH(net.run(rt::tensor::zeros(rt::dtype::f32, {1, 64, 128, 3})), Catch::Contains("[1, 64, 256, 3]"));
    std::vector<std::uint8_t> rgba(256 * 64 * 4);
    CHECK_THROWS_WITH(net.preprocess(rgba, 256, 64, 4), Catch::Contains("needs 256x64 RGB"));
  }
  // Another configuration than the file's: shapes differ.
  auto other = config;
  other.embed_dims = {32, 32, 64};
  other.ffn_dims = {32, 64, 128};
  other.conv_output = {32, 32, 16, 32, 16, 16, 16};
  other.conv_input = {64, 32, 32, 16, 32, 16, 16};
  {
    rt::weight_store weights(good);
    CHECK_THROWS_AS(model::network(other, weights), rt::weights_error);
  }
  // A configuration with fewer tensors than the file (no SER): unexpected weights.
  auto no_ser = config;
  no_ser.ser = false;
  {
    rt::weight_store weights(good);
    CHECK_THROWS_WITH(model::network(no_ser, weights),
                      Catch::Contains("unexpected weight") && Catch::Contains("pts_bbox_head.ser.0"));
  }
  // More tensors needed than the file has (CSRR and SER on, a file without them).
  const auto bare = dir / "bare.safetensors";
  auto baseline = config;
  baseline.csrr = baseline.ser = false;
  std::ofstream(dir / "baseline.json") << baseline.to_json();
  test::run_python("tools/reference/sphereocc_ref/run.py",
                   "--config " + (dir / "baseline.json").string() + " --seed 3 --write-weights " + bare.string());
  {
    rt::weight_store weights(bare);
    CHECK_THROWS_WITH(model::network(config, weights), Catch::Contains("missing weight 'pts_bbox_head.csrr.0"));
  }
  std::filesystem::remove_all(dir);
}
