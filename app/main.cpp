// The `slgp` program: parses the command line and hands over to a command.
// Errors a user can cause end here with a message and a non-zero exit.
#include <iostream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli_common.h"
#include "commands.h"
#include "slgp/engine/error.h"

int main(int argc, char** argv) {
  using namespace slgp::app;
  CLI::App app{"SLGP Explorer: safe language-guided planning in a learned latent action space", "slgp"};
  app.set_version_flag("--version", "slgp 0.1.0");
  app.require_subcommand(0, 1);
  register_env_command(app);
  register_collect_command(app);
  register_data_command(app);
  register_train_commands(app);
  register_plan_commands(app);
  register_render_demo_command(app);
  register_lang_commands(app);
  register_calibrate_commands(app);
  install_interrupt_handlers();
  try {
    app.parse(argc, argv);
    if (app.get_subcommands().empty()) {
      print_map();
      std::cout << "\n" << app.help("", CLI::AppFormatMode::Normal);
    }
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const slgp::Cancelled& e) {
    fmt::print(stderr, "interrupted: {}\n", e.what());
    return 130;
  } catch (const slgp::Error& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "internal error: {}\n", e.what());
    return 2;
  }
  return 0;
}
