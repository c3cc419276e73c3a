// Line plots (with bands and dashed reference lines), grouped bar charts (with
// error bars and hatching) and scatter plots (with labelled points and shaded
// regions), all on the shared axes of plot.h.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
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

// The places a reference line's label may take: at either end of the line, on
// either side (the first four), then along it (a quarter, half and three
// quarters of the way).
std::vector<Text> reference_label_places(const PlotTransform& t, const ReferenceLine& line, const FigureStyle& style) {
  std::vector<Text> places;
  const Rect& plot = t.area();
  constexpr float g = kReferenceLabelGap;
  const auto make = [&](Point p, HAlign h, VAlign v) {
    places.push_back(Text{line.label, p, style.legend_size, line.color, h, v});
  };
  if (line.horizontal) {
    const float y = t.y_pixel(line.value);
    make({plot.right() - g, y - g}, HAlign::kRight, VAlign::kBottom);
    make({plot.right() - g, y + g}, HAlign::kRight, VAlign::kTop);
    make({plot.left() + g, y - g}, HAlign::kLeft, VAlign::kBottom);
    make({plot.left() + g, y + g}, HAlign::kLeft, VAlign::kTop);
    for (float f : {0.75f, 0.5f, 0.25f}) {
      make({plot.left() + plot.width * f, y - g}, HAlign::kCenter, VAlign::kBottom);
      make({plot.left() + plot.width * f, y + g}, HAlign::kCenter, VAlign::kTop);
    }
  } else {
    const float x = t.x_pixel(line.value);
    make({x + g, plot.top() + g}, HAlign::kLeft, VAlign::kTop);
    make({x - g, plot.top() + g}, HAlign::kRight, VAlign::kTop);
    make({x + g, plot.bottom() - g}, HAlign::kLeft, VAlign::kBottom);
    make({x - g, plot.bottom() - g}, HAlign::kRight, VAlign::kBottom);
    for (float f : {0.25f, 0.5f, 0.75f}) {
      make({x + g, plot.top() + plot.height * f}, HAlign::kLeft, VAlign::kMiddle);
      make({x - g, plot.top() + plot.height * f}, HAlign::kRight, VAlign::kMiddle);
    }
  }
  return places;
}

