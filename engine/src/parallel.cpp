#include "slgp/engine/parallel.h"

#include <algorithm>
#include <atomic>
#include <chrono>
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

namespace {

// How long a pool thread (or the caller waiting for one) spins before it
// blocks: a training step's loops come every few hundred microseconds, and
// waking a blocked thread costs more than that on a virtual machine (an
// inter-processor interrupt through the hypervisor).
constexpr auto kSpin = std::chrono::microseconds(200);

inline void pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// Spins until ready() or kSpin has passed; returns ready().
template <typename Ready>
bool spin_until(Ready&& ready) {
  const auto deadline = std::chrono::steady_clock::now() + kSpin;
  for (int i = 0;; ++i) {
    if (ready()) return true;
    pause();
    if (i % 64 == 63 && std::chrono::steady_clock::now() >= deadline) return ready();
  }
}

}  // namespace

WorkerPool::WorkerPool(int threads) {
  for (int w = 1; w < std::max(1, threads); ++w) threads_.emplace_back(&WorkerPool::serve, this, w);
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    published_.store(generation_ + 1, std::memory_order_release);  // ends any spin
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
    idle_.store(busy_ == 0, std::memory_order_relaxed);
    ++generation_;
    published_.store(generation_, std::memory_order_release);
  }
  wake_.notify_all();
  work(0);
  spin_until([&] { return idle_.load(std::memory_order_acquire); });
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
    // A loop that comes soon is seen by spinning; otherwise block. Either way
    // the generation is read again under the mutex.
    spin_until([&] { return published_.load(std::memory_order_acquire) != seen; });
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
    }
    work(worker);
    bool last;
    {
      std::lock_guard lock(mutex_);
      last = --busy_ == 0;
      if (last) idle_.store(true, std::memory_order_release);
    }
    if (last) finished_.notify_one();
  }
}

}  // namespace slgp
