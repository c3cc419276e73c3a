#include "slgp/render/plot.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "slgp/engine/text.h"

namespace slgp::render {
namespace {

constexpr float kLegendPadding = 8;
constexpr float kLegendSwatch = 26;
constexpr float kLegendGap = 8;
constexpr float kLegendMargin = 8;  // between a legend and the plot area's edge
constexpr float kLabelGap = 6;      // between tick labels and axis titles

float crisp(float v) { return std::floor(v) + 0.5f; }

int decimals_for(double step) {
  for (int d = 0; d < 7; ++d) {
    const double scaled = std::abs(step) * std::pow(10.0, d);
    if (std::abs(scaled - std::round(scaled)) < 1e-6 * std::max(1.0, scaled)) return d;
  }
  return 7;
}

}  // namespace

PlotTransform::PlotTransform(Rect area, Range x, Range y) : area_(area), x_(x), y_(y) {
  if (!(x_.span() != 0)) x_.max = x_.min + 1;
  if (!(y_.span() != 0)) y_.max = y_.min + 1;
}

float PlotTransform::x_pixel(double x) const {
  return area_.x + static_cast<float>((x - x_.min) / x_.span() * area_.width);
}
float PlotTransform::y_pixel(double y) const {
  return area_.bottom() - static_cast<float>((y - y_.min) / y_.span() * area_.height);
}
double PlotTransform::x_data(float pixel_x) const { return x_.min + (pixel_x - area_.x) / area_.width * x_.span(); }
double PlotTransform::y_data(float pixel_y) const {
  return y_.min + (area_.bottom() - pixel_y) / area_.height * y_.span();
}

double nice_step(Range range, int target_count) {
  const double span = std::abs(range.span());
  if (!(span > 0) || !std::isfinite(span)) return 1;
  target_count = std::max(target_count, 1);
  const double raw = span / target_count;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double best = magnitude, best_error = std::numeric_limits<double>::infinity();
  for (double factor : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    const double step = factor * magnitude;
    const double error = std::abs(span / step - target_count);
    if (error < best_error - 1e-9) best = step, best_error = error;
  }
  return best;
}

std::vector<double> nice_ticks(Range range, int target_count) {
  std::vector<double> ticks;
  if (!std::isfinite(range.min) || !std::isfinite(range.max) || range.max < range.min) return ticks;
  const double step = nice_step(range, target_count);
  const double eps = step * 1e-6;
  for (double k = std::ceil((range.min - eps) / step);; k += 1) {
    double value = k * step;
    if (value > range.max + eps) break;
    if (std::abs(value) < eps) value = 0;
    ticks.push_back(value);
    if (ticks.size() > 1000) break;
  }
  return ticks;
}

Range nice_range(double lo, double hi, int target_count) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0, 1};
  if (lo > hi) std::swap(lo, hi);
  if (hi - lo <= 0) {
    const double pad = lo == 0 ? 1 : std::abs(lo) * 0.1;
    lo -= pad, hi += pad;
  }
  const double step = nice_step({lo, hi}, target_count);
  return {std::floor(lo / step + 1e-9) * step, std::ceil(hi / step - 1e-9) * step};
}

std::string format_tick(double value, double step) {
  const int decimals = decimals_for(step);
  std::string text = fmt::format("{:.{}f}", value, decimals);
  if (text.find_first_not_of("-0.") == std::string::npos && text.front() == '-') text.erase(0, 1);  // "-0.0"
  return text;
}

Range data_range(std::span<const double> values) {
  Range r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    r.min = std::min(r.min, v), r.max = std::max(r.max, v);
  }
  return r.min <= r.max ? r : Range{0, 1};
}

