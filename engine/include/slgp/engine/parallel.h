// Deterministic parallel loops, the one place the engine starts threads.
// Work item i runs exactly once, on whichever worker is free; what it computes
// must depend only on i (an item that draws random numbers takes
// Rng::stream(seed, i)), so the results are the same at any thread count.
// Items are handed out in index order, so the items started are always a
// prefix. The first exception stops the handing out; the items already
// running finish, and the exception is rethrown in the caller.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace slgp {

// The number of workers for a `--threads` value: 0 means every core.
int resolve_thread_count(int requested);

// Runs body(i, worker) for i in [0, count) on min(threads, count) workers,
// the calling thread being worker 0; `worker` indexes per-worker state (a
// planner clone, a buffer). A body that returns false stops the handing out
// of further items (those running finish). Returns the number of items started.
using ItemFn = std::function<bool(int64_t item, int worker)>;
int64_t parallel_for(int64_t count, int threads, const ItemFn& body);

// The same with threads that stay up between loops, for many short loops (a
// training step's gradient shards): one pool per trainer, not thread-safe
// itself (one loop at a time).
class WorkerPool {
 public:
  explicit WorkerPool(int threads);  // threads >= 1; the caller counts as one
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int size() const { return static_cast<int>(threads_.size()) + 1; }
  int64_t run(int64_t count, const ItemFn& body);

 private:
  void work(int worker);          // hands out items of the current loop until none is left
  void serve(int worker);         // a pool thread: waits for loops

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  const ItemFn* body_ = nullptr;
  int64_t count_ = 0, next_ = 0;
  int busy_ = 0;                  // pool threads inside the current loop
  uint64_t generation_ = 0;
  std::atomic<uint64_t> published_{0};  // generation_, readable without the mutex (pool threads spin on it)
  std::atomic<bool> idle_{true};        // busy_ == 0, readable without the mutex (run() spins on it)
  bool stopping_ = false, halted_ = false;
  std::exception_ptr failure_;
};

}  // namespace slgp
