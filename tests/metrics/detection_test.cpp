#include <catch2/catch.hpp>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "sphereocc/metrics/detection_json.hpp"
#include "support/python_oracle.hpp"

using namespace sphereocc;
namespace fs = std::filesystem;

namespace {

bool near(double got, double want, double tol = 1e-9) {
  if (std::isnan(want)) return std::isnan(got);
  return std::abs(got - want) <= tol;
}

struct files {
  detection_file gt, results;
  std::string gt_path, results_path;
};

files read_case(const fs::path& dir, const detection_config& cfg) {
  files f{{}, {}, (dir / "gt.json").string(), (dir / "results.json").string()};
  const auto read = [&](const std::string& path, bool ground_truth) {
    return read_detection_file(read_metrics_file(path, max_detection_file_bytes), path, cfg, ground_truth);
  };
  f.gt = read(f.gt_path, true);
  f.results = read(f.results_path, false);
  return f;
}

void check_figures(const detection_figures& f, test::oracle_result& r, std::size_t p, std::size_t classes) {
  const auto frames = r["frames"].as<std::int64_t>();
  const auto mean_ap = r["mean_ap"].as<double>(), nds = r["nds"].as<double>();
  const auto tp = r["tp_errors"].as<double>(), ap = r["ap"].as<double>(), class_tp = r["class_tp"].as<double>();
  CHECK(f.frames == frames[p]);
  CHECK(near(f.mean_ap, mean_ap[p]));
  CHECK(near(f.nds, nds[p]));
  for (std::size_t e = 0; e < 5; ++e) {
    INFO("TP error " << tp_error_names[e]);
    CHECK(near(f.tp_errors[e], tp[p * 5 + e]));
  }
  if (frames[p] == 0) return;
  for (std::size_t c = 0; c < classes; ++c) {
    INFO("class " << c);
    for (std::size_t t = 0; t < 4; ++t) CHECK(near(f.classes[c].ap[t], ap[(p * classes + c) * 4 + t]));
    for (std::size_t e = 0; e < 5; ++e) CHECK(near(f.classes[c].tp_errors[e], class_tp[(p * classes + c) * 5 + e]));
  }
}

detection_box box(int label, double x, double y, double score = -1) {
  detection_box b;
  b.translation = {x, y, 0};
  b.size = {1, 2, 1.5};
  b.label = label;
  b.score = score;
  b.velocity = {0, 0};
  return b;
}

}  // namespace

TEST_CASE("detection figures match the numpy re-implementation of the devkit", "[detection]") {
  struct scenario {
    int seed;
    const char* kind;
    const char* set;
    int samples;
  };
  const scenario cases[] = {{1, "random", "nuscenes", 40},
                            {2, "ties", "nuscenes", 60},
                            {3, "ties", "taxonomy", 40},
                            {4, "random", "taxonomy", 25}};
  for (const auto& sc : cases) {
    const fs::path dir = fs::temp_directory_path() /
                         ("sphereocc_detection_" + std::to_string(sc.seed) + "_" + std::to_string(::getpid()));
    const std::string args = "--write " + dir.string() + " --seed " + std::to_string(sc.seed) + " --case " + sc.kind +
                             " --class-set " + sc.set + " --samples " + std::to_string(sc.samples);
    INFO("tools/metrics_detection.py " << args);
    auto r = test::run_python_oracle("tools/metrics_detection.py", args);
    const detection_config cfg = detection_config_by_name(sc.set);
    const files f = read_case(dir, cfg);
    const std::size_t n = f.results.tokens.size();
    detection_accumulator all(cfg);
    add_samples(all, f.gt, f.gt_path, f.results, f.results_path, 0, n);
    const detection_report rep = all.evaluate();
    {
      INFO("overall");
      check_figures(rep.overall, r, 0, cfg.classes.size());
    }
    for (std::size_t k = 0; k < 5; ++k) {
      INFO("scene category " << k + 1);
      check_figures(rep.categories[k].figures, r, 1 + k, cfg.classes.size());
    }
    for (std::size_t k = 0; k < 13; ++k) {
      INFO("scene " << k + 1);
      check_figures(rep.scenes[k].figures, r, 6 + k, cfg.classes.size());
    }

    // Three shards, saved, read and merged in either order, equal one pass byte for byte.
    std::vector<std::string> shards;
    for (std::size_t k = 0; k < 3; ++k) {
      detection_accumulator part(cfg);
      add_samples(part, f.gt, f.gt_path, f.results, f.results_path, n * k / 3, n * (k + 1) / 3);
      shards.push_back(to_json(part));
    }
    detection_accumulator forward = detection_from_json(shards[0], "shard0");
    forward.merge(detection_from_json(shards[1], "shard1"));
    forward.merge(detection_from_json(shards[2], "shard2"));
    detection_accumulator backward = detection_from_json(shards[2], "shard2");
    backward.merge(detection_from_json(shards[1], "shard1"));
    backward.merge(detection_from_json(shards[0], "shard0"));
    const std::string one = to_json(all);
    CHECK(to_json(forward) == one);
    CHECK(to_json(backward) == one);
    CHECK(to_json(detection_from_json(one, "one")) == one);
    CHECK_THROWS_WITH(forward.merge(detection_from_json(shards[1], "shard1")), Catch::Contains("is in both"));
    fs::remove_all(dir);
  }
}

