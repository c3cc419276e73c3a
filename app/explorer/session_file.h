// An explorer session as a JSON file (`save FILE`, `load FILE`,
// `slgp explore --session FILE`): the method and every parameter, the
// instruction, start, goal, seed and the executed steps. A file of another
// format version, of another map (the file records the map's name and hash;
// `map FILE` switches the session to it first), or damaged (bad JSON, a missing field, a
// state off the map, a step the simulator does not reproduce) is refused
// with the reason; files are written atomically.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "slgp/engine/maze.h"

namespace slgp::explorer {

inline constexpr const char* kSessionFormat = "slgp-explorer-session";
inline constexpr int kSessionFormatVersion = 1;

struct SavedStep {
  maze::State state;    // after the step
  maze::Action action;  // the executed action
  double safe_mass = 0;
  float plan_safety = 1;
  bool fell_back = false;
};

struct SessionSnapshot {
  std::string map_name;
  uint64_t map_hash = 0;
  std::string method;
  std::vector<std::pair<std::string, std::string>> params;  // every parameter of the method, in table order
  std::string instruction;                                  // empty: none
  maze::State start;
  float goal_x = 0, goal_y = 0;
  uint64_t seed = 0;
  std::vector<SavedStep> steps;  // the executed steps of the current episode, in order
};

void write_session_file(const std::string& path, const SessionSnapshot& snapshot);
// Reads and checks the file against `maze` (the session's map): the format and
// version, every field's type and range, the map's hash, every state inside
// the map, and every step reproduced by the simulator from the one before.
// Throws slgp::Error naming the file and what is wrong.
SessionSnapshot read_session_file(const std::string& path, const maze::Maze& maze);

}  // namespace slgp::explorer
