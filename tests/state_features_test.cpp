// Egocentric state features (issue 31) on known geometry: ray distances to
// ColorDoor's walls by hand, exact at cell boundaries and corners, the cell
// position, capping, and the same features for the same surroundings on two
// different maps.
#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/models/state_features.h"
#include "slgp/render/assets.h"

namespace slgp::models {
namespace {

const maze::Maze& colordoor() { return maze::bundled_colordoor(); }

TEST(StateFeatures, RayDistancesByHand) {
  const maze::Maze& m = colordoor();
  // Wall A is row 6 with doors at columns 2-4, 8-10, 14-16; the border is row 0 and column 0.
  EXPECT_FLOAT_EQ(ray_distance(m, 9.5f, 3.5f, 0, -1, 10), 2.5f) << "down to the border row 0";
  EXPECT_FLOAT_EQ(ray_distance(m, 5.5f, 5.5f, 0, 1, 10), 0.5f) << "up into wall A's post at column 5";
  EXPECT_FLOAT_EQ(ray_distance(m, 3.5f, 5.5f, 0, 1, 4), 4.0f) << "up through the green door, capped";
  EXPECT_FLOAT_EQ(ray_distance(m, 3.25f, 2.5f, -1, 0, 10), 2.25f) << "left to the border column 0";
  const float s = std::sqrt(0.5f);
  EXPECT_NEAR(ray_distance(m, 5.3f, 5.5f, s, s, 10), 0.5f * std::sqrt(2.0f), 1e-5f) << "diagonal into the post";
  // Exactly through a corner: the corner between the post (5, 6) and free cells counts as blocked.
  EXPECT_NEAR(ray_distance(m, 4.5f, 5.5f, s, s, 10), 0.5f * std::sqrt(2.0f), 1e-5f);
  EXPECT_EQ(ray_distance(m, 0.5f, 0.5f, 1, 0, 10), 0.0f) << "inside a wall cell";
  // A world model's prediction may leave the grid or be NaN: no distance, and no undefined cast.
  for (const float bad : {std::nanf(""), -3.0f, 1e30f, -1e30f}) {
    EXPECT_EQ(ray_distance(m, bad, 5.5f, 1, 0, 10), 0.0f) << bad;
    EXPECT_EQ(ray_distance(m, 5.5f, bad, 0, 1, 10), 0.0f) << bad;
    nn::Matrix states(4, 1), features(12, 1);
    states << bad, 5.5f, 0, 0;
    compute_features(FeatureConfig{FeatureKind::kEgocentric, 8, 4.0f}, m, states, features);
    for (int r = 0; r < 8; ++r) EXPECT_EQ(features(4 + r, 0), 0.0f) << bad << " ray " << r;
  }
}

TEST(StateFeatures, EgocentricLayoutAndCellPosition) {
  const FeatureConfig config{FeatureKind::kEgocentric, 4, 3.0f};
  ASSERT_EQ(feature_count(config), 8);
  nn::Matrix states(4, 1), features(8, 1);
  states << 5.25f, 5.75f, 0.5f, -1.0f;
  compute_features(config, colordoor(), states, features);
  EXPECT_FLOAT_EQ(features(0, 0), 0.5f);
  EXPECT_FLOAT_EQ(features(1, 0), -1.0f);
  EXPECT_FLOAT_EQ(features(2, 0), -0.25f);
  EXPECT_FLOAT_EQ(features(3, 0), 0.25f);
  // Rays +x, +y, -x, -y from (5.25, 5.75): free to the right (capped), the post above,
  // the green door's cells to the left are free in row 5 (capped), the border below.
  EXPECT_FLOAT_EQ(features(4, 0), 3.0f);
  EXPECT_FLOAT_EQ(features(5, 0), 0.25f);
  EXPECT_FLOAT_EQ(features(6, 0), 3.0f);
  EXPECT_FLOAT_EQ(features(7, 0), 3.0f) << "4.75 to the border, capped";
  const FeatureConfig absolute;
  nn::Matrix same(4, 1);
  compute_features(absolute, colordoor(), states, same);
  EXPECT_EQ(same, states) << "absolute features are the state";
}

TEST(StateFeatures, SameSurroundingsSameFeaturesOnAnotherMap) {
  // Another map with the same bottom-left border corner reads the same there.
  const maze::Maze& a = colordoor();
  const maze::Maze b = maze::Maze::parse(
      "slgp-map 1\nname small\npalette green\nstart 1 6 1 3\ngoal 1 6 4 6\ngrid\n"
      "#######\n#.....#\n#.....#\n##ggg##\n#.....#\n#.....#\n#######\n",
      "test");
  const FeatureConfig config{FeatureKind::kEgocentric, 8, 2.0f};
  nn::Matrix sa(4, 1), sb(4, 1), fa(12, 1), fb(12, 1);
  sa << 1.5f, 1.5f, 0.2f, 0.1f;  // ColorDoor: one cell from the bottom-left border corner
  sb << 1.5f, 1.5f, 0.2f, 0.1f;  // a 7 x 7 map: the same corner
  compute_features(config, a, sa, fa);
  compute_features(config, b, sb, fb);
  for (int r : {3, 4, 5}) EXPECT_FLOAT_EQ(fa(4 + r, 0), fb(4 + r, 0)) << "ray " << r << " towards the corner";
  EXPECT_FLOAT_EQ(fa(4 + 4, 0), 0.5f) << "-x ray to the border column";
}

TEST(StateFeatures, TheAxisTableGivesTheTraversalsDistances) {
  // compute_features reads axis-aligned rays from a table of free runs; every
  // ray must equal the grid traversal, over many points of a three-wall map.
  const maze::Maze m = maze::Maze::load(render::find_asset("maps/three-walls.map").string());
  const FeatureConfig config{FeatureKind::kEgocentric, 8, 6.0f};
  const int n = 2000;
  nn::Matrix states(4, n), features(12, n);
  for (int c = 0; c < n; ++c) {
    states(0, c) = 0.05f + static_cast<float>(m.width() - 0.1) * static_cast<float>((c * 37) % 1000) / 1000.0f;
    states(1, c) = 0.05f + static_cast<float>(m.height() - 0.1) * static_cast<float>((c * 91) % 997) / 997.0f;
    states(2, c) = states(3, c) = 0;
  }
  compute_features(config, m, states, features);
  int checked = 0;
  for (int c = 0; c < n; ++c) {
    for (int r = 0; r < 8; ++r) {
      const double angle = 2.0 * std::numbers::pi * r / 8;
      const float expected = ray_distance(m, states(0, c), states(1, c), static_cast<float>(std::cos(angle)),
                                          static_cast<float>(std::sin(angle)), 6.0f);
      ASSERT_NEAR(features(4 + r, c), expected, 1e-4f) << "ray " << r << " at " << states(0, c) << ", " << states(1, c);
      checked += expected > 0 && expected < 6.0f;
    }
  }
  EXPECT_GT(checked, n) << "most rays end at a wall inside the range";
}

TEST(StateFeatures, BadConfigurationsAndShapesAreClearErrors) {
  nn::Matrix states(4, 2), wrong(5, 2);
  states.setConstant(3.5f);
  EXPECT_THROW(compute_features(FeatureConfig{FeatureKind::kEgocentric, 0, 4.0f}, colordoor(), states, wrong), Error);
  EXPECT_THROW(compute_features(FeatureConfig{FeatureKind::kEgocentric, 8, 4.0f}, colordoor(), states, wrong), Error);
  EXPECT_THROW(parse_feature_kind("polar"), Error);
  const FeatureConfig c{FeatureKind::kEgocentric, 16, 6.0f};
  EXPECT_EQ(feature_config_from_json(to_json(c)), c);
  nlohmann::json bad = to_json(c);
  bad["max_range"] = -1;
  EXPECT_THROW(feature_config_from_json(bad), Error);
}

}  // namespace
}  // namespace slgp::models
