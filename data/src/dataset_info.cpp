#include "slgp/data/dataset_info.h"

#include <algorithm>
#include <cmath>

#include "slgp/engine/colordoor.h"

namespace slgp::data {
namespace {

namespace cd = colordoor;

constexpr std::array<cd::Region, 5> kReportedRegions = {cd::Region::kBottomRoom, cd::Region::kMiddleRoom,
                                                        cd::Region::kTopRoom, cd::Region::kDoorA,
                                                        cd::Region::kDoorB};

}  // namespace

DatasetInfo summarize(const Dataset& d) {
  DatasetInfo info;
  info.count = d.size();
  info.train_count = d.train_count;
  info.validation_count = d.validation_count();
  info.episode_count = d.episode_count;

  std::array<std::array<int64_t, cd::kGridSize>, cd::kGridSize> visits{};
  std::array<std::array<int64_t, 3>, 2> up{}, down{};
  int64_t unsafe = 0, collisions = 0, wall_adjacent = 0;
  double speed_sum = 0, speed_max = 0;
  for (int64_t k = 0; k < info.count; ++k) {
    const float* s = &d.state[k * 4];
    const float* n = &d.next_state[k * 4];
    ++visits[cd::cell_of(s[0])][cd::cell_of(s[1])];
    unsafe += d.safe[k] == 0;
    collisions += d.collision[k] != 0;
    wall_adjacent += cd::position_is_wall_adjacent(n[0], n[1]);
    const double speed = std::hypot(s[2], s[3]);
    speed_sum += speed;
    speed_max = std::max(speed_max, speed);
    for (int w = 0; w < 2; ++w) {
      const float line = cd::wall_row(static_cast<cd::Wall>(w)) + 0.5f;
      const bool crosses_up = s[1] < line && n[1] >= line;
      const bool crosses_down = s[1] >= line && n[1] < line;
      if (!crosses_up && !crosses_down) continue;
      const int slot = cd::door_slot_at_x(0.5f * (s[0] + n[0]));
      if (slot < 0) continue;
      (crosses_up ? up : down)[w][slot] += 1;
    }
  }
  if (info.count > 0) {
    info.unsafe_fraction = static_cast<double>(unsafe) / info.count;
    info.collision_fraction = static_cast<double>(collisions) / info.count;
    info.wall_adjacent_fraction = static_cast<double>(wall_adjacent) / info.count;
    info.mean_speed = speed_sum / info.count;
  }
  info.max_speed = speed_max;

  for (cd::Region region : kReportedRegions) {
    RegionCoverage cover;
    cover.name = std::string(cd::region_name(region));
    for (int i = 0; i < cd::kGridSize; ++i) {
      for (int j = 0; j < cd::kGridSize; ++j) {
        if (cd::region_of_cell(i, j) != region) continue;
        ++cover.cells_total;
        cover.transitions += visits[i][j];
        cover.cells_visited += visits[i][j] > 0;
      }
    }
    info.regions.push_back(cover);
  }
  for (int w = 0; w < 2; ++w) {
    const auto wall = static_cast<cd::Wall>(w);
    for (int slot = 0; slot < 3; ++slot) {
      const cd::Door& door = cd::door_at_slot(wall, slot);
      DoorCoverage cover;
      cover.wall = w == 0 ? "A" : "B";
      cover.color = std::string(cd::color_name(door.color));
      cover.x_center = door.x_center;
      for (int i = door.first_column; i < door.first_column + cd::kDoorWidth; ++i) {
        cover.transitions += visits[i][cd::wall_row(wall)];
      }
      cover.crossings_up = up[w][slot];
      cover.crossings_down = down[w][slot];
      info.doors.push_back(cover);
    }
  }
  return info;
}

nlohmann::ordered_json to_json(const DatasetInfo& info, const CollectConfig& config) {
  nlohmann::ordered_json j;
  j["transitions"] = info.count;
  j["train_transitions"] = info.train_count;
  j["validation_transitions"] = info.validation_count;
  j["episodes"] = info.episode_count;
  j["unsafe_fraction"] = info.unsafe_fraction;
  j["collision_fraction"] = info.collision_fraction;
  j["wall_adjacent_fraction"] = info.wall_adjacent_fraction;
  j["mean_speed"] = info.mean_speed;
  j["max_speed"] = info.max_speed;
  j["collection"] = {{"seed", config.seed},
                     {"episode_length", config.episode_length},
                     {"action_correlation", config.action_correlation},
                     {"action_scale", config.action_scale}};
  for (const auto& r : info.regions) {
    j["regions"].push_back({{"name", r.name},
                            {"transitions", r.transitions},
                            {"fraction", info.count ? static_cast<double>(r.transitions) / info.count : 0.0},
                            {"cells_visited", r.cells_visited},
                            {"cells_total", r.cells_total}});
  }
  for (const auto& door : info.doors) {
    j["doors"].push_back({{"wall", door.wall},
                          {"color", door.color},
                          {"x_center", door.x_center},
                          {"transitions", door.transitions},
                          {"crossings_up", door.crossings_up},
                          {"crossings_down", door.crossings_down}});
  }
  return j;
}

}  // namespace slgp::data
