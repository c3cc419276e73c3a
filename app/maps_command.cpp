// `slgp maps generate`: random valid map files (issue 30; engine
// maze_generator.h) and a histogram of what they hold — walls, doors, door
// widths, sizes, pillars, routes with a fully safe corridor.
#include <filesystem>
#include <map>
#include <string>

#include <fmt/format.h>

#include "cli_common.h"
#include "commands.h"
#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"
#include "slgp/engine/maze_corridors.h"
#include "slgp/engine/maze_generator.h"
#include "slgp/engine/progress.h"

namespace slgp::app {
namespace {

using json = nlohmann::ordered_json;

struct GenerateOptions {
  uint64_t seed = 0;
  int count = 1;
  std::string out, walls = "1-4", doors = "2-4", door_widths = "2-4", sizes = "13-31";
  float pillars = 1.0f;
  bool json = false;
};

// "LO-HI" or "N" as two whole numbers.
std::pair<int, int> parse_range(const std::string& text, const std::string& option) {
  const auto dash = text.find('-');
  const std::string lo = text.substr(0, dash), hi = dash == std::string::npos ? lo : text.substr(dash + 1);
  const auto whole = [&](const std::string& s) {
    if (s.empty() || s.size() > 4 || s.find_first_not_of("0123456789") != std::string::npos)
      throw Error(fmt::format("{} must be a range LO-HI of whole numbers, or one number (got '{}')", option, text));
    return std::stoi(s);
  };
  return {whole(lo), whole(hi)};
}

maze::GeneratorConfig generator_config(const GenerateOptions& o) {
  maze::GeneratorConfig c;
  std::tie(c.min_walls, c.max_walls) = parse_range(o.walls, "--walls");
  std::tie(c.min_doors, c.max_doors) = parse_range(o.doors, "--doors");
  std::tie(c.min_door_width, c.max_door_width) = parse_range(o.door_widths, "--door-widths");
  std::tie(c.min_size, c.max_size) = parse_range(o.sizes, "--sizes");
  c.pillar_density = o.pillars;
  if (const auto problem = maze::generator_config_problem(c)) throw Error(*problem);
  return c;
}

// Counts of one quantity over the maps, smallest value first.
struct Histogram {
  std::map<int, int> counts;
  void add(int value) { ++counts[value]; }
  json to_json() const {
    json j = json::object();
    for (const auto& [value, n] : counts) j[std::to_string(value)] = n;
    return j;
  }
  std::string text(int total) const {
    std::string out;
    for (const auto& [value, n] : counts) out += fmt::format("{}{}: {} ({:.0f}%)", out.empty() ? "" : ", ", value, n, 100.0 * n / total);
    return out;
  }
};

void run_generate(const GenerateOptions& o) {
  const maze::GeneratorConfig config = generator_config(o);
  if (o.count < 1 || o.count > 100000) throw Error(fmt::format("--count must be 1 to 100000 (got {})", o.count));
  std::error_code error;
  std::filesystem::create_directories(o.out, error);
  if (error) throw Error(fmt::format("cannot create {}: {}", o.out, error.message()));
  Histogram walls, doors, widths, map_widths, map_heights, pillars, routes, safe_share;
  int without_unsafe_route = 0, without_safe_route = 0;
  CancelToken& cancel = interrupt_token();
  ProgressBar bar("maps", "maps");
  json files = json::array();
  for (int index = 0; index < o.count; ++index) {
    if (cancel.cancelled())
      throw Cancelled(fmt::format("interrupted: {} of {} maps written to {} (map I of a seed is always the same)", index,
                                  o.count, o.out));
    const maze::GeneratedMap map = maze::generate_map(config, o.seed, index);
    const std::string path = (std::filesystem::path(o.out) / (map.name + ".map")).string();
    AtomicFileWriter writer(path);
    writer.write_bytes(map.text.data(), map.text.size());
    writer.commit();
    const maze::Maze& m = map.maze;
    walls.add(m.wall_count());
    for (const maze::Wall& w : m.walls()) {
      doors.add(static_cast<int>(w.doors.size()));
      for (const maze::Door& d : w.doors) widths.add(d.width);
    }
    map_widths.add(m.width() / 5 * 5);
    map_heights.add(m.height() / 5 * 5);
    int pillar_cells = 0;
    for (int j = 0; j < m.height(); ++j) {
      bool wall_row = false;
      for (const maze::Wall& w : m.walls()) wall_row = wall_row || w.row == j;
      for (int i = 1; i + 1 < m.width() && j > 0 && j + 1 < m.height() && !wall_row; ++i) pillar_cells += m.is_wall_cell(i, j);
    }
    pillars.add(pillar_cells);
    routes.add(m.route_count());
    const maze::CorridorReport corridors = maze::corridor_report(m);
    safe_share.add(100 * corridors.safe_routes / m.route_count() / 10 * 10);
    if (corridors.safe_routes == m.route_count()) ++without_unsafe_route;
    if (corridors.safe_routes == 0) ++without_safe_route;
    files.push_back({{"file", path}, {"name", m.name()}, {"walls", m.wall_count()}, {"routes", m.route_count()},
                     {"width", m.width()}, {"height", m.height()}, {"pillar_cells", pillar_cells},
                     {"safe_routes", corridors.safe_routes}, {"draws", map.attempts}});
    bar.update(index + 1, o.count);
  }
  bar.finish();
  if (o.json) {
    print_json({{"seed", o.seed}, {"count", o.count}, {"out", o.out},
                {"histograms", {{"walls", walls.to_json()}, {"doors_per_wall", doors.to_json()},
                                {"door_widths", widths.to_json()}, {"width_from", map_widths.to_json()},
                                {"height_from", map_heights.to_json()}, {"pillar_cells", pillars.to_json()},
                                {"routes", routes.to_json()}, {"safe_route_percent_from", safe_share.to_json()}}},
                {"maps_with_every_route_safe", without_unsafe_route}, {"maps_without_a_safe_route", without_safe_route},
                {"maps", files}});
    return;
  }
  int door_count = 0;
  for (const auto& [w, n] : doors.counts) door_count += n;
  int width_count = 0;
  for (const auto& [w, n] : widths.counts) width_count += n;
  fmt::print("{} valid maps written to {} (seed {}; every one checked by the map parser)\n", o.count, o.out, o.seed);
  fmt::print("  walls:            {}\n", walls.text(o.count));
  fmt::print("  doors per wall:   {}\n", doors.text(door_count));
  fmt::print("  door widths:      {}\n", widths.text(width_count));
  fmt::print("  width (from):     {}\n", map_widths.text(o.count));
  fmt::print("  height (from):    {}\n", map_heights.text(o.count));
  fmt::print("  routes:           {}\n", routes.text(o.count));
  fmt::print("  safe routes (%, from): {}\n", safe_share.text(o.count));
  fmt::print("  {} of {} maps have a fully safe corridor on every route (`slgp env check-map FILE` lists the others)\n",
             without_unsafe_route, o.count);
  fmt::print("  {} of {} maps have no route with a fully safe corridor\n", without_safe_route, o.count);
}

}  // namespace

void register_maps_command(CLI::App& app) {
  auto* maps = app.add_subcommand("maps", "Map files: generate random valid maps (docs/MAPS.md)");
  maps->require_subcommand(1);
  auto options = std::make_shared<GenerateOptions>();
  auto* generate = maps->add_subcommand("generate", "Write N random valid maps (1-4 walls, 2-4 doors a wall, pillars)");
  generate->add_option("--seed", options->seed, "Seed: map I of seed S is the same whatever --count")->required();
  generate->add_option("--count", options->count, "How many maps (1 to 100000)")->capture_default_str();
  generate->add_option("--out", options->out, "Folder the map files go into (gen-SEED-INDEX.map)")->required();
  generate->add_option("--walls", options->walls, "Walls per map, LO-HI (1 to 6)")->capture_default_str();
  generate->add_option("--doors", options->doors, "Doors per wall, LO-HI")->capture_default_str();
  generate->add_option("--door-widths", options->door_widths, "Door widths in cells, LO-HI")->capture_default_str();
  generate->add_option("--sizes", options->sizes, "Cells per side (border included), LO-HI")->capture_default_str();
  generate->add_option("--pillars", options->pillars, "Mean pillars per 40 room cells (0: none)")->capture_default_str();
  generate->add_flag("--json", options->json, "Print the histograms and the files as JSON");
  generate->callback([options] { run_generate(*options); });
}

}  // namespace slgp::app
