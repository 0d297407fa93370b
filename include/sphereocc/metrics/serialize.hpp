// JSON form of the metrics: a complete report that is also the accumulator's
// saved state, so shards of an evaluation merge exactly.
//
// BEV mapping (format "sphereocc-bev-metrics", version 1): "class_names",
// "extents" [X, Y], "frames", "miou", "iou" (percent) and "counts", one
// [TP, FP, FN] per class.
//
// Occupancy:
// Layout (format "sphereocc-occupancy-metrics", version 1): the protocol,
// grid and partition options; "frames"; the figures in percent ("miou",
// "geo_iou", "iou": one per class of the mean, index 0 = class 1 for
// surroundocc and class 0 for occ3d; null for NaN); "confusion", the counts
// [gt][pred] with index num_labels for 255; then "azimuth", "vertical", "fov",
// "scenes" and "scene_categories", lists of entries with "name", "frames",
// the figures and "confusion".
// Reading keeps the configuration and the counts and recomputes everything
// else (figures, scene categories), so the text of a report depends on its
// counts alone: N shard reports read, merged and written equal the report of
// one pass over all frames, byte for byte.
// The reader treats the file as hostile: sizes, types and ranges are checked,
// the partitions must be consistent with the overall counts (sectors add up
// to it, every other partition is within it), and every problem throws
// std::runtime_error naming the file.
#pragma once

#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sphereocc/detail/json.hpp"
#include "sphereocc/detail/json_reader.hpp"
#include "sphereocc/metrics/bev_accumulator.hpp"
#include "sphereocc/metrics/occupancy_accumulator.hpp"

