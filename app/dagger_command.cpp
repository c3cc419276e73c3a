// `slgp dagger` — DAgger refinement of the safety classifier (the paper's
// optional last phase, Figure 1): run the planner, record the transitions it
// executes with the simulator's labels, add them to the training data and
// retrain the classifier, for a number of rounds. Half of each round's
// planner episodes are held out: the classifier's false-safe rate at τ on
// them, before and after retraining, is the measure of what the round
// bought. Outputs: OUT/round-R/{dataset.bin, clf/, report.json}, then
// OUT/report.json and OUT/report.md. A finished round (its report.json) is
// skipped on a re-run. τ was calibrated for the first classifier: the report
// says how to recalibrate for the refined one.
#include <filesystem>
#include <thread>

#include <fmt/format.h>

#include "command_flags.h"
#include "cli_common.h"
#include "command_runs.h"
#include "commands.h"
#include "resource_budget.h"
#include "reproduce/json_files.h"
#include "run_folder.h"
#include "slgp/data/aggregate.h"
#include "slgp/data/dataset.h"
#include "slgp/engine/calibration/planner_data.h"
#include "slgp/engine/calibration/statistics.h"
#include "slgp/engine/error.h"
#include "slgp/engine/planner/planner.h"

namespace slgp::app {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
namespace cal = calibration;

// The classifier's errors at τ on planner steps (scores filled).
json classifier_on_steps(const cal::PlannerSteps& steps, double tau) {
  int64_t accepted = 0, false_safe = 0, unsafe = 0, correct = 0;
  for (int64_t i = 0; i < steps.size(); ++i) {
    const auto k = static_cast<size_t>(i);
    const bool accept = steps.score[k] >= tau, safe = steps.safe[k] != 0;
    accepted += accept;
    false_safe += accept && !safe;
    unsafe += !safe;
    correct += (steps.score[k] >= 0.5f) == safe;
  }
  const int64_t n = steps.size();
  return {{"steps", n},
          {"unsafe_fraction", n ? static_cast<double>(unsafe) / n : 0.0},
          {"accepted", accepted},
          {"acceptance", n ? static_cast<double>(accepted) / n : 0.0},
          {"false_safe", false_safe},
          {"false_safe_rate", accepted ? static_cast<double>(false_safe) / accepted : 0.0},
          {"false_safe_upper_95", cal::clopper_pearson_upper(false_safe, accepted, 0.95)},
          {"accuracy_at_0.5", n ? static_cast<double>(correct) / n : 0.0},
          {"auc", models::roc_auc(steps.score, steps.safe)}};
}

std::string percent(const json& j, const char* key) { return fmt::format("{:.2f}%", 100 * j[key].get<double>()); }

json run_round(const DaggerOptions& o, int round, const std::string& out, const std::string& base_data,
               const std::string& base_clf) {
  const std::string dir = fmt::format("{}/round-{}", out, round);
  // The base data first: a bad file must fail before minutes of planning.
  const data::Dataset base = data::load_dataset(base_data);
  fs::create_directories(dir);
  // Every round plans at the run's τ (its calibration of the run's own
  // classifier), whichever classifier the round starts from.
  const planner::PlanningModels run_models = o.models.load(planner::CalibrationUse::kStartingPoint);
  ModelOptions mo = o.models;
  mo.clf = base_clf;
  planner::PlanningModels models = mo.load(planner::CalibrationUse::kUncalibrated);
  models.threshold = run_models.threshold;
  models.threshold_source = run_models.threshold_source;
  models.calibrated = run_models.calibrated;
  models.paper_threshold = run_models.paper_threshold;
  models.paper_threshold_source = run_models.paper_threshold_source;
  auto prototype = planner::make_planner(o.method, models);
  for (const std::string& s : o.settings) prototype->params().set_assignment(s);
  prototype->validate();
  const double tau = std::stod(prototype->params().get("tau"));

  cal::CollectionConfig collection;
  collection.samples = o.steps;
  collection.max_steps = step_limit(o.max_steps, o.models.maze());
  collection.seed = o.seed * 1000 + static_cast<uint64_t>(round);
  collection.threads = resolve_threads(o.threads);
  collection.open_loop_check = false;
  if (!o.json) {
    fmt::print("round {}: {} planner steps with {} at τ = {:.4g}, classifier {}\n", round, o.steps, o.method, tau,
               base_clf);
    std::fflush(stdout);
  }
  ProgressBar bar("dagger round " + std::to_string(round), "steps");
  cal::PlannerSteps steps = cal::collect_planner_steps(*prototype, models, collection, bar.callback(), &interrupt_token());
  bar.finish();
  auto held_out = [](uint32_t e) { return cal::is_holdout_episode(e, 0.5); };
  cal::PlannerSteps test = cal::select_episodes(steps, held_out);
  const cal::PlannerSteps train = cal::select_episodes(steps, [&](uint32_t e) { return !held_out(e); });
  cal::score_steps(test, models.classifier);
  const json before = classifier_on_steps(test, tau);

  // Aggregate: the training episodes of this round join the data (every
  // tenth of them as validation, for early stopping); held-out episodes never do.
  const data::Dataset aggregated =
      data::aggregate_planner_steps(base, train, [](uint32_t e) { return e % 10 == 9; });
  const std::string data_path = dir + "/dataset.bin";
  data::save_dataset(data_path, aggregated);

  TrainClfOptions t;
  t.data = data_path;
  t.wm = o.models.wm_dir();
  t.out = dir + "/clf";
  t.train = o.train;
  t.threads = o.threads;
  t.resume = fs::exists(t.out + "/safety_classifier_training.ckpt");
  t.json = o.json;
  run_train_clf(t);

  ModelOptions refined = o.models;
  refined.clf = t.out;
  planner::PlanningModels after_models = refined.load(planner::CalibrationUse::kUncalibrated);  // its classifier only
  cal::score_steps(test, after_models.classifier);
  const json after = classifier_on_steps(test, tau);
  json report = {{"round", round},
                 {"method", o.method},
                 {"threshold", tau},
                 {"classifier_before", base_clf},
                 {"classifier_after", t.out},
                 {"base_dataset", base_data},
                 {"dataset", data_path},
                 {"transitions", aggregated.size()},
                 {"planner_steps", steps.size()},
                 {"planner_episodes", steps.episode_index.size()},
                 {"added_steps", train.size()},
                 {"held_out_steps", test.size()},
                 {"before", before},
                 {"after", after}};
  write_json_file(dir + "/report.json", report);
  return report;
}

std::string markdown(const json& rounds, const DaggerOptions& o, const std::string& out) {
  std::string md = fmt::format(
      "# DAgger refinement of the safety classifier\n\n"
      "Method {}, {} planner steps a round, seed {}. Each round runs the planner with the current classifier, "
      "adds the transitions of half of its episodes (with the simulator's labels) to the training data and "
      "retrains the classifier; the other half is held out and measures the classifier at τ before and after.\n\n"
      "| round | τ | held-out steps | FSR before | FSR after | CP 95% upper after | acceptance before → after | "
      "AUC before → after | transitions |\n|---|---|---|---|---|---|---|---|---|\n",
      o.method, o.steps, o.seed);
  for (const json& r : rounds) {
    const json &b = r["before"], &a = r["after"];
    md += fmt::format("| {} | {:.4g} | {} | {} | {} | {} | {} → {} | {:.4f} → {:.4f} | {} |\n", r["round"].get<int>(),
                      r["threshold"].get<double>(), r["held_out_steps"].get<int64_t>(), percent(b, "false_safe_rate"),
                      percent(a, "false_safe_rate"), percent(a, "false_safe_upper_95"), percent(b, "acceptance"),
                      percent(a, "acceptance"), b["auc"].get<double>(), a["auc"].get<double>(),
                      r["transitions"].get<int64_t>());
  }
  md += fmt::format(
      "\nτ was calibrated for the classifier the run started with. To calibrate it for the refined one:\n\n"
      "    slgp calibrate --wm {} --clf {} --data {} --out {}/calib\n",
      o.models.wm_dir(), rounds.back()["classifier_after"].get<std::string>(),
      rounds.back()["dataset"].get<std::string>(), out);
  return md;
}

}  // namespace