// Writes each reference line's label (over the data) at whichever end and side
// of its line covers the fewest of `avoid`, on a light backing so it reads over
// bars and bands; clear of `keep_clear` and of the other reference labels,
// further along the line where both ends are taken. Returns the label boxes.
std::vector<Rect> draw_reference_labels(Scene& scene, const PlotTransform& t, const std::vector<ReferenceLine>& lines,
                                        std::span<const Point> avoid, const FigureStyle& style,
                                        std::span<const Rect> keep_clear = {}) {
  constexpr size_t kEnds = 4;        // the places at the line's ends, preferred
  constexpr size_t kCovered = 1000;  // the cost of covering a label
  std::vector<Rect> boxes;
  const Rect& plot = t.area();
  for (const ReferenceLine& line : lines) {
    if (line.label.empty() || !(line.horizontal ? t.y_range() : t.x_range()).contains(line.value)) continue;
    const std::vector<Text> candidates = reference_label_places(t, line, style);
    size_t best = 0, best_count = SIZE_MAX;
    for (size_t k = 0; k < candidates.size(); ++k) {
      if (k == kEnds && best_count < kCovered) break;  // an end is clear of labels
      const Rect box = scene.text_bounds(candidates[k]);
      if (!plot.contains(box)) continue;
      const Rect padded = box.inset(-2);
      size_t count = 0;
      for (const Point& p : avoid) count += padded.contains(p);
      for (const Rect& other : boxes) count += other.overlaps(padded) ? kCovered : 0;
      for (const Rect& other : keep_clear) count += other.overlaps(padded) ? kCovered : 0;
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
  const std::vector<Rect> labels = draw_reference_labels(scene, t, data.reference_lines, avoid, style);
  for (const Rect& box : labels) add_box_points(avoid, box);
  draw_legend(scene, plot, legend, data.legend, style, avoid, labels);
}

Scene line_plot_figure(const LinePlotData& data, const FigureOptions& options) {
  return standalone_figure(data, options, kLinePlotWidth, kLinePlotHeight, draw_line_plot);
}

// ---------------------------------------------------------------------------
// Bar chart

namespace {

// How far category names turn: not at all when each fits its slot, else 30
// degrees, steeper where the slots are too narrow for turned names to clear
// each other (two neighbours lie slot · sin(angle) apart across their lines).
float category_rotation(const Scene& scene, const std::vector<std::string>& categories, float slot,
                        const FigureStyle& style) {
  const bool fits = std::all_of(categories.begin(), categories.end(), [&](const std::string& name) {
    return scene.text_width(name, style.tick_size) <= slot * 0.92f;
  });
  if (fits) return 0;
  const FontMetrics m = scene.font()->metrics(style.tick_size);
  const float across = m.ascent + m.descent + 1;
  for (float angle : {30.0f, 45.0f, 60.0f}) {
    if (slot * 0.9f * std::sin(angle * 3.14159265f / 180.0f) >= across) return angle;
  }
  return 90;
}

// A value to write over its bar.
struct ValueLabel {
  std::string text;
  Point anchor;          // the centre of the bar's top (or its error bar's), 3 px above
  Rect bar;
  Rgba color;            // the bar's
  bool has_error = false;
};

// The value labels as drawn: shrunk to fit `room` (a bar's share of its
// category's slot; left out where even the smallest does not fit), inside the
// top of the bar where the plot has no room above it (left out where an error
// bar is there), and left out where they would cover one placed before them.
std::vector<Text> value_label_texts(const Scene& scene, const std::vector<ValueLabel>& labels, float room,
                                    const Rect& plot, const FigureStyle& style) {
  std::vector<Text> texts;
  std::vector<Rect> boxes;
  for (const ValueLabel& label : labels) {
    float size = style.value_size;
    while (size > 8 && scene.text_width(label.text, size) > room - 2) size -= 0.5f;
    if (scene.text_width(label.text, size) > room + 2) continue;
    Text text{label.text, label.anchor, size, palette::kInk, HAlign::kCenter, VAlign::kBottom};
    if (scene.text_bounds(text).top() < plot.top()) {
      if (label.has_error) continue;
      text.position = {label.anchor.x, label.bar.top() + 3};
      text.v_align = VAlign::kTop;
      text.color = ink_on(label.color);
      if (!label.bar.contains(scene.text_bounds(text))) continue;
    }
    const Rect box = scene.text_bounds(text);
    if (std::any_of(boxes.begin(), boxes.end(), [&](const Rect& other) { return other.overlaps(box); })) continue;
    boxes.push_back(box);
    texts.push_back(std::move(text));
  }
  return texts;
}

// The value axis: from 0 (or below) to the tallest bar with its error bar and
// the reference lines, with headroom for the value labels.
Range bar_value_range(const BarChartData& data) {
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
  if (data.value_labels && y.max > 0) y.max += 0.06 * y.span();
  return data.y_range ? *data.y_range : nice_range(std::min(0.0, y.min), y.max);
}

}  // namespace

void draw_bar_chart(Scene& scene, const Rect& panel, const BarChartData& data, const FigureStyle& style) {
  const size_t categories = data.categories.size();
  const size_t series_count = std::max<size_t>(1, data.series.size());
  AxesSpec spec;
  spec.title = data.title;
  spec.x.label = data.x_label;
  spec.y.label = data.y_label;
  spec.y.range = bar_value_range(data);
  spec.x.range = {0, static_cast<double>(std::max<size_t>(categories, 1))};
  spec.x.grid = false;
  for (size_t c = 0; c < categories; ++c) {
    spec.x.ticks.push_back(static_cast<double>(c) + 0.5);
    spec.x.tick_labels.push_back(data.categories[c]);
  }
  // The slot width is estimated from the panel (the plot is a little narrower).
  spec.x.tick_rotation = category_rotation(
      scene, data.categories, panel.width * 0.85f / static_cast<float>(std::max<size_t>(categories, 1)), style);
  const PlotTransform t = draw_axes(scene, panel, spec, style);
  const Rect& plot = t.area();
  const float slot = plot.width / static_cast<float>(std::max<size_t>(categories, 1));
  const float group = slot * (series_count == 1 ? 0.62f : 0.8f);
  const float bar = group / static_cast<float>(series_count);
  const float zero = t.y_pixel(std::clamp(0.0, t.y_range().min, t.y_range().max));
  draw_reference_lines(scene, t, data.reference_lines);

  std::vector<Point> avoid;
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
      const bool has_error = c < series.errors.size() && std::isfinite(series.errors[c]) && series.errors[c] != 0;
      if (has_error) {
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
                          {x0 + bar / 2, t.y_pixel(std::clamp(label_top, t.y_range().min, t.y_range().max)) - 3}, r,
                          color, has_error});
      }
    }
  }
  // Value labels, then the reference labels clear of them, then the value
  // labels that a reference label still covers are left out.
  const std::vector<Text> values = value_label_texts(scene, labels, slot / static_cast<float>(series_count), plot, style);
  std::vector<Rect> value_boxes;
  for (const Text& text : values) value_boxes.push_back(scene.text_bounds(text));
  for (const Rect& box : value_boxes) add_box_points(avoid, box);
  std::vector<Rect> placed = draw_reference_labels(scene, t, data.reference_lines, avoid, style, value_boxes);
  const size_t reference_labels = placed.size();
  for (size_t k = 0; k < values.size(); ++k) {
    const auto covers = [&](const Rect& r) { return r.overlaps(value_boxes[k]); };
    if (std::none_of(placed.begin(), placed.begin() + static_cast<std::ptrdiff_t>(reference_labels), covers)) {
      placed.push_back(scene.add_text(values[k]));
    }
  }
  for (const Rect& box : placed) add_box_points(avoid, box);

  if (data.series.size() > 1) {
    std::vector<LegendEntry> legend;
    for (size_t s = 0; s < data.series.size(); ++s) {
      legend.push_back(LegendEntry::patch(data.series[s].name, color_of(data.series[s].color, static_cast<int>(s))));
    }
    draw_legend(scene, plot, legend, data.legend, style, avoid, placed);
  }
}