TEST_CASE("detection: hand-made cases", "[detection]") {
  const detection_config cfg = nuscenes_detection_config();
  constexpr int car = 0, cone = 8, barrier = 9;

  SECTION("a perfect match: AP 1 at every threshold, zero errors") {
    detection_accumulator acc(cfg);
    std::vector<detection_box> gt{box(car, 10, 0)}, pred{box(car, 10, 0, 0.9)};
    gt[0].attribute = pred[0].attribute = 5;
    acc.add({gt, pred, 0, std::nullopt, {}});
    const auto f = acc.evaluate().overall;
    for (const double ap : f.classes[car].ap) CHECK(near(ap, 1, 1e-12));  // a mean of 90 terms: rounding
    for (const double e : f.classes[car].tp_errors) CHECK(e == 0.0);
    CHECK(near(f.mean_ap, 0.1));  // the other nine classes have no ground truth: AP 0
    // Nine classes' errors are 1 (none defined for the cone: NaN; barrier: 1 for ATE, ASE, AOE).
    CHECK(near(f.tp_errors[0], 0.9));
    // mAOE over the 9 classes defining it, mAVE and mAAE over 8: TP scores 0.1, 0.1, 1/9, 1/8, 1/8.
    CHECK(near(f.tp_errors[2], 8.0 / 9));
    CHECK(near(f.tp_errors[3], 7.0 / 8));
    CHECK(near(f.nds, (5 * 0.1 + 0.1 + 0.1 + 1.0 / 9 + 0.125 + 0.125) / 10, 1e-12));
  }

  SECTION("a centre exactly at the threshold is no match; strict class range") {
    detection_accumulator acc(cfg);
    // The ground truth at 50 m (the car range) is dropped, the prediction at 49.99 m kept: a false positive.
    std::vector<detection_box> gt{box(car, 10, 0), box(car, 50, 0)},
        pred{box(car, 12, 0, 0.9), box(car, 49.99, 0, 0.8)};
    acc.add({gt, pred, 0, std::nullopt, {}});
    const auto f = acc.evaluate().overall;
    CHECK(f.classes[car].ap[0] == 0);  // 0.5 m: no match, AP 0
    CHECK(f.classes[car].ap[2] == 0);  // 2 m: distance exactly 2, no match
    // 4 m: precision 1 below recall 1, 1/2 at recall 1: (89 · 0.9 + 0.4) / 90 / 0.9.
    CHECK(near(f.classes[car].ap[3], 80.5 / 81, 1e-12));
    CHECK(f.classes[car].tp_errors[0] == 1);  // no match at 2 m
  }

  SECTION("equally near ground truth: the first in the file wins") {
    detection_accumulator acc(cfg);
    std::vector<detection_box> gt{box(car, 9, 0), box(car, 11, 0)}, pred{box(car, 10, 0, 0.9)};
    gt[1].size = {2, 4, 3};
    acc.add({gt, pred, 0, std::nullopt, {}});
    CHECK(acc.evaluate().overall.classes[car].tp_errors[1] == 0);  // matched the first: same size
  }

  SECTION("barrier orientation modulo pi; traffic cone errors undefined") {
    detection_accumulator acc(cfg);
    std::vector<detection_box> gt{box(barrier, 5, 0), box(car, 5, 5), box(cone, 0, 5)};
    std::vector<detection_box> pred{box(barrier, 5, 0, 0.5), box(car, 5, 5, 0.5), box(cone, 0, 5, 0.5)};
    pred[0].yaw = pred[1].yaw = std::numbers::pi;
    acc.add({gt, pred, 0, std::nullopt, {}});
    const auto f = acc.evaluate().overall;
    CHECK(near(f.classes[barrier].tp_errors[2], 0, 1e-12));
    CHECK(near(f.classes[car].tp_errors[2], std::numbers::pi, 1e-12));
    CHECK(std::isnan(f.classes[barrier].tp_errors[3]));
    CHECK(std::isnan(f.classes[barrier].tp_errors[4]));
    for (const int e : {2, 3, 4}) CHECK(std::isnan(f.classes[cone].tp_errors[static_cast<std::size_t>(e)]));
    CHECK(f.classes[cone].tp_errors[0] == 0);
  }

  SECTION("equal scores: the later sample ranks first, as the devkit's reversed sort") {
    // Sample A: a true positive; sample B: a false positive; both score 0.5; 2 ground-truth boxes.
    std::vector<detection_box> gt_a{box(car, 10, 0)}, gt_b{box(car, 20, 0)};
    std::vector<detection_box> pred_a{box(car, 10, 0, 0.5)}, pred_b{box(car, 30, 0, 0.5)};
    detection_accumulator a_first(cfg), b_first(cfg);
    a_first.add({gt_a, pred_a, 0, std::nullopt, {}});
    a_first.add({gt_b, pred_b, 1, std::nullopt, {}});
    b_first.add({gt_b, pred_b, 0, std::nullopt, {}});
    b_first.add({gt_a, pred_a, 1, std::nullopt, {}});
    // B ranked first: precision 0 then 1/2 at recall 1/2, interpolated linearly: Σ_{m=1..40} 0.01 m / 90 / 0.9.
    CHECK(near(a_first.evaluate().overall.classes[car].ap[0], 8.2 / 90 / 0.9, 1e-12));
    // A ranked first: precision 1 below recall 1/2, then 1/2: (39 · 0.9 + 0.4) / 90 / 0.9.
    CHECK(near(b_first.evaluate().overall.classes[car].ap[0], (39 * 0.9 + 0.4) / 90 / 0.9, 1e-12));
  }

  SECTION("a sample without detections and a partition without samples") {
    detection_accumulator acc(cfg);
    std::vector<detection_box> gt{box(car, 10, 0)};
    acc.add({gt, {}, 0, 4, {}});
    const auto rep = acc.evaluate();
    CHECK(rep.overall.mean_ap == 0);
    CHECK(rep.overall.nds == 0);
    CHECK(rep.scenes[3].figures.frames == 1);
    CHECK(std::isnan(rep.scenes[0].figures.mean_ap));
    CHECK(std::isnan(rep.categories[0].figures.nds));
  }
}

