// Cell grids: the confusion matrix (counts, coloured by row fraction) and the
// heatmap (values, a colour bar, highlighted cells), sharing one layout: title
// on top, row labels on the left, column labels below, square cells.
#include <algorithm>
#include <cmath>
#include <functional>

#include <fmt/format.h>

#include "figure_scene.h"
#include "slgp/render/figures.h"

namespace slgp::render {
namespace {

constexpr float kColorbarWidth = 16;
constexpr float kColorbarGap = 18;

struct GridSpec {
  std::string title, row_title, column_title;
  int rows = 0, columns = 0;
  const std::vector<std::string>* row_labels = nullptr;
  const std::vector<std::string>* column_labels = nullptr;
  std::function<Rgba(int, int)> fill;
  std::function<std::string(int, int)> text;
  std::vector<std::pair<int, int>> highlighted;
  // Colour bar: shown when `colorbar` is set.
  bool colorbar = false;
  std::string colorbar_label;
  Range colorbar_range;
  ColorMap color_map = ColorMap::kViridis;
  std::string colorbar_suffix;
};

std::string label_at(const std::vector<std::string>* labels, int k) {
  return labels && k < static_cast<int>(labels->size()) ? (*labels)[static_cast<size_t>(k)] : std::to_string(k);
}

void draw_grid(Scene& scene, const Rect& panel, const GridSpec& g, const FigureStyle& style) {
  if (g.rows <= 0 || g.columns <= 0) return;
  const Font& font = *scene.font();
  const FontMetrics title_m = font.metrics(style.title_size), label_m = font.metrics(style.label_size),
                    tick_m = font.metrics(style.tick_size);
  float row_label_width = 0, column_label_width = 0;
  for (int r = 0; r < g.rows; ++r) row_label_width = std::max(row_label_width, font.measure(label_at(g.row_labels, r), style.tick_size));
  for (int c = 0; c < g.columns; ++c) {
    column_label_width = std::max(column_label_width, font.measure(label_at(g.column_labels, c), style.tick_size));
  }
  // Colour-bar tick labels.
  std::vector<double> bar_ticks;
  float bar_label_width = 0;
  if (g.colorbar) {
    bar_ticks = nice_ticks(g.colorbar_range, 5);
    const double step = bar_ticks.size() > 1 ? bar_ticks[1] - bar_ticks[0] : 1;
    for (double v : bar_ticks) bar_label_width = std::max(bar_label_width, font.measure(format_tick(v, step) + g.colorbar_suffix, style.tick_size));
  }
  const float label_height = label_m.ascent + label_m.descent;
  const float top = style.padding + (g.title.empty() ? 0 : title_m.ascent + title_m.descent + 10);
  const float left = style.padding + (g.row_title.empty() ? 0 : label_height + 8) + row_label_width + 8;
  const float right = style.padding + (g.colorbar ? kColorbarGap + kColorbarWidth + 6 + bar_label_width +
                                                        (g.colorbar_label.empty() ? 0 : label_height + 8)
                                                  : 0);
  const float available_width = panel.width - left - right;
  // Column labels turn 45 degrees when they are wider than a cell would be.
  float cell_estimate = available_width / static_cast<float>(g.columns);
  const bool rotate = column_label_width > cell_estimate * 0.9f;
  const float column_label_extent = rotate ? column_label_width * 0.7071f + tick_m.ascent : tick_m.ascent + tick_m.descent;
  const float bottom = style.padding + 6 + column_label_extent + (g.column_title.empty() ? 0 : label_height + 8);
  const float available_height = panel.height - top - bottom;
  const float cell = std::max(4.0f, std::min(available_width / static_cast<float>(g.columns),
                                             available_height / static_cast<float>(g.rows)));
  const float grid_width = cell * static_cast<float>(g.columns), grid_height = cell * static_cast<float>(g.rows);
  // The block of cells and labels is centred in the space left under the title.
  const Rect grid{std::round(panel.x + left + (available_width - grid_width) / 2),
                  std::round(panel.y + top + std::max(0.0f, available_height - grid_height) / 2), grid_width,
                  grid_height};

  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.columns; ++c) {
      const Rect box{grid.x + cell * static_cast<float>(c), grid.y + cell * static_cast<float>(r), cell, cell};
      const Rgba fill = g.fill(r, c);
      scene.add_rect(box.inset(0.5f), fill);
      const std::string text = g.text(r, c);
      if (text.empty()) continue;
      // Numbers grow with the cells (up to 1.4x the style's size) and shrink to fit them.
      float size = std::clamp(cell * 0.28f, 8.0f, style.value_size * 1.4f);
      while (size > 7 && scene.text_width(text, size) > cell - 4) size -= 0.5f;
      scene.add_text(text, box.center(), size, ink_on(fill), HAlign::kCenter, VAlign::kMiddle);
    }
  }
  scene.add_rect_outline(grid.inset(-1), Rgba::hex(0xBBBBBB), 1);
  for (const auto& [r, c] : g.highlighted) {
    if (r < 0 || r >= g.rows || c < 0 || c >= g.columns) continue;
    const Rect box{grid.x + cell * static_cast<float>(c), grid.y + cell * static_cast<float>(r), cell, cell};
    scene.add_rect_outline(box.inset(1), palette::kInk, 2.5f, {6, 4});
  }
  // Row and column labels, axis titles, title.
  for (int r = 0; r < g.rows; ++r) {
    scene.add_text(label_at(g.row_labels, r), {grid.left() - 8, grid.y + cell * (static_cast<float>(r) + 0.5f)},
                   style.tick_size, palette::kInk, HAlign::kRight, VAlign::kMiddle);
  }
  for (int c = 0; c < g.columns; ++c) {
    const float x = grid.x + cell * (static_cast<float>(c) + 0.5f);
    if (rotate) {
      scene.add_text(label_at(g.column_labels, c), {x + 3, grid.bottom() + 6 + tick_m.cap_height / 2}, style.tick_size,
                     palette::kInk, HAlign::kRight, VAlign::kMiddle, 45);
    } else {
      scene.add_text(label_at(g.column_labels, c), {x, grid.bottom() + 6}, style.tick_size, palette::kInk,
                     HAlign::kCenter, VAlign::kTop);
    }
  }
  if (!g.column_title.empty()) {
    scene.add_text(g.column_title, {grid.center().x, grid.bottom() + 6 + column_label_extent + 8}, style.label_size,
                   palette::kInk, HAlign::kCenter, VAlign::kTop);
  }
  if (!g.row_title.empty()) {
    scene.add_text(g.row_title, {grid.left() - 8 - row_label_width - 8 - label_height, grid.center().y},
                   style.label_size, palette::kInk, HAlign::kCenter, VAlign::kTop, 90);
  }
  if (!g.title.empty()) {
    scene.add_text(g.title, {grid.center().x, panel.top() + style.padding}, style.title_size, palette::kInk,
                   HAlign::kCenter, VAlign::kTop);
  }
  if (g.colorbar) {
    const Rect bar{grid.right() + kColorbarGap, grid.top(), kColorbarWidth, grid.height};
    constexpr int kSteps = 64;
    for (int k = 0; k < kSteps; ++k) {
      const float t0 = static_cast<float>(k) / kSteps;
      const Rect slice{bar.x, bar.bottom() - bar.height * (t0 + 1.0f / kSteps), bar.width, bar.height / kSteps + 0.5f};
      scene.add_rect(slice, sample_color_map(g.color_map, t0 + 0.5f / kSteps));
    }
    scene.add_rect_outline(bar.inset(-1), palette::kInk, 1);
    const PlotTransform t(bar, {0, 1}, g.colorbar_range);
    const double step = bar_ticks.size() > 1 ? bar_ticks[1] - bar_ticks[0] : 1;
    for (double v : bar_ticks) {
      const float y = std::floor(t.y_pixel(v)) + 0.5f;
      scene.add_line({bar.right(), y}, {bar.right() + 4, y}, palette::kInk, 1);
      scene.add_text(format_tick(v, step) + g.colorbar_suffix, {bar.right() + 6, y}, style.tick_size,
                     palette::kMutedInk, HAlign::kLeft, VAlign::kMiddle);
    }
    if (!g.colorbar_label.empty()) {
      scene.add_text(g.colorbar_label, {bar.right() + 6 + bar_label_width + 8, bar.center().y}, style.label_size,
                     palette::kInk, HAlign::kCenter, VAlign::kTop, 90);
    }
  }
}

}  // namespace

