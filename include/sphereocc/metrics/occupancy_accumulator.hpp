// Semantic occupancy metrics over a whole data set (docs/spec.md §5): confusion
// counts accumulated frame by frame, overall and per partition, in one of the
// named protocols (metrics/protocol.hpp).
//
// A frame is a ground-truth and a predicted label volume of the grid, dense
// [x][y][z] (grid/voxel_grid.hpp), and optionally a mask (nonzero = evaluated;
// Occ3D's mask_camera) and the frame's fine scene id (taxonomy/scene_taxonomy.hpp).
// Voxels outside the mask are not read. Partitions (metrics/partitions.hpp):
// the 8 azimuth sectors, the layer groups, the reduced-FoV regions and the
// scenes (13 fine, 5 major derived from them); every voxel of a frame counts
// in the overall matrix, in its sector and in its layer group (if any).
// Counts are integers, so accumulators of disjoint frame sets merge into
// exactly the accumulator of their union, in any order.
// Not thread-safe: one accumulator per thread, merged afterwards.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/metrics/confusion_matrix.hpp"
#include "sphereocc/metrics/detail/label_scan.hpp"
#include "sphereocc/metrics/partitions.hpp"
#include "sphereocc/metrics/protocol.hpp"
#include "sphereocc/taxonomy/scene_taxonomy.hpp"

namespace sphereocc {

struct occupancy_frame {
  std::span<const std::uint8_t> gt;
  std::span<const std::uint8_t> pred;
  std::span<const std::uint8_t> mask = {};  // empty: every voxel is evaluated
  std::optional<int> scene = std::nullopt;  // fine scene id 1..13, if known
};

struct named_matrix {
  std::string name;
  std::int64_t frames = 0;
  confusion_matrix confusion;
  friend bool operator==(const named_matrix&, const named_matrix&) = default;
};

// The accumulated state: what serialises and merges.
struct occupancy_counts {
  std::int64_t frames = 0;
  confusion_matrix overall{1};
  std::vector<named_matrix> azimuth;   // azimuth_sectors entries
  std::vector<named_matrix> vertical;  // one per layer group
  std::vector<named_matrix> fov;       // one per reduced FoV
  std::vector<named_matrix> scenes;    // the 13 fine scenes, by id − 1
  friend bool operator==(const occupancy_counts&, const occupancy_counts&) = default;
};

class occupancy_accumulator {
 public:
  // Throws std::invalid_argument for a protocol of more than 254 labels, a
  // grid of 2^32 voxels or more, invalid layer groups (more than 31, empty,
  // overlapping or outside the grid), FoVs or camera.
  occupancy_accumulator(protocol_spec protocol, const voxel_grid<>& grid, partition_options options = {})
      : protocol_(std::move(protocol)),
        grid_(grid),
        options_(std::move(options)),
        groups_(options_.layer_groups ? *options_.layer_groups : paper_layer_groups(grid.extent(2))) {
    if (protocol_.num_labels < 1 || protocol_.num_labels > 254)
      throw std::invalid_argument("occupancy_accumulator: " + std::to_string(protocol_.num_labels) +
                                  " labels is outside [1, 254]");
    // Per-frame tables count in 32 bits.
    if (grid.size() >= (std::int64_t{1} << 32))
      throw std::invalid_argument("occupancy_accumulator: a grid of " + std::to_string(grid.size()) +
                                  " voxels is too large");
    // Tables are addressed by a byte: sector · (groups + 1) + group.
    if (groups_.size() > 31) throw std::invalid_argument("occupancy_accumulator: more than 31 layer groups");
    options_.layer_groups = groups_;
    counts_ = empty_counts();
    const auto n = static_cast<std::size_t>(grid.size());
    const auto z = static_cast<std::size_t>(grid.extent(2));
    column_sector_ = azimuth_sector_of_columns(grid, options_.origin);
    layer_group_ = layer_group_of_layers(groups_, grid.extent(2));
    // A table per (sector, group), plus one per sector for layers in no group.
    const bool ungrouped = std::count(layer_group_.begin(), layer_group_.end(), groups_.size()) > 0;
    cells_per_sector_ = groups_.size() + (ungrouped ? 1 : 0);
    cell_of_voxel_.resize(n);
    sector_voxels_.assign(azimuth_sectors, 0);
    group_voxels_.assign(groups_.size() + 1, 0);
    for (std::size_t v = 0; v < n; ++v) {
      const std::size_t sector = column_sector_[v / z], group = layer_group_[v % z];
      cell_of_voxel_[v] = static_cast<std::uint8_t>(sector * cells_per_sector_ + group);
      ++sector_voxels_[sector];
      ++group_voxels_[group];
    }
    // The sector of each block of 64 voxels, or `mixed_block` when its
    // columns lie in several sectors.
    segment_begin_.push_back(0);
    for (std::size_t b = 0; b < n / 64; ++b) {
      const std::uint8_t first = column_sector_[64 * b / z];
      bool uniform = true;
      for (std::size_t c = 64 * b / z; uniform && c <= (64 * b + 63) / z; ++c) uniform = column_sector_[c] == first;
      block_sector_.push_back(uniform ? first : mixed_block);
      // A mixed block's bits, column by column, for count_visible.
      for (std::size_t v = 64 * b; !uniform && v < 64 * b + 64;) {
        const std::size_t end = std::min((v / z + 1) * z, 64 * b + 64);
        const std::size_t width = end - v, shift = v - 64 * b;
        const std::uint64_t bits = (width == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << width) - 1) << shift;
        mixed_segments_.push_back({bits, column_sector_[v / z]});
        v = end;
      }
      segment_begin_.push_back(static_cast<std::uint32_t>(mixed_segments_.size()));
    }
    const auto side = static_cast<std::size_t>(protocol_.num_labels) + 1;
    side2_ = side * side;
    // The scan's shortcut for the table of a voxel: when blocks hold whole
    // columns, the voxels of a block in one sector differ by layer group only.
    if (64 % z == 0) {
      for (std::size_t l = 0; l < 64; ++l) lane_cell_[l] = layer_group_[l % z];
      for (const std::uint8_t sector : block_sector_)
        block_cell_.push_back(sector == mixed_block ? mixed_block
                                                    : static_cast<std::uint8_t>(sector * cells_per_sector_));
    }
    for (const auto& f : options_.fovs) fov_regions_.push_back(fov_region(grid, options_.camera, f));
  }

