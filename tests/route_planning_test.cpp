// Our objective (docs/PLANNER.md): the route field and its wall-free valleys,
// route choice without language, the summed safety term, the action-rate
// term, executing the elite mean, the presets of both objectives, and the
// privileged reference reaching a goal above a wall segment without
// touching a wall.
#include <cmath>

#include <gtest/gtest.h>

#include "slgp/engine/colordoor.h"
#include "slgp/engine/error.h"
#include "slgp/engine/planner/baselines.h"
#include "slgp/engine/planner/cem_planner.h"
#include "slgp/engine/planner/episode.h"
#include "planner_test_util.h"
#include "slgp/engine/planner/route_field.h"

namespace slgp::planner {
namespace {

namespace cd = colordoor;
const maze::Maze& kMaze = maze::bundled_colordoor();

using test::episode_from;
using test::tiny_models;

TEST(RouteField, IsTheTravelDistanceThroughTheChosenDoors) {
  const RouteField field(kMaze, 15.5f, 15.5f, {2, 2});  // red door at wall A, blue door at wall B: straight up x = 15.5
  EXPECT_LT(field(15.5f, 15.5f), 0.2f);
  // Straight up the door centres, away from every wall: about the distance itself.
  EXPECT_NEAR(field(15.5f, 3.0f), 12.5f, 0.8f);
  // Decreasing along the route.
  float previous = field(15.5f, 2.5f);
  for (float y = 3.0f; y <= 15.5f; y += 0.5f) {
    EXPECT_LT(field(15.5f, y), previous) << "y " << y;
    previous = field(15.5f, y);
  }
  // Inside a wall or a closed door: large but finite.
  EXPECT_GT(field(6.5f, 6.5f), 100.0f);
  EXPECT_GT(field(3.5f, 6.5f), 100.0f) << "the green door of wall A is closed on this route";
  EXPECT_TRUE(std::isfinite(field(3.5f, 6.5f)));
  EXPECT_TRUE(std::isfinite(field(1e30f, -1e30f)));
  EXPECT_TRUE(std::isfinite(field(std::nanf(""), 3.0f)));
}

TEST(RouteField, IsNotFooledByWalls) {
  // Under a wall segment the field counts the way round through a door, not
  // the straight line through the wall (the paper's (y - y*)^2 rewards
  // pressing against the wall).
  const RouteField field(kMaze, 6.5f, 15.5f, {kAnyDoor, kAnyDoor});
  const float under_wall = field(6.5f, 5.5f);
  EXPECT_GT(under_wall, (15.5f - 5.5f) + 2.0f);
  // Across the room at the blue door's entrance it is lower than under the wall.
  EXPECT_LT(field(9.5f, 5.0f), under_wall);
  // Next to a wall travel costs more than in the open: the valley runs down the door centre.
  EXPECT_LT(field(9.5f, 6.5f), field(8.3f, 6.5f));
  EXPECT_LT(field(9.5f, 6.5f), field(10.7f, 6.5f));
}

TEST(RouteField, ChoosesTheDoorsOfTheShortestRoute) {
  EXPECT_EQ(choose_route(kMaze, 15.5f, 3.0f, 15.5f, 15.5f), (DoorChoice{2, 2}));
  EXPECT_EQ(choose_route(kMaze, 3.5f, 3.0f, 3.5f, 15.5f), (DoorChoice{0, 0}));
  EXPECT_EQ(choose_route(kMaze, 9.5f, 3.0f, 9.5f, 15.5f), (DoorChoice{1, 1}));
  // Start under the wall-A segment between the green and the blue door, goal
  // above the wall-B segment between the red and the green door.
  const DoorChoice d = choose_route(kMaze, 6.0f, 3.0f, 6.5f, 15.5f);
  EXPECT_TRUE(d[0] == 0 || d[0] == 1);
  EXPECT_TRUE(d[1] == 0 || d[1] == 1);
}

TEST(RouteField, DoorsFromLateralTargets) {
  EXPECT_EQ(doors_from_targets(kMaze, {3.4f, std::nanf("")}), (DoorChoice{0, kAnyDoor}));
  EXPECT_EQ(doors_from_targets(kMaze, {15.0f, 9.7f}), (DoorChoice{2, 1}));
  EXPECT_EQ(doors_from_targets(kMaze, {std::nanf(""), std::nanf("")}), (DoorChoice{kAnyDoor, kAnyDoor}));
}

// A synthetic planner: z integrates as a velocity, and step t is unsafe when
// its first latent is positive (c_t = 0), safe otherwise (c_t = 1).
class StepSafetyPlanner : public CemPlanner {
 public:
  explicit StepSafetyPlanner(const CemParams& params) : CemPlanner("synthetic", params, tiny_models()) {}
  int unsafe_steps(int sample) const {
    int n = 0;
    for (int t = 0; t < params_.horizon; ++t) n += controls_(2 * t, sample) > 0.0f;
    return n;
  }