void run_dagger(const DaggerOptions& o) {
  if (o.rounds < 1) throw Error(fmt::format("--rounds must be at least 1 (got {})", o.rounds));
  if (o.steps < 1) throw Error(fmt::format("--steps must be at least 1 (got {})", o.steps));
  if (o.rounds > 100) throw Error(fmt::format("--rounds must be at most 100 (got {})", o.rounds));
  resolve_threads(o.threads);
  // The planner steps of a round (~200 bytes each, as calibrate) and the aggregated dataset (50 bytes a transition).
  check_memory(fmt::format("--steps {}", o.steps),
               250.0 * (static_cast<double>(o.steps) + step_limit(o.max_steps, o.models.maze())));
  if (planner::method_traits(o.method).kind != planner::MethodKind::kLatentCem) {
    throw Error(fmt::format("dagger needs a latent CEM planner with a classifier (slgp, cem_safety, cem, rce), not {}",
                            o.method));
  }
  const std::string out = o.out.empty() ? (o.models.run.empty() ? std::string()
                                                                  : o.models.run + "/dagger")
                                        : o.out;
  if (out.empty()) throw Error("give --run DIR (output into DIR/dagger) or --out DIR");
  const std::string first_data = resolve_path(o.data, o.models.run, &RunFolder::dataset, "--data");
  json rounds = json::array();
  std::string data = first_data, clf = o.models.clf_dir();
  for (int round = 1; round <= o.rounds; ++round) {
    const std::string report_path = fmt::format("{}/round-{}/report.json", out, round);
    json report;
    if (fs::exists(report_path)) {
      report = reproduce::read_json_file(report_path);
      if (!o.json) fmt::print("round {}: already done ({}), skipped\n", round, report_path);
    } else {
      report = run_round(o, round, out, data, clf);
    }
    if (!o.json) {
      const json &b = report["before"], &a = report["after"];
      fmt::print("round {}: held-out planner FSR at τ {} -> {} (CP 95% upper {}), acceptance {} -> {}, AUC {:.4f} -> "
                 "{:.4f}\n",
                 round, percent(b, "false_safe_rate"), percent(a, "false_safe_rate"), percent(a, "false_safe_upper_95"),
                 percent(b, "acceptance"), percent(a, "acceptance"), b["auc"].get<double>(), a["auc"].get<double>());
    }
    data = report["dataset"].get<std::string>();
    clf = report["classifier_after"].get<std::string>();
    rounds.push_back(std::move(report));
  }
  const json summary = {{"rounds", rounds}, {"classifier", clf}, {"dataset", data}};
  write_json_file(out + "/report.json", summary);
  reproduce::write_text_file(out + "/report.md", markdown(rounds, o, out));
  if (o.json) {
    print_json(summary);
  } else {
    fmt::print("wrote {}/report.json and {}/report.md; the refined classifier is {}\n", out, out, clf);
  }
}

void register_dagger_command(CLI::App& app) {
  auto o = std::make_shared<DaggerOptions>();
  auto* cmd = app.add_subcommand(
      "dagger", "DAgger refinement: retrain the classifier on the transitions the planner executes");
  o->models.add_to(cmd);
  cmd->add_option("--data", o->data, "Base dataset (default RUN/dataset.bin)");
  cmd->add_option("--out", o->out, "Output folder (default RUN/dagger)");
  PlannerFlags::add_to(cmd, o->method, o->settings, "Planner that collects the data");
  cmd->add_option("--rounds", o->rounds, "Refinement rounds")->capture_default_str();
  cmd->add_option("--steps", o->steps, "Planner steps collected a round (half of the episodes held out)")
      ->capture_default_str();
  add_max_steps_flag(cmd, o->max_steps);
  cmd->add_option("--seed", o->seed, "Seed of the planner episodes")->capture_default_str();
  add_threads_flag(cmd, o->threads, "the data");
  cmd->add_option("--epochs", o->train.epochs, "Classifier epochs a round")->capture_default_str();
  cmd->add_flag("--json", o->json, "Machine-readable output");
  add_max_memory_option(cmd);
  cmd->callback([o] { run_dagger(*o); });
}

}  // namespace slgp::app
