// Whole-file access (POSIX): what every reader and writer of sphereocc::io
// uses, and the one writer of the command-line programs' outputs.
//
// Reading: a read-only private mmap of a regular file, so a parser sees the
// file as one byte span and checks every size and offset against its length
// before it touches the bytes. A file that another process truncates while it
// is mapped makes later reads of the lost pages raise SIGBUS; that is the
// price of mapping, the same as for upstream safetensors.
//
// Writing: into a temporary file beside the target, renamed over it at the
// end, so that no reader ever sees a partial file (a crash or a full disk
// leaves the old file, or none) and a mapping of the old file (a
// mapped_file, or tensors viewing one) keeps the old contents.
//
// Thread safety: functions and distinct objects may be used from any threads
// at once; two writers of one path at once each leave a whole file, the later
// rename winning.
#pragma once

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "sphereocc/io/error.hpp"

namespace sphereocc::io {

namespace detail {

// Returns: "<what>: <strerror(errno)>", for io_error messages.
inline std::string system_problem(const std::string& what) { return what + ": " + std::strerror(errno); }

// A file descriptor closed on scope exit.
class unique_fd {
 public:
  explicit unique_fd(int fd) noexcept : fd_(fd) {}
  unique_fd(const unique_fd&) = delete;
  unique_fd& operator=(const unique_fd&) = delete;
  ~unique_fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const noexcept { return fd_; }
  // Returns: 0 on success, -1 with errno set; the descriptor is gone either way.
  int close() noexcept { return ::close(std::exchange(fd_, -1)); }

 private:
  int fd_;
};

}  // namespace detail

// A read-only memory map of a whole regular file; an empty file gives an
// empty span.
// Throws: io_error naming the file when it cannot be opened, is not a regular
// file (a directory, FIFO or device), or cannot be mapped.
class mapped_file {
 public:
  explicit mapped_file(const std::filesystem::path& path) {
    const std::string name = path.string();
    detail::unique_fd fd(::open(name.c_str(), O_RDONLY | O_CLOEXEC));
    if (fd.get() < 0) throw io_error(name, detail::system_problem("cannot open"));
    struct stat status {};
    if (::fstat(fd.get(), &status) != 0) throw io_error(name, detail::system_problem("cannot stat"));
    if (!S_ISREG(status.st_mode)) throw io_error(name, "not a regular file");
    size_ = static_cast<std::size_t>(status.st_size);
    if (size_ == 0) return;
    void* address = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd.get(), 0);
    if (address == MAP_FAILED) throw io_error(name, detail::system_problem("cannot map"));
    address_ = address;
  }

  mapped_file(mapped_file&& other) noexcept
      : address_(std::exchange(other.address_, nullptr)), size_(std::exchange(other.size_, 0)) {}
  mapped_file& operator=(mapped_file&& other) noexcept {
    if (this != &other) {
      unmap();
      address_ = std::exchange(other.address_, nullptr);
      size_ = std::exchange(other.size_, 0);
    }
    return *this;
  }
  mapped_file(const mapped_file&) = delete;
  mapped_file& operator=(const mapped_file&) = delete;
  ~mapped_file() { unmap(); }

  // Returns: the file's bytes, valid while this object lives (moves keep them).
  std::span<const std::byte> bytes() const noexcept {
    return {static_cast<const std::byte*>(address_), address_ ? size_ : 0};
  }

  // Drops the pages of the mapping this process holds resident
  // (madvise MADV_DONTNEED, safe on a read-only private map): the bytes stay
  // valid and are read again from the file (the page cache) when next
  // touched. For a reader done with most of a large file, such as a weights
  // file whose tensors were copied into another layout.
  void release_resident() const noexcept {
    if (address_) ::madvise(address_, size_, MADV_DONTNEED);
  }

 private:
  void unmap() noexcept {
    if (address_) ::munmap(address_, size_);
  }

  void* address_ = nullptr;
  std::size_t size_ = 0;
};

// Writes the concatenation of `pieces` to `path` (see the header comment).
// Throws: io_error naming `path` when the temporary file cannot be created,
// written or renamed; the temporary file is removed then and `path` is left
// as it was.
inline void write_file(const std::filesystem::path& path, std::span<const std::span<const std::byte>> pieces) {
  static std::atomic<unsigned> counter{0};
  const std::string name = path.string();
  std::string temporary;
  int raw_fd = -1;
  for (int attempt = 0; raw_fd < 0 && attempt < 100; ++attempt) {
    temporary = name + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
    raw_fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (raw_fd < 0 && errno != EEXIST) break;
  }
  if (raw_fd < 0) throw io_error(name, detail::system_problem("cannot create " + temporary));
  detail::unique_fd fd(raw_fd);
  auto fail = [&](const std::string& what) {
    const std::string problem = detail::system_problem(what);
    ::unlink(temporary.c_str());
    throw io_error(name, problem);
  };
  for (const auto piece : pieces) {
    for (std::size_t done = 0; done < piece.size();) {
      const ::ssize_t n = ::write(fd.get(), piece.data() + done, piece.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n == 0) errno = EIO;
      if (n <= 0) fail("cannot write " + temporary);
      done += static_cast<std::size_t>(n);
    }
  }
  if (fd.close() != 0) fail("cannot close " + temporary);
  if (::rename(temporary.c_str(), name.c_str()) != 0) fail("cannot rename " + temporary);
}

// Writes `text` to `path`, as the pieces form above.
inline void write_file(const std::filesystem::path& path, std::string_view text) {
  const std::span<const std::byte> piece(reinterpret_cast<const std::byte*>(text.data()), text.size());
  write_file(path, std::span(&piece, 1));
}

}  // namespace sphereocc::io
