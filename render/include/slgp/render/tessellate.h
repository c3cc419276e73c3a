// Turning a scene into triangles on the CPU: thick polylines become quads with
// mitred joins (so translucent strokes do not double-blend at joins), dashes
// are cut by arc length, markers become fans, text becomes glyph quads from a
// GlyphAtlas. Everything lands in one vertex/index buffer with few batches
// (a batch ends only where an image primitive needs its own texture), which is
// what keeps 10,000 segments cheap. Pure CPU code; the GL backend uploads it.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "slgp/render/font.h"
#include "slgp/render/scene.h"

namespace slgp::render {

struct Vertex {
  float x = 0, y = 0;  // pixels, y down
  float u = 0, v = 0;  // texture coordinates
  Rgba color;          // straight alpha
};
static_assert(sizeof(Vertex) == 20);

// A run of indices drawn with one texture: the glyph atlas, or an image.
struct DrawBatch {
  int image = -1;  // index into Mesh::images, or -1 for the glyph atlas
  bool smooth = true;
  uint32_t first_index = 0, index_count = 0;
};

struct Mesh {
  std::vector<Vertex> vertices;
  std::vector<uint32_t> indices;  // triangles
  std::vector<DrawBatch> batches;
  std::vector<const Image*> images;
  Point solid_uv;  // where untextured geometry samples the atlas (an opaque texel)

  void clear();
  // Sum of the triangles' areas (for tests: coverage of a stroke).
  double triangle_area() const;
};

// The text sizes (quantized, sorted, unique) a scene's text needs in an atlas.
std::vector<float> text_sizes(const Scene& scene);

// Appends the whole scene to `mesh` (cleared first; capacity is reused).
// `atlas` may be null when the scene has no text.
void tessellate_scene(const Scene& scene, const GlyphAtlas* atlas, Mesh& mesh);

// The pieces of a polyline that are "on" under a dash pattern (on, off, ...).
std::vector<std::vector<Point>> dash_polyline(std::span<const Point> points, bool closed,
                                              std::span<const float> dash, float offset);

void append_rect(Mesh& mesh, const Rect& rect, Rgba color);
void append_triangles(Mesh& mesh, std::span<const Point> vertices, Rgba color);
void append_polyline(Mesh& mesh, const Polyline& polyline);
void append_marker(Mesh& mesh, const Marker& marker);
void append_text(Mesh& mesh, const Scene& scene, const Text& text, const GlyphAtlas& atlas);

}  // namespace slgp::render
