// The `slgp` program: parses the command line and hands over to a command.
// Errors a user can cause end here with a message and a non-zero exit.
#include <iostream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli_app.h"
#include "cli_common.h"
#include "commands.h"
#include "slgp/engine/error.h"
#include "slgp/engine/nn/cpu_features.h"

int main(int argc, char** argv) {
  using namespace slgp::app;
  CLI::App app{"SLGP Explorer: safe language-guided planning in a learned latent action space", "slgp"};
  app.set_version_flag("--version", "slgp 0.1.0");
  app.require_subcommand(0, 1);
  register_commands(app);
  std::string explorer_run;
  app.add_option("--run", explorer_run, "Without a subcommand: open the explorer on this run folder's models");
  check_numeric_options(app);
  install_interrupt_handlers();
  try {
    app.parse(argc, argv);
#if defined(__AVX2__)
    if (!slgp::nn::cpu_features().avx2_fma) {
      throw slgp::Error(fmt::format("this build needs AVX2 and FMA (x86-64-v3) and this CPU ({}) has not: "
                                    "rebuild with -DSLGP_ARCH=native",
                                    slgp::nn::cpu_model()));
    }
#endif
    (void)slgp::nn::kernel_isa();  // an unknown or unsupported SLGP_KERNELS ends here, before any work
    if (app.get_subcommands().empty() && !run_default_explorer(explorer_run)) {
      // No terminal (a pipe, CI): the map and the commands instead of the explorer.
      print_map();
      std::cout << "\n" << app.help("", CLI::AppFormatMode::Normal);
      std::cout << "\nOn a terminal `slgp` opens the explorer; `slgp explore --script FILE` runs its commands "
                   "without one.\n";
    }
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own status (the explorer's script mode)
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every argument error is a user error (CLI11's own codes are 100+).
    return app.exit(e) == 0 ? kExitOk : kExitUserError;
  } catch (const slgp::Cancelled& e) {
    fmt::print(stderr, "interrupted: {}\n", e.what());
    return kExitInterrupted;
  } catch (const slgp::Error& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kExitUserError;
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "error: out of memory; lower the sizes you asked for (see --max-memory)\n");
    return kExitUserError;
  } catch (const std::exception& e) {
    fmt::print(stderr, "internal error: {}\n", e.what());
    return kExitInternalError;
  }
  return kExitOk;
}
