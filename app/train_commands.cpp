// `slgp train-wm` (the latent action world model, then the action decoder)
// and `slgp train-clf` (the safety classifier on re-encoded latents).
// Training runs in the engine; this file parses flags, shows progress, writes
// the metrics JSON and reports interruptions.
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "command_flags.h"
#include "cli_common.h"
#include "command_runs.h"
#include "commands.h"
#include "map_option.h"
#include "slgp/engine/paper_numbers.h"
#include "run_folder.h"
#include "slgp/data/dataset.h"
#include "slgp/engine/error.h"
#include "slgp/engine/models/model_map.h"
#include "slgp/engine/models/action_decoder.h"
#include "slgp/engine/models/safety_classifier.h"
#include "slgp/engine/models/train_world_model.h"

namespace slgp::app {

// The longest open-loop rollout curve train-wm evaluates (steps).
constexpr int kMaxRolloutHorizon = 10000;
namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

// Prints one line per epoch (human mode) with a running ETA.
models::EpochFn epoch_printer(const std::string& what, int max_epochs, bool quiet) {
  return [what, max_epochs, quiet](const models::EpochRecord& e, const models::TrainingHistory& h) {
    if (quiet) return;
    const double mean_epoch = h.training_seconds / std::max(1, h.completed_epochs());
    const int left = std::min(max_epochs - e.epoch, h.stopped_early ? 0 : max_epochs - e.epoch);
    fmt::print("{} epoch {:>3}/{}  train {:.6f}  val {:.6f}{}  {:.0f} samples/s  {}  ETA {}\n", what, e.epoch,
               max_epochs, e.train_loss, e.validation_loss, e.improved ? " *" : "  ", e.samples_per_second,
               format_duration(e.seconds), format_duration(left * mean_epoch));
    std::fflush(stdout);
  };
}

// Map-general models compute their features on each transition's map: the data must say which.
void require_maps_for(const models::StateInput& input, const MappedDataset& data) {
  if (input.map_general() && !data.maps_known()) {
    throw Error(fmt::format("{} features are computed from each transition's map; {}",
                            models::feature_kind_name(input.features().kind), data.missing_maps_hint()));
  }
}

// --map of the training commands.
void add_data_map_option(CLI::App* command, std::string& path) {
  command->add_option("--map", path,
                      "Map file the data must have been collected on (default: the map the dataset records)");
}

json history_summary(const models::TrainingHistory& h) {
  return {{"epochs", h.completed_epochs()},
          {"best_epoch", h.best_epoch},
          {"best_validation_loss", h.best_validation_loss},
          {"stopped_early", h.stopped_early},
          {"training_seconds", h.training_seconds},
          {"seconds_per_epoch", h.completed_epochs() ? h.training_seconds / h.completed_epochs() : 0.0},
          {"curve", json(models::to_json(h))["epochs"]}};
}

[[noreturn]] void report_interrupt(const std::string& what, const models::TrainingHistory& h,
                                   const std::string& best_path, const std::string& state_path,
                                   const std::string& command) {
  std::string kept = h.best_epoch > 0
                         ? fmt::format("the best checkpoint so far (epoch {}, validation loss {:.6f}) is kept in {}",
                                       h.best_epoch, h.best_validation_loss, best_path)
                         : std::string("no epoch finished, so no checkpoint was written");
  const std::string next = fs::exists(state_path) ? fmt::format("continue with `{} --resume`", command)
                                                  : fmt::format("start again with `{}`", command);
  throw Cancelled(fmt::format("{} stopped after {} complete epochs; {}; {}", what, h.completed_epochs(), kept, next));
}

// After new checkpoints in a run folder: a calibration there certified other
// models, which every planning command will now refuse; say so here.
void note_stale_calibration(const std::string& run) {
  if (run.empty()) return;
  for (const std::string& file : {RunFolder{run}.calibration() + "/threshold.json",
                                  RunFolder{run}.calibration() + "/paper/threshold.json"}) {
    if (fs::exists(file)) {
      fmt::print(stderr,
                 "note: {} was certified for the previous models and no longer applies; re-run `slgp calibrate "
                 "--run {}`{}\n",
                 file, run, file.ends_with("paper/threshold.json") ? " --method slgp_paper --out " + RunFolder{run}.calibration() + "/paper" : "");
    }
  }
}

}  // namespace

