// JSON of the detection protocol: the nuScenes results format (and a ground
// truth file of the same shape) read as hostile input, and the report that
// is also the accumulator's saved state, so shards merge exactly.
//
// Results (nuScenes' submission format): {"meta": {...}, "results":
// {sample_token: [box, ...], ...}}. A box: "translation" [x, y, z],
// "size" [w, l, h], "rotation" [w, x, y, z] (a quaternion; or "yaw", radians),
// "velocity" [vx, vy] (optional; null = unknown), "detection_name",
// "detection_score" (optional, -1 as in the devkit), "attribute_name"
// (optional, "" = none), "num_pts" (optional integer, -1; 0 drops a
// ground-truth box). "sample_token" and "ego_translation" in a box are
// ignored (the devkit files a box under its sample and recomputes the ego
// distance), as are unknown members and "meta". Ground truth: the same shape,
// plus an optional "samples": {sample_token: {"scene": fine scene id 1..13
// or name, "ego_translation": [x, y, z]}} (no scene, ego at the origin when
// absent). Sample order is the file's order.
//
// Errors (std::runtime_error "<source>: <problem>", naming the sample token
// and box): malformed JSON (io's grammar: NaN and Infinity are not JSON,
// write unknown velocities as null), invalid UTF-8, a file larger than
// max_detection_file_bytes, a missing or mistyped member, an array of the
// wrong length, an unknown detection_name or attribute_name, a repeated
// sample token, a zero quaternion, both or neither of rotation and yaw,
// "samples" naming a sample without ground truth, a scene that is not one.
// Numeric checks (finite centres, positive extents, ...) are the
// accumulator's (detection_accumulator::add).
//
// Report (format "sphereocc-detection-metrics", version 1): "config"; the
// figures "overall", "scene_categories", "scenes" (fractions; null = NaN);
// "state": "orders", "frames" per scene slot (0 = none, 1..13), and per class
// "gt" per scene slot and "records", one [score, order, index, scene,
// matched, ATE, ASE, AOE, AVE, AAE] per prediction. Reading keeps the
// configuration and the state and recomputes the figures, so N shard reports
// read, merged and written equal the report of one pass, byte for byte.
#pragma once

#include <charconv>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <vector>

#include "sphereocc/detail/json.hpp"
#include "sphereocc/detail/json_reader.hpp"
#include "sphereocc/metrics/detection_accumulator.hpp"
#include "sphereocc/metrics/serialize.hpp"

