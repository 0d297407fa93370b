// The scenes file of an evaluation: the fine scene (docs/spec.md §6) of each
// frame or sequence directory, which the occupancy metrics split by
// (occupancy_frame::scene). sphereocc-eval reads it from --scenes.
//
// Format (UTF-8 text, one entry a line):
//   # sequence or frame, fine scene
//   seq_a 3
//   seq_b forest tracks
// - An entry is "<name> <scene>": the name runs up to the first space or tab
//   (a frame key or a directory name; it cannot hold blanks), the scene is
//   the rest of the line without its surrounding blanks: a decimal id 1..13
//   (leading zeros allowed) or a fine scene's name (scene_by_name: ASCII case
//   ignored, its inner spaces exactly as the taxonomy spells them).
// - Blank lines and lines whose first non-blank character is '#' are
//   skipped; there are no comments after an entry.
// - Lines end with LF or CRLF (one CR before the LF is dropped); the last
//   line needs no line end. One UTF-8 byte order mark at the very start is
//   skipped.
// - Checked as hostile, each an io_error "<file>: line <n>: <problem>" (lines
//   counted from 1): invalid UTF-8; a control character (NUL, a lone CR, any
//   byte below 0x20 but tab, DEL); a byte order mark after the start (as
//   files joined with cat leave); a line longer than max_scene_line_bytes;
//   a name without scene; a scene that is neither an id 1..13 nor a name; a
//   name given twice (even with the same scene); an entry past
//   max_scene_entries. A text larger than max_scene_file_bytes, and one
//   without any entry (empty, or only blanks and comments), is an io_error
//   "<file>: <problem>".
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "sphereocc/detail/json_reader.hpp"
#include "sphereocc/io/error.hpp"
#include "sphereocc/io/file.hpp"
#include "sphereocc/taxonomy/scene_taxonomy.hpp"

namespace sphereocc {

inline constexpr std::size_t max_scene_file_bytes = std::size_t{64} << 20;
inline constexpr std::size_t max_scene_line_bytes = 4096;
// A dataset's frames and sequences, with room to spare (nuScenes has 40 157
// samples); it bounds the map a hostile file can make to about 150 MB.
inline constexpr std::size_t max_scene_entries = std::size_t{1} << 20;

// Name → fine scene id 1..13; find() takes a std::string_view.
using scene_map = std::map<std::string, int, std::less<>>;

namespace detail {

// Returns: the fine scene id an entry's scene text names, or nullopt.
inline std::optional<int> scene_of_text(std::string_view text) {
  if (!text.empty() && text.find_first_not_of("0123456789") == std::string_view::npos) {
    const auto digits = text.substr(std::min(text.find_first_not_of('0'), text.size()));
    if (digits.size() > 2) return std::nullopt;
    int id = 0;
    for (const char c : digits) id = 10 * id + (c - '0');
    if (id >= 1 && id <= num_scenes) return id;
    return std::nullopt;
  }
  return scene_by_name(text);
}

}  // namespace detail

// Returns: name → fine scene id (1..13) of a scenes file's text (the
// header's format); source names the text in errors.
// Throws io::io_error "<source>: line <n>: <problem>" or "<source>:
// <problem>" for anything the header rules out.
inline scene_map parse_scene_file(std::string_view text, const std::string& source) {
  if (text.size() > max_scene_file_bytes)
    throw io::io_error(
        source, std::to_string(text.size()) + " bytes exceed the limit of " + std::to_string(max_scene_file_bytes));
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);
  scene_map out;
  for (std::size_t n = 1; !text.empty(); ++n) {
    const auto end = text.find('\n');
    std::string_view line = text.substr(0, end);
    text.remove_prefix(end == std::string_view::npos ? text.size() : end + 1);
    if (line.ends_with('\r')) line.remove_suffix(1);
    const auto error = [&](const std::string& problem) {
      return io::io_error(source, "line " + std::to_string(n) + ": " + problem);
    };
    if (line.size() > max_scene_line_bytes)
      throw error("longer than " + std::to_string(max_scene_line_bytes) + " bytes");
    if (const auto bad = sphereocc::detail::find_invalid_utf8(line))
      throw error("invalid UTF-8 at column " + std::to_string(*bad + 1));
    for (std::size_t i = 0; i < line.size(); ++i) {
      const auto c = static_cast<unsigned char>(line[i]);
      if ((c < 0x20 && c != '\t') || c == 0x7f) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02X", c);
        throw error(std::string("control character ") + hex + " at column " + std::to_string(i + 1));
      }
    }
    if (const auto bom = line.find("\xEF\xBB\xBF"); bom != std::string_view::npos)
      throw error("byte order mark at column " + std::to_string(bom + 1));
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos || line[first] == '#') continue;
    const auto gap = line.find_first_of(" \t", first);
    const auto rest = gap == std::string_view::npos ? gap : line.find_first_not_of(" \t", gap);
    if (rest == std::string_view::npos) throw error("expected '<name> <scene>'");
    const std::string_view name = line.substr(first, gap - first);
    const std::string_view scene = line.substr(rest, line.find_last_not_of(" \t") + 1 - rest);
    const auto id = detail::scene_of_text(scene);
    if (!id) throw error("'" + std::string(scene) + "' is not a scene id 1..13 or name");
    if (out.contains(name)) throw error("'" + std::string(name) + "' is given a second time");
    if (out.size() == max_scene_entries) throw error("more than " + std::to_string(max_scene_entries) + " entries");
    out.emplace(name, *id);
  }
  if (out.empty()) throw io::io_error(source, "no entries (lines '<name> <scene>')");
  return out;
}

// Reads a scenes file (header).
// Throws io::io_error naming the file when it cannot be read, exceeds
// max_scene_file_bytes or breaks the format.
inline scene_map read_scene_file(const std::filesystem::path& path) {
  const io::mapped_file file(path);
  const auto bytes = file.bytes();
  return parse_scene_file(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path.string());
}

}  // namespace sphereocc
