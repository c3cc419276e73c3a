// `slgp prepare --map FILE --out DIR` (issue 30): a map's own models in one
// command — random-policy data, the world model and action decoder, the
// safety classifier, the language aligner and τ certified for our objective —
// as the reproduction pipeline's first phases (app/reproduce/pipeline.h), so
// it resumes from what exists, prints each phase with an ETA, and writes the
// run-folder layout into DIR/seed-S with a MANIFEST.json naming the map
// (the layout of a bundled map's models, render/assets.h).
#include <filesystem>
#include <memory>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli_common.h"
#include "commands.h"
#include "map_option.h"
#include "reproduce/pipeline.h"
#include "reproduce/seed_folder.h"
#include "slgp/engine/error.h"
#include "slgp/engine/models/model_map.h"

namespace slgp::app {
namespace {

namespace fs = std::filesystem;
namespace rp = reproduce;

struct PrepareOptions {
  std::string map, out;
  uint64_t seed = 0;
  int threads = 0;
  long long calibration_samples = 20'000;
  bool quick = false;
};

// The full profile's data and training, τ from `calibration_samples` planner steps (our objective only).
rp::Profile prepare_profile(const PrepareOptions& o) {
  rp::Profile p = o.quick ? rp::quick_profile() : rp::full_profile();
  p.name = o.quick ? "quick" : "prepare";
  if (!o.quick) p.calibration_samples = o.calibration_samples;
  return p;
}

void run_prepare(const PrepareOptions& o) {
  if (o.calibration_samples < 1000 || o.calibration_samples > 10'000'000)
    throw Error(fmt::format("--calibration-samples must be 1000 to 10000000 (got {})", o.calibration_samples));
  const maze::Maze maze = load_map(o.map);
  rp::PipelineOptions options;
  options.out = o.out;
  options.seeds = {o.seed};
  options.profile = prepare_profile(o);
  options.phases = {"collect", "wm", "clf", "lang", "calibrate"};
  options.threads = o.threads;
  options.map = o.map;
  fmt::print("preparing models of the map '{}' ({} walls, {} routes) in {}: {}\n", maze.name(), maze.wall_count(),
             maze.route_count(), rp::seed_folder(o.out, o.seed), fmt::join(options.phases, ", "));
  std::fflush(stdout);
  const rp::SeedRunSummary summary = rp::run_seed(options, o.seed, 0, 1);
  const std::string dir = rp::seed_folder(o.out, o.seed);
  write_json_file(dir + "/MANIFEST.json",
                  {{"format", "SLGP bundled models v1: the run-folder layout of SPEC §8 (wm/, clf/, lang/, calib/)"},
                   {"trained_by", fmt::format("slgp prepare --map {} --out {} --seed {}{}", o.map, o.out, o.seed,
                                              o.quick ? " --quick" : "")},
                   {"profile", options.profile.name},
                   {"map", models::map_entry(maze)}});
  fmt::print("models of '{}' ready in {} ({} phases run, {} already done, {}); use them with --run {}\n",
             maze.name(), dir, summary.phases_run, summary.phases_skipped, format_duration(summary.seconds), dir);
}

}  // namespace

void register_prepare_command(CLI::App& app) {
  auto o = std::make_shared<PrepareOptions>();
  auto* cmd = app.add_subcommand(
      "prepare", "A map's own models in one command: collect, train-wm, train-clf, train-lang, calibrate (resumable)");
  add_map_option(cmd, o->map);
  cmd->get_option("--map")->required();
  cmd->add_option("--out", o->out, "Folder of the run (the models go into DIR/seed-S)")->required();
  cmd->add_option("--seed", o->seed, "Seed of the data, the trainings and the calibration")->capture_default_str();
  cmd->add_option("--threads", o->threads, "Worker threads (0: all cores)")->capture_default_str();
  cmd->add_option("--calibration-samples", o->calibration_samples, "Planner steps the calibration of tau collects")
      ->capture_default_str();
  cmd->add_flag("--quick", o->quick, "The reproduction's quick sizes (a check that every phase runs, not models to use)");
  cmd->callback([o] { run_prepare(*o); });
}

}  // namespace slgp::app
