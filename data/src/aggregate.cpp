#include "slgp/data/aggregate.h"

#include <algorithm>

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::data {

Dataset aggregate_planner_steps(const Dataset& base, const calibration::PlannerSteps& steps,
                                const std::function<bool(uint32_t episode)>& to_validation) {
  const auto n = static_cast<size_t>(steps.size());
  if (steps.state.size() != 4 * n || steps.next_state.size() != 4 * n || steps.action.size() != 2 * n ||
      steps.episode.size() != n || steps.collision.size() != n) {
    throw Error(fmt::format("planner steps are incomplete ({} steps, {} actions): they must be collected with "
                            "the executed actions to be added to a dataset",
                            n, steps.action.size() / 2));
  }
  uint32_t base_episodes = static_cast<uint32_t>(base.episode_count);
  for (uint32_t e : base.episode) base_episodes = std::max(base_episodes, e + 1);

  Dataset out;
  out.config = base.config;
  out.map = base.map;  // the planner ran on the base data's map
  out.resize(base.size() + static_cast<int64_t>(n));
  int64_t row = 0;
  auto copy_base = [&](int64_t i) {
    const auto k = static_cast<size_t>(i), r = static_cast<size_t>(row);
    std::copy_n(base.state.begin() + 4 * k, 4, out.state.begin() + 4 * r);
    std::copy_n(base.action.begin() + 2 * k, 2, out.action.begin() + 2 * r);
    std::copy_n(base.next_state.begin() + 4 * k, 4, out.next_state.begin() + 4 * r);
    out.safe[r] = base.safe[k];
    out.collision[r] = base.collision[k];
    out.episode[r] = base.episode[k];
    ++row;
  };
  auto copy_steps = [&](bool validation) {
    for (size_t i = 0; i < n; ++i) {
      if (to_validation(steps.episode[i]) != validation) continue;
      const auto r = static_cast<size_t>(row);
      std::copy_n(steps.state.begin() + 4 * i, 4, out.state.begin() + 4 * r);
      std::copy_n(steps.action.begin() + 2 * i, 2, out.action.begin() + 2 * r);
      std::copy_n(steps.next_state.begin() + 4 * i, 4, out.next_state.begin() + 4 * r);
      out.safe[r] = steps.safe[i];
      out.collision[r] = steps.collision[i];
      out.episode[r] = base_episodes + steps.episode[i];
      ++row;
    }
  };
  for (int64_t i = 0; i < base.train_count; ++i) copy_base(i);
  copy_steps(false);
  out.train_count = row;
  for (int64_t i = base.train_count; i < base.size(); ++i) copy_base(i);
  copy_steps(true);
  uint32_t planner_episodes = 0;
  for (uint32_t e : steps.episode) planner_episodes = std::max(planner_episodes, e + 1);
  out.episode_count = static_cast<int64_t>(base_episodes) + planner_episodes;
  return out;
}

}  // namespace slgp::data
