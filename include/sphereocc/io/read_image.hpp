// An image file of either format, chosen by its extension, and its RGB samples.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sphereocc/io/png.hpp"
#include "sphereocc/io/ppm.hpp"

namespace sphereocc::io {

// Returns: the image of a .png or .ppm file (extension case-insensitive).
// Throws io_error for another extension, and whatever the reader throws.
inline image read_image(const std::filesystem::path& path, const image_limits& limits = {}) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  if (ext == ".png") return read_png(path, limits);
  if (ext == ".ppm") return read_ppm(path, limits);
  throw io_error(path.string(), "not a .png or .ppm file");
}

// Returns: interleaved RGB samples of an RGB or RGBA image (alpha dropped).
// Throws io_error naming `file` for grey or grey + alpha images.
inline std::vector<std::uint8_t> rgb_samples(const image& im, const std::string& file) {
  if (im.channels == 3) return im.pixels;
  if (im.channels != 4)
    throw io_error(file, "needs an RGB or RGBA image, has " + std::to_string(im.channels) + " channels");
  std::vector<std::uint8_t> rgb;
  rgb.reserve(im.width * im.height * 3);
  for (std::size_t p = 0; p < im.width * im.height; ++p)
    rgb.insert(rgb.end(), &im.pixels[p * 4], &im.pixels[p * 4 + 3]);
  return rgb;
}

}  // namespace sphereocc::io