TEST_CASE("detection: hostile boxes are refused, the accumulator unchanged", "[detection]") {
  const detection_config cfg = nuscenes_detection_config();
  detection_accumulator acc(cfg);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  auto refused = [&](detection_box b, const char* message) {
    INFO(message);
    std::vector<detection_box> one{b};
    CHECK_THROWS_WITH(acc.add({{}, one, 7, std::nullopt, {}}), Catch::Contains(message));
    CHECK_THROWS_WITH(acc.add({one, {}, 7, std::nullopt, {}}), Catch::Contains(message));
  };
  detection_box b = box(0, 1, 1, 0.5);
  b.translation[0] = nan;
  refused(b, "centre is not finite");
  b = box(0, 1, 1, 0.5), b.translation[1] = inf;
  refused(b, "centre is not finite");
  b = box(0, 1, 1, 0.5), b.size[2] = -1;
  refused(b, "extent is not positive");
  b = box(0, 1, 1, 0.5), b.size[0] = 0;
  refused(b, "extent is not positive");
  b = box(0, 1, 1, 0.5), b.size[1] = nan;
  refused(b, "extent is not positive");
  b = box(0, 1, 1, 0.5), b.yaw = nan;
  refused(b, "yaw is not finite");
  b = box(0, 1, 1, 0.5), b.velocity[0] = -inf;
  refused(b, "velocity is infinite");
  b = box(0, 1, 1, nan);
  refused(b, "score is not finite");
  b = box(0, 1, 1, inf);
  refused(b, "score is not finite");
  b = box(10, 1, 1, 0.5);
  refused(b, "label 10 is not a class");
  b = box(-1, 1, 1, 0.5);
  refused(b, "label -1 is not a class");
  b = box(0, 1, 1, 0.5), b.attribute = 8;
  refused(b, "attribute 8 is not an attribute");
  const std::vector<detection_box> many(501, box(0, 1, 1, 0.5));
  CHECK_THROWS_WITH(acc.add({{}, many, 7, std::nullopt, {}}), Catch::Contains("501 predictions, more than 500"));
  CHECK_THROWS_WITH(acc.add({{}, {}, 7, 14, {}}), Catch::Contains("scene 14"));
  CHECK_THROWS_WITH(acc.add({{}, {}, 7, std::nullopt, {nan, 0, 0}}), Catch::Contains("ego position"));
  CHECK(acc.frames() == 0);
  CHECK(acc.counts() == detection_accumulator(cfg).counts());

  // Unknown velocities (NaN) are allowed: AVE skips them.
  std::vector<detection_box> gt{box(0, 1, 1)}, pred{box(0, 1, 1, 0.5)};
  gt[0].velocity = {nan, nan};
  acc.add({gt, pred, 7, std::nullopt, {}});
  CHECK(acc.evaluate().overall.classes[0].tp_errors[3] == 1);  // every AVE NaN: cummean gives 1
  CHECK_THROWS_WITH(acc.add({gt, pred, 7, std::nullopt, {}}), Catch::Contains("already added"));
  CHECK(acc.frames() == 1);

  detection_config bad = cfg;
  bad.dist_th_tp = 3;
  CHECK_THROWS_WITH(detection_accumulator(bad), Catch::Contains("dist_th_tp"));
  bad = cfg;
  bad.classes[1].range = -5;
  CHECK_THROWS_WITH(detection_accumulator(bad), Catch::Contains("positive range"));
  bad = cfg;
  bad.classes[1].name = "car";
  CHECK_THROWS_WITH(detection_accumulator(bad), Catch::Contains("repeated"));
  bad = cfg;
  bad.min_precision = 1;
  CHECK_THROWS_WITH(detection_accumulator(bad), Catch::Contains("min_precision"));
  CHECK_THROWS_WITH(detection_config_by_name("kitti"), Catch::Contains("unknown detection class set"));
  CHECK_THROWS_WITH(acc.merge(detection_accumulator(taxonomy_detection_config())),
                    Catch::Contains("different configurations"));
}