void run_train_wm(const TrainWmOptions& o) {
  const int threads = resolve_threads(o.threads);  // checked before anything is read
  const std::string data_path = resolve_path(o.data, o.run, &RunFolder::dataset, "--data");
  const std::string out = resolve_path(o.out, o.run, &RunFolder::world_model, "--out");
  const bool dropout_variant = o.model.dropout > 0.0f;
  const std::string suffix = dropout_variant ? "_dropout" : "";
  const std::string best_path = out + "/world_model" + suffix + ".ckpt";
  const std::string state_path = out + "/world_model" + suffix + "_training.ckpt";
  const std::string decoder_path = out + "/action_decoder.ckpt";
  const std::string metrics_path = out + "/metrics" + suffix + ".json";
  if (o.resume && !fs::exists(state_path)) {
    throw Error(fmt::format("--resume: there is no training state {} to resume from", state_path));
  }
  if (o.horizon <= 0) throw Error(fmt::format("--horizon must be positive (got {})", o.horizon));

  const MappedDataset data(data_path, o.map);
  const data::Dataset& dataset = data.dataset();
  const models::TransitionView& view = data.view();
  const nlohmann::json provenance = data::provenance(dataset);

  models::WorldModel model(o.model);
  require_maps_for(model.state_input(), data);
  if (dataset.many_maps() && !model.state_input().map_general()) {
    throw Error(fmt::format("{} holds data over {} maps, and a model on the absolute state reads one map's "
                            "coordinates: pass --features egocentric to train models that read any map",
                            data_path, dataset.maps.size()));
  }
  Rng init_rng = Rng::stream(o.train.seed, 0);
  model.init(init_rng);
  model.fit_normalizers(view);
  models::WorldModelTrainConfig train = o.train;
  train.threads = threads;
  models::WorldModelTrainer trainer(model, view, train, best_path, state_path, provenance);
  models::TrainingHistory history;
  if (o.resume) {
    history = trainer.resume(state_path);
    if (!o.json) fmt::print("resuming after epoch {} (best {:.6f} at epoch {})\n", history.completed_epochs(),
                            history.best_validation_loss, history.best_epoch);
  }
  if (!o.json) {
    fmt::print("training the world model{} on {} features of {} ({} train / {} validation transitions{}) into {}\n",
               dropout_variant ? fmt::format(" (MC-dropout p = {})", o.model.dropout) : "",
               models::feature_kind_name(o.model.features.kind), data_path, view.train_count,
               view.validation_count(),
               dataset.many_maps() ? fmt::format(" over {} maps", dataset.maps.size()) : "", out);
  }
  ProgressBar bar("epoch", "samples");
  auto printer = epoch_printer("wm", o.train.epochs, o.json);
  history = models::run_training(
      trainer, history, {.max_epochs = o.train.epochs, .patience = o.train.patience},
      [&](const models::EpochRecord& e, const models::TrainingHistory& h) {
        bar.finish();
        printer(e, h);
      },
      bar.callback(), &interrupt_token());
  bar.finish();
  if (history.interrupted) {
    report_interrupt("world-model training", history, best_path, state_path,
                     fmt::format("slgp train-wm --data {} --out {}{}", data_path, out,
                                 dropout_variant ? fmt::format(" --dropout {}", o.model.dropout) : ""));
  }

  if (!dropout_variant && o.out.empty()) note_stale_calibration(o.run);
  models::WorldModel best = models::WorldModel::load_file(best_path);
  const models::WorldModelMetrics metrics = models::evaluate_world_model(best, view, o.horizon);
  json report = {{"data", provenance},
                 {"world_model",
                  {{"file", best_path},
                   {"config", nlohmann::json(o.model)},
                   {"training", models::to_json(o.train)},
                   {"history", history_summary(history)},
                   {"metrics", models::to_json(metrics)}}},
                 {"paper", {{"one_step_mse", paper::kOneStepMse}, {"best_validation_loss", paper::kBestValidationLoss}}}};
  if (!o.json) {
    fmt::print("world model: best validation loss {:.6f} at epoch {} (paper {:.5f}); one-step held-out MSE {:.6f}, "
               "RMSE {:.4f} (paper MSE {:.5f}); {}-step open-loop position error {:.3f}\n",
               history.best_validation_loss, history.best_epoch, paper::kBestValidationLoss, metrics.one_step_mse,
               metrics.one_step_rmse, paper::kOneStepMse, o.horizon,
               metrics.rollout_position_error.empty() ? 0.0 : metrics.rollout_position_error.back());
  }
  if (!dropout_variant) {
    models::ActionDecoderTrainConfig decoder = o.decoder;
    decoder.seed = o.train.seed;
    decoder.threads = train.threads;
    const models::ActionDecoderTrainingResult d = models::train_action_decoder(
        best, view, decoder, decoder_path, provenance, nullptr, &interrupt_token(), o.horizon);
    if (d.history.interrupted) {
      throw Cancelled(fmt::format("action-decoder training interrupted; the world model in {} is complete; "
                                  "re-run `slgp train-wm --resume` to train the decoder",
                                  best_path));
    }
    report["action_decoder"] = {{"file", decoder_path},
                                {"training", models::to_json(decoder)},
                                {"history", history_summary(d.history)},
                                {"metrics", models::to_json(d.metrics)}};
    if (!o.json) {
      fmt::print("action decoder: {} labelled transitions, held-out action RMSE {:.4f}; closed-loop position error "
                 "after {} steps {:.3f}\n",
                 d.metrics.labelled_train, d.metrics.action_rmse, o.horizon,
                 d.metrics.closed_loop_position_error.empty() ? 0.0 : d.metrics.closed_loop_position_error.back());
    }
  }
  write_json_file(metrics_path, report);
  if (o.json) {
    print_json(report);
  } else {
    fmt::print("wrote {}\n", metrics_path);
  }
}


