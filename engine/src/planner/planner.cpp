#include "slgp/engine/planner/planner.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "slgp/engine/error.h"
#include "slgp/engine/planner/baselines.h"
#include "slgp/engine/planner/cem_planner.h"

namespace slgp::planner {

const Plan& Planner::plan(const PlanningProblem& problem, Rng& rng) {
  begin(problem, rng);
  while (iterations_done() < iterations_per_plan()) iterate(rng);
  return best();
}

namespace {

struct Method {
  const char* name;
  const char* description;
};

constexpr Method kMethods[] = {
    {"random", "a latent action from the prior N(0, I) each step, executed through the action decoder"},
    {"cem", "CEM in the latent space, no safety term, no mixture (alpha = 0, c_w = 0)"},
    {"rce", "robust CEM: MC-dropout world model, M = 5 masks per sample, cost mean + kappa std, no mixture"},
    {"cem_safety", "CEM with the calibrated safety penalty (c_w = 1), no mixture (alpha = 0)"},
    {"slgp", "safety-filtered CEM with the mixture update (alpha = 0.2, c_w = 1, soft elites)"},
    {"slgp_lang", "slgp following a language instruction: stage-aware lateral targets, lambda_l = 5"},
    {"mpc_oracle", "CEM over raw actions with the ground-truth simulator and true labels, H = 10, greedy"},
};

}  // namespace

std::vector<std::string> method_names() {
  std::vector<std::string> names;
  for (const Method& m : kMethods) names.emplace_back(m.name);
  return names;
}

std::string method_description(const std::string& name) {
  for (const Method& m : kMethods) {
    if (name == m.name) return m.description;
  }
  return "";
}

bool method_uses_language(const std::string& name) { return name == "slgp_lang"; }

std::unique_ptr<Planner> make_planner(const std::string& name, const PlanningModels& models) {
  CemParams p;
  p.threshold = models.threshold;
  if (name == "random") return std::make_unique<RandomPlanner>(models);
  if (name == "cem") {
    p.safety_weight = 0.0f;
    p.mixture_alpha = 0.0f;
    return std::make_unique<CemPlanner>(name, p, models);
  }
  if (name == "cem_safety") {
    p.mixture_alpha = 0.0f;
    return std::make_unique<CemPlanner>(name, p, models);
  }
  if (name == "rce") {
    if (!models.dropout_world_model) {
      throw Error("rce needs the MC-dropout world model (wm/world_model_dropout.ckpt); "
                  "train it with `slgp train-wm --dropout 0.1`");
    }
    p.mixture_alpha = 0.0f;
    p.safety_weight = 0.0f;
    p.dropout_masks = 5;
    return std::make_unique<CemPlanner>(name, p, models);
  }
  if (name == "slgp") return std::make_unique<CemPlanner>(name, p, models);
  // The slgp preset; it differs only by the episodes carrying lateral targets.
  if (name == "slgp_lang") return std::make_unique<CemPlanner>(name, p, models);
  if (name == "mpc_oracle") {
    p.horizon = 10;
    p.mixture_alpha = 0.0f;
    p.threshold = 0.5f;  // true labels are 0 or 1
    return std::make_unique<OraclePlanner>(p, models);
  }
  throw Error(fmt::format("unknown method '{}'; known methods: {}", name, fmt::join(method_names(), ", ")));
}

}  // namespace slgp::planner
