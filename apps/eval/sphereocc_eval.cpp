// sphereocc-eval: semantic occupancy metrics of a directory of predictions
// against ground truth, in the surroundocc or occ3d protocol, shardable.
//
//   sphereocc-eval --protocol surroundocc|occ3d --gt DIR --pred DIR [--json FILE] [--shard k/n]
//                  [--classes C] [--scenes FILE] [--fov H,V]... [--azimuth-origin heading|image_left]
//                  [--threads N] [--progress | --quiet]
//   sphereocc-eval --protocol detection --gt GT.json --pred RESULTS.json [--class-set nuscenes|taxonomy]
//                  [--json FILE] [--shard k/n]
//   sphereocc-eval --protocol rayiou --gt DIR --pred DIR --poses POSES.json [--labels occ3d|surroundocc]
//                  [--classes C] [--json FILE] [--shard k/n] [--threads N] [--progress | --quiet]
//   sphereocc-eval merge --json OUT SHARD.json...
//
// Frames are matched by key: a file's name up to its first '.', except that
// Occ3D's labels.npz takes the name of its directory (the sample token).
// Both directories are searched recursively. Ground truth: surroundocc,
// SurroundOcc's sparse (N, 4) .npy rows [x, y, z, label] (label 0 = ignore) or
// a dense volume; occ3d, labels.npz (semantics, evaluated inside mask_camera).
// Predictions: dense .npy volumes [X][Y][Z] (uint8, or int32/int64 with values
// 0..255), SurroundOcc sparse (N, 4) .npy rows (label 0 = empty), or for
// occ3d an .npz with a `semantics` member. The grid is 200 × 200 × 16 over
// the protocol's range (SurroundOcc's, Occ3D's). Every ground-truth frame
// needs a prediction; extra predictions are reported and skipped; no
// ground-truth frame at all is an error. --threads N (1..1024) evaluates up
// to N frames at once, fewer when their state (about 32 bytes per voxel
// each) would pass 16 GiB; the report does not depend on it.
// --shard k/n (1 ≤ k ≤ n) evaluates the k-th of n contiguous slices of the
// frames sorted by key; `merge` adds shard reports into one, identical to a
// single run over all frames. --scenes names each frame's fine scene: lines
// "<frame key or directory name> <scene id 1..13 or name>", '#' comments
// (metrics/scene_file.hpp); a frame takes the entry of its key, else of its
// nearest directory.
// Output: the paper-style table on stdout, the JSON report (metrics/
// serialize.hpp) in --json. A progress bar goes to stderr when it is a
// terminal (--progress forces it, --quiet silences it). Errors print one line
// naming the file and the problem and exit 1; usage errors exit 2.
// detection: nuScenes' detection protocol (metrics/detection_json.hpp) on a
// results file and a ground-truth file of the same shape; --shard k/n takes
// the k-th of n contiguous slices of the results file's samples.
// rayiou: SparseOcc's RayIoU (metrics/rayiou_accumulator.hpp) of the same
// directories, with occ3d labels on Occ3D's grid (default) or surroundocc
// labels on the 200 × 200 × 16 grid of docs/spec.md §3; each frame's ray
// origins come from the ego poses of its scene in POSES.json
// (io/ego_poses.hpp), which must have every ground-truth frame's key; masks
// are not used.
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <sphereocc/core/thread_pool.hpp>
#include <sphereocc/grid/sparse.hpp>
#include <sphereocc/io/file.hpp>
#include <sphereocc/io/npy.hpp>
#include <sphereocc/io/npz.hpp>
#include <sphereocc/io/occ3d.hpp>
#include <sphereocc/metrics/detection_json.hpp>
#include <sphereocc/metrics/rayiou_report.hpp>
#include <sphereocc/metrics/rayiou_serialize.hpp>
#include <sphereocc/metrics/report.hpp>
#include <sphereocc/metrics/scene_file.hpp>
#include <sphereocc/metrics/serialize.hpp>
#include <sphereocc/metrics/temporal_origins.hpp>

#include "../cli.hpp"

