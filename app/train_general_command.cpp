// `slgp train-general --out DIR` (issue 31): the map-general models in one
// command — generated maps (training, calibration and held-out sets, each
// from its own generator seed), random-policy data over the training maps,
// the world model and action decoder on egocentric features, the safety
// classifier, and τ certified over the calibration maps and checked on the
// held-out ones. Each phase ends by writing DIR/phases/PHASE.json, so a re-run
// skips what is done (trainings also resume inside a phase); `--emit-jobs`
// writes the phases as job files for a scheduler. DIR is the layout of the
// bundled general models (assets/models/general: wm/, clf/, calib/,
// MANIFEST.json).
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli_common.h"
#include "command_runs.h"
#include "commands.h"
#include "map_option.h"
#include "reproduce/json_files.h"
#include "slgp/data/collect.h"
#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"
#include "slgp/engine/maze_generator.h"

namespace slgp::app {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

const std::vector<std::string> kPhases = {"maps", "collect", "wm", "clf", "calibrate"};

struct GeneralOptions {
  std::string out;
  uint64_t seed = 0;            // data, trainings, calibration
  uint64_t map_seed = 101;      // training maps; calibration maps map_seed + 101, held-out map_seed + 202
  int train_maps = 48, calibration_maps = 48, held_out_maps = 16;
  long long transitions = 1'000'000;
  long long calibration_samples = 40'000;
  models::FeatureConfig features{models::FeatureKind::kEgocentric, 8, 4.0f};
  int threads = 0;
  std::string only;  // comma-separated phases
  bool quick = false, emit_jobs = false;
};

// The quick sizes: a check that every phase runs, in seconds, not models to use.
void apply_quick(GeneralOptions& o) {
  o.train_maps = 3;
  o.calibration_maps = 2;
  o.held_out_maps = 2;
  o.transitions = 30'000;
  o.calibration_samples = 1500;
}

struct Folders {
  std::string root;
  std::string maps(const std::string& set) const { return root + "/maps/" + set; }
  std::string dataset() const { return root + "/dataset.bin"; }
  std::string wm() const { return root + "/wm"; }
  std::string clf() const { return root + "/clf"; }
  std::string calib() const { return root + "/calib"; }
  std::string marker(const std::string& phase) const { return root + "/phases/" + phase + ".json"; }
};

// The command line that repeats this run: for the job files (this program, the absolute folder) and
// the manifest (`slgp`, the folder as given).
std::string command_line(const GeneralOptions& o, const std::string& program, const std::string& out) {
  return fmt::format("{} train-general --out {} --seed {} --map-seed {} --train-maps {} --calibration-maps {} "
                     "--held-out-maps {} --transitions {} --calibration-samples {}{}{}",
                     program, out, o.seed, o.map_seed, o.train_maps,
                     o.calibration_maps, o.held_out_maps, o.transitions, o.calibration_samples,
                     o.threads > 0 ? fmt::format(" --threads {}", o.threads) : "", o.quick ? " --quick" : "");
}

// What the phases' results depend on: a marker made with other settings is refused.
json settings_json(const GeneralOptions& o) {
  return {{"seed", o.seed},
          {"map_seed", o.map_seed},
          {"train_maps", o.train_maps},
          {"calibration_maps", o.calibration_maps},
          {"held_out_maps", o.held_out_maps},
          {"transitions", o.transitions},
          {"calibration_samples", o.calibration_samples},
          {"features", models::to_json(o.features)},
          {"quick", o.quick}};
}

void write_maps(const std::string& folder, uint64_t seed, int count) {
  fs::create_directories(folder);
  for (int index = 0; index < count; ++index) {
    if (interrupt_token().cancelled()) throw Cancelled(fmt::format("interrupted while writing the maps of {}", folder));
    const maze::GeneratedMap map = maze::generate_map({}, seed, index);
    AtomicFileWriter writer((fs::path(folder) / (map.name + ".map")).string());
    writer.write_bytes(map.text.data(), map.text.size());
    writer.commit();
  }
}

// The sizes the quick run plans with (the calibration's planner).
std::vector<std::string> planner_settings(const GeneralOptions& o) {
  if (!o.quick) return {};
  return {"samples=64", "horizon=10"};
}

void run_phase(const GeneralOptions& o, const Folders& f, const std::string& phase, int threads) {
  if (phase == "maps") {
    write_maps(f.maps("train"), o.map_seed, o.train_maps);
    write_maps(f.maps("calibration"), o.map_seed + 101, o.calibration_maps);
    write_maps(f.maps("held-out"), o.map_seed + 202, o.held_out_maps);
  } else if (phase == "collect") {
    const std::vector<maze::Maze> maps = load_map_folder(f.maps("train"));
    data::CollectConfig config;
    config.transitions = o.transitions;
    config.seed = o.seed;
    config.threads = threads;
    ProgressBar bar("collect", "transitions");
    const data::Dataset dataset = data::collect_many(maps, config, bar.callback(), &interrupt_token());
    bar.finish();
    data::save_dataset(f.dataset(), dataset);
  } else if (phase == "wm") {
    TrainWmOptions t;
    t.data = f.dataset();
    t.out = f.wm();
    t.model.features = o.features;
    t.train.seed = o.seed;
    t.threads = threads;
    t.resume = fs::exists(f.wm() + "/world_model_training.ckpt");
    if (o.quick) {
      t.train.epochs = 3;
      t.decoder.epochs = 3;
    }
    run_train_wm(t);
  } else if (phase == "clf") {
    TrainClfOptions t;
    t.data = f.dataset();
    t.wm = f.wm();
    t.out = f.clf();
    t.train.seed = o.seed;
    t.threads = threads;
    t.resume = fs::exists(f.clf() + "/safety_classifier_training.ckpt");
    if (o.quick) t.train.epochs = 3;
    run_train_clf(t);
  } else if (phase == "calibrate") {
    CalibrateOptions c;
    c.models.wm = f.wm();
    c.models.clf = f.clf();
    c.data = f.dataset();
    c.out = f.calib();
    c.maps = f.maps("calibration");
    c.held_out_maps = f.maps("held-out");
    c.collection.samples = o.calibration_samples;
    c.collection.seed = o.seed;
    c.collection.threads = threads;
    c.settings = planner_settings(o);
    if (o.quick) c.config.target_fsr = 0.3;  // tiny models certify no 0.5% τ; the quick run checks the path
    run_calibrate(c);
  }
}

void write_manifest(const GeneralOptions& o, const Folders& f) {
  write_json_file(f.root + "/MANIFEST.json",
                  {{"format", "SLGP general models v1: wm/, clf/, calib/ of models that read any map (issue 31)"},
                   {"trained_by", command_line(o, "slgp", o.out)},
                   {"features", models::to_json(o.features)},
                   {"maps",
                    {{"train", {{"generator_seed", o.map_seed}, {"count", o.train_maps}}},
                     {"calibration", {{"generator_seed", o.map_seed + 101}, {"count", o.calibration_maps}}},
                     {"held_out", {{"generator_seed", o.map_seed + 202}, {"count", o.held_out_maps}}}}},
                   {"transitions", o.transitions},
                   {"calibration_samples", o.calibration_samples},
                   {"quick", o.quick}});
}

void emit_jobs(const GeneralOptions& o, const Folders& f) {
  const std::string base = command_line(o, shell_quoted(this_program()), shell_quoted(fs::absolute(o.out).string()));
  std::vector<std::string> files;
  for (size_t k = 0; k < kPhases.size(); ++k) {
    const std::string path = fmt::format("{}/jobs/stage{}_{}.txt", f.root, k + 1, kPhases[k]);
    reproduce::write_text_file(path, fmt::format("{} --only {}\n", base, kPhases[k]));
    files.push_back(path);
  }
  reproduce::write_text_file(f.root + "/jobs/README.md",
                  fmt::format("# Jobs of `slgp train-general --out {}`\n\n"
                              "Each stage is one job that needs the stages before it; run them in order, e.g.\n\n"
                              "    for s in stage*_*.txt; do sh $s || break; done\n\n"
                              "or submit each with `sbatch --wait --wrap \"sh stageN_PHASE.txt\"`. A re-run job skips "
                              "what is done (phases/PHASE.json) and trainings resume from their state.\n",
                              f.root));
  fmt::print("wrote {} job files into {}/jobs: {}\n", files.size(), f.root, fmt::join(kPhases, " → "));
}

void run_train_general(GeneralOptions o) {
  if (o.quick) apply_quick(o);
  for (const int count : {o.train_maps, o.calibration_maps, o.held_out_maps}) {
    if (count < 1 || count > 10000) throw Error(fmt::format("map counts must be 1 to 10000 (got {})", count));
  }
  if (o.calibration_samples < 1000 || o.calibration_samples > 10'000'000) {
    throw Error(fmt::format("--calibration-samples must be 1000 to 10000000 (got {})", o.calibration_samples));
  }
  models::check_feature_config(o.features);
  const Folders f{o.out};
  std::vector<std::string> phases = kPhases;
  if (!o.only.empty()) {
    phases = split_list(o.only, "--only");
    for (const std::string& p : phases) {
      if (std::find(kPhases.begin(), kPhases.end(), p) == kPhases.end()) {
        throw Error(fmt::format("--only: unknown phase '{}' (phases: {})", p, fmt::join(kPhases, ", ")));
      }
    }
  }
  fs::create_directories(f.root + "/phases");
  if (o.emit_jobs) {
    emit_jobs(o, f);
    return;
  }
  const int threads = resolve_threads(o.threads);
  const auto start = std::chrono::steady_clock::now();
  int run = 0, skipped = 0;
  for (size_t k = 0; k < phases.size(); ++k) {
    const std::string& phase = phases[k];
    const std::string tag = fmt::format("[{}/{}] {}", k + 1, phases.size(), phase);
    if (fs::exists(f.marker(phase))) {
      const json marker = reproduce::read_json_file(f.marker(phase));
      if (marker.value("settings", json()) != settings_json(o)) {
        throw Error(fmt::format("{} was made with other settings ({}) than these ({}): use another --out, or remove {} "
                                "to start afresh",
                                f.marker(phase), marker.value("settings", json()).dump(), settings_json(o).dump(),
                                f.root));
      }
      fmt::print("{} skipped: already done ({})\n", tag, f.marker(phase));
      ++skipped;
      continue;
    }
    fmt::print("{} ...\n", tag);
    std::fflush(stdout);
    const auto phase_start = std::chrono::steady_clock::now();
    run_phase(o, f, phase, threads);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - phase_start).count();
    write_json_file(f.marker(phase), {{"phase", phase}, {"seconds", seconds}, {"settings", settings_json(o)}});
    fmt::print("{} done in {}\n", tag, format_duration(seconds));
    ++run;
  }
  write_manifest(o, f);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print("general models in {} ({} phases run, {} already done, {}); plan with them on any map: --wm {} --clf "
             "{} --calib {}\n",
             f.root, run, skipped, format_duration(seconds), f.wm(), f.clf(), f.calib());
}

}  // namespace

