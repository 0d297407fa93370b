// What the programs that take an ERP image share: the elevation-range
// option, and turning any panorama into the network camera's input.
#pragma once

#include <cstdio>
#include <numbers>
#include <optional>
#include <string>

#include <sphereocc/io/image.hpp>
#include <sphereocc/spherical_image/resample.hpp>

#include "cli.hpp"

namespace sphereocc::cli {

// Returns: the range named by text, `full` (the whole sphere), `spheriverse`
// (docs/spec.md §1) or MIN,MAX in degrees with −90 ≤ MIN < MAX ≤ 90;
// nullopt for anything else.
inline std::optional<erp_range> parse_erp_range(const std::string& text) {
  if (text == "full") return erp_range::full_sphere();
  if (text == "spheriverse") return erp_range::spheriverse();
  const auto comma = text.find(',');
  if (comma == std::string::npos) return std::nullopt;
  const auto lo = parse_finite(text.substr(0, comma)), hi = parse_finite(text.substr(comma + 1));
  if (!lo || !hi || !(*lo >= -90 && *lo < *hi && *hi <= 90)) return std::nullopt;
  return erp_range{*lo * std::numbers::pi / 180, *hi * std::numbers::pi / 180};
}

// --range R (or another name): an ERP's elevation range.
inline option range_option(std::string name = "--range",
                           std::string help = "the image's elevation range (default: the whole sphere)",
                           std::string fallback = {}) {
  return text(std::move(name), "full|spheriverse|MIN,MAX", std::move(help), std::move(fallback));
}

// Returns: the range the option gives (or its default), nullopt when it has
// neither; exits as a usage error for a value parse_erp_range refuses.
inline std::optional<erp_range> range_of(const arguments& a, std::string_view name = "--range") {
  return a.convert(name, parse_erp_range, "full, spheriverse or MIN,MAX degrees with -90 <= MIN < MAX <= 90");
}

// Returns: "[MIN, MAX] deg" of r.
inline std::string range_text(const erp_range& r) {
  char text[64];
  std::snprintf(text, sizeof text, "[%.2f, %.2f] deg", r.phi_min * 180 / std::numbers::pi,
                r.phi_max * 180 / std::numbers::pi);
  return text;
}

// An ERP image made the network's input, and a sentence saying how.
struct network_image {
  io::image image;
  std::string how;
};

// Returns: `im` as the input of the network camera `net`: unchanged when it
// has the camera's size and no range was given (it is taken to be of the
// camera's range), else resampled (spherical_image/resample.hpp, bilinear
// with the area filter) from range `given`, the whole sphere by default.
inline network_image to_network_camera(io::image im, std::optional<erp_range> given, const erp_camera& net,
                                       thread_pool& pool) {
  const erp_range target{net.phi_min, net.phi_max};
  const auto w = static_cast<std::size_t>(net.width), h = static_cast<std::size_t>(net.height);
  const std::string size = std::to_string(im.width) + "x" + std::to_string(im.height);
  if (!given && im.width == w && im.height == h)
    return {std::move(im),
            "used as is: " + size + ", the network camera's size, taken as its range " + range_text(target)};
  const erp_range from = given.value_or(erp_range::full_sphere());
  io::image out{w, h, im.channels, std::vector<std::uint8_t>(w * h * im.channels)};
  resample_erp<std::uint8_t>(view(std::as_const(im)), from, view(out), target, image_interpolation::bilinear, pool);
  return {std::move(out), "resampled from a " + size + " ERP of " + range_text(from) + " to the network camera " +
                              std::to_string(w) + "x" + std::to_string(h) + " of " + range_text(target)};
}

}  // namespace sphereocc::cli
