// The GIF writer's colour work (internal to slgp_render): choosing one palette of at most 256
// colours from sample frames, and mapping pixels to it quickly. Colours are packed 0xBBGGRR
// (red in the low byte, the order of the bytes in an Image).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "slgp/render/image.h"

namespace slgp::render::detail {

inline constexpr int kGifPaletteColors = 256;
// A colour of the samples is kept exactly when it covers at least 1/kFlatShareInverse of the
// sampled opaque pixels (and kFlatMinPixels): a figure's flat inks, its background and long lines.
inline constexpr uint64_t kFlatShareInverse = 4096;
inline constexpr uint64_t kFlatMinPixels = 16;
// At most this many exact colours, so the median cut keeps at least half the palette.
inline constexpr int kMaxExactColors = 128;

inline uint32_t pack_rgb(const uint8_t* rgba) {
  return static_cast<uint32_t>(rgba[0]) | static_cast<uint32_t>(rgba[1]) << 8 | static_cast<uint32_t>(rgba[2]) << 16;
}
inline uint32_t pack_rgba(const uint8_t* rgba) { return pack_rgb(rgba) | static_cast<uint32_t>(rgba[3]) << 24; }
inline bool transparent_pixel(uint32_t rgba) { return (rgba >> 24) < 128; }

// The palette (1..256 packed colours, most frequent first) for the opaque pixels of `frames`:
// every colour when there are at most 256; else the frequent ones exactly and a weighted median cut
// of the rest. All-transparent samples give a palette of one black entry.
std::vector<uint32_t> choose_gif_palette(const std::vector<const Image*>& frames);

// Maps packed RGBA pixels to palette indices: an exact palette colour maps to its own index (a hash
// of the palette), any other to the palette entry nearest (squared RGB distance) to the centre of its
// 6-bit-per-channel cell, computed once per cell and cached. Transparent pixels (alpha < 128) map to
// index 0. Not thread-safe (the cache fills as it goes).
class PaletteMapper {
 public:
  explicit PaletteMapper(std::vector<uint32_t> palette);
  const std::vector<uint32_t>& palette() const { return palette_; }
  uint8_t index_of(uint32_t rgba);
  // out[i] = index_of(pixel i) for `count` RGBA pixels; runs of one colour cost one lookup.
  void map_pixels(const uint8_t* rgba, int count, uint8_t* out);

 private:
  static constexpr int kExactSlots = 1024;  // open addressing, at most 256 used
  static constexpr int kCellBits = 6;
  static constexpr uint16_t kUnknownCell = 0xFFFF;
  std::vector<uint32_t> palette_;
  std::array<uint32_t, kExactSlots> exact_keys_{};  // colour | 1 << 24; 0: empty
  std::array<uint8_t, kExactSlots> exact_indices_{};
  std::vector<uint16_t> cells_;  // (1 << 3 * kCellBits) nearest index, or kUnknownCell
  uint8_t nearest(uint32_t rgb) const;
};

}  // namespace slgp::render::detail