std::vector<std::vector<Point>> clip_polyline(std::span<const Point> points, const Rect& clip) {
  std::vector<std::vector<Point>> pieces;
  auto clip_segment = [&clip](Point a, Point b, Point& out_a, Point& out_b) {
    float t0 = 0, t1 = 1;
    const float dx = b.x - a.x, dy = b.y - a.y;
    const float p[4] = {-dx, dx, -dy, dy};
    const float q[4] = {a.x - clip.left(), clip.right() - a.x, a.y - clip.top(), clip.bottom() - a.y};
    for (int k = 0; k < 4; ++k) {
      if (p[k] == 0) {
        if (q[k] < 0) return false;
        continue;
      }
      const float t = q[k] / p[k];
      if (p[k] < 0) t0 = std::max(t0, t);
      else t1 = std::min(t1, t);
      if (t0 > t1) return false;
    }
    out_a = {a.x + t0 * dx, a.y + t0 * dy};
    out_b = {a.x + t1 * dx, a.y + t1 * dy};
    return true;
  };
  if (points.size() == 1 && clip.contains(points[0])) pieces.push_back({points[0]});
  for (size_t k = 0; k + 1 < points.size(); ++k) {
    Point a, b;
    if (!clip_segment(points[k], points[k + 1], a, b)) continue;
    if (!pieces.empty() && pieces.back().back() == a) {
      pieces.back().push_back(b);
    } else {
      pieces.push_back({a, b});
    }
  }
  return pieces;
}

FigureStyle resolved(FigureStyle style) {
  if (!style.font) style.font = Font::load_default();
  return style;
}

namespace {

// An axis's tick values and their labels.
struct AxisTicks {
  std::vector<double> values;
  std::vector<std::string> labels;
};

AxisTicks ticks_of(const Axis& axis) {
  AxisTicks ticks;
  ticks.values = axis.ticks.empty() ? nice_ticks(axis.range) : axis.ticks;
  const double step = ticks.values.size() > 1 ? std::abs(ticks.values[1] - ticks.values[0]) : 1.0;
  for (size_t k = 0; k < ticks.values.size(); ++k) {
    ticks.labels.push_back(k < axis.tick_labels.size() ? axis.tick_labels[k]
                           : axis.tick_labels.empty()  ? format_tick(ticks.values[k], step) + axis.tick_suffix
                                                       : std::string());
  }
  return ticks;
}

// A turned x tick label: right-aligned, turned about its end at the tick.
Text turned_tick_label(const std::string& label, Point tick, float rotation, const FontMetrics& metrics,
                       const FigureStyle& style) {
  return Text{label, {tick.x + 2, tick.y + metrics.cap_height / 2}, style.tick_size, palette::kMutedInk,
              HAlign::kRight, VAlign::kMiddle, rotation};
}

// The left margin that keeps turned x tick labels inside the panel: a label
// at fraction f of the plot's width reaches left of its tick, and the tick
// moves right with the margin by (1 - f) of it.
float turned_labels_left_margin(const Scene& scene, const Rect& panel, const Axis& axis, const AxisTicks& ticks,
                                float left, float right, const FontMetrics& metrics, const FigureStyle& style) {
  const double span = axis.range.span() != 0 ? axis.range.span() : 1.0;
  for (size_t k = 0; k < ticks.values.size(); ++k) {
    const float f = static_cast<float>((ticks.values[k] - axis.range.min) / span);
    if (f < 0 || f >= 1) continue;
    const Rect box = scene.text_bounds(turned_tick_label(ticks.labels[k], {0, 0}, axis.tick_rotation, metrics, style));
    const float reach = -box.left() + 1;  // beyond the tick, plus the tick's rounding to a pixel centre
    left = std::max(left, (style.padding + reach - f * (panel.width - right)) / (1 - f));
  }
  return left;
}

// The title as add_title draws it.
Text title_text(const Scene& scene, const std::string& title, const Rect& panel, float center_x,
                const FigureStyle& style) {
  const FittedText fitted =
      fit_text(scene, title, style.title_size, style.label_size, std::max(1.0f, panel.width - 2 * style.padding));
  const float width = scene.text_width(fitted.text, fitted.size);
  const float lo = panel.left() + style.padding + width / 2, hi = panel.right() - style.padding - width / 2;
  const float x = lo <= hi ? std::clamp(center_x, lo, hi) : panel.center().x;
  return Text{fitted.text, {x, panel.top() + style.padding}, fitted.size, palette::kInk, HAlign::kCenter, VAlign::kTop};
}

// Whether the title over a plot between `left` and `right` margins reaches
// over the y tick labels, which end 4 px and a tick left of the plot.
bool title_reaches_tick_labels(const Scene& scene, const Rect& panel, const std::string& title, float left,
                               float right, float tick_label_width, const FigureStyle& style) {
  if (title.empty()) return false;
  const float center = panel.left() + left + (panel.width - left - right) / 2;
  const Rect box = scene.text_bounds(title_text(scene, title, panel, center, style));
  const float labels_right = panel.left() + left - style.tick_length - 4;
  return box.left() < labels_right && box.right() > labels_right - tick_label_width;
}

// The axis titles, fitted to their side of the plot, and the figure title.
void draw_axis_titles(Scene& scene, const Rect& panel, const Rect& plot, const AxesSpec& spec,
                      const FigureStyle& style) {
  if (!spec.x.label.empty()) {
    const FittedText label = fit_text(scene, spec.x.label, style.label_size, style.tick_size,
                                      std::max(1.0f, panel.width - 2 * style.padding));
    const float half = scene.text_width(label.text, label.size) / 2;
    const float lo = panel.left() + style.padding + half, hi = panel.right() - style.padding - half;
    scene.add_text(label.text, {lo <= hi ? std::clamp(plot.center().x, lo, hi) : panel.center().x,
                                panel.bottom() - style.padding},
                   label.size, palette::kInk, HAlign::kCenter, VAlign::kBottom);
  }
  if (!spec.y.label.empty()) {
    const FittedText label = fit_text(scene, spec.y.label, style.label_size, style.tick_size, std::max(1.0f, plot.height));
    scene.add_text(label.text, {panel.left() + style.padding, plot.center().y}, label.size, palette::kInk,
                   HAlign::kCenter, VAlign::kTop, 90);
  }
  if (!spec.title.empty()) add_title(scene, spec.title, panel, plot.center().x, style);
}

}  // namespace