  // Builds an accumulator holding counts (e.g. read back from JSON).
  // Throws std::invalid_argument when the counts do not fit the protocol and
  // partitions (numbers of entries and labels, names).
  occupancy_accumulator(protocol_spec protocol, const voxel_grid<>& grid, partition_options options,
                        occupancy_counts counts)
      : occupancy_accumulator(std::move(protocol), grid, std::move(options)) {
    check_shape(counts);
    counts_ = std::move(counts);
  }

  const protocol_spec& protocol() const { return protocol_; }
  const voxel_grid<>& grid() const { return grid_; }
  // The options with the layer groups in use filled in.
  const partition_options& options() const { return options_; }
  // Returns: the layer groups in use (options().layer_groups, or the paper's).
  const std::vector<layer_group>& layer_groups() const { return groups_; }
  const occupancy_counts& counts() const { return counts_; }
  std::int64_t frames() const { return counts_.frames; }

  // Returns: the 5 major scene categories, summed from the fine scenes.
  std::vector<named_matrix> scene_categories() const {
    std::vector<named_matrix> out;
    out.reserve(sphereocc::scene_categories.size());
    for (const auto& c : sphereocc::scene_categories)
      out.push_back({std::string(c.short_name), 0, confusion_matrix(protocol_.num_labels)});
    for (std::size_t s = 0; s < counts_.scenes.size(); ++s) {
      auto& major = out[static_cast<std::size_t>(scenes[s].category - 1)];
      major.frames += counts_.scenes[s].frames;
      major.confusion += counts_.scenes[s].confusion;
    }
    return out;
  }

