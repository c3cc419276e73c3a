// `compare` (see comparison.h): the runner and the table.
#include "explorer/comparison.h"

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::explorer {

std::vector<std::string> comparison_table(const Comparison& c) {
  std::vector<std::string> lines;
  lines.push_back(fmt::format("  {:<16} {:>7} {:>5} {:>6} {:>5} {:>6} {:>8}", "method", "success", "steps", "wall%",
                              "coll.", "smooth", "ms/step"));
  for (size_t k = 0; k < c.runs.size(); ++k) {
    const planner::EpisodeResult& r = c.runs[k].result;
    lines.push_back(fmt::format("{} {:<16} {:>7} {:>5} {:>6.1f} {:>5} {:>6.3f} {:>8.1f}", k + 1, c.runs[k].method,
                                r.success ? "yes" : "no", r.steps, 100 * r.wall_contact, r.collisions,
                                r.action_smoothness, r.planning_ms_per_step));
  }
  return lines;
}

ComparisonRunner::~ComparisonRunner() { cancel(); }

void ComparisonRunner::start(Comparison setup, std::vector<std::unique_ptr<planner::Planner>> prototypes,
                             const std::vector<planner::EpisodeSpec>& specs, int threads, bool background) {
  cancel();
  setup_ = std::move(setup);
  prototypes_ = std::move(prototypes);
  specs_ = specs;
  threads_ = threads;
  total_ = static_cast<int>(prototypes_.size());
  done_ = 0;
  error_ = nullptr;
  finished_ = false;
  cancel_.requested = false;
  active_ = true;
  if (background) {
    thread_ = std::thread([this] { run(); });
  } else {
    run();
  }
}

void ComparisonRunner::run() {
  try {
    std::vector<planner::EpisodeJob> jobs;
    for (size_t k = 0; k < prototypes_.size(); ++k) jobs.push_back({prototypes_[k].get(), {specs_[k]}, setup_.seed});
    const auto results = planner::evaluate_episode_jobs(
        jobs, threads_, -1, [this](int64_t done, int64_t) { done_ = done; }, &cancel_);
    for (size_t k = 0; k < results.size(); ++k) setup_.runs[k].result = results[k].at(0);
  } catch (...) {
    error_ = std::current_exception();
  }
  finished_ = true;
}

void ComparisonRunner::cancel() {
  if (!active_) return;
  cancel_.requested = true;
  if (thread_.joinable()) thread_.join();
  active_ = false;
}

Comparison ComparisonRunner::take() {
  if (thread_.joinable()) thread_.join();
  active_ = false;
  if (error_) std::rethrow_exception(error_);
  return std::move(setup_);
}

}  // namespace slgp::explorer
