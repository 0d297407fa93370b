#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "sphereocc/grid/sparse.hpp"
#include "sphereocc/metrics/occupancy_accumulator.hpp"
#include "sphereocc/metrics/serialize.hpp"
#include "support/python_oracle.hpp"

using namespace sphereocc;

namespace {
// The oracle's frames, ground truth dense (surroundocc files are sparse rows).
struct oracle_frames {
  std::vector<std::vector<std::uint8_t>> gt, pred, mask;
  std::vector<int> scenes;
};

oracle_frames frames_of(test::oracle_result& r, const voxel_grid<>& grid, bool occ3d) {
  oracle_frames f;
  f.scenes = r["scenes"].as<int>();
  for (std::size_t i = 0; i < f.scenes.size(); ++i) {
    const std::string k = std::to_string(i);
    if (occ3d) {
      f.gt.push_back(r["gt" + k].as<std::uint8_t>());
      f.mask.push_back(r["mask" + k].as<std::uint8_t>());
    } else {
      const auto rows = r["gt" + k].as<std::int64_t>();
      f.gt.push_back(sparse_to_dense(grid, std::span<const std::int64_t>(rows)));
      f.mask.emplace_back();
    }
    f.pred.push_back(r["pred" + k].as<std::uint8_t>());
  }
  return f;
}

void add_frames(occupancy_accumulator& acc, const oracle_frames& f, std::size_t begin, std::size_t end) {
  for (std::size_t i = begin; i < end; ++i)
    acc.add({f.gt[i], f.pred[i], f.mask[i], f.scenes[i] > 0 ? std::optional<int>(f.scenes[i]) : std::nullopt});
}

bool same(double got, double want) { return std::isnan(want) ? std::isnan(got) : std::abs(got - want) <= 1e-9; }

// Checks entries against the oracle arrays <prefix>iou, miou, nanmiou, geo.
void check_figures(const std::vector<named_matrix>& entries, test::oracle_result& r, const std::string& prefix,
                   const protocol_spec& p) {
  const auto iou = r[prefix + "iou"].as<double>();
  const auto miou = r[prefix + "miou"].as<double>();
  const auto nanmiou = r[prefix + "nanmiou"].as<double>();
  const auto geo = r[prefix + "geo"].as<double>();
  REQUIRE(miou.size() == entries.size());
  const auto classes = static_cast<std::size_t>(p.num_classes());
  for (std::size_t e = 0; e < entries.size(); ++e) {
    INFO(prefix << entries[e].name);
    const iou_figures f = evaluate_iou(entries[e].confusion, p);
    for (std::size_t c = 0; c < classes; ++c) {
      INFO("class " << p.first_class + static_cast<int>(c) << ": " << f.iou[c] << " vs " << iou[e * classes + c]);
      CHECK(same(f.iou[c], iou[e * classes + c]));
    }
    CHECK(same(f.miou, nanmiou[e]));
    // Upstream's mean is NaN as soon as a class is absent; otherwise equal.
    if (!std::isnan(miou[e])) CHECK(same(f.miou, miou[e]));
    CHECK(same(f.geo_iou, geo[e]));
  }
}

void check_parity(const std::string& args, const protocol_spec& p, const std::vector<reduced_fov>& fovs = {},
                  std::array<std::int64_t, 3> extents = {40, 36, 16}) {
  INFO("tools/metrics_oracle.py " << args);
  auto r = test::run_python_oracle("tools/metrics_oracle.py", args);
  const voxel_grid<> grid(extents, surroundocc_range);
  const bool occ3d = p.kind == protocol::occ3d;
  const auto f = frames_of(r, grid, occ3d);
  partition_options o;
  o.fovs = fovs;
  occupancy_accumulator acc(p, grid, o);
  add_frames(acc, f, 0, f.scenes.size());
  CHECK(acc.frames() == static_cast<std::int64_t>(f.scenes.size()));

  const auto want = r["confusion"].as<std::int64_t>();
  const auto got = acc.counts().overall.counts();
  REQUIRE(got.size() == want.size());
  for (std::size_t i = 0; i < want.size(); ++i) CHECK(got[i] == static_cast<std::uint64_t>(want[i]));

  check_figures({{"overall", acc.frames(), acc.counts().overall}}, r, "overall_", p);
  check_figures(acc.counts().azimuth, r, "azimuth_", p);
  if (r.count("vertical_miou")) check_figures(acc.counts().vertical, r, "vertical_", p);
  if (!fovs.empty()) check_figures(acc.counts().fov, r, "fov_", p);
  check_figures(acc.counts().scenes, r, "scene_", p);
  check_figures(acc.scene_categories(), r, "category_", p);

  // Shards: any split of the frames merges into the same counts, and their
  // reports into the same text, byte for byte.
  const std::string one_pass = to_json(acc);
  occupancy_accumulator merged(p, grid, o);
  const std::size_t n = f.scenes.size(), cuts[] = {0, n / 3, n / 3 + 1, n};
  for (int s = 0; s < 3; ++s) {
    occupancy_accumulator shard(p, grid, o);
    add_frames(shard, f, cuts[s], cuts[s + 1]);
    merged.merge(occupancy_from_json(to_json(shard), "shard " + std::to_string(s)));
  }
  CHECK(merged.counts() == acc.counts());
  CHECK(to_json(merged) == one_pass);
}
}  // namespace

