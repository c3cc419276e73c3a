// The ColorDoor maze with CEM rollouts: cells from slgp::colordoor (walls,
// coloured doors, wall-adjacent cells shaded), then samples, elites, the best
// plan, the executed path, start, goal and agent, and a legend on the right.
#include <algorithm>
#include <cmath>

#include "slgp/engine/colordoor.h"
#include "figure_scene.h"
#include "slgp/render/figures.h"

namespace slgp::render {
namespace {

namespace cd = colordoor;

constexpr Rgba kSampleColor = Rgba::hex(0x4A6FA5);
constexpr float kSampleAlpha = 0.18f;
constexpr Rgba kEliteColor = Rgba::hex(0xF28E2B);
constexpr float kEliteAlpha = 0.75f;
constexpr Rgba kBestPlanColor = Rgba::hex(0x7B2CBF);
constexpr Rgba kExecutedColor = Rgba::hex(0x1A1A1A);
constexpr Rgba kGoalColor = Rgba::hex(0xFFC20A);
constexpr Rgba kStartColor = Rgba::hex(0xFFFFFF);

Rgba door_color(cd::Color color) {
  switch (color) {
    case cd::Color::kGreen: return palette::kGreenDoor;
    case cd::Color::kBlue: return palette::kBlueDoor;
    case cd::Color::kRed: return palette::kRedDoor;
  }
  return palette::kInk;
}

// What a cell is drawn as.
enum class CellKind { kFloor, kWall, kWallAdjacent, kStart, kGoal, kDoor };

CellKind kind_of(int i, int j, bool show_regions) {
  const cd::Region region = cd::region_of_cell(i, j);
  if (region == cd::Region::kWall) return CellKind::kWall;
  if (region == cd::Region::kDoorA || region == cd::Region::kDoorB) return CellKind::kDoor;
  if (cd::is_wall_adjacent_cell(i, j)) return CellKind::kWallAdjacent;
  if (show_regions && cd::kStartRegion.contains(i + 0.5f, j + 0.5f)) return CellKind::kStart;
  if (show_regions && cd::kGoalRegion.contains(i + 0.5f, j + 0.5f)) return CellKind::kGoal;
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

void add_path(Scene& scene, const PlotTransform& t, const std::vector<Point>& path, Rgba color, float width) {
  if (path.size() < 2) return;
  std::vector<Point> pixels;
  pixels.reserve(path.size());
  for (const Point& p : path) pixels.push_back(t.to_pixels(p.x, p.y));
  for (auto& piece : clip_polyline(pixels, t.area())) {
    Polyline line;
    line.points = std::move(piece);
    line.color = color;
    line.width = width;
    line.cap = LineCap::kRound;
    scene.add_polyline(std::move(line));
  }
}

}  // namespace

void draw_maze(Scene& scene, const Rect& panel, const MazeFigureData& data, const FigureStyle& style) {
  const Font& font = *scene.font();
  const FontMetrics title_metrics = font.metrics(style.title_size);
  const FontMetrics tick_metrics = font.metrics(style.tick_size);

  // Legend entries for what is present.
  std::vector<LegendEntry> legend;
  if (!data.samples.empty()) legend.push_back(LegendEntry::line("CEM samples", kSampleColor.with_alpha(0.55f), 1.5f));
  if (!data.elites.empty()) legend.push_back(LegendEntry::line("elites", kEliteColor, 2));
  if (data.best_plan.size() > 1) legend.push_back(LegendEntry::line("best plan", kBestPlanColor, 3.5f));
  if (data.executed_path.size() > 1) legend.push_back(LegendEntry::line("executed path", kExecutedColor, 2.5f));
  if (data.start) legend.push_back(LegendEntry::marker_entry("start", kStartColor, MarkerShape::kCircle));
  if (data.goal) legend.push_back(LegendEntry::marker_entry("goal", kGoalColor, MarkerShape::kStar));
  if (data.agent) legend.push_back(LegendEntry::marker_entry("agent", kExecutedColor, MarkerShape::kCircle));
  legend.push_back(LegendEntry::patch("wall", palette::kWall));
  legend.push_back(LegendEntry::patch("wall-adjacent (unsafe)", palette::kWallAdjacent));
  const Point legend_box = data.show_legend ? legend_size(scene, legend, style) : Point{0, 0};

  // Layout: title on top, tick labels left and below, wall names and legend on the right.
  const float top = style.padding + (data.title.empty() ? 0 : title_metrics.ascent + title_metrics.descent + 8);
  const float tick_label_width = font.measure("18", style.tick_size);
  const float left = style.padding + tick_label_width + 6;
  const float bottom = style.padding + tick_metrics.ascent + tick_metrics.descent + 4;
  const float wall_name_width = font.measure("wall B", style.tick_size) + 10;
  const float right = style.padding + wall_name_width + (data.show_legend ? legend_box.x + style.padding : 0);
  const float side = std::max(10.0f, std::min(panel.width - left - right, panel.height - top - bottom));
  const Rect maze{std::round(panel.x + left), std::round(panel.y + top), std::round(side), std::round(side)};
  const PlotTransform t(maze, {0, cd::kGridSize}, {0, cd::kGridSize});
  const float cell = maze.width / cd::kGridSize;

  // Cells, merged into runs along each row.
  scene.add_rect(maze, palette::kFloor);
  for (int j = 0; j < cd::kGridSize; ++j) {
    int i = 0;
    while (i < cd::kGridSize) {
      const CellKind kind = kind_of(i, j, data.show_regions);
      int end = i + 1;
      while (end < cd::kGridSize && kind_of(end, j, data.show_regions) == kind && kind != CellKind::kDoor) ++end;
      const Rect r = Rect::from_corners(t.x_pixel(i), t.y_pixel(j + 1), t.x_pixel(end), t.y_pixel(j));
      if (kind == CellKind::kDoor) {
        const Rgba color = door_color(cd::door_at_slot(j == cd::kWallARow ? cd::Wall::kA : cd::Wall::kB,
                                                       cd::door_slot_at_x(i + 0.5f))
                                          .color);
        scene.add_rect(r, mix(color, palette::kWhite, 0.45f));
      } else if (kind != CellKind::kFloor) {
        scene.add_rect(r, fill_of(kind));
      }
      i = end;
    }
  }
  // Door frames: a saturated band along the top and bottom of each door.
  for (cd::Wall wall : {cd::Wall::kA, cd::Wall::kB}) {
    const int row = cd::wall_row(wall);
    for (int slot = 0; slot < cd::kNumDoorsPerWall; ++slot) {
      const cd::Door& door = cd::door_at_slot(wall, slot);
      const Rgba color = door_color(door.color);
      const float band = std::max(2.0f, cell * 0.14f);
      const float x0 = t.x_pixel(door.x_min), x1 = t.x_pixel(door.x_max);
      scene.add_rect(Rect::from_corners(x0, t.y_pixel(row + 1), x1, t.y_pixel(row + 1) + band), color);
      scene.add_rect(Rect::from_corners(x0, t.y_pixel(row) - band, x1, t.y_pixel(row)), color);
    }
  }
  // A faint cell grid.
  const Rgba grid = palette::kBlack.with_alpha(0.07f);
  for (int k = 1; k < cd::kGridSize; ++k) {
    scene.add_line({t.x_pixel(k), maze.top()}, {t.x_pixel(k), maze.bottom()}, grid, 1);
    scene.add_line({maze.left(), t.y_pixel(k)}, {maze.right(), t.y_pixel(k)}, grid, 1);
  }

  // Rollouts, faint to bold.
  for (const auto& s : data.samples) add_path(scene, t, s, kSampleColor.with_alpha(kSampleAlpha), 1.25f);
  for (const auto& e : data.elites) add_path(scene, t, e, kEliteColor.with_alpha(kEliteAlpha), 1.75f);
  add_path(scene, t, data.executed_path, kExecutedColor, 2.5f);
  add_path(scene, t, data.best_plan, kBestPlanColor, 3.5f);

  if (data.goal) {
    const Point g = t.to_pixels(data.goal->x, data.goal->y);
    std::vector<Point> circle;
    for (int k = 0; k < 64; ++k) {
      const float a = 2 * 3.14159265f * static_cast<float>(k) / 64;
      circle.push_back({g.x + cd::kSuccessRadius * cell * std::cos(a), g.y + cd::kSuccessRadius * cell * std::sin(a)});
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
                      std::max(6.0f, 2 * cd::kAgentRadius * cell), kExecutedColor, palette::kWhite, 1.5f});
  }
  scene.add_rect_outline(maze.inset(-1), palette::kInk, 1);

