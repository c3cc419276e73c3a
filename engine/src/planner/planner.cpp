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

// Our objective (docs/PLANNER.md, each value measured there), on top of the paper's preset.
void use_our_objective(CemParams& p) {
  p.exact_mixture = true;
  p.route_cost = true;
  p.auto_route = true;
  p.safety_sum = true;
  p.safety_weight = 3.0f;
  p.execute_mean = true;
  p.action_rate_weight = 0.1f;
  p.stall_steps = 40;  // never stuck (docs/PLANNER.md)
}

void no_preset(CemParams&) {}
void plain_cem(CemParams& p) {
  p.safety_weight = 0.0f;
  p.alpha = 0.0f;
}
void cem_with_safety(CemParams& p) { p.alpha = 0.0f; }
void robust_cem(CemParams& p) {
  p.alpha = 0.0f;
  p.safety_weight = 0.0f;
  p.dropout_masks = 5;
}
void privileged_reference(CemParams& p) {
  use_our_objective(p);
  p.tau = 0.5f;  // true labels are 0 or 1
}
void simulator_oracle(CemParams& p) {
  p.horizon = 10;
  p.alpha = 0.0f;
  p.tau = 0.5f;  // true labels are 0 or 1
}

struct Method {
  MethodTraits traits;
  void (*preset)(CemParams&);  // applied to CemParams{} after τ is set
};

using K = MethodKind;
// {name, description, kind, follows instructions, our objective, own sizes}, preset.
const Method kMethods[] = {
    {{"random", "a latent action from the prior N(0, I) each step, executed through the action decoder", K::kRandom,
      false, false, true},
     no_preset},
    {{"cem", "CEM in the latent space, no safety term, no mixture (alpha = 0, c_w = 0)", K::kLatentCem, false, false,
      false},
     plain_cem},
    {{"rce", "robust CEM: MC-dropout world model, M = 5 masks per sample, cost mean + kappa std, no mixture",
      K::kLatentCem, false, false, false},
     robust_cem},
    {{"cem_safety", "CEM with the calibrated safety penalty (c_w = 1), no mixture (alpha = 0)", K::kLatentCem, false,
      false, false},
     cem_with_safety},
    {{"slgp", "safety-filtered CEM, our objective: route field through the doors of the shortest route, "
              "expected unsafe steps (c_w = 3), action rate, elite mean executed, exact mixture (alpha = 0.2)",
      K::kLatentCem, false, true, false},
     use_our_objective},
    {{"slgp_lang", "slgp following a language instruction: the instructed doors instead of the shortest route",
      K::kLatentCem, true, true, false},
     use_our_objective},
    {{"slgp_paper", "the paper's objective: (y - y*)^2 + (x - x*)^2 + c_w (1 - min c), moment-matched mixture, "
                    "soft elites",
      K::kLatentCem, false, false, false},
     no_preset},
    // The paper's preset; the episodes carry the lateral targets.
    {{"slgp_lang_paper", "slgp_paper following a language instruction: stage-aware lateral targets, lambda_l = 5",
      K::kLatentCem, true, false, false},
     no_preset},
    {{"mpc_oracle", "CEM over raw actions with the ground-truth simulator and true labels, H = 10, greedy",
      K::kSimulator, false, false, true},
     simulator_oracle},
    {{"reference", "privileged reference (the achievable floor): slgp's objective and horizon over raw actions "
                   "with the ground-truth simulator and true labels",
      K::kSimulator, false, true, false},
     privileged_reference},
    {{"reference_lang", "the privileged reference following a language instruction (the floor of route episodes)",
      K::kSimulator, true, true, false},
     privileged_reference},
};

const Method* find_method(const std::string& name) {
  for (const Method& m : kMethods) {
    if (name == m.traits.name) return &m;
  }
  return nullptr;
}

bool paper_threshold_applies(const std::string& method, const PlanningModels& models) {
  const Method* m = find_method(method);
  return models.paper_threshold && !(m && m->traits.our_objective);
}

}  // namespace

std::vector<std::string> method_names() {
  std::vector<std::string> names;
  for (const Method& m : kMethods) names.emplace_back(m.traits.name);
  return names;
}

const MethodTraits& method_traits(const std::string& name) {
  if (const Method* m = find_method(name)) return m->traits;
  throw Error(fmt::format("unknown method '{}'; known methods: {}", name, fmt::join(method_names(), ", ")));
}

std::string method_description(const std::string& name) {
  const Method* m = find_method(name);
  return m ? m->traits.description : "";
}

bool method_uses_language(const std::string& name) {
  const Method* m = find_method(name);
  return m && m->traits.follows_instructions;
}

float threshold_for(const std::string& method, const PlanningModels& models) {
  return paper_threshold_applies(method, models) ? *models.paper_threshold : models.threshold;
}

std::string threshold_source_for(const std::string& method, const PlanningModels& models) {
  return paper_threshold_applies(method, models) ? models.paper_threshold_source : models.threshold_source;
}

std::unique_ptr<Planner> make_planner(const std::string& name, const PlanningModels& models) {
  const MethodTraits& traits = method_traits(name);  // throws for an unknown name
  const Method& method = *find_method(name);
  if (traits.kind != MethodKind::kSimulator && models.description == kSimulatorModelsDescription) {
    throw Error(fmt::format("{} plans with learned models, and none were loaded for the map '{}' (only the simulator "
                            "planners reference and mpc_oracle plan without them)",
                            name, models.maze.name()));
  }
  if (traits.kind == MethodKind::kRandom) return std::make_unique<RandomPlanner>(models);
  CemParams p;
  p.tau = threshold_for(name, models);
  method.preset(p);
  if (p.dropout_masks > 0 && !models.dropout_world_model) {
    throw Error(fmt::format("{} needs the MC-dropout world model (wm/world_model_dropout.ckpt); "
                            "train it with `slgp train-wm --dropout 0.1`",
                            name));
  }
  if (traits.kind == MethodKind::kSimulator) return std::make_unique<OraclePlanner>(name, p, models);
  return std::make_unique<CemPlanner>(name, p, models);
}

}  // namespace slgp::planner
