#include "slgp/engine/parallel.h"

#include <algorithm>
#include <atomic>
#include <utility>

namespace slgp {

int resolve_thread_count(int requested) {
  if (requested > 0) return requested;
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

int64_t parallel_for(int64_t count, int threads, const ItemFn& body) {
  if (count <= 0) return 0;
  std::atomic<int64_t> next{0};
  std::atomic<bool> halted{false};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&](int worker) {
    for (;;) {
      if (halted.load()) return;
      const int64_t i = next.fetch_add(1);
      if (i >= count) return;
      try {
        if (!body(i, worker)) halted = true;
      } catch (...) {
        std::lock_guard lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        halted = true;
      }
    }
  };
  const int workers = static_cast<int>(std::clamp<int64_t>(threads, 1, count));
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(workers - 1));
  for (int w = 1; w < workers; ++w) pool.emplace_back(work, w);
  work(0);
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return std::min(next.load(), count);
}

WorkerPool::WorkerPool(int threads) {
  for (int w = 1; w < std::max(1, threads); ++w) threads_.emplace_back(&WorkerPool::serve, this, w);
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : threads_) t.join();
}

int64_t WorkerPool::run(int64_t count, const ItemFn& body) {
  if (count <= 0) return 0;
  {
    std::lock_guard lock(mutex_);
    body_ = &body;
    count_ = count;
    next_ = 0;
    halted_ = false;
    failure_ = nullptr;
    busy_ = static_cast<int>(threads_.size());
    ++generation_;
  }
  wake_.notify_all();
  work(0);
  std::unique_lock lock(mutex_);
  finished_.wait(lock, [&] { return busy_ == 0; });
  body_ = nullptr;
  const int64_t started = std::min(next_, count_);
  if (failure_) std::rethrow_exception(std::exchange(failure_, nullptr));
  return started;
}

void WorkerPool::work(int worker) {
  for (;;) {
    int64_t item;
    {
      std::lock_guard lock(mutex_);
      if (halted_ || next_ >= count_) return;
      item = next_++;
    }
    try {
      if (!(*body_)(item, worker)) {
        std::lock_guard lock(mutex_);
        halted_ = true;
      }
    } catch (...) {
      std::lock_guard lock(mutex_);
      if (!failure_) failure_ = std::current_exception();
      halted_ = true;
    }
  }
}

void WorkerPool::serve(int worker) {
  uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
    }
    work(worker);
    {
      std::lock_guard lock(mutex_);
      --busy_;
    }
    finished_.notify_one();
  }
}

}  // namespace slgp
