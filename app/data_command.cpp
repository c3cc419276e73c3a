// `slgp data info`: what a dataset file holds.
#include <memory>
#include <vector>

#include <fmt/format.h>

#include "cli_common.h"
#include "commands.h"
#include "map_option.h"
#include "run_folder.h"
#include "slgp/data/dataset.h"
#include "slgp/data/dataset_info.h"
#include "slgp/engine/error.h"

namespace slgp::app {
namespace {

struct InfoOptions {
  std::string file, run, map;
  bool json = false;
};

// Data over many maps: the totals and each map's share (per-room coverage is a per-map question:
// `slgp collect --map` one of them).
void print_many_maps(const data::Dataset& d, const std::string& path, const InfoOptions& o) {
  if (!o.map.empty()) throw Error(fmt::format("{} holds data over {} maps, each recorded in it: drop --map", path, d.maps.size()));
  std::vector<int64_t> unsafe(d.maps.size(), 0);
  int64_t at = 0;
  for (const bool validation : {false, true}) {
    for (size_t k = 0; k < d.maps.size(); ++k) {
      const int64_t n = validation ? d.maps[k].validation : d.maps[k].train;
      for (int64_t t = at; t < at + n; ++t) unsafe[k] += d.safe[static_cast<size_t>(t)] == 0;
      at += n;
    }
  }
  int64_t total_unsafe = 0;
  for (const int64_t u : unsafe) total_unsafe += u;
  const auto share = [](int64_t part, int64_t whole) { return whole > 0 ? static_cast<double>(part) / whole : 0.0; };
  if (o.json) {
    nlohmann::ordered_json maps = nlohmann::ordered_json::array();
    for (size_t k = 0; k < d.maps.size(); ++k) {
      const auto& m = d.maps[k];
      maps.push_back({{"name", m.id.name},
                      {"hash", fmt::format("xxh3:{:016x}", m.id.hash)},
                      {"train", m.train},
                      {"validation", m.validation},
                      {"unsafe_fraction", share(unsafe[k], m.train + m.validation)}});
    }
    print_json({{"file", path},
                {"transitions", d.size()},
                {"train", d.train_count},
                {"validation", d.validation_count()},
                {"episodes", d.episode_count},
                {"unsafe_fraction", share(total_unsafe, d.size())},
                {"map_set", {{"name", d.map.name}, {"hash", fmt::format("xxh3:{:016x}", d.map.hash)}}},
                {"maps", maps}});
    return;
  }
  fmt::print("{}\n", path);
  fmt::print("  maps         {} ({})\n", d.maps.size(), data::describe(d.map));
  fmt::print("  transitions  {} ({} train, {} validation), {} episodes of up to {} steps\n", d.size(), d.train_count,
             d.validation_count(), d.episode_count, d.config.episode_length);
  fmt::print("  collection   seed {}, action correlation {}, action scale {}\n", d.config.seed,
             d.config.action_correlation, d.config.action_scale);
  fmt::print("  labels       unsafe {:.2f}%\n", 100 * share(total_unsafe, d.size()));
  fmt::print("  {:<24} {:>10} {:>10} {:>8}\n", "map", "train", "validation", "unsafe");
  for (size_t k = 0; k < d.maps.size(); ++k) {
    const auto& m = d.maps[k];
    fmt::print("  {:<24} {:>10} {:>10} {:>7.2f}%\n", m.id.name, m.train, m.validation,
               100 * share(unsafe[k], m.train + m.validation));
  }
}

void run_info(const InfoOptions& o) {
  const std::string path = resolve_path(o.file, o.run, &RunFolder::dataset, "FILE");
  const data::Dataset dataset = data::load_dataset(path);
  if (dataset.many_maps()) {
    print_many_maps(dataset, path, o);
    return;
  }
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
