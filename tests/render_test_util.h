// Helpers shared by the renderer tests: the bundled font loaded once, a check
// that a scene's text is laid out cleanly, named tolerances, a GL fixture
// that skips (with the reason) only when no EGL display can be opened, and
// the maps the maze drawings (figure and explorer) are tested on.
#pragma once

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
#include "slgp/render/scene.h"

namespace slgp::test {

// Layout: text boxes may touch but not overlap by more than this (pixels).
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

// Every text inside the figure, and no two texts overlapping.
inline void expect_text_layout_clean(const render::Scene& scene) {
  const auto texts = scene.texts();
  const render::Rect bounds = scene.bounds();
  for (const auto& [text, box] : texts) {
    EXPECT_TRUE(bounds.contains(box, kTextOverlapSlack))
        << "'" << text->text << "' leaves the figure: box " << box.x << "," << box.y << " " << box.width << "x"
        << box.height;
  }
  for (size_t a = 0; a < texts.size(); ++a) {
    for (size_t b = a + 1; b < texts.size(); ++b) {
      const render::Rect ra = texts[a].second.inset(kTextOverlapSlack), rb = texts[b].second.inset(kTextOverlapSlack);
      EXPECT_FALSE(ra.overlaps(rb)) << "'" << texts[a].first->text << "' overlaps '" << texts[b].first->text << "'";
    }
  }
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
