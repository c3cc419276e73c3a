// Building blocks for charts: the data-to-pixel transform of a plot area, nice
// tick values and their labels, clipping of polylines to a rectangle, axes
// (spines, ticks, grid, labels, title) laid out from measured text, and
// legends. All CPU-side: they add primitives to a Scene.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "slgp/render/color.h"
#include "slgp/render/font.h"
#include "slgp/render/geometry.h"
#include "slgp/render/scene.h"

namespace slgp::render {

struct Range {
  double min = 0, max = 1;
  double span() const { return max - min; }
  bool contains(double v) const { return v >= min && v <= max; }
};

// Maps data coordinates (y up) linearly onto a pixel rectangle (y down).
class PlotTransform {
 public:
  PlotTransform() = default;
  PlotTransform(Rect area, Range x, Range y);
  const Rect& area() const { return area_; }
  const Range& x_range() const { return x_; }
  const Range& y_range() const { return y_; }
  float x_pixel(double x) const;
  float y_pixel(double y) const;
  Point to_pixels(double x, double y) const { return {x_pixel(x), y_pixel(y)}; }
  double x_data(float pixel_x) const;
  double y_data(float pixel_y) const;

 private:
  Rect area_;
  Range x_, y_;
};

// The tick step for about `target_count` ticks: 1, 2, 2.5 or 5 times a power of ten.
double nice_step(Range range, int target_count = 6);
// Multiples of nice_step(range) inside the range (ends included within rounding).
std::vector<double> nice_ticks(Range range, int target_count = 6);
// The range widened outwards to multiples of its nice step; a degenerate range
// (min == max) is widened around its value.
Range nice_range(double lo, double hi, int target_count = 6);
// A tick label with as many decimals as the step needs ("0.25", "100", "-1.5").
std::string format_tick(double value, double step);
// The smallest range covering `values` (ignores non-finite ones); {0, 1} if none.
Range data_range(std::span<const double> values);

// The pieces of a polyline inside `clip` (each segment clipped, pieces rejoined).
std::vector<std::vector<Point>> clip_polyline(std::span<const Point> points, const Rect& clip);

// Fonts, text sizes, strokes and spacing shared by every figure.
struct FigureStyle {
  std::shared_ptr<const Font> font{};  // null: the composers load Font::load_default()
  Rgba background = palette::kWhite;
  float title_size = 17;
  float label_size = 14;   // axis titles
  float tick_size = 12;    // tick labels, category labels
  float legend_size = 12;
  float value_size = 12;   // numbers in cells and over bars
  float padding = 14;      // around a panel's content
  float tick_length = 5;
  float axis_width = 1.25f;
  float grid_width = 1;
  float line_width = 2.25f;  // data lines
};

// The style with its font loaded when none was given.
FigureStyle resolved(FigureStyle style);

struct Axis {
  std::string label{};
  Range range{};
  std::vector<double> ticks{};             // empty: nice_ticks(range)
  std::vector<std::string> tick_labels{};  // empty: format_tick; otherwise one per tick
  std::string tick_suffix{};               // appended to generated labels (e.g. "%")
  bool grid = true;
  float tick_rotation = 0;  // degrees; 0 or e.g. 30 for long category names
};

struct AxesSpec {
  std::string title{};
  Axis x, y;
  bool box = false;  // a full frame instead of left and bottom spines
};

// Text fitted into `room` pixels of width: drawn smaller, half a pixel at a
// time down to `min_size`, then cut with "…" (whole code points) until it
// fits. Text that fits is returned as it is.
struct FittedText {
  std::string text;
  float size = 0;
};
FittedText fit_text(const Scene& scene, const std::string& text, float size, float min_size, float room);

// A figure title at the top of `panel`, centred on `center_x` where it fits:
// a title wider than the panel is drawn smaller (down to the label size), then
// cut with "…", and shifted so that its box stays inside the panel. Returns
// the box.
Rect add_title(Scene& scene, const std::string& title, const Rect& panel, float center_x, const FigureStyle& style);

// Lays out the axes inside `panel` (margins from the measured tick labels and
// titles), draws grid, spines, ticks, labels and title, and returns the
// transform of the plot area. Data drawn afterwards lies over the grid. Axis
// titles longer than their side of the plot are drawn smaller, then cut;
// turned tick labels are cut to a third of the panel's height and the left
// margin leaves room for the first ones.
PlotTransform draw_axes(Scene& scene, const Rect& panel, const AxesSpec& spec, const FigureStyle& style);

struct LegendEntry {
  enum class Kind : uint8_t { kLine, kMarker, kLineAndMarker, kPatch };
  std::string label{};
  Kind kind = Kind::kLine;
  Rgba color{};
  float width = 2.25f;
  std::vector<float> dash{};
  MarkerShape marker = MarkerShape::kCircle;
  bool hatched = false;

  static LegendEntry line(std::string label, Rgba color, float width, std::vector<float> dash = {}) {
    LegendEntry e;
    e.label = std::move(label), e.kind = Kind::kLine, e.color = color, e.width = width, e.dash = std::move(dash);
    return e;
  }
  static LegendEntry marker_entry(std::string label, Rgba color, MarkerShape shape) {
    LegendEntry e;
    e.label = std::move(label), e.kind = Kind::kMarker, e.color = color, e.marker = shape;
    return e;
  }
  static LegendEntry patch(std::string label, Rgba color, bool hatched = false) {
    LegendEntry e;
    e.label = std::move(label), e.kind = Kind::kPatch, e.color = color, e.hatched = hatched;
    return e;
  }
};

enum class LegendPosition : uint8_t { kBest, kUpperRight, kUpperLeft, kLowerRight, kLowerLeft, kNone };

// Width and height of a legend box for these entries.
Point legend_size(const Scene& scene, std::span<const LegendEntry> entries, const FigureStyle& style);
// Draws a legend with its top-left corner at `top_left`; returns its box.
Rect draw_legend_at(Scene& scene, Point top_left, std::span<const LegendEntry> entries, const FigureStyle& style);
// Draws a legend inside `area` (labels cut to fit its width). It never covers
// a box of `keep_clear` (labels already drawn) where it can help it: kBest
// takes, of the corners clear of them, the one covering the fewest of `avoid`
// (data points in pixels); a named corner is kept when it is clear. When no
// corner is clear, the legend goes to the clear place along the area's edges
// and through it that covers the fewest of `avoid`. Returns its box (empty
// for kNone).
Rect draw_legend(Scene& scene, const Rect& area, std::span<const LegendEntry> entries, LegendPosition position,
                 const FigureStyle& style, std::span<const Point> avoid = {}, std::span<const Rect> keep_clear = {});

// Diagonal hatch lines clipped to `rect`, `spacing` pixels apart.
void add_hatching(Scene& scene, const Rect& rect, Rgba color, float spacing = 6, float width = 1.25f);

}  // namespace slgp::render
