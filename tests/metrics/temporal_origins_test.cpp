#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "rayiou_check.hpp"
#include "sphereocc/metrics/temporal_origins.hpp"

using namespace sphereocc;
using namespace sphereocc::test;

TEST_CASE("a scene seen from several ego poses: origins from the pose file", "[metrics][oracle]") {
  for (const std::string grid_name : {"occ3d", "surroundocc"}) {
    const auto dir = std::filesystem::temp_directory_path() / ("sphereocc_rayiou_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::string poses = (dir / "poses.json").string();
    const std::string args = "--case sequence --seed 11 --frames 14 --scenes 2 --cast 20 --grid " + grid_name +
                             " --protocol " + grid_name + " --poses " + poses;
    INFO(args);
    auto r = run_python_oracle("tools/metrics_rayiou.py", args);
    const voxel_grid<> grid = grid_of(r);
    const ego_pose_index index(io::read_ego_poses(poses));
    std::filesystem::remove_all(dir);
    // Every frame's origins (8 at most: scenes of 14 frames, some beyond the
    // x range), then the frames cast from the origins made here.
    std::size_t thinned = 0;
    for (std::int64_t f = 0; f < 28; ++f) {
      const origin_list got = index.origins(sequence_key(f, 14), grid);
      const origin_list want = origins_of(r["all_origins" + std::to_string(f)]);
      REQUIRE(got.size() == want.size());
      thinned += got.size() == 8;
      for (std::size_t i = 0; i < got.size(); ++i)
        for (std::size_t a = 0; a < 3; ++a) CHECK(std::abs(got[i][a] - want[i][a]) <= 1e-9);
    }
    CHECK(thinned > 0);
    std::vector<origin_list> own;
    for (const auto f : r["cast"].as<std::int64_t>()) own.push_back(index.origins(sequence_key(f, 14), grid));
    check_result(r, own);
  }
}

TEST_CASE("temporal_origins: the reference frame, the box, thinning, bad arguments", "[metrics]") {
  const voxel_grid<> grid(occ3d_grid());
  // Frames 4 m apart along x, the LiDAR 1 m ahead of and 2 m above the ego.
  std::vector<io::ego_pose> scene;
  for (int f = 0; f < 30; ++f) {
    io::ego_pose p;
    p.key = std::string("f").append(std::to_string(f));
    p.timestamp = f;
    p.ego_to_global[3] = 100.0 + 4.0 * f;
    p.lidar_to_ego[3] = 1.0;
    p.lidar_to_ego[11] = 2.0;
    scene.push_back(p);
  }
  // From frame 10: frames with |x| < 39, x = 1 + 4 (f − 10): f = 1..19, 19 of
  // them; np.round(np.linspace(0, 18, 8)) = 0, 3, 5, 8, 10, 13, 15, 18.
  const auto o = temporal_origins(scene, 10, grid);
  REQUIRE(o.size() == 8);
  const int want[8] = {1, 4, 6, 9, 11, 14, 16, 19};
  for (int i = 0; i < 8; ++i) {
    CHECK(o[static_cast<std::size_t>(i)][0] == Approx(1.0 + 4.0 * (want[i] - 10)));
    CHECK(o[static_cast<std::size_t>(i)][2] == Approx(2.0));
  }
  temporal_origin_options all;
  all.max_origins = 100;
  CHECK(temporal_origins(scene, 10, grid, all).size() == 19);
  all.max_origins = 1;
  CHECK(temporal_origins(scene, 10, grid, all).front()[0] == Approx(1.0 + 4.0 * (1 - 10)));
  CHECK_THROWS_AS(temporal_origins(scene, 30, grid), std::invalid_argument);
  all.max_origins = 0;
  CHECK_THROWS_AS(temporal_origins(scene, 0, grid, all), std::invalid_argument);
  all.max_origins = 8;
  all.margin = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(temporal_origins(scene, 0, grid, all), std::invalid_argument);
  const ego_pose_index index(scene);
  CHECK(index.contains("f3"));
  CHECK_THROWS_AS(index.origins("f30", grid), std::out_of_range);
}
