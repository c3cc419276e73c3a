#include "slgp/render/tessellate.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <numeric>

#include "slgp/engine/error.h"

namespace slgp::render {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
// Joins whose miter would be longer than this many half-widths are bevelled.
constexpr float kMiterLimit = 4.0f;
constexpr float kMinSegmentLength = 1e-4f;

float length(Point p) { return std::sqrt(p.x * p.x + p.y * p.y); }
Point normalized(Point p) {
  const float l = length(p);
  return l > 0 ? Point{p.x / l, p.y / l} : Point{0, 0};
}
Point normal_of(Point direction) { return {-direction.y, direction.x}; }
float dot(Point a, Point b) { return a.x * b.x + a.y * b.y; }
float cross(Point a, Point b) { return a.x * b.y - a.y * b.x; }

uint32_t add_vertex(Mesh& mesh, Point p, Rgba color) {
  mesh.vertices.push_back({p.x, p.y, mesh.solid_uv.x, mesh.solid_uv.y, color});
  return static_cast<uint32_t>(mesh.vertices.size() - 1);
}

void add_triangle(Mesh& mesh, uint32_t a, uint32_t b, uint32_t c) {
  mesh.indices.insert(mesh.indices.end(), {a, b, c});
}

// A fan from `center` over the polygon `ring` (star-shaped about the centre).
void add_fan(Mesh& mesh, Point center, const std::vector<Point>& ring, Rgba color) {
  const uint32_t c = add_vertex(mesh, center, color);
  const uint32_t first = static_cast<uint32_t>(mesh.vertices.size());
  for (const Point& p : ring) add_vertex(mesh, p, color);
  const auto n = static_cast<uint32_t>(ring.size());
  for (uint32_t k = 0; k < n; ++k) add_triangle(mesh, c, first + k, first + (k + 1) % n);
}

int round_segments(float radius, float angle) {
  return std::clamp(static_cast<int>(std::ceil(angle * std::sqrt(std::max(radius, 0.5f)) * 1.6f)), 3, 64);
}

// Half-disc cap at `p`, bulging in `direction`.
void add_round_cap(Mesh& mesh, Point p, Point direction, float half_width, Rgba color) {
  const Point n = normal_of(direction);
  const int segments = round_segments(half_width, kPi);
  const uint32_t c = add_vertex(mesh, p, color);
  uint32_t previous = add_vertex(mesh, p + n * half_width, color);
  for (int k = 1; k <= segments; ++k) {
    const float a = kPi * static_cast<float>(k) / static_cast<float>(segments);
    const Point offset = n * std::cos(a) + direction * std::sin(a);
    const uint32_t next = add_vertex(mesh, p + offset * half_width, color);
    add_triangle(mesh, c, previous, next);
    previous = next;
  }
}

// One stroke of consecutive (left, right) vertex pairs: quads between neighbours share edges.
class StripBuilder {
 public:
  StripBuilder(Mesh& mesh, Rgba color) : mesh_(mesh), color_(color) {}
  void push(Point left, Point right) {
    const uint32_t l = add_vertex(mesh_, left, color_);
    const uint32_t r = add_vertex(mesh_, right, color_);
    if (has_previous_) {
      add_triangle(mesh_, previous_left_, previous_right_, l);
      add_triangle(mesh_, previous_right_, r, l);
    }
    previous_left_ = l, previous_right_ = r, has_previous_ = true;
  }
  void restart() { has_previous_ = false; }

