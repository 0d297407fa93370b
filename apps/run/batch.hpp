// sphereocc-run's batch mode: many frames through one network.
//
// Frames: the .png/.ppm files under --images DIR (recursive), or the paths
// listed in --list FILE (one a line, '#' comments, blank lines skipped),
// relative to --images DIR when given, else to the list's directory; a
// listed path may not be absolute nor climb out with "..". Frames are sorted
// by their relative path; --shard k/n takes the k-th of n contiguous slices
// of that order (the slicing of sphereocc-eval). A frame's output is
// --out DIR/<relative path with the extension replaced by .npy>: the dense
// uint8 labels [X][Y][Z].
//
// Resuming: outputs are written atomically (a temporary file renamed over the
// target, io::write_npy), so an output that exists is complete; frames whose
// output exists are skipped unless --overwrite, and the temporaries a killed
// run left beside the outputs to be written are removed when the batch
// starts (so one shard must not run in two processes at once).
// SIGINT and SIGTERM stop the batch after the frame in flight (exit status
// 128 + the signal); rerunning the same command resumes it.
//
// Overlap: frame i + 1 is read and preprocessed on a second thread while the
// network runs frame i on the pool.
//
// Failures: a frame that cannot be read, has the wrong size or cannot be
// written is reported on stderr ("<file>: <problem>"), counted and skipped;
// --fail-fast stops at the first. The exit status is 0 when every frame of
// the shard has its output, 1 when any failed.
#pragma once

#include <algorithm>
#include <cctype>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <sphereocc/io/npy.hpp>
#include <sphereocc/runtime/tensor.hpp>

#include "../cli.hpp"

namespace sphereocc::batch {

namespace fs = std::filesystem;

// One frame: its image and where its labels go.
struct frame {
  fs::path image, output;
};

inline bool is_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".ppm";
}

// Returns: the relative image paths under `dir`, recursively.
// Throws std::runtime_error when `dir` is no directory.
inline std::vector<fs::path> images_under(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir.string() + ": not a directory");
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir, fs::directory_options::skip_permission_denied))
    if (e.is_regular_file() && is_image(e.path())) out.push_back(fs::relative(e.path(), dir));
  return out;
}

// Returns: the relative paths a list file names.
// Throws std::runtime_error naming the file and line for an absolute path, a
// path climbing out of the root with "..", or a list that cannot be read or
// is larger than 64 MiB.
inline std::vector<fs::path> images_listed(const fs::path& list) {
  constexpr std::uintmax_t max_bytes = std::uintmax_t{64} << 20;
  std::error_code ec;
  const auto size = fs::file_size(list, ec);
  if (ec) throw std::runtime_error(list.string() + ": cannot read (" + ec.message() + ")");
  if (size > max_bytes) throw std::runtime_error(list.string() + ": larger than 64 MiB");
  std::ifstream in(list);
  std::vector<fs::path> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto last = line.find_last_not_of(" \t\r");
    const fs::path p = fs::path(line.substr(first, last + 1 - first)).lexically_normal();
    const std::string where = list.string() + ":" + std::to_string(n) + ": '" + p.string() + "' ";
    if (p.is_absolute()) throw std::runtime_error(where + "is absolute; list paths relative to the dataset root");
    if (p.empty() || *p.begin() == "..") throw std::runtime_error(where + "is outside the dataset root");
    out.push_back(p);
  }
  return out;
}

// Returns: the frames of the relative paths under `root`, sorted by relative
// path, their outputs under `out`.
// Throws std::runtime_error when two images map to one output (a.png, a.ppm).
inline std::vector<frame> frames_of(std::vector<fs::path> relative, const fs::path& root, const fs::path& out) {
  std::sort(relative.begin(), relative.end());
  relative.erase(std::unique(relative.begin(), relative.end()), relative.end());
  std::vector<frame> frames;
  std::map<fs::path, fs::path> owner;
  for (const auto& r : relative) {
    fs::path o = out / r;
    o.replace_extension(".npy");
    if (const auto [it, fresh] = owner.emplace(o, r); !fresh)
      throw std::runtime_error((root / r).string() + " and " + (root / it->second).string() + " both map to " +
                               o.string());
    frames.push_back({root / r, std::move(o)});
  }
  return frames;
}

// --- writing outputs ---------------------------------------------------------
// The one place that knows how an output is made durable: io::write_npy
// writes through io/file.hpp's write_file, a temporary
// "<output>.tmp.<pid>.<n>" beside the output renamed over it.

inline void write_labels(const fs::path& output, std::span<const std::int64_t> shape,
                         std::span<const std::uint8_t> labels) {
  fs::create_directories(output.parent_path());
  io::write_npy<std::uint8_t>(output, shape, labels);
}

// Removes the temporaries "<output>.tmp.*" that a killed writer left beside
// any of `outputs`, reading each directory once.
inline void remove_stale_temporaries(const std::vector<fs::path>& outputs) {
  std::map<fs::path, std::set<std::string>> by_directory;
  for (const auto& o : outputs) by_directory[o.parent_path()].insert(o.filename().string());
  for (const auto& [dir, names] : by_directory) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      const auto tmp = name.rfind(".tmp.");
      if (tmp != std::string::npos && names.count(name.substr(0, tmp))) fs::remove(e.path(), ec);
    }
  }
}

