// sphereocc-eval: semantic occupancy metrics of a directory of predictions
// against ground truth, in the surroundocc or occ3d protocol, shardable.
//
//   sphereocc-eval --protocol surroundocc|occ3d --gt DIR --pred DIR [--json FILE] [--shard k/n]
//                  [--classes C] [--scenes FILE] [--fov H,V]... [--azimuth-origin heading|image_left]
//                  [--threads N] [--progress | --quiet]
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
// needs a prediction; extra predictions are reported and skipped.
// --shard k/n (1 ≤ k ≤ n) evaluates the k-th of n contiguous slices of the
// frames sorted by key; `merge` adds shard reports into one, identical to a
// single run over all frames. --scenes names each frame's fine scene: lines
// "<frame key or directory name> <scene id 1..13 or name>", '#' comments; a
// frame takes the entry of its key, else of its nearest directory.
// Output: the paper-style table on stdout, the JSON report (metrics/
// serialize.hpp) in --json. A progress bar goes to stderr when it is a
// terminal (--progress forces it, --quiet silences it). Errors print one line
// naming the file and the problem and exit 1; usage errors exit 2.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include <sphereocc/detail/parallel.hpp>
#include <sphereocc/grid/sparse.hpp>
#include <sphereocc/io/npy.hpp>
#include <sphereocc/io/npz.hpp>
#include <sphereocc/io/occ3d.hpp>
#include <sphereocc/metrics/report.hpp>
#include <sphereocc/metrics/serialize.hpp>

#include "../cli.hpp"

namespace {

using namespace sphereocc;
namespace fs = std::filesystem;

constexpr const char* usage_text =
    "usage: sphereocc-eval --protocol surroundocc|occ3d --gt DIR --pred DIR [--json FILE] [--shard k/n]\n"
    "                      [--classes C] [--scenes FILE] [--fov H,V]... [--azimuth-origin heading|image_left]\n"
    "                      [--threads N] [--progress | --quiet]\n"
    "       sphereocc-eval merge --json OUT SHARD.json...\n";

[[noreturn]] void usage(const std::string& problem) { cli::usage_exit("sphereocc-eval", usage_text, problem); }

struct options {
  std::string protocol, gt, pred, json, scenes;
  cli::shard_spec shard;
  int classes = num_unified_classes;
  std::vector<reduced_fov> fovs;
  azimuth_origin origin = azimuth_origin::heading;
  std::size_t threads = default_thread_count();
  bool progress = isatty(STDERR_FILENO) != 0;
};

long parse_number(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0') usage(what + " needs an integer, got '" + text + "'");
  return v;
}

options parse_options(int argc, char** argv) {
  options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "--protocol") o.protocol = value();
    else if (a == "--gt") o.gt = value();
    else if (a == "--pred") o.pred = value();
    else if (a == "--json") o.json = value();
    else if (a == "--scenes") o.scenes = value();
    else if (a == "--progress") o.progress = true;
    else if (a == "--quiet") o.progress = false;
    else if (a == "--classes") {
      o.classes = static_cast<int>(parse_number(value(), a));
    } else if (a == "--threads") {
      const long n = parse_number(value(), a);
      if (n < 1) usage("--threads needs a positive number");
      o.threads = static_cast<std::size_t>(n);
    } else if (a == "--shard") {
      const std::string s = value();
      const auto shard = cli::parse_shard(s);
      if (!shard) usage("--shard k/n needs 1 <= k <= n, got '" + s + "'");
      o.shard = *shard;
    } else if (a == "--fov") {
      const std::string s = value();
      const auto comma = s.find(',');
      char* end = nullptr;
      const double h = std::strtod(s.c_str(), &end);
      if (comma == std::string::npos || end != s.c_str() + comma) usage("--fov needs H,V in degrees, got '" + s + "'");
      const double v = std::strtod(s.c_str() + comma + 1, &end);
      if (*end != '\0') usage("--fov needs H,V in degrees, got '" + s + "'");
      o.fovs.push_back({h, v});
    } else if (a == "--azimuth-origin") {
      const std::string s = value();
      if (s != "heading" && s != "image_left") usage("--azimuth-origin is heading or image_left");
      o.origin = s == "heading" ? azimuth_origin::heading : azimuth_origin::image_left;
    } else {
      usage("unknown argument " + a);
    }
  }
  if (o.protocol != "surroundocc" && o.protocol != "occ3d") usage("--protocol surroundocc|occ3d is required");
  if (o.gt.empty() || o.pred.empty()) usage("--gt and --pred are required");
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
    const bool wanted = r == role::occ3d_gt      ? p.filename() == "labels.npz"
                        : r == role::prediction ? p.extension() == ".npy" || p.extension() == ".npz"
                                                : p.extension() == ".npy";
    if (!wanted) continue;
    const auto [at, inserted] = out.emplace(key_of(p), p);
    if (!inserted)
      throw std::runtime_error(p.string() + ": frame key '" + at->first + "' is also the key of " + at->second.string());
  }
  return out;
}