void draw_confusion_matrix(Scene& scene, const Rect& panel, const ConfusionMatrixData& data, const FigureStyle& style) {
  GridSpec g;
  g.title = data.title;
  g.row_title = data.row_title;
  g.column_title = data.column_title;
  g.rows = static_cast<int>(data.counts.size());
  for (const auto& row : data.counts) g.columns = std::max(g.columns, static_cast<int>(row.size()));
  g.row_labels = &data.row_labels;
  g.column_labels = &data.column_labels;
  auto count = [&data](int r, int c) {
    const auto& row = data.counts[static_cast<size_t>(r)];
    return c < static_cast<int>(row.size()) ? row[static_cast<size_t>(c)] : 0;
  };
  g.fill = [&data, count](int r, int c) {
    int total = 0;
    for (int v : data.counts[static_cast<size_t>(r)]) total += v;
    return sample_color_map(data.color_map, total > 0 ? static_cast<float>(count(r, c)) / static_cast<float>(total) : 0.0f);
  };
  g.text = [&data, count](int r, int c) {
    const int v = count(r, c);
    return v == 0 && !data.show_zeros ? std::string() : std::to_string(v);
  };
  draw_grid(scene, panel, g, style);
}

Scene confusion_matrix_figure(const ConfusionMatrixData& data, const FigureOptions& options) {
  return standalone_figure(data, options, kConfusionFigureWidth, kConfusionFigureHeight, draw_confusion_matrix);
}

