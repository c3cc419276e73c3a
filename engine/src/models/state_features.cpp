#include "slgp/engine/models/state_features.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <limits>
#include <numbers>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"

namespace slgp::models {
namespace {

constexpr int kMaxRays = 64;
constexpr float kMaxRange = 64.0f;

}  // namespace

void check_feature_config(const FeatureConfig& c) {
  if (c.kind == FeatureKind::kAbsolute) return;
  if (c.rays < 1 || c.rays > kMaxRays) throw Error(fmt::format("features: rays must be 1 to {}, not {}", kMaxRays, c.rays));
  if (!(c.max_range > 0 && c.max_range <= kMaxRange)) {
    throw Error(fmt::format("features: max_range must be in (0, {}] cells, not {}", kMaxRange, c.max_range));
  }
}

namespace {

// Whether (x, y) lies on the grid (false for NaN): outside it is all wall,
// and only then is the cell index a safe cast.
bool inside(int width, int height, float x, float y) {
  return x >= 0 && y >= 0 && x < static_cast<float>(width) && y < static_cast<float>(height);
}

}  // namespace

std::string_view feature_kind_name(FeatureKind kind) {
  return kind == FeatureKind::kAbsolute ? "absolute" : "egocentric";
}

FeatureKind parse_feature_kind(std::string_view name) {
  if (name == "absolute") return FeatureKind::kAbsolute;
  if (name == "egocentric") return FeatureKind::kEgocentric;
  throw Error(fmt::format("unknown feature kind '{}': use absolute or egocentric", name));
}

nlohmann::json to_json(const FeatureConfig& c) {
  return {{"kind", feature_kind_name(c.kind)}, {"rays", c.rays}, {"max_range", c.max_range}};
}

FeatureConfig feature_config_from_json(const nlohmann::json& json) {
  FeatureConfig c;
  try {
    c.kind = parse_feature_kind(json.at("kind").get<std::string>());
    c.rays = json.at("rays").get<int>();
    c.max_range = json.at("max_range").get<float>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("feature configuration: {}", e.what()));
  }
  check_feature_config(c);
  return c;
}

int feature_count(const FeatureConfig& c) { return c.kind == FeatureKind::kAbsolute ? 4 : 4 + c.rays; }

namespace {

// Amanatides–Woo traversal of the cells a ray passes, in order, on a grid
// whose wall cells `is_wall(i, j)` tells (true off the grid).
template <typename IsWall>
float traverse(const IsWall& is_wall, float x, float y, float dx, float dy, float max_range) {
  int i = static_cast<int>(std::floor(x)), j = static_cast<int>(std::floor(y));
  if (is_wall(i, j)) return 0.0f;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const int step_i = dx > 0 ? 1 : -1, step_j = dy > 0 ? 1 : -1;
  const float delta_i = dx != 0 ? std::abs(1.0f / dx) : kInf, delta_j = dy != 0 ? std::abs(1.0f / dy) : kInf;
  float next_i = dx > 0 ? (static_cast<float>(i + 1) - x) * delta_i
                 : dx < 0 ? (x - static_cast<float>(i)) * delta_i
                          : kInf;
  float next_j = dy > 0 ? (static_cast<float>(j + 1) - y) * delta_j
                 : dy < 0 ? (y - static_cast<float>(j)) * delta_j
                          : kInf;
  while (true) {
    const float t = std::min(next_i, next_j);
    if (t >= max_range) return max_range;
    if (next_i < next_j) {
      i += step_i;
      next_i += delta_i;
    } else if (next_j < next_i) {
      j += step_j;
      next_j += delta_j;
    } else {  // through a cell corner: the diagonal neighbour, or either side blocks it
      if (is_wall(i + step_i, j) || is_wall(i, j + step_j)) return t;
      i += step_i;
      j += step_j;
      next_i += delta_i;
      next_j += delta_j;
    }
    if (is_wall(i, j)) return t;
  }
}

}  // namespace

float ray_distance(const maze::Maze& maze, float x, float y, float dx, float dy, float max_range) {
  if (!inside(maze.width(), maze.height(), x, y)) return 0.0f;
  return traverse([&maze](int i, int j) { return maze.is_wall_cell(i, j); }, x, y, dx, dy, max_range);
}

