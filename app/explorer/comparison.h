// `compare METHOD [METHOD…]`: several planners on one episode — the same
// start, goal, instruction and seed — and the table of what each did
// (success, steps, wall contact, collisions, smoothness, ms per step). The
// episodes run through planner::evaluate_episode_jobs on every core, on a
// thread of their own in the TUI so a key can stop them.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "slgp/engine/planner/episode.h"

namespace slgp::explorer {

struct ComparedRun {
  std::string method;
  planner::EpisodeResult result;
};

struct Comparison {
  planner::EpisodeSpec episode;  // start, goal and (for language methods) the instruction's targets
  std::string instruction;       // empty: none
  uint64_t seed = 0;
  std::vector<ComparedRun> runs;  // in the order the methods were named
};

// At most this many methods in one comparison (the figure's inks and the map's digits).
inline constexpr int kMaxComparedMethods = 6;

// The table: a header and one line per method.
std::vector<std::string> comparison_table(const Comparison& comparison);

// Runs a comparison, in the foreground or on a thread.
class ComparisonRunner {
 public:
  ComparisonRunner() = default;
  ~ComparisonRunner();
  ComparisonRunner(const ComparisonRunner&) = delete;
  ComparisonRunner& operator=(const ComparisonRunner&) = delete;

  // One prototype per method (each episode runs on a clone). Runs to the end
  // unless `background`; then finished() says when take() has the result.
  void start(Comparison setup, std::vector<std::unique_ptr<planner::Planner>> prototypes,
             const std::vector<planner::EpisodeSpec>& specs, int threads, bool background);
  bool active() const { return active_; }
  bool finished() const { return finished_.load(); }
  int episodes_done() const { return static_cast<int>(done_.load()); }
  int episodes_total() const { return total_; }
  // Stops a background run (its episodes end at their next step) and waits for it.
  void cancel();
  // The finished comparison; rethrows the run's error (slgp::Cancelled when stopped).
  Comparison take();

 private:
  void run();

  Comparison setup_;
  std::vector<std::unique_ptr<planner::Planner>> prototypes_;
  std::vector<planner::EpisodeSpec> specs_;
  int threads_ = 0;
  bool active_ = false;
  std::atomic<bool> finished_{false};
  std::atomic<int64_t> done_{0};
  int total_ = 0;
  CancelToken cancel_;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace slgp::explorer