Scene bar_chart_figure(const BarChartData& data, const FigureOptions& options) {
  return standalone_figure(data, options, kBarChartWidth, kBarChartHeight, draw_bar_chart);
}

// ---------------------------------------------------------------------------
// Scatter

namespace {

constexpr int kLabelRings = 5;  // distances from a marker a label may take
constexpr float kMarkerLabelGap = 5;  // between a marker and its label
constexpr size_t kPlacesBeside = 8;  // the first places, beside the marker (no leader line)
constexpr Rgba kLeaderColor = Rgba::hex(0x777777);

// Points whose markers overlap, labelled together; `reach` is how far their
// markers reach from `center`.
struct PointGroup {
  std::vector<size_t> members;  // in the points' order
  Point center;
  float reach = 0;
};

// The groups of points with overlapping markers (chains of them), the
// largest first, otherwise in the points' order.
std::vector<PointGroup> point_groups(const ScatterData& data, std::span<const Point> centers) {
  const size_t n = data.points.size();
  std::vector<float> radius(n);
  for (size_t k = 0; k < n; ++k) radius[k] = marker_radius(data.points[k].shape, data.points[k].size);
  std::vector<size_t> group(n);
  for (size_t k = 0; k < n; ++k) group[k] = k;
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = a + 1; b < n; ++b) {
      if (std::hypot(centers[a].x - centers[b].x, centers[a].y - centers[b].y) >= radius[a] + radius[b]) continue;
      const size_t from = group[b], to = group[a];
      for (size_t& g : group) g = g == from ? to : g;
    }
  }
  std::vector<PointGroup> groups;
  for (size_t k = 0; k < n; ++k) {
    if (group[k] != k) continue;
    PointGroup g;
    for (size_t m = 0; m < n; ++m) {
      if (group[m] == k) g.members.push_back(m), g.center = g.center + centers[m];
    }
    g.center = g.center * (1.0f / static_cast<float>(g.members.size()));
    for (size_t m : g.members) {
      g.reach = std::max(g.reach, std::hypot(centers[m].x - g.center.x, centers[m].y - g.center.y) + radius[m]);
    }
    groups.push_back(std::move(g));
  }
  std::stable_sort(groups.begin(), groups.end(),
                   [](const PointGroup& a, const PointGroup& b) { return a.members.size() > b.members.size(); });
  return groups;
}

// A place for a label: its anchor and alignment.
struct LabelPlace {
  Point anchor;
  HAlign h;
  VAlign v;
};

