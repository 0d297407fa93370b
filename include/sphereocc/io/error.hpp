// io_error: the one exception type of every reader and writer in sphereocc::io.
#pragma once

#include <stdexcept>
#include <string>

namespace sphereocc::io {

// A file (or named in-memory buffer) that cannot be read or written as asked.
// Invariant: what() is "<file>: <problem>"; file() and problem() are the parts.
class io_error : public std::runtime_error {
 public:
  io_error(const std::string& file, const std::string& problem)
      : std::runtime_error(file + ": " + problem), file_(file), problem_(problem) {}

  const std::string& file() const noexcept { return file_; }
  const std::string& problem() const noexcept { return problem_; }

 private:
  std::string file_;
  std::string problem_;
};

}  // namespace sphereocc::io