namespace sphereocc {

inline constexpr std::string_view detection_json_format = "sphereocc-detection-metrics";
// Results, ground truth and reports larger than this are refused before
// reading (nuScenes val with 500 boxes per sample, at about 400 bytes a
// box, is about 1.2 GB).
inline constexpr std::uintmax_t max_detection_file_bytes = std::uintmax_t{4} << 30;

// The boxes of a results or ground-truth file, per sample in file order.
struct detection_file {
  std::vector<std::string> tokens;
  std::vector<std::vector<detection_box>> boxes;
  std::vector<std::optional<int>> scenes;              // ground truth only
  std::vector<std::array<double, 3>> ego_translation;  // ground truth only
  std::unordered_map<std::string, std::size_t> index;  // token → position
};

namespace detail {

using sphereocc::detail::json_reader;

// Returns: the number that comes next as a double; null is NaN.
inline double read_json_real(json_reader& r, std::string_view text, int depth) {
  if (r.read_null()) return std::numeric_limits<double>::quiet_NaN();
  const char c = r.peek();
  if (c != '-' && (c < '0' || c > '9')) r.fail("expected a number");
  const std::size_t start = r.offset();
  r.skip_value(depth);
  double v = 0;
  const auto res = std::from_chars(text.data() + start, text.data() + r.offset(), v);
  if (res.ec != std::errc() || res.ptr != text.data() + r.offset()) r.fail("number out of range");
  return v;
}

// Returns: the integer that comes next (no fraction or exponent).
inline std::int64_t read_json_int(json_reader& r, std::string_view text, int depth) {
  const char c = r.peek();
  if (c != '-' && (c < '0' || c > '9')) r.fail("expected an integer");
  const std::size_t start = r.offset();
  r.skip_value(depth);
  std::int64_t v = 0;
  const auto res = std::from_chars(text.data() + start, text.data() + r.offset(), v);
  if (res.ec != std::errc() || res.ptr != text.data() + r.offset()) r.fail("expected an integer in int64 range");
  return v;
}

template <std::size_t N>
std::array<double, N> read_json_reals(json_reader& r, std::string_view text, int depth, const char* what) {
  std::array<double, N> out{};
  std::size_t n = 0;
  r.read_array(depth, [&] {
    if (n == N) r.fail(std::string(what) + " needs " + std::to_string(N) + " numbers");
    out[n++] = read_json_real(r, text, depth + 1);
  });
  if (n != N) r.fail(std::string(what) + " needs " + std::to_string(N) + " numbers");
  return out;
}

inline detection_box read_detection_box(json_reader& r, std::string_view text, int depth, const detection_config& cfg) {
  detection_box b;
  bool translation = false, size = false, name = false;
  std::optional<std::array<double, 4>> rotation;
  std::optional<double> yaw;
  r.read_object(depth, [&](const std::string& key) {
    if (key == "translation") b.translation = read_json_reals<3>(r, text, depth + 1, "translation"), translation = true;
    else if (key == "size") b.size = read_json_reals<3>(r, text, depth + 1, "size"), size = true;
    else if (key == "rotation") rotation = read_json_reals<4>(r, text, depth + 1, "rotation");
    else if (key == "yaw") yaw = read_json_real(r, text, depth + 1);
    else if (key == "velocity") b.velocity = read_json_reals<2>(r, text, depth + 1, "velocity");
    else if (key == "detection_score") b.score = read_json_real(r, text, depth + 1);
    else if (key == "num_pts") b.num_pts = read_json_int(r, text, depth + 1);
    else if (key == "detection_name") {
      const std::string n = r.read_string();
      b.label = cfg.class_index(n);
      if (b.label < 0) r.fail("unknown detection_name '" + n + "' (class set " + cfg.name + ")");
      name = true;
    } else if (key == "attribute_name") {
      const std::string n = r.read_string();
      b.attribute = n.empty() ? -1 : cfg.attribute_index(n);
      if (!n.empty() && b.attribute < 0) r.fail("unknown attribute_name '" + n + "' (class set " + cfg.name + ")");
    } else {
      r.skip_value(depth + 1);
    }
  });
  if (!translation || !size || !name) r.fail("a box needs translation, size and detection_name");
  if (rotation.has_value() == yaw.has_value()) r.fail("a box needs one of rotation and yaw");
  if (rotation) {
    const auto& q = *rotation;
    if (q[0] == 0 && q[1] == 0 && q[2] == 0 && q[3] == 0) r.fail("rotation is the zero quaternion");
    b.yaw = quaternion_yaw(q);
  } else {
    b.yaw = *yaw;
  }
  return b;
}

struct sample_info {
  std::optional<int> scene;
  std::array<double, 3> ego{};
};

inline sample_info read_sample_info(json_reader& r, std::string_view text, int depth) {
  sample_info s;
  r.read_object(depth, [&](const std::string& key) {
    if (key == "scene") {
      if (r.peek() == '"') {
        const std::string n = r.read_string();
        s.scene = scene_by_name(n);
        if (!s.scene) r.fail("'" + n + "' is not a fine scene name");
      } else {
        const std::int64_t id = read_json_int(r, text, depth + 1);
        if (id < 1 || id > num_scenes) r.fail("scene " + std::to_string(id) + " is not 1..13");
        s.scene = static_cast<int>(id);
      }
    } else if (key == "ego_translation") {
      s.ego = read_json_reals<3>(r, text, depth + 1, "ego_translation");
    } else {
      r.skip_value(depth + 1);
    }
  });
  return s;
}

// Returns: parse(), with the JSON reader's errors rethrown as std::runtime_error
// "offset N: problem" and every error prefixed by "<source>: ".
template <class F>
auto with_json_source(const std::string& source, F&& parse) {
  return with_source(source, [&] {
    try {
      return parse();
    } catch (const sphereocc::detail::json_error& e) {
      throw std::runtime_error(e.what());  // "offset N: problem"
    }
  });
}

}  // namespace detail

// Returns: the boxes of a results file (ground_truth false) or a ground-truth
// file (with "samples"); source names the text in errors.
// Throws std::runtime_error "<source>: <problem>" (the header's list).
inline detection_file read_detection_file(std::string_view text, const std::string& source, const detection_config& cfg,
                                          bool ground_truth) {
  using namespace detail;
  return with_json_source(source, [&] {
    if (const auto bad = sphereocc::detail::find_invalid_utf8(text))
      throw std::runtime_error("invalid UTF-8 at offset " + std::to_string(*bad));
    json_reader r(text);
    detection_file f;
    bool results = false;
    std::map<std::string, sample_info> samples;
    r.read_object(0, [&](const std::string& key) {
      if (key == "results") {
        if (results) r.fail("two results members");
        results = true;
        r.read_object(1, [&](const std::string& token) {
          if (!f.index.emplace(token, f.tokens.size()).second) r.fail("sample " + token + " appears twice");
          f.tokens.push_back(token);
          auto& boxes = f.boxes.emplace_back();
          try {
            r.read_array(2, [&] { boxes.push_back(read_detection_box(r, text, 3, cfg)); });
          } catch (const sphereocc::detail::json_error& e) {
            const std::string problem =
                "sample " + token + ", box " + std::to_string(boxes.size()) + ": " + e.problem();
            if (e.offset()) throw sphereocc::detail::json_error(problem, *e.offset());
            throw sphereocc::detail::json_error(problem);
          }
        });
      } else if (key == "samples" && ground_truth) {
        r.read_object(1, [&](const std::string& token) {
          if (!samples.emplace(token, read_sample_info(r, text, 2)).second)
            r.fail("sample " + token + " appears twice");
        });
      } else {
        r.skip_value(1);
      }
    });
    r.expect_end();
    if (!results) throw std::runtime_error("no \"results\" member");
    if (ground_truth) {
      f.scenes.resize(f.tokens.size());
      f.ego_translation.resize(f.tokens.size());
      for (const auto& [token, info] : samples) {
        const auto it = f.index.find(token);
        if (it == f.index.end()) throw std::runtime_error("\"samples\" names " + token + ", which has no ground truth");
        f.scenes[it->second] = info.scene;
        f.ego_translation[it->second] = info.ego;
      }
    }
    return f;
  });
}

// Adds the samples [first, last) of the results file, in its order (each
// sample's order is its position there), with their ground truth.
// Throws std::runtime_error naming the files when they do not hold the same
// samples (the devkit's requirement), or naming the file and sample token
// when a sample is invalid (detection_accumulator::add); the samples before
// it stay added. Throws std::invalid_argument when gt was not read as ground truth.
inline void add_samples(detection_accumulator& acc, const detection_file& gt, const std::string& gt_source,
                        const detection_file& results, const std::string& results_source, std::size_t first,
                        std::size_t last) {
  if (gt.scenes.size() != gt.tokens.size()) throw std::invalid_argument(gt_source + ": not read as ground truth");
  std::size_t missing = 0;
  for (const auto& token : gt.tokens) missing += !results.index.count(token);
  if (missing > 0 || gt.tokens.size() != results.tokens.size())
    throw std::runtime_error(results_source + ": the samples differ from those of " + gt_source + " (" +
                             std::to_string(results.tokens.size()) + " results, " + std::to_string(gt.tokens.size()) +
                             " ground truth, " + std::to_string(missing) + " of which without results)");
  for (std::size_t i = first; i < last && i < results.tokens.size(); ++i) {
    const std::size_t g = gt.index.at(results.tokens[i]);
    try {
      acc.add({gt.boxes[g], results.boxes[i], static_cast<std::int64_t>(i), gt.scenes[g], gt.ego_translation[g]});
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(results_source + " / " + gt_source + ": sample " + results.tokens[i] + ": " + e.what());
    }
  }
}

namespace detail {

inline json_value config_to_json(const detection_config& c) {
  json_array classes, attributes, ths;
  for (const auto& k : c.classes)
    classes.push_back(json_object{{"name", k.name},
                                  {"range", k.range},
                                  {"orientation_period", k.orientation_period},
                                  {"has_orientation", k.has_orientation},
                                  {"has_velocity", k.has_velocity},
                                  {"has_attribute", k.has_attribute}});
  for (const auto& a : c.attribute_names) attributes.emplace_back(a);
  for (const double t : c.dist_ths) ths.emplace_back(t);
  return json_object{{"name", c.name},
                     {"classes", std::move(classes)},
                     {"attribute_names", std::move(attributes)},
                     {"dist_ths", std::move(ths)},
                     {"dist_th_tp", c.dist_th_tp},
                     {"min_recall", c.min_recall},
                     {"min_precision", c.min_precision},
                     {"max_boxes_per_sample", c.max_boxes_per_sample},
                     {"mean_ap_weight", c.mean_ap_weight}};
}

inline bool json_bool(const json_value& v) { return v.as<bool>("true or false"); }

inline detection_config config_from_json(const json_value& v) {
  detection_config c;
  c.name = v.at("name").string();
  c.classes.clear();
  for (const auto& k : v.at("classes").array())
    c.classes.push_back({k.at("name").string(), k.at("range").real(), k.at("orientation_period").real(),
                         json_bool(k.at("has_orientation")), json_bool(k.at("has_velocity")),
                         json_bool(k.at("has_attribute"))});
  c.attribute_names.clear();
  for (const auto& a : v.at("attribute_names").array()) c.attribute_names.push_back(a.string());
  c.dist_ths.clear();
  for (const auto& t : v.at("dist_ths").array()) c.dist_ths.push_back(t.real());
  c.dist_th_tp = v.at("dist_th_tp").real();
  c.min_recall = v.at("min_recall").real();
  c.min_precision = v.at("min_precision").real();
  c.max_boxes_per_sample = v.at("max_boxes_per_sample").integer<int>();
  c.mean_ap_weight = v.at("mean_ap_weight").real();
  validate(c);
  return c;
}

inline json_value errors_to_json(const std::array<double, num_tp_errors>& e) {
  json_object o;
  for (int k = 0; k < num_tp_errors; ++k) o.emplace_back(std::string(tp_error_names[k]), e[k]);
  return o;
}

inline std::string threshold_name(double t) {
  char buffer[32];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, t);
  return std::string(buffer, r.ptr);
}

inline json_value figures_to_json(const detection_figures& f, const detection_config& c) {
  json_object classes;
  for (std::size_t k = 0; k < f.classes.size(); ++k) {
    json_object ap;
    for (std::size_t t = 0; t < c.dist_ths.size(); ++t)
      ap.emplace_back(threshold_name(c.dist_ths[t]), f.classes[k].ap[t]);
    classes.emplace_back(c.classes[k].name,
                         json_object{{"ap", std::move(ap)}, {"tp_errors", errors_to_json(f.classes[k].tp_errors)}});
  }
  return json_object{{"frames", f.frames},
                     {"mean_ap", f.mean_ap},
                     {"nds", f.nds},
                     {"tp_errors", errors_to_json(f.tp_errors)},
                     {"tp_scores", errors_to_json(f.tp_scores)},
                     {"classes", std::move(classes)}};
}

inline void append_number(std::string& out, double x) {
  if (!std::isfinite(x)) {
    out += "null";
    return;
  }
  char buffer[32];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, x);
  out.append(buffer, r.ptr);
}

