// Helpers shared by the tests of sphereocc::io: a scratch directory, file
// bytes, and the check that a call fails with an io_error naming the file and
// the problem.
#pragma once

#include <catch2/catch.hpp>

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "sphereocc/io/error.hpp"
#include "support/python_oracle.hpp"

namespace sphereocc::test {

// A fresh directory under the system temporary directory, removed with its
// contents when the object goes.
class scratch_dir {
 public:
  scratch_dir() {
    std::random_device device;
    for (;;) {
      path_ = std::filesystem::temp_directory_path() / ("sphereocc-io-" + std::to_string(device()));
      if (std::filesystem::create_directory(path_)) break;
    }
  }
  scratch_dir(const scratch_dir&) = delete;
  scratch_dir& operator=(const scratch_dir&) = delete;
  ~scratch_dir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline std::vector<std::byte> file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in);
  const std::vector<char> chars{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const auto bytes = std::as_bytes(std::span(chars));
  return {bytes.begin(), bytes.end()};
}

inline void write_bytes(const std::filesystem::path& path, std::span<const std::byte> bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  REQUIRE(out);
}

inline std::vector<std::byte> to_bytes(std::string_view text) {
  const auto bytes = std::as_bytes(std::span(text));
  return {bytes.begin(), bytes.end()};
}

// Checks that `call()` throws io_error whose message is "<file>: ..." and
// contains `fragment`.
template <class Call>
void require_io_error(Call&& call, const std::string& file, const std::string& fragment) {
  try {
    call();
  } catch (const sphereocc::io::io_error& e) {
    INFO("message: " << e.what());
    CHECK(e.file() == file);
    CHECK(std::string_view(e.what()).starts_with(file + ": "));
    CHECK_THAT(e.what(), Catch::Contains(fragment));
    return;
  }
  FAIL("no io_error thrown; expected one containing \"" << fragment << "\"");
}

// A hostile input, a fragment of the error it must raise, and the limits
// (the parser's own type; monostate for parsers without) to parse it with.
template <class Limits = std::monostate>
struct bad_input {
  bad_input(const char* what, std::string_view bytes, const char* fragment, Limits limits = {})
      : what(what), bytes(to_bytes(bytes)), fragment(fragment), limits(limits) {}
  bad_input(const char* what, std::vector<std::byte> bytes, const char* fragment, Limits limits = {})
      : what(what), bytes(std::move(bytes)), fragment(fragment), limits(limits) {}

  const char* what;
  std::vector<std::byte> bytes;
  const char* fragment;
  Limits limits;
};

// Checks that parse(case) throws io_error naming `file` with each case's fragment.
template <class Limits, class Parse>
void require_rejected(const std::vector<bad_input<Limits>>& cases, const std::string& file, Parse&& parse) {
  for (const auto& c : cases) {
    INFO("case: " << c.what);
    require_io_error([&] { (void)parse(c); }, file, c.fragment);
  }
}

// Runs the oracle `script` (under tools/) with --seed and --dir, writing its
// files into `dir`. The caller INFOs the seed so that failures print it.
inline oracle_result run_oracle_into(const std::string& script, int seed, const scratch_dir& dir) {
  return run_python_oracle("tools/" + script, "--seed " + std::to_string(seed) + " --dir " + dir.path().string());
}

}  // namespace sphereocc::test
