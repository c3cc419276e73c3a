// `--map FILE`: the maze a command works on (docs/MAPS.md; default: the
// bundled ColorDoor), and the check that data and models belong to it.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "slgp/data/dataset.h"
#include "slgp/engine/maze.h"

namespace slgp::app {

// Registers --map on `command`, into `path`.
void add_map_option(CLI::App* command, std::string& path);
// The map at `path`, or the bundled ColorDoor when it is empty.
maze::Maze load_map(const std::string& path);
// Throws slgp::Error when `recorded` (what a dataset or model says it was made
// on) is not `maze`; `what` names the file, `flag_given` says whether the user
// passed --map (the fix differs).
void require_same_map(const data::MapId& recorded, const maze::Maze& maze, const std::string& what, bool flag_given);

// Every *.map file of `folder`, by file name (as `slgp maps generate` writes
// them); throws slgp::Error for a missing folder, no maps or a bad map.
std::vector<maze::Maze> load_map_folder(const std::string& folder);

// A dataset read from its file with the maps of its transitions: its own
// texts for data over many maps; for data of one map, --map (which must be
// that map) or the bundled ColorDoor when it is the one the data record.
// `view` records the maps where they are known (every model can train on
// it); without them only models on the absolute state can. Not copyable: the
// view points into the members.
class MappedDataset {
 public:
  MappedDataset(const std::string& path, const std::string& map_path);
  // Data of one map must be of `maze`; data over many maps carry their own.
  MappedDataset(const std::string& path, const maze::Maze& maze);
  MappedDataset(const MappedDataset&) = delete;
  MappedDataset& operator=(const MappedDataset&) = delete;

  const data::Dataset& dataset() const { return dataset_; }
  const models::TransitionView& view() const { return view_; }
  // Whether every transition's map is known (map-general models can train on the data).
  bool maps_known() const { return !view_.maps.empty(); }
  // Why map-general models cannot use these data, for an error message.
  std::string missing_maps_hint() const;

 private:
  std::string path_;
  data::Dataset dataset_;
  std::vector<maze::Maze> mazes_;  // data over many maps, or the one map
  models::TransitionView view_;
};

}  // namespace slgp::app
