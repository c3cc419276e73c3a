// The CEM planner's mechanics on synthetic models (moment matching, variance
// floor, elite modes, best-across-iterations, safe-mass preservation), the
// ground-truth oracle reaching a goal, determinism at any thread count, and
// the rejection of bad parameters.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "slgp/engine/error.h"
#include "slgp/engine/nn/dense_kernels_bf16.h"
#include "slgp/engine/planner/baselines.h"
#include "slgp/engine/planner/cem_planner.h"
#include "slgp/engine/planner/episode.h"
#include "planner_test_util.h"

namespace slgp::planner {
namespace {

using test::episode_from;
using test::tiny_models;

// A CEM planner whose "world model" integrates z as a velocity (p' = p + z)
// and whose safety is a function of the first latent of the first step.
class SyntheticPlanner : public CemPlanner {
 public:
  using SafetyFn = std::function<float(float first_latent)>;
  SyntheticPlanner(const CemParams& params, SafetyFn safety)
      : CemPlanner("synthetic", params, tiny_models()), safety_(std::move(safety)) {}

 protected:
  void rollout(Rng&) override {
    const int h = params_.horizon;
    for (Eigen::Index i = 0; i < controls_.cols(); ++i) {
      Eigen::Vector4f s(problem_.state.x, problem_.state.y, 0, 0);
      rollouts_.block(0, i, 4, 1) = s;
      for (int t = 0; t < h; ++t) {
        s.head<2>() += controls_.block(2 * t, i, 2, 1);
        rollouts_.block(4 * (t + 1), i, 4, 1) = s;
      }
      min_safety_[static_cast<size_t>(i)] = safety_(controls_(0, i));
    }
  }

