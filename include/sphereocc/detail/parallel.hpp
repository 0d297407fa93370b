// A small persistent thread pool and a static parallel_for over it.
//
// Work is split into contiguous chunks by a rule that depends only on the
// range and the thread count, never on timing, so a kernel whose chunks write
// disjoint outputs is deterministic; kernels that reduce must combine partial
// results in chunk order (or not split the reduced axis) to stay bit-exact
// across thread counts.
//
// The thread count defaults to the environment variable SPHEREOCC_NUM_THREADS
// when set to a positive number, else std::thread::hardware_concurrency().
#pragma once

#include <algorithm>
#include <condition_variable>
#include <cstddef>
#include <cstdlib>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace sphereocc {

class thread_pool {
 public:
  // Precondition: threads ≥ 1 (0 is taken as 1).
  explicit thread_pool(std::size_t threads) : size_(std::max<std::size_t>(threads, 1)) {
    for (std::size_t t = 1; t < size_; ++t) workers_.emplace_back([this, t] { work(t); });
  }
  thread_pool(const thread_pool&) = delete;
  thread_pool& operator=(const thread_pool&) = delete;
  ~thread_pool() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
  }

  std::size_t size() const { return size_; }

  // Calls fn(begin, end) on at most size() contiguous chunks covering [0, n),
  // chunk t on thread t, and returns when all are done. The first exception a
  // chunk throws is rethrown here (the other chunks still finish). n = 0 calls
  // nothing. Not reentrant: fn must not call parallel_for on the same pool.
  void parallel_for(std::size_t n, const std::function<void(std::size_t, std::size_t)>& fn) {
    const std::size_t chunks = std::min(size_, n);
    if (chunks <= 1) {
      if (n > 0) fn(0, n);
      return;
    }
    std::unique_lock lock(mutex_);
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
    if (error_) std::rethrow_exception(error_);
  }

 private:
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
  const std::function<void(std::size_t, std::size_t)>* job_ = nullptr;
  std::size_t n_ = 0, chunks_ = 0, pending_ = 0, generation_ = 0;
  std::exception_ptr error_;
  bool stop_ = false;
};

// Returns: the thread count the default pool starts with (see the header).
inline std::size_t default_thread_count() {
  if (const char* env = std::getenv("SPHEREOCC_NUM_THREADS")) {
    const long n = std::strtol(env, nullptr, 10);
    if (n > 0) return static_cast<std::size_t>(n);
  }
  return std::max(1u, std::thread::hardware_concurrency());
}

// The process-wide pool the library's kernels use unless given another.
inline thread_pool& default_pool() {
  static thread_pool pool(default_thread_count());
  return pool;
}

}  // namespace sphereocc