 private:
  Mesh& mesh_;
  Rgba color_;
  uint32_t previous_left_ = 0, previous_right_ = 0;
  bool has_previous_ = false;
};

// Strokes one solid piece (no dashes).
void stroke(Mesh& mesh, std::span<const Point> input, bool closed, float width, LineCap cap, Rgba color) {
  std::vector<Point> points;
  points.reserve(input.size());
  for (const Point& p : input) {
    if (points.empty() || length(p - points.back()) > kMinSegmentLength) points.push_back(p);
  }
  if (closed && points.size() > 2 && length(points.front() - points.back()) <= kMinSegmentLength) points.pop_back();
  const float h = width / 2;
  if (points.size() < 2) {
    // A zero-length stroke shows only its caps: a dot or a square.
    if (points.size() == 1 && cap == LineCap::kRound) {
      add_round_cap(mesh, points[0], {1, 0}, h, color);
      add_round_cap(mesh, points[0], {-1, 0}, h, color);
    } else if (points.size() == 1 && cap == LineCap::kSquare) {
      append_rect(mesh, {points[0].x - h, points[0].y - h, width, width}, color);
    }
    return;
  }
  if (closed && points.size() < 3) closed = false;
  const size_t n = points.size();
  const size_t segments = closed ? n : n - 1;
  auto direction = [&](size_t s) { return normalized(points[(s + 1) % n] - points[s]); };

  StripBuilder strip(mesh, color);
  // The join at vertex i between segment `a` (arriving) and `b` (leaving).
  auto join = [&](size_t i, size_t a, size_t b) {
    const Point da = direction(a), db = direction(b);
    const Point na = normal_of(da), nb = normal_of(db);
    const Point sum = na + nb;
    const float sum_length = length(sum);
    const Point p = points[i];
    if (sum_length > 1e-6f) {
      const Point m = sum * (1.0f / sum_length);
      const float cos_half = dot(m, na);
      if (cos_half > 1.0f / kMiterLimit) {
        const float miter = h / cos_half;
        strip.push(p + m * miter, p - m * miter);
        return;
      }
    }
    // Sharp turn: end the arriving quad square to its segment, start the next one anew,
    // and fill the wedge on the outer side with a bevel triangle.
    strip.push(p + na * h, p - na * h);
    strip.restart();
    strip.push(p + nb * h, p - nb * h);
    const float side = cross(da, db) > 0 ? -1.0f : 1.0f;
    const uint32_t c = add_vertex(mesh, p, color);
    const uint32_t u = add_vertex(mesh, p + na * (h * side), color);
    const uint32_t v = add_vertex(mesh, p + nb * (h * side), color);
    add_triangle(mesh, c, u, v);
  };

  if (closed) {
    join(0, segments - 1, 0);
    for (size_t i = 1; i < n; ++i) join(i, i - 1, i);
    // Close the ring at vertex 0 again (its join pushed the ring's first pair).
    const Point da = direction(segments - 1), db = direction(0);
    const Point sum = normal_of(da) + normal_of(db);
    const float sum_length = length(sum);
    const Point p = points[0];
    if (sum_length > 1e-6f && dot(sum * (1.0f / sum_length), normal_of(da)) > 1.0f / kMiterLimit) {
      const Point m = sum * (1.0f / sum_length);
      const float miter = h / dot(m, normal_of(da));
      strip.push(p + m * miter, p - m * miter);
    } else {
      strip.push(p + normal_of(da) * h, p - normal_of(da) * h);
    }
    return;
  }
  const Point d0 = direction(0), dn = direction(segments - 1);
  const Point start_extension = cap == LineCap::kSquare ? d0 * (-h) : Point{0, 0};
  const Point end_extension = cap == LineCap::kSquare ? dn * h : Point{0, 0};
  strip.push(points[0] + start_extension + normal_of(d0) * h, points[0] + start_extension - normal_of(d0) * h);
  for (size_t i = 1; i + 1 < n; ++i) join(i, i - 1, i);
  strip.push(points[n - 1] + end_extension + normal_of(dn) * h, points[n - 1] + end_extension - normal_of(dn) * h);
  if (cap == LineCap::kRound) {
    add_round_cap(mesh, points[0], d0 * -1.0f, h, color);
    add_round_cap(mesh, points[n - 1], dn, h, color);
  }
}

// The outline of a marker shape, counter-clockwise, radius `r` around `c`.
std::vector<Point> marker_ring(MarkerShape shape, Point c, float size) {
  const float r = size / 2;
  std::vector<Point> ring;
  auto polygon = [&](int sides, float radius, float start_angle) {
    for (int k = 0; k < sides; ++k) {
      const float a = start_angle + 2 * kPi * static_cast<float>(k) / static_cast<float>(sides);
      ring.push_back({c.x + radius * std::cos(a), c.y - radius * std::sin(a)});
    }
  };
  switch (shape) {
    case MarkerShape::kCircle: polygon(std::max(12, round_segments(r, 2 * kPi)), r, 0); break;
    case MarkerShape::kSquare: {
      const float s = r * 0.86f;
      ring = {{c.x - s, c.y - s}, {c.x + s, c.y - s}, {c.x + s, c.y + s}, {c.x - s, c.y + s}};
      break;
    }
    case MarkerShape::kDiamond: polygon(4, marker_radius(shape, size), kPi / 2); break;
    case MarkerShape::kTriangleUp: polygon(3, marker_radius(shape, size), kPi / 2); break;
    case MarkerShape::kTriangleDown: polygon(3, marker_radius(shape, size), -kPi / 2); break;
    case MarkerShape::kStar:
      for (int k = 0; k < 10; ++k) {
        const float radius = k % 2 == 0 ? marker_radius(shape, size) : 0.5f * r;
        const float a = kPi / 2 + kPi * static_cast<float>(k) / 5.0f;
        ring.push_back({c.x + radius * std::cos(a), c.y - radius * std::sin(a)});
      }
      break;
    case MarkerShape::kPlus:
    case MarkerShape::kCross: break;
  }
  return ring;
}

}  // namespace

