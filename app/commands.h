// Registration of the `slgp` subcommands. Each register_* adds one command
// (with its options and callback) to the top-level CLI11 app.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace slgp::app {

void register_env_command(CLI::App& app);
void register_maps_command(CLI::App& app);
void register_prepare_command(CLI::App& app);
void register_train_general_command(CLI::App& app);
void register_collect_command(CLI::App& app);
void register_data_command(CLI::App& app);
void register_train_commands(CLI::App& app);
void register_plan_commands(CLI::App& app);
void register_render_demo_command(CLI::App& app);
void register_lang_commands(CLI::App& app);
void register_calibrate_commands(CLI::App& app);
void register_dagger_command(CLI::App& app);
void register_reproduce_commands(CLI::App& app);
void register_explore_command(CLI::App& app);

// `slgp` with no subcommand: opens the explorer (on RUN's models when `run` is
// set) when stdin and stdout are terminals and returns true; false otherwise.
bool run_default_explorer(const std::string& run);

// The ASCII map with its legend (coloured on a terminal), as `slgp env` prints it.
void print_map();

}  // namespace slgp::app
