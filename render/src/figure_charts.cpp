// Line plots (with bands and dashed reference lines), grouped bar charts (with
// error bars and hatching) and scatter plots (with labelled points and shaded
// regions), all on the shared axes of plot.h.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>

#include <fmt/format.h>

#include "figure_scene.h"
#include "slgp/render/figures.h"

namespace slgp::render {
namespace {

constexpr float kReferenceLabelGap = 4;

Rgba color_of(const std::optional<Rgba>& color, int index) { return color ? *color : series_color(index); }

std::vector<double> reference_values(const std::vector<ReferenceLine>& lines, bool horizontal) {
  std::vector<double> values;
  for (const auto& l : lines) {
    if (l.horizontal == horizontal) values.push_back(l.value);
  }
  return values;
}


// Draws the reference lines themselves (under the data).
void draw_reference_lines(Scene& scene, const PlotTransform& t, const std::vector<ReferenceLine>& lines) {
  const Rect& plot = t.area();
  for (const ReferenceLine& line : lines) {
    if (line.horizontal && t.y_range().contains(line.value)) {
      const float y = t.y_pixel(line.value);
      scene.add_line({plot.left(), y}, {plot.right(), y}, line.color, line.width, line.dash);
    } else if (!line.horizontal && t.x_range().contains(line.value)) {
      const float x = t.x_pixel(line.value);
      scene.add_line({x, plot.top()}, {x, plot.bottom()}, line.color, line.width, line.dash);
    }
  }
}

// Writes each reference line's label (over the data) at whichever end and side
// of its line covers the fewest of `avoid`, on a light backing so it reads over
// bars and bands. Returns the label boxes.
std::vector<Rect> draw_reference_labels(Scene& scene, const PlotTransform& t, const std::vector<ReferenceLine>& lines,
                                        std::span<const Point> avoid, const FigureStyle& style) {
  std::vector<Rect> boxes;
  const Rect& plot = t.area();
  constexpr float g = kReferenceLabelGap;
  for (const ReferenceLine& line : lines) {
    if (line.label.empty()) continue;
    std::vector<Text> candidates;
    const auto make = [&](Point p, HAlign h, VAlign v) {
      candidates.push_back(Text{line.label, p, style.legend_size, line.color, h, v});
    };
    if (line.horizontal) {
      if (!t.y_range().contains(line.value)) continue;
      const float y = t.y_pixel(line.value);
      make({plot.right() - g, y - g}, HAlign::kRight, VAlign::kBottom);
      make({plot.right() - g, y + g}, HAlign::kRight, VAlign::kTop);
      make({plot.left() + g, y - g}, HAlign::kLeft, VAlign::kBottom);
      make({plot.left() + g, y + g}, HAlign::kLeft, VAlign::kTop);
    } else {
      if (!t.x_range().contains(line.value)) continue;
      const float x = t.x_pixel(line.value);
      make({x + g, plot.top() + g}, HAlign::kLeft, VAlign::kTop);
      make({x - g, plot.top() + g}, HAlign::kRight, VAlign::kTop);
      make({x + g, plot.bottom() - g}, HAlign::kLeft, VAlign::kBottom);
      make({x - g, plot.bottom() - g}, HAlign::kRight, VAlign::kBottom);
    }
    size_t best = 0, best_count = SIZE_MAX;
    for (size_t k = 0; k < candidates.size(); ++k) {
      const Rect box = scene.text_bounds(candidates[k]);
      if (!plot.contains(box)) continue;
      const Rect padded = box.inset(-2);
      size_t count = 0;
      for (const Point& p : avoid) count += padded.contains(p);
      for (const Rect& other : boxes) count += other.overlaps(padded) ? 1000 : 0;
      if (count < best_count) best = k, best_count = count;
    }
    const Rect box = scene.text_bounds(candidates[best]);
    scene.add_rect(box.inset(-2, -1, -2, -1), palette::kWhite.with_alpha(0.8f));
    boxes.push_back(scene.add_text(candidates[best]));
  }
  return boxes;
}

// Points along a polyline at most `step` pixels apart (so that a box over a
// long segment still sees it).
void add_dense_points(std::vector<Point>& out, std::span<const Point> points, float step = 4) {
  for (size_t k = 0; k + 1 < points.size(); ++k) {
    const Point a = points[k], b = points[k + 1];
    const int n = std::max(1, static_cast<int>(std::hypot(b.x - a.x, b.y - a.y) / step));
    for (int i = 0; i < n; ++i) out.push_back(a + (b - a) * (static_cast<float>(i) / static_cast<float>(n)));
  }
  if (!points.empty()) out.push_back(points.back());
}

// Points a legend should not cover: the corners and centre of each box.
void add_box_points(std::vector<Point>& avoid, const Rect& r) {
  avoid.insert(avoid.end(), {{r.left(), r.top()}, {r.right(), r.top()}, {r.left(), r.bottom()},
                             {r.right(), r.bottom()}, r.center()});
}

}  // namespace

// ---------------------------------------------------------------------------
// Line plot

void draw_line_plot(Scene& scene, const Rect& panel, const LinePlotData& data, const FigureStyle& style) {
  std::vector<double> xs, ys;
  for (const LineSeries& s : data.series) {
    xs.insert(xs.end(), s.x.begin(), s.x.end());
    ys.insert(ys.end(), s.y.begin(), s.y.end());
    ys.insert(ys.end(), s.band_low.begin(), s.band_low.end());
    ys.insert(ys.end(), s.band_high.begin(), s.band_high.end());
  }
  const std::vector<double> ref_y = reference_values(data.reference_lines, true);
  const std::vector<double> ref_x = reference_values(data.reference_lines, false);
  ys.insert(ys.end(), ref_y.begin(), ref_y.end());
  xs.insert(xs.end(), ref_x.begin(), ref_x.end());
  const Range x_data = data_range(xs), y_data = data_range(ys);

  AxesSpec spec;
  spec.title = data.title;
  spec.x.label = data.x_label;
  spec.y.label = data.y_label;
  spec.x.range = data.x_range ? *data.x_range : nice_range(x_data.min, x_data.max);
  spec.y.range = data.y_range ? *data.y_range : nice_range(y_data.min, y_data.max);
  spec.x.grid = false;
  const PlotTransform t = draw_axes(scene, panel, spec, style);
  const Rect& plot = t.area();
  auto clamp_y = [&](double y) { return std::clamp(y, t.y_range().min, t.y_range().max); };

  // Bands under everything else.
  for (size_t k = 0; k < data.series.size(); ++k) {
    const LineSeries& s = data.series[k];
    const size_t n = std::min({s.x.size(), s.band_low.size(), s.band_high.size()});
    if (n < 2) continue;
    Triangles band;
    band.color = color_of(s.color, static_cast<int>(k)).with_alpha(0.18f);
    for (size_t i = 0; i + 1 < n; ++i) {
      const Point a = t.to_pixels(s.x[i], clamp_y(s.band_low[i])), b = t.to_pixels(s.x[i + 1], clamp_y(s.band_low[i + 1]));
      const Point c = t.to_pixels(s.x[i + 1], clamp_y(s.band_high[i + 1])), d = t.to_pixels(s.x[i], clamp_y(s.band_high[i]));
      band.vertices.insert(band.vertices.end(), {a, b, c, a, c, d});
    }
    scene.add(std::move(band));
  }
  draw_reference_lines(scene, t, data.reference_lines);
  std::vector<Point> avoid;
  for (size_t k = 0; k < data.series.size(); ++k) {
    const LineSeries& s = data.series[k];
    for (const auto* edge : {&s.band_low, &s.band_high}) {
      std::vector<Point> pixels;
      for (size_t i = 0; i < std::min(s.x.size(), edge->size()); ++i) {
        pixels.push_back(t.to_pixels(s.x[i], clamp_y((*edge)[i])));
      }
      add_dense_points(avoid, pixels);
    }
  }

  std::vector<LegendEntry> legend;
  for (size_t k = 0; k < data.series.size(); ++k) {
    const LineSeries& s = data.series[k];
    const Rgba color = color_of(s.color, static_cast<int>(k));
    const float width = s.width > 0 ? s.width : style.line_width;
    std::vector<Point> pixels;
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      pixels.push_back(t.to_pixels(s.x[i], s.y[i]));
    }
    for (auto& piece : clip_polyline(pixels, plot)) {
      Polyline line;
      line.points = std::move(piece);
      line.color = color;
      line.width = width;
      line.dash = s.dash;
      line.cap = s.dash.empty() ? LineCap::kRound : LineCap::kButt;
      scene.add_polyline(std::move(line));
    }
    if (s.markers) {
      for (const Point& p : pixels) {
        if (plot.contains(p)) scene.add_marker({p, s.marker, 7, color, palette::kWhite, 1});
      }
    }
    add_dense_points(avoid, pixels);
    if (!s.name.empty()) {
      LegendEntry entry = LegendEntry::line(s.name, color, width, s.dash);
      if (s.markers) entry.kind = LegendEntry::Kind::kLineAndMarker, entry.marker = s.marker;
      legend.push_back(std::move(entry));
    }
  }
  for (const Rect& box : draw_reference_labels(scene, t, data.reference_lines, avoid, style)) add_box_points(avoid, box);
  draw_legend(scene, plot, legend, data.legend, style, avoid);
}