inline void append_slots(std::string& out, const std::array<std::int64_t, detection_scene_slots>& a) {
  out += '[';
  for (std::size_t s = 0; s < a.size(); ++s) out += (s ? ", " : "") + std::to_string(a[s]);
  out += ']';
}

inline std::array<std::int64_t, detection_scene_slots> read_slots(json_reader& r, std::string_view text, int depth) {
  std::array<std::int64_t, detection_scene_slots> out{};
  std::size_t n = 0;
  r.read_array(depth, [&] {
    if (n == out.size()) r.fail("expected 14 counts per scene slot");
    out[n++] = read_json_int(r, text, depth + 1);
  });
  if (n != out.size()) r.fail("expected 14 counts per scene slot");
  return out;
}

inline detection_record read_record(json_reader& r, std::string_view text, int depth) {
  detection_record rec{};
  int n = 0;
  r.read_array(depth, [&] {
    switch (n) {
      case 0: rec.score = read_json_real(r, text, depth + 1); break;
      case 1: rec.order = read_json_int(r, text, depth + 1); break;
      case 2: {
        const std::int64_t i = read_json_int(r, text, depth + 1);
        if (i < 0 || i > INT32_MAX) r.fail("record index out of range");
        rec.index = static_cast<std::int32_t>(i);
        break;
      }
      case 3:
      case 4: {
        const std::int64_t v = read_json_int(r, text, depth + 1);
        if (v < 0 || v > 255) r.fail("record scene or matched out of range");
        (n == 3 ? rec.scene : rec.matched) = static_cast<std::uint8_t>(v);
        break;
      }
      default:
        if (n >= 5 + num_tp_errors) r.fail("a record has 10 members");
        rec.errors[static_cast<std::size_t>(n - 5)] = read_json_real(r, text, depth + 1);
    }
    ++n;
  });
  if (n != 5 + num_tp_errors) r.fail("a record has 10 members");
  return rec;
}

}  // namespace detail

