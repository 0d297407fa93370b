#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "sphereocc/metrics/confusion_matrix.hpp"

using namespace sphereocc;

TEST_CASE("IoU figures of a hand-made matrix", "[confusion_matrix]") {
  // surroundocc with C = 2: labels 0 (empty), 1, 2, and 255 (index 3).
  const protocol_spec p = surroundocc_protocol(2);
  confusion_matrix m(p.num_labels);
  m(0, 0) = 100;  // empty, predicted empty
  m(1, 1) = 6;    // class 1 right
  m(1, 2) = 2;    // class 1 predicted as 2
  m(2, 0) = 3;    // class 2 missed
  m(0, 2) = 1;    // false class 2
  m(3, 1) = 50;   // ignored ground truth: in no figure
  m(1, 3) = 4;    // class 1 predicted "occupied, no class"
  // IoU_1 = 6 / (12 + 6 - 6); IoU_2 = 0 / (3 + 3 - 0).
  const iou_figures f = evaluate_iou(m, p);
  REQUIRE(f.iou.size() == 2);
  CHECK(f.iou[0] == Approx(6.0 / 12));
  CHECK(f.iou[1] == 0.0);
  CHECK(f.miou == Approx(0.25));
  // Occupied gt: 12 + 3 = 15; occupied pred: 6 + 2 + 4 + 1 = 13; both: 12.
  CHECK(f.geo_iou == Approx(12.0 / 16));
  CHECK(label_iou(m, 0) == Approx(100.0 / 104));
  CHECK(m.total() == 166);
}

TEST_CASE("absent classes are NaN and left out of the mean", "[confusion_matrix]") {
  const protocol_spec p = occ3d_protocol();
  confusion_matrix m(p.num_labels);
  m(17, 17) = 10;
  m(4, 4) = 3;
  const iou_figures f = evaluate_iou(m, p);
  for (int c = 0; c <= 16; ++c) CHECK(std::isnan(f.iou[static_cast<std::size_t>(c)]) == (c != 4));
  CHECK(f.miou == 1.0);
  CHECK(f.geo_iou == 1.0);
  const iou_figures empty = evaluate_iou(confusion_matrix(18), p);
  CHECK(std::isnan(empty.miou));
  CHECK(std::isnan(empty.geo_iou));
}

TEST_CASE("matrices add exactly and check their sizes", "[confusion_matrix]") {
  confusion_matrix a(3), b(3);
  a(1, 2) = 5;
  b(1, 2) = 7;
  b(3, 3) = 1;
  a += b;
  CHECK(a(1, 2) == 12);
  CHECK(a(3, 3) == 1);
  CHECK_THROWS_WITH(a += confusion_matrix(4), Catch::Contains("adding 4 labels to 3"));
  confusion_matrix full(3);
  full(0, 1) = std::numeric_limits<std::uint64_t>::max();
  const confusion_matrix before = a;
  a(0, 1) = 1;
  const confusion_matrix one = a;
  CHECK_THROWS_AS(a += full, std::overflow_error);
  CHECK(a == one);
  CHECK_FALSE(a == before);
  CHECK_THROWS_WITH(confusion_matrix(0), Catch::Contains("outside [1, 255]"));
  CHECK_THROWS(confusion_matrix(256));
  CHECK_THROWS_WITH(evaluate_iou(confusion_matrix(5), occ3d_protocol()), Catch::Contains("5 labels"));
}

TEST_CASE("protocols", "[protocol]") {
  const auto s = surroundocc_protocol();
  CHECK(s.num_labels == 10);
  CHECK(s.free_label == 0);
  CHECK(s.class_names.front() == "Person");
  CHECK(s.class_names.back() == "Others");
  CHECK(surroundocc_protocol(16).class_names[15] == "class 16");
  const auto o = occ3d_protocol();
  CHECK(o.num_labels == 18);
  CHECK(o.free_label == 17);
  CHECK(o.num_classes() == 17);
  CHECK(o.class_names[16] == "vegetation");
  // Occ3D's order, typed from its metric_util.py.
  CHECK(o.class_names[1] == "barrier");
  CHECK(o.class_names[4] == "car");
  CHECK(o.class_names[7] == "pedestrian");
  CHECK(o.class_names[10] == "truck");
  CHECK(o.class_names[13] == "sidewalk");
  CHECK(protocol_by_name("occ3d") == o);
  CHECK(protocol_by_name("surroundocc", 3).num_labels == 4);
  CHECK_THROWS_WITH(protocol_by_name("semantickitti"), Catch::Contains("unknown protocol 'semantickitti'"));
  CHECK_THROWS_WITH(surroundocc_protocol(0), Catch::Contains("outside [1, 253]"));
  CHECK_THROWS(surroundocc_protocol(254));
}

TEST_CASE("unified labels map to the nearest Occ3D class", "[protocol]") {
  // Independent table: Occ3D-nuScenes label ids (0 others … 16 vegetation, 17 free).
  const std::uint8_t want[] = {17, 7, 4, 2, 15, 16, 1, 11, 13, 0};
  for (std::uint8_t u = 0; u <= 9; ++u) CHECK(unified_to_occ3d(u) == want[u]);
  CHECK(unified_to_occ3d(255) == 255);
  for (int u : {10, 17, 254}) CHECK_THROWS_AS(unified_to_occ3d(static_cast<std::uint8_t>(u)), std::out_of_range);
}
