// The command line from Python: any `slgp` command run in-process with its
// JSON returned as Python values (app/cli_app.h). slgp.evaluate,
// slgp.calibrate and the other command functions of python/slgp/__init__.py
// are built on it, so they return what `slgp COMMAND --json` prints.
#include <pybind11/stl.h>

#include "binding.h"
#include "cli_app.h"

namespace slgp::python {

void bind_commands(py::module_& m) {
  m.def(
      "_run_command",
      [](const std::vector<std::string>& args) {
        app::CommandOutcome outcome = without_gil([&] { return app::run_command_line(args); });
        py::list documents;
        for (const auto& j : outcome.json) documents.append(to_python(j));
        py::dict d;
        d["exit_code"] = outcome.exit_code;
        d["json"] = documents;
        d["help"] = outcome.help;
        return d;
      },
      py::arg("args"),
      "Runs `slgp ARGS...` in this process: {'exit_code', 'json': the documents it printed, 'help'}.");
  m.def("_command_names", &app::command_names, "Every subcommand path of the program.");
}

}  // namespace slgp::python
