// `slgp collect`: random-policy transitions into a dataset file.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <vector>

#include <fmt/format.h>

#include "cli_common.h"
#include "commands.h"
#include "resource_budget.h"
#include "map_option.h"
#include "run_folder.h"
#include "slgp/data/collect.h"
#include "slgp/data/dataset_info.h"
#include "slgp/engine/error.h"

namespace slgp::app {
namespace {

struct CollectOptions {
  data::CollectConfig config;
  std::string out, run, map, maps;
  bool json = false;
};

void run_collect_many(const CollectOptions& o) {
  const std::string out = resolve_path(o.out, o.run, &RunFolder::dataset, "--out");
  check_memory(fmt::format("--transitions {}", o.config.transitions), 100.0 * static_cast<double>(o.config.transitions));
  const std::vector<maze::Maze> maps = load_map_folder(o.maps);
  const auto start = std::chrono::steady_clock::now();
  ProgressBar bar("collect", "transitions");
  const data::Dataset dataset = data::collect_many(maps, o.config, bar.callback(), &interrupt_token());
  bar.finish();
  data::save_dataset(out, dataset);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  int64_t unsafe = 0;
  for (const uint8_t safe : dataset.safe) unsafe += safe == 0;
  const double unsafe_share = static_cast<double>(unsafe) / static_cast<double>(dataset.size());
  if (o.json) {
    nlohmann::ordered_json maps_json = nlohmann::ordered_json::array();
    for (const data::DatasetMap& m : dataset.maps) {
      maps_json.push_back({{"name", m.id.name},
                           {"hash", fmt::format("xxh3:{:016x}", m.id.hash)},
                           {"train", m.train},
                           {"validation", m.validation}});
    }
    print_json({{"file", out},
                {"transitions", dataset.size()},
                {"train", dataset.train_count},
                {"validation", dataset.validation_count()},
                {"episodes", dataset.episode_count},
                {"unsafe_fraction", unsafe_share},
                {"map_set", {{"name", dataset.map.name}, {"hash", fmt::format("xxh3:{:016x}", dataset.map.hash)}}},
                {"maps", maps_json},
                {"seconds", seconds}});
    return;
  }
  fmt::print("collected {} transitions ({} episodes; {} train, {} validation) over {} maps of {} in {:.2f} s, wrote "
             "{}\n",
             dataset.size(), dataset.episode_count, dataset.train_count, dataset.validation_count(), maps.size(),
             o.maps, seconds, out);
  fmt::print("unsafe {:.2f}%; the dataset records every map's text ({})\n", 100 * unsafe_share,
             data::describe(dataset.map));
}

void run_collect(const CollectOptions& o) {
  if (!o.maps.empty()) {
    if (!o.map.empty()) throw Error("--map and --maps exclude each other: one map, or a folder of maps");
    run_collect_many(o);
    return;
  }
  const std::string out = resolve_path(o.out, o.run, &RunFolder::dataset, "--out");
  // The transitions in memory, then the file buffer (state, action, next state, labels, episode: 50 bytes each).
  check_memory(fmt::format("--transitions {}", o.config.transitions), 50.0 * static_cast<double>(o.config.transitions));
  const auto start = std::chrono::steady_clock::now();
  ProgressBar bar("collect", "transitions");
  const maze::Maze maze = load_map(o.map);
  const data::Dataset dataset = data::collect(maze, o.config, bar.callback(), &interrupt_token());
  bar.finish();
  const auto collected = std::chrono::steady_clock::now();
  data::save_dataset(out, dataset);
  const auto written = std::chrono::steady_clock::now();
  const double collect_s = std::chrono::duration<double>(collected - start).count();
  const double write_s = std::chrono::duration<double>(written - collected).count();
  const data::DatasetInfo info = data::summarize(dataset, maze);
  if (o.json) {
    nlohmann::ordered_json j = to_json(info, dataset.config);
    j["file"] = out;
    j["map"] = {{"name", dataset.map.name}, {"hash", fmt::format("xxh3:{:016x}", dataset.map.hash)}};
    j["collect_seconds"] = collect_s;
    j["write_seconds"] = write_s;
    print_json(j);
    return;
  }
  fmt::print("collected {} transitions ({} episodes; {} train, {} validation) on the map {} in {:.2f} s, wrote {} in "
             "{:.2f} s\n",
             info.count, info.episode_count, info.train_count, info.validation_count, data::describe(dataset.map),
             collect_s, out, write_s);
  fmt::print("unsafe {:.2f}%, collision steps {:.2f}%\n", 100 * info.unsafe_fraction, 100 * info.collision_fraction);
}

}  // namespace

void register_collect_command(CLI::App& app) {
  auto o = std::make_shared<CollectOptions>();
  auto* cmd = app.add_subcommand("collect", "Collect random-policy transitions into a dataset file");
  auto& c = o->config;
  cmd->add_option("--transitions", c.transitions, "Number of transitions")->capture_default_str()
      ->check(at_least(1));
  cmd->add_option("--seed", c.seed, "Random seed")->capture_default_str();
  cmd->add_option("--out", o->out, "Output file (default: RUN/dataset.bin)");
  cmd->add_option("--run", o->run, "Run folder (writes RUN/dataset.bin)");
  cmd->add_option("--episode-length", c.episode_length, "Steps between resets")->capture_default_str();
  cmd->add_option("--action-correlation", c.action_correlation, "AR(1) coefficient of the random actions, in [0, 1)")
      ->capture_default_str();
  cmd->add_option("--action-scale", c.action_scale, "Stationary std of the random actions before clipping")
      ->capture_default_str();
  cmd->add_option("--validation-fraction", c.validation_fraction, "Share of episodes held out for validation")
      ->capture_default_str();
  cmd->add_option("--threads", c.threads, "Worker threads (the data do not depend on it)")->capture_default_str();
  add_map_option(cmd, o->map);
  cmd->add_option("--maps", o->maps,
                  "Folder of map files (`slgp maps generate --out DIR`): data over all of them, for models that "
                  "read any map (`slgp train-wm --features egocentric`)");
  cmd->add_flag("--json", o->json, "Machine-readable summary");
  add_max_memory_option(cmd);
  cmd->callback([o] { run_collect(*o); });
}

}  // namespace slgp::app
