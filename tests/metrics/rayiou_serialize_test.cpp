#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "sphereocc/metrics/rayiou_serialize.hpp"

using namespace sphereocc;

namespace {
// A frame with walls of several classes seen from two origins.
rayiou_accumulator accumulated() {
  const voxel_grid<> grid({20, 20, 8}, {{-4, -4, -1.6}, {4, 4, 1.6}});
  rayiou_accumulator acc(occ3d_protocol(), grid);
  std::vector<std::uint8_t> gt(3200, 17), pred(3200, 17);
  for (std::size_t v = 0; v < gt.size(); ++v) {
    const std::size_t x = v / 160, z = v % 8;
    if (x == 2 || x == 17 || z == 0) gt[v] = static_cast<std::uint8_t>(v % 5);
    if (x == 3 || x == 17 || z == 0) pred[v] = static_cast<std::uint8_t>(v % 4);
  }
  const std::vector<std::array<double, 3>> origins{{0.1, 0.2, 0.3}, {-1.1, 0.7, 0.1}};
  acc.add({gt, pred, origins});
  return acc;
}
}  // namespace

TEST_CASE("RayIoU reports round-trip and merge exactly", "[metrics]") {
  const rayiou_accumulator acc = accumulated();
  const std::string text = to_json(acc);
  const rayiou_accumulator back = rayiou_from_json(text, "report.json");
  CHECK(back.counts() == acc.counts());
  CHECK(to_json(back) == text);
  rayiou_accumulator twice = back;
  twice.merge(acc);
  CHECK(twice.counts().frames == 2);
  CHECK(twice.counts().tp[1][0] == 2 * acc.counts().tp[1][0]);
  CHECK(twice.figures().rayiou == Approx(acc.figures().rayiou).epsilon(1e-15));
}

TEST_CASE("rayiou_from_json rejects hostile reports", "[metrics]") {
  const std::string text = to_json(accumulated());
  auto edited = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const auto at = t.find(from);
    INFO(from);
    REQUIRE(at != std::string::npos);
    return t.replace(at, from.size(), to);
  };
  auto rejects = [](const std::string& t, const std::string& message) {
    CHECK_THROWS_WITH(rayiou_from_json(t, "r.json"), Catch::StartsWith("r.json: ") && Catch::Contains(message));
  };
  const rayiou_accumulator acc = accumulated();
  const auto& c = acc.counts();
  rejects("", "");
  rejects(edited("sphereocc-rayiou-metrics", "sphereocc-occupancy-metrics"), "format");
  rejects(edited("\"thresholds\": [1,", "\"thresholds\": [3,"), "thresholds");
  rejects(edited("\"origins\": 2", "\"origins\": 3"), "rays is not origins");
  rejects(edited("\"origins\": 2", "\"origins\": -2"), "integer");
  rejects(edited("\"evaluated_rays\": " + std::to_string(c.evaluated_rays), "\"evaluated_rays\": 1"),
          "exceed the evaluated rays");
  rejects(edited("\"num_labels\": 18", "\"num_labels\": 10"), "num_labels");
  rejects(edited("\"pred\": [" + std::to_string(c.pred[0]), "\"pred\": [0"), "true positives exceed");
  rejects(edited("\"gt\": [" + std::to_string(c.gt[0]), "\"gt\": [1.5"), "integer");
  rejects(edited("\"extents\": [20", "\"extents\": [0"), "integer");
}