void run_train_clf(const TrainClfOptions& o) {
  const int threads = resolve_threads(o.threads);  // checked before anything is read
  const std::string data_path = resolve_path(o.data, o.run, &RunFolder::dataset, "--data");
  const std::string wm_dir = resolve_path(o.wm, o.run, &RunFolder::world_model, "--wm");
  const std::string out = resolve_path(o.out, o.run, &RunFolder::classifier, "--out");
  const std::string best_path = out + "/safety_classifier.ckpt";
  const std::string state_path = out + "/safety_classifier_training.ckpt";
  if (o.resume && !fs::exists(state_path)) {
    throw Error(fmt::format("--resume: there is no training state {} to resume from", state_path));
  }
  models::ClassifierTrainConfig config = o.train;
  config.threads = threads;
  config.class_weighting = !o.no_class_weighting;
  const MappedDataset data(data_path, o.map);
  const data::Dataset& dataset = data.dataset();
  const models::TransitionView& view = data.view();
  const std::string wm_path = wm_dir + "/world_model.ckpt";
  models::WorldModel world_model = models::WorldModel::load_file(wm_path);
  require_maps_for(world_model.state_input(), data);
  // The world model encodes these data: both must come from one map.
  if (const auto problem = models::model_map_problem(nn::load_checkpoint(wm_path, models::kWorldModelKind), wm_path,
                                                     dataset.map.name, dataset.map.hash)) {
    throw Error(fmt::format("{}, and the dataset {} was collected on '{}': train the world model on this dataset "
                            "first (`slgp train-wm --data {}`)",
                            *problem, data_path, dataset.map.name, data_path));
  }
  if (!o.json) {
    fmt::print("training the safety classifier on {} re-encoded through {} into {}\n", data_path, wm_dir, out);
  }
  ProgressBar bar("epoch", "samples");
  auto printer = epoch_printer("clf", config.epochs, o.json);
  const models::ClassifierTrainingResult r = models::train_safety_classifier(
      world_model, view, config, best_path, state_path, o.resume, data::provenance(dataset),
      [&](const models::EpochRecord& e, const models::TrainingHistory& h) {
        bar.finish();
        printer(e, h);
      },
      bar.callback(), &interrupt_token());
  bar.finish();
  if (r.history.interrupted) {
    report_interrupt("classifier training", r.history, best_path, state_path,
                     fmt::format("slgp train-clf --data {} --wm {} --out {}", data_path, wm_dir, out));
  }
  const json report = {{"data", data::provenance(dataset)},
                       {"world_model", wm_dir + "/world_model.ckpt"},
                       {"classifier",
                        {{"file", best_path},
                         {"training", models::to_json(config)},
                         {"class_weights", {{"safe", r.weight_safe}, {"unsafe", r.weight_unsafe}}},
                         {"history", history_summary(r.history)},
                         {"validation", models::to_json(r.validation)}}}};
  write_json_file(out + "/metrics.json", report);
  if (o.out.empty()) note_stale_calibration(o.run);
  if (o.json) {
    print_json(report);
    return;
  }
  const auto& m = r.validation;
  fmt::print("classifier (validation, threshold 0.5): accuracy {:.4f}, AUC {:.4f}, false-safe rate {:.4f} "
             "(unsafe steps accepted), false-unsafe rate {:.4f}, P[unsafe | accepted] {:.4f}, ECE {:.4f}\n",
             m.accuracy, m.auc, m.false_safe_rate, m.false_unsafe_rate, m.accepted_unsafe_rate,
             m.expected_calibration_error);
  fmt::print("wrote {}/metrics.json\n", out);
}