namespace sphereocc {

inline constexpr std::string_view occupancy_json_format = "sphereocc-occupancy-metrics";
inline constexpr std::string_view bev_json_format = "sphereocc-bev-metrics";
// Files larger than this are refused before reading.
// A report of 40 matrices of 19 × 19 counts (occ3d with every partition) is
// about 120 KB; the cap bounds the memory a hostile file can make us use.
inline constexpr std::uintmax_t max_metrics_file_bytes = std::uintmax_t{4} << 20;

namespace detail {
inline json_value percent(double fraction) { return json_value(100 * fraction); }

inline json_value matrix_to_json(const confusion_matrix& m) {
  json_array rows;
  for (int g = 0; g < m.side(); ++g) {
    json_array row;
    for (int p = 0; p < m.side(); ++p) row.emplace_back(m(g, p));
    rows.emplace_back(std::move(row));
  }
  return rows;
}

inline confusion_matrix matrix_from_json(const json_value& v, int num_labels) {
  confusion_matrix m(num_labels);
  const auto& rows = v.array();
  if (rows.size() != static_cast<std::size_t>(m.side()))
    throw json_error("confusion matrix has " + std::to_string(rows.size()) + " rows, expected " +
                     std::to_string(m.side()));
  for (int g = 0; g < m.side(); ++g) {
    const auto& row = rows[static_cast<std::size_t>(g)].array();
    if (row.size() != static_cast<std::size_t>(m.side()))
      throw json_error("confusion matrix row " + std::to_string(g) + " has " + std::to_string(row.size()) +
                       " counts, expected " + std::to_string(m.side()));
    for (int p = 0; p < m.side(); ++p) m(g, p) = row[static_cast<std::size_t>(p)].integer<std::uint64_t>();
  }
  return m;
}

inline json_object figures_to_json(const confusion_matrix& m, const protocol_spec& p) {
  const iou_figures f = evaluate_iou(m, p);
  json_array iou;
  for (const double x : f.iou) iou.push_back(percent(x));
  return {{"miou", percent(f.miou)}, {"geo_iou", percent(f.geo_iou)}, {"iou", std::move(iou)}};
}

inline json_value entry_to_json(const named_matrix& e, const protocol_spec& p, json_object head) {
  head.emplace_back("name", e.name);
  head.emplace_back("frames", e.frames);
  for (auto& kv : figures_to_json(e.confusion, p)) head.push_back(std::move(kv));
  head.emplace_back("confusion", matrix_to_json(e.confusion));
  return head;
}

inline json_value entries_to_json(const std::vector<named_matrix>& entries, const protocol_spec& p) {
  json_array out;
  for (const auto& e : entries) out.push_back(entry_to_json(e, p, {}));
  return out;
}

inline std::vector<named_matrix> entries_from_json(const json_value& v, int num_labels) {
  std::vector<named_matrix> out;
  for (const auto& e : v.array())
    out.push_back({e.at("name").string(), e.at("frames").integer<std::int64_t>(0),
                   matrix_from_json(e.at("confusion"), num_labels)});
  return out;
}

inline json_value doubles_to_json(const std::array<double, 3>& a) { return json_array{a[0], a[1], a[2]}; }

inline std::array<double, 3> doubles_from_json(const json_value& v) {
  const auto& a = v.array();
  if (a.size() != 3) throw json_error("expected 3 numbers");
  return {a[0].real(), a[1].real(), a[2].real()};
}

// Returns: whether every count of a is at most the one of b.
inline bool within(const confusion_matrix& a, const confusion_matrix& b) {
  for (std::size_t i = 0; i < a.counts().size(); ++i)
    if (a.counts()[i] > b.counts()[i]) return false;
  return true;
}

// Returns: parse(), with any error rethrown as std::runtime_error "<source>: <problem>".
template <class F>
auto with_source(const std::string& source, F&& parse) {
  try {
    return parse();
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(source + ": " + e.what());
  } catch (const std::logic_error& e) {
    throw std::runtime_error(source + ": " + e.what());
  }
}

// Throws json_error unless the document has this format and version 1.
inline void check_format(const json_value& doc, std::string_view format) {
  if (doc.at("format").string() != format) throw json_error("format is not " + std::string(format));
  if (doc.at("version").integer<int>() != 1) throw json_error("unsupported version");
}

inline std::vector<std::string> strings_from_json(const json_value& v) {
  std::vector<std::string> out;
  for (const auto& s : v.array()) out.push_back(s.string());
  return out;
}

// Throws json_error when partitions contradict the overall counts.
inline void check_consistent(const occupancy_counts& c) {
  confusion_matrix sectors(c.overall.num_labels());
  for (const auto& s : c.azimuth) sectors += s.confusion;
  if (!(sectors == c.overall)) throw json_error("the azimuth sectors do not add up to the overall counts");
  for (const auto* part : {&c.azimuth, &c.vertical, &c.fov})
    for (const auto& e : *part)
      if (e.frames != c.frames) throw json_error("partition " + e.name + " has another number of frames");
  // Layer groups are disjoint voxel sets, scenes disjoint frame sets.
  auto sum_within = [&](const std::vector<named_matrix>& part, const char* what) {
    confusion_matrix sum(c.overall.num_labels());
    for (const auto& e : part) sum += e.confusion;
    if (!within(sum, c.overall)) throw json_error(std::string("the ") + what + " exceed the overall counts");
  };
  sum_within(c.vertical, "layer groups");
  sum_within(c.scenes, "scenes");
  std::int64_t scene_frames = 0;
  for (const auto& e : c.scenes) scene_frames += e.frames;
  if (scene_frames > c.frames) throw json_error("the scenes have more frames than the whole");
  for (const auto& e : c.fov)
    if (!within(e.confusion, c.overall)) throw json_error("FoV region " + e.name + " exceeds the overall counts");
}
// The protocol of a report ("protocol", "num_labels", "class_names"), checked for consistency.
inline protocol_spec protocol_from_json(const json_value& doc) {
  const int num_labels = doc.at("num_labels").integer<int>(1, 255);
  protocol_spec p = protocol_by_name(doc.at("protocol").string(), num_labels - 1);
  if (p.num_labels != num_labels) throw json_error("num_labels does not fit the protocol");
  if (strings_from_json(doc.at("class_names")) != p.class_names)
    throw json_error("class_names differ from the protocol's");
  return p;
}

// The grid of a report: "extents" (3 positive integers), "min", "max".
inline voxel_grid<> grid_from_json(const json_value& g) {
  const auto& e = g.at("extents").array();
  if (e.size() != 3) throw json_error("grid extents must be 3 integers");
  return voxel_grid<>({e[0].integer<std::int64_t>(1), e[1].integer<std::int64_t>(1), e[2].integer<std::int64_t>(1)},
                      {doubles_from_json(g.at("min")), doubles_from_json(g.at("max"))});
}

}  // namespace detail

// Returns: the JSON report of the accumulator (layout in the header).
inline std::string to_json(const occupancy_accumulator& a) {
  using namespace detail;
  const protocol_spec& p = a.protocol();
  const partition_options& o = a.options();
  json_array names, groups, fovs;
  for (const auto& n : p.class_names) names.emplace_back(n);
  for (const auto& g : a.layer_groups()) groups.push_back(json_array{g.first, g.last});
  for (const auto& f : o.fovs)
    fovs.push_back(json_object{{"horizontal_deg", f.horizontal_deg}, {"vertical_deg", f.vertical_deg}});
  const auto& grid = a.grid();
  json_object doc{
      {"format", std::string(occupancy_json_format)},
      {"version", 1},
      {"protocol", std::string(name_of(p.kind))},
      {"num_labels", p.num_labels},
      {"class_names", std::move(names)},
      {"grid", json_object{{"extents", json_array{grid.extent(0), grid.extent(1), grid.extent(2)}},
                           {"min", doubles_to_json(grid.range().min)},
                           {"max", doubles_to_json(grid.range().max)}}},
      {"partitions", json_object{{"azimuth_origin", std::string(name_of(o.origin))},
                                 {"layer_groups", std::move(groups)},
                                 {"fovs", std::move(fovs)},
                                 {"camera", json_object{{"width", o.camera.width},
                                                        {"height", o.camera.height},
                                                        {"phi_min", o.camera.phi_min},
                                                        {"phi_max", o.camera.phi_max}}}}},
      {"frames", a.frames()},
  };
  for (auto& kv : figures_to_json(a.counts().overall, p)) doc.push_back(std::move(kv));
  doc.emplace_back("confusion", matrix_to_json(a.counts().overall));
  doc.emplace_back("azimuth", entries_to_json(a.counts().azimuth, p));
  doc.emplace_back("vertical", entries_to_json(a.counts().vertical, p));
  doc.emplace_back("fov", entries_to_json(a.counts().fov, p));
  json_array scenes_json, categories_json;
  for (std::size_t s = 0; s < a.counts().scenes.size(); ++s)
    scenes_json.push_back(entry_to_json(a.counts().scenes[s], p, {{"id", s + 1}}));
  const auto categories = a.scene_categories();
  for (std::size_t c = 0; c < categories.size(); ++c)
    categories_json.push_back(entry_to_json(categories[c], p, {{"id", c + 1}}));
  doc.emplace_back("scenes", std::move(scenes_json));
  doc.emplace_back("scene_categories", std::move(categories_json));
  return json_text(doc);
}

// Returns: the accumulator saved in a JSON report; source names the text in
// error messages (a file name).
// Throws std::runtime_error "<source>: <problem>" for malformed JSON, another
// format or version, an invalid configuration, counts of the wrong shape or
// inconsistent partitions.
inline occupancy_accumulator occupancy_from_json(std::string_view text, const std::string& source) {
  using namespace detail;
  return with_source(source, [&] {
    const json_value doc = parse_json(text);
    check_format(doc, occupancy_json_format);
    const protocol_spec p = protocol_from_json(doc);
    const int num_labels = p.num_labels;

    const voxel_grid<> grid = grid_from_json(doc.at("grid"));

    const auto& q = doc.at("partitions");
    partition_options o;
    const std::string& origin = q.at("azimuth_origin").string();
    const auto named = enum_from_name<azimuth_origin>(origin);
    if (!named) throw json_error("unknown azimuth_origin " + origin);
    o.origin = *named;
    o.layer_groups.emplace();
    for (const auto& lg : q.at("layer_groups").array()) {
      const auto& pair = lg.array();
      if (pair.size() != 2) throw json_error("a layer group must be [first, last]");
      o.layer_groups->push_back({pair[0].integer<std::int64_t>(), pair[1].integer<std::int64_t>()});
    }
    for (const auto& f : q.at("fovs").array())
      o.fovs.push_back({f.at("horizontal_deg").real(), f.at("vertical_deg").real()});
    const auto& cam = q.at("camera");
    o.camera = {cam.at("width").integer<std::int64_t>(1), cam.at("height").integer<std::int64_t>(1),
                cam.at("phi_min").real(), cam.at("phi_max").real()};

    occupancy_counts c{
        doc.at("frames").integer<std::int64_t>(0),        matrix_from_json(doc.at("confusion"), num_labels),
        entries_from_json(doc.at("azimuth"), num_labels), entries_from_json(doc.at("vertical"), num_labels),
        entries_from_json(doc.at("fov"), num_labels),     entries_from_json(doc.at("scenes"), num_labels)};
    check_consistent(c);
    return occupancy_accumulator(p, grid, std::move(o), std::move(c));
  });
}

// Returns: the JSON report of a BEV accumulator (layout in the header).
inline std::string to_json(const bev_accumulator& a) {
  using namespace detail;
  json_array names, iou, counts;
  for (const auto& n : a.class_names()) names.emplace_back(n);
  for (std::size_t c = 0; c < a.counts().size(); ++c) {
    iou.push_back(percent(a.iou(c)));
    counts.push_back(json_array{a.counts()[c].tp, a.counts()[c].fp, a.counts()[c].fn});
  }
  const json_object doc{{"format", std::string(bev_json_format)},
                        {"version", 1},
                        {"class_names", std::move(names)},
                        {"extents", json_array{a.extent_x(), a.extent_y()}},
                        {"frames", a.frames()},
                        {"miou", percent(a.miou())},
                        {"iou", std::move(iou)},
                        {"counts", std::move(counts)}};
  return json_text(doc);
}

// Returns: the BEV accumulator saved in a JSON report.
// Throws std::runtime_error "<source>: <problem>" as occupancy_from_json.
inline bev_accumulator bev_from_json(std::string_view text, const std::string& source) {
  using namespace detail;
  return with_source(source, [&] {
    const json_value doc = parse_json(text);
    check_format(doc, bev_json_format);
    const auto& e = doc.at("extents").array();
    if (e.size() != 2) throw json_error("extents must be 2 integers");
    std::vector<bev_class_counts> counts;
    for (const auto& c : doc.at("counts").array()) {
      const auto& k = c.array();
      if (k.size() != 3) throw json_error("class counts must be [TP, FP, FN]");
      counts.push_back({k[0].integer<std::uint64_t>(), k[1].integer<std::uint64_t>(), k[2].integer<std::uint64_t>()});
    }
    return bev_accumulator(strings_from_json(doc.at("class_names")), e[0].integer<std::int64_t>(1),
                           e[1].integer<std::int64_t>(1), doc.at("frames").integer<std::int64_t>(0), std::move(counts));
  });
}

// Returns: the contents of a metrics file.
// Throws std::runtime_error naming the file when it cannot be read or is
// larger than max_bytes.
inline std::string read_metrics_file(const std::string& path, std::uintmax_t max_bytes = max_metrics_file_bytes) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error(path + ": cannot open");
  const std::streamoff size = in.tellg();
  if (size < 0) throw std::runtime_error(path + ": cannot determine the size");
  if (static_cast<std::uintmax_t>(size) > max_bytes)
    throw std::runtime_error(path + ": " + std::to_string(size) + " bytes is more than the limit of " +
                             std::to_string(max_bytes));
  std::string text(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(text.data(), size)) throw std::runtime_error(path + ": read failed");
  return text;
}

