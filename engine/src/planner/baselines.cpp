#include "slgp/engine/planner/baselines.h"

#include <algorithm>
#include <chrono>

namespace slgp::planner {

RandomPlanner::RandomPlanner(PlanningModels models) : ModelPlanner("random", std::move(models)) { build_table(); }

RandomPlanner::RandomPlanner(const RandomPlanner& other) : ModelPlanner(other), prior_std_(other.prior_std_) {
  build_table();
}

void RandomPlanner::build_table() {
  table_.add("prior_std", &prior_std_, 1e-3, 100.0, "std of the latent action drawn each step");
}

std::unique_ptr<Planner> RandomPlanner::clone() const { return std::make_unique<RandomPlanner>(*this); }

void RandomPlanner::begin(const PlanningProblem& problem, Rng&) {
  state_ = problem.state;
  iteration_ = 0;
  best_.valid = false;
}

const IterationReport& RandomPlanner::iterate(Rng& rng) {
  const auto start = std::chrono::steady_clock::now();
  const int latent = models_.world_model.latent();
  best_.valid = true;
  best_.latent = true;
  best_.controls.resize(latent, 1);
  for (int k = 0; k < latent; ++k) best_.controls(k, 0) = prior_std_ * rng.normal();
  best_.states.resize(4, 1);
  best_.states.col(0) << state_.x, state_.y, state_.vx, state_.vy;
  best_.cost = 0;
  best_.found_at_iteration = ++iteration_;
  report_.iteration = iteration_;
  report_.samples = 1;
  report_.elites = 1;
  report_.horizon = 1;
  report_.control_dim = latent;
  report_.controls = best_.controls;
  report_.rollouts = best_.states;
  report_.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return report_;
}

maze::Action RandomPlanner::first_action(const maze::State& state) {
  if (!best_.valid) return {0.0f, 0.0f};
  nn::Matrix action(2, 1);
  models_.action_decoder.act(action, Eigen::Vector4f(state.x, state.y, state.vx, state.vy), best_.controls);
  return {action(0, 0), action(1, 0)};
}

OraclePlanner::OraclePlanner(std::string name, const CemParams& params, PlanningModels models)
    : CemPlanner(std::move(name), params, std::move(models)) {}

std::unique_ptr<Planner> OraclePlanner::clone() const { return std::unique_ptr<Planner>(new OraclePlanner(*this)); }

void OraclePlanner::rollout(Rng&) {
  const int h = params_.horizon;
  const maze::State s0 = problem_.state;
  const maze::Maze& maze = models_.maze;
  constexpr Eigen::Index kSamplesBetweenChecks = 1024;  // ~1 ms of simulation at H = 30
  for (Eigen::Index i = 0; i < controls_.cols(); ++i) {
    if (i % kSamplesBetweenChecks == 0) throw_if_cancelled();
    maze::State s = s0;
    rollouts_.block(0, i, 4, 1) << s.x, s.y, s.vx, s.vy;
    float lowest = 1.0f, unsafe = 0.0f, discount = 1.0f;
    for (int t = 0; t < h; ++t) {
      const maze::StepResult r = maze.step(s, {controls_(2 * t, i), controls_(2 * t + 1, i)});
      s = r.next;
      rollouts_.block(4 * (t + 1), i, 4, 1) << s.x, s.y, s.vx, s.vy;
      if (!r.safe) {
        lowest = 0.0f;
        unsafe += discount;
      }
      discount *= params_.safety_discount;
    }
    min_safety_[static_cast<size_t>(i)] = lowest;
    unsafe_sum_[static_cast<size_t>(i)] = unsafe;
  }
}

maze::Action OraclePlanner::first_action(const maze::State&) {
  if (!best_.valid) return {0.0f, 0.0f};
  const Eigen::VectorXf a = executed_control();
  return {std::clamp(a(0), -1.0f, 1.0f), std::clamp(a(1), -1.0f, 1.0f)};
}

}  // namespace slgp::planner
