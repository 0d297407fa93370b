// Shared pieces of the sampler benchmarks: the inputs written by
// bench/peers/sampling_peer.py (so that ours and the PyTorch peers run on the
// same data), SphereOcc's benchmark shapes, and the registration functions.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <xsimd/memory/xsimd_aligned_allocator.hpp>

namespace sphereocc::bench {

// Every benchmark buffer is 64-byte aligned, as the runtime's tensors
// (runtime/tensor.hpp) and PyTorch's are; std::vector's large blocks come from
// mmap at 16 bytes past a page, which splits every 64-byte row load of the
// samplers across two cache lines.
using buffer = std::vector<float, xsimd::aligned_allocator<float, 64>>;

// A lifting level of SphereOcc (docs/spec.md §4): voxel count, D, points, value map.
struct lifting_level {
  std::int64_t queries, dim, points, height, width;
};
inline constexpr lifting_level lifting_levels[] = {
    {100 * 100 * 8, 64, 2, 64, 312}, {50 * 50 * 4, 128, 4, 32, 156}, {25 * 25 * 2, 256, 8, 16, 78}};
inline constexpr std::int64_t heads = 8;

// A DCN stage of the ResNet-101 backbone at 2496 × 512: channels, map size.
struct dcn_stage {
  int stage;
  std::int64_t channels, height, width;
};
inline constexpr dcn_stage dcn_stages[] = {{3, 256, 32, 156}, {4, 512, 16, 78}};

// Returns: the float32 file DIR/name.f32 holding exactly `count` values.
// Throws std::runtime_error naming the file when it cannot be read or its
// size is not count · 4 bytes.
inline buffer load_input(const std::string& dir, const std::string& name, std::int64_t count) {
  const std::string path = dir + "/" + name + ".f32";
  std::error_code error;
  const auto bytes = std::filesystem::file_size(path, error);
  if (error) throw std::runtime_error(path + ": " + error.message());
  if (bytes != static_cast<std::uintmax_t>(count) * sizeof(float))
    throw std::runtime_error(path + ": " + std::to_string(bytes) + " bytes, expected " +
                             std::to_string(count * static_cast<std::int64_t>(sizeof(float))));
  buffer data(static_cast<std::size_t>(count));
  std::ifstream file(path, std::ios::binary);
  if (!file.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(bytes)))
    throw std::runtime_error(path + ": read failed");
  return data;
}

void register_deformable_attention(const std::string& dir);
void register_grid_sample(const std::string& dir);
void register_deformable_conv(const std::string& dir);
void register_bandwidth();

}  // namespace sphereocc::bench
