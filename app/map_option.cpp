#include "map_option.h"

#include <algorithm>
#include <filesystem>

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

std::vector<maze::Maze> load_map_folder(const std::string& folder) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(folder)) {
    throw Error(fmt::format("--maps {}: not a folder of map files (make one with `slgp maps generate --out {}`)",
                            folder, folder));
  }
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.is_regular_file() && entry.path().extension() == ".map") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Error(fmt::format("--maps {}: the folder holds no .map files", folder));
  std::vector<maze::Maze> maps;
  for (const fs::path& f : files) maps.push_back(maze::Maze::load(f.string()));
  return maps;
}

MappedDataset::MappedDataset(const std::string& path, const std::string& map_path)
    : path_(path), dataset_(data::load_dataset(path)) {
  if (dataset_.many_maps()) {
    if (!map_path.empty()) {
      throw Error(fmt::format("{} holds data over {} maps, each recorded in it: drop --map", path,
                              dataset_.maps.size()));
    }
    mazes_ = data::dataset_mazes(dataset_);
    view_ = data::view(dataset_, mazes_);
    return;
  }
  if (!map_path.empty()) {
    mazes_.push_back(load_map(map_path));
    require_same_map(dataset_.map, mazes_.back(), "the dataset " + path, true);
  } else if (dataset_.map.hash == maze::bundled_colordoor().hash()) {
    mazes_.push_back(maze::bundled_colordoor());
  }
  view_ = mazes_.empty() ? data::view(dataset_) : data::view(dataset_, mazes_.back());
}

MappedDataset::MappedDataset(const std::string& path, const maze::Maze& maze)
    : path_(path), dataset_(data::load_dataset(path)) {
  if (dataset_.many_maps()) {
    mazes_ = data::dataset_mazes(dataset_);
    view_ = data::view(dataset_, mazes_);
    return;
  }
  require_same_map(dataset_.map, maze, "the dataset " + path, true);
  mazes_.push_back(maze);
  view_ = data::view(dataset_, mazes_.back());
}

std::string MappedDataset::missing_maps_hint() const {
  return fmt::format("{} was collected on the map {}: pass that map file with --map FILE", path_,
                     data::describe(dataset_.map));
}

}  // namespace slgp::app
