#include "map_option.h"

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::app {

void add_map_option(CLI::App* command, std::string& path) {
  command->add_option("--map", path, "Map file (docs/MAPS.md; default: the bundled ColorDoor, assets/maps/colordoor.map)");
}

maze::Maze load_map(const std::string& path) { return path.empty() ? maze::bundled_colordoor() : maze::Maze::load(path); }

void require_same_map(const data::MapId& recorded, const maze::Maze& maze, const std::string& what, bool flag_given) {
  if (recorded.hash == maze.hash()) return;
  const data::MapId here{maze.name(), maze.hash()};
  throw Error(fmt::format("{} belongs to the map {}, not {}: {}", what, data::describe(recorded), data::describe(here),
                          flag_given ? "pass the map it was made on with --map FILE"
                                     : "pass that map with --map FILE (the default is the bundled ColorDoor)"));
}

}  // namespace slgp::app
