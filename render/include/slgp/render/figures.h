// Figure composers: each turns plain data (no planner types) into a Scene.
// `draw_*` fills one panel of an existing scene (so a caller can put several
// panels side by side, as in the paper's Figures 4, 5 and 7); `*_figure`
// makes a whole figure of one panel. The maze figure draws any maze::Maze
// (ColorDoor by default); everything else is generic.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "slgp/render/plot.h"
#include "slgp/render/scene.h"

namespace slgp::maze {
class Maze;
}

namespace slgp::render {

struct FigureOptions {
  int width = 0, height = 0;  // 0: the figure's default size
  FigureStyle style;
};

// ---- The maze with CEM rollouts (maze coordinates: cells, y up) ----------
// A path of another method on the same episode (`compare`), in its own ink.
struct ComparedPath {
  std::string name{};
  std::vector<Point> points{};
  Rgba color = palette::kInk;
};
struct MazeFigureData {
  std::string title{};
  std::string caption{};  // a line under the maze (e.g. an animation frame's step, safe mass and min c)
  std::vector<std::vector<Point>> samples{};  // all CEM samples, drawn faint
  std::vector<std::vector<Point>> elites{};   // the elite samples
  std::vector<Point> best_plan{};
  std::vector<Point> elite_mean{};  // the mean of the elites' predicted states per step, drawn beside the best plan
  std::vector<Point> executed_path{};
  std::vector<ComparedPath> compared{};  // other methods' executed paths
  std::optional<Point> start{}, goal{}, agent{};
  bool show_regions = false;  // tint the start and goal regions
  bool show_legend = true;
  const maze::Maze* maze = nullptr;  // the maze drawn (its cells, doors, regions, physics); null: the bundled ColorDoor
};
inline constexpr int kMazeFigureWidth = 960, kMazeFigureHeight = 760;
// The colour a door of palette colour `color` (an index into maze.palette())
// is drawn in: palette::k*Door for green, blue, red and yellow; the other
// colours take palette::kOtherDoors in turn, in palette order.
Rgba maze_door_color(const maze::Maze& maze, int color);
void draw_maze(Scene& scene, const Rect& panel, const MazeFigureData& data, const FigureStyle& style);
Scene maze_figure(const MazeFigureData& data, const FigureOptions& options = {});

// ---- Grids: confusion matrices and heatmaps -------------------------------
struct ConfusionMatrixData {
  std::string title{};
  std::vector<std::vector<int>> counts{};  // [row: true class][column: predicted]
  std::vector<std::string> row_labels{}, column_labels{};
  std::string row_title = "instructed route", column_title = "route taken";
  ColorMap color_map = ColorMap::kBlues;
  bool show_zeros = false;  // write "0" in empty cells
};
inline constexpr int kConfusionFigureWidth = 640, kConfusionFigureHeight = 600;
void draw_confusion_matrix(Scene& scene, const Rect& panel, const ConfusionMatrixData& data, const FigureStyle& style);
Scene confusion_matrix_figure(const ConfusionMatrixData& data, const FigureOptions& options = {});

struct HeatmapData {
  std::string title{};
  std::vector<std::vector<double>> values{};  // [row][column], row 0 at the top
  std::vector<std::string> row_labels{}, column_labels{};
  std::string row_title{}, column_title{};
  std::optional<Range> value_range{};  // of the colour scale; default: min..max of the values
  ColorMap color_map = ColorMap::kViridis;
  int decimals = 1;
  std::string value_suffix{};                       // e.g. "%"
  std::vector<std::pair<int, int>> highlighted{};  // (row, column) cells with a dashed box
  bool colorbar = true;
  std::string colorbar_label{};
};
inline constexpr int kHeatmapFigureWidth = 720, kHeatmapFigureHeight = 560;
void draw_heatmap(Scene& scene, const Rect& panel, const HeatmapData& data, const FigureStyle& style);
Scene heatmap_figure(const HeatmapData& data, const FigureOptions& options = {});

// ---- Line plots -------------------------------------------------------------
struct LineSeries {
  std::string name{};
  std::vector<double> x{}, y{};
  std::optional<Rgba> color{};  // default: the series' categorical colour
  float width = 0;            // 0: the style's line width
  std::vector<float> dash{};
  bool markers = false;
  MarkerShape marker = MarkerShape::kCircle;
  std::vector<double> band_low{}, band_high{};  // optional shaded band (same length as x)
};

// A horizontal (or vertical) line across the plot, dashed by default, e.g.
// the α·p_min bound; the label is written at its right (top) end.
struct ReferenceLine {
  double value = 0;
  bool horizontal = true;
  std::string label{};
  Rgba color = palette::kInk;
  std::vector<float> dash = {8, 5};
  float width = 1.75f;
};

struct LinePlotData {
  std::string title{}, x_label{}, y_label{};
  std::vector<LineSeries> series{};
  std::vector<ReferenceLine> reference_lines{};
  std::optional<Range> x_range{}, y_range{};  // default: nice ranges around the data
  LegendPosition legend = LegendPosition::kBest;
};
inline constexpr int kLinePlotWidth = 800, kLinePlotHeight = 520;
void draw_line_plot(Scene& scene, const Rect& panel, const LinePlotData& data, const FigureStyle& style);
Scene line_plot_figure(const LinePlotData& data, const FigureOptions& options = {});

// ---- Grouped bar charts -------------------------------------------------------
struct BarSeries {
  std::string name{};
  std::vector<double> values{};      // one per category
  std::vector<double> errors{};      // optional, symmetric error bars (same length)
  std::optional<Rgba> color{};       // default: the series' categorical colour
  std::vector<Rgba> bar_colors{};    // optional per-category override
  std::vector<int> hatched{};        // categories whose bar is hatched
};

struct BarChartData {
  std::string title{}, x_label{}, y_label{};
  std::vector<std::string> categories{};
  std::vector<BarSeries> series{};
  std::vector<ReferenceLine> reference_lines{};
  std::optional<Range> y_range{};  // default: from 0 to a nice maximum
  bool value_labels = true;      // the value over each bar
  int value_decimals = 1;
  std::string value_suffix{};
  LegendPosition legend = LegendPosition::kBest;
};
inline constexpr int kBarChartWidth = 800, kBarChartHeight = 520;
void draw_bar_chart(Scene& scene, const Rect& panel, const BarChartData& data, const FigureStyle& style);
Scene bar_chart_figure(const BarChartData& data, const FigureOptions& options = {});

// ---- Scatter plots --------------------------------------------------------------
struct ScatterPoint {
  double x = 0, y = 0;
  std::string label{};
  std::optional<Rgba> color{};  // default: the point's categorical colour
  MarkerShape shape = MarkerShape::kCircle;
  float size = 12;
};

struct ShadedRegion {
  Range x{}, y{};
  Rgba color = Rgba::hex(0x2CA02C).with_alpha(0.12f);
  std::string label{};
};

struct ScatterData {
  std::string title{}, x_label{}, y_label{};
  std::vector<ScatterPoint> points{};
  std::vector<ShadedRegion> regions{};
  std::optional<Range> x_range{}, y_range{};
};
inline constexpr int kScatterWidth = 800, kScatterHeight = 560;
void draw_scatter(Scene& scene, const Rect& panel, const ScatterData& data, const FigureStyle& style);
Scene scatter_figure(const ScatterData& data, const FigureOptions& options = {});

}  // namespace slgp::render
