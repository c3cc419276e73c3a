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

// The colour bar's ticks for a bar `height` pixels tall: about five, fewer
// where their labels (`line` pixels high) would crowd.
std::vector<double> colorbar_ticks(Range range, float height, float line) {
  int target = 5;
  std::vector<double> ticks = nice_ticks(range, target);
  while (target > 1 && ticks.size() > 1 && height / static_cast<float>(ticks.size() - 1) < line + 1) {
    ticks = nice_ticks(range, --target);
  }
  if (ticks.size() > 1 && height / static_cast<float>(ticks.size() - 1) < line + 1) ticks = {range.min, range.max};
  return ticks;
}

std::string colorbar_label_at(const std::vector<double>& ticks, size_t k, const std::string& suffix) {
  return format_tick(ticks[k], ticks.size() > 1 ? ticks[1] - ticks[0] : 1) + suffix;
}

// Where the parts of a grid go.
struct GridLayout {
  Rect grid;
  float cell = 0;
  float label_size = 0;       // row and column labels: the tick size, smaller in small cells
  int label_step = 1;         // every label_step-th row and column is labelled (1: all)
  float column_rotation = 0;  // degrees: 0, 45, or 90 where 45 would crowd
  float column_label_extent = 0;
  float colorbar_label_width = 0;
};

// How far the column labels turn for cells `cell` wide, and at what size and
// step the labels fit (a label's height across a turned row of them is
// cell · sin(angle)).
void fit_grid_labels(const Scene& scene, GridLayout& layout, float column_label_width, const FigureStyle& style) {
  const Font& font = *scene.font();
  const auto height_at = [&](float size) { return font.metrics(size).ascent + font.metrics(size).descent + 1; };
  layout.label_size = style.tick_size;
  layout.label_step = 1;
  if (column_label_width <= layout.cell * 0.9f) {
    layout.column_rotation = 0;
  } else if (layout.cell * 0.7071f >= height_at(style.tick_size)) {
    layout.column_rotation = 45;
  } else {
    layout.column_rotation = 90;
  }
  constexpr float kSmallest = 7;
  while (layout.label_size > kSmallest && height_at(layout.label_size) > layout.cell) layout.label_size -= 0.5f;
  while (height_at(layout.label_size) > layout.cell * static_cast<float>(layout.label_step)) ++layout.label_step;
}

// Title on top, row labels on the left, column labels below, the colour bar
// on the right; the cells square, as large as the panel allows.
GridLayout layout_grid(const Scene& scene, const Rect& panel, const GridSpec& g, const FigureStyle& style) {
  const Font& font = *scene.font();
  const FontMetrics title_m = font.metrics(style.title_size), label_m = font.metrics(style.label_size),
                    tick_m = font.metrics(style.tick_size);
  float row_label_width = 0, column_label_width = 0;
  for (int r = 0; r < g.rows; ++r) row_label_width = std::max(row_label_width, font.measure(label_at(g.row_labels, r), style.tick_size));
  for (int c = 0; c < g.columns; ++c) {
    column_label_width = std::max(column_label_width, font.measure(label_at(g.column_labels, c), style.tick_size));
  }
  GridLayout layout;
  if (g.colorbar) {
    // The widest tick label of any tick count the bar may show.
    for (float height : {1e6f, 4 * tick_m.ascent, 3 * tick_m.ascent, 2 * tick_m.ascent, 0.0f}) {
      const std::vector<double> ticks = colorbar_ticks(g.colorbar_range, height, tick_m.ascent + tick_m.descent);
      for (size_t k = 0; k < ticks.size(); ++k) {
        layout.colorbar_label_width = std::max(
            layout.colorbar_label_width, font.measure(colorbar_label_at(ticks, k, g.colorbar_suffix), style.tick_size));
      }
    }
  }
  const float label_height = label_m.ascent + label_m.descent;
  const float top = style.padding + (g.title.empty() ? 0 : title_m.ascent + title_m.descent + 10);
  const float left = style.padding + (g.row_title.empty() ? 0 : label_height + 8) + row_label_width + 8;
  const float right = style.padding + (g.colorbar ? kColorbarGap + kColorbarWidth + 6 + layout.colorbar_label_width +
                                                        (g.colorbar_label.empty() ? 0 : label_height + 8)
                                                  : 0);
  const float available_width = panel.width - left - right;
  // The cells' size and the column labels' turn depend on each other: start
  // from the width's cells, turn further while the cells that leaves are too small.
  layout.cell = available_width / static_cast<float>(g.columns);
  for (int attempt = 0; attempt < 3; ++attempt) {
    fit_grid_labels(scene, layout, column_label_width, style);
    const float sine = std::sin(layout.column_rotation * 3.14159265f / 180.0f);
    const float scale = layout.label_size / style.tick_size;
    layout.column_label_extent = layout.column_rotation == 0 ? tick_m.ascent + tick_m.descent
                                                             : (column_label_width * sine + tick_m.ascent) * scale;
    const float bottom = style.padding + 6 + layout.column_label_extent + (g.column_title.empty() ? 0 : label_height + 8);
    const float available_height = panel.height - top - bottom;
    const float cell = std::max(4.0f, std::min(available_width / static_cast<float>(g.columns),
                                               available_height / static_cast<float>(g.rows)));
    const bool settled = cell == layout.cell;
    layout.cell = cell;
    const float grid_width = cell * static_cast<float>(g.columns), grid_height = cell * static_cast<float>(g.rows);
    // The block of cells and labels is centred in the space left under the title.
    layout.grid = {std::round(panel.x + left + (available_width - grid_width) / 2),
                   std::round(panel.y + top + std::max(0.0f, available_height - grid_height) / 2), grid_width,
                   grid_height};
    if (settled) break;
  }
  fit_grid_labels(scene, layout, column_label_width, style);
  return layout;
}

