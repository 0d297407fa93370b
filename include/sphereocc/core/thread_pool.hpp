// A small persistent thread pool and a static parallel_for over it: the
// threads every parallel kernel of the library (samplers, runtime ops,
// simulation, voxelisation) runs on, and that a program embedding the library
// may share with it or replace by its own pools.
//
// Work is split into contiguous chunks by a rule that depends only on the
// range and the pool's size, never on timing or on which thread runs a chunk,
// so a kernel whose chunks write disjoint outputs is deterministic; kernels
// that reduce must combine partial results in chunk order (or not split the
// reduced axis) to stay bit-exact across thread counts.
//
// Thread safety: parallel_for may be called from any number of threads at
// once, including from inside a chunk of the same pool (a kernel calling
// another kernel). The pool runs one call at a time on its workers; a call
// made while the pool is busy (by another thread, or nested in a running
// call) runs its chunks in order on the calling thread instead of waiting. A
// caller's chunks therefore only ever run on the pool's workers or on the
// caller's own thread, a caller never runs another caller's chunks, nested
// calls cannot deadlock, and the chunks (hence the results) are the same
// either way. Construction and destruction are not concurrent with calls.
//
// The default pool's thread count is the environment variable
// SPHEREOCC_NUM_THREADS when it is a whole number in [1, max_threads], else
// std::thread::hardware_concurrency().
#pragma once

#include <algorithm>
#include <cerrno>
#include <condition_variable>
#include <cstddef>
#include <cstdlib>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace sphereocc {

class thread_pool {
 public:
  // The most threads a pool takes (more are clamped to it).
  static constexpr std::size_t max_threads = 1024;

  // Starts threads − 1 workers: the caller of parallel_for is the first thread.
  // threads = 0 is taken as 1, more than max_threads as max_threads.
  explicit thread_pool(std::size_t threads) : size_(std::clamp<std::size_t>(threads, 1, max_threads)) {
    for (std::size_t t = 1; t < size_; ++t) workers_.emplace_back([this, t] { work(t); });
  }
  // Non-copyable and non-movable: the workers hold `this`.
  thread_pool(const thread_pool&) = delete;
  thread_pool& operator=(const thread_pool&) = delete;
  // Precondition: no parallel_for call is running.
  ~thread_pool() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
  }

  std::size_t size() const { return size_; }

  // Calls fn(begin, end) on the min(size(), n) contiguous chunks covering
  // [0, n), chunk t = [n·t/chunks, n·(t+1)/chunks), and returns when all are
  // done: chunk t on worker t, or every chunk in order on the calling thread
  // when the pool is busy (see the header). The first exception a chunk
  // throws is rethrown here, after the other chunks have finished. n = 0
  // calls nothing.
  void parallel_for(std::size_t n, const std::function<void(std::size_t, std::size_t)>& fn) {
    const std::size_t chunks = std::min(size_, n);
    if (chunks <= 1) {
      if (n > 0) fn(0, n);
      return;
    }
    std::unique_lock lock(mutex_);
    if (busy_) {
      lock.unlock();
      run_inline(n, chunks, fn);
      return;
    }
    busy_ = true;
    job_ = &fn;
    n_ = n;
    chunks_ = chunks;
    pending_ = chunks - 1;
    error_ = nullptr;
    ++generation_;
    lock.unlock();
    wake_.notify_all();
    run_chunk(0);
    lock.lock();
    done_.wait(lock, [this] { return pending_ == 0; });
    job_ = nullptr;
    busy_ = false;
    if (const std::exception_ptr error = std::exchange(error_, nullptr)) std::rethrow_exception(error);
  }

 private:
  static void run_inline(std::size_t n, std::size_t chunks, const std::function<void(std::size_t, std::size_t)>& fn) {
    std::exception_ptr error;
    for (std::size_t t = 0; t < chunks; ++t) {
      try {
        fn(n * t / chunks, n * (t + 1) / chunks);
      } catch (...) {
        if (!error) error = std::current_exception();
      }
    }
    if (error) std::rethrow_exception(error);
  }

  // Runs chunk t of the current job; n_, chunks_ and job_ do not change
  // while it is pending.
  void run_chunk(std::size_t t) {
    const std::size_t begin = n_ * t / chunks_, end = n_ * (t + 1) / chunks_;
    try {
      (*job_)(begin, end);
    } catch (...) {
      std::lock_guard lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
  }

  void work(std::size_t t) {
    std::size_t seen = 0;
    for (;;) {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      if (t >= chunks_) continue;
      lock.unlock();
      run_chunk(t);
      lock.lock();
      if (--pending_ == 0) done_.notify_one();
    }
  }

  std::size_t size_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  // The current job, guarded by mutex_ (and fixed while busy_).
  const std::function<void(std::size_t, std::size_t)>* job_ = nullptr;
  std::size_t n_ = 0, chunks_ = 0, pending_ = 0, generation_ = 0;
  std::exception_ptr error_;
  bool busy_ = false, stop_ = false;
};

// Returns: the thread count the default pool starts with (see the header).
inline std::size_t default_thread_count() {
  if (const char* env = std::getenv("SPHEREOCC_NUM_THREADS")) {
    char* end = nullptr;
    errno = 0;
    const long long n = std::strtoll(env, &end, 10);
    if (end != env && *end == '\0' && errno == 0 && n >= 1 && n <= static_cast<long long>(thread_pool::max_threads))
      return static_cast<std::size_t>(n);
  }
  return std::max(1u, std::thread::hardware_concurrency());
}

// The process-wide pool the library's kernels use unless given another; safe
// to share between threads (see the header).
inline thread_pool& default_pool() {
  static thread_pool pool(default_thread_count());
  return pool;
}

}  // namespace sphereocc