TEST_CASE("detection: hostile results files", "[detection]") {
  const detection_config cfg = nuscenes_detection_config();
  const std::string good_box =
      R"({"translation": [1, 2, 3], "size": [1, 2, 3], "rotation": [1, 0, 0, 0], "detection_name": "car",
          "detection_score": 0.5, "attribute_name": "vehicle.moving", "velocity": [null, 0.5]})";
  const std::string good = R"({"meta": {}, "results": {"a": [)" + good_box + "]}}";
  const detection_file f = read_detection_file(good, "good.json", cfg, false);
  REQUIRE(f.boxes.size() == 1);
  CHECK(f.boxes[0][0].attribute == 5);
  CHECK(std::isnan(f.boxes[0][0].velocity[0]));
  CHECK(f.boxes[0][0].velocity[1] == 0.5);

  const std::pair<std::string, const char*> bad[] = {
      {"", "EOF"},
      {"[]", "expected a map"},
      {R"({"meta": {}})", "no \"results\" member"},
      {R"({"results": {"a": [{"translation": [NaN, 0, 0]}]}})", "expected a number"},
      {R"({"results": {"a": [{"size": [1, 1, 1], "rotation": [1, 0, 0, 0], "detection_name": "car"}]}})",
       "needs translation, size and detection_name"},
      {R"({"results": {"a": [{"translation": [1, 2], "size": [1, 1, 1]}]}})", "translation needs 3 numbers"},
      {R"({"results": {"a": [{"translation": [1, 2, 3, 4]}]}})", "translation needs 3 numbers"},
      {R"({"results": {"a": [{"translation": [1, 2, "3"]}]}})", "expected a number"},
      {R"({"results": {"a": [{"translation": [1, 2, 1e999]}]}})", "number out of range"},
      {R"({"results": {"a": [{"detection_name": "tram"}]}})", "unknown detection_name 'tram'"},
      {R"({"results": {"a": [{"attribute_name": "flying"}]}})", "unknown attribute_name 'flying'"},
      {R"({"results": {"a": [{"translation": [1, 2, 3], "size": [1, 2, 3], "detection_name": "car"}]}})",
       "one of rotation and yaw"},
      {R"({"results": {"a": [{"translation": [1, 2, 3], "size": [1, 2, 3], "detection_name": "car", "yaw": 0,
          "rotation": [1, 0, 0, 0]}]}})",
       "one of rotation and yaw"},
      {R"({"results": {"a": [{"translation": [1, 2, 3], "size": [1, 2, 3], "detection_name": "car",
          "rotation": [0, 0, 0, 0]}]}})",
       "zero quaternion"},
      {R"({"results": {"a": [{"num_pts": 1.5}]}})", "int64"},
      {R"({"results": {"a": [], "a": []}})", "appears twice"},
      {R"({"results": {"a": {}}})", "expected a sequence"},
      {R"({"results": {"a": []}, "results": {}})", "two results members"},
      {"{\"results\": {\"\xff\": []}}", "invalid UTF-8"},
      {R"({"results": {"a": []}} x)", "trailing characters"},
      {std::string(200, '[') + std::string(200, ']'), "expected a map"},
      {R"({"results": {"a": [)" + std::string(200, '[') + std::string(200, ']') + "]}}", "expected a map"},
      {R"({"m": )" + std::string(200, '[') + std::string(200, ']') + R"(, "results": {}})", "recursion limit"},
  };
  for (const auto& [text, message] : bad) {
    INFO(text);
    CHECK_THROWS_WITH(read_detection_file(text, "bad.json", cfg, false),
                      Catch::StartsWith("bad.json: ") && Catch::Contains(message));
  }
  const std::pair<std::string, const char*> bad_gt[] = {
      {R"({"results": {"a": []}, "samples": {"b": {}}})", "names b, which has no ground truth"},
      {R"({"results": {"a": []}, "samples": {"a": {"scene": 14}}})", "scene 14 is not 1..13"},
      {R"({"results": {"a": []}, "samples": {"a": {"scene": "moon"}}})", "not a fine scene name"},
      {R"({"results": {"a": []}, "samples": {"a": {"ego_translation": [0, 0]}}})", "ego_translation needs 3"},
  };
  for (const auto& [text, message] : bad_gt) {
    INFO(text);
    CHECK_THROWS_WITH(read_detection_file(text, "gt.json", cfg, true), Catch::Contains(message));
  }
  const detection_file gt = read_detection_file(
      R"({"results": {"a": [], "b": []}, "samples": {"a": {"scene": "forest tracks", "ego_translation": [1, 2, 3]}}})",
      "gt.json", cfg, true);
  CHECK(gt.scenes[0] == 11);
  CHECK(!gt.scenes[1]);
  CHECK(gt.ego_translation[0][2] == 3);
  detection_accumulator acc(cfg);
  CHECK_THROWS_WITH(add_samples(acc, gt, "gt.json", f, "res.json", 0, 1), Catch::Contains("samples differ"));
  const detection_file nan_box = read_detection_file(
      R"({"results": {"a": [{"translation": [null, 2, 3], "size": [1, 1, 1], "yaw": 0, "detection_name": "car"}],
          "b": []}})",
      "res.json", cfg, false);
  CHECK_THROWS_WITH(add_samples(acc, gt, "gt.json", nan_box, "res.json", 0, 2),
                    Catch::Contains("res.json / gt.json: sample a: ") && Catch::Contains("centre is not finite"));

  // Random mutations of a valid file and random bytes: a result or a runtime_error, nothing else.
  std::mt19937 rng(17);
  const std::string valid = R"({"meta": {"x": 1}, "results": {"a": [)" + good_box + ", " + good_box +
                            R"(], "b": []}, "samples": {"a": {"scene": 3}}})";
  int parsed = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string t = valid;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % t.size();
      switch (rng() % 3) {
        case 0: t[at] = static_cast<char>(rng() % 256); break;
        case 1: t.erase(at, 1 + rng() % 8); break;
        default: t.insert(at, 1, "{}[],:\"0-e.n"[rng() % 12]);
      }
    }
    if (trial % 10 == 0) {
      t.resize(rng() % 64);
      for (auto& ch : t) ch = static_cast<char>(rng() % 256);
    }
    try {
      const detection_file g = read_detection_file(t, "m.json", cfg, trial % 2 == 0);
      detection_accumulator m(cfg);
      if (trial % 2 == 0) add_samples(m, g, "m.json", g, "m.json", 0, g.tokens.size());
      ++parsed;
    } catch (const std::runtime_error&) {}
  }
  CHECK(parsed > 0);
}

