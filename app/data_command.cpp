// `slgp data info`: what a dataset file holds.
#include <memory>

#include <fmt/format.h>

#include "cli_common.h"
#include "commands.h"
#include "map_option.h"
#include "run_folder.h"
#include "slgp/data/dataset.h"
#include "slgp/data/dataset_info.h"

namespace slgp::app {
namespace {

struct InfoOptions {
  std::string file, run, map;
  bool json = false;
};

void run_info(const InfoOptions& o) {
  const std::string path = resolve_path(o.file, o.run, &RunFolder::dataset, "FILE");
  const data::Dataset dataset = data::load_dataset(path);
  const maze::Maze maze = load_map(o.map);
  require_same_map(dataset.map, maze, path, !o.map.empty());
  const data::DatasetInfo info = data::summarize(dataset, maze);
  if (o.json) {
    nlohmann::ordered_json j = to_json(info, dataset.config);
    j["file"] = path;
    j["map"] = {{"name", dataset.map.name}, {"hash", fmt::format("xxh3:{:016x}", dataset.map.hash)}};
    print_json(j);
    return;
  }
  const auto& c = dataset.config;
  fmt::print("{}\n", path);
  fmt::print("  map          {}\n", data::describe(dataset.map));
  fmt::print("  transitions  {} ({} train, {} validation), {} episodes of up to {} steps\n", info.count,
             info.train_count, info.validation_count, info.episode_count, c.episode_length);
  fmt::print("  collection   seed {}, action correlation {}, action scale {}\n", c.seed, c.action_correlation,
             c.action_scale);
  fmt::print("  labels       unsafe {:.2f}%, collision steps {:.2f}%, next state wall-adjacent {:.2f}%\n",
             100 * info.unsafe_fraction, 100 * info.collision_fraction, 100 * info.wall_adjacent_fraction);
  fmt::print("  speed        mean {:.3f}, max {:.3f} cells/s\n", info.mean_speed, info.max_speed);
  fmt::print("  {:<26} {:>12} {:>8} {:>14}\n", "region", "transitions", "share", "cells visited");
  for (const auto& r : info.regions) {
    fmt::print("  {:<26} {:>12} {:>7.2f}% {:>8}/{:<5}\n", r.name, r.transitions,
               info.count ? 100.0 * r.transitions / info.count : 0.0, r.cells_visited, r.cells_total);
  }
  fmt::print("  {:<6} {:<6} {:>6} {:>12} {:>10} {:>10}\n", "wall", "door", "x", "transitions", "up", "down");
  for (const auto& d : info.doors) {
    fmt::print("  {:<6} {:<6} {:>6.1f} {:>12} {:>10} {:>10}\n", d.wall, d.color, d.x_center, d.transitions,
               d.crossings_up, d.crossings_down);
  }
}

}  // namespace

void register_data_command(CLI::App& app) {
  auto* data_cmd = app.add_subcommand("data", "Inspect dataset files");
  data_cmd->require_subcommand(1);
  auto o = std::make_shared<InfoOptions>();
  auto* info = data_cmd->add_subcommand("info", "Counts, label fractions and coverage of each room and door");
  info->add_option("FILE", o->file, "Dataset file (default: RUN/dataset.bin)");
  info->add_option("--run", o->run, "Run folder");
  add_map_option(info, o->map);
  info->add_flag("--json", o->json, "Machine-readable output");
  info->callback([o] { run_info(*o); });
}

}  // namespace slgp::app
