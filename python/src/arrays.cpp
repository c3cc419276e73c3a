// The module's shared conversions (binding.h): errors, JSON, numpy views,
// states, goals and map arguments.
#include <cmath>
#include <filesystem>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "binding.h"
#include "slgp/engine/error.h"
#include "slgp/render/assets.h"

namespace slgp::python {

namespace {
PyObject* error_type = nullptr;  // slgp.Error
}  // namespace

void bind_errors(py::module_& m) {
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  error.doc() = "An error a user can cause (a damaged file, models of another map, ...), with the CLI's message.";
  error_type = error.ptr();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Cancelled& e) {
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    } catch (const Error& e) {
      PyErr_SetString(error_type, e.what());
    } catch (const CLI::ParseError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const std::filesystem::filesystem_error& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });
}

void require_path(const std::filesystem::path& path, const std::string& what) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    const std::string message = fmt::format("{} {} does not exist", what, path.string());
    PyErr_SetString(PyExc_FileNotFoundError, message.c_str());
    throw py::error_already_set();
  }
}

void raise_value_error(const std::string& message) { throw py::value_error(message); }

py::object to_python(const nlohmann::ordered_json& json) {
  return py::module_::import("json").attr("loads")(json.dump());
}
py::object to_python(const nlohmann::json& json) { return py::module_::import("json").attr("loads")(json.dump()); }

py::array_t<float> array_view(const float* data, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides,
                              py::handle owner, bool writeable) {
  py::array_t<float> array(std::move(shape), std::move(strides), data, owner);
  if (!writeable) py::detail::array_proxy(array.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return array;
}

py::array_t<float> array_copy(const float* data, std::vector<py::ssize_t> shape) {
  py::array_t<float> array(shape);
  std::copy(data, data + array.size(), array.mutable_data());
  return array;
}

std::string bundled_map_path(const std::string& name) {
  if (const auto problem = maze::map_name_problem(name)) raise_value_error(fmt::format("map name '{}': {}", name, *problem));
  try {
    return render::find_asset("maps/" + name + ".map").string();
  } catch (const Error&) {
    std::vector<std::string> known;
    for (const std::filesystem::path& folder : render::asset_search_path()) {
      std::error_code ec;
      for (const auto& entry : std::filesystem::directory_iterator(folder / "maps", ec)) {
        if (entry.path().extension() == ".map") known.push_back(entry.path().stem().string());
      }
      if (!known.empty()) break;
    }
    std::sort(known.begin(), known.end());
    raise_value_error(fmt::format("no bundled map '{}'; the bundled maps are {} (a map file: slgp.Maze.load(PATH))", name,
                                  fmt::join(known, ", ")));
  }
}

maze::Maze maze_argument(const py::object& value) {
  if (value.is_none()) return maze::bundled_colordoor();
  if (py::isinstance<maze::Maze>(value)) return value.cast<maze::Maze>();
  if (py::isinstance<py::str>(value) || py::hasattr(value, "__fspath__")) {
    const std::string text = py::str(py::module_::import("os").attr("fspath")(value));
    if (text.find('/') == std::string::npos && text.find(".map") == std::string::npos) {
      return maze::Maze::load(bundled_map_path(text));
    }
    require_path(text, "map file");
    return maze::Maze::load(text);
  }
  raise_value_error(fmt::format("a map is a slgp.Maze, a bundled map's name or a map file's path, not {}",
                                std::string(py::str(py::type::of(value).attr("__name__")))));
}

maze::State state_argument(const py::handle& value, const char* what) {
  py::array_t<double, py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::forcecast>::ensure(value);
  } catch (const py::error_already_set&) {
  }
  if (!a || (a.ndim() != 1) || (a.size() != 4 && a.size() != 2)) {
    raise_value_error(fmt::format("{} must be 4 numbers (x, y, vx, vy) or 2 (x, y)", what));
  }
  const double* d = a.data();
  for (py::ssize_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(d[i])) raise_value_error(fmt::format("{} has a number that is not finite", what));
  }
  maze::State s{static_cast<float>(d[0]), static_cast<float>(d[1]), 0, 0};
  if (a.size() == 4) {
    s.vx = static_cast<float>(d[2]);
    s.vy = static_cast<float>(d[3]);
  }
  return s;
}

void check_state(const maze::Maze& maze, const maze::State& state, const char* what) {
  if (const auto problem = maze.state_problem(state)) raise_value_error(fmt::format("{}: {}", what, *problem));
}

std::pair<float, float> goal_argument(const maze::Maze& maze, const py::handle& value) {
  if (value.is_none()) return {maze.goal().x_center(), maze.goal().y_center()};
  py::array_t<double, py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::forcecast>::ensure(value);
  } catch (const py::error_already_set&) {
  }
  if (!a || a.ndim() != 1 || a.size() != 2) raise_value_error("the goal must be 2 numbers (x, y)");
  const float x = static_cast<float>(a.data()[0]), y = static_cast<float>(a.data()[1]);
  if (const auto problem = maze.position_problem(x, y)) raise_value_error(fmt::format("goal: {}", *problem));
  return {x, y};
}

}  // namespace slgp::python