void register_train_commands(CLI::App& app) {
  {
    auto o = std::make_shared<TrainWmOptions>();
    auto* cmd = app.add_subcommand("train-wm", "Train the latent action world model (VAE), then the action decoder");
    cmd->add_option("--data", o->data, "Dataset file (default: RUN/dataset.bin)");
    RunFlags::add_to(cmd, o->run, o->out, "wm");
    add_data_map_option(cmd, o->map);
    TrainFlags::add_to(cmd, o->train, "Seed of initialisation, shuffling and noise");
    cmd->add_option("--kl-weight", o->train.kl_weight, "Weight of the KL term")->capture_default_str()
        ->check(CLI::Range(0.0, 1000.0));
    cmd->add_option("--hidden", o->model.hidden, "Hidden units per layer")->capture_default_str()
        ->check(CLI::Range(1, 4096));
    cmd->add_option("--latent", o->model.latent, "Latent action dimension")->capture_default_str()
        ->check(CLI::Range(1, 64));
    cmd->add_option("--features", o->features,
                    "What the networks read of the state: absolute (x, y, vx, vy of one map, the paper's) or "
                    "egocentric (velocity, position in the cell, ray distances to walls: the same weights on any map)")
        ->capture_default_str()
        ->check(CLI::IsMember({"absolute", "egocentric"}));
    cmd->add_option("--rays", o->model.features.rays, "Egocentric features: ray directions")->capture_default_str()
        ->check(CLI::Range(1, 64));
    cmd->add_option("--max-range", o->model.features.max_range, "Egocentric features: ray distances cap (cells)")
        ->capture_default_str()->check(CLI::Range(0.01, 64.0));
    cmd->add_option("--dropout", o->model.dropout,
                    "Dropout after hidden layers: > 0 trains the MC-dropout variant (RCE) into world_model_dropout.ckpt")
        ->capture_default_str();
    cmd->add_option("--labelled-fraction", o->decoder.labelled_fraction,
                    "Share of transitions whose actions train the action decoder")
        ->capture_default_str();
    cmd->add_option("--decoder-epochs", o->decoder.epochs, "Maximum epochs of the action decoder")
        ->capture_default_str()->check(CLI::Range(1, 100000));
    cmd->add_option("--horizon", o->horizon, "Steps of the open-loop rollout error curve")->capture_default_str()
        ->check(CLI::Range(1, kMaxRolloutHorizon));
    add_gradient_threads_flag(cmd, o->threads);
    cmd->add_flag("--resume", o->resume, "Continue from the saved training state");
    cmd->add_flag("--json", o->json, "Print the metrics as JSON (no per-epoch lines)");
    cmd->callback([o] {
      o->model.features.kind = models::parse_feature_kind(o->features);
      run_train_wm(*o);
    });
  }
  {
    auto o = std::make_shared<TrainClfOptions>();
    auto* cmd = app.add_subcommand("train-clf", "Train the latent safety classifier c(s, z)");
    cmd->add_option("--data", o->data, "Dataset file (default: RUN/dataset.bin)");
    cmd->add_option("--wm", o->wm, "World-model folder (default: RUN/wm)");
    RunFlags::add_to(cmd, o->run, o->out, "clf");
    add_data_map_option(cmd, o->map);
    TrainFlags::add_to(cmd, o->train, "Seed of initialisation and shuffling");
    cmd->add_option("--hidden", o->train.hidden, "Hidden units per layer")->capture_default_str()
        ->check(CLI::Range(1, 4096));
    add_gradient_threads_flag(cmd, o->threads);
    cmd->add_flag("--no-class-weighting", o->no_class_weighting, "Do not weight the classes");
    cmd->add_flag("--resume", o->resume, "Continue from the saved training state");
    cmd->add_flag("--json", o->json, "Print the metrics as JSON");
    cmd->callback([o] { run_train_clf(*o); });
  }
}

}  // namespace slgp::app
