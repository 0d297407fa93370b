// The text report: figures counted here by hand from the frame, not by the library.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "sphereocc/metrics/report.hpp"

using namespace sphereocc;

namespace {
// The figure columns of the report's line that starts with `name`, spaces folded.
std::string figures_of(const std::string& text, const std::string& name) {
  const auto at = text.find("\n" + name + " ");
  if (at == std::string::npos) return "(no line " + name + ")";
  const auto end = text.find('\n', at + 1);
  std::string out;
  for (char c : text.substr(at + 1 + name.size(), end - at - 1 - name.size()))
    if (c != ' ' || (!out.empty() && out.back() != ' ')) out += c;
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}
}  // namespace

TEST_CASE("percent_text formats fractions and NaN", "[metrics][report]") {
  CHECK(percent_text(0.5) == " 50.00");
  CHECK(percent_text(1.0) == "100.00");
  CHECK(percent_text(0.123456) == " 12.35");
  CHECK(percent_text(std::numeric_limits<double>::quiet_NaN()) == "   -  ");
}

TEST_CASE("report_text shows per-class IoU, mIoU, GeoIoU and partitions", "[metrics][report]") {
  const voxel_grid<> grid({4, 4, 4}, grid_range{{-2, -2, -2}, {2, 2, 2}});
  // GT: Building (4) in the 8 voxels with i = 0, k < 2; Road (7) in the 8 with i = 3, k = 0.
  // Prediction: Building where GT has it, plus 2 more voxels; Road in 4 of GT's 8.
  std::vector<std::uint8_t> gt(64, 0), pred(64, 0);
  auto at = [](int i, int j, int k) { return static_cast<std::size_t>((i * 4 + j) * 4 + k); };
  for (int j = 0; j < 4; ++j)
    for (int k = 0; k < 2; ++k) gt[at(0, j, k)] = pred[at(0, j, k)] = 4;
  pred[at(1, 0, 0)] = pred[at(1, 1, 0)] = 4;
  for (int j = 0; j < 4; ++j) gt[at(3, j, 0)] = gt[at(3, j, 1)] = 7;
  for (int j = 0; j < 4; ++j) pred[at(3, j, 0)] = 7;
  occupancy_accumulator acc(surroundocc_protocol(), grid);
  acc.add({gt, pred});
  const std::string text = report_text(acc, "test");
  INFO(text);
  CHECK(text.rfind("test: surroundocc protocol, 1 frames\n", 0) == 0);
  // Building: TP 8, GT 8, predicted 10 -> 8 / 10. Road: TP 4, GT 8, predicted 4 -> 4 / 8.
  CHECK(figures_of(text, "Building") == "80.00");
  CHECK(figures_of(text, "Road") == "50.00");
  CHECK(figures_of(text, "Person") == "-");
  CHECK(figures_of(text, "mIoU") == "65.00");
  // Occupied: GT 16, predicted 14, both 12 -> 12 / 18.
  CHECK(figures_of(text, "GeoIoU") == "66.67");
  CHECK(text.find("azimuth (deg)") != std::string::npos);
  CHECK(text.find("vertical (layers)") != std::string::npos);
  // Layer 0: Building TP 4 of 4 GT and 6 predicted, Road 4 of 4 -> (4/6 + 1) / 2; occupied 8 of 10.
  CHECK(figures_of(text, "0-0") == "1 83.33 80.00");
  CHECK(figures_of(text, "3-3") == "1 - -");
  CHECK(text.find("scene (major)") == std::string::npos);  // no frame has a scene
}