// Returns: the report of the accumulator (layout in the header).
inline std::string to_json(const detection_accumulator& a) {
  using namespace detail;
  const detection_report rep = a.evaluate();
  const detection_config& c = a.config();
  json_array categories, scenes_json;
  for (std::size_t k = 0; k < rep.categories.size(); ++k)
    categories.push_back(json_object{
        {"id", k + 1}, {"name", rep.categories[k].name}, {"figures", figures_to_json(rep.categories[k].figures, c)}});
  for (std::size_t k = 0; k < rep.scenes.size(); ++k)
    scenes_json.push_back(json_object{
        {"id", k + 1}, {"name", rep.scenes[k].name}, {"figures", figures_to_json(rep.scenes[k].figures, c)}});
  const json_object doc{{"format", std::string(detection_json_format)},
                        {"version", 1},
                        {"config", config_to_json(c)},
                        {"overall", figures_to_json(rep.overall, c)},
                        {"scene_categories", std::move(categories)},
                        {"scenes", std::move(scenes_json)}};
  std::string out;
  write_json(doc, out);
  out.pop_back();  // the closing brace; the state follows
  const detection_counts& s = a.counts();
  out += ",\n  \"state\": {\n    \"orders\": [";
  for (std::size_t i = 0; i < s.orders.size(); ++i) out += (i ? ", " : "") + std::to_string(s.orders[i]);
  out += "],\n    \"frames\": ";
  append_slots(out, s.frames);
  out += ",\n    \"classes\": [";
  for (std::size_t k = 0; k < s.classes.size(); ++k) {
    out += k ? ",\n      {\"gt\": " : "\n      {\"gt\": ";
    append_slots(out, s.classes[k].gt);
    out += ", \"records\": [";
    for (std::size_t i = 0; i < s.classes[k].records.size(); ++i) {
      const detection_record& r = s.classes[k].records[i];
      out += i ? ",\n        [" : "\n        [";
      append_number(out, r.score);
      out += ", " + std::to_string(r.order) + ", " + std::to_string(r.index) + ", " + std::to_string(r.scene) + ", " +
             std::to_string(r.matched);
      for (const double e : r.errors) {
        out += ", ";
        append_number(out, e);
      }
      out += ']';
    }
    out += "]}";
  }
  out += "\n    ]\n  }\n}\n";
  return out;
}