 private:
  SafetyFn safety_;
};

CemParams synthetic_params() { return {.horizon = 3, .tau = 0.5f}; }

// The safe-mass experiments: N samples, K elites, I iterations, no safety term in the cost.
CemParams safe_mass_params(int samples, int elites, int iterations) {
  CemParams p = synthetic_params();
  p.samples = samples;
  p.elites = elites;
  p.iterations = iterations;
  p.safety_weight = 0.0f;
  return p;
}

const PlanningProblem kProblem{{0.0f, 0.0f, 0.0f, 0.0f}, 0.0f, 3.0f, std::nullopt};

// The safe mass of every iteration of one planning call of a synthetic
// planner whose safe set is |first latent| < radius, from rest at the origin
// to the goal (goal_x, goal_y).
std::vector<double> safe_mass_per_iteration(const CemParams& p, float radius, float goal_x, float goal_y,
                                            uint64_t seed) {
  SyntheticPlanner planner(p, [radius](float z) { return std::abs(z) < radius ? 1.0f : 0.0f; });
  Rng rng(seed);
  planner.begin({{0, 0, 0, 0}, goal_x, goal_y, std::nullopt}, rng);
  std::vector<double> mass;
  while (planner.iterations_done() < p.iterations) mass.push_back(planner.iterate(rng).safe_mass);
  return mass;
}

// A clone's parameter table is its own (the table points at its planner's
// fields): setting a parameter on one never changes the other.
TEST(ModelPlanner, ClonesHaveTablesOfTheirOwn) {
  for (const auto& [method, key, value] : {std::tuple{"random", "prior_std", "2.5"}, std::tuple{"slgp", "samples", "77"},
                                           std::tuple{"mpc_oracle", "samples", "77"}}) {
    SCOPED_TRACE(method);
    auto original = make_planner(method, tiny_models());
    const std::string before = original->params().get(key);
    auto clone = original->clone();
    EXPECT_EQ(clone->name(), original->name());
    EXPECT_EQ(clone->params().get(key), before);
    clone->params().set(key, value);
    EXPECT_EQ(original->params().get(key), before);
    original->params().set(key, before);
    EXPECT_EQ(clone->params().get(key), value);
  }
}

TEST(MixtureMoments, MatchesTheMixtureDistribution) {
  // Closed form against a large sample of the mixture itself.
  const double mu = 1.3, var = 0.25, alpha = 0.2, prior_var = 1.0;
  const Moments m = mixture_moments(mu, var, alpha, prior_var);
  Rng rng(7);
  double sum = 0, sum2 = 0;
  constexpr int kN = 400000;
  for (int i = 0; i < kN; ++i) {
    const double x = rng.uniform() < alpha ? std::sqrt(prior_var) * rng.normal() : mu + std::sqrt(var) * rng.normal();
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / kN;
  EXPECT_NEAR(m.mean, mean, 0.01);
  EXPECT_NEAR(m.variance, sum2 / kN - mean * mean, 0.01);
  EXPECT_DOUBLE_EQ(m.mean, (1 - alpha) * mu);
  // alpha = 0 is the elite fit; alpha = 1 is the prior.
  EXPECT_DOUBLE_EQ(mixture_moments(mu, var, 0.0, 1.0).variance, var);
  EXPECT_DOUBLE_EQ(mixture_moments(mu, var, 1.0, 1.0).mean, 0.0);
  EXPECT_DOUBLE_EQ(mixture_moments(mu, var, 1.0, 1.0).variance, 1.0);
  // The mixture is wider than the elites alone (Appendix B).
  EXPECT_GT(m.variance, var);
}

TEST(CemPlanner, VarianceFloorHolds) {
  CemParams p = synthetic_params();
  p.alpha = 0.0f;
  p.min_std = 0.05f;
  p.iterations = 40;
  p.safety_weight = 0.0f;
  SyntheticPlanner planner(p, [](float) { return 1.0f; });
  Rng rng(1);
  planner.plan(kProblem, rng);
  const IterationReport& r = planner.last_report();
  EXPECT_GE(r.std_after.minCoeff(), p.min_std);
  EXPECT_NEAR(r.std_after.minCoeff(), p.min_std, 1e-6) << "40 iterations of plain CEM collapse to the floor";
}

TEST(CemPlanner, SoftElitesAreTheTopKByCost) {
  SyntheticPlanner planner(synthetic_params(), [](float z) { return z > 0 ? 1.0f : 0.0f; });
  Rng rng(2);
  planner.begin(kProblem, rng);
  const IterationReport& r = planner.iterate(rng);
  std::vector<float> sorted = r.cost;
  std::sort(sorted.begin(), sorted.end());
  float worst_elite = 0;
  for (int e : r.elite_indices) worst_elite = std::max(worst_elite, r.cost[static_cast<size_t>(e)]);
  EXPECT_EQ(r.elite_indices.size(), 20u);
  EXPECT_EQ(worst_elite, sorted[19]);
  EXPECT_FALSE(r.fell_back);
}

TEST(CemPlanner, HardModeFallsBackWhenFewerThanKAreSafe) {
  CemParams p = synthetic_params();
  p.elite_mode = EliteMode::kHard;
  // Safe only when the first latent exceeds 2: about 2% of 200 samples.
  SyntheticPlanner planner(p, [](float z) { return z > 2.0f ? 1.0f : 0.0f; });
  Rng rng(3);
  planner.begin(kProblem, rng);
  const IterationReport& r = planner.iterate(rng);
  ASSERT_LT(r.feasible, 20);
  ASSERT_GT(r.feasible, 0);
  EXPECT_TRUE(r.fell_back);
  ASSERT_EQ(r.elite_indices.size(), 20u);
  // Every safe sample is an elite, listed first.
  for (int k = 0; k < r.feasible; ++k) EXPECT_GE(r.min_safety[static_cast<size_t>(r.elite_indices[k])], 0.5f);
  // The fill is the unsafe samples with the lowest task cost (J without the safety term).
  std::vector<float> unsafe_task;
  for (int i = 0; i < r.samples; ++i) {
    if (r.min_safety[static_cast<size_t>(i)] < 0.5f) unsafe_task.push_back(r.goal_cost[i] + r.lateral_cost[i]);
  }
  std::sort(unsafe_task.begin(), unsafe_task.end());
  const float fill_limit = unsafe_task[static_cast<size_t>(20 - r.feasible - 1)];
  for (size_t k = static_cast<size_t>(r.feasible); k < 20; ++k) {
    const size_t e = static_cast<size_t>(r.elite_indices[k]);
    EXPECT_LE(r.goal_cost[e] + r.lateral_cost[e], fill_limit + 1e-5f);
  }
}

TEST(CemPlanner, HybridModeFillsByTheSoftCost) {
  CemParams p = synthetic_params();
  p.elite_mode = EliteMode::kHybrid;
  p.safety_weight = 50.0f;  // make the soft cost differ from the task cost
  SyntheticPlanner planner(p, [](float z) { return z > 2.0f ? 1.0f : std::clamp(0.4f + 0.1f * z, 0.0f, 0.49f); });
  Rng rng(4);
  planner.begin(kProblem, rng);
  const IterationReport& r = planner.iterate(rng);
  ASSERT_TRUE(r.fell_back);
  std::vector<float> unsafe_cost;
  for (int i = 0; i < r.samples; ++i) {
    if (r.min_safety[static_cast<size_t>(i)] < 0.5f) unsafe_cost.push_back(r.cost[static_cast<size_t>(i)]);
  }
  std::sort(unsafe_cost.begin(), unsafe_cost.end());
  const float fill_limit = unsafe_cost[static_cast<size_t>(20 - r.feasible - 1)];
  for (size_t k = static_cast<size_t>(r.feasible); k < 20; ++k) {
    EXPECT_LE(r.cost[static_cast<size_t>(r.elite_indices[k])], fill_limit);
  }
}

TEST(CemPlanner, ReturnsTheBestPlanAcrossIterations) {
  CemParams p = synthetic_params();
  p.iterations = 8;
  p.alpha = 0.9f;  // a noisy search, so later iterations can be worse
  SyntheticPlanner planner(p, [](float) { return 1.0f; });
  Rng rng(5);
  planner.begin(kProblem, rng);
  float lowest = std::numeric_limits<float>::infinity();
  int at = 0;
  while (planner.iterations_done() < p.iterations) {
    const IterationReport& r = planner.iterate(rng);
    const float iteration_best = *std::min_element(r.cost.begin(), r.cost.end());
    if (iteration_best < lowest) {
      lowest = iteration_best;
      at = r.iteration;
    }
  }
  EXPECT_FLOAT_EQ(planner.best().cost, lowest);
  EXPECT_EQ(planner.best().found_at_iteration, at);
  // The plan's states are the rollout of its controls.
  const Plan& best = planner.best();
  EXPECT_NEAR(best.states(0, p.horizon), best.controls.row(0).sum(), 1e-4);
}

TEST(CemPlanner, MixtureKeepsSafeMassAboveAlphaPMin) {
  // Safe set: |first latent| < 0.5 (p_min = P(|N(0,1)| < 0.5) = 0.383); the
  // goal pulls the first latent to +3, outside it.
  const double p_min = std::erf(0.5 / std::sqrt(2.0));
  auto run = [&](float alpha) {
    CemParams p = safe_mass_params(2000, 200, 30);
    p.alpha = alpha;
    const std::vector<double> mass = safe_mass_per_iteration(p, 0.5f, 3.0f, 9.0f, 6);
    return *std::min_element(mass.begin(), mass.end());
  };
  // Binomial slack for 2000 samples at mass ~0.08: 3 standard deviations.
  const double bound = 0.2 * p_min;
  const double slack = 3.0 * std::sqrt(bound * (1 - bound) / 2000);
  EXPECT_GE(run(0.2f), bound - slack);
  EXPECT_LT(run(0.0f), 0.01) << "without the mixture the safe mass collapses";
}

TEST(CemPlanner, MomentMatchingCanLoseTheBoundTheExactMixtureKeepsIt) {
  // Safe set |first latent| < 0.1 (p_min = 0.0797); the goal pulls every
  // latent to about +6. The moment-matched Gaussian of the mixture then puts
  // about half of α p_min (0.016) on the safe set (0.007-0.011 per seed for
  // seeds 11-18): the paper's Appendix argument does not hold for it.
  // Sampling the mixture itself keeps α N prior samples, hence the bound.
  // Averaged over four seeds, so that the margin is not one stream's luck.
  const double p_min = std::erf(0.1 / std::sqrt(2.0));
  auto mean_safe_mass = [&](bool exact) {
    double total = 0;
    int count = 0;
    for (const uint64_t seed : {11, 12, 13, 14}) {
      CemParams p = safe_mass_params(20000, 2000, 25);
      p.exact_mixture = exact;
      const std::vector<double> mass = safe_mass_per_iteration(p, 0.1f, 18.0f, 18.0f, seed);
      total = std::accumulate(mass.begin() + 10, mass.end(), total);
      count += static_cast<int>(mass.size()) - 10;
    }
    return total / count;
  };
  const double bound = 0.2 * p_min;
  EXPECT_GT(mean_safe_mass(true), 0.9 * bound);
  EXPECT_LT(mean_safe_mass(false), 0.7 * bound);
}

TEST(CemPlanner, SameSeedSameResult) {
  SyntheticPlanner a(synthetic_params(), [](float z) { return z > 0 ? 1.0f : 0.0f; });
  SyntheticPlanner b(synthetic_params(), [](float z) { return z > 0 ? 1.0f : 0.0f; });
  Rng ra(9), rb(9);
  EXPECT_EQ(a.plan(kProblem, ra).controls, b.plan(kProblem, rb).controls);
}

TEST(CemPlanner, BadParametersAreRejected) {
  CemPlanner planner("slgp", CemParams{}, tiny_models());
  EXPECT_THROW(planner.params().set("alpha", "1.5"), Error);
  EXPECT_THROW(planner.params().set("horizon", "0"), Error);
  EXPECT_THROW(planner.params().set("elites", "2.5"), Error);
  EXPECT_THROW(planner.params().set("elite_mode", "greedy"), Error);
  try {
    planner.params().set("nonsense", "1");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("samples"), std::string::npos) << "lists the known names: " << e.what();
  }
  planner.params().set("elites", "300");  // in range alone, but more than N = 200
  try {
    planner.validate();
    FAIL() << "K > N must be rejected";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("elites"), std::string::npos) << e.what();
  }
  CemParams p;
  p.horizon = 0;
  EXPECT_THROW(CemPlanner("x", p, tiny_models()).validate(), Error);
  p = CemParams{};
  p.alpha = -0.1f;
  EXPECT_THROW(CemPlanner("x", p, tiny_models()).validate(), Error);
  EXPECT_THROW(make_planner("no_such_method", tiny_models()), Error);
  EXPECT_THROW(make_planner("rce", tiny_models()), Error) << "rce needs the dropout world model";
  planner.params().set("elite_mode", "hybrid");
  EXPECT_EQ(planner.params().get("elite_mode"), "hybrid");
}

// precision=bf16 is opt-in: parsed and reported by the table, refused without
// AVX512-BF16, and where the CPU has it, the plan's costs within bf16's
// rounding of FP32's and not equal to them (the hidden layers ran in bf16).
TEST(Precision, Bf16IsOptInCloseToFp32AndRefusedWithoutTheInstructions) {
  PlanningModels m;
  m.world_model = models::WorldModel({.hidden = 32, .latent = 2, .dropout = 0.0f, .features = {}});
  Rng init(3);
  m.world_model.init(init);
  const models::StateInput input;
  models::StateLatentNetwork clf(2, 32, 1, input);
  clf.net().init(init);
  m.classifier = models::SafetyClassifier(clf);
  m.action_decoder = models::ActionDecoder(models::StateLatentNetwork(2, 32, 2, input));
  CemPlanner fp32("slgp", CemParams{}, m), bf16("slgp", CemParams{}, m);
  EXPECT_EQ(bf16.params().get("precision"), "fp32");
  bf16.params().set("precision", "bf16");
  EXPECT_EQ(bf16.params().get("precision"), "bf16");
  EXPECT_THROW(bf16.params().set("precision", "fp16"), Error);
  const PlanningProblem problem{{9.5f, 3.0f, 0.0f, 0.0f}, 9.5f, 15.5f, std::nullopt};
  if (!nn::bf16_available()) {
    Rng rng(1);
    EXPECT_THROW(bf16.begin(problem, rng), Error);
    return;
  }
  Rng rng_a(1), rng_b(1);
  fp32.begin(problem, rng_a);
  bf16.begin(problem, rng_b);
  const float cost_fp32 = fp32.iterate(rng_a).best_cost, cost_bf16 = bf16.iterate(rng_b).best_cost;
  EXPECT_NE(cost_fp32, cost_bf16);
  EXPECT_NEAR(cost_bf16, cost_fp32, 0.02f * (1.0f + std::abs(cost_fp32)));
}

TEST(OraclePlanner, ReachesAGoalInAnOpenRoom) {
  auto oracle = make_planner("mpc_oracle", tiny_models());
  const EpisodeSpec spec = episode_from(4.0f, 3.0f, 13.0f, 3.5f);
  Rng rng(42);
  const EpisodeResult r = run_episode(*oracle, spec, rng, 200);
  EXPECT_TRUE(r.success) << "goal distance " << r.goal_distance;
  EXPECT_LT(r.steps, 120);
  EXPECT_EQ(r.collisions, 0);
}

TEST(Evaluation, SameNumbersAtAnyThreadCount) {
  auto oracle = make_planner("mpc_oracle", tiny_models());
  oracle->params().set("samples", "40");
  oracle->params().set("elites", "5");
  const auto specs = random_goal_episodes(4, 7);
  const auto one = evaluate_episodes(*oracle, specs, 7, 1, 60);
  const auto two = evaluate_episodes(*oracle, specs, 7, 2, 60);
  ASSERT_EQ(one.size(), two.size());
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].steps, two[i].steps);
    EXPECT_EQ(one[i].goal_distance, two[i].goal_distance);
    EXPECT_EQ(one[i].path.back().x, two[i].path.back().x);
  }
  // The specs come from the seed alone.
  EXPECT_EQ(random_goal_episodes(4, 7)[2].goal_x, specs[2].goal_x);
  EXPECT_NE(random_goal_episodes(4, 8)[2].goal_x, specs[2].goal_x);
}

