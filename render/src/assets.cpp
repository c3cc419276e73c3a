#include "slgp/render/assets.h"

#include <unistd.h>

#include <cstdlib>
#include <string>
#include <system_error>

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::render {
namespace {

namespace fs = std::filesystem;

fs::path executable_dir() {
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  return error ? fs::path() : exe.parent_path();
}

}  // namespace

std::vector<fs::path> asset_search_path() {
  std::vector<fs::path> folders;
  if (const char* env = std::getenv("SLGP_ASSETS"); env && *env) folders.emplace_back(env);
  if (const fs::path exe_dir = executable_dir(); !exe_dir.empty()) {
    folders.push_back(exe_dir / ".." / "assets");
    folders.push_back(exe_dir / ".." / ".." / "assets");
    folders.push_back(exe_dir / ".." / "share" / "slgp" / "assets");
  }
#ifdef SLGP_SOURCE_ASSETS_DIR
  folders.emplace_back(SLGP_SOURCE_ASSETS_DIR);
#endif
  for (fs::path& folder : folders) folder = folder.lexically_normal();
  return folders;
}

fs::path find_asset(std::string_view relative) {
  const std::vector<fs::path> folders = asset_search_path();
  std::string tried;
  for (const fs::path& folder : folders) {
    const fs::path candidate = folder / fs::path(relative);
    std::error_code error;
    if (fs::is_regular_file(candidate, error)) return candidate;
    tried += fmt::format("\n  {}", candidate.string());
  }
  throw Error(fmt::format("bundled asset '{}' not found; looked in:{}\nSet SLGP_ASSETS to the project's assets/ folder "
                          "(e.g. export SLGP_ASSETS=/path/to/slgp/assets)",
                          relative, tried));
}

}  // namespace slgp::render
