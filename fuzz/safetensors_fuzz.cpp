// Fuzz target of the safetensors reader (parse_safetensors).
//
// Every input must either be rejected with io_error or parse into tensors
// whose views hold exactly shape · dtype bytes and which survive a
// write-then-read round trip unchanged; anything else (a crash, a sanitizer
// report, another exception, a round-trip difference) is a finding.
// Built with -DSPHEREOCC_FUZZ=ON this is a libFuzzer program; otherwise it
// is a replay program over files and directories (see fuzz_replay.hpp).
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_replay.hpp"
#include "sphereocc/io/safetensors.hpp"

namespace io = sphereocc::io;

namespace {

bool same_bytes(std::span<const std::byte> a, std::span<const std::byte> b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end());
}

void check_round_trip(const io::safetensors_file& file) {
  for (const auto& t : file.tensors()) {
    const auto [size, problem] = io::detail::tensor_bytes(t.dtype, t.shape.dims());
    if (!problem.empty() || size != t.data.size()) __builtin_trap();
  }
  const auto bytes = io::serialize_safetensors(file.tensors(), file.metadata(), "round trip");
  const auto again = io::parse_safetensors(bytes, "round trip");
  if (again.tensors().size() != file.tensors().size() || again.metadata() != file.metadata()) __builtin_trap();
  for (const auto& t : file.tensors()) {
    const auto& u = again.at(t.name);
    if (u.dtype != t.dtype || u.shape != t.shape || !same_bytes(u.data, t.data)) __builtin_trap();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  std::optional<io::safetensors_file> file;
  try {
    file.emplace(io::parse_safetensors(bytes, "input"));
  } catch (const io::io_error&) {
    return 0;  // rejected: the expected outcome of most inputs
  }
  check_round_trip(*file);  // any exception escaping here is a finding
  return 0;
}