namespace {

using namespace sphereocc;
namespace fs = std::filesystem;

cli::tool eval_tool() {
  return {
      .name = "sphereocc-eval",
      .summary =
          "Semantic occupancy (surroundocc, occ3d), RayIoU (rayiou) or detection metrics of predictions "
          "against ground truth, shardable; `merge` adds shard reports into one.",
      .commands = {
          {.options =
               {cli::choice("--protocol", "the metrics", {"surroundocc", "occ3d", "detection", "rayiou"}).required(),
                cli::text("--gt", "DIR", "the ground truth (a file for detection)").required(),
                cli::text("--pred", "DIR", "the predictions (a results file for detection)").required(),
                cli::text("--json", "FILE", "where the JSON report goes"),
                cli::shard_option("the frames sorted by key (of the results file's samples for detection)"),
                cli::whole("--classes", "C", "surroundocc labels: classes 1..C", 1, 253,
                           std::to_string(num_unified_classes)),
                cli::text("--scenes", "FILE", "each frame's fine scene: lines '<key or directory> <scene>'"),
                cli::list("--fov", "H,V", "a reduced field of view partition, in degrees"),
                cli::choice<azimuth_origin>("--azimuth-origin", "where azimuth sector 0 starts",
                                            azimuth_origin::heading),
                cli::choice("--class-set", "detection: the classes", {"nuscenes", "taxonomy"}, "nuscenes"),
                cli::text("--poses", "POSES.json", "rayiou: the ego poses of every scene (required there)"),
                cli::choice<protocol>("--labels", "rayiou: the labels and grid", protocol::occ3d),
                cli::threads_option(), cli::flag("--progress", "draw the progress bar (default on a terminal)"),
                cli::flag("--quiet", "no progress bar")},
           .notes = "Frames are matched by key: a file's name up to its first '.', or for Occ3D's labels.npz "
                    "the name of its directory. Both directories are searched recursively."},
          {.name = "merge",
           .summary = "Adds shard reports of one evaluation into the report of a single run.",
           .options = {cli::text("--json", "OUT", "where the merged report goes").required()},
           .positional = "SHARD.json",
           .positional_what = "shard report"}}};
}

struct options {
  std::string protocol, gt, pred, json, scenes, class_set, poses, labels;
  cli::shard_spec shard;
  int classes = num_unified_classes;
  std::vector<reduced_fov> fovs;
  azimuth_origin origin = azimuth_origin::heading;
  std::size_t threads = 1;
  bool progress = false;
};

options options_of(const cli::arguments& a) {
  options o;
  o.protocol = a.text("--protocol");
  o.gt = a.text("--gt");
  o.pred = a.text("--pred");
  o.json = a.text("--json");
  o.scenes = a.text("--scenes");
  o.class_set = a.text("--class-set");
  o.poses = a.text("--poses");
  o.labels = a.text("--labels");
  o.shard = cli::shard_of(a);
  o.classes = static_cast<int>(a.whole("--classes"));
  for (const std::string& fov : a.all("--fov")) {
    const auto hv = cli::parse_pair(fov);
    if (!hv) a.fail("--fov needs H,V in degrees, got '" + fov + "'");
    o.fovs.push_back({(*hv)[0], (*hv)[1]});
  }
  o.origin = a.choice<azimuth_origin>("--azimuth-origin");
  o.threads = cli::threads_of(a);
  if (a.has("--progress") && a.has("--quiet")) a.fail("--progress and --quiet exclude each other");
  o.progress = a.has("--progress") || (!a.has("--quiet") && isatty(STDERR_FILENO) != 0);
  if (o.protocol == "rayiou" && o.poses.empty()) a.fail("--protocol rayiou needs --poses");
  return o;
}

// A frame's key: the file name up to its first '.'; labels.npz (Occ3D) takes
// its directory's name.
std::string key_of(const fs::path& p) {
  const std::string name = p.filename().string();
  if (name == "labels.npz") return p.parent_path().filename().string();
  return name.substr(0, name.find('.'));
}

enum class role { surroundocc_gt, occ3d_gt, prediction };

// Returns: key → file for every file of the role under dir: .npy, labels.npz,
// or .npy and .npz.
// Throws std::runtime_error when dir is no directory or two files share a key.
std::map<std::string, fs::path> frames_in(const std::string& dir, role r) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir + ": not a directory");
  std::map<std::string, fs::path> out;
  for (const auto& entry : fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied)) {
    if (!entry.is_regular_file()) continue;
    const fs::path& p = entry.path();
    const bool wanted = r == role::occ3d_gt     ? p.filename() == "labels.npz"
                        : r == role::prediction ? p.extension() == ".npy" || p.extension() == ".npz"
                                                : p.extension() == ".npy";
    if (!wanted) continue;
    const auto [at, inserted] = out.emplace(key_of(p), p);
    if (!inserted)
      throw std::runtime_error(p.string() + ": frame key '" + at->first + "' is also the key of " +
                               at->second.string());
  }
  return out;
}

