// Seed folder paths (see seed_folder.h).
#include "seed_folder.h"

#include <filesystem>

#include <fmt/format.h>

namespace slgp::app::reproduce {

std::string seed_folder(const std::string& out, uint64_t seed) { return fmt::format("{}/seed-{}", out, seed); }

std::string marker_path(const std::string& seed_dir, const std::string& phase) {
  return seed_dir + "/phases/" + phase + ".json";
}

std::string ablation_cell_path(const std::string& seed_dir, const std::string& key) {
  return seed_dir + "/eval/ablations/" + key + ".json";
}

std::string seed_map_path(const std::string& seed_dir) { return seed_dir + "/map.map"; }

maze::Maze seed_map(const std::string& seed_dir) {
  const std::string path = seed_map_path(seed_dir);
  return std::filesystem::exists(path) ? maze::Maze::load(path) : maze::bundled_colordoor();
}

}  // namespace slgp::app::reproduce
