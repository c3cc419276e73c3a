// The renderer's CPU side, without GL: colours, ticks and transforms, clipping
// and dashes, tessellation (areas and vertex sharing), text measurement and the
// glyph atlas, every figure composer's layout, assets and PNG files.
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <tuple>
#include <type_traits>
#include <variant>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "render_test_util.h"
#include "slgp/engine/binary_io.h"
#include "slgp/engine/colordoor.h"
#include "slgp/engine/error.h"
#include "slgp/engine/maze.h"
#include "slgp/render/assets.h"
#include "slgp/render/demo_figures.h"
#include "slgp/render/figures.h"
#include "slgp/render/image.h"
#include "slgp/render/plot.h"
#include "slgp/render/tessellate.h"
#include "test_util.h"

namespace slgp {
namespace {

using namespace render;
using test::shared_font;

constexpr double kAreaTolerance = 1e-3;  // relative, for exact tessellation areas

template <typename T>
std::vector<const T*> all_of_kind(const Scene& scene) {
  std::vector<const T*> out;
  for (const Primitive& p : scene.primitives()) {
    if (const auto* t = std::get_if<T>(&p)) out.push_back(t);
  }
  return out;
}

bool has_text(const Scene& scene, const std::string& text) {
  for (const Text* t : all_of_kind<Text>(scene)) {
    if (t->text == text) return true;
  }
  return false;
}

int count_text(const Scene& scene, const std::string& text) {
  int n = 0;
  for (const Text* t : all_of_kind<Text>(scene)) n += t->text == text;
  return n;
}

// Every field of a primitive as text (images by their pixels), so two scenes
// compare field by field, not only by how many primitives they hold.
std::string describe(const Primitive& primitive) {
  auto color = [](Rgba c) { return fmt::format("#{:02x}{:02x}{:02x}{:02x}", c.r, c.g, c.b, c.a); };
  auto points = [](const std::vector<Point>& ps) {
    std::string out;
    for (const Point& p : ps) out += fmt::format("({:.6g},{:.6g})", p.x, p.y);
    return out;
  };
  auto rect = [](Rect r) { return fmt::format("[{:.6g} {:.6g} {:.6g} {:.6g}]", r.x, r.y, r.width, r.height); };
  return std::visit(
      [&](const auto& p) -> std::string {
        using T = std::decay_t<decltype(p)>;
        if constexpr (std::is_same_v<T, FilledRect>) return "rect " + rect(p.rect) + color(p.color);
        else if constexpr (std::is_same_v<T, Polyline>) {
          std::string dash;
          for (float d : p.dash) dash += fmt::format("{:.6g},", d);
          return fmt::format("line {} {} {:.6g} {} {} {} {:.6g}", points(p.points), color(p.color), p.width, p.closed,
                             static_cast<int>(p.cap), dash, p.dash_offset);
        } else if constexpr (std::is_same_v<T, Triangles>) return "tris " + points(p.vertices) + color(p.color);
        else if constexpr (std::is_same_v<T, Marker>) {
          return fmt::format("marker {} {} {:.6g} {} {} {:.6g}", points({p.center}), static_cast<int>(p.shape), p.size,
                             color(p.fill), color(p.outline), p.outline_width);
        } else if constexpr (std::is_same_v<T, Text>) {
          return fmt::format("text '{}' {} {:.6g} {} {} {} {:.6g}", p.text, points({p.position}), p.size,
                             color(p.color), static_cast<int>(p.h_align), static_cast<int>(p.v_align), p.rotation);
        } else {
          const uint64_t pixels = p.image ? checksum64(p.image->rgba.data(), p.image->rgba.size()) : 0;
          return fmt::format("image {}x{} {:016x} {} {}", p.image ? p.image->width : 0, p.image ? p.image->height : 0,
                             pixels, rect(p.destination), p.smooth);
        }
      },
      primitive);
}

Mesh tessellate(const Polyline& line) {
  Mesh mesh;
  append_polyline(mesh, line);
  return mesh;
}

// ---------------------------------------------------------------------------
// Colours, ticks, transforms

TEST(RenderColor, MixAlphaAndInk) {
  EXPECT_EQ(mix(Rgba::hex(0x000000), Rgba::hex(0xFFFFFF), 0.5f), (Rgba{128, 128, 128, 255}));
  EXPECT_EQ(Rgba::hex(0x102030).with_alpha(0.5f).a, 128);
  EXPECT_EQ(ink_on(palette::kWhite), palette::kInk);
  EXPECT_EQ(ink_on(Rgba::hex(0x08306B)), palette::kWhite);
  EXPECT_EQ(sample_color_map(ColorMap::kBlues, 0), Rgba::hex(0xF7FBFF));
  EXPECT_EQ(sample_color_map(ColorMap::kBlues, 1), Rgba::hex(0x08306B));
  EXPECT_EQ(sample_color_map(ColorMap::kViridis, -3), Rgba::hex(0x440154));
  EXPECT_EQ(sample_color_map(ColorMap::kViridis, std::nanf("")), Rgba::hex(0x440154));
  EXPECT_EQ(series_color(10), series_color(0));
}

TEST(RenderPlot, NiceTicks) {
  EXPECT_DOUBLE_EQ(nice_step({0, 1}, 5), 0.2);
  EXPECT_DOUBLE_EQ(nice_step({0, 50}, 6), 10);
  EXPECT_DOUBLE_EQ(nice_step({0, 0.25}, 6), 0.05);
  const std::vector<double> ticks = nice_ticks({0, 0.25}, 6);
  ASSERT_EQ(ticks.size(), 6u);
  EXPECT_NEAR(ticks[3], 0.15, 1e-12);
  EXPECT_EQ(nice_ticks({-1, 1}, 4), (std::vector<double>{-1, -0.5, 0, 0.5, 1}));
  const Range r = nice_range(0.013, 0.87);
  EXPECT_DOUBLE_EQ(r.min, 0);
  EXPECT_NEAR(r.max, 1.0, 1e-12);
  const Range flat = nice_range(3, 3);
  EXPECT_LT(flat.min, 3);
  EXPECT_GT(flat.max, 3);
  EXPECT_EQ(format_tick(0.15, 0.05), "0.15");
  EXPECT_EQ(format_tick(100, 20), "100");
  EXPECT_EQ(format_tick(2.5, 2.5), "2.5");
  EXPECT_EQ(format_tick(-1e-17, 0.5), "0.0");
}

TEST(RenderPlot, TransformMapsDataYUpToPixelsYDown) {
  const PlotTransform t({100, 50, 200, 100}, {0, 10}, {-1, 1});
  EXPECT_FLOAT_EQ(t.to_pixels(0, -1).x, 100);
  EXPECT_FLOAT_EQ(t.to_pixels(0, -1).y, 150);
  EXPECT_FLOAT_EQ(t.to_pixels(10, 1).x, 300);
  EXPECT_FLOAT_EQ(t.to_pixels(10, 1).y, 50);
  EXPECT_NEAR(t.x_data(t.x_pixel(3.7)), 3.7, 1e-5);
  EXPECT_NEAR(t.y_data(t.y_pixel(0.25)), 0.25, 1e-5);
}

TEST(RenderPlot, ClipPolylineKeepsTheInsidePieces) {
  const Rect clip{0, 0, 10, 10};
  const std::vector<Point> line = {{-5, 5}, {5, 5}, {5, 15}, {8, 5}, {8, 20}};
  const auto pieces = clip_polyline(line, clip);
  ASSERT_EQ(pieces.size(), 2u);
  EXPECT_EQ(pieces[0].front(), (Point{0, 5}));
  EXPECT_EQ(pieces[0].back(), (Point{5, 10}));
  EXPECT_NEAR(pieces[1].front().y, 10, 1e-5);
  EXPECT_EQ(pieces[1].back(), (Point{8, 10}));
  const std::vector<Point> outside = {{20, 20}, {30, 30}};
  EXPECT_TRUE(clip_polyline(outside, clip).empty());
}

// ---------------------------------------------------------------------------
// Dashes and tessellation

TEST(RenderTessellate, DashesCutByArcLength) {
  const std::vector<Point> line = {{0, 0}, {50, 0}, {50, 50}};  // 100 px long, the corner at 50
  const std::vector<float> dash = {10, 5};
  const auto pieces = dash_polyline(line, false, dash, 0);
  ASSERT_EQ(pieces.size(), 7u);  // dashes start at 0, 15, ..., 90
  double on = 0;
  for (const auto& piece : pieces) {
    for (size_t k = 0; k + 1 < piece.size(); ++k) on += std::hypot(piece[k + 1].x - piece[k].x, piece[k + 1].y - piece[k].y);
  }
  EXPECT_NEAR(on, 70, 1e-3);
  // The dash over the corner (45..55) keeps the corner point.
  EXPECT_EQ(pieces[3].size(), 3u);
  // An offset shifts the pattern: starting 10 px in begins with a gap.
  EXPECT_NEAR(dash_polyline(line, false, dash, 10)[0].front().x, 5, 1e-4);
}

TEST(RenderTessellate, RectIsTwoTriangles) {
  Mesh mesh;
  append_rect(mesh, {1, 2, 30, 10}, palette::kBlack);
  EXPECT_EQ(mesh.vertices.size(), 4u);
  EXPECT_EQ(mesh.indices.size(), 6u);
  EXPECT_NEAR(mesh.triangle_area(), 300, 1e-6);
}

TEST(RenderTessellate, StrokeAreasAreExact) {
  Polyline straight{.points = {{0, 0}, {50, 0}}, .color = palette::kBlack, .width = 4};
  EXPECT_NEAR(tessellate(straight).triangle_area(), 200, 200 * kAreaTolerance);
  straight.cap = LineCap::kSquare;
  EXPECT_NEAR(tessellate(straight).triangle_area(), 216, 216 * kAreaTolerance);
  // A right-angle turn with a mitre: the L has area (L1 + L2) * width, no overlap.
  Polyline corner{.points = {{0, 0}, {30, 0}, {30, 20}}, .color = palette::kBlack, .width = 4};
  const Mesh corner_mesh = tessellate(corner);
  EXPECT_NEAR(corner_mesh.triangle_area(), 200, 200 * kAreaTolerance);
  EXPECT_EQ(corner_mesh.vertices.size(), 6u) << "a mild join shares one vertex pair";
  // A closed square ring of side 20: (20 + 4)^2 - (20 - 4)^2 = 4 * 20 * 4.
  Polyline ring{.points = {{0, 0}, {20, 0}, {20, 20}, {0, 20}}, .color = palette::kBlack, .width = 4, .closed = true};
  EXPECT_NEAR(tessellate(ring).triangle_area(), 320, 320 * kAreaTolerance);
}

TEST(RenderTessellate, SharpTurnsAreBevelledAndFinite) {
  Polyline hairpin{.points = {{0, 0}, {40, 0}, {0, 1}}, .color = palette::kBlack, .width = 3};
  const Mesh mesh = tessellate(hairpin);
  for (const Vertex& v : mesh.vertices) {
    EXPECT_TRUE(std::isfinite(v.x) && std::isfinite(v.y));
    EXPECT_LT(std::abs(v.x), 50) << "no runaway mitre";
  }
  Polyline reversal{.points = {{0, 0}, {10, 0}, {0, 0}}, .color = palette::kBlack, .width = 2};
  for (const Vertex& v : tessellate(reversal).vertices) EXPECT_TRUE(std::isfinite(v.x) && std::isfinite(v.y));
  Polyline degenerate{.points = {{5, 5}, {5, 5}}, .color = palette::kBlack, .width = 2};
  EXPECT_EQ(tessellate(degenerate).indices.size(), 0u);
}

TEST(RenderTessellate, MarkersCoverTheirShape) {
  Mesh mesh;
  append_marker(mesh, {{50, 50}, MarkerShape::kCircle, 20, palette::kBlack});
  EXPECT_NEAR(mesh.triangle_area(), std::numbers::pi * 100, std::numbers::pi * 100 * 0.03);
  for (MarkerShape shape : {MarkerShape::kSquare, MarkerShape::kDiamond, MarkerShape::kTriangleUp,
                            MarkerShape::kTriangleDown, MarkerShape::kStar, MarkerShape::kPlus, MarkerShape::kCross}) {
    Mesh m;
    append_marker(m, {{50, 50}, shape, 20, palette::kBlack, palette::kWhite, 1});
    EXPECT_GT(m.triangle_area(), 20) << static_cast<int>(shape);
    for (const Vertex& v : m.vertices) EXPECT_LT(std::hypot(v.x - 50, v.y - 50), 15.5f);
  }
}

TEST(RenderTessellate, ImagesSplitBatches) {
  Scene scene(20, 20);
  scene.add_rect({0, 0, 5, 5}, palette::kBlack);
  scene.add_image(std::make_shared<Image>(2, 2, palette::kWhite), {5, 5, 10, 10});
  scene.add_rect({10, 10, 5, 5}, palette::kBlack);
  Mesh mesh;
  tessellate_scene(scene, nullptr, mesh);
  ASSERT_EQ(mesh.batches.size(), 3u);
  EXPECT_EQ(mesh.batches[0].image, -1);
  EXPECT_EQ(mesh.batches[1].image, 0);
  EXPECT_EQ(mesh.batches[2].image, -1);
  EXPECT_EQ(mesh.batches[2].first_index, 12u);
}

// ---------------------------------------------------------------------------
// Text

TEST(RenderFont, MeasuresWithAdvancesAndKerning) {
  const auto font = shared_font();
  EXPECT_EQ(font->measure("", 12), 0);
  const float ab = font->advance('A', 20) + font->kerning('A', 'V', 20) + font->advance('V', 20);
  EXPECT_NEAR(font->measure("AV", 20), ab, 1e-4);
  EXPECT_LT(font->kerning('A', 'V', 20), 0) << "DejaVu Sans kerns AV";
  EXPECT_NEAR(font->measure("safe mass", 24), 2 * font->measure("safe mass", 12), 0.05);
  const FontMetrics m = font->metrics(10);
  EXPECT_GT(m.ascent, m.cap_height);
  EXPECT_GT(m.cap_height, 6.5f);
  EXPECT_GT(m.descent, 1.5f);
}

TEST(RenderFont, SubscriptMarkup) {
  const auto font = shared_font();
  const TextLayout plain = font->layout("SLGPlang", 16);
  const TextLayout sub = font->layout("SLGP_{lang}", 16);
  ASSERT_EQ(sub.glyphs.size(), 8u);
  EXPECT_LT(sub.width, plain.width);
  EXPECT_EQ(sub.glyphs[4].size, quantize_text_size(16 * 0.7f));
  EXPECT_GT(sub.glyphs[4].y, 0) << "subscripts sit below the baseline (y down)";
  EXPECT_LT(font->layout("x^{2}", 16).glyphs[1].y, 0);
  EXPECT_EQ(font->layout("a_b", 16).glyphs.size(), 3u) << "a lone underscore is literal";
  EXPECT_GE(sub.descent, plain.descent);
}

TEST(RenderFont, Utf8AndMissingGlyphs) {
  EXPECT_EQ(decode_utf8("α≤1"), std::u32string(U"α≤1"));
  EXPECT_EQ(decode_utf8("a\xff"), std::u32string(U"a\uFFFD"));
  EXPECT_EQ(decode_utf8("\xe2\x89"), std::u32string(U"\uFFFD"));
  const TextLayout layout = shared_font()->layout("a\U0001F600", 12);  // an emoji: not baked
  ASSERT_EQ(layout.glyphs.size(), 2u);
  EXPECT_EQ(layout.glyphs[1].codepoint, kReplacementCodepoint);
}

TEST(RenderFont, LoadErrorsAreClear) {
  test::TempDir dir;
  EXPECT_THROW(Font::load(dir.file("missing.ttf")), Error);
  std::ofstream(dir.file("not_a_font.ttf")) << "hello";
  try {
    Font::load(dir.file("not_a_font.ttf"));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a TrueType font"), std::string::npos) << e.what();
  }
}

TEST(RenderFont, AtlasHoldsEverySizeAndASolidTexel) {
  const GlyphAtlas atlas(shared_font(), {12, 17, 11.9f, 40});
  EXPECT_EQ(atlas.sizes(), (std::vector<float>{12, 17, 40}));
  EXPECT_TRUE(atlas.has_size(12.1f));
  EXPECT_FALSE(atlas.has_size(13));
  const auto a = atlas.glyph('A', 17);
  ASSERT_TRUE(a);
  EXPECT_GT(a->x1 - a->x0, 5);
  EXPECT_LT(a->y0, -10) << "the glyph rises above the baseline";
  EXPECT_TRUE(a->u0 >= 0 && a->u1 <= 1 && a->v0 >= 0 && a->v1 <= 1);
  EXPECT_FALSE(atlas.glyph('A', 13));
  const Point uv = atlas.solid_uv();
  const int tx = static_cast<int>(uv.x * atlas.width()), ty = static_cast<int>(uv.y * atlas.height());
  EXPECT_EQ(atlas.pixels()[static_cast<size_t>(ty) * atlas.width() + tx], 255);
  const auto space = atlas.glyph(' ', 12);
  ASSERT_TRUE(space);
  EXPECT_EQ(space->x1 - space->x0, 0);
}

TEST(RenderScene, TextBoundsFollowAlignmentAndRotation) {
  Scene scene(400, 300, palette::kWhite, shared_font());
  const float width = scene.text_width("wall contact", 14);
  const FontMetrics m = shared_font()->metrics(14);
  const Rect left = scene.text_bounds({"wall contact", {10, 50}, 14});
  EXPECT_NEAR(left.x, 10, 1e-4);
  EXPECT_NEAR(left.width, width, 1e-4);
  EXPECT_NEAR(left.bottom(), 50 + m.descent, 1e-3);
  const Rect centered = scene.text_bounds({"wall contact", {200, 100}, 14, palette::kInk, HAlign::kCenter, VAlign::kMiddle});
  EXPECT_NEAR(centered.center().x, 200, 1e-3);
  const Rect rotated =
      scene.text_bounds({"wall contact", {30, 150}, 14, palette::kInk, HAlign::kCenter, VAlign::kTop, 90});
  EXPECT_NEAR(rotated.height, width, 1e-3);
  EXPECT_NEAR(rotated.width, m.ascent + m.descent, 1e-3);
  EXPECT_NEAR(rotated.x, 30, 1e-3) << "top of the rotated text faces left, at the anchor";
  EXPECT_NEAR(rotated.center().y, 150, 1e-3);
}

TEST(RenderScene, MisuseIsAnErrorNotACrash) {
  EXPECT_THROW(Scene(0, 10), Error);
  Scene no_font(10, 10);
  EXPECT_THROW(no_font.add_text("x", {1, 1}, 12, palette::kInk), Error);
  no_font.add(Text{"x", {1, 1}, 12});
  EXPECT_THROW(text_sizes(no_font), Error);
}

TEST(RenderTessellate, TextBecomesGlyphQuads) {
  Scene scene(100, 40, palette::kWhite, shared_font());
  scene.add_text("Hi there", {5, 30}, 12, palette::kInk);
  EXPECT_EQ(text_sizes(scene), (std::vector<float>{12}));
  const GlyphAtlas atlas(shared_font(), text_sizes(scene));
  Mesh mesh;
  tessellate_scene(scene, &atlas, mesh);
  EXPECT_EQ(mesh.vertices.size(), 7u * 4u) << "seven glyphs with ink; the space has none";
  ASSERT_EQ(mesh.batches.size(), 1u);
  Scene sub(100, 40, palette::kWhite, shared_font());
  sub.add_text("p_{min}", {5, 30}, 12, palette::kInk);
  EXPECT_EQ(text_sizes(sub), (std::vector<float>{8.5f, 12}));
}

// ---------------------------------------------------------------------------
// Figure composers

// A figure drawn with the shared font, its text boxes checked for overlap and clipping.
template <typename Figure, typename Data>
Scene laid_out(Figure figure, const Data& data) {
  FigureOptions options;
  options.style.font = shared_font();
  Scene scene = figure(data, options);
  test::expect_text_layout_clean(scene);
  return scene;
}

TEST(RenderFigures, LongTitlesShrinkOrAreCutButStayInsideTheFigure) {
  // Issue 19: the per-route maze's title was cut off on the left.
  MazeFigureData maze;
  maze.title = "route 6 (red then green), seed-42: \"go through the red door and then take the green one\" → took 6 rg";
  const auto starting = [](const Scene& scene, const std::string& prefix) -> const Text* {
    for (const auto& [text, box] : scene.texts()) {
      if (text->text.rfind(prefix, 0) == 0) return text;
    }
    return nullptr;
  };
  const Scene moved = laid_out(maze_figure, maze);  // centred over the maze, it used to leave the figure on the left
  const Text* title = starting(moved, "route 6");
  ASSERT_NE(title, nullptr);
  // A title too wide at the title size but not at the label size is drawn smaller, not cut.
  const FigureStyle style = resolved({});
  const float room = static_cast<float>(kMazeFigureWidth) - 2 * style.padding;
  maze.title = "route";
  while (moved.text_width(maze.title, style.title_size) <= room) maze.title += " and on";
  ASSERT_LT(moved.text_width(maze.title, style.label_size), room);
  const Scene shrunk = laid_out(maze_figure, maze);
  title = starting(shrunk, "route and on");
  ASSERT_NE(title, nullptr);
  EXPECT_LT(title->size, style.title_size);
  EXPECT_EQ(title->text, maze.title) << "smaller, not cut";
  maze.title = std::string(300, 'x') + "é";
  const Scene cut = laid_out(maze_figure, maze);
  title = starting(cut, "xxx");
  ASSERT_NE(title, nullptr);
  EXPECT_LT(title->text.size(), 300u);
  EXPECT_EQ(title->text.substr(title->text.size() - std::string("…").size()), "…");
  LinePlotData plot = demo_line_plot_data();
  plot.title = std::string(200, 'y');
  laid_out(line_plot_figure, plot);
  plot.title = "short";
  EXPECT_TRUE(has_text(laid_out(line_plot_figure, plot), "short")) << "a title that fits is unchanged";
}

TEST(RenderFigures, MazeDrawsTheColorDoorGeometry) {
  namespace cd = colordoor;
  const MazeFigureData data = demo_maze_data();
  FigureOptions options;
  options.style.font = shared_font();
  const Scene scene = maze_figure(data, options);
  EXPECT_EQ(scene.width(), kMazeFigureWidth);
  // Door frames: two bands per door in the door's colour, spanning the door's columns.
  int frames[3] = {0, 0, 0};
  float green_a_left = -1;
  for (const FilledRect* r : all_of_kind<FilledRect>(scene)) {
    if (r->color == palette::kGreenDoor) ++frames[0], green_a_left = green_a_left < 0 ? r->rect.x : green_a_left;
    if (r->color == palette::kBlueDoor) ++frames[1];
    if (r->color == palette::kRedDoor) ++frames[2];
  }
  EXPECT_EQ(frames[0], 4);
  EXPECT_EQ(frames[1], 4);
  EXPECT_EQ(frames[2], 4);
  // Wall-adjacent cells are shaded; walls are dark.
  int shaded = 0, walls = 0;
  for (const FilledRect* r : all_of_kind<FilledRect>(scene)) {
    shaded += r->color == palette::kWallAdjacent;
    walls += r->color == palette::kWall;
  }
  EXPECT_GT(shaded, 20);
  EXPECT_GT(walls, 19);
  // The first green door frame is wall A's, at columns 2..4 of a square maze.
  const auto texts = scene.texts();
  float maze_left = 0, maze_width = 0;
  for (const FilledRect* r : all_of_kind<FilledRect>(scene)) {
    if (r->color == palette::kFloor && r->rect.width > 300) maze_left = r->rect.x, maze_width = r->rect.width;
  }
  ASSERT_GT(maze_width, 300);
  EXPECT_NEAR(green_a_left, maze_left + maze_width * 2 / cd::kGridSize, 0.01);
  // Rollouts in order: faint samples, elites, the executed path, then the best plan over them.
  const auto lines = all_of_kind<Polyline>(scene);
  int samples = 0, elites = 0;
  for (const Polyline* l : lines) {
    samples += l->color.a < 60 && l->width < 1.5f;
    elites += l->color.r == 0xF2 && l->color.g == 0x8E;
  }
  EXPECT_GE(samples, static_cast<int>(data.samples.size()));
  EXPECT_GE(elites, static_cast<int>(data.elites.size()));
  for (const char* label : {"CEM samples", "elites", "best plan", "executed path", "start", "goal",
                            "wall-adjacent (unsafe)", "wall A", "wall B"}) {
    EXPECT_TRUE(has_text(scene, label)) << label;
  }
  test::expect_text_layout_clean(scene);
}

// Issue 18: the maze figure draws any map from its Maze. Each map's walls,
// wall-adjacent cells and regions cover exactly their cells, each door is
// tinted and framed in its palette colour (one colour per palette entry,
// yellow and a fallback included), a wall name per wall, and the maze keeps
// its aspect.
TEST(RenderFigures, MazeFigureDrawsEveryMapFromItsMaze) {
  std::vector<maze::Maze> mazes;
  for (const std::string& name : test::kBundledMaps) mazes.push_back(test::bundled_map(name));
  mazes.push_back(test::map_with_a_purple_door());
  for (const maze::Maze& m : mazes) {
    SCOPED_TRACE(m.name() + " " + std::to_string(m.palette().size()));
    MazeFigureData data;
    data.maze = &m;
    data.show_regions = true;
    data.start = Point{m.start().x_min + 0.5f, m.start().y_min + 0.5f};
    data.goal = Point{m.goal().x_max - 0.5f, m.goal().y_max - 0.5f};
    const Scene scene = laid_out(maze_figure, data);
    const auto rects = all_of_kind<FilledRect>(scene);
    // The maze's box: the first floor rectangle, as wide against high as the maze.
    const FilledRect* box = nullptr;
    for (const FilledRect* r : rects) {
      if (!box && r->color == palette::kFloor) box = r;
    }
    ASSERT_NE(box, nullptr);
    const float cell = box->rect.width / static_cast<float>(m.width());
    EXPECT_GT(cell, 10.0f);
    EXPECT_NEAR(box->rect.height, cell * static_cast<float>(m.height()), 1.0f) << "square cells";
    // Area in cells of the rectangles of one colour.
    auto cells_in = [&](Rgba color) {
      double area = 0;
      for (const FilledRect* r : rects) area += r->color == color ? r->rect.width * r->rect.height : 0;
      return area / (cell * cell);
    };
    int walls = 0, adjacent = 0, start = 0, goal = 0;
    std::vector<int> door_cells(m.palette().size(), 0), doors(m.palette().size(), 0);
    for (int j = 0; j < m.height(); ++j) {
      for (int i = 0; i < m.width(); ++i) {
        const int door = m.door_color_at(i, j);
        const bool free = !m.is_wall_cell(i, j) && door < 0 && !m.is_wall_adjacent_cell(i, j);
        walls += m.is_wall_cell(i, j);
        adjacent += door < 0 && m.is_wall_adjacent_cell(i, j);
        start += free && m.start().contains(i + 0.5f, j + 0.5f);
        goal += free && m.goal().contains(i + 0.5f, j + 0.5f);
        if (door >= 0) ++door_cells[static_cast<size_t>(door)];
      }
    }
    for (const maze::Wall& wall : m.walls()) {
      for (const maze::Door& door : wall.doors) ++doors[static_cast<size_t>(door.color)];
    }
    // Cells are square up to the box's rounding to whole pixels.
    constexpr double kCellAreaTolerance = 0.01;  // relative
    EXPECT_NEAR(cells_in(palette::kWall), walls, kCellAreaTolerance * walls);
    EXPECT_NEAR(cells_in(palette::kWallAdjacent), adjacent, kCellAreaTolerance * adjacent);
    EXPECT_NEAR(cells_in(palette::kStartRegion), start, kCellAreaTolerance * start);
    EXPECT_NEAR(cells_in(palette::kGoalRegion), goal, kCellAreaTolerance * goal);
    EXPECT_GT(start, 0);
    EXPECT_GT(goal, 0);
    std::vector<Rgba> colors;
    for (size_t c = 0; c < m.palette().size(); ++c) {
      const Rgba color = maze_door_color(m, static_cast<int>(c));
      for (const Rgba& other : colors) EXPECT_NE(color, other) << m.palette()[c] << ": two colours alike";
      colors.push_back(color);
      const int frames = static_cast<int>(std::count_if(rects.begin(), rects.end(), [&](const FilledRect* r) {
        return r->color == color && r->rect.height < cell / 2 && box->rect.contains(r->rect, 0.5f);
      }));
      EXPECT_EQ(frames, 2 * doors[c]) << m.palette()[c] << ": a band above and below each door";
      EXPECT_NEAR(cells_in(mix(color, palette::kWhite, 0.45f)), door_cells[c], kCellAreaTolerance * door_cells[c])
          << m.palette()[c];
      EXPECT_EQ(has_text(scene, m.palette()[c] + " door"), m.palette()[c] == "purple")
          << "the legend names a fallback colour only";
    }
    if (m.name() == "four-doors" && m.palette().back() == "yellow") {
      EXPECT_EQ(colors.back(), palette::kYellowDoor);
    }
    for (size_t w = 0; w <= m.walls().size(); ++w) {
      EXPECT_EQ(has_text(scene, "wall " + maze::Maze::wall_name(static_cast<int>(w))), w < m.walls().size());
    }
  }
}

// The default maze is the bundled ColorDoor: naming it gives the same scene.
TEST(RenderFigures, MazeFigureDefaultsToTheBundledColorDoor) {
  FigureOptions options;
  options.style.font = shared_font();
  MazeFigureData data = demo_maze_data();
  const Scene by_default = maze_figure(data, options);
  data.maze = &maze::bundled_colordoor();
  const Scene named = maze_figure(data, options);
  ASSERT_EQ(by_default.primitives().size(), named.primitives().size());
  for (size_t i = 0; i < named.primitives().size(); ++i) {
    ASSERT_EQ(describe(by_default.primitives()[i]), describe(named.primitives()[i])) << "primitive " << i;
  }
}

// A wide maze in a tall panel and a tall one in a wide panel: not stretched, inside the panel.
TEST(RenderFigures, MazeFigureKeepsTheMazesAspectInAnyPanel) {
  for (const std::string& name : {std::string("three-walls"), std::string("four-doors")}) {
    const maze::Maze m = test::bundled_map(name);
    for (const auto& [width, height] : {std::pair{480, 900}, {1400, 420}, {kMazeFigureWidth, kMazeFigureHeight}}) {
      SCOPED_TRACE(fmt::format("{} {}x{}", name, width, height));
      MazeFigureData data;
      data.maze = &m;
      FigureOptions options;
      options.style.font = shared_font();
      options.width = width, options.height = height;
      const Scene scene = maze_figure(data, options);
      test::expect_text_layout_clean(scene);
      const FilledRect* box = all_of_kind<FilledRect>(scene).front();
      ASSERT_EQ(box->color, palette::kFloor);
      EXPECT_NEAR(box->rect.width / box->rect.height, static_cast<float>(m.width()) / m.height(),
                  1.0f / box->rect.height);
      EXPECT_TRUE(scene.bounds().contains(box->rect, 0));
    }
  }
}

TEST(RenderFigures, LinePlotLayout) {
  const LinePlotData data = demo_line_plot_data();
  const Scene scene = laid_out(line_plot_figure, data);
  for (const char* label : {"0.00", "0.05", "0.25", "0", "50", "CEM iteration", "safe mass", "α·p_{min} = 0.06"}) {
    EXPECT_TRUE(has_text(scene, label)) << label;
  }
  EXPECT_TRUE(has_text(scene, data.series[0].name));
  // The bound is a dashed horizontal line at 0.06, between the 0.05 and 0.10 tick labels.
  const Polyline* bound = nullptr;
  for (const Polyline* l : all_of_kind<Polyline>(scene)) {
    if (!l->dash.empty() && l->points.size() == 2 && l->points[0].y == l->points[1].y) bound = l;
  }
  ASSERT_NE(bound, nullptr);
  float y005 = 0, y010 = 0;
  for (const auto& [text, box] : scene.texts()) {
    if (text->text == "0.05") y005 = text->position.y;
    if (text->text == "0.10") y010 = text->position.y;
  }
  EXPECT_LT(bound->points[0].y, y005);
  EXPECT_GT(bound->points[0].y, y010);
  EXPECT_NEAR(bound->points[0].y, y005 + (y010 - y005) * 0.2f, 1.0f);
  // The band is drawn as triangles under the lines.
  EXPECT_EQ(all_of_kind<Triangles>(scene).size(), 1u);
}

TEST(RenderFigures, ConfusionMatrixCountsAndLabels) {
  const Scene scene = laid_out(confusion_matrix_figure, demo_confusion_data());
  EXPECT_EQ(count_text(scene, "3"), 7);
  EXPECT_EQ(count_text(scene, "2"), 2);
  EXPECT_EQ(count_text(scene, "1"), 2);
  EXPECT_EQ(count_text(scene, "G-B"), 2) << "as a row and as a column label";
  EXPECT_TRUE(has_text(scene, "instructed route"));
  EXPECT_TRUE(has_text(scene, "route taken"));
  std::vector<const FilledRect*> cells;
  for (const FilledRect* r : all_of_kind<FilledRect>(scene)) {
    if (r->rect.width > 30 && r->rect.width == r->rect.height) cells.push_back(r);
  }
  EXPECT_EQ(cells.size(), 81u);
  // Larger counts are darker: the cell behind every "3" (the diagonal) is
  // darker than the cell behind every "1" (a colour ramp drawn backwards, or
  // one colour for all, fails).
  auto luminance_behind = [&](const Text& t) {
    for (const FilledRect* r : cells) {
      if (t.position.x >= r->rect.left() && t.position.x <= r->rect.right() && t.position.y >= r->rect.top() &&
          t.position.y <= r->rect.top() + r->rect.height) {
        return 0.299 * r->color.r + 0.587 * r->color.g + 0.114 * r->color.b;
      }
    }
    ADD_FAILURE() << "no cell behind the count at " << t.position.x << ", " << t.position.y;
    return -1.0;
  };
  double darkest_one = 1e9, lightest_three = -1;
  for (const Text* t : all_of_kind<Text>(scene)) {
    if (t->text == "1") darkest_one = std::min(darkest_one, luminance_behind(*t));
    if (t->text == "3") lightest_three = std::max(lightest_three, luminance_behind(*t));
  }
  EXPECT_LT(lightest_three, darkest_one);
}

TEST(RenderFigures, BarChartBarsErrorsAndHatching) {
  const BarChartData data = demo_bar_chart_data();
  const Scene scene = laid_out(bar_chart_figure, data);
  int bars = 0;
  for (const FilledRect* r : all_of_kind<FilledRect>(scene)) {
    bars += r->color == palette::kBlueDoor || r->color == Rgba::hex(0xF28E2B);
  }
  EXPECT_EQ(bars, 12 + 2) << "twelve bars and two legend patches";
  for (const std::string& c : data.categories) EXPECT_TRUE(has_text(scene, c)) << c;
  EXPECT_TRUE(has_text(scene, "100"));
  EXPECT_TRUE(has_text(scene, "chance 11%"));
  EXPECT_TRUE(has_text(scene, "success rate"));
  int hatch_lines = 0;
  for (const Polyline* l : all_of_kind<Polyline>(scene)) hatch_lines += l->color == palette::kWhite.with_alpha(0.85f);
  EXPECT_GT(hatch_lines, 10);
}

// No text covers a marker (a legend's swatches aside).
void expect_labels_clear_of_markers(const Scene& scene) {
  std::vector<const Marker*> markers;
  Rect legend;
  for (const Primitive& p : scene.primitives()) {
    if (const auto* r = std::get_if<FilledRect>(&p); r && r->color == palette::kWhite.with_alpha(0.88f)) legend = r->rect;
    if (const auto* m = std::get_if<Marker>(&p); m && !legend.contains(m->center)) markers.push_back(m);
  }
  for (const auto& [text, box] : scene.texts()) {
    for (const Marker* m : markers) {
      const float r = marker_radius(m->shape, m->size);
      EXPECT_FALSE(box.inset(1).overlaps({m->center.x - r, m->center.y - r, 2 * r, 2 * r}))
          << "'" << text->text << "' covers a marker";
    }
  }
}

TEST(RenderFigures, ScatterLabelsStayClear) {
  const ScatterData data = demo_scatter_data();
  const Scene scene = laid_out(scatter_figure, data);
  for (const ScatterPoint& p : data.points) EXPECT_TRUE(has_text(scene, p.label)) << p.label;
  EXPECT_TRUE(has_text(scene, "ideal region"));
  expect_labels_clear_of_markers(scene);
}

TEST(RenderFigures, HeatmapValuesHighlightAndColorbar) {
  const Scene scene = laid_out(heatmap_figure, demo_heatmap_data());
  EXPECT_TRUE(has_text(scene, "100.0%"));
  EXPECT_EQ(count_text(scene, "11.1%"), 4);
  EXPECT_TRUE(has_text(scene, "language weight λ_{ℓ}"));
  int dashed_boxes = 0;
  for (const Polyline* l : all_of_kind<Polyline>(scene)) dashed_boxes += l->closed && !l->dash.empty();
  EXPECT_EQ(dashed_boxes, 1);
  EXPECT_TRUE(has_text(scene, "route accuracy")) << "colour-bar label";
}

TEST(RenderFigures, EveryDemoFigureIsCleanAndDeterministic) {
  FigureStyle style;
  style.font = shared_font();
  const auto first = demo_figures(style);
  const auto second = demo_figures(style);
  ASSERT_EQ(first.size(), 6u);
  for (size_t k = 0; k < first.size(); ++k) {
    SCOPED_TRACE(first[k].name);
    test::expect_text_layout_clean(first[k].scene);
    ASSERT_EQ(first[k].scene.primitives().size(), second[k].scene.primitives().size());
    for (size_t i = 0; i < first[k].scene.primitives().size(); ++i) {
      ASSERT_EQ(describe(first[k].scene.primitives()[i]), describe(second[k].scene.primitives()[i])) << "primitive " << i;
    }
  }
}

// ---------------------------------------------------------------------------
// Text layout of every figure: no two texts overlap, none leaves the image,
// with the demo data and with data made to crowd them (long titles and names,
// points on one spot and at the plot's corners, many categories).

// The check itself finds what it should: overlapping labels (the paper's
// Figure 6 drew "slgp_lang (paper)" over "slgp_lang"), text leaving the
// image; and it passes boxes that only touch, and turned labels whose
// axis-aligned bounds overlap while the labels do not.
TEST(RenderTextLayout, TheCheckFindsOverlapsAndTextOutsideTheImage) {
  Scene scene(400, 200, palette::kWhite, shared_font());
  scene.add_text("slgp_lang", {100, 100}, 12, palette::kInk);
  scene.add_text("slgp_lang (paper)", {104, 103}, 12, palette::kInk);
  scene.add_text("cut off", {-6, 150}, 12, palette::kInk);
  const test::TextLayoutProblems problems = test::text_layout_problems(scene);
  ASSERT_EQ(problems.overlapping.size(), 1u) << problems.describe();
  EXPECT_EQ(problems.boxes[problems.overlapping[0].first].text->text, "slgp_lang");
  EXPECT_EQ(problems.boxes[problems.overlapping[0].second].text->text, "slgp_lang (paper)");
  ASSERT_EQ(problems.outside.size(), 1u);
  EXPECT_EQ(problems.boxes[problems.outside[0]].text->text, "cut off");

  Scene clean(400, 200, palette::kWhite, shared_font());
  const Rect left = clean.add_text("left", {20, 40}, 12, palette::kInk);
  clean.add_text("right", {left.right(), 40}, 12, palette::kInk);  // touching
  // Two labels turned 30 degrees, 30 px apart: their bounds overlap, they do not.
  const Rect a = clean.add_text("a long category name", {200, 80}, 12, palette::kInk, HAlign::kRight,
                                VAlign::kMiddle, 30);
  const Rect b = clean.add_text("a long category name", {230, 80}, 12, palette::kInk, HAlign::kRight,
                                VAlign::kMiddle, 30);
  ASSERT_TRUE(a.overlaps(b));
  EXPECT_TRUE(test::text_layout_problems(clean).clean()) << test::text_layout_problems(clean).describe();
}

// `start` and `words` more words: long_name("name", 3) is "name very long and on very long".
std::string long_name(const std::string& start, int words) {
  std::string name = start;
  for (int k = 0; k < words; ++k) name += k % 2 ? " and on" : " very long";
  return name;
}

// Composers draw into any panel size: the default, small, wide and tall.
const std::pair<int, int> kPanelSizes[] = {{0, 0}, {420, 320}, {1400, 420}, {480, 900}};

// A figure drawn at each panel size, its text checked.
template <typename Figure, typename Data>
void expect_clean_at_every_size(Figure figure, const Data& data) {
  for (const auto& [width, height] : kPanelSizes) {
    SCOPED_TRACE(fmt::format("{}x{}", width, height));
    FigureOptions options;
    options.style.font = shared_font();
    options.width = width, options.height = height;
    test::expect_text_layout_clean(figure(data, options));
  }
}

TEST(RenderTextLayout, MazeFiguresOfEveryMap) {
  std::vector<maze::Maze> mazes;
  for (const std::string& name : test::kBundledMaps) mazes.push_back(test::bundled_map(name));
  mazes.push_back(test::map_with_a_purple_door());
  for (const maze::Maze& m : mazes) {
    SCOPED_TRACE(m.name());
    MazeFigureData data = demo_maze_data();
    data.maze = &m;
    data.show_regions = true;
    data.title = "route 26 (red then green then blue), seed-3: \"go through the red door, then the green one\"";
    // Start and goal in opposite corners of the maze.
    data.start = Point{0.5f, 0.5f};
    data.goal = Point{static_cast<float>(m.width()) - 0.5f, static_cast<float>(m.height()) - 0.5f};
    data.agent = data.goal;
    expect_clean_at_every_size(maze_figure, data);
  }
}

TEST(RenderTextLayout, ConfusionMatricesWithManyRoutesAndLongLabels) {
  std::vector<ConfusionMatrixData> cases = {demo_confusion_data()};
  // Figure 4 on three-walls: 27 routes and "none", hundreds of episodes in a cell.
  const maze::Maze three = test::bundled_map("three-walls");
  ConfusionMatrixData many;
  many.title = "SLGP_lang — route accuracy 97%";
  for (int r = 0; r < three.route_count(); ++r) many.row_labels.push_back(three.route_short_label(r));
  many.column_labels = many.row_labels;
  many.column_labels.push_back("none");
  many.counts.assign(many.row_labels.size(), std::vector<int>(many.column_labels.size(), 0));
  for (size_t r = 0; r < many.counts.size(); ++r) many.counts[r][r] = 480, many.counts[r][(r + 1) % 28] = 7;
  cases.push_back(many);
  ConfusionMatrixData names = demo_confusion_data();
  names.title = long_name("Route confusion of a method with a", 12);
  for (int r = 0; r < 9; ++r) names.row_labels[r] = names.column_labels[r] = three.route_colors_text(r, " then ");
  names.row_title = long_name("instructed route", 6);
  names.column_title = long_name("route taken", 10);
  cases.push_back(names);
  for (size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE(k);
    expect_clean_at_every_size(confusion_matrix_figure, cases[k]);
  }
}

TEST(RenderTextLayout, HeatmapsWithManyCellsAndLongLabels) {
  std::vector<HeatmapData> cases = {demo_heatmap_data()};
  // Figure 7's layout: whole percentages, a cell without data.
  HeatmapData ablation;
  ablation.title = "violation rate (wall contact)";
  ablation.row_title = "c_w", ablation.column_title = "λ_ℓ";
  ablation.row_labels = {"0", "1", "3"}, ablation.column_labels = {"0", "0.5", "5"};
  ablation.values = {{100, 66.7, std::nan("")}, {0, 33.3, 11.1}, {5, 100, 0}};
  ablation.value_range = Range{0, 100};
  ablation.decimals = 0, ablation.value_suffix = "%";
  ablation.highlighted = {{1, 2}};
  cases.push_back(ablation);
  HeatmapData wide = demo_heatmap_data();
  wide.title = long_name("Route accuracy over a", 14);
  wide.colorbar_label = long_name("route accuracy of the", 8);
  wide.row_title = long_name("constraint weight", 6);
  wide.column_title = long_name("language weight", 12);
  wide.values.assign(4, std::vector<double>(14, 100.0));
  wide.row_labels = {"0.001", "0.3", "1.0", "30000.0"};
  wide.column_labels.clear();
  for (int c = 0; c < 14; ++c) wide.column_labels.push_back(fmt::format("λ = {}.125", c));
  cases.push_back(wide);
  for (size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE(k);
    expect_clean_at_every_size(heatmap_figure, cases[k]);
  }
}

TEST(RenderTextLayout, LinePlotsWithLongNamesAndCrowdedReferenceLines) {
  std::vector<LinePlotData> cases = {demo_line_plot_data()};
  // Figure 3's layout: three series with bands and two bounds close together.
  LinePlotData bounds = demo_line_plot_data();
  bounds.title = "Figure 3: safe mass per CEM iteration";
  bounds.y_label = "safe mass (fraction of samples with min c ≥ τ)";
  bounds.series.push_back(bounds.series[0]);
  bounds.series.back().name = "α = 0.2, exact mixture";
  bounds.series.back().color = palette::kBlueDoor;
  bounds.series[0].name = "α = 0.2, moment-matched Gaussian (SPEC)";
  bounds.reference_lines.push_back({.value = 0.064, .label = "α·p_min = 0.064 (ours)"});
  bounds.reference_lines.push_back({.value = 0.058, .label = "a third bound = 0.058"});
  cases.push_back(bounds);
  // Long series names, the bound on the top edge, a vertical bound, lines through the corners.
  LinePlotData names = demo_line_plot_data();
  names.title = long_name("Safe mass of a", 16);
  for (LineSeries& s : names.series) s.name = long_name(s.name, 10);
  names.reference_lines = {{.value = 0.25, .label = "top bound = 0.25"},
                           {.value = 0, .label = "bottom bound = 0"},
                           {.value = 25, .horizontal = false, .label = "iteration 25"}};
  names.series.push_back({.name = "corner to corner", .x = {0, 50}, .y = {0, 0.25}});
  names.series.push_back({.name = "the other diagonal", .x = {0, 50}, .y = {0.25, 0}, .markers = true});
  cases.push_back(names);
  for (size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE(k);
    expect_clean_at_every_size(line_plot_figure, cases[k]);
  }
}

TEST(RenderTextLayout, BarChartsWithValueLabelsLegendsAndManyCategories) {
  std::vector<BarChartData> cases = {demo_bar_chart_data()};
  // Figure 2's layout: two categories, three series, decimals and a unit over every bar.
  BarChartData fsr;
  fsr.title = "Figure 2: selection bias in safety calibration";
  fsr.y_label = "false-safe rate P[unsafe | accepted] (%)";
  fsr.categories = {"random policy", "planner (held out)"};
  fsr.series = {{.name = "ours, τ = 0.407", .values = {12.34, 31.5}, .errors = {1.25, 4.5}},
                {.name = "ours, calibrated τ*", .values = {4.86, 4.99}, .errors = {0.51, 0.62}},
                {.name = "paper, τ = 0.407", .values = {8.49, 30.17}}};
  fsr.reference_lines.push_back({.value = 5, .label = "target 5%"});
  fsr.value_decimals = 2, fsr.value_suffix = "%";
  cases.push_back(fsr);
  // Every bar at the top of a fixed range, equal neighbours, a legend with nowhere free.
  BarChartData full = fsr;
  full.y_range = Range{0, 100};
  for (BarSeries& s : full.series) s.values = {100, 100}, s.errors.clear();
  full.reference_lines = {{.value = 100, .label = "perfect 100%"}};
  cases.push_back(full);
  // Many categories with long names (Figure 5 has ten methods), bars at every height.
  BarChartData many;
  many.title = long_name("Results of", 14);
  many.y_label = "%";
  for (int c = 0; c < 16; ++c) many.categories.push_back(c % 3 ? fmt::format("method_{}", c) : long_name("method", 2));
  many.series = {{.name = "ours"}, {.name = "paper"}};
  for (int c = 0; c < 16; ++c) {
    many.series[0].values.push_back(c * 6.5), many.series[0].errors.push_back(3);
    many.series[1].values.push_back(100 - c * 6.25);
  }
  many.series[0].hatched = {3};
  many.reference_lines.push_back({.value = 100.0 / 9, .label = "chance 11%"});
  cases.push_back(many);
  BarChartData names = demo_bar_chart_data();
  for (BarSeries& s : names.series) s.name = long_name(s.name, 12);
  names.legend = LegendPosition::kBest;
  cases.push_back(names);
  for (size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE(k);
    expect_clean_at_every_size(bar_chart_figure, cases[k]);
  }
}

// Figure 6's points: each method ours and the paper's, SLGP_lang's two on one spot.
ScatterData tradeoff_data() {
  ScatterData d;
  d.title = "Figure 6: safety–performance trade-off";
  d.x_label = "wall contact (%)";
  d.y_label = "success rate (%)";
  d.regions.push_back({.x = {0, 20}, .y = {90, 105}, .label = "ideal region"});
  const std::vector<std::tuple<std::string, double, double, double, double>> methods = {
      {"random", 62, 4, 48.5, 2},      {"cem", 26.2, 80, 27, 78},       {"rce", 19.8, 90, 20, 88},
      {"cem_safety", 21.5, 90, 22, 90}, {"slgp_paper", 15.8, 100, 15.8, 100}, {"slgp", 15.2, 100, 15.8, 100},
      {"mpc_oracle", 4.6, 30, 5, 30},  {"slgp_lang", 15.8, 100, 15.8, 100}, {"slgp_lang_paper", 16, 99, 15.8, 100}};
  int index = 0;
  for (const auto& [name, wall, success, paper_wall, paper_success] : methods) {
    d.points.push_back({.x = wall, .y = success, .label = name, .color = series_color(index),
                        .shape = name == "slgp_lang" ? MarkerShape::kStar : MarkerShape::kCircle,
                        .size = name == "slgp_lang" ? 18.0f : 12.0f});
    d.points.push_back({.x = paper_wall, .y = paper_success, .label = name + " (paper)",
                        .color = series_color(index).with_alpha(0.5f), .shape = MarkerShape::kCross, .size = 10});
    ++index;
  }
  d.x_range = Range{0, 100};
  d.y_range = Range{0, 105};
  return d;
}

TEST(RenderTextLayout, ScatterLabelsOnOneSpotAtCornersAndInCrowds) {
  std::vector<ScatterData> cases = {demo_scatter_data(), tradeoff_data()};
  // Points on the plot's corners and edges.
  ScatterData corners;
  corners.title = "corners";
  corners.x_range = Range{0, 10}, corners.y_range = Range{0, 10};
  for (double x : {0.0, 5.0, 10.0}) {
    for (double y : {0.0, 5.0, 10.0}) corners.points.push_back({.x = x, .y = y, .label = fmt::format("({:g}, {:g})", x, y)});
  }
  cases.push_back(corners);
  // A crowd: twelve points within a few pixels, labels long.
  ScatterData crowd;
  crowd.title = long_name("A crowd of", 14);
  crowd.x_range = Range{0, 100}, crowd.y_range = Range{0, 100};
  for (int k = 0; k < 12; ++k) {
    crowd.points.push_back({.x = 50 + 0.3 * (k % 4), .y = 50 + 0.4 * (k / 4), .label = long_name(fmt::format("point {}", k), k % 3)});
  }
  crowd.points.push_back({.x = 0, .y = 100, .label = long_name("top-left corner", 6)});
  crowd.points.push_back({.x = 100, .y = 0, .label = long_name("bottom-right corner", 6)});
  cases.push_back(crowd);
  for (size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE(k);
    expect_clean_at_every_size(scatter_figure, cases[k]);
    const Scene scene = laid_out(scatter_figure, cases[k]);
    expect_labels_clear_of_markers(scene);
    // Every point keeps its label: beside it, in a column, or in the legend (cut to fit there).
    for (const ScatterPoint& p : cases[k].points) {
      const auto drawn = [&](const auto& text_and_box) {
        const std::string& t = text_and_box.first->text;
        const size_t cut = t.size() >= std::string("…").size() ? t.rfind("…") : std::string::npos;
        return t == p.label || (cut != std::string::npos && cut + std::string("…").size() == t.size() &&
                                p.label.rfind(t.substr(0, cut), 0) == 0);
      };
      const auto texts = scene.texts();
      EXPECT_TRUE(std::any_of(texts.begin(), texts.end(), drawn)) << p.label;
    }
  }
}

TEST(RenderFigures, StressFigureHasTheBenchmarkCounts) {
  const Scene scene = stress_figure(shared_font(), 10000, 200);
  size_t segments = 0;
  for (const Polyline* l : all_of_kind<Polyline>(scene)) segments += l->points.size() - 1;
  EXPECT_EQ(segments, 10000u);
  EXPECT_EQ(all_of_kind<Text>(scene).size(), 200u);
}

// ---------------------------------------------------------------------------
// Assets and PNG files

TEST(RenderAssets, FindsTheBundledFontAndHonoursTheOverride) {
  EXPECT_TRUE(std::filesystem::exists(find_asset("fonts/DejaVuSans.ttf")));
  EXPECT_TRUE(std::filesystem::exists(find_asset("fonts/DejaVu-LICENSE.txt")));
  test::TempDir dir;
  std::filesystem::create_directories(dir.path() / "fonts");
  std::ofstream(dir.file("fonts/only_here.ttf")) << "x";
  ::setenv("SLGP_ASSETS", dir.path().c_str(), 1);
  EXPECT_EQ(find_asset("fonts/only_here.ttf"), dir.path() / "fonts" / "only_here.ttf");
  EXPECT_EQ(asset_search_path().front(), dir.path().lexically_normal());
  try {
    find_asset("fonts/nowhere.ttf");
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("SLGP_ASSETS"), std::string::npos) << e.what();
  }
  ::unsetenv("SLGP_ASSETS");
}

TEST(RenderImage, PngRoundTripIsExact) {
  test::TempDir dir;
  Image opaque(7, 5, Rgba::hex(0x336699));
  opaque.set(3, 2, Rgba{255, 0, 10, 255});
  write_png(opaque, dir.file("opaque.png"));
  const Image back = read_png(dir.file("opaque.png"));
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.rgba, opaque.rgba);
  Image translucent(4, 4, Rgba{10, 20, 30, 0});
  translucent.set(1, 1, Rgba{200, 100, 50, 128});
  write_png(translucent, dir.file("translucent.png"));
  EXPECT_EQ(read_png(dir.file("translucent.png")).rgba, translucent.rgba);
  const ImageDifference same = compare_images(opaque, back, 0);
  EXPECT_TRUE(same.same_size);
  EXPECT_EQ(same.max_channel_difference, 0);
  EXPECT_FALSE(compare_images(opaque, translucent, 0).same_size);
}

TEST(RenderImage, UnwritablePathsSayWhatIsWrong) {
  test::TempDir dir;
  std::ofstream(dir.file("a_file")) << "x";
  const std::string path = dir.file("a_file") + "/figure.png";  // the parent is a file
  try {
    write_png(Image(2, 2, palette::kWhite), path);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_png(dir.file("missing.png")), Error);
  EXPECT_THROW(read_png(dir.file("a_file")), Error);
}

TEST(RenderImage, WritesAreAtomic) {
  test::TempDir dir;
  write_png(Image(3, 3, palette::kWhite), dir.file("f.png"));
  write_png(Image(5, 4, palette::kBlack), dir.file("f.png"));
  EXPECT_EQ(read_png(dir.file("f.png")).width, 5);
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().filename(), "f.png") << "no temporary file left behind";
  }
}

}  // namespace
}  // namespace slgp