// Returns: the accumulator saved in a report; source names the text in errors.
// Throws std::runtime_error "<source>: <problem>" for malformed JSON,
// another format or version, an invalid configuration, or a state that does
// not fit it (detection_accumulator's restoring constructor).
inline detection_accumulator detection_from_json(std::string_view text, const std::string& source) {
  using namespace detail;
  return with_json_source(source, [&] {
    json_reader r(text);
    std::optional<std::string> format;
    std::optional<std::int64_t> version;
    std::optional<detection_config> config;
    std::optional<detection_counts> counts;
    r.read_object(0, [&](const std::string& key) {
      if (key == "format") format = r.read_string();
      else if (key == "version") version = read_json_int(r, text, 1);
      else if (key == "config") config = config_from_json(json_detail::read_value(r, text, 1));
      else if (key == "state") {
        detection_counts c;
        r.read_object(1, [&](const std::string& member) {
          if (member == "orders") r.read_array(2, [&] { c.orders.push_back(read_json_int(r, text, 3)); });
          else if (member == "frames") c.frames = read_slots(r, text, 2);
          else if (member == "classes")
            r.read_array(2, [&] {
              auto& k = c.classes.emplace_back();
              r.read_object(3, [&](const std::string& m) {
                if (m == "gt") k.gt = read_slots(r, text, 4);
                else if (m == "records") r.read_array(4, [&] { k.records.push_back(read_record(r, text, 5)); });
                else r.skip_value(4);
              });
            });
          else r.skip_value(2);
        });
        counts = std::move(c);
      } else {
        r.skip_value(1);
      }
    });
    r.expect_end();
    if (format != detection_json_format)
      throw std::runtime_error("format is not " + std::string(detection_json_format));
    if (version != 1) throw std::runtime_error("unsupported version");
    if (!config || !counts) throw std::runtime_error("a report needs config and state");
    return detection_accumulator(std::move(*config), std::move(*counts));
  });
}