 protected:
  void rollout(Rng&) override {
    for (Eigen::Index i = 0; i < controls_.cols(); ++i) {
      Eigen::Vector4f s(problem_.state.x, problem_.state.y, 0, 0);
      rollouts_.block(0, i, 4, 1) = s;
      float unsafe = 0, discount = 1;
      for (int t = 0; t < params_.horizon; ++t) {
        s.head<2>() += 0.1f * controls_.block(2 * t, i, 2, 1);
        rollouts_.block(4 * (t + 1), i, 4, 1) = s;
        if (controls_(2 * t, i) > 0.0f) unsafe += discount;
        discount *= params_.safety_discount;
      }
      min_safety_[static_cast<size_t>(i)] = unsafe > 0 ? 0.0f : 1.0f;
      unsafe_sum_[static_cast<size_t>(i)] = unsafe;
    }
  }
};

CemParams step_params() {
  CemParams p;
  p.horizon = 6;
  p.tau = 0.5f;
  p.safety_weight = 2.0f;
  return p;
}

const PlanningProblem kOpenRoom{{5.0f, 3.0f, 0.0f, 0.0f}, 12.0f, 3.5f, std::nullopt};

TEST(SafetyTerm, SumCountsUnsafeStepsTheBottleneckDoesNot) {
  for (const bool sum : {true, false}) {
    CemParams p = step_params();
    p.safety_sum = sum;
    StepSafetyPlanner planner(p);
    Rng rng(3);
    planner.begin(kOpenRoom, rng);
    const IterationReport& r = planner.iterate(rng);
    bool saw_several = false;
    for (int i = 0; i < r.samples; ++i) {
      const int unsafe = planner.unsafe_steps(i);
      saw_several = saw_several || unsafe > 1;
      const float expected = sum ? 2.0f * static_cast<float>(unsafe) : (unsafe > 0 ? 2.0f : 0.0f);
      EXPECT_FLOAT_EQ(r.safety_cost[static_cast<size_t>(i)], expected) << "sample " << i << " sum " << sum;
    }
    EXPECT_TRUE(saw_several);
  }
}

TEST(SafetyTerm, DiscountWeighsEarlyStepsMore) {
  CemParams p = step_params();
  p.safety_sum = true;
  p.safety_discount = 0.5f;
  StepSafetyPlanner planner(p);
  Rng rng(4);
  planner.begin(kOpenRoom, rng);
  const IterationReport& r = planner.iterate(rng);
  for (int i = 0; i < r.samples; ++i) {
    double expected = 0, discount = 1;
    for (int t = 0; t < p.horizon; ++t) {
      if (r.controls(2 * t, i) > 0.0f) expected += discount;
      discount *= 0.5;
    }
    EXPECT_NEAR(r.safety_cost[static_cast<size_t>(i)], 2.0 * expected, 1e-5);
  }
}

TEST(SmoothnessTerm, IsTheActionRateFromThePreviousControl) {
  CemParams p = step_params();
  p.action_rate_weight = 0.5f;
  StepSafetyPlanner planner(p);
  Rng rng(5);
  planner.plan(kOpenRoom, rng);  // a first plan: its first control is z_{-1} of the next
  const Eigen::VectorXf before = planner.best().controls.col(0);
  planner.begin(kOpenRoom, rng);
  const IterationReport& r = planner.iterate(rng);
  for (int i = 0; i < r.samples; ++i) {
    double expected = 0;
    for (int t = 0; t < p.horizon; ++t) {
      for (int k = 0; k < 2; ++k) {
        const float previous = t == 0 ? before(k) : r.controls(2 * (t - 1) + k, i);
        expected += std::pow(r.controls(2 * t + k, i) - previous, 2);
      }
    }
    EXPECT_NEAR(r.smoothness_cost[static_cast<size_t>(i)], 0.5 * expected, 1e-4);
    EXPECT_NEAR(r.cost[static_cast<size_t>(i)],
                r.goal_cost[static_cast<size_t>(i)] + r.lateral_cost[static_cast<size_t>(i)] +
                    r.safety_cost[static_cast<size_t>(i)] + r.smoothness_cost[static_cast<size_t>(i)],
                1e-3);
  }
}

TEST(Execution, TheEliteMeanIsExecutedWhenAsked) {
  auto oracle = make_planner("reference", tiny_models());
  ASSERT_EQ(oracle->params().get("execute_mean"), "true");
  Rng rng(6);
  const cd::State s{5.0f, 3.0f, 0.0f, 0.0f};
  oracle->plan({s, 12.0f, 3.5f, std::nullopt}, rng);
  const IterationReport& r = oracle->last_report();
  Eigen::Vector2f mean = Eigen::Vector2f::Zero();
  for (int e : r.elite_indices) mean += r.controls.block(0, e, 2, 1);
  mean /= static_cast<float>(r.elite_indices.size());
  const cd::Action a = oracle->first_action(s);
  EXPECT_NEAR(a.ax, std::clamp(mean(0), -1.0f, 1.0f), 1e-5);
  EXPECT_NEAR(a.ay, std::clamp(mean(1), -1.0f, 1.0f), 1e-5);
  oracle->params().set("execute_mean", "false");
  oracle->plan({s, 12.0f, 3.5f, std::nullopt}, rng);
  const cd::Action b = oracle->first_action(s);
  EXPECT_NEAR(b.ax, std::clamp(oracle->best().controls(0, 0), -1.0f, 1.0f), 1e-6);
}

TEST(Presets, OursAndThePapersAreBothKept) {
  for (const char* name : {"slgp", "slgp_lang", "reference", "reference_lang"}) {
    auto p = make_planner(name, tiny_models());
    for (const char* key : {"route_cost", "auto_route", "safety_sum", "exact_mixture", "execute_mean"}) {
      EXPECT_EQ(p->params().get(key), "true") << name << " " << key;
    }
  }
  for (const char* name : {"slgp_paper", "slgp_lang_paper"}) {
    auto p = make_planner(name, tiny_models());
    for (const char* key : {"route_cost", "auto_route", "safety_sum", "exact_mixture", "execute_mean", "warm_start"}) {
      EXPECT_EQ(p->params().get(key), "false") << name << " " << key;
    }
    EXPECT_EQ(p->params().get("safety_weight"), "1");
    EXPECT_EQ(p->params().get("alpha"), "0.2");
    EXPECT_EQ(p->params().get("elite_mode"), "soft");
  }
  EXPECT_TRUE(method_uses_language("slgp_lang"));
  EXPECT_TRUE(method_uses_language("slgp_lang_paper"));
  EXPECT_FALSE(method_uses_language("slgp_paper"));
  EXPECT_FALSE(method_uses_language("reference"));
  EXPECT_TRUE(method_uses_language("reference_lang"));
}

TEST(Presets, OurParametersAreRangeChecked) {
  auto p = make_planner("slgp", tiny_models());
  for (const char* bad : {"safety_discount=1.5", "safety_discount=-0.1", "action_rate_weight=-1", "route_weight=nan",
                          "clearance_weight=1e9", "latent_prior_weight=inf", "route_cost=maybe", "execute_mean=2"}) {
    EXPECT_THROW(p->params().set_assignment(bad), Error) << bad;
  }
  p->params().set_assignment("safety_discount=0.9");
  EXPECT_EQ(p->params().get("safety_discount"), "0.9");
}

TEST(Presets, EachObjectiveUsesTheThresholdCertifiedForIt) {
  PlanningModels m = tiny_models();
  m.threshold = 0.25f;
  EXPECT_EQ(make_planner("slgp_paper", m)->params().get("tau"), "0.25") << "no paper calibration: the one there is";
  m.paper_threshold = 0.75f;
  for (const char* name : {"slgp", "slgp_lang"}) EXPECT_EQ(make_planner(name, m)->params().get("tau"), "0.25") << name;
  for (const char* name : {"slgp_paper", "slgp_lang_paper", "cem_safety", "cem"}) {
    EXPECT_EQ(make_planner(name, m)->params().get("tau"), "0.75") << name;
  }
}

TEST(RouteChoice, NeverStuckUnderAWallSegmentWithoutLanguage) {
  // Start under the wall-A segment between two doors, goal above a wall-B
  // segment: the paper's cost pulls straight up into the wall; the route
  // field goes round through doors. The reference planner (simulator and
  // true labels) must get there without a collision and with almost no
  // wall contact.
  auto reference = make_planner("reference", tiny_models());
  const EpisodeSpec spec = episode_from(6.5f, 3.5f, 6.5f, 15.5f);
  Rng rng(7);
  const EpisodeResult r = run_episode(*reference, spec, rng, 400);
  EXPECT_TRUE(r.success) << "goal distance " << r.goal_distance << " after " << r.steps << " steps";
  EXPECT_EQ(r.collisions, 0);
  EXPECT_LE(r.wall_contact, 0.05);
  ASSERT_TRUE(reference->route().has_value());
  EXPECT_NE(r.route, -1) << "both walls crossed upward";
}

TEST(RouteChoice, AnInstructionOverridesTheShortestRoute) {
  auto reference = make_planner("reference", tiny_models());
  EpisodeSpec spec = episode_from(15.5f, 3.5f, 15.5f, 15.5f);
  spec.lateral_targets = LateralTargets{9.5f, 3.5f};  // blue at wall A, red at wall B
  Rng rng(8);
  const EpisodeResult r = run_episode(*reference, spec, rng, 500);
  EXPECT_TRUE(r.success);
  EXPECT_EQ(reference->route(), (DoorChoice{1, 0}));
  EXPECT_EQ(r.route, cd::route_id(cd::Color::kBlue, cd::Color::kRed));
}

}  // namespace
}  // namespace slgp::planner