// The cells, their values (left out, all of them, where one does not fit its
// cell even at 7 px), the frame and the highlighted cells' dashed boxes.
void draw_grid_cells(Scene& scene, const GridLayout& layout, const GridSpec& g, const FigureStyle& style) {
  const float cell = layout.cell;
  const Rect& grid = layout.grid;
  const auto box_of = [&](int r, int c) {
    return Rect{grid.x + cell * static_cast<float>(c), grid.y + cell * static_cast<float>(r), cell, cell};
  };
  // Numbers grow with the cells (up to 1.4x the style's size) and shrink to fit them.
  constexpr float kSmallest = 7;
  const Font& font = *scene.font();
  const auto size_for = [&](const std::string& text) {
    float size = std::clamp(cell * 0.28f, 8.0f, style.value_size * 1.4f);
    while (size > kSmallest && scene.text_width(text, size) > cell - 4) size -= 0.5f;
    return size;
  };
  bool values_fit = true;
  for (int r = 0; r < g.rows && values_fit; ++r) {
    for (int c = 0; c < g.columns && values_fit; ++c) {
      const std::string text = g.text(r, c);
      if (text.empty()) continue;
      const float size = size_for(text);
      const FontMetrics m = font.metrics(size);
      values_fit = scene.text_width(text, size) <= cell - 2 && m.ascent + m.descent <= cell;
    }
  }
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.columns; ++c) {
      const Rect box = box_of(r, c);
      const Rgba fill = g.fill(r, c);
      scene.add_rect(box.inset(0.5f), fill);
      const std::string text = values_fit ? g.text(r, c) : std::string();
      if (!text.empty()) scene.add_text(text, box.center(), size_for(text), ink_on(fill), HAlign::kCenter, VAlign::kMiddle);
    }
  }
  scene.add_rect_outline(grid.inset(-1), Rgba::hex(0xBBBBBB), 1);
  for (const auto& [r, c] : g.highlighted) {
    if (r < 0 || r >= g.rows || c < 0 || c >= g.columns) continue;
    scene.add_rect_outline(box_of(r, c).inset(1), palette::kInk, 2.5f, {6, 4});
  }
}

