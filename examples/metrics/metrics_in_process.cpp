// Semantic occupancy metrics inside a program: an accumulator fed frame by
// frame, its partitions (azimuth sectors, layer groups, a reduced field of
// view, scenes), the JSON report, and two shards of a data set merged into
// exactly the figures of the whole.
//
//   metrics_in_process OUT_DIR
//
// Writes OUT_DIR/shard0.json, shard1.json (the frames of each shard) and
// merged.json. The frames are made up here (a road, moving buildings, trees
// and false vehicles), so the program needs no data.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include <sphereocc/metrics.hpp>

namespace so = sphereocc;

namespace {
constexpr int frames = 6;

// Ground truth and prediction of frame f, dense [x][y][z] over the grid.
void make_frame(const so::occupancy_grid& grid, int f, std::vector<std::uint8_t>& gt, std::vector<std::uint8_t>& pred) {
  gt.assign(static_cast<std::size_t>(grid.size()), 0);
  pred = gt;
  grid.for_each_voxel([&](const so::voxel_index& v) {
    const auto i = v.i, j = v.j, k = v.k, flat = grid.flat_index(v);
    const bool building = (i + 7 * f) % 40 < 4 && k < 10, tree = (3 * j + f) % 50 < 2 && k < 6;
    gt[flat] = i < 2 ? 255 : k == 0 ? 7 : building ? 4 : tree ? 5 : 0;  // 255: not evaluated
    const bool building_seen = (i + 1 + 7 * f) % 40 < 4 && k < 10;      // one voxel off
    pred[flat] = k == 0 ? 7 : building_seen ? 4 : (tree && f % 2 == 0) ? 5 : 0;
    if ((i * 31 + j * 17 + k * 7 + f) % 97 == 0) pred[flat] = 2;  // spurious vehicles
  });
}

void write(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: metrics_in_process OUT_DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  try {
    std::filesystem::create_directories(dir);
    // SurroundOcc's protocol (classes 1..9, 0 empty, GT 255 ignored) on its
    // 200 × 200 × 16 grid; partitions: the 8 azimuth sectors and 4 layer
    // groups always, plus the voxels in a 180° × 76.7° field of view.
    const so::occupancy_grid grid;
    so::partition_options partitions;
    partitions.fovs = {{180.0, 76.7}};
    so::occupancy_accumulator whole(so::surroundocc_protocol(), grid, partitions);
    std::vector<so::occupancy_accumulator> shards(2, whole);

    // Frame by frame: the accumulator keeps integer counts, never a mean of
    // per-frame IoUs. Even frames go to shard 0, odd ones to shard 1, as two
    // processes would split a data set; each frame names its scene (1..13).
    std::vector<std::uint8_t> gt, pred;
    for (int f = 0; f < frames; ++f) {
      make_frame(grid, f, gt, pred);
      const so::occupancy_frame frame{.gt = gt, .pred = pred, .scene = 1 + f % 3};
      whole.add(frame);
      shards[f % 2].add(frame);
    }
    std::printf("%s\n", so::report_text(whole, "all frames").c_str());

    // Each shard saves its counts as JSON; reading them back and merging
    // gives the accumulator of all frames, exactly (integers add in any order).
    for (int s = 0; s < 2; ++s) write(dir / ("shard" + std::to_string(s) + ".json"), so::to_json(shards[s]));
    so::occupancy_accumulator merged = so::load_occupancy_json((dir / "shard0.json").string());
    merged.merge(so::load_occupancy_json((dir / "shard1.json").string()));
    write(dir / "merged.json", so::to_json(merged));
    const so::iou_figures f = so::evaluate_iou(merged.counts().overall, merged.protocol());
    std::printf("merged shards: %lld frames, mIoU %.4f %%, GeoIoU %.4f %%, %s\n",
                static_cast<long long>(merged.frames()), 100 * f.miou, 100 * f.geo_iou,
                merged.counts() == whole.counts() ? "equal to the single accumulator" : "DIFFERENT");

    // A frame that does not fit is refused and leaves the counts unchanged.
    try {
      whole.add({.gt = std::span(gt).first(100), .pred = pred});
    } catch (const std::invalid_argument& e) {
      std::printf("refused: %s\n", e.what());
    }
    return merged.counts() == whole.counts() ? 0 : 1;
  } catch (const std::exception& e) {  // unwritable directory, unreadable report
    std::fprintf(stderr, "metrics_in_process: %s\n", e.what());
    return 1;
  }
}
