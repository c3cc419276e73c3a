// parallel_for and WorkerPool: every item runs exactly once, the started items
// are a prefix when a body stops the loop, the first exception reaches the
// caller, and a pool serves many loops.
#include <atomic>
#include <chrono>
#include <thread>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "slgp/engine/parallel.h"

namespace slgp {
namespace {

TEST(ParallelFor, EveryItemRunsOnceAtAnyThreadCount) {
  for (const int threads : {1, 2, 5}) {
    std::vector<std::atomic<int>> runs(1000);
    std::atomic<int> max_worker{0};
    const int64_t started = parallel_for(1000, threads, [&](int64_t i, int worker) {
      ++runs[static_cast<size_t>(i)];
      int seen = max_worker.load();
      while (worker > seen && !max_worker.compare_exchange_weak(seen, worker)) {
      }
      return true;
    });
    EXPECT_EQ(started, 1000);
    for (const auto& r : runs) EXPECT_EQ(r.load(), 1);
    EXPECT_LT(max_worker.load(), threads);
  }
  EXPECT_EQ(parallel_for(0, 4, [](int64_t, int) { return true; }), 0);
}

TEST(ParallelFor, StoppingLeavesAPrefixOfStartedItems) {
  std::vector<std::atomic<int>> runs(500);
  const int64_t started = parallel_for(500, 3, [&](int64_t i, int) {
    ++runs[static_cast<size_t>(i)];
    return i < 100;
  });
  EXPECT_GE(started, 101);
  EXPECT_LT(started, 500);
  for (int64_t i = 0; i < 500; ++i) EXPECT_EQ(runs[static_cast<size_t>(i)].load(), i < started ? 1 : 0) << i;
}

TEST(ParallelFor, TheFirstExceptionReachesTheCaller) {
  EXPECT_THROW(parallel_for(100, 2,
                            [](int64_t i, int) {
                              if (i == 10) throw std::runtime_error("item 10");
                              return true;
                            }),
               std::runtime_error);
}

TEST(WorkerPool, ServesManyLoopsAndRethrows) {
  WorkerPool pool(3);
  EXPECT_EQ(pool.size(), 3);
  for (int loop = 0; loop < 200; ++loop) {
    std::vector<int> out(7, 0);
    EXPECT_EQ(pool.run(7, [&](int64_t i, int) { out[static_cast<size_t>(i)] = loop + static_cast<int>(i); return true; }),
              7);
    for (int i = 0; i < 7; ++i) ASSERT_EQ(out[static_cast<size_t>(i)], loop + i);
  }
  EXPECT_THROW(pool.run(5, [](int64_t i, int) -> bool { throw std::runtime_error(std::to_string(i)); }),
               std::runtime_error);
  // The pool still works after a failed loop.
  std::atomic<int> sum{0};
  pool.run(4, [&](int64_t i, int) { sum += static_cast<int>(i); return true; });
  EXPECT_EQ(sum.load(), 6);
  EXPECT_EQ(resolve_thread_count(3), 3);
  EXPECT_GE(resolve_thread_count(0), 1);
}

// Pool threads spin a while after a loop, then block: loops that come at once
// (seen while spinning), after a pause longer than the spin (threads woken
// from blocking), on a pool of one (nothing to wait for) and with every
// worker holding an item, all run every item once; the pool then stops.
TEST(WorkerPool, LoopsSoonAndLateAfterTheSpinAndOnOneThread) {
  for (const int threads : {1, 2, 4}) {
    WorkerPool pool(threads);
    for (const int pause_ms : {0, 5, 0, 20, 0}) {
      std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms));
      std::vector<std::atomic<int>> runs(64);
      std::atomic<int> workers_seen{0};
      std::vector<std::atomic<bool>> seen(static_cast<size_t>(threads));
      EXPECT_EQ(pool.run(64,
                         [&](int64_t i, int worker) {
                           if (!seen[static_cast<size_t>(worker)].exchange(true)) ++workers_seen;
                           ++runs[static_cast<size_t>(i)];
                           return true;
                         }),
                64);
      for (const std::atomic<int>& r : runs) ASSERT_EQ(r.load(), 1) << threads << " threads, pause " << pause_ms;
      EXPECT_GE(workers_seen.load(), 1);
    }
  }
}

}  // namespace
}  // namespace slgp