  // Accumulates one frame.
  // Throws std::invalid_argument, and leaves the accumulator unchanged, when a
  // volume or the mask does not have grid().size() voxels, the scene id is not
  // 1..13, or an evaluated voxel has a label outside 0..num_labels − 1 and
  // 255 (the message names the volume, the voxel and the label). Labels of
  // voxels outside the mask are not checked.
  void add(const occupancy_frame& frame) {
    const auto n = static_cast<std::size_t>(grid_.size());
    auto check_size = [&](std::span<const std::uint8_t> v, const char* what) {
      if (v.size() != n)
        throw std::invalid_argument(std::string("occupancy_accumulator: ") + what + " has " + std::to_string(v.size()) +
                                    " voxels, the grid " + std::to_string(n));
    };
    check_size(frame.gt, "ground truth");
    check_size(frame.pred, "prediction");
    if (!frame.mask.empty()) check_size(frame.mask, "mask");
    if (frame.scene && (*frame.scene < 1 || *frame.scene > num_scenes))
      throw std::invalid_argument("occupancy_accumulator: scene id " + std::to_string(*frame.scene) + " is not 1.." +
                                  std::to_string(num_scenes));

    const detail::label_scan scan{frame.gt.data(),
                                  frame.pred.data(),
                                  frame.mask.empty() ? nullptr : frame.mask.data(),
                                  nullptr,
                                  cell_of_voxel_.data(),
                                  block_cell_.empty() ? nullptr : block_cell_.data(),
                                  lane_cell_.data(),
                                  n,
                                  frame.mask.empty() ? nullptr : lane_visible_.data(),
                                  protocol_.free_label,
                                  static_cast<std::uint8_t>(protocol_.num_labels)};
    const std::size_t cells = azimuth_sectors * cells_per_sector_;
    lane_visible_.fill(0);
    if (count_scan(scan, cells, tables_).invalid_label) throw_invalid_label(frame);

    // Visible voxels per sector and layer group: all of them, or the mask's.
    visible_sector_ = sector_voxels_;
    visible_group_ = group_voxels_;
    if (!frame.mask.empty()) count_visible(frame.mask);

    // The frame's matrices: overall, per sector, per layer group, per FoV.
    const std::size_t side2 = side2_;
    frame_.assign((1 + azimuth_sectors + groups_.size() + fov_regions_.size()) * side2, 0);
    std::uint64_t* overall = frame_.data();
    std::uint64_t* sector = overall + side2;
    std::uint64_t* group = sector + azimuth_sectors * side2;
    std::uint64_t* fov = group + groups_.size() * side2;
    for (std::size_t c = 0; c < cells; ++c) {
      const std::uint32_t* t = tables_.data() + c * side2;
      const std::size_t s = c / cells_per_sector_, g = c % cells_per_sector_;
      for (std::size_t i = 0; i < side2; ++i) sector[s * side2 + i] += t[i];
      if (g < groups_.size())
        for (std::size_t i = 0; i < side2; ++i) group[g * side2 + i] += t[i];
    }
    for (std::size_t s = 0; s < azimuth_sectors; ++s) {
      add_background(sector + s * side2, visible_sector_[s]);
      for (std::size_t i = 0; i < side2; ++i) overall[i] += sector[s * side2 + i];
    }
    for (std::size_t g = 0; g < groups_.size(); ++g) add_background(group + g * side2, visible_group_[g]);
    for (std::size_t r = 0; r < fov_regions_.size(); ++r) {
      detail::label_scan region = scan;
      region.mask_b = fov_regions_[r].data();
      region.cell = nullptr;
      region.block_cell = nullptr;
      region.lane_visible = nullptr;
      const std::uint64_t visible = count_scan(region, 1, region_table_).visible;
      for (std::size_t i = 0; i < side2; ++i) fov[r * side2 + i] = region_table_[i];
      add_background(fov + r * side2, visible);
    }

    // Nothing below throws: the frame is valid and counted.
    auto commit = [&](const std::uint64_t* from, confusion_matrix& to) {
      auto c = to.counts();
      for (std::size_t i = 0; i < side2; ++i) c[i] += from[i];
    };
    commit(overall, counts_.overall);
    for (std::size_t s = 0; s < azimuth_sectors; ++s) commit(sector + s * side2, counts_.azimuth[s].confusion);
    for (std::size_t g = 0; g < groups_.size(); ++g) commit(group + g * side2, counts_.vertical[g].confusion);
    for (std::size_t r = 0; r < fov_regions_.size(); ++r) commit(fov + r * side2, counts_.fov[r].confusion);
    if (frame.scene) commit(overall, counts_.scenes[static_cast<std::size_t>(*frame.scene - 1)].confusion);
    ++counts_.frames;
    for (auto* part : {&counts_.azimuth, &counts_.vertical, &counts_.fov})
      for (auto& m : *part) ++m.frames;
    if (frame.scene) ++counts_.scenes[static_cast<std::size_t>(*frame.scene - 1)].frames;
  }

