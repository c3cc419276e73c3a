// The training and planning commands end to end: train-wm and train-clf on a
// small dataset, plan and evaluate on the bundled models, and their errors.
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_util.h"

namespace slgp {
namespace {

using nlohmann::json;
using test::run_slgp;

TEST(CliTraining, TrainWorldModelThenClassifierIntoARunFolder) {
  test::TempDir dir;
  const std::string run = "'" + dir.path().string() + "'";
  ASSERT_EQ(run_slgp("collect --transitions 20000 --seed 1 --run " + run).exit_code, 0);
  const auto wm = run_slgp("train-wm --run " + run + " --epochs 2 --decoder-epochs 3 --json");
  ASSERT_EQ(wm.exit_code, 0) << wm.output;
  const json metrics = json::parse(wm.output);
  EXPECT_EQ(metrics["world_model"]["history"]["epochs"], 2);
  EXPECT_GT(metrics["world_model"]["metrics"]["one_step_rmse"].get<double>(), 0.0);
  EXPECT_EQ(metrics["world_model"]["metrics"]["rollout_mse"].size(), 30u);
  EXPECT_TRUE(metrics.contains("action_decoder"));
  for (const char* file : {"wm/world_model.ckpt", "wm/world_model_training.ckpt", "wm/action_decoder.ckpt",
                           "wm/metrics.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir.path() / file)) << file;
  }
  const auto clf = run_slgp("train-clf --run " + run + " --epochs 2 --json");
  ASSERT_EQ(clf.exit_code, 0) << clf.output;
  const json c = json::parse(clf.output);
  EXPECT_GT(c["classifier"]["validation"]["auc"].get<double>(), 0.5);
  EXPECT_EQ(c["classifier"]["validation"]["reliability"].size(), 10u);
  // Resuming a finished run continues to the new epoch limit.
  const auto more = run_slgp("train-clf --run " + run + " --epochs 3 --resume --json");
  ASSERT_EQ(more.exit_code, 0) << more.output;
  EXPECT_EQ(json::parse(more.output)["classifier"]["history"]["epochs"], 3);
}

TEST(CliTraining, ClearErrors) {
  test::TempDir dir;
  test::expect_commands({
      {"train-wm --data '" + dir.file("missing.bin") + "' --out '" + dir.file("wm") + "'", 1, "does not exist"},
      {"train-wm --data x --out '" + dir.file("wm") + "' --resume", 1, "no training state"},
      {"train-clf --data x --wm '" + dir.file("nowm") + "' --out '" + dir.file("clf") + "'", 1, ""},
  });
}

TEST(CliPlanning, PlanOnTheBundledModels) {
  const auto r = run_slgp("plan --method slgp --set samples=60 --set elites=6 --set iterations=3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json j = json::parse(r.output);
  EXPECT_EQ(j["iterations"].size(), 3u);
  EXPECT_EQ(j["best"]["states"].size(), 31u);
  EXPECT_EQ(j["params"]["samples"], 60);
  const double mass = j["iterations"][0]["safe_mass"].get<double>();
  EXPECT_GE(mass, 0.0);
  EXPECT_LE(mass, 1.0);
  // The plan starts at the given state, is the best of every iteration, and
  // its first action is a simulator action.
  EXPECT_FLOAT_EQ(j["best"]["states"][0][0].get<float>(), 9.5f);
  EXPECT_FLOAT_EQ(j["best"]["states"][0][1].get<float>(), 3.5f);  // the start region's centre
  for (const auto& it : j["iterations"]) EXPECT_LE(j["best"]["cost"].get<double>(), it["best_cost"].get<double>() + 1e-6);
  for (const auto& a : j["first_action"]) {
    EXPECT_GE(a.get<double>(), -1.0);
    EXPECT_LE(a.get<double>(), 1.0);
  }
  // The agent moves toward the goal above: the plan ends higher than it starts.
  EXPECT_GT(j["best"]["states"][30][1].get<float>(), 3.0f);
}

TEST(CliPlanning, BadMethodsAndParametersAreClearErrors) {
  test::expect_commands({
      {"plan --method teleport", 1, "known methods"},
      {"plan --set alpha=2", 1, "out of range"},
      {"plan --set elites=500", 1, "elites"},
      {"plan --state 0,0,0,0", 1, ""},
  });
}

TEST(CliPlanning, EvaluateReportsTheTableMetrics) {
  const auto r = run_slgp("evaluate --methods random,mpc_oracle --episodes 2 --max-steps 20 --seed 3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json j = json::parse(r.output);
  ASSERT_EQ(j["methods"].size(), 2u);
  for (const auto& m : j["methods"]) {
    EXPECT_EQ(m["episodes"], 2);
    EXPECT_TRUE(m.contains("success_rate"));
    EXPECT_TRUE(m.contains("wall_contact"));
    EXPECT_EQ(m["results"].size(), 2u);
  }
  // Values, not only keys: the simulator oracle ends closer to the goal than
  // the random policy on the same episodes.
  EXPECT_LT(j["methods"][1]["goal_distance"]["mean"].get<double>(), j["methods"][0]["goal_distance"]["mean"].get<double>())
      << j.dump();
  EXPECT_EQ(run_slgp("evaluate --methods random,bogus --episodes 1").exit_code, 1);
}

TEST(CliPlanning, SafeMassReportsTheBound) {
  const auto r = run_slgp("safemass --iterations 5 --prior-samples 500 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json j = json::parse(r.output);
  // α = 0 once; α = 0.2 with each mixture update, from the same start and seed.
  ASSERT_EQ(j["runs"].size(), 3u);
  EXPECT_EQ(j["runs"][0]["update"].get<std::string>(), "none");
  EXPECT_EQ(j["runs"][1]["update"].get<std::string>(), "moment_matching");
  EXPECT_EQ(j["runs"][2]["update"].get<std::string>(), "exact_mixture");
  for (int k : {1, 2}) {
    const json& run = j["runs"][k];
    EXPECT_EQ(run["safe_mass"].size(), 5u);
    EXPECT_NEAR(run["bound"].get<double>(), 0.2 * j["p_min"].get<double>(), 1e-9);
    // The verdict follows from the recorded test: held exactly when no
    // iteration's binomial p-value falls below the Bonferroni level.
    EXPECT_EQ(run["held"].get<bool>(), run["min_p_value"].get<double>() >= run["test_level"].get<double>());
    EXPECT_NEAR(run["test_level"].get<double>(), 0.05 / 5, 1e-12);
    double lowest = 1;
    int below = 0;
    for (const auto& m : run["safe_mass"]) {
      lowest = std::min(lowest, m.get<double>());
      below += m.get<double>() < run["bound"].get<double>();
    }
    EXPECT_DOUBLE_EQ(run["min_safe_mass"].get<double>(), lowest);
    EXPECT_EQ(run["iterations_below_bound"].get<int>(), below);
  }
  // Sampling the mixture itself keeps round(α N) prior samples in every
  // batch, so the theorem's bound holds (Theorem 5.2; docs/RESULTS.md).
  EXPECT_TRUE(j["runs"][2]["held"].get<bool>()) << j["runs"][2].dump();
  // Iteration 1 samples the prior under both updates; later iterations differ.
  EXPECT_EQ(j["runs"][1]["safe_mass"][0], j["runs"][2]["safe_mass"][0]);
  EXPECT_NE(j["runs"][1]["safe_mass"], j["runs"][2]["safe_mass"]);
  const auto one = run_slgp("safemass --iterations 3 --prior-samples 200 --updates exact --json");
  ASSERT_EQ(one.exit_code, 0) << one.output;
  EXPECT_EQ(json::parse(one.output)["runs"].size(), 2u);
  const auto bad = run_slgp("safemass --iterations 3 --updates gaussian");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("--updates expects moment and/or exact"), std::string::npos) << bad.output;
}

TEST(CliDagger, BadInputIsAClearError) {
  test::TempDir tmp;
  const std::string out = " --out '" + (tmp.path() / "dagger").string() + "'";
  test::expect_commands({{"dagger --rounds 0" + out, 1, "--rounds must be at least 1"},
                         {"dagger --method random" + out, 1, "latent CEM planner"},
                         {"dagger", 1, "--run DIR"}});
  const auto data = run_slgp("dagger --data '" + (tmp.path() / "missing.bin").string() + "'" + out);
  EXPECT_EQ(data.exit_code, 1) << data.output;
  EXPECT_NE(data.output.find("missing.bin"), std::string::npos) << data.output;
}

}  // namespace
}  // namespace slgp