PlotTransform draw_axes(Scene& scene, const Rect& panel, const AxesSpec& spec, const FigureStyle& style) {
  const Font& font = *scene.font();
  const FontMetrics tick_metrics = font.metrics(style.tick_size);
  const FontMetrics label_metrics = font.metrics(style.label_size);
  const FontMetrics title_metrics = font.metrics(style.title_size);
  AxisTicks x = ticks_of(spec.x);
  const AxisTicks y = ticks_of(spec.y);

  // How much room the tick labels need; turned labels reach down a third of the panel at most.
  float y_label_width = 0;
  for (const auto& l : y.labels) y_label_width = std::max(y_label_width, font.measure(l, style.tick_size));
  const float rotation = spec.x.tick_rotation;
  const float sine = std::abs(std::sin(rotation * 3.14159265f / 180.0f));
  float x_label_extent = tick_metrics.ascent + tick_metrics.descent;
  float last_x_label_width = 0;
  for (auto& l : x.labels) {
    if (rotation != 0) {
      l = fit_text(scene, l, style.tick_size, style.tick_size,
                   std::max(10.0f, (panel.height / 3 - tick_metrics.ascent) / std::max(sine, 0.1f)))
              .text;
    }
    const float w = font.measure(l, style.tick_size);
    if (rotation != 0) x_label_extent = std::max(x_label_extent, w * sine + tick_metrics.ascent);
    last_x_label_width = w;
  }
  const float label_height = label_metrics.ascent + label_metrics.descent;
  float left = style.padding + (spec.y.label.empty() ? 0 : label_height + kLabelGap) + y_label_width + 4 +
               style.tick_length;
  const float bottom = style.padding + style.tick_length + 3 + x_label_extent +
                       (spec.x.label.empty() ? 0 : label_height + kLabelGap);
  const float right = rotation != 0 ? style.padding : std::max(style.padding, last_x_label_width / 2 + 4);
  if (rotation != 0) left = turned_labels_left_margin(scene, panel, spec.x, x, left, right, tick_metrics, style);
  float top = style.padding + (spec.title.empty() ? tick_metrics.cap_height / 2
                                                  : title_metrics.ascent + title_metrics.descent + kLabelGap);
  if (title_reaches_tick_labels(scene, panel, spec.title, left, right, y_label_width, style)) {
    // The top tick label, centred on the plot's top edge, stays clear of the title above it.
    top = std::max(top, style.padding + title_metrics.ascent + title_metrics.descent + tick_metrics.ascent -
                            tick_metrics.cap_height / 2 + 1);
  }
  const Rect plot = panel.inset(left, top, right, bottom);
  const PlotTransform transform(plot, spec.x.range, spec.y.range);

  // Grid first, so everything else draws over it.
  const float eps = 0.01f;
  if (spec.y.grid) {
    for (double t : y.values) {
      const float py = crisp(transform.y_pixel(t));
      if (py < plot.top() - eps || py > plot.bottom() + eps) continue;
      scene.add_line({plot.left(), py}, {plot.right(), py}, palette::kGrid, style.grid_width);
    }
  }
  if (spec.x.grid) {
    for (double t : x.values) {
      const float px = crisp(transform.x_pixel(t));
      if (px < plot.left() - eps || px > plot.right() + eps) continue;
      scene.add_line({px, plot.top()}, {px, plot.bottom()}, palette::kGrid, style.grid_width);
    }
  }
  // Spines.
  const float x_axis_y = crisp(plot.bottom());
  const float y_axis_x = crisp(plot.left());
  if (spec.box) {
    scene.add_rect_outline(plot.inset(-style.axis_width / 2), palette::kInk, style.axis_width);
  } else {
    scene.add_line({y_axis_x, plot.top()}, {y_axis_x, x_axis_y + style.axis_width / 2}, palette::kInk,
                   style.axis_width);
    scene.add_line({y_axis_x - style.axis_width / 2, x_axis_y}, {plot.right(), x_axis_y}, palette::kInk,
                   style.axis_width);
  }
  // Ticks and their labels.
  for (size_t k = 0; k < y.values.size(); ++k) {
    const float py = crisp(transform.y_pixel(y.values[k]));
    if (py < plot.top() - 1 || py > plot.bottom() + 1) continue;
    scene.add_line({y_axis_x - style.tick_length, py}, {y_axis_x, py}, palette::kInk, style.axis_width);
    scene.add_text(y.labels[k], {y_axis_x - style.tick_length - 4, py}, style.tick_size, palette::kMutedInk,
                   HAlign::kRight, VAlign::kMiddle);
  }
  for (size_t k = 0; k < x.values.size(); ++k) {
    const float px = crisp(transform.x_pixel(x.values[k]));
    if (px < plot.left() - 1 || px > plot.right() + 1) continue;
    scene.add_line({px, x_axis_y}, {px, x_axis_y + style.tick_length}, palette::kInk, style.axis_width);
    const float py = x_axis_y + style.tick_length + 3;
    if (rotation == 0) {
      scene.add_text(x.labels[k], {px, py}, style.tick_size, palette::kMutedInk, HAlign::kCenter, VAlign::kTop);
    } else {
      scene.add_text(turned_tick_label(x.labels[k], {px, py}, rotation, tick_metrics, style));
    }
  }
  draw_axis_titles(scene, panel, plot, spec, style);
  return transform;
}