Scene line_plot_figure(const LinePlotData& data, const FigureOptions& options) {
  return standalone_figure(data, options, kLinePlotWidth, kLinePlotHeight, draw_line_plot);
}

// ---------------------------------------------------------------------------
// Bar chart

void draw_bar_chart(Scene& scene, const Rect& panel, const BarChartData& data, const FigureStyle& style) {
  const size_t categories = data.categories.size();
  const size_t series_count = std::max<size_t>(1, data.series.size());
  std::vector<double> extents = {0.0};
  for (const BarSeries& s : data.series) {
    for (size_t c = 0; c < s.values.size(); ++c) {
      const double e = c < s.errors.size() ? std::abs(s.errors[c]) : 0.0;
      extents.push_back(s.values[c] + e);
      extents.push_back(s.values[c] - e);
    }
  }
  for (double v : reference_values(data.reference_lines, true)) extents.push_back(v);
  Range y = data_range(extents);
  // Headroom for the value labels over the bars.
  if (data.value_labels && y.max > 0) y.max += 0.06 * y.span();

  AxesSpec spec;
  spec.title = data.title;
  spec.x.label = data.x_label;
  spec.y.label = data.y_label;
  spec.y.range = data.y_range ? *data.y_range : nice_range(std::min(0.0, y.min), y.max);
  spec.x.range = {0, static_cast<double>(std::max<size_t>(categories, 1))};
  spec.x.grid = false;
  for (size_t c = 0; c < categories; ++c) {
    spec.x.ticks.push_back(static_cast<double>(c) + 0.5);
    spec.x.tick_labels.push_back(data.categories[c]);
  }
  // Long category names turn 30 degrees when they would not fit their slot. The
  // slot width is estimated from the panel (the plot is a little narrower).
  const float slot_estimate = panel.width * 0.85f / static_cast<float>(std::max<size_t>(categories, 1));
  for (const std::string& name : data.categories) {
    if (scene.text_width(name, style.tick_size) > slot_estimate * 0.92f) spec.x.tick_rotation = 30;
  }
  const PlotTransform t = draw_axes(scene, panel, spec, style);
  const Rect& plot = t.area();
  const float slot = plot.width / static_cast<float>(std::max<size_t>(categories, 1));
  const float group = slot * (series_count == 1 ? 0.62f : 0.8f);
  const float bar = group / static_cast<float>(series_count);
  const float zero = t.y_pixel(std::clamp(0.0, t.y_range().min, t.y_range().max));
  draw_reference_lines(scene, t, data.reference_lines);

  std::vector<Point> avoid;
  struct ValueLabel {
    std::string text;
    Point anchor;
  };
  std::vector<ValueLabel> labels;
  for (size_t s = 0; s < data.series.size(); ++s) {
    const BarSeries& series = data.series[s];
    const Rgba base = color_of(series.color, static_cast<int>(s));
    for (size_t c = 0; c < std::min(categories, series.values.size()); ++c) {
      const double v = series.values[c];
      if (!std::isfinite(v)) continue;
      const Rgba color = c < series.bar_colors.size() ? series.bar_colors[c] : base;
      const float x0 = plot.left() + slot * static_cast<float>(c) + (slot - group) / 2 + bar * static_cast<float>(s);
      const float top = t.y_pixel(std::clamp(v, t.y_range().min, t.y_range().max));
      const Rect r = Rect::from_corners(x0 + 1, top, x0 + bar - 1, zero);
      scene.add_rect(r, color);
      if (std::find(series.hatched.begin(), series.hatched.end(), static_cast<int>(c)) != series.hatched.end()) {
        add_hatching(scene, r, palette::kWhite.with_alpha(0.85f), 6, 1.5f);
      }
      for (float yy = r.top(); yy <= r.bottom(); yy += 6) {
        for (float xx = r.left(); xx <= r.right(); xx += 6) avoid.push_back({xx, yy});
      }
      add_box_points(avoid, r);
      double label_top = v;
      if (c < series.errors.size() && std::isfinite(series.errors[c]) && series.errors[c] != 0) {
        const double e = std::abs(series.errors[c]);
        const float cx = x0 + bar / 2;
        const float y_lo = t.y_pixel(std::clamp(v - e, t.y_range().min, t.y_range().max));
        const float y_hi = t.y_pixel(std::clamp(v + e, t.y_range().min, t.y_range().max));
        const float cap = std::max(3.0f, bar * 0.18f);
        scene.add_line({cx, y_lo}, {cx, y_hi}, palette::kInk, 1.5f);
        scene.add_line({cx - cap, y_lo}, {cx + cap, y_lo}, palette::kInk, 1.5f);
        scene.add_line({cx - cap, y_hi}, {cx + cap, y_hi}, palette::kInk, 1.5f);
        label_top = v + e;
      }
      if (data.value_labels) {
        labels.push_back({fmt::format("{:.{}f}{}", v, data.value_decimals, data.value_suffix),
                          {x0 + bar / 2, t.y_pixel(std::clamp(label_top, t.y_range().min, t.y_range().max)) - 3}});
      }
    }
  }
  // Value labels shrink to fit their bar, and are left out when even the smallest does not.
  for (const ValueLabel& label : labels) {
    float size = style.value_size;
    while (size > 8 && scene.text_width(label.text, size) > slot / static_cast<float>(series_count) - 2) size -= 0.5f;
    if (scene.text_width(label.text, size) > slot / static_cast<float>(series_count) + 2) continue;
    const Rect box = scene.add_text(label.text, label.anchor, size, palette::kInk, HAlign::kCenter, VAlign::kBottom);
    add_box_points(avoid, box);
  }
  for (const Rect& box : draw_reference_labels(scene, t, data.reference_lines, avoid, style)) add_box_points(avoid, box);

  if (data.series.size() > 1) {
    std::vector<LegendEntry> legend;
    for (size_t s = 0; s < data.series.size(); ++s) {
      legend.push_back(LegendEntry::patch(data.series[s].name, color_of(data.series[s].color, static_cast<int>(s))));
    }
    draw_legend(scene, plot, legend, data.legend, style, avoid);
  }
}

