// Reduced fields of view of the paper's robustness study (docs/spec.md §5).
//
// Frame: the ERP camera of geometry/erp.hpp; θ = 0 (ego heading) is the image
// centre column. The horizontal FoV is reduced symmetrically from the left and
// right image boundaries, keeping |θ| ≤ h / 2; the vertical FoV is reduced from
// the top, keeping the lower part φ ≤ φ_min + v_fov. A pixel is kept when its
// centre is. Masked pixels are set to zero by the caller (apply_fov_mask).
// Angles in degrees, as the paper states them: 360, 300, 240, 180, 120
// horizontally, 136.7, 106.7, 76.7, 46.7 vertically.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/geometry/erp.hpp"

namespace sphereocc {

struct reduced_fov {
  double horizontal_deg = 360.0;
  double vertical_deg = 136.70;  // Spheriverse's full vertical FoV
};

// The paper's horizontal and vertical settings.
inline constexpr double paper_horizontal_fovs_deg[] = {360.0, 300.0, 240.0, 180.0, 120.0};
inline constexpr double paper_vertical_fovs_deg[] = {136.7, 106.7, 76.7, 46.7};

// Returns: whether direction (θ, φ) lies in the reduced FoV of the camera.
// NaN angles are outside. A vertical FoV at least the camera's keeps every
// elevation in the camera's range.
// Throws std::invalid_argument for a horizontal FoV outside (0, 360] or a
// vertical one that is not positive.
inline bool fov_keeps(const erp_camera& camera, const reduced_fov& fov, double azimuth, double elevation) {
  if (!(fov.horizontal_deg > 0 && fov.horizontal_deg <= 360))
    throw std::invalid_argument("reduced_fov: horizontal FoV " + std::to_string(fov.horizontal_deg) +
                                "° is outside (0, 360]");
  if (!(fov.vertical_deg > 0))
    throw std::invalid_argument("reduced_fov: vertical FoV " + std::to_string(fov.vertical_deg) + "° is not positive");
  const double half_h = fov.horizontal_deg * std::numbers::pi / 360.0;
  const double top = camera.phi_min + fov.vertical_deg * std::numbers::pi / 180.0;
  return std::abs(azimuth) <= half_h && elevation <= top && elevation >= camera.phi_min;
}

// Returns: H × W row-major mask, 1 where the pixel centre is kept.
inline std::vector<std::uint8_t> fov_mask(const erp_camera& camera, const reduced_fov& fov) {
  camera.validate();
  const auto w = static_cast<std::size_t>(camera.width), h = static_cast<std::size_t>(camera.height);
  std::vector<std::uint8_t> column(w), mask(w * h);
  std::vector<std::uint8_t> row(h);
  for (std::size_t j = 0; j < w; ++j)
    column[j] =
        fov_keeps(camera, fov, erp_to_spherical(camera, static_cast<double>(j) + 0.5, 0.5).azimuth, camera.phi_min);
  for (std::size_t i = 0; i < h; ++i)
    row[i] = fov_keeps(camera, fov, 0.0, erp_to_spherical(camera, 0.5, static_cast<double>(i) + 0.5).elevation);
  for (std::size_t i = 0; i < h; ++i)
    for (std::size_t j = 0; j < w; ++j) mask[i * w + j] = row[i] & column[j];
  return mask;
}

// Sets to zero every pixel of an H × W × C interleaved image outside the mask.
// Throws std::invalid_argument when the image is not mask.size() · channels long.
template <class P>
void apply_fov_mask(std::span<const std::uint8_t> mask, std::span<P> image, std::size_t channels) {
  if (channels == 0 || image.size() != mask.size() * channels)
    throw std::invalid_argument("apply_fov_mask: image size does not match the mask");
  for (std::size_t p = 0; p < mask.size(); ++p)
    if (!mask[p])
      for (std::size_t c = 0; c < channels; ++c) image[p * channels + c] = P{};
}

}  // namespace sphereocc