void draw_heatmap(Scene& scene, const Rect& panel, const HeatmapData& data, const FigureStyle& style) {
  std::vector<double> all;
  for (const auto& row : data.values) all.insert(all.end(), row.begin(), row.end());
  Range range = data.value_range ? *data.value_range : data_range(all);
  if (!(range.span() > 0)) range = {range.min - 0.5, range.max + 0.5};
  GridSpec g;
  g.title = data.title;
  g.row_title = data.row_title;
  g.column_title = data.column_title;
  g.rows = static_cast<int>(data.values.size());
  for (const auto& row : data.values) g.columns = std::max(g.columns, static_cast<int>(row.size()));
  g.row_labels = &data.row_labels;
  g.column_labels = &data.column_labels;
  auto value = [&data](int r, int c) {
    const auto& row = data.values[static_cast<size_t>(r)];
    return c < static_cast<int>(row.size()) ? row[static_cast<size_t>(c)] : std::nan("");
  };
  g.fill = [&data, value, range](int r, int c) {
    const double v = value(r, c);
    if (!std::isfinite(v)) return Rgba::hex(0xEEEEEE);
    return sample_color_map(data.color_map, static_cast<float>((v - range.min) / range.span()));
  };
  g.text = [&data, value](int r, int c) {
    const double v = value(r, c);
    return std::isfinite(v) ? fmt::format("{:.{}f}{}", v, data.decimals, data.value_suffix) : std::string("–");
  };
  g.highlighted = data.highlighted;
  g.colorbar = data.colorbar;
  g.colorbar_label = data.colorbar_label;
  g.colorbar_range = range;
  g.color_map = data.color_map;
  g.colorbar_suffix = data.value_suffix;
  draw_grid(scene, panel, g, style);
}

Scene heatmap_figure(const HeatmapData& data, const FigureOptions& options) {
  return standalone_figure(data, options, kHeatmapFigureWidth, kHeatmapFigureHeight, draw_heatmap);
}

}  // namespace slgp::render
