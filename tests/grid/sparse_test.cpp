#include <catch2/catch.hpp>

#include <array>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "sphereocc/grid/sparse.hpp"
#include "support/python_oracle.hpp"

using namespace sphereocc;

TEMPLATE_TEST_CASE("sparse_to_dense matches upstream's loader in numpy", "[sparse]", std::int64_t, float, double) {
  const voxel_grid<> grid({40, 30, 8}, surroundocc_range);
  for (const int seed : {4, 5}) {
    INFO("tools/grid_oracle.py --case sparse --seed " << seed);
    auto oracle = test::run_python_oracle("tools/grid_oracle.py", "--case sparse --seed " + std::to_string(seed));
    const auto rows = oracle["rows"].as<TestType>();
    const auto dense = sparse_to_dense(grid, std::span<const TestType>(rows));
    CHECK(dense == oracle["dense"].as<std::uint8_t>());
  }
}

TEST_CASE("dense → sparse → dense is the identity", "[sparse]") {
  const unsigned seed = 9;
  std::mt19937 rng(seed);
  const occupancy_grid grid;
  std::vector<std::uint8_t> dense(static_cast<std::size_t>(grid.size()));
  std::discrete_distribution<int> pick({80, 5, 5, 5, 4, 1});
  const std::uint8_t values[] = {0, 1, 7, 9, 255, 200};
  for (auto& d : dense) d = values[pick(rng)];
  INFO("seed " << seed);
  const auto rows = dense_to_sparse(grid, dense);
  CHECK(rows.size() % 4 == 0);
  CHECK(static_cast<std::ptrdiff_t>(rows.size() / 4) ==
        std::count_if(dense.begin(), dense.end(), [](std::uint8_t v) { return v != 0; }));
  std::size_t labelled_255 = 0;  // 255 is written as 0
  for (std::size_t r = 0; r < rows.size(); r += 4) labelled_255 += rows[r + 3] == 255;
  CHECK(labelled_255 == 0);
  CHECK(sparse_to_dense(grid, std::span<const std::int64_t>(rows)) == dense);
  CHECK_THROWS_WITH(dense_to_sparse(grid, std::span<const std::uint8_t>(dense).first(10)),
                    Catch::Contains("10 labels for a grid of 640000"));
}

TEST_CASE("sparse_to_dense: options, duplicates and hostile rows", "[sparse]") {
  const voxel_grid<> grid({4, 3, 2}, surroundocc_range);
  auto dense = [&](std::vector<double> rows, sparse_options o = {}) {
    return sparse_to_dense(grid, std::span<const double>(rows), o);
  };
  CHECK(dense({}) == std::vector<std::uint8_t>(24, 0));
  CHECK(dense({3, 2, 1, 0})[23] == 255);
  CHECK(dense({3, 2, 1, 0}, {.zero_is_ignore = false})[23] == 0);
  CHECK(dense({0, 0, 1, 5, 0, 0, 1, 5})[1] == 5);

  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(dense({0, 0, 1}), Catch::Contains("not rows of [i, j, k, label]"));
  CHECK_THROWS_WITH(dense({0, 0, 0, 1, 4, 0, 0, 1}), Catch::Contains("row 1: voxel index"));
  CHECK_THROWS_WITH(dense({-1, 0, 0, 1}), Catch::Contains("row 0: voxel index"));
  CHECK_THROWS_WITH(dense({0, 0, 0.5, 1}), Catch::Contains("row 0: voxel index"));
  CHECK_THROWS_WITH(dense({0, nan, 0, 1}), Catch::Contains("row 0: voxel index"));
  CHECK_THROWS_WITH(dense({0, 0, 0, 256}), Catch::Contains("label is not an integer"));
  CHECK_THROWS_WITH(dense({0, 0, 0, -1}), Catch::Contains("label is not an integer"));
  CHECK_THROWS_WITH(dense({0, 0, 0, 2.5}), Catch::Contains("label is not an integer"));
  CHECK_THROWS_WITH(dense({1, 2, 1, 3, 1, 2, 1, 4}), Catch::Contains("row 1: voxel (1, 2, 1) already has label 3"));
  const std::vector<std::int64_t> huge = {std::numeric_limits<std::int64_t>::max(), 0, 0, 1};
  CHECK_THROWS_WITH(sparse_to_dense(grid, std::span<const std::int64_t>(huge)), Catch::Contains("voxel index"));
  const std::vector<std::uint8_t> bytes = {3, 2, 1, 9};
  CHECK(sparse_to_dense(grid, std::span<const std::uint8_t>(bytes))[23] == 9);
}

TEMPLATE_TEST_CASE("sparse_to_dense rejects files whose every row is out of range", "[sparse][hostile]", std::int64_t,
                   double) {
  using T = TestType;
  const voxel_grid<> grid({200, 200, 16}, surroundocc_range);
  constexpr T big = std::numeric_limits<T>::max(), small = std::numeric_limits<T>::lowest();
  std::vector<std::array<T, 4>> hostile = {{200, 0, 0, 1}, {0, 200, 0, 1},   {0, 0, 16, 1},  {-1, 0, 0, 1},
                                           {big, 0, 0, 1}, {small, 0, 0, 1}, {0, 0, 0, 256}, {0, 0, 0, -1},
                                           {0, 0, 0, big}, {0, 0, 0, small}};
  if constexpr (std::is_floating_point_v<T>)
    for (const T v : {std::numeric_limits<T>::quiet_NaN(), std::numeric_limits<T>::infinity(), T(1e300), T(0.5)})
      hostile.push_back({v, v, v, v});
  for (const auto& row : hostile) {
    std::vector<T> rows;
    for (int r = 0; r < 10000; ++r) rows.insert(rows.end(), row.begin(), row.end());
    INFO("every row is [" << row[0] << ", " << row[1] << ", " << row[2] << ", " << row[3] << "]");
    CHECK_THROWS_WITH(sparse_to_dense(grid, std::span<const T>(rows)), Catch::Contains("row 0: "));
  }
}