// Returns: the labels of a dense volume of the grid's shape, or of sparse
// (N, 4) rows.
std::vector<std::uint8_t> labels_of(const io::npy_array& a, const voxel_grid<>& grid, bool zero_is_ignore) {
  const auto& s = a.shape;
  const std::string& file = a.source;
  if (s.size() == 2 && s[1] == 4) {
    const sparse_options opt{zero_is_ignore};
    try {
      switch (a.type) {
        case io::dtype::i8: return sparse_to_dense(grid, a.values<std::int64_t>(), opt);
        case io::dtype::i4: return sparse_to_dense(grid, a.values<std::int32_t>(), opt);
        case io::dtype::f4: return sparse_to_dense(grid, a.values<float>(), opt);
        case io::dtype::f8: return sparse_to_dense(grid, a.values<double>(), opt);
        case io::dtype::u1: return sparse_to_dense(grid, a.values<std::uint8_t>(), opt);
        default: break;
      }
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(file + ": " + e.what());
    }
    throw std::runtime_error(file + ": sparse rows of dtype " + std::string(io::dtype_name(a.type)) +
                             " are not supported");
  }
  if (s != std::vector<std::int64_t>{grid.extent(0), grid.extent(1), grid.extent(2)})
    throw std::runtime_error(file + ": shape " + io::shape_string(s) + " is neither (N, 4) sparse rows nor the grid's (" +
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
    case io::dtype::u1: {
      const auto v = a.values<std::uint8_t>();
      return std::vector<std::uint8_t>(v.begin(), v.end());
    }
    case io::dtype::i4: return narrowed(a.values<std::int32_t>());
    case io::dtype::i8: return narrowed(a.values<std::int64_t>());
    default:
      throw std::runtime_error(file + ": a dense label volume must be uint8, int32 or int64, not " +
                               std::string(io::dtype_name(a.type)));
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

// Returns: name → fine scene id, from the --scenes file.
std::map<std::string, int> read_scenes(const std::string& path) {
  constexpr std::uintmax_t max_bytes = std::uintmax_t{64} << 20;
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) throw std::runtime_error(path + ": cannot read (" + ec.message() + ")");
  if (size > max_bytes) throw std::runtime_error(path + ": larger than 64 MiB");
  std::ifstream in(path);
  std::map<std::string, int> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto gap = line.find_first_of(" \t", first);
    const auto rest = gap == std::string::npos ? gap : line.find_first_not_of(" \t", gap);
    auto where = [&] { return path + ":" + std::to_string(n) + ": "; };
    if (rest == std::string::npos) throw std::runtime_error(where() + "expected '<name> <scene>'");
    std::string scene = line.substr(rest);
    scene.erase(scene.find_last_not_of(" \t\r") + 1);
    char* end = nullptr;
    const long id = std::strtol(scene.c_str(), &end, 10);
    const std::optional<int> found = *end == '\0' ? std::optional<int>(static_cast<int>(id)) : scene_by_name(scene);
    if (!found || *found < 1 || *found > num_scenes)
      throw std::runtime_error(where() + "'" + scene + "' is not a scene id 1..13 or name");
    out[line.substr(first, gap - first)] = *found;
  }
  return out;
}

