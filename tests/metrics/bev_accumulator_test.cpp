#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "sphereocc/metrics/bev_accumulator.hpp"
#include "sphereocc/metrics/serialize.hpp"
#include "support/python_oracle.hpp"

using namespace sphereocc;

TEST_CASE("BEV mapping IoU matches numpy", "[bev]") {
  const int frames = 3;
  INFO("tools/metrics_oracle.py --protocol bev --seed 8 --frames 3 --extents 30 20 6");
  auto r = test::run_python_oracle("tools/metrics_oracle.py", "--protocol bev --seed 8 --frames 3 --extents 30 20 6");
  bev_accumulator acc(bev_class_names(), 30, 20);
  bev_accumulator first(bev_class_names(), 30, 20), rest(bev_class_names(), 30, 20);
  for (int f = 0; f < frames; ++f) {
    const std::string k = std::to_string(f);
    const auto gt = r["gt" + k].as<std::uint8_t>(), pred = r["pred" + k].as<std::uint8_t>();
    const auto valid = r["valid" + k].as<std::uint8_t>();
    acc.add({gt, pred, valid});
    (f == 0 ? first : rest).add({gt, pred, valid});
  }
  const auto iou = r["iou"].as<double>();
  for (std::size_t c = 0; c < 7; ++c) {
    INFO("class " << c + 1);
    if (std::isnan(iou[c])) CHECK(std::isnan(acc.iou(c)));
    else CHECK(std::abs(acc.iou(c) - iou[c]) <= 1e-12);
  }
  CHECK(acc.iou(3) == 0);         // never in ground truth
  CHECK(std::isnan(acc.iou(5)));  // never present: left out of the mean
  CHECK(std::abs(acc.miou() - r["miou"].as<double>()[0]) <= 1e-12);

  first.merge(bev_from_json(to_json(rest), "rest.json"));
  CHECK(first.counts() == acc.counts());
  CHECK(to_json(first) == to_json(acc));
  CHECK(first.frames() == 3);

  const voxel_grid<> grid({30, 20, 6}, surroundocc_range);
  CHECK(bev_masks_from_occupancy(grid, r["volume"].as<std::uint8_t>()) == r["volume_masks"].as<std::uint8_t>());
}

TEST_CASE("BEV: shapes, labels and hostile reports", "[bev]") {
  bev_accumulator acc(bev_class_names(), 4, 3);
  const std::vector<std::uint8_t> maps(7 * 12, 0), mask(12, 1);
  CHECK_THROWS_WITH(acc.add({std::span(maps).first(80), maps}), Catch::Contains("maps of 80 and 84 cells"));
  CHECK_THROWS(acc.add({maps, maps, std::span(mask).first(5)}));
  CHECK(acc.frames() == 0);
  acc.add({maps, maps});
  CHECK(std::isnan(acc.miou()));
  CHECK_THROWS_WITH(bev_accumulator({}, 4, 3), Catch::Contains("no classes"));
  CHECK_THROWS(bev_accumulator(bev_class_names(), 0, 3));
  CHECK_THROWS_WITH(acc.merge(bev_accumulator(bev_class_names(), 3, 4)), Catch::Contains("different classes or maps"));

  const std::vector<std::uint8_t> labels = {0, 1, 7, 255};
  const auto masks = bev_masks_from_labels(labels, 7);
  CHECK(masks.size() == 28);
  CHECK(masks[0 * 4 + 1] == 1);
  CHECK(masks[6 * 4 + 2] == 1);
  CHECK(std::count(masks.begin(), masks.end(), 1) == 2);
  const std::vector<std::uint8_t> bad = {0, 8};
  CHECK_THROWS_WITH(bev_masks_from_labels(bad, 7), Catch::Contains("cell 1 has label 8"));
  const voxel_grid<> grid({2, 1, 2}, surroundocc_range);
  const std::vector<std::uint8_t> volume = {0, 3, 255, 10};
  CHECK_THROWS_WITH(bev_masks_from_occupancy(grid, volume), Catch::Contains("voxel (1, 0, 1) has label 10"));
  CHECK_THROWS(bev_masks_from_occupancy(grid, std::span(volume).first(3)));

  const std::string good = to_json(acc);
  CHECK_NOTHROW(bev_from_json(good, "bev.json"));
  auto rejected = [&](const std::string& from, const std::string& to, const std::string& problem) {
    std::string text = good;
    const auto at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
    CHECK_THROWS_WITH(bev_from_json(text, "bev.json"), Catch::StartsWith("bev.json: ") && Catch::Contains(problem));
  };
  rejected("sphereocc-bev-metrics", "sphereocc-occupancy-metrics", "format is not");
  rejected("[0, 0, 0]", "[0, 0]", "[TP, FP, FN]");
  rejected("[0, 0, 0]", "[0, -1, 0]", "expected an integer");
  rejected("\"extents\": [4, 3]", "\"extents\": [4, 0]", "integer in [1,");
  rejected("\"Participant\", ", "", "7 counts for 6 classes");
}

TEST_CASE("BEV masks of maps and volumes whose every label is invalid", "[bev][hostile]") {
  const voxel_grid<> grid({20, 20, 4}, surroundocc_range);
  for (const int value : {8, 10, 100, 254}) {
    INFO("every label " << value);
    const std::vector<std::uint8_t> map(400, static_cast<std::uint8_t>(value));
    CHECK_THROWS_WITH(bev_masks_from_labels(map, 7), Catch::Contains("cell 0 has label " + std::to_string(value)));
    if (value < 10) continue;  // 8 and 9 are unified classes
    const std::vector<std::uint8_t> volume(1600, static_cast<std::uint8_t>(value));
    CHECK_THROWS_WITH(bev_masks_from_occupancy(grid, volume),
                      Catch::Contains("voxel (0, 0, 0) has label " + std::to_string(value)));
  }
}