FittedText fit_text(const Scene& scene, const std::string& text, float size, float min_size, float room) {
  FittedText fitted{text, size};
  // Smaller, half a pixel at a time, until it fits or reaches the smallest size.
  while (fitted.size > min_size && scene.text_width(text, fitted.size) > room) {
    fitted.size = std::max(min_size, fitted.size - 0.5f);
  }
  if (scene.text_width(text, fitted.size) > room) {
    // Cut whole code points (never inside a UTF-8 sequence) and mark the cut.
    std::u32string points = slgp::text::decode_utf8(text);
    while (!points.empty() && scene.text_width(fitted.text, fitted.size) > room) {
      points.pop_back();
      fitted.text.clear();
      for (char32_t c : points) fitted.text += slgp::text::encode_utf8(c);
      fitted.text += "…";
    }
  }
  return fitted;
}

Rect add_title(Scene& scene, const std::string& title, const Rect& panel, float center_x, const FigureStyle& style) {
  return scene.add_text(title_text(scene, title, panel, center_x, style));
}

Point legend_size(const Scene& scene, std::span<const LegendEntry> entries, const FigureStyle& style) {
  float label_width = 0;
  for (const LegendEntry& e : entries) label_width = std::max(label_width, scene.text_width(e.label, style.legend_size));
  const float row = style.legend_size * 1.5f;
  return {2 * kLegendPadding + kLegendSwatch + kLegendGap + label_width,
          2 * kLegendPadding + row * static_cast<float>(entries.size())};
}

