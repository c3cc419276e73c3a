// Flags several commands share, registered in one place so their names,
// help and checks agree: the training flags (--epochs --batch --lr
// --patience --seed), --threads, --max-steps, and a planner's --method and
// --set. Like ModelOptions::add_to.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "slgp/engine/maze.h"

namespace slgp::app {

// --epochs, --batch, --lr, --patience and --seed of a training config (any
// struct with those fields).
struct TrainFlags {
  template <typename Config>
  static void add_to(CLI::App* command, Config& t, const std::string& seed_help) {
    command->add_option("--epochs", t.epochs, "Maximum epochs")->capture_default_str()->check(CLI::Range(1, 100000));
    command->add_option("--batch", t.batch, "Mini-batch size")->capture_default_str()->check(CLI::Range(1, 65536));
    command->add_option("--lr", t.learning_rate, "Adam learning rate")->capture_default_str()
        ->check(CLI::Range(1e-9, 1.0));
    command->add_option("--patience", t.patience, "Early-stopping patience (epochs)")->capture_default_str()
        ->check(CLI::Range(1, 100000));
    command->add_option("--seed", t.seed, seed_help)->capture_default_str();
  }
};

// --run DIR and --out FOLDER of a command that writes RUN/<subfolder>/ (or --out instead).
struct RunFlags {
  static void add_to(CLI::App* command, std::string& run, std::string& out, const std::string& subfolder) {
    command->add_option("--run", run, "Run folder: writes RUN/" + subfolder + "/");
    command->add_option("--out", out, "Output folder (default: RUN/" + subfolder + "; overrides --run)");
  }
};

// --threads: 0 means every core; `independent` says what does not depend on it.
inline void add_threads_flag(CLI::App* command, int& threads, const std::string& independent = "results") {
  command->add_option("--threads", threads, "Worker threads (0: all cores); " + independent + " do not depend on it");
}

// --threads of a trainer's gradient shards (nn/data_parallel.h).
inline void add_gradient_threads_flag(CLI::App* command, int& threads) {
  command->add_option("--threads", threads,
                      "Workers for the gradient shards (0: every core); the trained model does not depend on it")
      ->capture_default_str();
}

// --max-steps of an MPC episode.
// --max-steps N into `max_steps`; left at 0 it means the map's step limit
// (step_limit below; 800 on the bundled maps).
inline void add_max_steps_flag(CLI::App* command, int& max_steps) {
  command->add_option("--max-steps", max_steps, "Step limit per episode (default: the map's, 800 on the bundled maps)")
      ->check(CLI::Range(1, 1000000));
}
// The step limit of a --max-steps value: the map's when it was not given (0).
inline int step_limit(int max_steps, const maze::Maze& maze) {
  return max_steps > 0 ? max_steps : maze.physics().max_steps;
}

// A planner's --method and its --set key=value parameters.
struct PlannerFlags {
  static void add_to(CLI::App* command, std::string& method, std::vector<std::string>& settings,
                     const std::string& method_help,
                     const std::string& set_help = "Planner parameter key=value (repeatable)") {
    command->add_option("--method", method, method_help)->capture_default_str();
    command->add_option("--set", settings, set_help);
  }
};

}  // namespace slgp::app
