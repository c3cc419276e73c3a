#include "run_folder.h"

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::app {

std::string resolve_path(const std::string& explicit_path, const std::string& run_dir,
                         std::string (RunFolder::*from_run)() const, const std::string& flag) {
  if (!explicit_path.empty()) return explicit_path;
  if (!run_dir.empty()) return (RunFolder{run_dir}.*from_run)();
  throw Error(fmt::format("give {} FILE or --run DIR", flag));
}

}  // namespace slgp::app
