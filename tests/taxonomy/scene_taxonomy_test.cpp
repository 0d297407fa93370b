#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <set>
#include <string>

#include "sphereocc/taxonomy/scene_taxonomy.hpp"
#include "taxonomy/paper.hpp"

using namespace sphereocc;

TEST_CASE("scene taxonomy: hand-transcribed", "[taxonomy]") {
  const int major_of_fine[13] = {1, 1, 2, 2, 3, 3, 4, 4, 4, 5, 5, 5, 5};
  const int train[13] = {39, 80, 79, 9, 10, 9, 2, 8, 97, 74, 24, 10, 16};
  const int eval[13] = {11, 22, 23, 3, 3, 3, 2, 2, 27, 22, 6, 4, 6};
  const int test_split[13] = {4, 9, 11, 0, 0, 0, 0, 0, 12, 16, 1, 0, 0};
  for (int f = 1; f <= 13; ++f) {
    INFO("scene " << f);
    const auto& s = scene_by_id(f);
    CHECK(s.category == major_of_fine[f - 1]);
    CHECK(s.sequences_in(split::train) == train[f - 1]);
    CHECK(s.sequences_in(split::eval) == eval[f - 1]);
    CHECK(s.sequences_in(split::test) == test_split[f - 1]);
  }
  CHECK(sequences_in(split::train) == 457);
  CHECK(sequences_in(split::eval) == 134);
  CHECK(sequences_in(split::test) == 53);
  CHECK(scene_category_by_name("Struc.") == 4);
  CHECK(scene_category_by_name("rural and natural passage environments") == 5);
  CHECK(scene_by_name("Forest tracks") == 11);
  CHECK_FALSE(scene_by_name("forest"));
  CHECK_THROWS_WITH(scene_by_id(14), Catch::Contains("scene 14 does not exist"));
  CHECK_THROWS_AS(scene_category_by_id(0), std::out_of_range);
}

TEST_CASE("scene taxonomy: every row of the paper's split table and category lists", "[taxonomy][paper]") {
  const auto paper = test::load_paper();
  if (!paper) return;
  // The numbered circles: \newcommand{\N..}[1][0.30]{% \Nbase[#1]{<colour>}{white}{<id>}}.
  std::map<std::string, int> id_of_macro;
  std::map<int, std::string> colour_of_id;
  for (const auto& m : test::matches(*paper,
                                     "\\\\newcommand\\{\\\\(N\\w+)\\}\\[1\\]\\[0\\.30\\]\\{%\\s*\\\\Nbase\\[#1\\]\\{("
                                     "\\w+)\\}\\{white\\}\\{(\\d+)\\}")) {
    id_of_macro[m[0]] = std::stoi(m[2]);
    colour_of_id[std::stoi(m[2])] = m[1];
  }
  REQUIRE(id_of_macro.size() == 13);
  std::map<std::string, rgb_unit> defined;
  for (const auto& m : test::matches(*paper, "\\\\definecolor\\{(\\w+)\\}\\{rgb\\}\\{([\\d.]+),([\\d.]+),([\\d.]+)\\}"))
    defined[m[0]] = {std::stod(m[1]), std::stod(m[2]), std::stod(m[3])};
  for (const auto& [id, colour] : colour_of_id) {
    INFO("scene " << id << " is shaded " << colour);
    CHECK(scene_category_by_id(scene_by_id(id).category).colour == defined.at(colour));
  }

  // Split table: three blocks of rows "\N.. & <name> & <count> & <ratio> \\".
  const std::string splits = test::section_of(*paper, "\\label{app:tab:splits}", "\\end{table}");
  const std::pair<const char*, split> blocks[] = {
      {"\\textbf{Train", split::train}, {"\\textbf{Eval", split::eval}, {"\\textbf{Test", split::test}};
  for (const auto& [header, which] : blocks) {
    const std::string block = test::section_of(splits, header, "\\end{tabularx}");
    const auto rows = test::matches(block, "\\\\(N\\w+)\\s*&\\s*([^&]+?)\\s*&\\s*(\\d+)\\s*&\\s*([\\d.]+)");
    int listed = 0;
    for (const auto& r : rows) {
      const auto& s = scene_by_id(id_of_macro.at(r[0]));
      INFO(header << " row " << r[1]);
      CHECK(s.name == test::plain(r[1]));
      CHECK(s.sequences_in(which) == std::stoi(r[2]));
      const double ratio = 100.0 * s.sequences_in(which) / sequences_in(which);
      CHECK(std::round(ratio * 100) / 100 == Approx(std::stod(r[3])).margin(1e-9));
      listed += s.sequences_in(which);
    }
    // Rows the paper leaves out of a split have no sequences in it.
    CHECK(listed == sequences_in(which));
    const auto total = test::matches(block, "\\(\\$(\\d+)\\$ sequences\\)");
    REQUIRE(total.size() == 1);
    CHECK(sequences_in(which) == std::stoi(total[0][0]));
  }

  // Scene Taxonomy: "\textbf{<major>.}" paragraphs list "\textit{k) <fine>.}".
  const std::string taxonomy = test::section_of(*paper, "\\label{app:scene-taxonomy}", "\\begin{table}");
  int major = 0, fine_listed = 0;
  std::istringstream lines(taxonomy);
  for (std::string line; std::getline(lines, line);) {
    const auto heading = test::matches(line, "^\\\\textbf\\{([^.}]+)\\.\\}");
    if (!heading.empty() && heading[0][0] != "Scene annotation") {
      const auto id = scene_category_by_name(test::plain(heading[0][0]));
      INFO("major category " << heading[0][0]);
      REQUIRE(id);
      major = *id;
    }
    for (const auto& m : test::matches(line, "\\\\textit\\{\\d+\\) ([^}]+?)\\.\\}")) {
      INFO("fine category " << m[0]);
      const auto id = scene_by_name(test::plain(m[0]));
      REQUIRE(id);
      CHECK(scene_by_id(*id).category == major);
      ++fine_listed;
    }
  }
  CHECK(fine_listed == 13);

  // The short names are the scene-wise benchmark table's row groups.
  const std::string occupancy = test::section_of(*paper, "\\label{tab:occ_complete_results}", "\\end{tabular*}");
  std::set<std::string> groups, ours;
  for (const auto& m : test::matches(occupancy, "\\\\multirow\\[c\\]\\{2\\}\\{\\*\\}\\{\\\\textbf\\{([\\w.]+)\\}\\}"))
    groups.insert(m[0]);
  for (const auto& c : scene_categories) {
    ours.insert(std::string(c.short_name));
    // A short name abbreviates its category's first word.
    std::string stem(c.short_name);
    if (stem.back() == '.') stem.pop_back();
    CHECK(c.name.substr(0, stem.size()) == stem);
  }
  CHECK(groups == ours);
}
