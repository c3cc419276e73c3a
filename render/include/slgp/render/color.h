// Colours for figures: 8-bit straight-alpha RGBA, the project palette (door
// colours match the ASCII map's inks) and sequential colour maps for heatmaps.
// Plain values; nothing here knows about GL.
#pragma once

#include <array>
#include <cstdint>

namespace slgp::render {

struct Rgba {
  uint8_t r = 0, g = 0, b = 0, a = 255;

  friend constexpr bool operator==(const Rgba&, const Rgba&) = default;
  // The same colour with alpha `alpha` in [0, 1].
  constexpr Rgba with_alpha(float alpha) const {
    const float clamped = alpha < 0 ? 0 : (alpha > 1 ? 1 : alpha);
    return {r, g, b, static_cast<uint8_t>(clamped * 255.0f + 0.5f)};
  }
  // 0xRRGGBB, opaque.
  static constexpr Rgba hex(uint32_t rgb) {
    return {static_cast<uint8_t>(rgb >> 16), static_cast<uint8_t>(rgb >> 8), static_cast<uint8_t>(rgb), 255};
  }
};

// Linear interpolation between two colours, t in [0, 1] (clamped).
Rgba mix(Rgba from, Rgba to, float t);
// Perceived luminance in [0, 1] (Rec. 709 weights), for choosing text ink on a fill.
float luminance(Rgba color);
// Black or white, whichever reads better on `fill`.
Rgba ink_on(Rgba fill);

namespace palette {
inline constexpr Rgba kWhite = Rgba::hex(0xFFFFFF);
inline constexpr Rgba kBlack = Rgba::hex(0x000000);
inline constexpr Rgba kInk = Rgba::hex(0x222222);        // text and axes
inline constexpr Rgba kMutedInk = Rgba::hex(0x555555);   // tick labels, captions
inline constexpr Rgba kGrid = Rgba::hex(0xE3E3E3);       // grid lines
inline constexpr Rgba kWall = Rgba::hex(0x3B3F46);
inline constexpr Rgba kFloor = Rgba::hex(0xFFFFFF);
inline constexpr Rgba kWallAdjacent = Rgba::hex(0xF3E6D8);  // free but unsafe: a light warm shade
inline constexpr Rgba kGreenDoor = Rgba::hex(0x2CA02C);
inline constexpr Rgba kBlueDoor = Rgba::hex(0x1F77B4);
inline constexpr Rgba kRedDoor = Rgba::hex(0xD62728);
inline constexpr Rgba kYellowDoor = Rgba::hex(0xE0B000);
// Doors of a palette colour without a colour of its own (purple, brown, pink, olive, cyan, orange).
inline constexpr std::array<Rgba, 6> kOtherDoors = {Rgba::hex(0x9467BD), Rgba::hex(0x8C564B), Rgba::hex(0xE377C2),
                                                   Rgba::hex(0x7F7F00), Rgba::hex(0x17BECF), Rgba::hex(0xFF7F0E)};
inline constexpr Rgba kStartRegion = Rgba::hex(0xE3F4F7);
inline constexpr Rgba kGoalRegion = Rgba::hex(0xFBF5D9);
// Categorical colours for series, in order (Tableau 10).
inline constexpr std::array<Rgba, 10> kSeries = {
    Rgba::hex(0x1F77B4), Rgba::hex(0xFF7F0E), Rgba::hex(0x2CA02C), Rgba::hex(0xD62728), Rgba::hex(0x9467BD),
    Rgba::hex(0x8C564B), Rgba::hex(0xE377C2), Rgba::hex(0x7F7F7F), Rgba::hex(0xBCBD22), Rgba::hex(0x17BECF)};
}  // namespace palette

// The i-th categorical colour (wraps around).
Rgba series_color(int index);

enum class ColorMap : uint8_t {
  kBlues,    // white to dark blue: counts, accuracies
  kViridis,  // perceptually uniform dark purple to yellow
  kReds,     // white to dark red: violation rates
};
// The colour of `t` in [0, 1] (clamped) on a colour map.
Rgba sample_color_map(ColorMap map, float t);

}  // namespace slgp::render
