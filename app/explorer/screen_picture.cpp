// The composed screen as a scene (see screen_picture.h).
#include "explorer/screen_picture.h"

#include <cmath>

#include "slgp/engine/text.h"
#include "slgp/render/assets.h"
#include "slgp/render/font.h"

namespace slgp::explorer {
namespace {

using render::Rgba;

constexpr Rgba kBackground = Rgba::hex(0x1E1E24);
constexpr Rgba kForeground = Rgba::hex(0xD8D8D8);

// The TUI's colours (tui.cpp style_of), as a terminal's palette draws them.
Rgba color_of(Ink ink) {
  switch (ink) {
    case Ink::kBorder: case Ink::kCommand: case Ink::kStartRegion: case Ink::kBar: return Rgba::hex(0x4FB3C8);
    case Ink::kTitle: case Ink::kWallAdjacent: case Ink::kElite: return Rgba::hex(0xD7B65B);
    case Ink::kYellow: case Ink::kAgent: case Ink::kEliteMean: return Rgba::hex(0xF2D649);
    case Ink::kDim: return Rgba::hex(0x8A8A90);
    case Ink::kWall: return Rgba::hex(0xF4F4F4);
    case Ink::kGreen: case Ink::kPath: case Ink::kGood: case Ink::kCompared3: return Rgba::hex(0x5FD35F);
    case Ink::kBlue: case Ink::kSample: case Ink::kCompared1: return Rgba::hex(0x6C8EF2);
    case Ink::kRed: case Ink::kError: case Ink::kCompared2: return Rgba::hex(0xF25F5F);
    case Ink::kGoalRegion: case Ink::kGoal: case Ink::kCompared4: return Rgba::hex(0xD77FD7);
    case Ink::kPlan: return Rgba::hex(0x5FE0F0);
    default: return kForeground;
  }
}

}  // namespace

render::Scene screen_scene(const CellGrid& grid, float font_size) {
  static const std::shared_ptr<const render::Font> mono =
      render::Font::load(render::find_asset("fonts/DejaVuSansMono.ttf").string());
  const render::FontMetrics metrics = mono->metrics(font_size);
  const float cell_width = std::ceil(mono->measure("M", font_size));
  const float cell_height = std::ceil((metrics.ascent + metrics.descent) * 1.15f);
  constexpr float kMargin = 10;
  render::Scene scene(static_cast<int>(grid.width() * cell_width + 2 * kMargin),
                      static_cast<int>(grid.height() * cell_height + 2 * kMargin), kBackground, mono);
  for (int row = 0; row < grid.height(); ++row) {
    for (int col = 0; col < grid.width(); ++col) {
      const Cell& c = grid.at(col, row);
      if (c.glyph == U' ') continue;
      const render::Point at{kMargin + (col + 0.5f) * cell_width, kMargin + (row + 0.5f) * cell_height};
      if (c.ink == Ink::kAgent) {  // reverse video, as the TUI draws the agent
        scene.add_rect({at.x - cell_width / 2, at.y - cell_height / 2, cell_width, cell_height}, color_of(c.ink));
        scene.add_text(text::encode_utf8(c.glyph), at, font_size, kBackground, render::HAlign::kCenter,
                       render::VAlign::kMiddle);
        continue;
      }
      scene.add_text(text::encode_utf8(c.glyph), at, font_size, color_of(c.ink), render::HAlign::kCenter,
                     render::VAlign::kMiddle);
    }
  }
  return scene;
}

}  // namespace slgp::explorer
