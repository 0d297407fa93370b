#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "sphereocc/taxonomy/semantic_hierarchy.hpp"
#include "taxonomy/paper.hpp"

using namespace sphereocc;

TEST_CASE("semantic hierarchy: hand-transcribed from the paper's table", "[taxonomy]") {
  // A second transcription of the table, typed independently of the header:
  // the unified class of fine attributes 1..33.
  const int unified_of_fine[33] = {1, 2, 2, 2, 3, 3, 3, 3, 3, 3, 3, 4, 4, 4, 4, 4, 4,
                                   4, 4, 4, 5, 6, 6, 6, 6, 6, 7, 7, 8, 8, 8, 8, 9};
  for (int f = 1; f <= 33; ++f) {
    INFO("fine attribute " << f);
    CHECK(fine_attribute_by_id(f).id == f);
    CHECK(fine_to_unified(f) == unified_of_fine[f - 1]);
  }
  const char* benchmark[9] = {"Person", "Vehicle", "Bike",    "Building", "Vegetation",
                              "Pillar", "Road",    "Surface", "Others"};
  const unsigned colours[9] = {0x9C27B0, 0xFFA726, 0x4285F4, 0x7E57C2, 0x43A047,
                               0x8D6E63, 0x546E7A, 0xB0BEC5, 0xEC407A};
  for (int u = 1; u <= 9; ++u) {
    const auto& c = unified_class_by_id(u);
    CHECK(c.benchmark_name == benchmark[u - 1]);
    const unsigned hex = c.colour.r << 16 | c.colour.g << 8 | c.colour.b;
    CHECK(hex == colours[u - 1]);
  }
  CHECK(intermediate_class_by_id(12).name == "Man-made");
  CHECK(unified_class_by_id(6).name == "Pole & Barrier");
  CHECK(fine_attribute_by_id(24).name == "Curb");
}

TEST_CASE("semantic hierarchy: the shares add up level to level", "[taxonomy]") {
  // The paper rounds every share to 1e-4 %, so a class's share and the sum of
  // its members' agree to a few 1e-4, except unified Building: the paper gives
  // 18.0318 % while its five intermediate classes add up to 18.0331 %. The
  // library keeps the paper's numbers as printed.
  std::map<int, double> to_intermediate, to_unified;
  for (const auto& f : fine_attributes) to_intermediate[f.intermediate] += f.percent;
  for (const auto& i : intermediate_classes) {
    CHECK(to_intermediate[i.id] == Approx(i.percent).margin(3e-4));
    to_unified[i.unified] += i.percent;
  }
  double total = 0;
  for (const auto& u : unified_classes) {
    INFO("unified class " << u.id);
    CHECK(to_unified[u.id] == Approx(u.id == 4 ? 18.0331 : u.percent).margin(3e-4));
    total += u.percent;
  }
  CHECK(unified_class_by_id(4).percent == 18.0318);
  CHECK(total == Approx(100.0).margin(2e-3));
}

TEST_CASE("semantic hierarchy: lookups and relabelling", "[taxonomy]") {
  CHECK_THROWS_WITH(fine_attribute_by_id(0), Catch::Contains("fine-grained attribute 0 does not exist"));
  CHECK_THROWS_AS(fine_attribute_by_id(34), std::out_of_range);
  CHECK_THROWS_AS(intermediate_class_by_id(15), std::out_of_range);
  CHECK_THROWS_AS(unified_class_by_id(10), std::out_of_range);
  CHECK_THROWS_AS(fine_to_unified(-1), std::out_of_range);
  CHECK(unified_class_by_name("Pillar") == 6);
  CHECK(unified_class_by_name("pole & barrier") == 6);
  CHECK(unified_class_by_name("OTHERS") == 9);
  CHECK(unified_class_by_name("Other") == 9);
  CHECK_FALSE(unified_class_by_name("Empty"));
  CHECK_FALSE(unified_class_by_name(""));
  static_assert(fine_to_unified(20) == 4 && fine_to_unified(26) == 6);

  std::vector<std::uint8_t> labels = {0, 1, 2, 14, 20, 22, 26, 33, 255};
  fine_to_unified_labels(labels);
  CHECK(labels == std::vector<std::uint8_t>{0, 1, 2, 4, 4, 6, 6, 9, 255});
  std::vector<std::uint8_t> bad = {1, 2, 34, 1};
  CHECK_THROWS_WITH(fine_to_unified_labels(bad), Catch::Contains("label 34 at position 2"));
  CHECK(bad == std::vector<std::uint8_t>{1, 2, 34, 1});  // unchanged
  bad = {254};
  CHECK_THROWS(fine_to_unified_labels(bad));
}