// Returns: the scene of a frame: its key's entry, else its nearest directory's.
std::optional<int> scene_of(const std::map<std::string, int>& scenes, const std::string& key, const fs::path& file,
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

// Writes text to path through a temporary file, so that a failed run leaves
// no half-written report.
void write_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp" + std::to_string(getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!(out << text) || !out.flush()) throw std::runtime_error(tmp + ": cannot write");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot write");
  }
}

int evaluate(const options& o) {
  const bool occ3d = o.protocol == "occ3d";
  const protocol_spec protocol = protocol_by_name(o.protocol, o.classes);
  const voxel_grid<> grid(occ3d ? voxel_grid<>(occ3d_grid()) : voxel_grid<>(occupancy_grid()));
  partition_options partitions;
  partitions.origin = o.origin;
  partitions.fovs = o.fovs;
  const auto scenes = o.scenes.empty() ? std::map<std::string, int>{} : read_scenes(o.scenes);

  const auto gt = frames_in(o.gt, occ3d ? role::occ3d_gt : role::surroundocc_gt);
  const auto pred = frames_in(o.pred, role::prediction);
  std::vector<std::pair<std::string, fs::path>> all(gt.begin(), gt.end());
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
  const auto frames = cli::shard_slice(all, o.shard);

  // One accumulator per task of contiguous frames, merged in task order.
  const std::size_t tasks = std::max<std::size_t>(1, std::min(o.threads, frames.size()));
  std::vector<occupancy_accumulator> accs(tasks, occupancy_accumulator(protocol, grid, partitions));
  progress_bar bar(frames.size(), o.progress);
  thread_pool pool(o.threads);
  pool.parallel_for(tasks, [&](std::size_t begin, std::size_t end) {
    for (std::size_t t = begin; t < end; ++t) {
      for (std::size_t f = frames.size() * t / tasks; f < frames.size() * (t + 1) / tasks; ++f) {
        const auto& [key, gt_path] = frames[f];
        const gt_frame g = read_gt(gt_path, occ3d, grid);
        const fs::path& pred_path = pred.at(key);
        const std::vector<std::uint8_t> p = read_pred(pred_path, grid);
        try {
          accs[t].add({g.labels, p, g.mask, scene_of(scenes, key, gt_path, o.gt)});
        } catch (const std::invalid_argument& e) {
          throw std::runtime_error(pred_path.string() + " / " + gt_path.string() + ": " + e.what());
        }
        bar.step();
      }
    }
  });
  for (std::size_t t = 1; t < tasks; ++t) accs[0].merge(accs[t]);

  std::string title = "sphereocc-eval";
  if (o.shard.n > 1) title += " (shard " + std::to_string(o.shard.k) + "/" + std::to_string(o.shard.n) + ")";
  if (!o.json.empty()) write_file(o.json, to_json(accs[0]));
  std::fputs(report_text(accs[0], title).c_str(), stdout);
  return 0;
}

int merge(int argc, char** argv) {
  std::string out;
  std::vector<std::string> inputs;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json") {
      if (i + 1 >= argc) usage("--json needs a value");
      out = argv[++i];
    } else if (a.starts_with("--")) {
      usage("unknown argument " + a + " of merge");
    } else {
      inputs.push_back(a);
    }
  }
  if (out.empty() || inputs.empty()) usage("merge needs --json OUT and at least one shard report");
  occupancy_accumulator total = load_occupancy_json(inputs.front());
  for (std::size_t i = 1; i < inputs.size(); ++i) {
    try {
      total.merge(load_occupancy_json(inputs[i]));
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(inputs[i] + ": " + e.what());
    }
  }
  write_file(out, to_json(total));
  std::fputs(report_text(total, "sphereocc-eval merge of " + std::to_string(inputs.size()) + " reports").c_str(), stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc > 1 && std::string(argv[1]) == "merge") return merge(argc, argv);
    return evaluate(parse_options(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sphereocc-eval: %s\n", e.what());
    return 1;
  }
}
