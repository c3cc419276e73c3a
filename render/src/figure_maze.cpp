// A maze with CEM rollouts: the cells of a maze::Maze (walls, doors in their
// palette colours, wall-adjacent cells shaded, optionally the start and goal
// regions), then samples, elites, the best plan, the executed path, start,
// goal and agent, and a legend on the right. Any map; ColorDoor by default.
#include <algorithm>
#include <cmath>
#include <limits>

#include "figure_scene.h"
#include "slgp/engine/maze.h"
#include "slgp/render/figures.h"

namespace slgp::render {
namespace {

constexpr Rgba kSampleColor = Rgba::hex(0x4A6FA5);
constexpr float kSampleAlpha = 0.18f;
constexpr Rgba kEliteColor = Rgba::hex(0xF28E2B);
constexpr float kEliteAlpha = 0.75f;
constexpr Rgba kBestPlanColor = Rgba::hex(0x7B2CBF);
constexpr Rgba kEliteMeanColor = Rgba::hex(0xB35806);
constexpr Rgba kExecutedColor = Rgba::hex(0x1A1A1A);
constexpr Rgba kGoalColor = Rgba::hex(0xFFC20A);
constexpr Rgba kStartColor = Rgba::hex(0xFFFFFF);
constexpr int kTickStep = 3;
constexpr float kMaxLegendShare = 0.4f;  // of the panel's width; a wider legend is left out  // cells between coordinate labels (a multiple of it when they would crowd)

const maze::Maze& maze_of(const MazeFigureData& data) {
  return data.maze ? *data.maze : maze::bundled_colordoor();
}

// What a cell is drawn as.
enum class CellKind { kFloor, kWall, kWallAdjacent, kStart, kGoal, kDoor };

CellKind kind_of(const maze::Maze& maze, int i, int j, bool show_regions) {
  if (maze.is_wall_cell(i, j)) return CellKind::kWall;
  if (maze.door_color_at(i, j) >= 0) return CellKind::kDoor;
  if (maze.is_wall_adjacent_cell(i, j)) return CellKind::kWallAdjacent;
  if (show_regions && maze.start().contains(i + 0.5f, j + 0.5f)) return CellKind::kStart;
  if (show_regions && maze.goal().contains(i + 0.5f, j + 0.5f)) return CellKind::kGoal;
  return CellKind::kFloor;
}

Rgba fill_of(CellKind kind) {
  switch (kind) {
    case CellKind::kWall: return palette::kWall;
    case CellKind::kWallAdjacent: return palette::kWallAdjacent;
    case CellKind::kStart: return palette::kStartRegion;
    case CellKind::kGoal: return palette::kGoalRegion;
    default: return palette::kFloor;
  }
}

// Whether `name` has a door colour of its own (the others get a fallback and a legend entry).
bool has_named_door_color(const std::string& name) {
  return name == "green" || name == "blue" || name == "red" || name == "yellow";
}

void add_path(Scene& scene, const PlotTransform& t, const std::vector<Point>& path, Rgba color, float width,
              const std::vector<float>& dash = {}) {
  if (path.size() < 2) return;
  std::vector<Point> pixels;
  pixels.reserve(path.size());
  for (const Point& p : path) pixels.push_back(t.to_pixels(p.x, p.y));
  for (auto& piece : clip_polyline(pixels, t.area())) {
    Polyline line;
    line.points = std::move(piece);
    line.color = color;
    line.width = width;
    line.cap = dash.empty() ? LineCap::kRound : LineCap::kButt;
    line.dash = dash;
    scene.add_polyline(std::move(line));
  }
}

std::vector<LegendEntry> legend_of(const maze::Maze& maze, const MazeFigureData& data) {
  std::vector<LegendEntry> legend;
  if (!data.samples.empty()) legend.push_back(LegendEntry::line("CEM samples", kSampleColor.with_alpha(0.55f), 1.5f));
  if (!data.elites.empty()) legend.push_back(LegendEntry::line("elites", kEliteColor, 2));
  if (data.best_plan.size() > 1) legend.push_back(LegendEntry::line("best plan", kBestPlanColor, 3.5f));
  if (data.elite_mean.size() > 1) legend.push_back(LegendEntry::line("elite mean", kEliteMeanColor, 2.5f, {7, 4}));
  for (const ComparedPath& c : data.compared) legend.push_back(LegendEntry::line(c.name, c.color, 3));
  if (data.executed_path.size() > 1) legend.push_back(LegendEntry::line("executed path", kExecutedColor, 2.5f));
  if (data.start) legend.push_back(LegendEntry::marker_entry("start", kStartColor, MarkerShape::kCircle));
  if (data.goal) legend.push_back(LegendEntry::marker_entry("goal", kGoalColor, MarkerShape::kStar));
  if (data.agent) legend.push_back(LegendEntry::marker_entry("agent", kExecutedColor, MarkerShape::kCircle));
  legend.push_back(LegendEntry::patch("wall", palette::kWall));
  legend.push_back(LegendEntry::patch("wall-adjacent (unsafe)", palette::kWallAdjacent));
  // A colour without a door colour of its own is drawn in a fallback: name it.
  for (size_t c = 0; c < maze.palette().size(); ++c) {
    const std::string& name = maze.palette()[c];
    if (has_named_door_color(name)) continue;
    legend.push_back(LegendEntry::patch(name + " door", maze_door_color(maze, static_cast<int>(c))));
  }
  return legend;
}

std::string wall_label(size_t wall) { return "wall " + maze::Maze::wall_name(static_cast<int>(wall)); }

struct MazeLayout {
  Rect maze;              // the cells, in pixels
  float cell = 0;         // pixels per cell
  float wall_name_width = 0;
  PlotTransform t;
};

// Title on top, tick labels left and below, wall names and legend on the
// right; the cells square, as large as the panel allows.
MazeLayout layout_of(const Scene& scene, const Rect& panel, const maze::Maze& maze, const MazeFigureData& data,
                     const Point& legend_box, const FigureStyle& style) {
  const Font& font = *scene.font();
  const FontMetrics title_metrics = font.metrics(style.title_size);
  const FontMetrics tick_metrics = font.metrics(style.tick_size);
  const float top = style.padding + (data.title.empty() ? 0 : title_metrics.ascent + title_metrics.descent + 8);
  float tick_label_width = 0;
  for (int k = 0; k < maze.height(); k += kTickStep) {
    tick_label_width = std::max(tick_label_width, font.measure(std::to_string(k), style.tick_size));
  }
  const float left = style.padding + tick_label_width + 6;
  const FontMetrics label_metrics = font.metrics(style.label_size);
  const float caption_height = data.caption.empty() ? 0 : label_metrics.ascent + label_metrics.descent + 6;
  const float bottom = style.padding + tick_metrics.ascent + tick_metrics.descent + 4 + caption_height;
  MazeLayout layout;
  for (size_t w = 0; w < maze.walls().size(); ++w) {
    layout.wall_name_width = std::max(layout.wall_name_width, font.measure(wall_label(w), style.tick_size));
  }
  layout.wall_name_width += 10;
  const float right = style.padding + layout.wall_name_width + (legend_box.x > 0 ? legend_box.x + style.padding : 0);
  // `side` is the longer side of the maze; the factors are exactly 1 for a square maze.
  const float longest = static_cast<float>(std::max(maze.width(), maze.height()));
  const float width_share = static_cast<float>(maze.width()) / longest;
  const float height_share = static_cast<float>(maze.height()) / longest;
  const float side = std::max(10.0f, std::min((panel.width - left - right) / width_share,
                                              (panel.height - top - bottom) / height_share));
  layout.maze = {std::round(panel.x + left), std::round(panel.y + top), std::round(side * width_share),
                 std::round(side * height_share)};
  layout.t = PlotTransform(layout.maze, {0, static_cast<double>(maze.width())},
                           {0, static_cast<double>(maze.height())});
  layout.cell = layout.maze.width / static_cast<float>(maze.width());
  return layout;
}

// Cells merged into runs along each row (door cells one by one, tinted),
// each door framed by a saturated band above and below, and a faint grid.
void draw_cells(Scene& scene, const MazeLayout& layout, const maze::Maze& maze, bool show_regions) {
  const PlotTransform& t = layout.t;
  scene.add_rect(layout.maze, palette::kFloor);
  for (int j = 0; j < maze.height(); ++j) {
    int i = 0;
    while (i < maze.width()) {
      const CellKind kind = kind_of(maze, i, j, show_regions);
      int end = i + 1;
      while (end < maze.width() && kind_of(maze, end, j, show_regions) == kind && kind != CellKind::kDoor) ++end;
      const Rect r = Rect::from_corners(t.x_pixel(i), t.y_pixel(j + 1), t.x_pixel(end), t.y_pixel(j));
      if (kind == CellKind::kDoor) {
        scene.add_rect(r, mix(maze_door_color(maze, maze.door_color_at(i, j)), palette::kWhite, 0.45f));
      } else if (kind != CellKind::kFloor) {
        scene.add_rect(r, fill_of(kind));
      }
      i = end;
    }
  }
  const float band = std::max(2.0f, layout.cell * 0.14f);
  for (const maze::Wall& wall : maze.walls()) {
    for (const maze::Door& door : wall.doors) {
      const Rgba color = maze_door_color(maze, door.color);
      const float x0 = t.x_pixel(door.first_column), x1 = t.x_pixel(door.first_column + door.width);
      scene.add_rect(Rect::from_corners(x0, t.y_pixel(wall.row + 1), x1, t.y_pixel(wall.row + 1) + band), color);
      scene.add_rect(Rect::from_corners(x0, t.y_pixel(wall.row) - band, x1, t.y_pixel(wall.row)), color);
    }
  }
  const Rgba grid = palette::kBlack.with_alpha(0.07f);
  for (int k = 1; k < std::max(maze.width(), maze.height()); ++k) {
    if (k < maze.width()) {
      scene.add_line({t.x_pixel(k), layout.maze.top()}, {t.x_pixel(k), layout.maze.bottom()}, grid, 1);
    }
    if (k < maze.height()) {
      scene.add_line({layout.maze.left(), t.y_pixel(k)}, {layout.maze.right(), t.y_pixel(k)}, grid, 1);
    }
  }
}

// Rollouts faint to bold, then the goal (star and success ring), the start and the agent.
void draw_paths_and_markers(Scene& scene, const MazeLayout& layout, const maze::Maze& maze,
                            const MazeFigureData& data) {
  const PlotTransform& t = layout.t;
  const float cell = layout.cell;
  for (const auto& s : data.samples) add_path(scene, t, s, kSampleColor.with_alpha(kSampleAlpha), 1.25f);
  for (const auto& e : data.elites) add_path(scene, t, e, kEliteColor.with_alpha(kEliteAlpha), 1.75f);
  for (const ComparedPath& c : data.compared) add_path(scene, t, c.points, c.color, 3);
  add_path(scene, t, data.executed_path, kExecutedColor, 2.5f);
  add_path(scene, t, data.best_plan, kBestPlanColor, 3.5f);
  add_path(scene, t, data.elite_mean, kEliteMeanColor, 2.5f, {7, 4});
  if (data.goal) {
    const Point g = t.to_pixels(data.goal->x, data.goal->y);
    const float radius = maze.physics().success_radius * cell;
    std::vector<Point> circle;
    for (int k = 0; k < 64; ++k) {
      const float a = 2 * 3.14159265f * static_cast<float>(k) / 64;
      circle.push_back({g.x + radius * std::cos(a), g.y + radius * std::sin(a)});
    }
    Polyline ring;
    ring.points = std::move(circle);
    ring.color = Rgba::hex(0xB8860B);
    ring.width = 1.5f;
    ring.closed = true;
    ring.dash = {5, 4};
    scene.add_polyline(std::move(ring));
    scene.add_marker({g, MarkerShape::kStar, std::max(14.0f, cell * 0.62f), kGoalColor, palette::kInk, 1.25f});
  }
  if (data.start) {
    scene.add_marker({t.to_pixels(data.start->x, data.start->y), MarkerShape::kCircle, std::max(10.0f, cell * 0.42f),
                      kStartColor, palette::kInk, 2});
  }
  if (data.agent) {
    scene.add_marker({t.to_pixels(data.agent->x, data.agent->y), MarkerShape::kCircle,
                      std::max(6.0f, 2 * maze.physics().radius * cell), kExecutedColor, palette::kWhite, 1.5f});
  }
}

// Coordinates every few cells (kTickStep, or a multiple where labels would
// crowd), and each wall's name beside its row.
void draw_coordinates(Scene& scene, const MazeLayout& layout, const maze::Maze& maze, const FigureStyle& style) {
  const PlotTransform& t = layout.t;
  const Rect& box = layout.maze;
  const Font& font = *scene.font();
  const FontMetrics tick_metrics = font.metrics(style.tick_size);
  const float room_x = font.measure(std::to_string(maze.width() - 1), style.tick_size) + 6;
  const float room_y = tick_metrics.ascent + tick_metrics.descent + 2;
  int step_x = kTickStep, step_y = kTickStep;
  while (step_x < maze.width() && layout.cell * step_x < room_x) step_x += kTickStep;
  while (step_y < maze.height() && layout.cell * step_y < room_y) step_y += kTickStep;
  for (int k = 0; k < std::max(maze.width(), maze.height()); k += kTickStep) {
    if (k < maze.height() && k % step_y == 0) {
      scene.add_text(std::to_string(k), {box.left() - 6, t.y_pixel(k)}, style.tick_size, palette::kMutedInk,
                     HAlign::kRight, VAlign::kMiddle);
    }
    if (k < maze.width() && k % step_x == 0) {
      scene.add_text(std::to_string(k), {t.x_pixel(k), box.bottom() + 4}, style.tick_size, palette::kMutedInk,
                     HAlign::kCenter, VAlign::kTop);
    }
  }
  // A wall's name where it keeps clear of the name below it (walls a few pixels apart in a tiny figure share one).
  float last_y = std::numeric_limits<float>::infinity();
  for (size_t w = 0; w < maze.walls().size(); ++w) {
    const float y = t.y_pixel(maze.walls()[w].row + 0.5);
    if (std::fabs(last_y - y) < room_y) continue;
    scene.add_text(wall_label(w), {box.right() + 8, y}, style.tick_size, palette::kInk, HAlign::kLeft, VAlign::kMiddle);
    last_y = y;
  }
}

}  // namespace

Rgba maze_door_color(const maze::Maze& maze, int color) {
  const std::vector<std::string>& names = maze.palette();
  if (color < 0 || static_cast<size_t>(color) >= names.size()) return palette::kInk;
  const std::string& name = names[static_cast<size_t>(color)];
  if (name == "green") return palette::kGreenDoor;
  if (name == "blue") return palette::kBlueDoor;
  if (name == "red") return palette::kRedDoor;
  if (name == "yellow") return palette::kYellowDoor;
  // The fallbacks in turn, by the colour's rank among the palette's other colours.
  const auto others = std::count_if(names.begin(), names.begin() + color,
                                    [](const std::string& n) { return !has_named_door_color(n); });
  return palette::kOtherDoors[static_cast<size_t>(others) % palette::kOtherDoors.size()];
}

void draw_maze(Scene& scene, const Rect& panel, const MazeFigureData& data, const FigureStyle& style) {
  const maze::Maze& maze = maze_of(data);
  const std::vector<LegendEntry> legend = legend_of(maze, data);
  Point legend_box = data.show_legend ? legend_size(scene, legend, style) : Point{0, 0};
  // A legend that would leave the maze too little room (a small figure) is left out.
  if (legend_box.x > kMaxLegendShare * panel.width || legend_box.y > panel.height - 2 * style.padding) {
    legend_box = {0, 0};
  }
  const MazeLayout layout = layout_of(scene, panel, maze, data, legend_box, style);
  draw_cells(scene, layout, maze, data.show_regions);
  draw_paths_and_markers(scene, layout, maze, data);
  scene.add_rect_outline(layout.maze.inset(-1), palette::kInk, 1);
  draw_coordinates(scene, layout, maze, style);
  if (!data.title.empty()) add_title(scene, data.title, panel, layout.maze.center().x, style);
  if (!data.caption.empty()) {
    const FontMetrics tick_metrics = scene.font()->metrics(style.tick_size);
    const float y = layout.maze.bottom() + 4 + tick_metrics.ascent + tick_metrics.descent + 6;
    // Under the maze and the wall names, not under the legend.
    const float room = layout.maze.width + layout.wall_name_width;
    scene.add_text(fit_text(scene, data.caption, style.label_size, style.label_size, room).text, {layout.maze.left(), y}, style.label_size, palette::kInk, HAlign::kLeft, VAlign::kTop);
  }
  if (legend_box.x > 0) {
    draw_legend_at(scene, {layout.maze.right() + layout.wall_name_width + style.padding, layout.maze.top()}, legend,
                   style);
  }
}

Scene maze_figure(const MazeFigureData& data, const FigureOptions& options) {
  return standalone_figure(data, options, kMazeFigureWidth, kMazeFigureHeight, draw_maze);
}

}  // namespace slgp::render