void register_train_general_command(CLI::App& app) {
  auto o = std::make_shared<GeneralOptions>();
  auto* cmd = app.add_subcommand(
      "train-general",
      "Map-general models in one command: generated maps, data over them, egocentric world model, classifier, tau "
      "certified across maps and checked on held-out ones (resumable)");
  cmd->add_option("--out", o->out, "Folder of the models (the layout of assets/models/general)")->required();
  cmd->add_option("--seed", o->seed, "Seed of the data, the trainings and the calibration")->capture_default_str();
  cmd->add_option("--map-seed", o->map_seed,
                  "Generator seed of the training maps (calibration maps: +101, held-out maps: +202)")
      ->capture_default_str();
  cmd->add_option("--train-maps", o->train_maps, "Generated maps the data are collected on")->capture_default_str();
  cmd->add_option("--calibration-maps", o->calibration_maps, "Generated maps tau is certified over")
      ->capture_default_str();
  cmd->add_option("--held-out-maps", o->held_out_maps, "Generated maps tau is checked on")->capture_default_str();
  cmd->add_option("--transitions", o->transitions, "Random-policy transitions over the training maps")
      ->capture_default_str()->check(CLI::Range(1000LL, 100'000'000LL));
  cmd->add_option("--calibration-samples", o->calibration_samples,
                  "Planner steps of the calibration and of the held-out check")
      ->capture_default_str();
  cmd->add_option("--rays", o->features.rays, "Ray directions of the egocentric features")->capture_default_str()
      ->check(CLI::Range(1, 64));
  cmd->add_option("--max-range", o->features.max_range, "Ray distances cap (cells)")->capture_default_str()
      ->check(CLI::Range(0.01, 64.0));
  cmd->add_option("--threads", o->threads, "Worker threads (0: all cores)")->capture_default_str();
  cmd->add_option("--only", o->only, fmt::format("Comma-separated phases to run ({})", fmt::join(kPhases, ", ")));
  cmd->add_flag("--emit-jobs", o->emit_jobs, "Write one job file per phase into DIR/jobs instead of running");
  cmd->add_flag("--quick", o->quick, "Tiny sizes: a check that every phase runs (seconds), not models to use");
  cmd->callback([o] { run_train_general(*o); });
}

}  // namespace slgp::app
