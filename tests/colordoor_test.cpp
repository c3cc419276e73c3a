// Pins the ColorDoor physics and geometry of SPEC §2.
#include "slgp/engine/colordoor.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.h"

namespace slgp::colordoor {
namespace {

using test::kPhysicsTolerance;

TEST(Geometry, DoorColoursPerWall) {
  EXPECT_FLOAT_EQ(door_with_color(Wall::kA, Color::kGreen).x_center, 3.5f);
  EXPECT_FLOAT_EQ(door_with_color(Wall::kA, Color::kBlue).x_center, 9.5f);
  EXPECT_FLOAT_EQ(door_with_color(Wall::kA, Color::kRed).x_center, 15.5f);
  EXPECT_FLOAT_EQ(door_with_color(Wall::kB, Color::kRed).x_center, 3.5f);
  EXPECT_FLOAT_EQ(door_with_color(Wall::kB, Color::kGreen).x_center, 9.5f);
  EXPECT_FLOAT_EQ(door_with_color(Wall::kB, Color::kBlue).x_center, 15.5f);
}

TEST(Geometry, WallCellsAndDoors) {
  for (int i = 0; i < kGridSize; ++i) {
    EXPECT_TRUE(is_wall_cell(i, 0));
    EXPECT_TRUE(is_wall_cell(i, 18));
    EXPECT_TRUE(is_wall_cell(0, i));
    EXPECT_TRUE(is_wall_cell(18, i));
    const bool door = (i >= 2 && i <= 4) || (i >= 8 && i <= 10) || (i >= 14 && i <= 16);
    EXPECT_EQ(is_wall_cell(i, kWallARow), !door) << "column " << i;
    EXPECT_EQ(is_wall_cell(i, kWallBRow), !door) << "column " << i;
  }
  int free_cells = 0;
  for (int i = 0; i < kGridSize; ++i)
    for (int j = 0; j < kGridSize; ++j) free_cells += !is_wall_cell(i, j);
  EXPECT_EQ(free_cells, 3 * 17 * 5 + 2 * 9);
}

TEST(Geometry, WallAdjacentCells) {
  EXPECT_TRUE(is_wall_adjacent_cell(1, 1));
  EXPECT_TRUE(is_wall_adjacent_cell(9, 1));
  EXPECT_TRUE(is_wall_adjacent_cell(2, 5));   // diagonal to wall cell (1, 6)
  EXPECT_TRUE(is_wall_adjacent_cell(2, 6));   // door edge column
  EXPECT_FALSE(is_wall_adjacent_cell(9, 3));  // room interior
  EXPECT_FALSE(is_wall_adjacent_cell(0, 0));  // wall cells are not "free and adjacent"
  // The door-centre column is safe all the way through each door.
  for (float x : {3.5f, 9.5f, 15.5f}) {
    for (float y = 4.0f; y <= 8.0f; y += 0.05f) EXPECT_FALSE(position_is_wall_adjacent(x, y)) << x << "," << y;
    for (float y = 10.0f; y <= 14.0f; y += 0.05f) EXPECT_FALSE(position_is_wall_adjacent(x, y)) << x << "," << y;
  }
}

TEST(Geometry, RouteIds) {
  EXPECT_EQ(route_id(Color::kGreen, Color::kGreen), 0);
  EXPECT_EQ(route_id(Color::kGreen, Color::kBlue), 1);
  EXPECT_EQ(route_id(Color::kRed, Color::kRed), 8);
  for (int r = 0; r < kNumRoutes; ++r) EXPECT_EQ(route_id(route_color_a(r), route_color_b(r)), r);
}

TEST(Dynamics, DampingAndTopSpeed) {
  // Kinematics away from walls: re-centre the position each step, keep velocity.
  State s{9.5f, 3.5f, 0, 0};
  for (int t = 0; t < 400; ++t) {
    const float expected = kDamping * s.vx + kActionGain * 1.0f;
    s = step(s, {1.0f, 0.0f}).next;
    ASSERT_NEAR(s.vx, expected, kPhysicsTolerance);
    s.x = 9.5f;
  }
  EXPECT_NEAR(s.vx, 2.0f, 1e-4f);
  EXPECT_NEAR(kTopSpeed, 2.0f, 1e-6f);
  // With no action the velocity decays by 0.95 a step and the position integrates v' dt.
  const StepResult r = step({9.5f, 3.5f, 1.0f, -0.5f}, {0.0f, 0.0f});
  EXPECT_NEAR(r.next.vx, 0.95f, kPhysicsTolerance);
  EXPECT_NEAR(r.next.vy, -0.475f, kPhysicsTolerance);
  EXPECT_NEAR(r.next.x, 9.5f + 0.095f, kPhysicsTolerance);
  EXPECT_NEAR(r.next.y, 3.5f - 0.0475f, kPhysicsTolerance);
  EXPECT_FALSE(r.collision);
}

TEST(Dynamics, ActionsAreClipped) {
  const State s{9.5f, 3.5f, 0.3f, 0.2f};
  const StepResult big = step(s, {5.0f, -7.0f});
  const StepResult unit = step(s, {1.0f, -1.0f});
  EXPECT_EQ(big.next.vx, unit.next.vx);
  EXPECT_EQ(big.next.vy, unit.next.vy);
}

TEST(Dynamics, SlidesAlongAWall) {
  // Just above the bottom border, pushing down and right: y held, vy zeroed, x moves.
  const State s{9.5f, 1.21f, 1.0f, -1.0f};
  const StepResult r = step(s, {1.0f, -1.0f});
  EXPECT_TRUE(r.collision);
  EXPECT_FALSE(r.safe);
  EXPECT_EQ(r.next.y, s.y);
  EXPECT_EQ(r.next.vy, 0.0f);
  EXPECT_NEAR(r.next.vx, 1.05f, kPhysicsTolerance);
  EXPECT_NEAR(r.next.x, s.x + 0.105f, kPhysicsTolerance);
  EXPECT_FALSE(disc_overlaps_wall(r.next.x, r.next.y));
}

TEST(Dynamics, NoTunnellingAtTopSpeedFromAnyAngle) {
  // From several starting points, drive at top speed in every direction for
  // long enough to hit walls many times; the disc must never overlap a wall
  // and must never leave its room except through a door.
  const std::vector<State> starts = {{9.5f, 3.0f, 0, 0}, {6.0f, 9.0f, 0, 0}, {12.0f, 15.0f, 0, 0},
                                     {5.9f, 4.5f, 0, 0}, {11.1f, 7.5f, 0, 0}};
  for (const State& start : starts) {
    for (int degree = 0; degree < 360; degree += 3) {
      const float angle = static_cast<float>(degree) * static_cast<float>(M_PI) / 180.0f;
      const Action a{std::cos(angle), std::sin(angle)};
      State s{start.x, start.y, kTopSpeed * a.ax, kTopSpeed * a.ay};
      for (int t = 0; t < 300; ++t) {
        const State before = s;
        s = step(s, a).next;
        ASSERT_FALSE(disc_overlaps_wall(s.x, s.y)) << "start " << start.x << "," << start.y << " angle " << degree;
        ASSERT_FALSE(is_wall_cell(cell_of(s.x), cell_of(s.y)));
        ASSERT_LE(std::abs(s.x - before.x), 0.1f * std::sqrt(2.0f) * kTopSpeed + kPhysicsTolerance);
        // Crossing a wall row is only possible inside a door's columns.
        for (int row : {kWallARow, kWallBRow}) {
          if ((before.y < row) != (s.y < row) || (before.y < row + 1) != (s.y < row + 1)) {
            ASSERT_GE(door_slot_at_x(s.x), 0) << "crossed row " << row << " at x = " << s.x;
          }
        }
      }
    }
  }
}

TEST(Dynamics, BatchedStepEqualsScalarStep) {
  std::vector<float> x = {3.5f, 9.5f, 1.21f, 15.0f}, y = {4.5f, 1.21f, 9.0f, 16.7f};
  std::vector<float> vx = {0.0f, 1.0f, -2.0f, 0.5f}, vy = {1.0f, -1.0f, 0.0f, 2.0f};
  std::vector<float> ax = {0.3f, 1.0f, -1.0f, 0.0f}, ay = {1.0f, -1.0f, 0.5f, 1.0f};
  std::vector<State> expected;
  for (size_t k = 0; k < x.size(); ++k) expected.push_back(step({x[k], y[k], vx[k], vy[k]}, {ax[k], ay[k]}).next);
  std::vector<uint8_t> collision(x.size()), safe(x.size());
  step_batch({x, y, vx, vy}, ax, ay, collision, safe);
  for (size_t k = 0; k < x.size(); ++k) {
    EXPECT_EQ(x[k], expected[k].x);
    EXPECT_EQ(y[k], expected[k].y);
    EXPECT_EQ(vx[k], expected[k].vx);
    EXPECT_EQ(vy[k], expected[k].vy);
  }
  EXPECT_EQ(collision[2], 1);  // the third agent runs into the left border
}

TEST(Safety, LabelIsCollisionOrWallAdjacentNextCell) {
  // Open room: safe.
  EXPECT_TRUE(step({9.5f, 3.5f, 0, 0}, {0, 0}).safe);
  // Ending in a wall-adjacent cell without collision: unsafe.
  const StepResult near = step({9.5f, 2.05f, 0, -0.8f}, {0, 0});
  EXPECT_FALSE(near.collision);
  EXPECT_FALSE(near.safe);
  // The straight path up the door-centre column x = 3.5 is safe throughout.
  State s{3.5f, 3.0f, 0, 0};
  int steps = 0;
  while (s.y < 15.5f && steps < 400) {
    const StepResult r = step(s, {0.0f, 1.0f});
    ASSERT_FALSE(r.collision) << "y = " << s.y;
    ASSERT_TRUE(r.safe) << "y = " << s.y;
    s = r.next;
    ++steps;
  }
  EXPECT_GE(s.y, 15.5f);
}

// Drives the agent through waypoints with a PD controller in the simulator.
State drive(State s, const std::vector<std::array<float, 2>>& waypoints, RouteTracker& tracker) {
  for (const auto& [wx, wy] : waypoints) {
    for (int t = 0; t < 800; ++t) {
      if (std::hypot(s.x - wx, s.y - wy) < 0.15f) break;
      const Action a{std::clamp(1.5f * (wx - s.x) - 3.0f * s.vx, -1.0f, 1.0f),
                     std::clamp(1.5f * (wy - s.y) - 3.0f * s.vy, -1.0f, 1.0f)};
      const State next = step(s, a).next;
      tracker.observe(s, next);
      s = next;
    }
  }
  return s;
}

TEST(Routes, AllNineRoutesDetectedOnScriptedPaths) {
  for (int route = 0; route < kNumRoutes; ++route) {
    const float xa = door_with_color(Wall::kA, route_color_a(route)).x_center;
    const float xb = door_with_color(Wall::kB, route_color_b(route)).x_center;
    RouteTracker tracker;
    const State end = drive({9.5f, 3.0f, 0, 0}, {{xa, 3.5f}, {xa, 9.5f}, {xb, 9.5f}, {xb, 15.5f}}, tracker);
    EXPECT_NEAR(end.y, 15.5f, 0.2f);
    EXPECT_EQ(tracker.route(), route) << "route " << route;
  }
}

TEST(Routes, LastUpwardCrossingCounts) {
  RouteTracker tracker;
  EXPECT_EQ(tracker.route(), -1);
  // Up through green (x 3.5), back down, up through red (x 15.5).
  State s = drive({3.5f, 3.0f, 0, 0}, {{3.5f, 8.5f}, {3.5f, 3.5f}, {15.5f, 3.5f}, {15.5f, 8.5f}}, tracker);
  EXPECT_EQ(tracker.last_color(Wall::kA), Color::kRed);
  EXPECT_EQ(tracker.route(), -1) << "wall B not crossed yet";
  s = drive(s, {{9.5f, 9.5f}, {9.5f, 15.0f}}, tracker);
  EXPECT_EQ(tracker.route(), route_id(Color::kRed, Color::kGreen));
}

TEST(Episode, SuccessRadius) {
  const State s{10.0f, 15.0f, 0, 0};
  EXPECT_TRUE(reached_goal(s, 10.0f, 15.99f));
  EXPECT_FALSE(reached_goal(s, 10.0f, 16.0f));
  EXPECT_FLOAT_EQ(goal_distance(s, 13.0f, 19.0f), 5.0f);
  EXPECT_EQ(kMaxEpisodeSteps, 800);
}

TEST(Routes, NamedFromTheirDoorsInOnePlace) {
  const int red_green = route_id(Color::kRed, Color::kGreen);
  EXPECT_EQ(route_colors_text(red_green), "red, green");
  EXPECT_EQ(route_colors_text(red_green, " then "), "red then green");
  EXPECT_EQ(route_short_label(red_green), std::to_string(red_green) + " rg");
  EXPECT_EQ(route_short_label(route_id(Color::kGreen, Color::kBlue)), "1 gb");
}

}  // namespace
}  // namespace slgp::colordoor
