#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "sphereocc/grid/voxelize.hpp"
#include "support/python_oracle.hpp"

using namespace sphereocc;

namespace {
constexpr float nan_f = std::numeric_limits<float>::quiet_NaN();
constexpr float inf_f = std::numeric_limits<float>::infinity();

struct cloud {
  std::vector<float> points;
  std::vector<std::uint8_t> labels;
};

// The points of c in the order of perm.
cloud permuted(const cloud& c, const std::vector<std::size_t>& perm, std::size_t fpp) {
  cloud out;
  for (const std::size_t p : perm) {
    out.points.insert(out.points.end(), c.points.begin() + static_cast<std::ptrdiff_t>(p * fpp),
                      c.points.begin() + static_cast<std::ptrdiff_t>((p + 1) * fpp));
    out.labels.push_back(c.labels[p]);
  }
  return out;
}
}  // namespace

TEST_CASE("voxelize matches the numpy oracle, whatever the point order and thread count", "[voxelize]") {
  for (const int seed : {1, 2, 3}) {
    for (const std::size_t fpp : {4u, 5u}) {
      INFO("tools/grid_oracle.py --seed " << seed << " --floats-per-point " << fpp);
      auto oracle = test::run_python_oracle(
          "tools/grid_oracle.py", "--seed " + std::to_string(seed) + " --floats-per-point " + std::to_string(fpp));
      const cloud c{oracle["points"].as<float>(), oracle["labels"].as<std::uint8_t>()};
      const auto want = oracle["dense"].as<std::uint8_t>();
      const auto counts = oracle["counts"].as<std::int64_t>();
      const voxel_grid<> grid({40, 30, 8}, {{-10, -7.5, -2}, {10, 7.5, 2}});

      std::vector<std::size_t> perm(c.labels.size());
      std::iota(perm.begin(), perm.end(), 0);
      std::mt19937 rng(static_cast<unsigned>(seed));
      std::shuffle(perm.begin(), perm.end(), rng);
      const cloud shuffled = permuted(c, perm, fpp);

      for (const std::size_t threads : {1u, 2u, 3u}) {
        thread_pool pool(threads);
        for (const cloud* input : {&c, &shuffled}) {
          INFO(threads << " threads, " << (input == &c ? "oracle order" : "shuffled"));
          const auto got = voxelize(grid, std::span<const float>(input->points), fpp,
                                    std::span<const std::uint8_t>(input->labels), {}, pool);
          CHECK(got.in_grid == counts[0]);
          CHECK(got.outside == counts[1]);
          CHECK(got.non_finite == counts[2]);
          CHECK(got.in_grid + got.outside + got.non_finite == static_cast<std::int64_t>(c.labels.size()));
          REQUIRE(got.labels.size() == want.size());
          std::size_t differ = 0;
          for (std::size_t v = 0; v < want.size(); ++v) differ += got.labels[v] != want[v];
          CHECK(differ == 0);
        }
      }
    }
  }
}

TEST_CASE("voxelize: majority, ties, ignore, empty", "[voxelize]") {
  const voxel_grid<> grid({2, 1, 1}, {{0, 0, 0}, {2, 1, 1}});
  // Voxel 0: labels 4, 3, 4, 3 → tie → 3. Voxel 1: only ignored points.
  const std::vector<float> p = {0.1f, 0.5f, 0.5f, 0.2f, 0.5f, 0.5f, 0.3f, 0.5f, 0.5f,
                                0.4f, 0.5f, 0.5f, 1.5f, 0.5f, 0.5f, 1.6f, 0.5f, 0.5f};
  const std::vector<std::uint8_t> l = {4, 3, 4, 3, 255, 255};
  auto r = voxelize(grid, std::span<const float>(p), 3, std::span<const std::uint8_t>(l));
  CHECK(r.labels == std::vector<std::uint8_t>{3, 255});
  CHECK(r.in_grid == 6);

  // One more vote for 4 wins; ignored points do not vote.
  std::vector<float> p2 = p;
  p2.insert(p2.end(), {0.9f, 0.1f, 0.1f, 0.95f, 0.1f, 0.1f, 0.96f, 0.1f, 0.1f});
  std::vector<std::uint8_t> l2 = l;
  l2.insert(l2.end(), {4, 255, 255});
  r = voxelize(grid, std::span<const float>(p2), 3, std::span<const std::uint8_t>(l2));
  CHECK(r.labels[0] == 4);

  // A voxel without points is `empty`; the ignore label is configurable.
  const std::vector<float> one = {0.5f, 0.5f, 0.5f};
  const std::vector<std::uint8_t> seven = {7};
  r = voxelize(grid, std::span<const float>(one), 3, std::span<const std::uint8_t>(seven), {.empty = 17, .ignore = 7});
  CHECK(r.labels == std::vector<std::uint8_t>{7, 17});

  // No points: every voxel empty, nothing counted.
  r = voxelize(grid, std::span<const float>(), 3, std::span<const std::uint8_t>());
  CHECK(r.labels == std::vector<std::uint8_t>{0, 0});
  CHECK(r.in_grid + r.outside + r.non_finite == 0);
}

