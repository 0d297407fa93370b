// Fuzz target of the .npy reader (parse_npy): every input is rejected with
// io_error or parses into an array that keeps npy_array's invariant and comes
// back unchanged from numpy.save's layout (write_npy's bytes).
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_replay.hpp"
#include "sphereocc/io/npy.hpp"

namespace io = sphereocc::io;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  io::npy_array a;
  try {
    a = io::parse_npy(bytes, "input");
  } catch (const io::io_error&) {
    return 0;
  }
  if (a.shape.rank() > io::max_npy_rank ||
      io::detail::shape_bytes(a.shape.dims(), sphereocc::dtype_size(a.type)) != a.data.size()) {
    __builtin_trap();
  }
  auto again = io::detail::npy_header_bytes(a.type, a.shape);
  again.insert(again.end(), a.data.begin(), a.data.end());
  const auto b = io::parse_npy(again, "round trip");  // an exception here is a finding
  if (b.type != a.type || b.shape != a.shape || b.data != a.data) __builtin_trap();
  return 0;
}