// A copy of the map's wall cells; for every cell, how many free cells
// (itself included) run from it towards +x, +y, -x and -y before a wall cell
// (0 for a wall cell); and the rays' directions. Owns everything it reads, so
// a StateFeatures outlives the Maze it was built from.
struct StateFeatures::Tables {
  explicit Tables(const maze::Maze& maze) : w_(maze.width()), h_(maze.height()) {
    wall_.resize(static_cast<size_t>(w_) * static_cast<size_t>(h_));
    for (int j = 0; j < h_; ++j)
      for (int i = 0; i < w_; ++i) wall_[index(i, j)] = maze.is_wall_cell(i, j) ? 1 : 0;
    for (auto& run : runs_) run.assign(static_cast<size_t>(w_) * static_cast<size_t>(h_), 0);
    for (int j = 0; j < h_; ++j) {
      for (int i = w_ - 1; i >= 0; --i) at(0, i, j) = free(i, j) ? 1 + (i + 1 < w_ ? at(0, i + 1, j) : 0) : 0;
      for (int i = 0; i < w_; ++i) at(2, i, j) = free(i, j) ? 1 + (i > 0 ? at(2, i - 1, j) : 0) : 0;
    }
    for (int i = 0; i < w_; ++i) {
      for (int j = h_ - 1; j >= 0; --j) at(1, i, j) = free(i, j) ? 1 + (j + 1 < h_ ? at(1, i, j + 1) : 0) : 0;
      for (int j = 0; j < h_; ++j) at(3, i, j) = free(i, j) ? 1 + (j > 0 ? at(3, i, j - 1) : 0) : 0;
    }
  }
  // Distance from (x, y) along axis direction d (0 +x, 1 +y, 2 -x, 3 -y) to the first wall cell, capped.
  float distance(int d, float x, float y, float max_range) const {
    if (!inside(w_, h_, x, y)) return 0.0f;
    const int i = static_cast<int>(std::floor(x)), j = static_cast<int>(std::floor(y));
    if (!free(i, j)) return 0.0f;
    const float run = static_cast<float>(at(d, i, j));
    const float to_edge = d == 0 ? static_cast<float>(i + 1) - x
                          : d == 1 ? static_cast<float>(j + 1) - y
                          : d == 2 ? x - static_cast<float>(i)
                                   : y - static_cast<float>(j);
    return std::min(max_range, run - 1.0f + to_edge);
  }

  // Distance along any direction: the grid traversal on the copied cells.
  float traversal(float x, float y, float dx, float dy, float max_range) const {
    if (!inside(w_, h_, x, y)) return 0.0f;
    return traverse([this](int i, int j) { return !free(i, j); }, x, y, dx, dy, max_range);
  }

  size_t index(int i, int j) const { return static_cast<size_t>(j) * static_cast<size_t>(w_) + static_cast<size_t>(i); }
  // Off the grid is wall, as Maze::is_wall_cell says.
  bool free(int i, int j) const { return i >= 0 && j >= 0 && i < w_ && j < h_ && wall_[index(i, j)] == 0; }
  int& at(int d, int i, int j) { return runs_[static_cast<size_t>(d)][index(i, j)]; }
  int at(int d, int i, int j) const { return runs_[static_cast<size_t>(d)][index(i, j)]; }

  int w_, h_;
  std::vector<uint8_t> wall_;
  std::array<std::vector<int>, 4> runs_;
  std::vector<float> dx, dy;  // each ray's unit direction
  std::vector<int> axis;      // the axis direction (0 +x, 1 +y, 2 -x, 3 -y) of an axis-aligned ray, or -1
};


StateFeatures::StateFeatures(const FeatureConfig& config, const maze::Maze& maze) : config_(config) {
  check_feature_config(config);
  if (config.kind == FeatureKind::kAbsolute) return;
  // Axis-aligned rays (+x, +y, -x, -y when rays is a multiple of 4) read the
  // free run of the agent's row or column from the table: O(1) each, the same
  // distance the traversal gives. The others traverse the grid.
  auto tables = std::make_shared<Tables>(maze);
  const size_t rays = static_cast<size_t>(config.rays);
  tables->dx.resize(rays);
  tables->dy.resize(rays);
  tables->axis.assign(rays, -1);
  for (int r = 0; r < config.rays; ++r) {
    const double angle = 2.0 * std::numbers::pi * r / config.rays;
    tables->dx[static_cast<size_t>(r)] = static_cast<float>(std::cos(angle));
    tables->dy[static_cast<size_t>(r)] = static_cast<float>(std::sin(angle));
    if ((4 * r) % config.rays == 0) tables->axis[static_cast<size_t>(r)] = 4 * r / config.rays;
  }
  tables_ = std::move(tables);
}

void StateFeatures::compute(const nn::ConstMatrixRef& states, nn::MatrixRef features) const {
  const int k = count();
  if (states.rows() != 4 || features.rows() != k || features.cols() != states.cols()) {
    throw Error(fmt::format("features: states are ({}, {}) and features ({}, {}); expected (4, n) and ({}, n)",
                            states.rows(), states.cols(), features.rows(), features.cols(), k));
  }
  if (config_.kind == FeatureKind::kAbsolute) {
    features = states;
    return;
  }
  const Tables& t = *tables_;
  for (Eigen::Index c = 0; c < states.cols(); ++c) {
    const float x = states(0, c), y = states(1, c);
    features(0, c) = states(2, c);
    features(1, c) = states(3, c);
    features(2, c) = x - std::floor(x) - 0.5f;
    features(3, c) = y - std::floor(y) - 0.5f;
    for (int r = 0; r < config_.rays; ++r) {
      const size_t i = static_cast<size_t>(r);
      features(4 + r, c) = t.axis[i] >= 0 ? t.distance(t.axis[i], x, y, config_.max_range)
                                          : t.traversal(x, y, t.dx[i], t.dy[i], config_.max_range);
    }
  }
}

void compute_features(const FeatureConfig& config, const maze::Maze& maze, const nn::ConstMatrixRef& states,
                      nn::MatrixRef features) {
  StateFeatures(config, maze).compute(states, features);
}

}  // namespace slgp::models
