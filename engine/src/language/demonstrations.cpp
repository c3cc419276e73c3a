#include "slgp/engine/language/demonstrations.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"
#include "slgp/engine/planner/route_field.h"
#include "slgp/engine/rng.h"

namespace slgp::language {

nlohmann::json to_json(const DemonstrationConfig& c) {
  return {{"per_route", c.per_route},
          {"waypoint_jitter", c.waypoint_jitter},
          {"action_noise", c.action_noise},
          {"max_steps", c.max_steps}};
}

std::vector<float> position_signature(const std::vector<maze::State>& path, const maze::Maze& maze) {
  std::vector<float> signature(static_cast<size_t>(maze.wall_count()), std::numeric_limits<float>::quiet_NaN());
  for (size_t i = 1; i < path.size(); ++i) {
    const maze::State& p = path[i - 1];
    const maze::State& n = path[i];
    for (size_t w = 0; w < signature.size(); ++w) {
      const float line = static_cast<float>(maze.walls()[w].row) + 0.5f;
      if (p.y < line && n.y >= line) {
        const float t = (line - p.y) / (n.y - p.y);
        signature[w] = p.x + t * (n.x - p.x);
      }
    }
  }
  return signature;
}

namespace {

// The y of the middle of the room below wall w (w = walls: the top room).
float room_center_below(const maze::Maze& maze, size_t w) {
  const auto& walls = maze.walls();
  const int floor = w == 0 ? 0 : walls[w - 1].row;
  const int ceiling = w < walls.size() ? walls[w].row : maze.height() - 1;
  return 0.5f * static_cast<float>(floor + 1 + ceiling);
}

// Whether cell (i, j) stops a demonstration of the route whose door slots are
// `slots`: a wall cell, or a door cell of another door than the route's.
bool closed_for(const maze::Maze& maze, const std::vector<int>& slots, int i, int j) {
  if (maze.is_wall_cell(i, j)) return true;
  if (maze.door_color_at(i, j) < 0) return false;
  for (int w = 0; w < maze.wall_count(); ++w) {
    if (maze.walls()[static_cast<size_t>(w)].row == j)
      return maze.door_slot_at_x(w, static_cast<float>(i) + 0.5f) != slots[static_cast<size_t>(w)];
  }
  return false;
}

// Whether the agent's disc, widened by `margin`, overlaps no cell closed to the
// route anywhere on the segment from (x0, y0) to (x1, y1) (checked every 0.2 cells).
bool segment_clear(const maze::Maze& maze, const std::vector<int>& slots, float x0, float y0, float x1, float y1,
                   float margin) {
  const float reach = maze.physics().radius + margin;
  const int samples = 1 + static_cast<int>(std::hypot(x1 - x0, y1 - y0) / 0.2f);
  for (int k = 0; k <= samples; ++k) {
    const float t = static_cast<float>(k) / static_cast<float>(samples);
    const float x = x0 + t * (x1 - x0), y = y0 + t * (y1 - y0);
    for (int i = maze.cell_x(x - reach); i <= maze.cell_x(x + reach); ++i) {
      for (int j = maze.cell_y(y - reach); j <= maze.cell_y(y + reach); ++j) {
        if (!closed_for(maze, slots, i, j)) continue;
        const float dx = std::max({static_cast<float>(i) - x, 0.0f, x - static_cast<float>(i + 1)});
        const float dy = std::max({static_cast<float>(j) - y, 0.0f, y - static_cast<float>(j + 1)});
        if (dx * dx + dy * dy < reach * reach) return false;
      }
    }
  }
  return true;
}

// Where the route field falls fastest within `radius` of (x, y), among the points
// the disc reaches on a straight line: the point the controller heads for when a
// straight line to the waypoint is blocked.
std::array<float, 2> downhill(const maze::Maze& maze, const std::vector<int>& slots, const planner::RouteField& field,
                              float x, float y, float radius) {
  std::array<float, 2> best{x, y};
  float lowest = field(x, y);
  constexpr int kDirections = 24;
  for (int k = 0; k < kDirections; ++k) {
    const float angle = 2.0f * static_cast<float>(M_PI) * static_cast<float>(k) / kDirections;
    const float px = x + radius * std::cos(angle), py = y + radius * std::sin(angle);
    const float value = field(px, py);
    if (value < lowest && segment_clear(maze, slots, x, y, px, py, 0.02f)) {
      lowest = value;
      best = {px, py};
    }
  }
  return best;
}

// One demonstration of `route`: line up below each door, go up through it to
// the middle of the next room, on to the next wall's door. Where a straight
// line to the next waypoint would touch a wall or a pillar, the controller
// follows the route field (the map's path through the route's doors, away from
// wall-adjacent cells) until the line is clear; a waypoint inside or beside an
// obstacle is passed over.
Demonstration demonstrate(const DemonstrationConfig& config, const maze::Maze& maze, int route, Rng& rng) {
  const std::vector<int> slots = maze.route_slots(route);
  const float j = config.waypoint_jitter;
  auto jitter = [&] { return rng.uniform(-j, j); };
  const maze::Region& start = maze.start();
  maze::State s{rng.uniform(start.x_min, start.x_max), rng.uniform(start.y_min, start.y_max), 0.0f, 0.0f};
  std::vector<float> door_x(slots.size());
  for (size_t w = 0; w < slots.size(); ++w) door_x[w] = maze.door(static_cast<int>(w), slots[w]).x_center() + jitter();
  std::vector<std::array<float, 2>> waypoints;
  for (size_t w = 0; w < slots.size(); ++w) {
    waypoints.push_back({door_x[w], room_center_below(maze, w)});
    waypoints.push_back({door_x[w] + jitter() * 0.5f, room_center_below(maze, w + 1)});
  }
  Demonstration d;
  d.route = route;
  d.path.push_back(s);
  maze::RouteTracker tracker(maze);
  constexpr float kMargin = 0.3f;  // cells of room kept between the disc and a wall on a straight leg
  std::optional<planner::RouteField> field;  // made on the first blocked leg: to the last waypoint, through the route's doors
  for (size_t k = 0; k < waypoints.size(); ++k) {
    const auto [wx, wy] = waypoints[k];
    if (k + 1 < waypoints.size() && !segment_clear(maze, slots, wx, wy, wx, wy, kMargin)) continue;
    while (d.steps < config.max_steps && std::hypot(s.x - wx, s.y - wy) >= 0.25f) {
      float tx = wx, ty = wy;
      if (!segment_clear(maze, slots, s.x, s.y, wx, wy, kMargin)) {
        if (!field) field.emplace(maze, waypoints.back()[0], waypoints.back()[1], slots);
        const std::array<float, 2> next = downhill(maze, slots, *field, s.x, s.y, 0.75f);
        tx = next[0];
        ty = next[1];
      }
      const maze::Action a{
          std::clamp(1.5f * (tx - s.x) - 3.0f * s.vx + config.action_noise * rng.normal(), -1.0f, 1.0f),
          std::clamp(1.5f * (ty - s.y) - 3.0f * s.vy + config.action_noise * rng.normal(), -1.0f, 1.0f)};
      const maze::State next = maze.step(s, a).next;
      tracker.observe(s, next);
      s = next;
      d.path.push_back(s);
      ++d.steps;
    }
  }
  d.route_taken = tracker.route();
  d.signature = position_signature(d.path, maze);
  return d;
}

}  // namespace

std::vector<Demonstration> make_demonstrations(const DemonstrationConfig& config, uint64_t seed,
                                               const maze::Maze& maze) {
  std::vector<Demonstration> demos;
  for (int route = 0; route < maze.route_count(); ++route) {
    for (int k = 0; k < config.per_route; ++k) {
      Rng rng = Rng::stream(seed, static_cast<uint64_t>(route * config.per_route + k));
      demos.push_back(demonstrate(config, maze, route, rng));
    }
  }
  return demos;
}

Prototypes route_prototypes(const std::vector<Demonstration>& demonstrations, const maze::Maze& maze) {
  const Eigen::Index walls = maze.wall_count(), routes = maze.route_count();
  Prototypes p;
  p.centroids = nn::Matrix::Zero(walls, routes);
  p.spread = nn::Matrix::Zero(walls, routes);
  p.count.assign(static_cast<size_t>(routes), 0);
  nn::Matrix sum2 = nn::Matrix::Zero(walls, routes);
  for (const Demonstration& d : demonstrations) {
    const bool crossed = static_cast<Eigen::Index>(d.signature.size()) == walls &&
                         std::none_of(d.signature.begin(), d.signature.end(), [](float x) { return std::isnan(x); });
    if (d.route_taken != d.route || !crossed) {
      ++p.discarded;
      continue;
    }
    const auto r = static_cast<Eigen::Index>(d.route);
    ++p.count[static_cast<size_t>(d.route)];
    for (Eigen::Index k = 0; k < walls; ++k) {
      p.centroids(k, r) += d.signature[static_cast<size_t>(k)];
      sum2(k, r) += d.signature[static_cast<size_t>(k)] * d.signature[static_cast<size_t>(k)];
    }
  }
  for (Eigen::Index r = 0; r < routes; ++r) {
    const int n = p.count[static_cast<size_t>(r)];
    if (n == 0) throw Error(fmt::format("no usable demonstration of route {}; raise the demonstrations per route", r));
    p.centroids.col(r) /= static_cast<float>(n);
    for (Eigen::Index k = 0; k < walls; ++k) {
      const float variance = sum2(k, r) / static_cast<float>(n) - p.centroids(k, r) * p.centroids(k, r);
      p.spread(k, r) = std::sqrt(std::max(0.0f, variance));
    }
  }
  return p;
}

nlohmann::json to_json(const Prototypes& p, const maze::Maze& maze) {
  nlohmann::json routes = nlohmann::json::array();
  for (int r = 0; r < maze.route_count(); ++r) {
    std::vector<std::string> doors;
    for (const int color : maze.route_colors(r)) doors.push_back(maze.palette()[static_cast<size_t>(color)]);
    const auto column = [&](const nn::Matrix& m) {
      return std::vector<float>(m.col(r).data(), m.col(r).data() + m.rows());
    };
    routes.push_back({{"route", r},
                      {"doors", doors},
                      {"centroid", column(p.centroids)},
                      {"spread", column(p.spread)},
                      {"demonstrations", p.count[static_cast<size_t>(r)]}});
  }
  return {{"routes", routes}, {"discarded", p.discarded}};
}

}  // namespace slgp::language