TEST_CASE("detection: hostile reports", "[detection]") {
  const detection_config cfg = nuscenes_detection_config();
  detection_accumulator acc(cfg);
  std::vector<detection_box> gt{box(0, 1, 1)}, pred{box(0, 1, 1, 0.5), box(0, 9, 1, 0.4)};
  acc.add({gt, pred, 3, 2, {}});
  const std::string good = to_json(acc);
  CHECK(to_json(detection_from_json(good, "r.json")) == good);
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const auto at = t.find(from);
    REQUIRE(at != std::string::npos);
    return t.replace(at, from.size(), to);
  };
  const std::pair<std::string, const char*> bad[] = {
      {replaced("sphereocc-detection-metrics", "sphereocc-occupancy-metrics"), "format is not"},
      {replaced("\"version\": 1", "\"version\": 2"), "unsupported version"},
      {replaced("\"dist_th_tp\": 2", "\"dist_th_tp\": 3"), "dist_th_tp"},
      {replaced("\"orders\": [3]", "\"orders\": [4]"), "a record of another sample"},
      {replaced("\"orders\": [3]", "\"orders\": [3, 3]"), "not ascending"},
      {replaced("[0.5, 3, 0, 2, 15,", "[0.5, 3, 0, 2, 16,"), "a record of another sample"},
      {replaced("[0.5, 3, 0, 2, 15,", "[0.5, 3, 0, 14, 15,"), "a record of another sample"},
      {replaced("[0.5, 3, 0, 2, 15,", "[null, 3, 0, 2, 15,"), "a record of another sample"},
      {replaced("[0.5, 3, 0, 2, 15,", "[0.5, 3, 0, 2,"), "a record has 10 members"},
      {replaced("[0.5, 3, 0, 2, 15,", "[0.5, 3, -1, 2, 15,"), "record index out of range"},
      {replaced("[0.5, 3, 0, 2, 15,", "[0.5, 3, 1, 2, 15,"), "records are not in ascending"},
      {replaced("\"frames\": [0, 0, 1,", "\"frames\": [0, 0, 2,"), "frame counts differ"},
      {replaced("\"frames\": [0, 0, 1,", "\"frames\": [0, 0, 1, 1,"), "14 counts"},
      {replaced("{\"gt\": [0, 0, 1,", "{\"gt\": [0, 0, -1,"), "negative ground-truth count"},
      {good.substr(0, good.size() / 2), "EOF"},
  };
  for (const auto& [text, message] : bad) {
    INFO(message);
    CHECK_THROWS_WITH(detection_from_json(text, "r.json"), Catch::StartsWith("r.json: ") && Catch::Contains(message));
  }
}