// Returns: the labels of a dense volume of the grid's shape, or of sparse
// (N, 4) rows.
std::vector<std::uint8_t> labels_of(const io::npy_array& a, const voxel_grid<>& grid, bool zero_is_ignore) {
  const auto& s = a.shape;
  const std::string& file = a.source;
  if (s.rank() == 2 && s[1] == 4) {
    const sparse_options opt{zero_is_ignore};
    try {
      switch (a.type) {
        case dtype::i64: return sparse_to_dense(grid, a.values<std::int64_t>(), opt);
        case dtype::i32: return sparse_to_dense(grid, a.values<std::int32_t>(), opt);
        case dtype::f32: return sparse_to_dense(grid, a.values<float>(), opt);
        case dtype::f64: return sparse_to_dense(grid, a.values<double>(), opt);
        case dtype::u8: return sparse_to_dense(grid, a.values<std::uint8_t>(), opt);
        default: break;
      }
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(file + ": " + e.what());
    }
    throw std::runtime_error(file + ": sparse rows of dtype " + std::string(name_of(a.type)) + " are not supported");
  }
  if (s != shape{grid.extent(0), grid.extent(1), grid.extent(2)})
    throw std::runtime_error(file + ": shape " + s.str() + " is neither (N, 4) sparse rows nor the grid's (" +
                             std::to_string(grid.extent(0)) + ", " + std::to_string(grid.extent(1)) + ", " +
                             std::to_string(grid.extent(2)) + ")");
  auto narrowed = [&](auto values) {
    std::vector<std::uint8_t> out(values.size());
    for (std::size_t v = 0; v < values.size(); ++v) {
      if (values[v] < 0 || values[v] > 255)
        throw std::runtime_error(file + ": voxel " + std::to_string(v) + " has label " + std::to_string(values[v]) +
                                 ", outside 0..255");
      out[v] = static_cast<std::uint8_t>(values[v]);
    }
    return out;
  };
  switch (a.type) {
    case dtype::u8: {
      const auto v = a.values<std::uint8_t>();
      return std::vector<std::uint8_t>(v.begin(), v.end());
    }
    case dtype::i32: return narrowed(a.values<std::int32_t>());
    case dtype::i64: return narrowed(a.values<std::int64_t>());
    default:
      throw std::runtime_error(file + ": a dense label volume must be uint8, int32 or int64, not " +
                               std::string(name_of(a.type)));
  }
}

struct gt_frame {
  std::vector<std::uint8_t> labels, mask;
};

gt_frame read_gt(const fs::path& p, bool occ3d, const voxel_grid<>& grid) {
  if (occ3d) {
    io::occ3d_labels l = io::read_occ3d_labels(p);
    return {std::move(l.semantics), std::move(l.mask_camera)};
  }
  return {labels_of(io::read_npy(p), grid, true), {}};
}

std::vector<std::uint8_t> read_pred(const fs::path& p, const voxel_grid<>& grid) {
  if (p.extension() == ".npz") {
    auto members = io::read_npz(p);
    const auto it = members.find("semantics");
    if (it == members.end()) throw std::runtime_error(p.string() + ": the .npz has no 'semantics' member");
    it->second.source = p.string() + "[semantics]";
    return labels_of(it->second, grid, false);
  }
  return labels_of(io::read_npy(p), grid, false);
}

// Returns: the scene of a frame: its key's entry, else its nearest directory's.
std::optional<int> scene_of(const scene_map& scenes, const std::string& key, const fs::path& file,
                            const fs::path& root) {
  if (const auto it = scenes.find(key); it != scenes.end()) return it->second;
  for (fs::path dir = fs::relative(file, root).parent_path(); !dir.empty(); dir = dir.parent_path())
    if (const auto it = scenes.find(dir.filename().string()); it != scenes.end()) return it->second;
  return std::nullopt;
}

// A one-line progress bar on stderr, redrawn at most ten times a second.
class progress_bar {
 public:
  progress_bar(std::size_t total, bool shown) : total_(total), shown_(shown && total > 0) {}