// Where a label may go: eight places around the marker at `d` from its
// centre (right, upper right, upper left, left, lower right, lower left,
// above, below; kPlacesBeside), then places further out nearest first: the
// eight again ring after ring, and stacked a line at a time above and below
// the right and left places and in columns beyond them.
std::vector<LabelPlace> label_places(Point center, float d, float line) {
  struct Around {
    Point direction;
    HAlign h;
    VAlign v;
  };
  constexpr float kDiagonal = 0.7f;
  constexpr Around kAround[] = {
      {{1, 0}, HAlign::kLeft, VAlign::kMiddle},           {{kDiagonal, -kDiagonal}, HAlign::kLeft, VAlign::kBottom},
      {{-kDiagonal, -kDiagonal}, HAlign::kRight, VAlign::kBottom}, {{-1, 0}, HAlign::kRight, VAlign::kMiddle},
      {{kDiagonal, kDiagonal}, HAlign::kLeft, VAlign::kTop},       {{-kDiagonal, kDiagonal}, HAlign::kRight, VAlign::kTop},
      {{0, -1}, HAlign::kCenter, VAlign::kBottom},                {{0, 1}, HAlign::kCenter, VAlign::kTop},
  };
  std::vector<LabelPlace> places;
  for (const Around& a : kAround) places.push_back({center + a.direction * d, a.h, a.v});
  std::vector<std::pair<float, LabelPlace>> further;  // with how far each lies from the marker
  for (int ring = 1; ring < kLabelRings; ++ring) {
    const float r = d + line * static_cast<float>(ring);
    for (const Around& a : kAround) further.push_back({r, {center + a.direction * r, a.h, a.v}});
  }
  for (int column = 0; column < kLabelRings; ++column) {
    const float dx = d + 2 * line * static_cast<float>(column);
    for (int step = column == 0 ? 1 : 0; step <= 2 * kLabelRings; ++step) {
      for (const float side : {1.0f, -1.0f}) {
        for (const float up : {-1.0f, 1.0f}) {
          const float dy = up * line * static_cast<float>(step);
          further.push_back({std::hypot(dx, dy), {center + Point{side * dx, dy},
                                                  side > 0 ? HAlign::kLeft : HAlign::kRight, VAlign::kMiddle}});
        }
      }
    }
  }
  std::stable_sort(further.begin(), further.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [distance, place] : further) places.push_back(place);
  return places;
}

// Lines of labels at a place, one under the other, aligned as the place says
// (a single line is one Text at the anchor).
std::vector<Text> label_block(std::span<const std::string> lines, const LabelPlace& place, float line,
                              const FigureStyle& style) {
  const float n = static_cast<float>(lines.size());
  const float first = place.v == VAlign::kTop ? 0 : place.v == VAlign::kBottom ? -(n - 1) * line : -(n - 1) * line / 2;
  std::vector<Text> block;
  for (size_t k = 0; k < lines.size(); ++k) {
    block.push_back(Text{lines[k], place.anchor + Point{0, first + line * static_cast<float>(k)}, style.legend_size,
                         palette::kInk, place.h, place.v});
  }
  return block;
}

// Where a leader line from a marker at `center` meets its label's box.
Point leader_end(const Rect& box, Point center) {
  return {std::clamp(center.x, box.left(), box.right()), std::clamp(center.y, box.top(), box.bottom())};
}

// The labels at the first of `places` inside the plot and clear of every
// marker and of the labels placed before, with the leader line of a place
// further out than kPlacesBeside (from the markers' `reach` around `center`)
// clear of those labels too.
std::optional<std::vector<Text>> place_labels(const Scene& scene, const Rect& plot, std::span<const std::string> lines,
                                              Point center, float reach, std::span<const LabelPlace> places,
                                              std::span<const Rect> markers, std::span<const Rect> labels,
                                              const FigureStyle& style) {
  const FontMetrics m = scene.font()->metrics(style.legend_size);
  const auto clear_of = [](std::span<const Rect> boxes, const Rect& box) {
    return std::none_of(boxes.begin(), boxes.end(), [&](const Rect& o) { return o.overlaps(box); });
  };
  for (size_t k = 0; k < places.size(); ++k) {
    std::vector<Text> block = label_block(lines, places[k], m.ascent + m.descent, style);
    Rect box = scene.text_bounds(block.front());
    for (const Text& text : block) box = box.united(scene.text_bounds(text));
    if (!plot.contains(box) || !clear_of(markers, box) || !clear_of(labels, box)) continue;
    const Point end = leader_end(box, center), gap = end - center;
    const float length = std::max(1e-3f, std::hypot(gap.x, gap.y));
    const Point leader[2] = {center + gap * std::min(1.0f, (reach + 1) / length), end};
    if (k >= kPlacesBeside && std::any_of(labels.begin(), labels.end(), [&](const Rect& o) {
          return !clip_polyline(leader, o.inset(1)).empty();
        })) {
      continue;
    }
    return block;
  }
  return std::nullopt;
}

