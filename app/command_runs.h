// The options and bodies of the model-building commands (train-wm,
// train-clf, train-lang, calibrate, dagger) and of safemass, callable without the command line so
// `slgp reproduce` runs exactly what the commands run and writes the same
// files. The commands register their flags onto these structs.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "model_options.h"
#include "slgp/engine/calibration/calibration.h"
#include "slgp/engine/language/aligner.h"
#include "slgp/engine/models/action_decoder.h"
#include "slgp/engine/models/safety_classifier.h"
#include "slgp/engine/models/train_world_model.h"

namespace slgp::app {

struct TrainWmOptions {
  std::string data, run, out;
  std::string map;  // --map: checked against the data's map when given
  models::WorldModelConfig model;
  std::string features = "absolute";  // --features, into model.features.kind
  models::WorldModelTrainConfig train;
  models::ActionDecoderTrainConfig decoder;
  int horizon = 30;
  int threads = 0;  // gradient-shard workers, 0: every core
  bool resume = false, json = false;
};
// Trains the world model (the dropout variant when model.dropout > 0), then
// the action decoder; writes OUT/metrics[_dropout].json last.
void run_train_wm(const TrainWmOptions& options);

struct TrainClfOptions {
  std::string data, run, wm, out;
  std::string map;  // --map: checked against the data's map when given
  models::ClassifierTrainConfig train;
  int threads = 0;  // gradient-shard workers, 0: every core
  bool no_class_weighting = false, resume = false, json = false;
};
// Trains the safety classifier; writes OUT/metrics.json last.
void run_train_clf(const TrainClfOptions& options);

struct TrainLangOptions {
  std::string run, out, corpus, lexicon, map;
  language::EncoderConfig encoder;
  language::AlignerConfig aligner;
  language::AlignerTrainConfig train;
  bool json = false;
  bool silent = false;  // print nothing (an aligner trained on a map's first use)
};
// Trains the language aligner; writes OUT/metrics.json and OUT/manifest.json last.
void run_train_lang(const TrainLangOptions& options, const std::string& command_line);

struct CalibrateOptions {
  ModelOptions models;
  std::string data, out, method = "slgp", epsilon = "one-step";
  std::string maps;  // --maps DIR: episodes over these maps (map-general models), not --map's alone
  std::string held_out_maps;  // --held-out-maps DIR: τ* checked on planner episodes over maps not calibrated on
  std::vector<std::string> settings;
  calibration::CalibrationConfig config;
  calibration::CollectionConfig collection;
  std::optional<double> delta;
  std::optional<double> initial_threshold;
  bool no_open_loop = false, json = false;
  // false: an uncertified calibration writes its report and returns (no
  // threshold.json) instead of throwing; the pipeline records it and goes on.
  bool require_certified = true;
};
// Planner-induced calibration; writes OUT/report.json, OUT/report.md and,
// when certified, OUT/threshold.json.
void run_calibrate(CalibrateOptions options);

struct SafeMassOptions {
  ModelOptions models;
  // Empty: two cells below a wall-A segment moving up (ColorDoor: 12.5,4,0,1), the goal region's centre.
  std::string state, goal, alphas = "0,0.2";
  // Mixture updates run for each α > 0: "moment" (the moment-matched
  // Gaussian of SPEC §4) and "exact" (exact_mixture: sample the mixture).
  std::string updates = "moment,exact";
  std::vector<std::string> settings;
  int iterations = 50, horizon = 10, prior_samples = 10000;
  uint64_t seed = 0;
  bool json = false;
  planner::CalibrationUse calibration = planner::CalibrationUse::kRequired;  // the pipeline: kIfPresent
};
// Figure 3: safe mass per iteration for each α (and, for α > 0, each mixture
// update) with p_min and the bound's per-iteration binomial test; writes
// RUN/eval/safemass.json with --run.
void run_safemass(const SafeMassOptions& options);

struct SampleComplexityConfig {
  int k = 10;
  double delta = 0.05;
  std::vector<double> p_safe = {0.05, 0.1, 0.2, 0.3, 0.5};
  std::vector<int> trials = {50, 10000};  // Monte Carlo trial counts, one empirical column each
  uint64_t seed = 0;
};
// Table 4: for each p_safe, the bounds (Eq. 9 as printed, the paper's
// tabulated formula, the exact Chernoff solution, the exact binomial
// quantile), each with P[Bin(ceil N, p) >= K], the paper's row at its
// setting, and the Monte Carlo counts. `slgp samplecomplexity --json` prints
// it; the pipeline writes it to RUN/eval/samplecomplexity.json.
nlohmann::ordered_json sample_complexity_report(const SampleComplexityConfig& config);

struct DaggerOptions {
  ModelOptions models;        // the run's world model, classifier (round 1) and τ
  std::string data, out;      // base dataset (default RUN/dataset.bin), output (default RUN/dagger)
  std::string method = "slgp";
  std::vector<std::string> settings;
  int rounds = 1;
  int64_t steps = 20'000;     // planner steps a round; half of the episodes are held out
  int max_steps = 0;          // 0: the map's step limit
  uint64_t seed = 0;
  int threads = 0;            // 0: all cores
  models::ClassifierTrainConfig train;
  bool json = false;
};
// DAgger rounds: planner data → aggregated dataset → retrained classifier;
// writes OUT/round-R/{dataset.bin, clf/, report.json}, OUT/report.{json,md}.
void run_dagger(const DaggerOptions& options);

}  // namespace slgp::app
