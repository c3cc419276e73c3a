#include "slgp/data/dataset_info.h"

#include <algorithm>
#include <cmath>

#include "slgp/engine/maze.h"

namespace slgp::data {

DatasetInfo summarize(const Dataset& d) { return summarize(d, maze::bundled_colordoor()); }

DatasetInfo summarize(const Dataset& d, const maze::Maze& m) {
  DatasetInfo info;
  info.count = d.size();
  info.train_count = d.train_count;
  info.validation_count = d.validation_count();
  info.episode_count = d.episode_count;

  const size_t walls = m.walls().size();
  std::vector<int64_t> visits(static_cast<size_t>(m.width() * m.height()), 0);  // [j * width + i]
  auto visits_at = [&](int i, int j) -> int64_t& { return visits[static_cast<size_t>(j * m.width() + i)]; };
  std::vector<std::vector<int64_t>> up(walls), down(walls);
  for (size_t w = 0; w < walls; ++w) {
    up[w].assign(m.walls()[w].doors.size(), 0);
    down[w].assign(m.walls()[w].doors.size(), 0);
  }
  int64_t unsafe = 0, collisions = 0, wall_adjacent = 0;
  double speed_sum = 0, speed_max = 0;
  for (int64_t k = 0; k < info.count; ++k) {
    const float* s = &d.state[k * 4];
    const float* n = &d.next_state[k * 4];
    ++visits_at(m.cell_x(s[0]), m.cell_y(s[1]));
    unsafe += d.safe[k] == 0;
    collisions += d.collision[k] != 0;
    wall_adjacent += m.position_is_wall_adjacent(n[0], n[1]);
    const double speed = std::hypot(s[2], s[3]);
    speed_sum += speed;
    speed_max = std::max(speed_max, speed);
    for (size_t w = 0; w < walls; ++w) {
      const float line = static_cast<float>(m.walls()[w].row) + 0.5f;
      const bool crosses_up = s[1] < line && n[1] >= line;
      const bool crosses_down = s[1] >= line && n[1] < line;
      if (!crosses_up && !crosses_down) continue;
      const int slot = m.door_slot_at_x(static_cast<int>(w), 0.5f * (s[0] + n[0]));
      if (slot < 0) continue;
      (crosses_up ? up : down)[w][static_cast<size_t>(slot)] += 1;
    }
  }
  if (info.count > 0) {
    info.unsafe_fraction = static_cast<double>(unsafe) / info.count;
    info.collision_fraction = static_cast<double>(collisions) / info.count;
    info.wall_adjacent_fraction = static_cast<double>(wall_adjacent) / info.count;
    info.mean_speed = speed_sum / info.count;
  }
  info.max_speed = speed_max;

  // The rooms from the bottom up, then each wall's door cells.
  std::vector<std::string> names;
  for (int j = 1; j < m.height() - 1; ++j) {
    for (int i = 1; i < m.width() - 1; ++i) {
      if (m.is_wall_cell(i, j) || m.door_color_at(i, j) >= 0) continue;
      const std::string name = m.region_at(i, j);
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  }
  for (size_t w = 0; w < walls; ++w) names.push_back("wall " + maze::Maze::wall_name(static_cast<int>(w)) + " doors");
  for (const std::string& name : names) {
    RegionCoverage cover;
    cover.name = name;
    for (int i = 0; i < m.width(); ++i) {
      for (int j = 0; j < m.height(); ++j) {
        if (m.region_at(i, j) != name) continue;
        ++cover.cells_total;
        cover.transitions += visits_at(i, j);
        cover.cells_visited += visits_at(i, j) > 0;
      }
    }
    info.regions.push_back(cover);
  }
  for (size_t w = 0; w < walls; ++w) {
    const maze::Wall& wall = m.walls()[w];
    for (const maze::Door& door : wall.doors) {
      DoorCoverage cover;
      cover.wall = maze::Maze::wall_name(static_cast<int>(w));
      cover.color = m.palette()[static_cast<size_t>(door.color)];
      cover.x_center = door.x_center();
      for (int i = door.first_column; i < door.first_column + door.width; ++i) cover.transitions += visits_at(i, wall.row);
      cover.crossings_up = up[w][static_cast<size_t>(door.slot)];
      cover.crossings_down = down[w][static_cast<size_t>(door.slot)];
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