float marker_radius(MarkerShape shape, float size) {
  const float r = size / 2;
  switch (shape) {
    case MarkerShape::kSquare: return r * 0.86f * 1.4143f;
    case MarkerShape::kDiamond: return r * 1.12f;
    case MarkerShape::kTriangleUp:
    case MarkerShape::kTriangleDown: return r * 1.18f;
    case MarkerShape::kStar: return r * 1.25f;
    default: return r;
  }
}

void Mesh::clear() {
  vertices.clear();
  indices.clear();
  batches.clear();
  images.clear();
}

double Mesh::triangle_area() const {
  double area = 0;
  for (size_t k = 0; k + 2 < indices.size(); k += 3) {
    const Vertex& a = vertices[indices[k]];
    const Vertex& b = vertices[indices[k + 1]];
    const Vertex& c = vertices[indices[k + 2]];
    area += std::abs((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y)) / 2.0;
  }
  return area;
}

std::vector<std::vector<Point>> dash_polyline(std::span<const Point> points, bool closed, std::span<const float> dash,
                                              float offset) {
  std::vector<std::vector<Point>> pieces;
  const float total = std::accumulate(dash.begin(), dash.end(), 0.0f);
  const bool valid = !dash.empty() && total > 0 &&
                     std::all_of(dash.begin(), dash.end(), [](float d) { return d >= 0 && std::isfinite(d); });
  if (!valid || points.size() < 2) {
    if (!points.empty()) pieces.emplace_back(points.begin(), points.end());
    if (closed && pieces.size() == 1) pieces[0].push_back(points[0]);
    return pieces;
  }
  size_t element = 0;
  float remaining = dash[0];
  float phase = std::fmod(offset, total);
  if (phase < 0) phase += total;
  while (phase > 0) {
    if (phase >= remaining) {
      phase -= remaining;
      element = (element + 1) % dash.size();
      remaining = dash[element];
    } else {
      remaining -= phase;
      phase = 0;
    }
  }
  bool on = element % 2 == 0;
  std::vector<Point> current;
  if (on) current.push_back(points[0]);
  const size_t segments = closed ? points.size() : points.size() - 1;
  for (size_t s = 0; s < segments; ++s) {
    const Point a = points[s], b = points[(s + 1) % points.size()];
    const float segment_length = length(b - a);
    float t = 0;
    while (segment_length - t > remaining) {
      t += remaining;
      const Point p = a + (b - a) * (t / segment_length);
      if (on) {
        current.push_back(p);
        if (current.size() >= 2) pieces.push_back(std::move(current));
        current.clear();
      } else {
        current = {p};
      }
      on = !on;
      element = (element + 1) % dash.size();
      remaining = dash[element];
    }
    remaining -= segment_length - t;
    if (on) current.push_back(b);
  }
  if (on && current.size() >= 2) pieces.push_back(std::move(current));
  return pieces;
}

