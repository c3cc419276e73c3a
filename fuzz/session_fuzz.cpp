// Fuzz target: the explorer's session-file reader
// (explorer::read_session_file, app/explorer/session_file.h) on the bundled
// ColorDoor maze. Any bytes are either refused with slgp::Error or give a
// snapshot that the explorer can restore without leaving the maze: the map's
// hash, a start state inside the maze (Maze::state_problem), a goal position
// inside it (position_problem), at most the map's step limit of steps, every
// step reproduced by Maze::step from the state before (within the reader's
// tolerance) and every step's state inside the maze, as session_file.h
// promises. What the reader accepts, write_session_file writes back and the
// reader accepts again, field for field.
//
// Input: the bytes of a session file (read back through a memfd path).
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>

#include "explorer/session_file.h"
#include "fuzz_util.h"
#include "slgp/engine/maze.h"

namespace {

using namespace slgp;

// session_file.cpp's kReplayTolerance: how far a saved state may be from the simulator's replay.
constexpr float kReplayTolerance = 1e-4f;

bool same_state(const maze::State& a, const maze::State& b) {
  return a.x == b.x && a.y == b.y && a.vx == b.vx && a.vy == b.vy;
}

bool same_snapshot(const explorer::SessionSnapshot& a, const explorer::SessionSnapshot& b) {
  if (a.map_name != b.map_name || a.map_hash != b.map_hash || a.method != b.method || a.params != b.params ||
      a.instruction != b.instruction || !same_state(a.start, b.start) || a.goal_x != b.goal_x ||
      a.goal_y != b.goal_y || a.seed != b.seed || a.steps.size() != b.steps.size()) {
    return false;
  }
  for (size_t k = 0; k < a.steps.size(); ++k) {
    const explorer::SavedStep &s = a.steps[k], &t = b.steps[k];
    if (!same_state(s.state, t.state) || s.action.ax != t.action.ax || s.action.ay != t.action.ay ||
        s.safe_mass != t.safe_mass || s.plan_safety != t.plan_safety || s.fell_back != t.fell_back) {
      return false;
    }
  }
  return true;
}

// Where the round trip writes: a per-process folder (write_session_file renames a temporary
// into place, so not a memfd), removed at exit; in /dev/shm where there is one, since the writer
// fsyncs and a disk would make that most of the time per input.
std::filesystem::path scratch_root() {
  std::error_code ec;
  return std::filesystem::is_directory("/dev/shm", ec) ? std::filesystem::path("/dev/shm")
                                                       : std::filesystem::temp_directory_path();
}

class RoundTripFolder {
 public:
  RoundTripFolder() : dir_(scratch_root() / ("slgp-fuzz-session-" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "round-trip.json").string();
  }
  ~RoundTripFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  const std::string& path() const { return path_; }

 private:
  std::filesystem::path dir_;
  std::string path_;
};

const std::string& round_trip_path() {
  static const RoundTripFolder folder;
  return folder.path();
}

void check(const std::string& path) {
  const maze::Maze& maze = maze::bundled_colordoor();
  const explorer::SessionSnapshot s = explorer::read_session_file(path, maze);
  fuzz::require(s.map_hash == maze.hash() && s.map_name == maze.name(), "the snapshot is of the session's map");
  fuzz::require(!maze.state_problem(s.start), "the start state is inside the maze");
  fuzz::require(!maze.position_problem(s.goal_x, s.goal_y), "the goal is inside the maze");
  fuzz::require(s.steps.size() <= static_cast<size_t>(maze.physics().max_steps), "at most the map's step limit");
  maze::State previous = s.start;
  for (const explorer::SavedStep& step : s.steps) {
    const maze::State replay = maze.step(previous, step.action).next;
    fuzz::require(std::fabs(replay.x - step.state.x) <= kReplayTolerance &&
                      std::fabs(replay.y - step.state.y) <= kReplayTolerance &&
                      std::fabs(replay.vx - step.state.vx) <= kReplayTolerance &&
                      std::fabs(replay.vy - step.state.vy) <= kReplayTolerance,
                  "every step reproduces from the state before");
    fuzz::require(!maze.state_problem(step.state), "every step's state is inside the maze");
    fuzz::require(std::isfinite(step.safe_mass) && std::isfinite(step.plan_safety), "a step's numbers are finite");
    previous = step.state;
  }
  explorer::write_session_file(round_trip_path(), s);
  fuzz::require(same_snapshot(explorer::read_session_file(round_trip_path(), maze), s),
                "what the reader accepts is written and read back unchanged");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* input, size_t size) {
  return fuzz::check_file_input(input, size, check);
}