  // Adds the counts of another accumulator of the same protocol, grid and
  // partitions.
  // Throws std::invalid_argument when they differ; *this is unchanged then.
  void merge(const occupancy_accumulator& other) {
    if (!(other.protocol_ == protocol_) || !other.grid_.same_as(grid_) || !same_options(other.options_))
      throw std::invalid_argument(
          "occupancy_accumulator: merging accumulators of different protocols, grids or "
          "partitions");
    occupancy_counts sum = counts_;
    sum.frames += other.counts_.frames;
    sum.overall += other.counts_.overall;
    auto add_all = [](std::vector<named_matrix>& to, const std::vector<named_matrix>& from) {
      for (std::size_t i = 0; i < to.size(); ++i) {
        to[i].frames += from[i].frames;
        to[i].confusion += from[i].confusion;
      }
    };
    add_all(sum.azimuth, other.counts_.azimuth);
    add_all(sum.vertical, other.counts_.vertical);
    add_all(sum.fov, other.counts_.fov);
    add_all(sum.scenes, other.counts_.scenes);
    counts_ = std::move(sum);
  }

 private:
  static constexpr std::uint8_t mixed_block = detail::mixed_block;
#if SPHEREOCC_LABEL_SCAN_AVX512
  using scan_bytes = detail::packed_bytes;
#else
  struct scan_bytes {
    std::uint8_t *gt, *pred, *cell;
  };
#endif

  occupancy_counts empty_counts() const {
    const confusion_matrix zero(protocol_.num_labels);
    occupancy_counts c{0, zero, {}, {}, {}, {}};
    for (int s = 0; s < azimuth_sectors; ++s) c.azimuth.push_back({azimuth_sector_name(s), 0, zero});
    for (const auto& g : groups_) c.vertical.push_back({layer_group_name(g), 0, zero});
    for (const auto& f : options_.fovs) c.fov.push_back({fov_name(f), 0, zero});
    for (const auto& s : scenes) c.scenes.push_back({std::string(s.name), 0, zero});
    return c;
  }

  void check_shape(const occupancy_counts& c) const {
    const occupancy_counts want = empty_counts();
    auto same = [&](const std::vector<named_matrix>& a, const std::vector<named_matrix>& b) {
      if (a.size() != b.size()) return false;
      for (std::size_t i = 0; i < a.size(); ++i)
        if (a[i].name != b[i].name || a[i].confusion.num_labels() != b[i].confusion.num_labels()) return false;
      return true;
    };
    if (c.overall.num_labels() != protocol_.num_labels || !same(c.azimuth, want.azimuth) ||
        !same(c.vertical, want.vertical) || !same(c.fov, want.fov) || !same(c.scenes, want.scenes))
      throw std::invalid_argument("occupancy_accumulator: counts do not fit the protocol and partitions");
  }