void append_rect(Mesh& mesh, const Rect& rect, Rgba color) {
  const uint32_t a = add_vertex(mesh, {rect.left(), rect.top()}, color);
  const uint32_t b = add_vertex(mesh, {rect.right(), rect.top()}, color);
  const uint32_t c = add_vertex(mesh, {rect.right(), rect.bottom()}, color);
  const uint32_t d = add_vertex(mesh, {rect.left(), rect.bottom()}, color);
  add_triangle(mesh, a, b, c);
  add_triangle(mesh, a, c, d);
}

void append_triangles(Mesh& mesh, std::span<const Point> vertices, Rgba color) {
  for (size_t k = 0; k + 2 < vertices.size(); k += 3) {
    const uint32_t a = add_vertex(mesh, vertices[k], color);
    const uint32_t b = add_vertex(mesh, vertices[k + 1], color);
    const uint32_t c = add_vertex(mesh, vertices[k + 2], color);
    add_triangle(mesh, a, b, c);
  }
}

void append_polyline(Mesh& mesh, const Polyline& polyline) {
  if (polyline.width <= 0 || polyline.color.a == 0 || polyline.points.empty()) return;
  if (polyline.dash.empty()) {
    stroke(mesh, polyline.points, polyline.closed, polyline.width, polyline.cap, polyline.color);
    return;
  }
  for (const auto& piece : dash_polyline(polyline.points, polyline.closed, polyline.dash, polyline.dash_offset)) {
    stroke(mesh, piece, false, polyline.width, polyline.cap, polyline.color);
  }
}

void append_marker(Mesh& mesh, const Marker& marker) {
  const Point c = marker.center;
  if (marker.shape == MarkerShape::kPlus || marker.shape == MarkerShape::kCross) {
    const float r = marker.size / 2;
    const float w = std::max(marker.outline_width, 1.5f);
    const float k = marker.shape == MarkerShape::kCross ? r * 0.7071f : r;
    const Point a1 = marker.shape == MarkerShape::kCross ? Point{c.x - k, c.y - k} : Point{c.x - r, c.y};
    const Point b1 = marker.shape == MarkerShape::kCross ? Point{c.x + k, c.y + k} : Point{c.x + r, c.y};
    const Point a2 = marker.shape == MarkerShape::kCross ? Point{c.x - k, c.y + k} : Point{c.x, c.y - r};
    const Point b2 = marker.shape == MarkerShape::kCross ? Point{c.x + k, c.y - k} : Point{c.x, c.y + r};
    const Point first[2] = {a1, b1}, second[2] = {a2, b2};
    stroke(mesh, first, false, w, LineCap::kButt, marker.fill);
    stroke(mesh, second, false, w, LineCap::kButt, marker.fill);
    return;
  }
  const std::vector<Point> ring = marker_ring(marker.shape, c, marker.size);
  if (marker.fill.a > 0) add_fan(mesh, c, ring, marker.fill);
  if (marker.outline.a > 0 && marker.outline_width > 0) {
    stroke(mesh, ring, true, marker.outline_width, LineCap::kButt, marker.outline);
  }
}

void append_text(Mesh& mesh, const Scene& scene, const Text& text, const GlyphAtlas& atlas) {
  if (text.text.empty() || text.color.a == 0) return;
  const TextLayout layout = atlas.font().layout(text.text, text.size);
  Point origin = scene.text_origin(text, layout);
  const bool upright = text.rotation == 0;
  if (upright) origin = {std::round(origin.x), std::round(origin.y)};
  const float radians = text.rotation * kPi / 180.0f;
  const float cs = std::cos(radians), sn = std::sin(radians);
  auto place = [&](float x, float y) -> Point {
    if (upright) return {origin.x + x, origin.y + y};
    return {origin.x + x * cs + y * sn, origin.y - x * sn + y * cs};
  };
  for (const PlacedGlyph& g : layout.glyphs) {
    const auto quad = atlas.glyph(g.codepoint, g.size);
    assert(quad && "the atlas must hold every size of the scene (see text_sizes)");
    if (!quad || quad->x1 <= quad->x0 || quad->y1 <= quad->y0) continue;
    // Upright glyphs sit on whole-pixel baselines so their rows stay crisp.
    const float baseline = upright ? std::round(origin.y + g.y) - origin.y : g.y;
    const Point p0 = place(g.x + quad->x0, baseline + quad->y0);
    const Point p1 = place(g.x + quad->x1, baseline + quad->y0);
    const Point p2 = place(g.x + quad->x1, baseline + quad->y1);
    const Point p3 = place(g.x + quad->x0, baseline + quad->y1);
    const auto first = static_cast<uint32_t>(mesh.vertices.size());
    mesh.vertices.push_back({p0.x, p0.y, quad->u0, quad->v0, text.color});
    mesh.vertices.push_back({p1.x, p1.y, quad->u1, quad->v0, text.color});
    mesh.vertices.push_back({p2.x, p2.y, quad->u1, quad->v1, text.color});
    mesh.vertices.push_back({p3.x, p3.y, quad->u0, quad->v1, text.color});
    add_triangle(mesh, first, first + 1, first + 2);
    add_triangle(mesh, first, first + 2, first + 3);
  }
}

