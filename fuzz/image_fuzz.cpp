// Fuzz target of the image readers: the input goes to parse_png when it
// starts with the PNG signature and to parse_ppm otherwise, with caps small
// enough for a fuzzer's memory. Every input is rejected with io_error or
// gives an image that keeps image's invariant and survives a PNG
// write-then-read round trip unchanged.
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_replay.hpp"
#include "sphereocc/io/png.hpp"
#include "sphereocc/io/ppm.hpp"

namespace io = sphereocc::io;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  const io::image_limits limits{4096, 1 << 24};
  const bool png = size >= 8 && std::equal(io::detail::png_signature.begin(), io::detail::png_signature.end(), data);
  io::image im;
  try {
    im = png ? io::parse_png(bytes, "input", limits) : io::parse_ppm(bytes, "input", limits);
  } catch (const io::io_error&) {
    return 0;
  }
  io::detail::check_image("input", im);  // throws, escaping as a finding, if the invariant breaks
  const auto again = io::parse_png(io::encode_png(im), "round trip", limits);
  if (again.width != im.width || again.height != im.height || again.channels != im.channels ||
      again.pixels != im.pixels) {
    __builtin_trap();
  }
  return 0;
}