// Row and column labels (every label_step-th), the axis titles (fitted to the
// grid's height and the panel's width) and the title.
void draw_grid_labels(Scene& scene, const Rect& panel, const GridLayout& layout, const GridSpec& g,
                      const FigureStyle& style) {
  const Font& font = *scene.font();
  const FontMetrics tick_m = font.metrics(layout.label_size), label_m = font.metrics(style.label_size);
  const float label_height = label_m.ascent + label_m.descent;
  const Rect& grid = layout.grid;
  const float cell = layout.cell;
  float row_label_width = 0;
  for (int r = 0; r < g.rows; r += layout.label_step) {
    row_label_width = std::max(row_label_width, font.measure(label_at(g.row_labels, r), style.tick_size));
    scene.add_text(label_at(g.row_labels, r), {grid.left() - 8, grid.y + cell * (static_cast<float>(r) + 0.5f)},
                   layout.label_size, palette::kInk, HAlign::kRight, VAlign::kMiddle);
  }
  for (int c = 0; c < g.columns; c += layout.label_step) {
    const float x = grid.x + cell * (static_cast<float>(c) + 0.5f);
    if (layout.column_rotation != 0) {
      scene.add_text(label_at(g.column_labels, c), {x + 3, grid.bottom() + 6 + tick_m.cap_height / 2},
                     layout.label_size, palette::kInk, HAlign::kRight, VAlign::kMiddle, layout.column_rotation);
    } else {
      scene.add_text(label_at(g.column_labels, c), {x, grid.bottom() + 6}, layout.label_size, palette::kInk,
                     HAlign::kCenter, VAlign::kTop);
    }
  }
  if (!g.column_title.empty()) {
    const FittedText title = fit_text(scene, g.column_title, style.label_size, style.tick_size,
                                      std::max(1.0f, panel.width - 2 * style.padding));
    const float half = scene.text_width(title.text, title.size) / 2;
    const float lo = panel.left() + style.padding + half, hi = panel.right() - style.padding - half;
    scene.add_text(title.text, {lo <= hi ? std::clamp(grid.center().x, lo, hi) : panel.center().x,
                                grid.bottom() + 6 + layout.column_label_extent + 8},
                   title.size, palette::kInk, HAlign::kCenter, VAlign::kTop);
  }
  if (!g.row_title.empty()) {
    const FittedText title = fit_text(scene, g.row_title, style.label_size, style.tick_size, std::max(1.0f, grid.height));
    scene.add_text(title.text, {grid.left() - 8 - row_label_width - 8 - label_height, grid.center().y}, title.size,
                   palette::kInk, HAlign::kCenter, VAlign::kTop, 90);
  }
  if (!g.title.empty()) add_title(scene, g.title, panel, grid.center().x, style);
}

// The colour bar right of the grid: the colour map, ticks and their labels,
// and its label (fitted to the bar's height).
void draw_colorbar(Scene& scene, const GridLayout& layout, const GridSpec& g, const FigureStyle& style) {
  const Rect bar{layout.grid.right() + kColorbarGap, layout.grid.top(), kColorbarWidth, layout.grid.height};
  constexpr int kSteps = 64;
  for (int k = 0; k < kSteps; ++k) {
    const float t0 = static_cast<float>(k) / kSteps;
    const Rect slice{bar.x, bar.bottom() - bar.height * (t0 + 1.0f / kSteps), bar.width, bar.height / kSteps + 0.5f};
    scene.add_rect(slice, sample_color_map(g.color_map, t0 + 0.5f / kSteps));
  }
  scene.add_rect_outline(bar.inset(-1), palette::kInk, 1);
  const PlotTransform t(bar, {0, 1}, g.colorbar_range);
  const FontMetrics tick_m = scene.font()->metrics(style.tick_size);
  const std::vector<double> ticks = colorbar_ticks(g.colorbar_range, bar.height, tick_m.ascent + tick_m.descent);
  for (size_t k = 0; k < ticks.size(); ++k) {
    const float y = std::floor(t.y_pixel(ticks[k])) + 0.5f;
    scene.add_line({bar.right(), y}, {bar.right() + 4, y}, palette::kInk, 1);
    scene.add_text(colorbar_label_at(ticks, k, g.colorbar_suffix), {bar.right() + 6, y}, style.tick_size,
                   palette::kMutedInk, HAlign::kLeft, VAlign::kMiddle);
  }
  if (!g.colorbar_label.empty()) {
    const FittedText label =
        fit_text(scene, g.colorbar_label, style.label_size, style.tick_size, std::max(1.0f, bar.height));
    scene.add_text(label.text, {bar.right() + 6 + layout.colorbar_label_width + 8, bar.center().y}, label.size,
                   palette::kInk, HAlign::kCenter, VAlign::kTop, 90);
  }
}

void draw_grid(Scene& scene, const Rect& panel, const GridSpec& g, const FigureStyle& style) {
  if (g.rows <= 0 || g.columns <= 0) return;
  const GridLayout layout = layout_grid(scene, panel, g, style);
  draw_grid_cells(scene, layout, g, style);
  draw_grid_labels(scene, panel, layout, g, style);
  if (g.colorbar) draw_colorbar(scene, layout, g, style);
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