  bool same_options(const partition_options& o) const {
    const auto& a = options_.fovs;
    const auto& b = o.fovs;
    const bool fovs_equal = std::equal(a.begin(), a.end(), b.begin(), b.end(), [](const auto& x, const auto& y) {
      return x.horizontal_deg == y.horizontal_deg && x.vertical_deg == y.vertical_deg;
    });
    const auto& c1 = options_.camera;
    const auto& c2 = o.camera;
    return o.origin == options_.origin && o.layer_groups == options_.layer_groups && fovs_equal &&
           (a.empty() ||
            (c1.width == c2.width && c1.height == c2.height && c1.phi_min == c2.phi_min && c1.phi_max == c2.phi_max));
  }

  // Runs both passes of a scan into `tables` (cells tables of side² counters,
  // the copies folded into the first); the blocks' visible masks are left in
  // visible_bits_. Keys are 16-bit where they fit (the fast path). When pass 1
  // finds an invalid label, pass 2 is skipped: the keys of invalid voxels lie
  // outside the tables, and the frame is rejected anyway (the tables are then
  // all zero).
  detail::packed_keys count_scan(const detail::label_scan& scan, std::size_t cells,
                                 std::vector<std::uint32_t>& tables) {
    const std::size_t size = cells * side2_;
    visible_bits_.resize(scan.size / 64);
    tables.assign(detail::table_copies * size, 0);
    for (auto* b : {&packed_gt_, &packed_pred_, &packed_cell_}) b->resize(scan.size + detail::pack_slack);
    const scan_bytes bytes{packed_gt_.data(), packed_pred_.data(), packed_cell_.data()};
    auto run = [&](auto& keys) {
      keys.resize(scan.size + detail::pack_slack);
      const detail::packed_keys r = detail::pack_keys(scan, keys.data(), visible_bits_.data(), bytes);
      if (!r.invalid_label) detail::count_keys(keys.data(), r.count, size, tables.data());
      return r;
    };
    const detail::packed_keys r = size <= 65536 ? run(keys16_) : run(keys32_);
    for (std::size_t copy = 1; copy < detail::table_copies; ++copy)
      for (std::size_t i = 0; i < size; ++i) tables[i] += tables[copy * size + i];
    return r;
  }

  // The visible voxels of each sector and layer group under a mask: sectors
  // from the blocks' visible masks, layers from the scan's per-lane counts
  // (count_scan's) when blocks hold whole columns, else from the mask.
  void count_visible(std::span<const std::uint8_t> mask) {
    const auto n = mask.size();
    const auto z = static_cast<std::size_t>(grid_.extent(2));
    std::fill(visible_sector_.begin(), visible_sector_.end(), 0);
    std::fill(visible_group_.begin(), visible_group_.end(), 0);
    // Consecutive blocks mostly share a sector: summed in a register.
    std::uint8_t run_sector = 0;
    std::uint64_t run = 0;
    for (std::size_t b = 0; b < visible_bits_.size(); ++b) {
      const std::uint64_t bits = visible_bits_[b];
      const std::uint8_t sector = block_sector_[b];
      if (sector != run_sector) {
        if (sector != mixed_block) {
          visible_sector_[run_sector] += std::exchange(run, 0);
          run_sector = sector;
        } else {
          count_mixed_block(b, bits);
          continue;
        }
      }
      run += static_cast<std::uint64_t>(std::popcount(bits));
    }
    visible_sector_[run_sector] += run;
    const std::size_t full = n / 64 * 64;
    for (std::size_t v = full; v < n; ++v) visible_sector_[column_sector_[v / z]] += mask[v] != 0;

    per_layer_.assign(z, 0);
    if (64 % z == 0) {
      for (std::size_t l = 0; l < 64; ++l) per_layer_[l % z] += lane_visible_[l];
    } else {
      for (std::size_t v = 0; v < n; ++v) per_layer_[v % z] += mask[v] != 0;
    }
    for (std::size_t k = 0; k < z; ++k) visible_group_[layer_group_[k]] += per_layer_[k];
  }

