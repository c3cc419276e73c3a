#include "slgp/render/scene.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::render {

Scene::Scene(int width, int height, Rgba background, std::shared_ptr<const Font> font)
    : width_(width), height_(height), background_(background), font_(std::move(font)) {
  if (width <= 0 || height <= 0) {
    throw Error(fmt::format("a figure must be at least 1x1 pixels (got {}x{})", width, height));
  }
}

void Scene::add_rect_outline(Rect rect, Rgba color, float width, std::vector<float> dash) {
  const float h = width / 2;
  Polyline outline;
  outline.points = {{rect.left() + h, rect.top() + h},
                    {rect.right() - h, rect.top() + h},
                    {rect.right() - h, rect.bottom() - h},
                    {rect.left() + h, rect.bottom() - h}};
  outline.color = color;
  outline.width = width;
  outline.closed = true;
  outline.dash = std::move(dash);
  add(std::move(outline));
}

void Scene::add_line(Point from, Point to, Rgba color, float width, std::vector<float> dash) {
  Polyline line;
  line.points = {from, to};
  line.color = color;
  line.width = width;
  line.dash = std::move(dash);
  add(std::move(line));
}

Rect Scene::add_text(Text text) {
  const Rect bounds = text_bounds(text);
  add(std::move(text));
  return bounds;
}

Rect Scene::add_text(std::string text, Point position, float size, Rgba color, HAlign h, VAlign v, float rotation) {
  return add_text(Text{std::move(text), position, size, color, h, v, rotation});
}

void Scene::add_image(std::shared_ptr<const Image> image, Rect destination, bool smooth) {
  add(ImageDraw{std::move(image), destination, smooth});
}

const Font& Scene::text_font() const {
  if (!font_) throw Error("this scene has no font, so it cannot hold text; build it with a font (Font::load_default())");
  return *font_;
}

float Scene::text_width(std::string_view text, float size) const { return text_font().measure(text, size); }

namespace {

// Rotates a local offset (x right, y down) counter-clockwise on the image by `degrees`.
Point rotate(Point local, float degrees) {
  if (degrees == 0) return local;
  const float radians = degrees * std::numbers::pi_v<float> / 180.0f;
  const float c = std::cos(radians), s = std::sin(radians);
  return {local.x * c + local.y * s, -local.x * s + local.y * c};
}

}  // namespace

Point Scene::text_origin(const Text& text, const TextLayout& layout) const {
  const FontMetrics m = text_font().metrics(quantize_text_size(text.size));
  Point local;
  local.x = text.h_align == HAlign::kLeft ? 0 : text.h_align == HAlign::kCenter ? -layout.width / 2 : -layout.width;
  switch (text.v_align) {
    case VAlign::kTop: local.y = m.ascent; break;
    case VAlign::kMiddle: local.y = m.cap_height / 2; break;
    case VAlign::kBaseline: local.y = 0; break;
    case VAlign::kBottom: local.y = -m.descent; break;
  }
  return text.position + rotate(local, text.rotation);
}

std::array<Point, 4> Scene::text_corners(const Text& text) const {
  const TextLayout layout = text_font().layout(text.text, text.size);
  const Point origin = text_origin(text, layout);
  const Point local[4] = {{0, -layout.ascent}, {layout.width, -layout.ascent}, {layout.width, layout.descent},
                          {0, layout.descent}};
  std::array<Point, 4> corners;
  for (size_t k = 0; k < 4; ++k) corners[k] = origin + rotate(local[k], text.rotation);
  return corners;
}

Rect Scene::text_bounds(const Text& text) const {
  float x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  for (const Point& p : text_corners(text)) {
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
  return Rect::from_corners(x0, y0, x1, y1);
}

std::vector<std::pair<const Text*, Rect>> Scene::texts() const {
  std::vector<std::pair<const Text*, Rect>> out;
  for (const Primitive& p : primitives_) {
    if (const auto* t = std::get_if<Text>(&p)) out.emplace_back(t, text_bounds(*t));
  }
  return out;
}

}  // namespace slgp::render
