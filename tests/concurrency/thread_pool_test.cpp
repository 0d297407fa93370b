// thread_pool under concurrent and nested callers: every caller gets exactly
// its own chunks, the same chunks whoever runs them, and its own exceptions.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"

using sphereocc::thread_pool;

namespace {

// The chunks of [0, n) for a pool of `size` threads, as documented.
std::vector<std::pair<std::size_t, std::size_t>> documented_chunks(std::size_t n, std::size_t size) {
  const std::size_t chunks = std::min(n, size);
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t t = 0; t < chunks; ++t) out.emplace_back(n * t / chunks, n * (t + 1) / chunks);
  return out;
}

// Runs parallel_for(n) and returns the chunks it made, sorted; checks that
// every index is visited exactly once and by this caller's job only.
std::vector<std::pair<std::size_t, std::size_t>> chunks_of(thread_pool& pool, std::size_t n, int caller,
                                                           std::vector<std::atomic<int>>& owner) {
  std::vector<std::pair<std::size_t, std::size_t>> seen;
  std::mutex mutex;
  pool.parallel_for(n, [&](std::size_t begin, std::size_t end) {
    {
      std::lock_guard lock(mutex);
      seen.emplace_back(begin, end);
    }
    for (std::size_t i = begin; i < end; ++i) {
      int expected = -1;
      if (!owner[i].compare_exchange_strong(expected, caller)) owner[i] = -2;  // visited twice
    }
  });
  std::sort(seen.begin(), seen.end());
  return seen;
}

}  // namespace

TEST_CASE("thread_pool: concurrent callers each get exactly their own chunks", "[concurrency]") {
  thread_pool pool(3);
  constexpr int callers = 4, rounds = 200;
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int c = 0; c < callers; ++c) {
    threads.emplace_back([&, c] {
      for (int r = 0; r < rounds; ++r) {
        const std::size_t n = 1 + static_cast<std::size_t>((c * 7919 + r * 104729) % 1000);
        std::vector<std::atomic<int>> owner(n);
        for (auto& o : owner) o = -1;
        const auto got = chunks_of(pool, n, c, owner);
        bool ok = got == documented_chunks(n, pool.size());
        for (const auto& o : owner) ok = ok && o == c;
        if (!ok) ++failures;
      }
    });
  }
  for (auto& t : threads) t.join();
  CHECK(failures == 0);
}

TEST_CASE("thread_pool: a chunk may call parallel_for on the same pool", "[concurrency]") {
  thread_pool pool(2);
  for (int round = 0; round < 50; ++round) {
    std::vector<std::atomic<int>> hits(12 * 10);
    pool.parallel_for(12, [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i)
        pool.parallel_for(10, [&](std::size_t b, std::size_t e) {
          for (std::size_t j = b; j < e; ++j) ++hits[i * 10 + j];
        });
    });
    for (const auto& h : hits) REQUIRE(h == 1);
  }
}

TEST_CASE("thread_pool: exceptions reach their own caller only, after every chunk ran", "[concurrency]") {
  thread_pool pool(2);
  std::atomic<int> wrong{0};
  std::vector<std::thread> threads;
  for (int c = 0; c < 4; ++c) {
    threads.emplace_back([&, c] {
      for (int r = 0; r < 100; ++r) {
        std::atomic<int> ran{0};
        const bool throws = (c + r) % 2 == 0;
        try {
          pool.parallel_for(8, [&](std::size_t begin, std::size_t) {
            ++ran;
            if (throws && begin == 0) throw std::runtime_error("caller " + std::to_string(c));
          });
          if (throws) ++wrong;
        } catch (const std::runtime_error& e) {
          if (!throws || e.what() != "caller " + std::to_string(c)) ++wrong;
        }
        if (ran != 2) ++wrong;
      }
    });
  }
  for (auto& t : threads) t.join();
  CHECK(wrong == 0);
}

TEST_CASE("thread_pool: sizes of at least 1; SPHEREOCC_NUM_THREADS strictly parsed", "[concurrency]") {
  CHECK(thread_pool(0).size() == 1);
  const std::size_t fallback = std::max(1u, std::thread::hardware_concurrency());
  for (const char* bad : {"0", "-3", "1025", "4294967297", "2x", ""}) {
    ::setenv("SPHEREOCC_NUM_THREADS", bad, 1);
    CHECK(sphereocc::default_thread_count() == fallback);
  }
  ::setenv("SPHEREOCC_NUM_THREADS", "3", 1);
  CHECK(sphereocc::default_thread_count() == 3);
  ::unsetenv("SPHEREOCC_NUM_THREADS");
  thread_pool pool(2);
  bool called = false;
  pool.parallel_for(0, [&](std::size_t, std::size_t) { called = true; });
  CHECK_FALSE(called);
}
