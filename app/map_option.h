// `--map FILE`: the maze a command works on (docs/MAPS.md; default: the
// bundled ColorDoor), and the check that data and models belong to it.
#pragma once

#include <string>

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

}  // namespace slgp::app