// A column of labels (often one) and the markers it labels.
struct LabelBlock {
  std::vector<Text> texts;
  Point center;  // of the markers
  float reach;   // of the markers from `center`
};

// Where the labels go at one text size (style.legend_size), and which points
// have none.
struct PointLabelLayout {
  std::vector<LabelBlock> blocks;
  std::vector<size_t> unplaced;
};

// The points' labels, group by group (point_groups): each label beside its
// marker (the first clear of the eight places around it, past every marker
// of its group) where all of a group's fit there, otherwise the group's
// labels as one column, beside the group or further out with a leader line
// (label_places); clear of `labels` (placed before) and of each other.
PointLabelLayout layout_point_labels(const Scene& scene, const Rect& plot, const ScatterData& data,
                                     std::span<const Point> centers, std::span<const Rect> markers,
                                     std::vector<Rect> labels, const FigureStyle& style) {
  const FontMetrics m = scene.font()->metrics(style.legend_size);
  const float line = m.ascent + m.descent;
  PointLabelLayout layout;
  const auto add = [&](LabelBlock block) {
    for (const Text& text : block.texts) labels.push_back(scene.text_bounds(text));
    layout.blocks.push_back(std::move(block));
  };
  for (const PointGroup& group : point_groups(data, centers)) {
    std::vector<size_t> labelled;
    std::vector<std::string> lines;
    for (size_t k : group.members) {
      if (!data.points[k].label.empty()) labelled.push_back(k), lines.push_back(data.points[k].label);
    }
    if (labelled.empty()) continue;
    // Each beside its own marker, clear of the group's.
    std::vector<Rect> tentative = labels;
    std::vector<LabelBlock> beside;
    for (size_t k : labelled) {
      const float reach = group.reach + std::hypot(centers[k].x - group.center.x, centers[k].y - group.center.y);
      const std::vector<LabelPlace> places = label_places(centers[k], reach + kMarkerLabelGap, line);
      const size_t count = labelled.size() == 1 ? places.size() : kPlacesBeside;
      auto texts = place_labels(scene, plot, std::span(&data.points[k].label, 1), centers[k], reach,
                                std::span(places).first(count), markers, tentative, style);
      if (!texts) break;
      for (const Text& text : *texts) tentative.push_back(scene.text_bounds(text));
      beside.push_back({std::move(*texts), centers[k], reach});
    }
    if (beside.size() == labelled.size()) {
      for (LabelBlock& block : beside) add(std::move(block));
      continue;
    }
    const std::vector<LabelPlace> places = label_places(group.center, group.reach + kMarkerLabelGap, line);
    if (auto texts = place_labels(scene, plot, lines, group.center, group.reach, places, markers, labels, style)) {
      add({std::move(*texts), group.center, group.reach});
      continue;
    }
    layout.unplaced.insert(layout.unplaced.end(), labelled.begin(), labelled.end());
  }
  return layout;
}

// Draws a block of labels, with a leader line from its markers when it lies
// further than their reach + kMarkerLabelGap from them; adds the boxes to `labels`.
void draw_label_block(Scene& scene, const LabelBlock& block, std::vector<Rect>& labels) {
  Rect box = scene.text_bounds(block.texts.front());
  for (const Text& text : block.texts) box = box.united(scene.text_bounds(text));
  const Point end = leader_end(box, block.center);
  const Point gap = end - block.center;
  const float length = std::hypot(gap.x, gap.y);
  if (length > block.reach + kMarkerLabelGap + 2) {
    scene.add_line(block.center + gap * ((block.reach + 1) / length), end, kLeaderColor, 1);
  }
  for (const Text& text : block.texts) labels.push_back(scene.add_text(text));
}

