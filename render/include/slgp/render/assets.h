// Finding bundled files (fonts, models) independently of the working directory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace slgp::render {

// The folders searched for assets, in order: $SLGP_ASSETS (when set),
// <exe dir>/../assets, <exe dir>/../../assets, <exe dir>/../share/slgp/assets,
// and the source tree's assets/ baked in at compile time.
std::vector<std::filesystem::path> asset_search_path();

// The first existing `relative` path (e.g. "fonts/DejaVuSans.ttf") under the
// asset search path. Throws slgp::Error listing the folders tried and saying
// how to point SLGP_ASSETS at the assets/ folder.
std::filesystem::path find_asset(std::string_view relative);

}  // namespace slgp::render

namespace slgp::render {

// The bundled models of a map (issue 30), each folder in the run-folder
// layout (wm/, clf/, calib/, lang/) with a MANIFEST.json: assets/models/ holds
// ColorDoor's (the paper's maze; its manifest names no map), and
// assets/models/maps/NAME/ another map's, its manifest's "map" entry
// ({"name", "hash": "xxh3:..."}) naming the map file they were trained on.
struct BundledModels {
  std::filesystem::path root;  // the folder with wm/, clf/, calib/, lang/
  std::string label;           // "bundled four-doors models (assets/models/maps/four-doors)"
};
struct BundledModelsLookup {
  std::optional<BundledModels> models;
  std::string why_not;  // when there are none: why (no folder, or trained on another version of the map)
};
// The bundled models of the map `name` whose file hashes to `hash`.
BundledModelsLookup find_bundled_models(std::string_view name, uint64_t hash);
// The bundled map-general models (issue 31): assets/models/general/ with
// wm/, clf/, calib/ and a MANIFEST.json; they plan on any valid map, and
// their τ is certified over maps drawn from the generator.
BundledModelsLookup find_general_models();

}  // namespace slgp::render
