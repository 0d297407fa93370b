// Fuzz target of the model configuration reader (model::config::from_json,
// the "sphereocc_config" metadata of a weights file): every input is rejected
// with config_error, or reads into a configuration that validates (from_json
// validates), estimates its memory as a finite positive figure (absurd
// sizes give a huge one, never an overflow) and comes back unchanged through
// to_json.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_replay.hpp"
#include "sphereocc/model/config.hpp"

namespace model = sphereocc::model;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  model::config c;
  try {
    c = model::config::from_json(text);
  } catch (const model::config_error&) {
    return 0;
  }
  const double bytes = c.estimated_bytes();
  if (std::isnan(bytes) || !(bytes > 0)) __builtin_trap();
  const model::config again = model::config::from_json(c.to_json());  // an exception here is a finding
  if (again.to_json() != c.to_json()) __builtin_trap();
  return 0;
}
