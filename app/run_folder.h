// The run-folder layout of SPEC §8: every command that reads or writes models
// or data takes `--run DIR` and finds its files here; explicit flags override.
#pragma once

#include <string>

namespace slgp::app {

struct RunFolder {
  std::string root;
  std::string dataset() const { return root + "/dataset.bin"; }
  std::string world_model() const { return root + "/wm"; }
  std::string classifier() const { return root + "/clf"; }
  std::string language() const { return root + "/lang"; }
  std::string calibration() const { return root + "/calib"; }
  std::string evaluation() const { return root + "/eval"; }
  std::string figures() const { return root + "/figures"; }
};

// `explicit_path` if given, else `from_run` in the run folder, else an error
// naming both flags.
std::string resolve_path(const std::string& explicit_path, const std::string& run_dir,
                         std::string (RunFolder::*from_run)() const, const std::string& flag);

}  // namespace slgp::app