  // Adds the visible voxels of a block spanning several sectors, column by column.
  void count_mixed_block(std::size_t b, std::uint64_t bits) {
    for (std::uint32_t i = segment_begin_[b]; i < segment_begin_[b + 1]; ++i)
      visible_sector_[mixed_segments_[i].sector] +=
          static_cast<std::uint64_t>(std::popcount(bits & mixed_segments_[i].bits));
  }

  // Adds the implicit (free, free) voxels of a frame matrix: visible − counted.
  void add_background(std::uint64_t* m, std::uint64_t visible) const {
    std::uint64_t counted = 0;
    for (std::size_t i = 0; i < side2_; ++i) counted += m[i];
    const auto side = static_cast<std::size_t>(protocol_.num_labels) + 1;
    m[protocol_.free_label * side + protocol_.free_label] += visible - counted;
  }

  [[noreturn]] void throw_invalid_label(const occupancy_frame& frame) const {
    auto valid = [&](std::uint8_t l) { return l == 255 || l < protocol_.num_labels; };
    for (std::size_t v = 0; v < frame.gt.size(); ++v) {
      if (!frame.mask.empty() && frame.mask[v] == 0) continue;
      for (const auto& [what, volume] : {std::pair{"ground truth", frame.gt}, std::pair{"prediction", frame.pred}}) {
        if (valid(volume[v])) continue;
        const auto at = grid_.from_flat_index(static_cast<std::int64_t>(v));
        throw std::invalid_argument(std::string("occupancy_accumulator: ") + what + " voxel (" + std::to_string(at.i) +
                                    ", " + std::to_string(at.j) + ", " + std::to_string(at.k) + ") has label " +
                                    std::to_string(volume[v]) + ", outside 0.." +
                                    std::to_string(protocol_.num_labels - 1) + " and 255 (" +
                                    std::string(name_of(protocol_.kind)) + " protocol)");
      }
    }
    throw std::logic_error("occupancy_accumulator: an invalid label was counted but not found");
  }

  protocol_spec protocol_;
  voxel_grid<> grid_;
  partition_options options_;
  std::vector<layer_group> groups_;
  occupancy_counts counts_;

  // Geometry of the partitions, fixed by the grid and options.
  std::vector<std::uint8_t> column_sector_;  // [x][y]
  std::vector<std::uint8_t> layer_group_;    // [z]; groups_.size() = in none
  std::size_t cells_per_sector_ = 1;         // layer groups + 1 (none)
  std::vector<std::uint8_t> cell_of_voxel_;  // sector · cells_per_sector_ + group
  std::vector<std::uint8_t> block_sector_;   // per block of 64 voxels
  struct segment {
    std::uint64_t bits;
    std::uint8_t sector;
  };
  std::vector<segment> mixed_segments_;       // of the mixed blocks, in order
  std::vector<std::uint32_t> segment_begin_;  // per block, into mixed_segments_
  std::vector<std::uint8_t> block_cell_;      // the scan's shortcut, or empty
  std::array<std::uint8_t, 64> lane_cell_{};
  std::vector<std::uint64_t> sector_voxels_, group_voxels_;
  std::vector<std::vector<std::uint8_t>> fov_regions_;
  std::size_t side2_ = 0;  // (num_labels + 1)², the counters of a table

  // Per-frame scratch, kept to avoid reallocating.
  std::vector<std::uint16_t> keys16_;
  std::vector<std::uint32_t> keys32_;
  std::vector<std::uint8_t> packed_gt_, packed_pred_, packed_cell_;
  std::vector<std::uint64_t> visible_bits_, visible_sector_, visible_group_, per_layer_, frame_;
  std::array<std::uint64_t, 64> lane_visible_{};
  std::vector<std::uint32_t> tables_, region_table_;
};

}  // namespace sphereocc