Scene bar_chart_figure(const BarChartData& data, const FigureOptions& options) {
  return standalone_figure(data, options, kBarChartWidth, kBarChartHeight, draw_bar_chart);
}

// ---------------------------------------------------------------------------
// Scatter

void draw_scatter(Scene& scene, const Rect& panel, const ScatterData& data, const FigureStyle& style) {
  std::vector<double> xs, ys;
  for (const ScatterPoint& p : data.points) xs.push_back(p.x), ys.push_back(p.y);
  for (const ShadedRegion& r : data.regions) {
    xs.insert(xs.end(), {r.x.min, r.x.max});
    ys.insert(ys.end(), {r.y.min, r.y.max});
  }
  Range x = data_range(xs), y = data_range(ys);
  const double x_pad = 0.06 * std::max(x.span(), 1e-9), y_pad = 0.06 * std::max(y.span(), 1e-9);
  AxesSpec spec;
  spec.title = data.title;
  spec.x.label = data.x_label;
  spec.y.label = data.y_label;
  spec.x.range = data.x_range ? *data.x_range : nice_range(x.min - x_pad, x.max + x_pad);
  spec.y.range = data.y_range ? *data.y_range : nice_range(y.min - y_pad, y.max + y_pad);
  spec.box = true;
  const PlotTransform t = draw_axes(scene, panel, spec, style);
  const Rect& plot = t.area();

  std::vector<Rect> occupied;
  for (const ShadedRegion& region : data.regions) {
    const Rect r = Rect::from_corners(t.x_pixel(std::max(region.x.min, t.x_range().min)),
                                      t.y_pixel(std::min(region.y.max, t.y_range().max)),
                                      t.x_pixel(std::min(region.x.max, t.x_range().max)),
                                      t.y_pixel(std::max(region.y.min, t.y_range().min)));
    scene.add_rect(r, region.color);
    scene.add_rect_outline(r, region.color.with_alpha(0.6f), 1, {4, 3});
    if (!region.label.empty()) {
      const Rgba ink = mix(Rgba{region.color.r, region.color.g, region.color.b, 255}, palette::kInk, 0.45f);
      occupied.push_back(scene.add_text(region.label, {r.left() + 6, r.top() + 5}, style.legend_size, ink,
                                        HAlign::kLeft, VAlign::kTop));
    }
  }
  std::vector<Point> centers;
  for (const ScatterPoint& p : data.points) centers.push_back(t.to_pixels(p.x, p.y));
  for (size_t k = 0; k < data.points.size(); ++k) {
    const float r = marker_radius(data.points[k].shape, data.points[k].size) + 1;
    occupied.push_back({centers[k].x - r, centers[k].y - r, 2 * r, 2 * r});
  }
  for (size_t k = 0; k < data.points.size(); ++k) {
    const ScatterPoint& p = data.points[k];
    scene.add_marker({centers[k], p.shape, p.size, color_of(p.color, static_cast<int>(k)), palette::kInk.with_alpha(0.8f),
                      1.25f});
  }
  // Labels: the first of eight positions around the point that stays inside the
  // plot and clear of other labels and markers.
  for (size_t k = 0; k < data.points.size(); ++k) {
    const ScatterPoint& p = data.points[k];
    if (p.label.empty()) continue;
    // Coincident points (SLGP and SLGP_lang) share a spot: keep clear of the largest marker there.
    float reach = marker_radius(p.shape, p.size);
    for (size_t other = 0; other < data.points.size(); ++other) {
      if (std::hypot(centers[other].x - centers[k].x, centers[other].y - centers[k].y) < 1) {
        reach = std::max(reach, marker_radius(data.points[other].shape, data.points[other].size));
      }
    }
    const float d = reach + 5;
    struct Candidate {
      Point offset;
      HAlign h;
      VAlign v;
    };
    const Candidate candidates[] = {
        {{d, 0}, HAlign::kLeft, VAlign::kMiddle},           {{d * 0.7f, -d * 0.7f}, HAlign::kLeft, VAlign::kBottom},
        {{-d * 0.7f, -d * 0.7f}, HAlign::kRight, VAlign::kBottom}, {{-d, 0}, HAlign::kRight, VAlign::kMiddle},
        {{d * 0.7f, d * 0.7f}, HAlign::kLeft, VAlign::kTop},       {{-d * 0.7f, d * 0.7f}, HAlign::kRight, VAlign::kTop},
        {{0, -d}, HAlign::kCenter, VAlign::kBottom},                {{0, d}, HAlign::kCenter, VAlign::kTop},
    };
    std::optional<Text> chosen, fallback;
    for (const Candidate& c : candidates) {
      Text text{p.label, centers[k] + c.offset, style.legend_size, palette::kInk, c.h, c.v};
      const Rect box = scene.text_bounds(text);
      if (!plot.contains(box)) continue;
      if (!fallback) fallback = text;
      const bool clear = std::none_of(occupied.begin(), occupied.end(), [&](const Rect& o) { return o.overlaps(box); });
      if (clear) {
        chosen = text;
        break;
      }
    }
    if (!chosen) chosen = fallback;
    if (chosen) occupied.push_back(scene.add_text(*chosen));
  }
}

Scene scatter_figure(const ScatterData& data, const FigureOptions& options) {
  return standalone_figure(data, options, kScatterWidth, kScatterHeight, draw_scatter);
}

}  // namespace slgp::render
