// The paper's LaTeX source, read at test time so that the taxonomy tests check
// the library's tables against the paper itself. Its path is the CMake
// variable SPHEREOCC_PAPER (tests/CMakeLists.txt); when the file is absent the
// paper checks are skipped with a warning and only the hand-transcribed
// checks run.
#pragma once

#include <catch2/catch.hpp>

#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace sphereocc::test {

inline const std::string paper_path = SPHEREOCC_PAPER;

// Returns: the paper's text, or nullopt (with a Catch warning) when absent.
inline std::optional<std::string> load_paper() {
  std::ifstream in(paper_path, std::ios::binary);
  if (!in) {
    WARN("paper not found at " << paper_path << ": skipping the checks against the paper");
    return std::nullopt;
  }
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Returns: the text between the first `from` and the next `to` after it.
// Fails the test when either is missing.
inline std::string section_of(const std::string& text, const std::string& from, const std::string& to) {
  const auto a = text.find(from);
  REQUIRE(a != std::string::npos);
  const auto b = text.find(to, a);
  REQUIRE(b != std::string::npos);
  return text.substr(a, b - a);
}

// Returns: every match of pattern in text, each as its capture groups 1..n.
inline std::vector<std::vector<std::string>> matches(const std::string& text, const std::string& pattern) {
  std::vector<std::vector<std::string>> out;
  const std::regex re(pattern);
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it) {
    std::vector<std::string> groups;
    for (std::size_t g = 1; g < it->size(); ++g) groups.push_back((*it)[g].str());
    out.push_back(std::move(groups));
  }
  return out;
}

// Returns: the cells of a table row, split at & but not at the escape \&.
inline std::vector<std::string> cells_of(const std::string& row) {
  std::vector<std::string> out(1);
  for (std::size_t p = 0; p < row.size(); ++p) {
    if (row[p] == '&' && (p == 0 || row[p - 1] != '\\')) out.emplace_back();
    else out.back() += row[p];
  }
  return out;
}

// Returns: s without LaTeX escapes of & and with "--" (en dash) as "-",
// trimmed of spaces.
inline std::string plain(const std::string& s) {
  std::string out;
  for (std::size_t p = 0; p < s.size(); ++p) {
    if (s.compare(p, 2, "\\&") == 0 || s.compare(p, 2, "--") == 0) {
      out += s[p] == '-' ? '-' : '&';
      ++p;
    } else {
      out += s[p];
    }
  }
  const auto b = out.find_first_not_of(' '), e = out.find_last_not_of(' ');
  return b == std::string::npos ? "" : out.substr(b, e - b + 1);
}

}  // namespace sphereocc::test
