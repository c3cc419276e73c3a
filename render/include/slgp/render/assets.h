// Finding bundled files (fonts, models) independently of the working directory.
#pragma once

#include <filesystem>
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