std::vector<float> text_sizes(const Scene& scene) {
  std::vector<float> sizes;
  for (const Primitive& p : scene.primitives()) {
    const auto* text = std::get_if<Text>(&p);
    if (!text || text->text.empty()) continue;
    if (!scene.font()) throw Error("a scene with text needs a font (build it with Font::load_default())");
    const float base = quantize_text_size(text->size);
    if (std::find(sizes.begin(), sizes.end(), base) == sizes.end()) sizes.push_back(base);
    if (text->text.find('{') == std::string::npos) continue;  // no sub/superscripts
    for (const PlacedGlyph& g : scene.font()->layout(text->text, text->size).glyphs) {
      if (std::find(sizes.begin(), sizes.end(), g.size) == sizes.end()) sizes.push_back(g.size);
    }
  }
  std::sort(sizes.begin(), sizes.end());
  return sizes;
}

void tessellate_scene(const Scene& scene, const GlyphAtlas* atlas, Mesh& mesh) {
  mesh.clear();
  mesh.solid_uv = atlas ? atlas->solid_uv() : Point{0.5f, 0.5f};
  auto close_batch = [&mesh] {
    const auto end = static_cast<uint32_t>(mesh.indices.size());
    const uint32_t begin = mesh.batches.empty() ? 0 : mesh.batches.back().first_index + mesh.batches.back().index_count;
    if (end > begin) mesh.batches.push_back({-1, true, begin, end - begin});
  };
  for (const Primitive& primitive : scene.primitives()) {
    std::visit(
        [&](const auto& p) {
          using T = std::decay_t<decltype(p)>;
          if constexpr (std::is_same_v<T, FilledRect>) {
            if (p.color.a > 0) append_rect(mesh, p.rect, p.color);
          } else if constexpr (std::is_same_v<T, Polyline>) {
            append_polyline(mesh, p);
          } else if constexpr (std::is_same_v<T, Triangles>) {
            if (p.color.a > 0) append_triangles(mesh, p.vertices, p.color);
          } else if constexpr (std::is_same_v<T, Marker>) {
            append_marker(mesh, p);
          } else if constexpr (std::is_same_v<T, Text>) {
            assert(atlas && "a scene with text needs a glyph atlas");
            if (atlas) append_text(mesh, scene, p, *atlas);
          } else if constexpr (std::is_same_v<T, ImageDraw>) {
            if (!p.image || p.image->empty()) return;
            close_batch();
            const auto first = static_cast<uint32_t>(mesh.vertices.size());
            const Rect& r = p.destination;
            const Rgba white = palette::kWhite;
            mesh.vertices.push_back({r.left(), r.top(), 0, 0, white});
            mesh.vertices.push_back({r.right(), r.top(), 1, 0, white});
            mesh.vertices.push_back({r.right(), r.bottom(), 1, 1, white});
            mesh.vertices.push_back({r.left(), r.bottom(), 0, 1, white});
            const auto begin = static_cast<uint32_t>(mesh.indices.size());
            add_triangle(mesh, first, first + 1, first + 2);
            add_triangle(mesh, first, first + 2, first + 3);
            mesh.images.push_back(p.image.get());
            mesh.batches.push_back({static_cast<int>(mesh.images.size() - 1), p.smooth, begin, 6});
          }
        },
        primitive);
  }
  close_batch();
}

}  // namespace slgp::render
