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
    {"slgp", "safety-filtered CEM, our objective: route field through the doors of the shortest route, "
             "expected unsafe steps (c_w = 3), action rate, elite mean executed, exact mixture (alpha = 0.2)"},
    {"slgp_lang", "slgp following a language instruction: the instructed doors instead of the shortest route"},
    {"slgp_paper", "the paper's objective: (y - y*)^2 + (x - x*)^2 + c_w (1 - min c), moment-matched mixture, "
                   "soft elites"},
    {"slgp_lang_paper", "slgp_paper following a language instruction: stage-aware lateral targets, lambda_l = 5"},
    {"mpc_oracle", "CEM over raw actions with the ground-truth simulator and true labels, H = 10, greedy"},
    {"reference", "privileged reference (the achievable floor): slgp's objective and horizon over raw actions "
                  "with the ground-truth simulator and true labels"},
    {"reference_lang", "the privileged reference following a language instruction (the floor of route episodes)"},
};

// Our objective (docs/PLANNER.md, each value measured there), on top of the paper's preset.
void use_our_objective(CemParams& p) {
  p.exact_mixture = true;
  p.route_cost = true;
  p.auto_route = true;
  p.safety_sum = true;
  p.safety_weight = 3.0f;
  p.execute_mean = true;
  p.action_rate_weight = 0.1f;
}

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

bool method_uses_language(const std::string& name) {
  return name == "slgp_lang" || name == "slgp_lang_paper" || name == "reference_lang";
}

namespace {
bool paper_threshold_applies(const std::string& method, const PlanningModels& models) {
  return models.paper_threshold && method != "slgp" && method != "slgp_lang";
}
}  // namespace

float threshold_for(const std::string& method, const PlanningModels& models) {
  return paper_threshold_applies(method, models) ? *models.paper_threshold : models.threshold;
}

std::string threshold_source_for(const std::string& method, const PlanningModels& models) {
  return paper_threshold_applies(method, models) ? models.paper_threshold_source : models.threshold_source;
}

std::unique_ptr<Planner> make_planner(const std::string& name, const PlanningModels& models) {
  CemParams p;
  p.threshold = threshold_for(name, models);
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
  // The paper's preset; slgp_lang_paper differs only by the episodes carrying lateral targets.
  if (name == "slgp_paper" || name == "slgp_lang_paper") return std::make_unique<CemPlanner>(name, p, models);
  if (name == "slgp" || name == "slgp_lang") {
    use_our_objective(p);
    return std::make_unique<CemPlanner>(name, p, models);
  }
  if (name == "reference" || name == "reference_lang") {
    use_our_objective(p);
    p.threshold = 0.5f;  // true labels are 0 or 1
    return std::make_unique<OraclePlanner>(name, p, models);
  }
  if (name == "mpc_oracle") {
    p.horizon = 10;
    p.mixture_alpha = 0.0f;
    p.threshold = 0.5f;  // true labels are 0 or 1
    return std::make_unique<OraclePlanner>(name, p, models);
  }
  throw Error(fmt::format("unknown method '{}'; known methods: {}", name, fmt::join(method_names(), ", ")));
}

}  // namespace slgp::planner
