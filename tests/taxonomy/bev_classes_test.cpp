#include <catch2/catch.hpp>

#include <map>
#include <string>

#include "sphereocc/taxonomy/bev_classes.hpp"
#include "taxonomy/paper.hpp"

using namespace sphereocc;

TEST_CASE("BEV classes: hand-transcribed", "[taxonomy]") {
  // Unified classes 0..9 → BEV 0..7 (docs/spec.md §5: Participant = Person + Vehicle + Bike).
  const int bev_of_unified[10] = {0, 1, 1, 1, 2, 3, 4, 5, 6, 7};
  for (int u = 0; u <= 9; ++u) CHECK(unified_to_bev(u) == bev_of_unified[u]);
  for (int u = 4; u <= 9; ++u) CHECK(bev_class_by_id(unified_to_bev(u)).name == unified_class_by_id(u).benchmark_name);
  CHECK(bev_class_by_id(1).name == "Participant");
  CHECK(bev_class_by_id(1).colour == rgb8{255, 167, 38});
  CHECK(bev_class_by_name("others") == 7);
  CHECK_FALSE(bev_class_by_name("Person"));
  CHECK_THROWS_WITH(unified_to_bev(10), Catch::Contains("unified class 10 has no BEV class"));
  CHECK_THROWS_AS(unified_to_bev(-1), std::out_of_range);
  CHECK_THROWS_WITH(bev_class_by_id(8), Catch::Contains("BEV class 8 does not exist"));
}

TEST_CASE("BEV classes: every row of the paper's BEV table", "[taxonomy][paper]") {
  const auto paper = test::load_paper();
  if (!paper) return;
  const std::string table = test::section_of(*paper, "\\label{tab:bev_global_scene}", "\\end{tabular*}");
  std::map<std::string, rgb8> defined;
  for (const auto& m : test::matches(table, "\\\\definecolor\\{(\\w+)\\}\\{RGB\\}\\{(\\d+),(\\d+),(\\d+)\\}"))
    defined[m[0]] = {static_cast<std::uint8_t>(std::stoi(m[1])), static_cast<std::uint8_t>(std::stoi(m[2])),
                     static_cast<std::uint8_t>(std::stoi(m[3]))};
  // The overall block's rows, \bevClassMetric{<colour>}{<name>}, in class order.
  const std::string overall = test::section_of(table, "Overall BEV Semantic Mapping Results", "mIoU");
  const auto rows = test::matches(overall, "\\\\bevClassMetric\\{(\\w+)\\}\\{(\\w+)\\}");
  REQUIRE(rows.size() == 7);
  for (int b = 1; b <= 7; ++b) {
    INFO("BEV class " << b);
    CHECK(bev_class_by_id(b).name == rows[static_cast<std::size_t>(b - 1)][1]);
    CHECK(bev_class_by_id(b).colour == defined.at(rows[static_cast<std::size_t>(b - 1)][0]));
  }
  // "BEV semantic mapping uses a 200×200 grid and seven semantic classes."
  CHECK(paper->find("BEV semantic mapping uses a $200\\times200$ grid and seven semantic classes") !=
        std::string::npos);
}
