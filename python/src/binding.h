// What the parts of the Python module share: the functions that register
// each part on the module, the errors it raises (slgp.Error, ValueError,
// FileNotFoundError, KeyboardInterrupt), the scope that turns Ctrl-C into a
// cancelled C++ call with the GIL released, and the holders the Python
// objects keep alive.
#pragma once

#include <filesystem>
#include <memory>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "slgp/engine/maze.h"
#include "slgp/engine/planner/planning_models.h"
#include "slgp/engine/progress.h"

namespace slgp::python {

namespace py = pybind11;

void bind_errors(py::module_& m);
void bind_maze(py::module_& m);
void bind_env(py::module_& m);
void bind_models(py::module_& m);
void bind_planner(py::module_& m);
void bind_commands(py::module_& m);

// Raises FileNotFoundError when `path` does not exist ("WHAT PATH does not exist").
void require_path(const std::filesystem::path& path, const std::string& what);
[[noreturn]] void raise_value_error(const std::string& message);

// A Python JSON value (dict, list, ...) of a JSON document.
py::object to_python(const nlohmann::ordered_json& json);
py::object to_python(const nlohmann::json& json);

// The token every planning call and command run from Python polls.
CancelToken& python_cancel_token();

// While one lives (GIL held when it is made and destroyed), Ctrl-C sets
// python_cancel_token() instead of raising in Python: the C++ call under it
// runs with the GIL released and stops at its next poll, throwing
// slgp::Cancelled, which reaches Python as KeyboardInterrupt. Scopes nest
// across threads; the first installs the handler, the last restores Python's
// and, if a signal came after the work finished, hands it back to Python.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
};

// Locks `mutex` with the GIL released while waiting (a thread holding it may
// be running with the GIL released and need it back to finish).
inline std::unique_lock<std::mutex> lock_releasing_gil(std::mutex& mutex) {
  py::gil_scoped_release release;
  return std::unique_lock<std::mutex>(mutex);
}

// Runs `work` with the GIL released under an InterruptScope.
template <typename Work>
auto without_gil(Work&& work) {
  InterruptScope scope;
  py::gil_scoped_release release;
  return work();
}

// The map a Python argument names: a slgp.Maze, the name of a bundled map, a
// path to a map file, or None (the bundled ColorDoor).
maze::Maze maze_argument(const py::object& value);
// "maps/NAME.map" of the bundled maps, found through the asset search path.
std::string bundled_map_path(const std::string& name);

// A state (x, y, vx, vy) or a position (x, y) from a sequence or an array.
maze::State state_argument(const py::handle& value, const char* what);
// Checks a state against the map (inside, free, at most the top speed): ValueError otherwise.
void check_state(const maze::Maze& maze, const maze::State& state, const char* what);
// A goal (x, y) inside the map and free; ValueError otherwise.
std::pair<float, float> goal_argument(const maze::Maze& maze, const py::handle& value);

// The learned models one slgp.Models object holds, shared with the network
// views it hands out; the networks' workspaces are not thread-safe, so calls
// on them take `mutex`.
struct ModelsHolder {
  planner::PlanningModels models;
  std::string run_dir;   // empty for bundled models
  std::string lang_dir;  // a folder with aligner.ckpt, when known (bundled, run/lang)
  std::string bundled_root;
  std::string wm_dir, clf_dir;  // where the checkpoints were read (their metadata is kept on save)
  bool modified = false;        // weights loaded from Python (load_state_dict)
  std::mutex mutex;
};

// A read-only or writable float32 numpy array over `data` kept alive by `owner`.
py::array_t<float> array_view(const float* data, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides,
                              py::handle owner, bool writeable = false);
// A float32 array that owns a copy of n floats.
py::array_t<float> array_copy(const float* data, std::vector<py::ssize_t> shape);

}  // namespace slgp::python
