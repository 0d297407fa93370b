// Fuzz target of the .npz reader (parse_npz), with caps small enough for a
// fuzzer's memory: every input is rejected with io_error or gives arrays that
// keep npy_array's invariant.
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_replay.hpp"
#include "sphereocc/io/npz.hpp"

namespace io = sphereocc::io;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  std::map<std::string, io::npy_array> arrays;
  try {
    arrays = io::parse_npz(bytes, "input", {1 << 24, 1 << 26});
  } catch (const io::io_error&) {
    return 0;
  }
  for (const auto& [name, a] : arrays) {
    if (io::detail::shape_bytes(a.shape.dims(), sphereocc::dtype_size(a.type)) != a.data.size()) __builtin_trap();
  }
  return 0;
}
