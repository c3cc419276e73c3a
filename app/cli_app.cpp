// The `slgp` command line as a function (cli_app.h).
#include "cli_app.h"

#include "cli_common.h"
#include "commands.h"

namespace slgp::app {

void register_commands(CLI::App& app) {
  register_env_command(app);
  register_maps_command(app);
  register_prepare_command(app);
  register_train_general_command(app);
  register_collect_command(app);
  register_data_command(app);
  register_train_commands(app);
  register_plan_commands(app);
  register_render_demo_command(app);
  register_lang_commands(app);
  register_calibrate_commands(app);
  register_dagger_command(app);
  register_reproduce_commands(app);
  register_explore_command(app);
}

CommandOutcome run_command_line(const std::vector<std::string>& args) {
  CLI::App app{"SLGP Explorer", "slgp"};
  app.require_subcommand(1, 1);
  register_commands(app);
  check_numeric_options(app);
  CommandOutcome outcome;
  JsonCapture capture;
  // CLI11 parses a reversed vector (its own convention for parse(std::vector)).
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    outcome.help = app.help();
  } catch (const CLI::CallForAllHelp&) {
    outcome.help = app.help("", CLI::AppFormatMode::All);
  } catch (const CLI::RuntimeError& e) {
    outcome.exit_code = e.get_exit_code();  // a command's own status (match: rejected)
  }
  outcome.json = std::move(capture.printed);
  return outcome;
}

namespace {
void collect_names(const CLI::App& app, const std::string& prefix, std::vector<std::string>& names) {
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    const std::string name = prefix.empty() ? sub->get_name() : prefix + " " + sub->get_name();
    names.push_back(name);
    collect_names(*sub, name, names);
  }
}
}  // namespace

std::vector<std::string> command_names() {
  CLI::App app{"SLGP Explorer", "slgp"};
  register_commands(app);
  std::vector<std::string> names;
  collect_names(app, "", names);
  return names;
}

}  // namespace slgp::app
