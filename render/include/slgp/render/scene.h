// A figure as a CPU-side scene: a size, a background and an ordered draw list
// of primitives in pixel coordinates (origin top-left, y down). Composers build
// scenes from plain data; tests inspect them without GL; the GL backend
// (gl_renderer.h) only rasterises them. Later primitives draw over earlier ones.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "slgp/render/color.h"
#include "slgp/render/font.h"
#include "slgp/render/geometry.h"
#include "slgp/render/image.h"

namespace slgp::render {

struct FilledRect {
  Rect rect{};
  Rgba color{};
};

enum class LineCap : uint8_t { kButt, kSquare, kRound };

// A stroked polyline of `width` pixels; joins are mitred (bevelled at sharp
// turns). `dash` alternates on/off lengths in pixels (empty: solid).
struct Polyline {
  std::vector<Point> points{};
  Rgba color{};
  float width = 1;
  bool closed = false;
  LineCap cap = LineCap::kButt;
  std::vector<float> dash{};
  float dash_offset = 0;
};

// Filled triangles (three points each), e.g. a shaded band between two curves.
struct Triangles {
  std::vector<Point> vertices{};
  Rgba color{};
};

enum class MarkerShape : uint8_t { kCircle, kSquare, kDiamond, kTriangleUp, kTriangleDown, kStar, kPlus, kCross };

// A marker centred on a point; `size` is its diameter in pixels. kPlus and
// kCross are strokes of `outline_width` (at least 1.5) in the fill colour.
struct Marker {
  Point center{};
  MarkerShape shape = MarkerShape::kCircle;
  float size = 8;
  Rgba fill{};
  Rgba outline = {0, 0, 0, 0};
  float outline_width = 0;
};

// How far a marker reaches from its centre (stars and triangles poke out
// beyond size / 2 so that their area matches a circle's).
float marker_radius(MarkerShape shape, float size);

enum class HAlign : uint8_t { kLeft, kCenter, kRight };
// kTop/kBottom: the font's ascent/descent line; kMiddle: half the cap height
// (centres digits and capitals on the anchor); kBaseline: the baseline.
enum class VAlign : uint8_t { kTop, kMiddle, kBaseline, kBottom };

// One line of text anchored at `position`; `rotation` in degrees turns it
// counter-clockwise on the image about the anchor (90: reads bottom to top).
struct Text {
  std::string text{};
  Point position{};
  float size = 12;
  Rgba color = palette::kInk;
  HAlign h_align = HAlign::kLeft;
  VAlign v_align = VAlign::kBaseline;
  float rotation = 0;
};

// An RGBA image stretched over `destination`.
struct ImageDraw {
  std::shared_ptr<const Image> image{};
  Rect destination{};
  bool smooth = true;  // linear filtering; false: nearest (crisp cells)
};

using Primitive = std::variant<FilledRect, Polyline, Triangles, Marker, Text, ImageDraw>;

class Scene {
 public:
  // A figure of `width` x `height` pixels. Text needs a font; a scene without
  // one (GL pixel tests) throws slgp::Error when given text.
  Scene(int width, int height, Rgba background = palette::kWhite, std::shared_ptr<const Font> font = nullptr);

  int width() const { return width_; }
  int height() const { return height_; }
  Rect bounds() const { return {0, 0, static_cast<float>(width_), static_cast<float>(height_)}; }
  Rgba background() const { return background_; }
  const Font* font() const { return font_.get(); }
  const std::shared_ptr<const Font>& font_ptr() const { return font_; }
  const std::vector<Primitive>& primitives() const { return primitives_; }

  template <typename T>
    requires std::is_constructible_v<Primitive, std::in_place_type_t<T>, T&&>
  void add(T primitive) {
    primitives_.emplace_back(std::in_place_type<T>, std::move(primitive));
  }
  void add_rect(Rect rect, Rgba color) { add(FilledRect{rect, color}); }
  // The rectangle's outline drawn inside its bounds.
  void add_rect_outline(Rect rect, Rgba color, float width = 1, std::vector<float> dash = {});
  void add_line(Point from, Point to, Rgba color, float width = 1, std::vector<float> dash = {});
  void add_polyline(Polyline polyline) { add(std::move(polyline)); }
  void add_marker(Marker marker) { add(marker); }
  // Adds text and returns its bounds (the ascent-descent box, rotated).
  Rect add_text(Text text);
  Rect add_text(std::string text, Point position, float size, Rgba color, HAlign h = HAlign::kLeft,
                VAlign v = VAlign::kBaseline, float rotation = 0);
  void add_image(std::shared_ptr<const Image> image, Rect destination, bool smooth = true);

  // Where text would be drawn: the origin of its baseline (after alignment),
  // the corners of its ascent-descent box turned with it (top-left, top-right,
  // bottom-right, bottom-left as read) and their axis-aligned bounds. Uses the
  // scene's font.
  Rect text_bounds(const Text& text) const;
  std::array<Point, 4> text_corners(const Text& text) const;
  Point text_origin(const Text& text, const TextLayout& layout) const;
  float text_width(std::string_view text, float size) const;

  // Every text primitive with its bounds, in draw order (for layout tests).
  std::vector<std::pair<const Text*, Rect>> texts() const;

 private:
  const Font& text_font() const;
  int width_, height_;
  Rgba background_;
  std::shared_ptr<const Font> font_;
  std::vector<Primitive> primitives_;
};

}  // namespace slgp::render