// Returns: the accumulator saved in a report file (detection_from_json).
inline detection_accumulator load_detection_json(const std::string& path) {
  return detection_from_json(read_metrics_file(path, max_detection_file_bytes), path);
}

// Returns: the text report: per class AP at each threshold and the TP
// errors, mAP, the mean TP errors and NDS, then every scene category and
// scene with samples (frames, mAP, NDS). NaN prints as "-".
inline std::string report_text(const detection_accumulator& a, const std::string& title) {
  const detection_report rep = a.evaluate();
  const detection_config& c = a.config();
  std::string out;
  // Appends a space and x in 7 characters.
  auto number = [&out](double x) {
    char b[32];
    if (std::isnan(x)) std::snprintf(b, sizeof b, " %7s", "-  ");
    else std::snprintf(b, sizeof b, " %7.4f", x);
    out += b;
  };
  out = title + ": detection protocol (" + c.name + " classes), " + std::to_string(a.frames()) + " frames\n\n";
  out += "class                   ";
  char line[128];
  for (const double t : c.dist_ths) {
    std::snprintf(line, sizeof line, " %7s", ("AP@" + detail::threshold_name(t)).c_str());
    out += line;
  }
  out += "     ATE     ASE     AOE     AVE     AAE\n";
  for (std::size_t k = 0; k < c.classes.size(); ++k) {
    std::snprintf(line, sizeof line, "%-24s", c.classes[k].name.c_str());
    out += line;
    for (const double ap : rep.overall.classes[k].ap) number(ap);
    for (const double e : rep.overall.classes[k].tp_errors) number(e);
    out += '\n';
  }
  constexpr const char* means[num_tp_errors] = {"mATE", "mASE", "mAOE", "mAVE", "mAAE"};
  out += "\nmAP ";
  number(rep.overall.mean_ap);
  out += "\nNDS ";
  number(rep.overall.nds);
  out += '\n';
  for (int e = 0; e < num_tp_errors; ++e) {
    out += means[e];
    number(rep.overall.tp_errors[e]);
    out += '\n';
  }
  auto section = [&](const char* heading, const std::vector<named_detection_figures>& entries) {
    bool any = false;
    for (const auto& e : entries) {
      if (e.figures.frames == 0) continue;
      if (!any) {
        std::snprintf(line, sizeof line, "\n%-46s %7s %7s %7s\n", heading, "frames", "mAP", "NDS");
        out += line;
        any = true;
      }
      std::snprintf(line, sizeof line, "%-46s %7lld", e.name.c_str(), static_cast<long long>(e.figures.frames));
      out += line;
      number(e.figures.mean_ap);
      number(e.figures.nds);
      out += '\n';
    }
  };
  section("scene (major)", rep.categories);
  section("scene (fine)", rep.scenes);
  return out;
}

}  // namespace sphereocc