TEST_CASE("voxelize drops and counts points outside the grid and non-finite ones", "[voxelize]") {
  const occupancy_grid grid;
  const float below_max = std::nextafter(50.0f, 0.0f);  // inside: index 199
  const std::vector<double> p = {std::nextafter(50.0, 0.0),
                                 0,
                                 0,  // rounds onto the max face: outside
                                 50,
                                 0,
                                 0,  // on the max face: outside
                                 below_max,
                                 0,
                                 0,  // inside
                                 0,
                                 0,
                                 1e300,  // huge: outside
                                 nan_f,
                                 0,
                                 0,  // NaN
                                 0,
                                 -inf_f,
                                 0,  // -Inf
                                 0,
                                 0,
                                 0};  // inside
  const std::vector<int> l = {1, 1, 2, 1, 1, 1, 3};
  const auto r = voxelize(grid, std::span<const double>(p), 3, std::span<const int>(l));
  CHECK(r.in_grid == 2);
  CHECK(r.outside == 3);
  CHECK(r.non_finite == 2);
  CHECK(r.labels[static_cast<std::size_t>(grid.flat_index({199, 100, 10}))] == 2);
  CHECK(r.labels[static_cast<std::size_t>(grid.flat_index({100, 100, 10}))] == 3);
  CHECK(std::count(r.labels.begin(), r.labels.end(), 0) == grid.size() - 2);
}

TEST_CASE("voxelize rejects bad shapes and labels", "[voxelize]") {
  const occupancy_grid grid;
  const std::vector<float> p(12, 0.0f);
  const std::vector<std::uint8_t> l(3, 1);
  CHECK_THROWS_WITH(voxelize(grid, std::span<const float>(p), 2, std::span<const std::uint8_t>(l)),
                    Catch::Contains("below 3"));
  CHECK_THROWS_WITH(voxelize(grid, std::span<const float>(p), 3, std::span<const std::uint8_t>(l)),
                    Catch::Contains("12 point values for 3 labels"));
  CHECK_NOTHROW(voxelize(grid, std::span<const float>(p), 4, std::span<const std::uint8_t>(l)));
  const std::vector<std::uint16_t> wide = {1, 256, 300};
  CHECK_THROWS_WITH(voxelize(grid, std::span<const float>(p), 4, std::span<const std::uint16_t>(wide)),
                    Catch::Contains("point 1 has label 256"));
  const std::vector<int> negative = {1, 2, -1};
  CHECK_THROWS_WITH(voxelize(grid, std::span<const float>(p), 4, std::span<const int>(negative)),
                    Catch::Contains("point 2 has label -1"));
}

TEST_CASE("voxelize of an Eigen point set equals the span overload; a pose maps the points first", "[voxelize]") {
  const occupancy_grid grid;
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> coord(-60, 60), height(-6, 4);
  std::uniform_int_distribution<int> label(1, 9);
  constexpr Eigen::Index n = 5000;
  Eigen::Matrix<float, 4, Eigen::Dynamic> cloud(4, n);  // x, y, z, intensity: KITTI's layout
  std::vector<std::uint8_t> labels(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    cloud.col(i) << coord(rng), coord(rng), height(rng), 0.5f;
    labels[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(label(rng));
  }
  cloud(0, 7) = nan_f;
  const std::span<const std::uint8_t> l(labels);
  const auto want = voxelize(grid, std::span<const float>(cloud.data(), static_cast<std::size_t>(cloud.size())), 4, l);
  const points3<float> packed = cloud.topRows<3>();
  for (const auto& got : {voxelize(grid, points3_ref<float>(packed), l),                 // read in place
                          voxelize(grid, points3_ref<float>(cloud.topRows<3>()), l)}) {  // copied
    CHECK(got.labels == want.labels);
    CHECK(got.in_grid == want.in_grid);
    CHECK(got.outside == want.outside);
    CHECK(got.non_finite == 1);
  }
  // A quarter turn left and 2 m forward are exact in float: (x, y, z) → (2 − y, x, z).
  pose3<float> grid_from_sensor = pose3<float>::Identity();
  grid_from_sensor.translate(Eigen::Vector3f(2, 0, 0));
  grid_from_sensor.rotate(Eigen::Matrix3f{{0, -1, 0}, {1, 0, 0}, {0, 0, 1}});
  std::vector<float> turned;
  for (Eigen::Index i = 0; i < n; ++i) turned.insert(turned.end(), {2 - cloud(1, i), cloud(0, i), cloud(2, i)});
  const auto moved = voxelize(grid, std::span<const float>(turned), 3, l);
  const auto posed = voxelize(grid, grid_from_sensor, points3_ref<float>(packed), l);
  CHECK(posed.labels == moved.labels);
  CHECK(posed.in_grid == moved.in_grid);
  CHECK(posed.labels != want.labels);
  CHECK_THROWS_WITH(voxelize(grid, points3_ref<float>(packed), std::span<const std::uint8_t>(labels).first(10)),
                    Catch::Contains("for 10 labels"));
}
