// The whole `slgp` command line as a function: every subcommand registered on
// a CLI11 app, and one command line run in-process with the JSON it prints
// captured. The program's main() and the Python module (python/) run the
// same commands through it, so `slgp.evaluate(...)` returns the dictionary
// `slgp evaluate --json` prints.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

namespace slgp::app {

// Registers every subcommand (env, maps, ..., explore) on `app`.
void register_commands(CLI::App& app);

// What one in-process command line did.
struct CommandOutcome {
  int exit_code = 0;                          // the program's exit code for it (0: done; 3: match rejected)
  std::vector<nlohmann::ordered_json> json;   // every document it printed with --json, in order
  std::string help;                           // --help: the text the program would print
};

// Runs `args` (without the program name) as `slgp ARGS...` would, on this
// thread, with every print_json captured instead of printed; the human
// output of commands still goes to stdout. Throws what the command throws
// (slgp::Error, slgp::Cancelled, std::bad_alloc) and CLI::ParseError for a
// bad command line, so the caller decides how to report them.
CommandOutcome run_command_line(const std::vector<std::string>& args);

// The subcommand paths of the program ("env", "env step", "data info", ...).
std::vector<std::string> command_names();

}  // namespace slgp::app