// --- progress ----------------------------------------------------------------

// "[####....] 12/40 frames, 1.4 s/frame, ETA 0:39" on stderr, redrawn in place.
class progress {
 public:
  progress(std::size_t total, bool shown) : total_(total), shown_(shown && total > 0) {}

  void step() {
    ++done_;
    if (!shown_) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double per_frame = elapsed / static_cast<double>(done_);
    const auto eta = static_cast<long long>(per_frame * static_cast<double>(total_ - done_) + 0.5);
    constexpr std::size_t width = 30;
    const std::size_t filled = width * done_ / total_;
    std::fprintf(stderr, "\r[%s%s] %zu/%zu frames, %.2f s/frame, ETA %lld:%02lld ", std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done_, total_, per_frame, eta / 60, eta % 60);
    if (done_ == total_) std::fputc('\n', stderr);
    std::fflush(stderr);
  }

  // Ends a partly drawn bar before other output.
  void interrupt() const {
    if (shown_ && done_ != total_) std::fputc('\n', stderr);
  }

 private:
  std::size_t total_, done_ = 0;
  bool shown_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// --- the batch ---------------------------------------------------------------

struct options {
  cli::shard_spec shard;
  bool overwrite = false, fail_fast = false, progress = false;
};

struct summary {
  std::size_t frames = 0, written = 0, skipped = 0, failed = 0;
  int signal = 0;  // the signal that stopped the batch, 0 if none
};

namespace signals {
inline volatile std::sig_atomic_t stop_signal = 0;
inline void on_stop_signal(int s) { stop_signal = s; }
}  // namespace signals

// Runs `infer` on the shard's frames that need it. `decode` reads a frame's
// image into the network's input (on the prefetch thread; it must not touch
// the network's executor); `infer` runs it and returns the dense labels.
// Returns: the counts; prints each failure and a closing line to stderr.
inline summary run(const std::vector<frame>& all, const options& o, std::span<const std::int64_t> output_shape,
                   const std::function<rt::tensor(const fs::path&)>& decode,
                   const std::function<std::vector<std::uint8_t>(const rt::tensor&)>& infer) {
  const std::vector<frame> frames = cli::shard_slice(all, o.shard);
  summary s;
  s.frames = frames.size();
  std::vector<const frame*> todo;
  std::vector<fs::path> todo_outputs;
  for (const frame& f : frames) {
    if (!o.overwrite && fs::exists(f.output)) {
      ++s.skipped;
    } else {
      todo.push_back(&f);
      todo_outputs.push_back(f.output);
    }
  }
  remove_stale_temporaries(todo_outputs);
  signals::stop_signal = 0;
  std::signal(SIGINT, signals::on_stop_signal);
  std::signal(SIGTERM, signals::on_stop_signal);

  struct decoded {
    std::optional<rt::tensor> input;
    std::string error;
  };
  auto prefetch = [&](std::size_t i) {
    return std::async(std::launch::async, [&decode, f = todo[i]]() -> decoded {
      try {
        return {decode(f->image), {}};
      } catch (const std::exception& e) {
        return {std::nullopt, e.what()};
      }
    });
  };
  progress bar(todo.size(), o.progress);
  std::future<decoded> next;
  if (!todo.empty()) next = prefetch(0);
  for (std::size_t i = 0; i < todo.size() && !signals::stop_signal; ++i) {
    decoded d = next.get();
    if (i + 1 < todo.size()) next = prefetch(i + 1);
    const frame& f = *todo[i];
    try {
      if (!d.input) throw std::runtime_error(d.error);
      const std::vector<std::uint8_t> labels = infer(*d.input);
      write_labels(f.output, output_shape, labels);
      ++s.written;
    } catch (const std::exception& e) {
      ++s.failed;
      bar.interrupt();
      // Name the frame unless the problem already does.
      std::string what = e.what();
      if (what.find(f.image.string()) == std::string::npos && what.find(f.output.string()) == std::string::npos)
        what = f.image.string() + ": " + what;
      std::fprintf(stderr, "sphereocc-run: %s\n", what.c_str());
      if (o.fail_fast) break;
    }
    bar.step();
  }
  if (next.valid()) next.wait();
  s.signal = static_cast<int>(signals::stop_signal);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (s.signal) bar.interrupt();
  std::fprintf(stderr, "sphereocc-run: %zu frames: %zu written, %zu skipped (output exists), %zu failed%s\n", s.frames,
               s.written, s.skipped, s.failed, s.signal ? "; interrupted, rerun the command to resume" : "");
  return s;
}

// Returns: the exit status of a batch: 128 + the signal that stopped it, 1
// when a frame failed, else 0.
inline int exit_status(const summary& s) { return s.signal ? 128 + s.signal : s.failed ? 1 : 0; }

}  // namespace sphereocc::batch