// The method table: every registered name builds a planner of that name
// whose plans are what its kind says (latent for random and latent CEM, raw
// actions for the simulator planners), the *_lang methods and only they
// follow instructions, and rce is refused without its dropout model.
TEST(MethodRegistry, TraitsDescribeWhatEachPresetBuilds) {
  PlanningModels models = tiny_models();
  models.dropout_world_model = models::WorldModel({.hidden = 8, .latent = 2, .dropout = 0.1f, .features = {}});
  const PlanningProblem problem{{4.0f, 3.0f, 0.0f, 0.0f}, 13.0f, 3.5f, std::nullopt};
  for (const std::string& name : method_names()) {
    const MethodTraits& t = method_traits(name);
    EXPECT_EQ(t.name, name);
    EXPECT_FALSE(method_description(name).empty()) << name;
    EXPECT_EQ(t.follows_instructions, name.find("_lang") != std::string::npos) << name;
    EXPECT_EQ(method_uses_language(name), t.follows_instructions) << name;
    auto p = make_planner(name, models);
    EXPECT_EQ(p->name(), name);
    if (!t.own_sizes) p->params().set("samples", "16"), p->params().set("elites", "4"), p->params().set("horizon", "5");
    Rng rng(1);
    p->plan(problem, rng);
    EXPECT_EQ(p->best().latent, t.kind != MethodKind::kSimulator) << name;
  }
  EXPECT_THROW(method_traits("slgp2"), Error);
  EXPECT_FALSE(method_uses_language("slgp2"));
  EXPECT_TRUE(method_traits("slgp").our_objective);
  EXPECT_FALSE(method_traits("slgp_paper").our_objective);
  EXPECT_THROW(make_planner("rce", tiny_models()), Error);
}

