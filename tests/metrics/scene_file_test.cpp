// The scenes file reader: every fine scene by id and by name, the line ends
// and byte order mark it accepts, and hostile texts (every documented
// problem, texts that are bad throughout, random bytes) rejected with an
// io_error naming the file and the line.
#include <catch2/catch.hpp>

#include <cctype>
#include <cstddef>
#include <fstream>
#include <random>
#include <string>

#include "io/io_test_support.hpp"
#include "sphereocc/metrics/scene_file.hpp"

using namespace sphereocc;

namespace {

std::string upper(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

// Every fine scene twice: "i<k> <k>" and "n<k>  <NAME OF k>  " (blanks around), with comments and blank lines.
std::string every_scene(const std::string& eol) {
  std::string text = "# frame or sequence, fine scene" + eol + eol;
  for (const auto& s : scenes) {
    text += "i" + std::to_string(s.id) + "\t0" + std::to_string(s.id) + eol;
    text += "  n" + std::to_string(s.id) + "  " + upper(s.name) + " \t" + eol + "   # " + std::string(s.name) + eol;
  }
  return text;
}

void rejects(std::string_view text, const std::string& problem) {
  INFO("text: " << std::string(text.substr(0, 80)));
  try {
    (void)parse_scene_file(text, "scenes.txt");
    FAIL("accepted");
  } catch (const io::io_error& e) {
    CHECK(e.file() == "scenes.txt");
    CHECK_THAT(e.problem(), Catch::StartsWith(problem));
  }
}

}  // namespace

TEST_CASE("parse_scene_file reads every fine scene by id and by name", "[metrics][scene_file]") {
  const auto map = parse_scene_file(every_scene("\n"), "scenes.txt");
  REQUIRE(map.size() == 2 * scenes.size());
  for (const auto& s : scenes) {
    CHECK(map.at("i" + std::to_string(s.id)) == s.id);
    CHECK(map.at("n" + std::to_string(s.id)) == s.id);
  }
  // CRLF line ends, a byte order mark, and a last line without line end read the same.
  CHECK(parse_scene_file("\xEF\xBB\xBF" + every_scene("\r\n"), "scenes.txt") == map);
  CHECK(parse_scene_file("seq_a 3", "s") == scene_map{{"seq_a", 3}});
  CHECK(parse_scene_file("seq_a 3\r\n", "s") == scene_map{{"seq_a", 3}});
  // Names are case-sensitive (they are file names), and at most max_scene_line_bytes long lines pass.
  CHECK(parse_scene_file("a 1\nA 2\n", "s") == scene_map{{"A", 2}, {"a", 1}});
  const std::string longest(max_scene_line_bytes - 2, 'k');
  CHECK(parse_scene_file(longest + " 9", "s") == scene_map{{longest, 9}});
}

TEST_CASE("parse_scene_file rejects each documented problem, naming the line", "[metrics][scene_file]") {
  rejects("", "no entries");
  rejects("\xEF\xBB\xBF", "no entries");
  rejects("# only a comment\n\n \t \r\n", "no entries");
  rejects("seq_a\n", "line 1: expected '<name> <scene>'");
  rejects("seq_a \t\n", "line 1: expected '<name> <scene>'");
  for (const char* scene :
       {"0", "14", "-1", "+3", "4294967297", "0014", "3 # comment", "urban", "forest  tracks", "3.0"})
    rejects("# c\nseq_a " + std::string(scene) + "\n", "line 2: '" + std::string(scene) + "' is not a scene");
  rejects("a 1\nb 2\na 1\n", "line 3: 'a' is given a second time");
  rejects(std::string("a 1\n\0b 2\n", 9), "line 2: control character 0x00 at column 1");
  rejects("a 1\rb 2\n", "line 1: control character 0x0D at column 4");
  rejects("a 1\r\r\n", "line 1: control character 0x0D at column 4");
  rejects("a\x7f 1\n", "line 1: control character 0x7F at column 2");
  rejects("a 1\nb\x1b[2J 2\n", "line 2: control character 0x1B at column 2");
  rejects("a\xff 1\n", "line 1: invalid UTF-8 at column 2");
  rejects("a\xc3 1\n", "line 1: invalid UTF-8 at column 2");
  rejects("a\xed\xa0\x80 1\n", "line 1: invalid UTF-8 at column 2");  // a surrogate
  rejects(
      "\xEF\xBB\xBF\xEF\xBB\xBF"
      "a 1",
      "line 1: byte order mark at column 1");  // only the first is skipped
  rejects(
      "a 1\n\xEF\xBB\xBF"
      "b 2",
      "line 2: byte order mark at column 1");
  rejects("a 1\n" + std::string(max_scene_line_bytes - 1, 'k') + " 9", "line 2: longer than 4096 bytes");
  rejects(std::string(max_scene_file_bytes + 1, '#'), std::to_string(max_scene_file_bytes + 1) + " bytes exceed");
}

TEST_CASE("parse_scene_file caps the number of entries", "[metrics][scene_file]") {
  // The error comes at the entry after max_scene_entries were taken.
  std::string text;
  for (std::size_t i = 0; i <= max_scene_entries; ++i) text += std::to_string(i) + " 1\n";
  rejects(text, "line " + std::to_string(max_scene_entries + 1) + ": more than 1048576 entries");
}

TEST_CASE("parse_scene_file rejects texts that are hostile throughout", "[metrics][scene_file]") {
  // Every entry's scene out of range, every byte NUL, every line too long,
  // every name repeated: rejected at the first line that shows it.
  std::string out_of_range, too_long, repeated;
  for (int i = 0; i < 10000; ++i) {
    out_of_range += "f" + std::to_string(i) + " " + std::to_string(14 + i) + "\n";
    too_long += std::string(max_scene_line_bytes + 1, 'x') + "\n";
    repeated += "same " + std::to_string(1 + i % num_scenes) + "\n";
  }
  rejects(out_of_range, "line 1: '14' is not a scene");
  rejects(std::string(max_scene_line_bytes, '\0'), "line 1: control character 0x00 at column 1");
  rejects(too_long, "line 1: longer than");
  rejects(repeated, "line 2: 'same' is given a second time");
  rejects(std::string(max_scene_line_bytes, '\xff'), "line 1: invalid UTF-8 at column 1");
  rejects(std::string(1 << 16, '\n'), "no entries");

  // Random bytes, random texts of the format's own characters and of
  // mostly well-formed ones: each is rejected with an io_error or reads into
  // names without blanks and ids 1..13.
  std::mt19937 rng(20261217);
  static constexpr char hostile[] = "ab 1\t3#\r\n\xEF\xBB\xBF\xc3\xa9\x80\0forest tracks 09";
  const std::string alphabets[] = {std::string(hostile, sizeof hostile - 1), "abc 13\n\n\t#"};
  int accepted = 0;
  for (int k = 0; k < 6000; ++k) {
    std::string text(rng() % (k % 3 == 2 ? 24 : 200), '\0');
    for (auto& c : text)
      c = k % 3 == 0 ? static_cast<char>(rng()) : alphabets[k % 3 - 1][rng() % alphabets[k % 3 - 1].size()];
    scene_map map;
    try {
      map = parse_scene_file(text, "random");
    } catch (const io::io_error& e) {
      CHECK(e.file() == "random");
      continue;
    }
    ++accepted;
    for (const auto& [name, id] : map) {
      CHECK_FALSE(name.empty());
      CHECK(name.find_first_of(" \t\n") == std::string::npos);
      CHECK((id >= 1 && id <= num_scenes));
    }
  }
  CHECK(accepted > 0);  // the alphabet makes some valid files, so the invariants were checked
}

TEST_CASE("read_scene_file reads a file and names it in errors", "[metrics][scene_file]") {
  test::scratch_dir dir;
  const auto path = dir / "scenes.txt";
  std::ofstream(path, std::ios::binary) << "\xEF\xBB\xBF# sequences\r\nseq_a 3\r\nseq_b Forest Tracks\r\n";
  CHECK(read_scene_file(path) == scene_map{{"seq_a", 3}, {"seq_b", 11}});
  std::ofstream(path, std::ios::binary) << "seq_a 3\nseq_b 99\n";
  CHECK_THROWS_WITH(read_scene_file(path), path.string() + ": line 2: '99' is not a scene id 1..13 or name");
  CHECK_THROWS_AS(read_scene_file(dir / "missing.txt"), io::io_error);
  CHECK_THROWS_WITH(read_scene_file(dir.path()), dir.path().string() + ": not a regular file");
}
