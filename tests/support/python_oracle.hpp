// Runs a Python oracle script (numpy / PyTorch, with the interpreter named by
// SPHEREOCC_PYTHON) and reads back the named arrays it prints.
//
// Wire format, written by tools/oracle_io.py: for each array a text line
// "array <name> <dtype> <ndim> <d0> ... <dn-1>\n" followed by the raw
// little-endian C-order bytes; dtype is one of f4 f8 i4 i8 u1; the stream
// ends with "end\n". Anything else is a test failure, never a silent result.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace sphereocc::test {

struct oracle_array {
  std::string dtype;
  std::vector<std::int64_t> shape;
  std::vector<unsigned char> bytes;

  std::int64_t size() const {
    std::int64_t n = 1;
    for (auto d : shape) n *= d;
    return n;
  }

  // Returns: the elements converted to T (any of the wire dtypes).
  template <class T>
  std::vector<T> as() const {
    std::vector<T> out(static_cast<std::size_t>(size()));
    auto convert = [&]<class S>(S) {
      for (std::size_t i = 0; i < out.size(); ++i) {
        S s;
        std::memcpy(&s, bytes.data() + i * sizeof(S), sizeof(S));
        out[i] = static_cast<T>(s);
      }
    };
    if (dtype == "f4") convert(float{});
    else if (dtype == "f8") convert(double{});
    else if (dtype == "i4") convert(std::int32_t{});
    else if (dtype == "i8") convert(std::int64_t{});
    else if (dtype == "u1") convert(std::uint8_t{});
    else throw std::runtime_error("oracle: unknown dtype " + dtype);
    return out;
  }
};

using oracle_result = std::map<std::string, oracle_array>;

inline std::size_t oracle_dtype_size(const std::string& dtype) {
  if (dtype == "f4" || dtype == "i4") return 4;
  if (dtype == "f8" || dtype == "i8") return 8;
  if (dtype == "u1") return 1;
  throw std::runtime_error("oracle: unknown dtype " + dtype);
}

inline std::string python_command(const std::string& script, const std::string& args) {
  return std::string(SPHEREOCC_PYTHON) + " " + SPHEREOCC_SOURCE_DIR + "/" + script + " " + args;
}

// Runs `SPHEREOCC_PYTHON SPHEREOCC_SOURCE_DIR/<script> <args>` for its effect
// (files it writes). Throws std::runtime_error when it fails.
inline void run_python(const std::string& script, const std::string& args) {
  const std::string command = python_command(script, args);
  if (std::system(command.c_str()) != 0) throw std::runtime_error("python: failed: " + command);
}

// Runs `SPHEREOCC_PYTHON SPHEREOCC_SOURCE_DIR/<script> <args>`.
// Returns: every array the script printed, by name.
// Throws std::runtime_error when the script fails or its output is malformed.
inline oracle_result run_python_oracle(const std::string& script, const std::string& args = "") {
  const std::string command = python_command(script, args);
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) throw std::runtime_error("oracle: cannot start " + command);
  std::string out;
  char buffer[1 << 16];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) out.append(buffer, n);
  if (pclose(pipe) != 0) throw std::runtime_error("oracle: failed: " + command);

  oracle_result result;
  std::size_t pos = 0;
  for (;;) {
    const auto eol = out.find('\n', pos);
    if (eol == std::string::npos) throw std::runtime_error("oracle: truncated output of " + command);
    std::istringstream line(out.substr(pos, eol - pos));
    pos = eol + 1;
    std::string tag;
    line >> tag;
    if (tag == "end") return result;
    if (tag != "array") throw std::runtime_error("oracle: unexpected line in output of " + command);
    oracle_array a;
    std::string name;
    int ndim = 0;
    line >> name >> a.dtype >> ndim;
    a.shape.resize(static_cast<std::size_t>(ndim));
    for (auto& d : a.shape) line >> d;
    if (!line) throw std::runtime_error("oracle: bad array header in output of " + command);
    const auto nbytes = static_cast<std::size_t>(a.size()) * oracle_dtype_size(a.dtype);
    if (out.size() - pos < nbytes) throw std::runtime_error("oracle: array " + name + " truncated");
    a.bytes.assign(out.begin() + static_cast<std::ptrdiff_t>(pos),
                   out.begin() + static_cast<std::ptrdiff_t>(pos + nbytes));
    pos += nbytes;
    result.emplace(name, std::move(a));
  }
}

}  // namespace sphereocc::test