  void step() {
    const std::size_t done = ++done_;
    if (!shown_) return;
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard lock(mutex_);
    if (done != total_ && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    constexpr std::size_t width = 40;
    const std::size_t filled = width * done / total_;
    std::fprintf(stderr, "\r[%s%s] %zu/%zu frames", std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done, total_);
    if (done == total_) std::fputc('\n', stderr);
    std::fflush(stderr);
  }

 private:
  std::size_t total_;
  bool shown_;
  std::atomic<std::size_t> done_{0};
  std::mutex mutex_;
  std::chrono::steady_clock::time_point last_{};
};

std::string shard_title(const options& o) {
  std::string title = "sphereocc-eval";
  if (o.shard.n > 1) title += " (shard " + std::to_string(o.shard.k) + "/" + std::to_string(o.shard.n) + ")";
  return title;
}

// The detection protocol: the k-th slice of the results file's samples.
int evaluate_detection(const options& o) {
  const detection_config cfg = detection_config_by_name(o.class_set);
  const auto read = [&](const std::string& path, bool ground_truth) {
    return read_detection_file(read_metrics_file(path, max_detection_file_bytes), path, cfg, ground_truth);
  };
  const detection_file gt = read(o.gt, true), results = read(o.pred, false);
  // The shard's contiguous slice of the results file's samples (cli::shard_slice's rule).
  const std::size_t n = results.tokens.size();
  detection_accumulator acc(cfg);
  add_samples(acc, gt, o.gt, results, o.pred, n * (o.shard.k - 1) / o.shard.n, n * o.shard.k / o.shard.n);
  if (!o.json.empty()) io::write_file(o.json, to_json(acc));
  std::fputs(report_text(acc, shard_title(o)).c_str(), stdout);
  return 0;
}

// This shard's frames: its contiguous slice of the ground-truth frames sorted
// by key, each with its prediction (every one needs one).
struct matched_frames {
  std::vector<std::pair<std::string, fs::path>> frames;  // key, ground truth
  std::map<std::string, fs::path> pred;                  // key → prediction
};

matched_frames shard_frames(const options& o, bool occ3d) {
  const auto gt = frames_in(o.gt, occ3d ? role::occ3d_gt : role::surroundocc_gt);
  const auto pred = frames_in(o.pred, role::prediction);
  std::vector<std::pair<std::string, fs::path>> all(gt.begin(), gt.end());
  if (all.empty())
    throw std::runtime_error(o.gt + ": no ground-truth frames (" +
                             std::string(occ3d ? "labels.npz files" : ".npy files") + ") in it or below it");
  std::vector<std::string> missing;
  for (const auto& [key, path] : all)
    if (!pred.count(key)) missing.push_back(key);
  if (!missing.empty())
    throw std::runtime_error(o.pred + ": no prediction for " + std::to_string(missing.size()) + " of " +
                             std::to_string(all.size()) + " ground-truth frames, e.g. '" + missing.front() + "'");
  std::size_t extra = 0;
  for (const auto& [key, path] : pred) extra += !gt.count(key);
  if (extra > 0) std::fprintf(stderr, "sphereocc-eval: %zu predictions have no ground truth and are skipped\n", extra);

  // This shard's contiguous slice of the frames sorted by key.
  return {cli::shard_slice(all, o.shard), pred};
}

// Feeds the shard's frames to one accumulator per task of contiguous frames
// on a pool of o.threads, merged in task order (so the counts do not depend
// on the number of tasks), and returns the merged one. add(accumulator, key,
// gt path, ground truth, prediction) adds one frame (the frame's views must
// not outlive the call, hence a callback rather than a returned frame).
template <class Accumulator, class Add>
Accumulator accumulate(const options& o, bool occ3d, const voxel_grid<>& grid, const matched_frames& matched,
                       const Accumulator& empty, std::size_t tasks, Add&& add) {
  const auto& frames = matched.frames;
  std::vector<Accumulator> accs(tasks, empty);
  progress_bar bar(frames.size(), o.progress);
  thread_pool pool(o.threads);
  pool.parallel_for(tasks, [&](std::size_t begin, std::size_t end) {
    for (std::size_t t = begin; t < end; ++t) {
      for (std::size_t f = frames.size() * t / tasks; f < frames.size() * (t + 1) / tasks; ++f) {
        const auto& [key, gt_path] = frames[f];
        const gt_frame g = read_gt(gt_path, occ3d, grid);
        const fs::path& pred_path = matched.pred.at(key);
        const std::vector<std::uint8_t> p = read_pred(pred_path, grid);
        try {
          add(accs[t], key, gt_path, g, p);
        } catch (const std::invalid_argument& e) {
          throw std::runtime_error(pred_path.string() + " / " + gt_path.string() + ": " + e.what());
        }
        bar.step();
      }
    }
  });
  for (std::size_t t = 1; t < tasks; ++t) accs[0].merge(accs[t]);
  return accs[0];
}

// The rayiou protocol: every frame cast from the origins of its scene's poses.
int evaluate_rayiou(const options& o) {
  const bool occ3d = o.labels == "occ3d";
  const protocol_spec protocol = protocol_by_name(o.labels, o.classes);
  const voxel_grid<> grid(occ3d ? voxel_grid<>(occ3d_grid()) : voxel_grid<>(occupancy_grid()));
  const ego_pose_index poses(io::read_ego_poses(o.poses));
  const matched_frames matched = shard_frames(o, occ3d);
  const auto& frames = matched.frames;
  for (const auto& [key, path] : frames)
    if (!poses.contains(key)) throw std::runtime_error(o.poses + ": no ego pose for frame '" + key + "'");

  const std::size_t tasks = std::max<std::size_t>(1, std::min(o.threads, frames.size()));
  const auto acc = accumulate(o, occ3d, grid, matched, rayiou_accumulator(protocol, grid), tasks,
                              [&](rayiou_accumulator& acc, const std::string& key, const fs::path&, const gt_frame& g,
                                  const std::vector<std::uint8_t>& p) {
                                acc.add({g.labels, p, poses.origins(key, grid)});
                              });
  if (!o.json.empty()) io::write_file(o.json, to_json(acc));
  std::fputs(report_text(acc, shard_title(o)).c_str(), stdout);
  return 0;
}

int evaluate(const options& o) {
  if (o.protocol == "detection") return evaluate_detection(o);
  if (o.protocol == "rayiou") return evaluate_rayiou(o);
  const bool occ3d = o.protocol == "occ3d";
  const protocol_spec protocol = protocol_by_name(o.protocol, o.classes);
  const voxel_grid<> grid(occ3d ? voxel_grid<>(occ3d_grid()) : voxel_grid<>(occupancy_grid()));
  partition_options partitions;
  partitions.origin = o.origin;
  partitions.fovs = o.fovs;
  const auto scenes = o.scenes.empty() ? scene_map{} : read_scene_file(o.scenes);

  const matched_frames matched = shard_frames(o, occ3d);
  const auto& frames = matched.frames;

  // One accumulator per task of contiguous frames, merged in task order (so
  // the counts do not depend on the number of tasks). Each task's state, its
  // accumulator's scratch and the frame it reads, takes about 32 bytes per
  // voxel: tasks are capped so that they fit in max_task_bytes.
  constexpr std::size_t max_task_bytes = std::size_t{16} << 30;
  const std::size_t per_task = 32 * static_cast<std::size_t>(grid.size());
  const std::size_t tasks = std::max<std::size_t>(1, std::min({o.threads, frames.size(), max_task_bytes / per_task}));
  const auto acc = accumulate(o, occ3d, grid, matched, occupancy_accumulator(protocol, grid, partitions), tasks,
                              [&](occupancy_accumulator& acc, const std::string& key, const fs::path& gt_path,
                                  const gt_frame& g, const std::vector<std::uint8_t>& p) {
                                acc.add({g.labels, p, g.mask, scene_of(scenes, key, gt_path, o.gt)});
                              });

  if (!o.json.empty()) io::write_file(o.json, to_json(acc));
  std::fputs(report_text(acc, shard_title(o)).c_str(), stdout);
  return 0;
}

int merge(const cli::arguments& a) {
  const std::string out = a.text("--json");
  const std::vector<std::string>& inputs = a.positionals();
  const std::string merged_title = "sphereocc-eval merge of " + std::to_string(inputs.size()) + " reports";
  const auto merge_all = [&](auto load) {
    auto total = load(inputs.front());
    for (std::size_t i = 1; i < inputs.size(); ++i) {
      try {
        total.merge(load(inputs[i]));
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error(inputs[i] + ": " + e.what());
      }
    }
    io::write_file(out, to_json(total));
    std::fputs(report_text(total, merged_title).c_str(), stdout);
    return 0;
  };
  const std::string format = report_format(inputs.front());
  if (format == detection_json_format) return merge_all(load_detection_json);
  if (format == rayiou_json_format) return merge_all(load_rayiou_json);
  return merge_all(load_occupancy_json);
}

}  // namespace

int main(int argc, char** argv) {
  static const cli::tool tool = eval_tool();
  const cli::arguments a = cli::parse(tool, argc, argv);
  try {
    return a.command_name() == "merge" ? merge(a) : evaluate(options_of(a));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sphereocc-eval: %s\n", e.what());
    return 1;
  }
}
