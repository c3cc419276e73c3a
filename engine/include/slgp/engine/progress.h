// Progress reporting and cooperative cancellation for long work. Libraries
// call a ProgressFn now and then and poll a CancelToken; the program decides
// how to draw progress (a bar on a terminal, nothing otherwise) and sets the
// token from its SIGINT/SIGTERM handler.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "slgp/engine/error.h"

namespace slgp {

// done and total in the job's own units (transitions, epochs, episodes).
using ProgressFn = std::function<void(int64_t done, int64_t total)>;

struct CancelToken {
  std::atomic<bool> requested{false};
  bool cancelled() const { return requested.load(std::memory_order_relaxed); }
};

// Thrown by long jobs when their CancelToken is set; callers report what was kept.
class Cancelled : public Error {
 public:
  explicit Cancelled(const std::string& message) : Error(message) {}
};

}  // namespace slgp