// The points' labels (layout_point_labels) at the style's legend size, or
// smaller, a pixel at a time down to three quarters of it, where that places
// more of them. Labels with no place are listed in a legend instead, with
// their markers, where it hides no label.
void draw_point_labels(Scene& scene, const Rect& plot, const ScatterData& data, std::span<const Point> centers,
                       std::span<const Rect> markers, std::vector<Rect> labels, const FigureStyle& style) {
  FigureStyle label_style = style;
  PointLabelLayout layout = layout_point_labels(scene, plot, data, centers, markers, labels, style);
  for (float size = style.legend_size - 1; !layout.unplaced.empty() && size >= style.legend_size * 0.75f; size -= 1) {
    FigureStyle smaller = style;
    smaller.legend_size = size;
    PointLabelLayout tried = layout_point_labels(scene, plot, data, centers, markers, labels, smaller);
    if (tried.unplaced.size() < layout.unplaced.size()) layout = std::move(tried), label_style = smaller;
  }
  for (const LabelBlock& block : layout.blocks) draw_label_block(scene, block, labels);
  std::vector<LegendEntry> unplaced;
  for (size_t k : layout.unplaced) {
    const ScatterPoint& p = data.points[k];
    unplaced.push_back(LegendEntry::marker_entry(p.label, color_of(p.color, static_cast<int>(k)), p.shape));
  }
  std::vector<Rect> keep_clear = labels;
  keep_clear.insert(keep_clear.end(), markers.begin(), markers.end());
  draw_legend(scene, plot, unplaced, LegendPosition::kBest, label_style, centers, keep_clear);
}

}  // namespace

namespace {

// A shaded region's label: in the region's top-left corner, or the first of
// its other corners (top right, bottom left, bottom right) where that one
// covers a marker or a label; reaching out of a region too small for it
// rather than covering one.
Text region_label(const Scene& scene, const ShadedRegion& region, const Rect& r, const Rect& plot,
                  std::span<const Rect> markers, std::span<const Rect> labels, const FigureStyle& style) {
  const Rgba ink = mix(Rgba{region.color.r, region.color.g, region.color.b, 255}, palette::kInk, 0.45f);
  const Text corners[] = {
      {region.label, {r.left() + 6, r.top() + 5}, style.legend_size, ink, HAlign::kLeft, VAlign::kTop},
      {region.label, {r.right() - 6, r.top() + 5}, style.legend_size, ink, HAlign::kRight, VAlign::kTop},
      {region.label, {r.left() + 6, r.bottom() - 5}, style.legend_size, ink, HAlign::kLeft, VAlign::kBottom},
      {region.label, {r.right() - 6, r.bottom() - 5}, style.legend_size, ink, HAlign::kRight, VAlign::kBottom},
  };
  const auto clear = [&](const Text& text, const Rect& within) {
    const Rect box = scene.text_bounds(text);
    const auto covers = [&](const Rect& o) { return o.overlaps(box); };
    return within.contains(box) && std::none_of(markers.begin(), markers.end(), covers) &&
           std::none_of(labels.begin(), labels.end(), covers);
  };
  for (const Rect& within : {r, plot}) {
    for (const Text& text : corners) {
      if (clear(text, within)) return text;
    }
  }
  return corners[0];
}

}  // namespace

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

  std::vector<Point> centers;
  for (const ScatterPoint& p : data.points) centers.push_back(t.to_pixels(p.x, p.y));
  std::vector<Rect> markers;
  for (size_t k = 0; k < data.points.size(); ++k) {
    const float r = marker_radius(data.points[k].shape, data.points[k].size) + 1;
    markers.push_back({centers[k].x - r, centers[k].y - r, 2 * r, 2 * r});
  }
  std::vector<Rect> labels;
  for (const ShadedRegion& region : data.regions) {
    const Rect r = Rect::from_corners(t.x_pixel(std::max(region.x.min, t.x_range().min)),
                                      t.y_pixel(std::min(region.y.max, t.y_range().max)),
                                      t.x_pixel(std::min(region.x.max, t.x_range().max)),
                                      t.y_pixel(std::max(region.y.min, t.y_range().min)));
    scene.add_rect(r, region.color);
    scene.add_rect_outline(r, region.color.with_alpha(0.6f), 1, {4, 3});
    if (!region.label.empty()) labels.push_back(scene.add_text(region_label(scene, region, r, plot, markers, labels, style)));
  }
  for (size_t k = 0; k < data.points.size(); ++k) {
    const ScatterPoint& p = data.points[k];
    scene.add_marker({centers[k], p.shape, p.size, color_of(p.color, static_cast<int>(k)), palette::kInk.with_alpha(0.8f),
                      1.25f});
  }
  draw_point_labels(scene, plot, data, centers, markers, labels, style);
}

Scene scatter_figure(const ScatterData& data, const FigureOptions& options) {
  return standalone_figure(data, options, kScatterWidth, kScatterHeight, draw_scatter);
}

}  // namespace slgp::render
