#include "slgp/render/assets.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/models/model_map.h"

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

namespace slgp::render {

BundledModelsLookup find_bundled_models(std::string_view name, uint64_t hash) {
  namespace fs = std::filesystem;
  BundledModelsLookup lookup;
  const maze::Maze& colordoor = maze::bundled_colordoor();
  if (name == colordoor.name() && hash == colordoor.hash()) {
    try {
      const fs::path root = find_asset("models/wm/world_model.ckpt").parent_path().parent_path();
      lookup.models = BundledModels{root, "bundled colordoor models (assets/models)"};
    } catch (const Error& e) {
      lookup.why_not = e.what();
    }
    return lookup;
  }
  const std::string relative = fmt::format("models/maps/{}/MANIFEST.json", name);
  fs::path manifest_path;
  try {
    manifest_path = find_asset(relative);
  } catch (const Error&) {
    lookup.why_not = fmt::format("the map '{}' has no bundled models (no assets/{})", name, relative);
    return lookup;
  }
  std::ifstream in(manifest_path);
  const nlohmann::json manifest = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  models::ModelMap map;
  try {
    if (!manifest.is_object() || !manifest.contains("map")) throw Error("no map entry");
    nn::Checkpoint probe;  // model_map reads the same entry from a checkpoint's metadata
    probe.metadata = {{"data", {{"map", manifest["map"]}}}};
    map = models::model_map(probe);
  } catch (const Error& e) {
    lookup.why_not = fmt::format("{} is damaged ({}); restore it from the repository", manifest_path.string(), e.what());
    return lookup;
  }
  if (map.hash != hash) {
    lookup.why_not = fmt::format(
        "the bundled '{}' models were trained on another version of that map (xxh3:{:016x}, this file xxh3:{:016x})",
        name, map.hash, hash);
    return lookup;
  }
  lookup.models = BundledModels{manifest_path.parent_path(),
                                fmt::format("bundled {} models (assets/models/maps/{})", name, name)};
  return lookup;
}

BundledModelsLookup find_general_models() {
  BundledModelsLookup lookup;
  try {
    const std::filesystem::path manifest = find_asset("models/general/MANIFEST.json");
    lookup.models = BundledModels{manifest.parent_path(), "bundled general models (assets/models/general)"};
  } catch (const Error&) {
    lookup.why_not = "no general models are bundled (assets/models/general): train them with `slgp train-general`";
  }
  return lookup;
}

}  // namespace slgp::render
