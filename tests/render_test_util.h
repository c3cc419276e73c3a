// Helpers shared by the renderer tests: the bundled font loaded once, a check
// that a scene's text is laid out cleanly, named tolerances, a GL fixture
// that skips (with the reason) only when no EGL display can be opened, and
// the maps the maze drawings (figure and explorer) are tested on.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "slgp/engine/maze.h"
#include "slgp/render/assets.h"
#include "slgp/render/gl_renderer.h"
#include "slgp/render/geometry.h"
#include "slgp/render/scene.h"

namespace slgp::test {

// Layout: text boxes may touch, or overlap or leave the image by at most this (pixels).
inline constexpr float kTextOverlapSlack = 0.5f;
// Exact-pixel tests allow this much per channel for alpha blending rounding.
inline constexpr int kBlendTolerance = 1;
// Golden images: a pixel "differs" when a channel is off by more than
// kGoldenPixelThreshold; at most kGoldenMaxDifferingFraction of the pixels may
// differ, and the mean channel difference must stay under kGoldenMaxMeanDifference.
// Measured on the 800x520 line plot: turning MSAA off differs in 0.38% of the
// pixels, a title one letter shorter in 0.31%, the bound line 1.6 px lower in
// 0.27%, one data point moved in 0.06%; so 0.03% catches a moved label or line
// while leaving room for another rasteriser's edge and texture filtering.
inline constexpr int kGoldenPixelThreshold = 64;
inline constexpr double kGoldenMaxDifferingFraction = 0.0003;
inline constexpr double kGoldenMaxMeanDifference = 0.3;

inline std::shared_ptr<const render::Font> shared_font() {
  static const std::shared_ptr<const render::Font> font = render::Font::load_default();
  return font;
}

// Every text of a scene with its box (the ascent-descent box turned with the
// text, as the scene lays it out with its font), in draw order.
struct TextBox {
  const render::Text* text = nullptr;
  std::array<render::Point, 4> corners{};
};
inline std::vector<TextBox> text_boxes(const render::Scene& scene) {
  std::vector<TextBox> boxes;
  for (const auto& [text, bounds] : scene.texts()) boxes.push_back({text, scene.text_corners(*text)});
  return boxes;
}

// How far two convex quadrilaterals overlap: the smallest overlap of their
// projections over the four edge directions (separating axes); <= 0 when apart.
inline float quad_overlap(const std::array<render::Point, 4>& a, const std::array<render::Point, 4>& b) {
  float depth = INFINITY;
  for (const auto* quad : {&a, &b}) {
    for (size_t k = 0; k < 2; ++k) {
      const render::Point edge = (*quad)[k + 1] - (*quad)[k];
      const float length = std::hypot(edge.x, edge.y);
      if (length == 0) continue;
      const render::Point axis{-edge.y / length, edge.x / length};
      auto project = [&](const std::array<render::Point, 4>& q) {
        std::pair<float, float> range{INFINITY, -INFINITY};
        for (const render::Point& p : q) {
          const float d = p.x * axis.x + p.y * axis.y;
          range = {std::min(range.first, d), std::max(range.second, d)};
        }
        return range;
      };
      const auto [a0, a1] = project(a);
      const auto [b0, b1] = project(b);
      depth = std::min(depth, std::min(a1, b1) - std::max(a0, b0));
    }
  }
  return depth;
}

// What is wrong with a scene's text: pairs of boxes overlapping by more than
// kTextOverlapSlack, and boxes reaching more than that outside the image.
struct TextLayoutProblems {
  std::vector<TextBox> boxes;
  std::vector<std::pair<size_t, size_t>> overlapping;  // indices into boxes
  std::vector<size_t> outside;
  bool clean() const { return overlapping.empty() && outside.empty(); }
  std::string describe() const {
    std::string out;
    for (const auto& [a, b] : overlapping) {
      out += "'" + boxes[a].text->text + "' overlaps '" + boxes[b].text->text + "'\n";
    }
    for (size_t k : outside) {
      const render::Text& t = *boxes[k].text;
      out += "'" + t.text + "' (at " + std::to_string(t.position.x) + ", " + std::to_string(t.position.y) +
             ") leaves the image\n";
    }
    return out;
  }
};
inline TextLayoutProblems text_layout_problems(const render::Scene& scene) {
  TextLayoutProblems problems;
  problems.boxes = text_boxes(scene);
  const render::Rect image = scene.bounds();
  for (size_t a = 0; a < problems.boxes.size(); ++a) {
    const auto& corners = problems.boxes[a].corners;
    if (!std::all_of(corners.begin(), corners.end(), [&](render::Point p) {
          return image.inset(-kTextOverlapSlack).contains(p);
        })) {
      problems.outside.push_back(a);
    }
    for (size_t b = a + 1; b < problems.boxes.size(); ++b) {
      if (quad_overlap(corners, problems.boxes[b].corners) > kTextOverlapSlack) problems.overlapping.push_back({a, b});
    }
  }
  return problems;
}

// Every text inside the figure, and no two texts overlapping.
inline void expect_text_layout_clean(const render::Scene& scene) {
  const TextLayoutProblems problems = text_layout_problems(scene);
  EXPECT_TRUE(problems.clean()) << problems.describe();
}

// The bundled maps (docs/MAPS.md), and one more: four-doors with its yellow
// doors purple, a palette colour without a door colour or ink of its own.
inline const std::vector<std::string> kBundledMaps = {"colordoor", "three-walls", "four-doors"};
inline std::string bundled_map_text(const std::string& name) {
  std::ifstream file(render::find_asset("maps/" + name + ".map"));
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}
inline maze::Maze bundled_map(const std::string& name) {
  return maze::Maze::parse(bundled_map_text(name), name + ".map");
}
inline maze::Maze map_with_a_purple_door() {
  std::string text = bundled_map_text("four-doors");
  const size_t palette = text.find("palette green blue red yellow");
  text.replace(palette, std::string("palette green blue red yellow").size(), "palette green blue red purple");
  for (size_t k = text.find("\ngrid\n"); k < text.size(); ++k) text[k] = text[k] == 'y' ? 'p' : text[k];
  return maze::Maze::parse(text, "four-doors-purple.map");
}

// One renderer for a whole test suite; tests skip when no EGL display opens.
class GlTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (renderer_ || !unavailable_.empty()) return;
    try {
      renderer_ = std::make_unique<render::Renderer>();
    } catch (const render::DisplayUnavailable& e) {
      unavailable_ = e.what();
    }
  }
  static void TearDownTestSuite() {
    renderer_.reset();
    unavailable_.clear();
  }
  void SetUp() override {
    if (!renderer_) GTEST_SKIP() << "GL test skipped: no EGL display could be opened on this machine.\n" << unavailable_;
  }
  static render::Renderer& renderer() { return *renderer_; }

 private:
  static inline std::unique_ptr<render::Renderer> renderer_;
  static inline std::string unavailable_;
};

}  // namespace slgp::test