TEST_CASE("surroundocc protocol matches SurroundOcc's evaluation in numpy", "[metrics][oracle]") {
  const auto p = surroundocc_protocol(9);
  SECTION("random volumes") { check_parity("--protocol surroundocc --seed 1 --frames 6", p); }
  SECTION("structured volumes, reduced-FoV regions") {
    check_parity("--protocol surroundocc --kind structured --seed 2 --frames 5 --fov 180 136.7 --fov 360 46.7", p,
                 {{180, 136.7}, {360, 46.7}});
  }
  SECTION("absent classes are NaN and left out of the mean") {
    check_parity("--protocol surroundocc --seed 3 --frames 4 --absent 3 8", p);
  }
  SECTION("16 classes (nuScenes), a grid whose Z has no layer groups") {
    check_parity("--protocol surroundocc --classes 16 --seed 4 --frames 3 --extents 30 20 6", surroundocc_protocol(16),
                 {}, {30, 20, 6});
  }
}

TEST_CASE("occ3d protocol matches Occ3D's Metric_mIoU in numpy", "[metrics][oracle]") {
  const auto p = occ3d_protocol();
  SECTION("random volumes") { check_parity("--protocol occ3d --seed 5 --frames 6", p); }
  SECTION("structured volumes, a full-size grid") {
    check_parity("--protocol occ3d --kind structured --seed 6 --frames 2 --extents 200 200 16", p, {}, {200, 200, 16});
  }
  SECTION("absent classes") { check_parity("--protocol occ3d --seed 7 --frames 3 --absent 0 5 16", p); }
}

TEST_CASE("occupancy_accumulator rejects bad frames and stays unchanged", "[metrics]") {
  const voxel_grid<> grid({4, 4, 4}, surroundocc_range);
  occupancy_accumulator acc(surroundocc_protocol(9), grid);
  std::vector<std::uint8_t> gt(64, 0), pred(64, 0), mask(64, 1);
  gt[5] = 3;
  pred[5] = 3;
  acc.add({gt, pred});
  const auto before = acc.counts();

  auto bad = gt;
  bad[grid.flat_index({1, 2, 3})] = 10;  // C = 9: labels 0..9 and 255
  CHECK_THROWS_WITH(acc.add({bad, pred}),
                    Catch::Contains("ground truth voxel (1, 2, 3) has label 10, outside 0..9 and 255"));
  bad = pred;
  bad[63] = 254;
  CHECK_THROWS_WITH(acc.add({gt, bad}), Catch::Contains("prediction voxel (3, 3, 3) has label 254"));
  CHECK_THROWS_WITH(acc.add({std::span(gt).first(63), pred}), Catch::Contains("ground truth has 63 voxels"));
  CHECK_THROWS_WITH(acc.add({gt, pred, std::span(mask).first(1)}), Catch::Contains("mask has 1 voxels"));
  CHECK_THROWS_WITH(acc.add({gt, pred, {}, 14}), Catch::Contains("scene id 14"));
  CHECK(acc.counts() == before);

  // A label outside the mask is not evaluated, so not an error.
  bad = gt;
  bad[7] = 200;
  mask[7] = 0;
  CHECK_NOTHROW(acc.add({bad, pred, mask}));
  CHECK(acc.frames() == 2);
  CHECK(acc.counts().overall.total() == 64 + 63);

  occupancy_accumulator other(occ3d_protocol(), grid);
  CHECK_THROWS_WITH(acc.merge(other), Catch::Contains("different protocols"));
  partition_options o;
  o.origin = azimuth_origin::image_left;
  CHECK_THROWS(acc.merge(occupancy_accumulator(surroundocc_protocol(9), grid, o)));
}

TEST_CASE("occupancy_accumulator: empty data set and all-background frames", "[metrics]") {
  const voxel_grid<> grid({8, 8, 4}, surroundocc_range);
  occupancy_accumulator acc(surroundocc_protocol(9), grid);
  auto f = evaluate_iou(acc.counts().overall, acc.protocol());
  CHECK(std::isnan(f.miou));
  CHECK(std::isnan(f.geo_iou));
  const std::vector<std::uint8_t> empty(256, 0);
  acc.add({empty, empty});
  CHECK(acc.counts().overall(0, 0) == 256);
  f = evaluate_iou(acc.counts().overall, acc.protocol());
  CHECK(std::isnan(f.miou));
  for (const double x : f.iou) CHECK(std::isnan(x));
}

TEST_CASE("occupancy_accumulator rejects volumes whose every label is invalid", "[metrics][hostile]") {
  // A whole volume out of range must be rejected as cleanly as one voxel:
  // invalid keys are never counted (under ASan this is an overflow check).
  const voxel_grid<> grid({200, 200, 16}, surroundocc_range);
  const auto n = static_cast<std::size_t>(grid.size());
  partition_options with_fovs;
  with_fovs.fovs = {{360, 90}, {180, 60}};
  // 16 classes (labels 0..16) keep the keys 16-bit; 249 need 32-bit keys.
  for (const int classes : {16, 249}) {
    occupancy_accumulator acc(surroundocc_protocol(classes), grid, with_fovs);
    const std::vector<std::uint8_t> good(n, 1), mask(n, 1);
    for (const int value : {classes + 1, 200, 250, 254}) {
      if (value <= classes) continue;
      const std::vector<std::uint8_t> hostile(n, static_cast<std::uint8_t>(value));
      INFO(classes << " classes, every voxel labelled " << value);
      const std::string label = "has label " + std::to_string(value);
      CHECK_THROWS_WITH(acc.add({good, hostile}), Catch::Contains("prediction voxel (0, 0, 0) " + label));
      CHECK_THROWS_WITH(acc.add({hostile, good}), Catch::Contains("ground truth voxel (0, 0, 0) " + label));
      CHECK_THROWS_WITH(acc.add({hostile, hostile, mask, 3}), Catch::Contains(label));
      CHECK(acc.frames() == 0);
    }
    acc.add({good, good});
    CHECK(acc.counts().overall.total() == n);
  }
}