  // Coordinates every 3 cells, and the wall names.
  for (int k = 0; k < cd::kGridSize; k += 3) {
    scene.add_text(std::to_string(k), {maze.left() - 6, t.y_pixel(k)}, style.tick_size, palette::kMutedInk,
                   HAlign::kRight, VAlign::kMiddle);
    scene.add_text(std::to_string(k), {t.x_pixel(k), maze.bottom() + 4}, style.tick_size, palette::kMutedInk,
                   HAlign::kCenter, VAlign::kTop);
  }
  for (cd::Wall wall : {cd::Wall::kA, cd::Wall::kB}) {
    scene.add_text(wall == cd::Wall::kA ? "wall A" : "wall B", {maze.right() + 8, t.y_pixel(cd::wall_row(wall) + 0.5)},
                   style.tick_size, palette::kInk, HAlign::kLeft, VAlign::kMiddle);
  }
  if (!data.title.empty()) add_title(scene, data.title, panel, maze.center().x, style);
  if (data.show_legend) draw_legend_at(scene, {maze.right() + wall_name_width + style.padding, maze.top()}, legend, style);
}

Scene maze_figure(const MazeFigureData& data, const FigureOptions& options) {
  return standalone_figure(data, options, kMazeFigureWidth, kMazeFigureHeight, draw_maze);
}

}  // namespace slgp::render
