#include "slgp/render/demo_figures.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "slgp/engine/maze.h"
#include "slgp/engine/paper_numbers.h"
#include "slgp/engine/rng.h"

namespace slgp::render {
namespace {

// Steers toward `target` with a damped proportional controller plus noise.
maze::Action steer(const maze::State& s, Point target, float noise_x, float noise_y) {
  const float ax = 1.2f * (target.x - s.x) - 1.5f * s.vx + noise_x;
  const float ay = 1.2f * (target.y - s.y) - 1.5f * s.vy + noise_y;
  return {std::clamp(ax, -1.0f, 1.0f), std::clamp(ay, -1.0f, 1.0f)};
}

float distance(Point a, Point b) { return std::hypot(a.x - b.x, a.y - b.y); }

const std::vector<std::string> kRouteLabels = {"G-G", "G-B", "G-R", "B-G", "B-B", "B-R", "R-G", "R-B", "R-R"};

// The door of `wall` in the colour named `color`.
const maze::Door& door_named(const maze::Maze& maze, int wall, const std::string& color) {
  const auto& names = maze.palette();
  const int index = static_cast<int>(std::find(names.begin(), names.end(), color) - names.begin());
  return maze.walls()[static_cast<size_t>(wall)].doors[static_cast<size_t>(maze.slot_with_color(wall, index))];
}

}  // namespace

MazeFigureData demo_maze_data(uint64_t seed) {
  Rng rng(seed);
  const maze::Maze& maze = maze::bundled_colordoor();
  MazeFigureData d;
  d.title = "CEM rollouts on the blue-blue route";
  const Point start{6.5f, 2.5f}, goal{15.5f, 15.5f};  // in the bottom and top rooms
  d.start = start;
  d.goal = goal;
  // Waypoints through the blue doors, a row below each wall and two above it.
  const maze::Door& blue_a = door_named(maze, 0, "blue");
  const maze::Door& blue_b = door_named(maze, 1, "blue");
  const auto row_of = [&](const maze::Door& door) {
    return static_cast<float>(maze.walls()[static_cast<size_t>(door.wall)].row);
  };
  const std::vector<Point> waypoints = {{blue_a.x_center(), row_of(blue_a) - 1},
                                        {blue_a.x_center(), row_of(blue_a) + 2},
                                        {blue_b.x_center(), row_of(blue_b) - 1},
                                        {blue_b.x_center(), row_of(blue_b) + 2},
                                        goal};
  maze::State s{start.x, start.y, 0, 0};
  d.executed_path.push_back(start);
  size_t w = 0;
  for (int step = 0; step < 600 && w < 3; ++step) {
    if (distance({s.x, s.y}, waypoints[w]) < 0.6f) ++w;
    if (w >= 3) break;
    s = maze.step(s, steer(s, waypoints[w], 0.25f * rng.normal(), 0.25f * rng.normal())).next;
    d.executed_path.push_back({s.x, s.y});
  }
  // Stop part-way through the middle room; the planner looks ahead from there.
  const size_t keep = std::min(d.executed_path.size(), static_cast<size_t>(d.executed_path.size() * 0.8));
  d.executed_path.resize(std::max<size_t>(keep, 2));
  const Point agent = d.executed_path.back();
  d.agent = agent;
  const maze::State here{agent.x, agent.y, 0.6f, 0.4f};

  // CEM samples: 40-step rollouts of noisy, correlated actions toward wall B's blue door.
  const Point target{blue_b.x_center(), row_of(blue_b) + 1.5f};
  struct Rollout {
    std::vector<Point> points;
    float cost;
  };
  std::vector<Rollout> rollouts;
  for (int k = 0; k < 120; ++k) {
    maze::State r = here;
    Rollout rollout;
    rollout.points.push_back(agent);
    float nx = 0, ny = 0, contact = 0;
    const float bias_x = 1.4f * rng.normal(), bias_y = 1.4f * rng.normal();
    for (int t = 0; t < 40; ++t) {
      nx = 0.8f * nx + 0.45f * rng.normal();
      ny = 0.8f * ny + 0.45f * rng.normal();
      const maze::StepResult result = maze.step(r, steer(r, target, bias_x + nx, bias_y + ny));
      r = result.next;
      contact += result.safe ? 0.0f : 1.0f;
      rollout.points.push_back({r.x, r.y});
    }
    rollout.cost = distance(rollout.points.back(), target) + 0.05f * contact;
    rollouts.push_back(std::move(rollout));
  }
  std::sort(rollouts.begin(), rollouts.end(), [](const Rollout& a, const Rollout& b) { return a.cost < b.cost; });
  for (size_t k = 0; k < rollouts.size(); ++k) {
    (k < 12 ? d.elites : d.samples).push_back(rollouts[k].points);
  }
  // The best plan: the elites' mean path.
  for (size_t t = 0; t < d.elites.front().size(); ++t) {
    Point mean{0, 0};
    for (const auto& e : d.elites) mean = mean + e[t] * (1.0f / static_cast<float>(d.elites.size()));
    d.best_plan.push_back(mean);
  }
  return d;
}

LinePlotData demo_line_plot_data(uint64_t seed) {
  Rng rng(seed);
  LinePlotData d;
  d.title = "Safe mass per CEM iteration";
  d.x_label = "CEM iteration";
  d.y_label = "safe mass";
  LineSeries mixture{.name = "SLGP, α = 0.2 (mixture update)", .color = palette::kGreenDoor};
  LineSeries standard{.name = "standard CEM, α = 0", .color = palette::kRedDoor};
  for (int k = 1; k <= 50; ++k) {
    const double x = k;
    const double m = 0.08 + 0.14 * std::exp(-0.45 * (k - 1)) + 0.006 * rng.normal();
    const double s = 0.22 * std::exp(-1.1 * (k - 1)) + 0.002 * std::abs(rng.normal());
    mixture.x.push_back(x);
    mixture.y.push_back(m);
    mixture.band_low.push_back(m - 0.012);
    mixture.band_high.push_back(m + 0.012);
    standard.x.push_back(x);
    standard.y.push_back(s);
  }
  d.series = {mixture, standard};
  d.reference_lines.push_back({.value = paper::kFigure3Bound,
                               .label = fmt::format("α·p_{{min}} = {:g}", paper::kFigure3Bound)});
  d.x_range = Range{0, 50};
  d.y_range = Range{0, 0.25};
  return d;
}

ConfusionMatrixData demo_confusion_data() {
  ConfusionMatrixData d;
  d.title = "Route confusion: SLGP_{lang} (3 episodes per route)";
  d.counts.assign(9, std::vector<int>(9, 0));
  for (int r = 0; r < 9; ++r) d.counts[static_cast<size_t>(r)][static_cast<size_t>(r)] = 3;
  // Two slips, so the off-diagonal colours show.
  d.counts[4][4] = 2, d.counts[4][5] = 1;
  d.counts[7][7] = 2, d.counts[7][1] = 1;
  d.row_labels = kRouteLabels;
  d.column_labels = kRouteLabels;
  return d;
}

BarChartData demo_bar_chart_data() {
  BarChartData d;
  d.title = "Success and route accuracy per method";
  d.y_label = "percent of episodes";
  d.categories = {"CEM", "CEM + filter", "CEM + RCE", "MPC oracle", "SLGP", "SLGP_{lang}"};
  BarSeries success{.name = "success rate", .values = {80, 90, 90, 30, 100, 100}, .errors = {8, 6, 6, 9, 0, 0},
                    .color = palette::kBlueDoor};
  BarSeries route{.name = "route accuracy", .values = {11, 11, 22, 11, 22, 100}, .errors = {7, 7, 9, 7, 9, 0},
                  .color = Rgba::hex(0xF28E2B)};
  success.hatched = {5};
  route.hatched = {5};
  d.series = {success, route};
  d.reference_lines.push_back({.value = 100.0 / 9, .label = "chance 11%", .color = palette::kMutedInk});
  d.value_decimals = 0;
  d.y_range = Range{0, 120};
  d.legend = LegendPosition::kUpperLeft;
  return d;
}

ScatterData demo_scatter_data() {
  ScatterData d;
  d.title = "Safety–performance trade-off";
  d.x_label = "wall contact (%)";
  d.y_label = "success rate (%)";
  d.points = {
      {.x = 26.2, .y = 80, .label = "CEM"},
      {.x = 21.5, .y = 90, .label = "CEM + filter"},
      {.x = 19.8, .y = 90, .label = "CEM + RCE"},
      {.x = 4.6, .y = 30, .label = "MPC oracle", .shape = MarkerShape::kSquare},
      {.x = 15.8, .y = 100, .label = "SLGP", .shape = MarkerShape::kDiamond},
      {.x = 15.8, .y = 100, .label = "SLGP_{lang}", .color = Rgba::hex(0xFFC20A), .shape = MarkerShape::kStar,
       .size = 20},
  };
  d.regions.push_back({.x = {0, 17}, .y = {95, 105}, .label = "ideal region"});
  d.x_range = Range{0, 30};
  d.y_range = Range{20, 105};
  return d;
}

HeatmapData demo_heatmap_data() {
  HeatmapData d;
  d.title = "Route accuracy (%)";
  d.row_title = "constraint weight c_{w}";
  d.column_title = "language weight λ_{ℓ}";
  d.row_labels = {"0.3", "1.0", "3.0"};
  d.column_labels = {"1.0", "2.0", "5.0", "10.0"};
  d.values = {{11.1, 22.2, 33.3, 22.2}, {22.2, 44.4, 100.0, 55.6}, {11.1, 11.1, 22.2, 11.1}};
  d.value_range = Range{0, 100};
  d.decimals = 1;
  d.value_suffix = "%";
  d.highlighted = {{1, 2}};
  d.colorbar_label = "route accuracy";
  return d;
}

std::vector<NamedScene> demo_figures(const FigureStyle& style) {
  FigureOptions options;
  options.style = resolved(style);
  std::vector<NamedScene> figures;
  figures.push_back({"maze", maze_figure(demo_maze_data(), options)});
  figures.push_back({"confusion_matrix", confusion_matrix_figure(demo_confusion_data(), options)});
  figures.push_back({"line_plot", line_plot_figure(demo_line_plot_data(), options)});
  figures.push_back({"bar_chart", bar_chart_figure(demo_bar_chart_data(), options)});
  figures.push_back({"scatter", scatter_figure(demo_scatter_data(), options)});
  figures.push_back({"heatmap", heatmap_figure(demo_heatmap_data(), options)});
  return figures;
}

Scene stress_figure(std::shared_ptr<const Font> font, int segments, int labels, int width, int height, uint64_t seed) {
  Rng rng(seed);
  Scene scene(width, height, palette::kWhite, std::move(font));
  constexpr int kSegmentsPerWalk = 100;
  for (int done = 0; done < segments; done += kSegmentsPerWalk) {
    const int n = std::min(kSegmentsPerWalk, segments - done);
    Polyline walk;
    walk.color = series_color(done / kSegmentsPerWalk).with_alpha(0.35f);
    walk.width = 1.5f;
    Point p{rng.uniform(0.0f, static_cast<float>(width)), rng.uniform(0.0f, static_cast<float>(height))};
    float heading = rng.uniform(0.0f, 6.2831853f);
    walk.points.push_back(p);
    for (int k = 0; k < n; ++k) {
      heading += 0.5f * rng.normal();
      p = {std::clamp(p.x + 6 * std::cos(heading), 0.0f, static_cast<float>(width)),
           std::clamp(p.y + 6 * std::sin(heading), 0.0f, static_cast<float>(height))};
      walk.points.push_back(p);
    }
    scene.add(std::move(walk));
  }
  for (int k = 0; k < labels; ++k) {
    scene.add_text(fmt::format("label {} = {:.3f}", k, rng.uniform()),
                   {rng.uniform(0.0f, width - 120.0f), rng.uniform(12.0f, static_cast<float>(height))}, 12,
                   palette::kInk);
  }
  return scene;
}

}  // namespace slgp::render
