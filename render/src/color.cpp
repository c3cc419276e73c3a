#include "slgp/render/color.h"

#include <algorithm>
#include <cmath>

namespace slgp::render {
namespace {

// Nine anchors per map, interpolated linearly (ColorBrewer Blues/Reds, matplotlib viridis).
constexpr std::array<uint32_t, 9> kBluesAnchors = {0xF7FBFF, 0xDEEBF7, 0xC6DBEF, 0x9ECAE1, 0x6BAED6,
                                                   0x4292C6, 0x2171B5, 0x08519C, 0x08306B};
constexpr std::array<uint32_t, 9> kRedsAnchors = {0xFFF5F0, 0xFEE0D2, 0xFCBBA1, 0xFC9272, 0xFB6A4A,
                                                  0xEF3B2C, 0xCB181D, 0xA50F15, 0x67000D};
constexpr std::array<uint32_t, 9> kViridisAnchors = {0x440154, 0x472D7B, 0x3B528B, 0x2C728E, 0x21918C,
                                                     0x28AE80, 0x5EC962, 0xADDC30, 0xFDE725};

}  // namespace

Rgba mix(Rgba from, Rgba to, float t) {
  t = std::clamp(t, 0.0f, 1.0f);
  auto channel = [t](uint8_t a, uint8_t b) {
    return static_cast<uint8_t>(std::lround(static_cast<float>(a) + (static_cast<float>(b) - a) * t));
  };
  return {channel(from.r, to.r), channel(from.g, to.g), channel(from.b, to.b), channel(from.a, to.a)};
}

float luminance(Rgba color) {
  return (0.2126f * color.r + 0.7152f * color.g + 0.0722f * color.b) / 255.0f;
}

Rgba ink_on(Rgba fill) { return luminance(fill) > 0.5f ? palette::kInk : palette::kWhite; }

Rgba series_color(int index) {
  const int n = static_cast<int>(palette::kSeries.size());
  return palette::kSeries[static_cast<size_t>(((index % n) + n) % n)];
}

Rgba sample_color_map(ColorMap map, float t) {
  const auto& anchors = map == ColorMap::kBlues ? kBluesAnchors : map == ColorMap::kReds ? kRedsAnchors : kViridisAnchors;
  if (!(t >= 0)) t = 0;  // also catches NaN
  t = std::min(t, 1.0f);
  const float position = t * static_cast<float>(anchors.size() - 1);
  const size_t low = std::min(static_cast<size_t>(position), anchors.size() - 2);
  return mix(Rgba::hex(anchors[low]), Rgba::hex(anchors[low + 1]), position - static_cast<float>(low));
}

}  // namespace slgp::render