// Several jobs in one pool (the pipeline's tables and ablation cells) give
// each job what it gives alone, at any thread count, and report each job once.
TEST(Evaluation, JobsInOnePoolGiveWhatEachGivesAlone) {
  auto oracle = make_planner("mpc_oracle", tiny_models());
  oracle->params().set("samples", "30");
  oracle->params().set("elites", "5");
  auto random = make_planner("random", tiny_models());
  const std::vector<EpisodeJob> jobs = {{oracle.get(), random_goal_episodes(3, 7), 7},
                                        {random.get(), random_goal_episodes(2, 9), 9},
                                        {oracle.get(), random_goal_episodes(2, 11), 11}};
  for (const int threads : {1, 3}) {
    std::vector<int> reported(jobs.size(), 0);
    int64_t last_done = 0, last_total = 0;
    const auto all = evaluate_episode_jobs(
        jobs, threads, 40, [&](int64_t done, int64_t total) { last_done = done, last_total = total; }, nullptr,
        [&](size_t j, const std::vector<EpisodeResult>& r) {
          ++reported[j];
          EXPECT_EQ(r.size(), jobs[j].specs.size());
        });
    EXPECT_EQ(last_done, 7);
    EXPECT_EQ(last_total, 7);
    ASSERT_EQ(all.size(), jobs.size());
    for (size_t j = 0; j < jobs.size(); ++j) {
      EXPECT_EQ(reported[j], 1) << "job " << j;
      const auto alone = evaluate_episodes(*jobs[j].prototype, jobs[j].specs, jobs[j].seed, 1, 40);
      ASSERT_EQ(all[j].size(), alone.size());
      for (size_t i = 0; i < alone.size(); ++i) {
        EXPECT_EQ(all[j][i].steps, alone[i].steps) << "job " << j << " episode " << i << ", " << threads << " threads";
        EXPECT_EQ(all[j][i].path.back().x, alone[i].path.back().x);
        EXPECT_EQ(all[j][i].path.back().y, alone[i].path.back().y);
        EXPECT_GT(all[j][i].seconds, 0.0);
      }
    }
  }
}

}  // namespace
}  // namespace slgp::planner