// How much of a file report_format reads: every report this library writes
// has "format" as its first member.
inline constexpr std::size_t report_format_head_bytes = 4096;

// Returns: the "format" member of the report in `path` (occupancy_json_format,
// rayiou_json_format, detection_json_format, ...), for choosing its loader;
// read from the file's first report_format_head_bytes only. "" when the
// file cannot be opened, is empty, does not begin with a JSON object, or has
// no string "format" member within those bytes (the loader then reports the
// problem in full). Never throws on the file's contents.
inline std::string report_format(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(report_format_head_bytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  detail::json_reader r(head);
  std::string format;
  struct found {};
  try {
    r.read_object(0, [&](const std::string& key) {
      if (key != "format") return r.skip_value(1);
      format = r.read_string();
      throw found{};
    });
  } catch (const found&) {
  } catch (const detail::json_error&) {}
  return format;
}

// Returns: the accumulator saved in a metrics file (occupancy_from_json).
inline occupancy_accumulator load_occupancy_json(const std::string& path) {
  return occupancy_from_json(read_metrics_file(path), path);
}

// Returns: the BEV accumulator saved in a metrics file (bev_from_json).
inline bev_accumulator load_bev_json(const std::string& path) { return bev_from_json(read_metrics_file(path), path); }

}  // namespace sphereocc
