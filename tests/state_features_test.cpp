// Egocentric state features (issue 31) on known geometry: ray distances to
// ColorDoor's walls by hand, exact at cell boundaries and corners, the cell
// position, capping, and the same features for the same surroundings on two
// different maps.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/models/state_features.h"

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