TEST_CASE("semantic hierarchy: every row of the paper's table", "[taxonomy][paper]") {
  const auto paper = test::load_paper();
  if (!paper) return;
  const std::string table = test::section_of(*paper, "\\label{app:tab:taxonomy}", "\\end{tabular*}");
  // A row: "<id> <name> & {<pct>\%} & <intermediate> & <pct> & <unified> & <pct> \\";
  // an empty intermediate or unified cell continues the group above it.
  int intermediate = 0, unified = 0, rows = 0;
  std::map<int, std::string> intermediate_names, unified_names;
  std::map<int, double> intermediate_pct, unified_pct;
  std::istringstream lines(table);
  for (std::string line; std::getline(lines, line);) {
    const auto row = test::matches(line, "^(\\d+) ([^&]+?)\\s*& \\{([\\d.]+)\\\\%\\}");
    if (row.empty()) continue;
    ++rows;
    const int id = std::stoi(row[0][0]);
    INFO("paper row: " << line);
    const auto& f = fine_attribute_by_id(id);
    CHECK(f.name == row[0][1]);
    CHECK(f.percent == std::stod(row[0][2]));
    // Cells 2..5: the class "<id>. <name>" (maybe inside \multirow) and its share.
    const auto cell = test::cells_of(line);
    REQUIRE(cell.size() >= 6);
    auto class_in = [](const std::string& c, int& id_out, std::map<int, std::string>& names) {
      const auto m = test::matches(c, "(\\d+)\\. ([A-Za-z\\\\&\\- ]+?)\\}*\\s*$");
      if (m.empty()) return;
      id_out = std::stoi(m[0][0]);
      names[id_out] = test::plain(m[0][1]);
    };
    auto pct_in = [](const std::string& c, int id_now, std::map<int, double>& pct) {
      const auto m = test::matches(c, "([\\d.]+)\\\\%");
      if (!m.empty()) pct[id_now] = std::stod(m[0][0]);
    };
    class_in(cell[2], intermediate, intermediate_names);
    pct_in(cell[3], intermediate, intermediate_pct);
    class_in(cell[4], unified, unified_names);
    pct_in(cell[5], unified, unified_pct);
    CHECK(f.intermediate == intermediate);
    CHECK(intermediate_class_by_id(intermediate).unified == unified);
  }
  CHECK(rows == 33);
  CHECK(intermediate_names.size() == 14);
  CHECK(unified_names.size() == 9);
  for (const auto& [id, name] : intermediate_names) {
    INFO("intermediate class " << id);
    CHECK(intermediate_class_by_id(id).name == name);
    CHECK(intermediate_class_by_id(id).percent == intermediate_pct.at(id));
  }
  for (const auto& [id, name] : unified_names) {
    INFO("unified class " << id);
    CHECK(unified_class_by_id(id).name == name);
    CHECK(unified_class_by_id(id).percent == unified_pct.at(id));
  }
}

TEST_CASE("semantic hierarchy: benchmark names and colours of the paper's tables", "[taxonomy][paper]") {
  const auto paper = test::load_paper();
  if (!paper) return;
  std::map<std::string, rgb8> defined;
  for (const auto& m : test::matches(*paper, "\\\\definecolor\\{(\\w+)\\}\\{RGB\\}\\{(\\d+),(\\d+),(\\d+)\\}"))
    defined[m[0]] = {static_cast<std::uint8_t>(std::stoi(m[1])), static_cast<std::uint8_t>(std::stoi(m[2])),
                     static_cast<std::uint8_t>(std::stoi(m[3]))};
  // The occupancy tables' class rows, \occClassMetric{<colour>}{<benchmark name>},
  // in class order; the ablation tables repeat them as \abClassHead.
  const std::string occupancy = test::section_of(*paper, "\\label{tab:occ_complete_results}", "\\end{tabular*}");
  const auto rows = test::matches(occupancy, "\\\\occClassMetric\\{(\\w+)\\}\\{([\\w ]+)\\}");
  REQUIRE(rows.size() == 9);
  for (int u = 1; u <= 9; ++u) {
    INFO("unified class " << u << ", paper colour " << rows[u - 1][0]);
    const auto& c = unified_class_by_id(u);
    CHECK(c.benchmark_name == rows[u - 1][1]);
    REQUIRE(defined.count(rows[u - 1][0]) == 1);
    CHECK(c.colour == defined[rows[u - 1][0]]);
    // The same colour under the ablation tables' names ("ab" + benchmark name).
    std::string ab = "ab";
    for (char ch : std::string(c.benchmark_name)) ab += static_cast<char>(std::tolower(ch));
    CHECK(defined.at(ab) == c.colour);
  }
  const auto names = test::matches(*paper,
                                   "In the benchmark tables, (\\w+), (\\w+), and (\\w+) correspond to "
                                   "([\\w ]+), ([\\w ]+), and ([^,]+), respectively");
  REQUIRE(names.size() == 1);
  for (int k = 0; k < 3; ++k) {
    const auto id = unified_class_by_name(names[0][static_cast<std::size_t>(k)]);
    REQUIRE(id);
    CHECK(unified_class_by_id(*id).name == test::plain(names[0][static_cast<std::size_t>(k + 3)]));
  }
}

TEST_CASE("semantic hierarchy: relabelling a volume whose every label is invalid", "[taxonomy][hostile]") {
  for (int value = 34; value < 255; ++value) {
    std::vector<std::uint8_t> labels(4096, static_cast<std::uint8_t>(value));
    const auto before = labels;
    INFO("every label " << value);
    CHECK_THROWS_WITH(fine_to_unified_labels(labels),
                      Catch::Contains("label " + std::to_string(value) + " at position 0"));
    CHECK(labels == before);  // unchanged
  }
}
