// Fuzz target of the scenes file reader (parse_scene_file, the --scenes file
// of sphereocc-eval): every input is rejected with io_error or reads into
// names that are non-empty, valid UTF-8 without blanks or control
// characters, with fine scene ids 1..13, and that read back unchanged from
// the file "<name> <id>" lines make of them.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_replay.hpp"
#include "sphereocc/metrics/scene_file.hpp"

namespace io = sphereocc::io;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  sphereocc::scene_map scenes;
  try {
    scenes = sphereocc::parse_scene_file(text, "input");
  } catch (const io::io_error&) {
    return 0;
  }
  if (scenes.empty() || scenes.size() > sphereocc::max_scene_entries) __builtin_trap();
  std::string again;
  for (const auto& [name, id] : scenes) {
    if (name.empty() || sphereocc::detail::find_invalid_utf8(name) || id < 1 || id > sphereocc::num_scenes)
      __builtin_trap();
    for (const char c : name)
      if (static_cast<unsigned char>(c) <= 0x20 || c == 0x7f) __builtin_trap();
    again += name + " " + std::to_string(id) + "\n";
  }
  if (sphereocc::parse_scene_file(again, "round trip") != scenes) __builtin_trap();  // an exception is a finding
  return 0;
}