Rect draw_legend_at(Scene& scene, Point top_left, std::span<const LegendEntry> entries, const FigureStyle& style) {
  const Point size = legend_size(scene, entries, style);
  const Rect box{top_left.x, top_left.y, size.x, size.y};
  if (entries.empty()) return box;
  scene.add_rect(box, palette::kWhite.with_alpha(0.88f));
  scene.add_rect_outline(box, Rgba::hex(0xCCCCCC), 1);
  const float row = style.legend_size * 1.5f;
  for (size_t k = 0; k < entries.size(); ++k) {
    const LegendEntry& e = entries[k];
    const float cy = box.y + kLegendPadding + row * (static_cast<float>(k) + 0.5f);
    const float x0 = box.x + kLegendPadding, x1 = x0 + kLegendSwatch;
    switch (e.kind) {
      case LegendEntry::Kind::kLine:
      case LegendEntry::Kind::kLineAndMarker:
        scene.add_line({x0, cy}, {x1, cy}, e.color, std::min(e.width, row * 0.5f), e.dash);
        if (e.kind == LegendEntry::Kind::kLine) break;
        [[fallthrough]];
      case LegendEntry::Kind::kMarker:
        scene.add_marker({{(x0 + x1) / 2, cy}, e.marker, std::min(10.0f, row * 0.7f), e.color,
                          palette::kInk.with_alpha(0.8f), 1.0f});
        break;
      case LegendEntry::Kind::kPatch: {
        const Rect patch{x0 + 3, cy - row * 0.3f, kLegendSwatch - 6, row * 0.6f};
        scene.add_rect(patch, e.color);
        if (e.hatched) add_hatching(scene, patch, palette::kWhite.with_alpha(0.9f), 4, 1);
        break;
      }
    }
    scene.add_text(e.label, {x1 + kLegendGap, cy}, style.legend_size, palette::kInk, HAlign::kLeft, VAlign::kMiddle);
  }
  return box;
}

namespace {

// Where a legend of `size` may go in `area`: the four corners, and places
// along the edges and through the area.
struct LegendPlaces {
  float left, right, top, bottom;
  Point corner(LegendPosition p) const {
    switch (p) {
      case LegendPosition::kUpperLeft: return {left, top};
      case LegendPosition::kLowerRight: return {right, bottom};
      case LegendPosition::kLowerLeft: return {left, bottom};
      default: return {right, top};
    }
  }
  std::vector<Point> grid() const {
    constexpr int kSteps = 8;
    std::vector<Point> places;
    for (int j = 0; j <= kSteps; ++j) {
      for (int i = 0; i <= kSteps; ++i) {
        places.push_back({left + (right - left) * static_cast<float>(i) / kSteps,
                          top + (bottom - top) * static_cast<float>(j) / kSteps});
      }
    }
    return places;
  }
};

}  // namespace

