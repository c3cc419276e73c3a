#include "slgp/engine/language/demonstrations.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"
#include "slgp/engine/rng.h"

namespace slgp::language {

namespace cd = colordoor;

nlohmann::json to_json(const DemonstrationConfig& c) {
  return {{"per_route", c.per_route},
          {"waypoint_jitter", c.waypoint_jitter},
          {"action_noise", c.action_noise},
          {"max_steps", c.max_steps}};
}

std::array<float, 2> position_signature(const std::vector<cd::State>& path) {
  std::array<float, 2> signature = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::quiet_NaN()};
  for (size_t i = 1; i < path.size(); ++i) {
    const cd::State& p = path[i - 1];
    const cd::State& n = path[i];
    for (int w = 0; w < 2; ++w) {
      const float line = cd::wall_row(static_cast<cd::Wall>(w)) + 0.5f;
      if (p.y < line && n.y >= line) {
        const float t = (line - p.y) / (n.y - p.y);
        signature[static_cast<size_t>(w)] = p.x + t * (n.x - p.x);
      }
    }
  }
  return signature;
}

std::vector<Demonstration> make_demonstrations(const DemonstrationConfig& config, uint64_t seed) {
  std::vector<Demonstration> demos;
  for (int route = 0; route < cd::kNumRoutes; ++route) {
    const float xa = cd::door_with_color(cd::Wall::kA, cd::route_color_a(route)).x_center;
    const float xb = cd::door_with_color(cd::Wall::kB, cd::route_color_b(route)).x_center;
    for (int k = 0; k < config.per_route; ++k) {
      Rng rng = Rng::stream(seed, static_cast<uint64_t>(route * config.per_route + k));
      const float j = config.waypoint_jitter;
      auto jitter = [&] { return rng.uniform(-j, j); };
      cd::State s{rng.uniform(cd::kStartRegion.x_min, cd::kStartRegion.x_max),
                  rng.uniform(cd::kStartRegion.y_min, cd::kStartRegion.y_max), 0.0f, 0.0f};
      // Line up below door A, go up through it to the middle room, across to
      // below door B, up through it into the top room.
      const float ax = xa + jitter(), bx = xb + jitter();
      const std::array<std::array<float, 2>, 4> waypoints = {
          {{ax, 3.5f}, {ax + jitter() * 0.5f, 9.5f}, {bx, 9.5f}, {bx + jitter() * 0.5f, 15.5f}}};
      Demonstration d;
      d.route = route;
      d.path.push_back(s);
      cd::RouteTracker tracker;
      for (const auto& [wx, wy] : waypoints) {
        while (d.steps < config.max_steps && std::hypot(s.x - wx, s.y - wy) >= 0.25f) {
          const cd::Action a{
              std::clamp(1.5f * (wx - s.x) - 3.0f * s.vx + config.action_noise * rng.normal(), -1.0f, 1.0f),
              std::clamp(1.5f * (wy - s.y) - 3.0f * s.vy + config.action_noise * rng.normal(), -1.0f, 1.0f)};
          const cd::State next = cd::step(s, a).next;
          tracker.observe(s, next);
          s = next;
          d.path.push_back(s);
          ++d.steps;
        }
      }
      d.route_taken = tracker.route();
      d.signature = position_signature(d.path);
      demos.push_back(std::move(d));
    }
  }
  return demos;
}

Prototypes route_prototypes(const std::vector<Demonstration>& demonstrations) {
  Prototypes p;
  p.centroids = nn::Matrix::Zero(2, cd::kNumRoutes);
  p.spread = nn::Matrix::Zero(2, cd::kNumRoutes);
  nn::Matrix sum2 = nn::Matrix::Zero(2, cd::kNumRoutes);
  for (const Demonstration& d : demonstrations) {
    if (d.route_taken != d.route || std::isnan(d.signature[0]) || std::isnan(d.signature[1])) {
      ++p.discarded;
      continue;
    }
    const auto r = static_cast<Eigen::Index>(d.route);
    ++p.count[static_cast<size_t>(d.route)];
    for (int k = 0; k < 2; ++k) {
      p.centroids(k, r) += d.signature[static_cast<size_t>(k)];
      sum2(k, r) += d.signature[static_cast<size_t>(k)] * d.signature[static_cast<size_t>(k)];
    }
  }
  for (int r = 0; r < cd::kNumRoutes; ++r) {
    const int n = p.count[static_cast<size_t>(r)];
    if (n == 0) throw Error(fmt::format("no usable demonstration of route {}; raise the demonstrations per route", r));
    p.centroids.col(r) /= static_cast<float>(n);
    for (int k = 0; k < 2; ++k) {
      const float variance = sum2(k, r) / static_cast<float>(n) - p.centroids(k, r) * p.centroids(k, r);
      p.spread(k, r) = std::sqrt(std::max(0.0f, variance));
    }
  }
  return p;
}

nlohmann::json to_json(const Prototypes& p) {
  nlohmann::json routes = nlohmann::json::array();
  for (int r = 0; r < cd::kNumRoutes; ++r) {
    routes.push_back({{"route", r},
                      {"doors", {cd::color_name(cd::route_color_a(r)), cd::color_name(cd::route_color_b(r))}},
                      {"centroid", {p.centroids(0, r), p.centroids(1, r)}},
                      {"spread", {p.spread(0, r), p.spread(1, r)}},
                      {"demonstrations", p.count[static_cast<size_t>(r)]}});
  }
  return {{"routes", routes}, {"discarded", p.discarded}};
}

}  // namespace slgp::language
