// The samplers on plain std::vector memory, without the runtime: PyTorch's
// grid_sample with and without the 360° wrap, and multi-scale deformable
// attention (mmcv's operator). Every kernel is a function of spans with an
// explicit shape; the layouts are documented in docs/sampling.md.
#include <cstdio>
#include <span>
#include <vector>

#include <sphereocc/sampling.hpp>

namespace so = sphereocc;

namespace {
void print(const char* what, std::span<const float> values) {
  std::printf("%s:", what);
  for (const float v : values) std::printf(" %.7g", static_cast<double>(v));
  std::printf("\n");
}
}  // namespace

int main() {
  // A feature map of an ERP image, [N = 1][C = 2][H = 4][W = 8] (channels
  // first, PyTorch's NCHW): value 100 c + 10 y + x, so every sample shows
  // which pixels it blended.
  const so::feature_map_shape shape{.batch = 1, .channels = 2, .height = 4, .width = 8};
  std::vector<float> map(2 * 4 * 8);
  for (int c = 0; c < 2; ++c)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 8; ++x) map[(c * 4 + y) * 8 + x] = static_cast<float>(100 * c + 10 * y + x);

  // Three points in docs/spec.md §1's normalised coordinates s ∈ [0, 1]², as
  // grid_sample's (x, y) = 2 s − 1, grid [N][H_out = 1][W_out = 3][2]: one just
  // left of the right edge (θ ≈ +π), one just right of the left edge (θ ≈ −π),
  // one inside the map.
  const float s[3][2] = {{0.99f, 0.5f}, {0.01f, 0.5f}, {0.4f, 0.3f}};
  std::vector<float> grid(2 * 3);
  for (std::size_t i = 0; i < grid.size(); ++i) grid[i] = 2 * s[i / 2][i % 2] - 1;

  // Output [N][C][1][3]. With zeros padding (PyTorch's default) the columns
  // past the edges read 0; with wrap_x column 8 is column 0: the image is
  // periodic in azimuth. Rows outside the map read 0 either way.
  std::vector<float> zeros(2 * 3), wrapped(2 * 3);
  so::grid_sample<float>(map, shape, grid, 1, 3, zeros);
  so::grid_sample<float>(map, shape, grid, 1, 3, wrapped, {.padding = so::sampling_padding::wrap_x()});
  print("grid_sample zeros [c][point]", zeros);
  print("grid_sample wrap_x [c][point]", wrapped);

  // Deformable attention: value [B = 1][S = 4·8 rows][M = 2 heads][D = 4],
  // the rows of one 4 × 8 level in (y, x) order; channel d of head m at pixel
  // (y, x) is 1000 m + 100 d + 10 y + x.
  const so::deformable_attention_shape a{
      .batch = 1, .queries = 2, .heads = 2, .head_dim = 4, .points = 2, .value_rows = 32};
  const so::attention_level levels[] = {{.height = 4, .width = 8, .start = 0}};
  std::vector<float> value(32 * 2 * 4);
  for (int row = 0; row < 32; ++row)
    for (int m = 0; m < 2; ++m)
      for (int d = 0; d < 4; ++d)
        value[(row * 2 + m) * 4 + d] = static_cast<float>(1000 * m + 100 * d + 10 * (row / 8) + row % 8);

  // Locations [B][Q][M][L][P][2] as s ∈ [0, 1]² and weights [B][Q][M][L][P]
  // (softmax outputs in the network: each head's weights sum to 1). Query 0
  // looks across the seam, query 1 inside the map.
  const std::vector<float> locations = {0.98f, 0.40f, 0.03f, 0.60f, 0.95f, 0.10f, 0.99f, 0.90f,   // query 0
                                        0.30f, 0.50f, 0.55f, 0.45f, 0.20f, 0.20f, 0.70f, 0.80f};  // query 1
  const std::vector<float> weights = {0.25f, 0.75f, 0.5f, 0.5f, 0.9f, 0.1f, 0.4f, 0.6f};

  // Output [B][Q][M·D], zeros padding (mmcv's) and the 360° wrap.
  std::vector<float> attended(2 * 2 * 4), attended_wrap(2 * 2 * 4);
  so::multi_scale_deformable_attention<float>(value, levels, locations, weights, attended, a);
  so::multi_scale_deformable_attention<float>(value, levels, locations, weights, attended_wrap, a,
                                              so::sampling_padding::wrap_x());
  print("attention zeros [q][m][d]", attended);
  print("attention wrap_x [q][m][d]", attended_wrap);

  // Shapes are checked before anything is read: a span of the wrong size is
  // an exception, never a read past the end.
  try {
    so::grid_sample<float>(std::span(map).first(10), shape, grid, 1, 3, zeros);
  } catch (const std::invalid_argument& e) {
    std::printf("a wrong size: %s\n", e.what());
  }
  return 0;
}