Rect draw_legend(Scene& scene, const Rect& area, std::span<const LegendEntry> entries, LegendPosition position,
                 const FigureStyle& style, std::span<const Point> avoid, std::span<const Rect> keep_clear) {
  if (position == LegendPosition::kNone || entries.empty()) return {};
  std::vector<LegendEntry> fitted(entries.begin(), entries.end());
  const float label_room = area.width - 2 * kLegendMargin - (2 * kLegendPadding + kLegendSwatch + kLegendGap);
  for (LegendEntry& e : fitted) {
    e.label = fit_text(scene, e.label, style.legend_size, style.legend_size, std::max(1.0f, label_room)).text;
  }
  const Point size = legend_size(scene, fitted, style);
  const LegendPlaces places{area.left() + kLegendMargin, area.right() - kLegendMargin - size.x,
                            area.top() + kLegendMargin, area.bottom() - kLegendMargin - size.y};
  auto covered = [&](Point at) {
    const Rect box = Rect{at.x, at.y, size.x, size.y}.inset(-4);
    return static_cast<size_t>(std::count_if(avoid.begin(), avoid.end(), [&](Point q) { return box.contains(q); }));
  };
  auto hidden = [&](Point at) {
    const Rect box{at.x, at.y, size.x, size.y};
    return static_cast<size_t>(
        std::count_if(keep_clear.begin(), keep_clear.end(), [&](const Rect& r) { return r.overlaps(box); }));
  };
  // The first of `candidates` clear of keep_clear that covers the fewest of avoid.
  auto best_clear = [&](std::span<const Point> candidates) -> std::optional<Point> {
    std::optional<Point> best;
    size_t best_count = std::numeric_limits<size_t>::max();
    for (Point c : candidates) {
      if (hidden(c) > 0) continue;
      if (const size_t count = covered(c); count < best_count) best = c, best_count = count;
    }
    return best;
  };
  std::vector<Point> corners;
  for (LegendPosition p : {LegendPosition::kUpperRight, LegendPosition::kUpperLeft, LegendPosition::kLowerRight,
                           LegendPosition::kLowerLeft}) {
    corners.push_back(places.corner(p));
  }
  const Point named = places.corner(position);
  std::optional<Point> chosen;
  if (position != LegendPosition::kBest && hidden(named) == 0) chosen = named;
  if (!chosen) chosen = best_clear(corners);
  if (!chosen) chosen = best_clear(places.grid());
  if (!chosen) {
    // Nowhere clear: the corner hiding the fewest labels.
    chosen = position == LegendPosition::kBest ? corners.front() : named;
    for (Point c : corners) chosen = hidden(c) < hidden(*chosen) ? c : *chosen;
  }
  return draw_legend_at(scene, *chosen, fitted, style);
}

void add_hatching(Scene& scene, const Rect& rect, Rgba color, float spacing, float width) {
  if (rect.width <= 0 || rect.height <= 0) return;
  const float step = spacing * 1.41421356f;
  // Lines x - y = c, rising to the right on the image.
  for (float c = rect.left() - rect.height; c < rect.right(); c += step) {
    const Point line[2] = {{c, rect.bottom()}, {c + rect.height, rect.top()}};
    for (auto& piece : clip_polyline(line, rect)) {
      Polyline p;
      p.points = std::move(piece);
      p.color = color;
      p.width = width;
      scene.add_polyline(std::move(p));
    }
  }
}

}  // namespace slgp::render
