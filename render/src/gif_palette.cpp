#include "gif_palette.h"

#include <algorithm>
#include <limits>

namespace slgp::render::detail {
namespace {

struct ColorCount {
  uint32_t rgb = 0;
  uint64_t count = 0;
};

int channel_value(uint32_t rgb, int channel) { return static_cast<int>((rgb >> (8 * channel)) & 0xFF); }

// (colour, pixels) of the opaque pixels of every frame, one entry per distinct colour.
std::vector<ColorCount> color_histogram(const std::vector<const Image*>& frames) {
  std::vector<ColorCount> runs;
  for (const Image* frame : frames) {
    const size_t pixels = static_cast<size_t>(frame->width) * frame->height;
    ColorCount run;
    for (size_t p = 0; p < pixels; ++p) {
      const uint32_t rgba = pack_rgba(&frame->rgba[p * 4]);
      if (transparent_pixel(rgba)) continue;
      const uint32_t rgb = rgba & 0xFFFFFF;
      if (run.count > 0 && rgb == run.rgb) {
        ++run.count;
        continue;
      }
      if (run.count > 0) runs.push_back(run);
      run = {rgb, 1};
    }
    if (run.count > 0) runs.push_back(run);
  }
  std::sort(runs.begin(), runs.end(), [](const ColorCount& a, const ColorCount& b) { return a.rgb < b.rgb; });
  std::vector<ColorCount> histogram;
  for (const ColorCount& run : runs) {
    if (!histogram.empty() && histogram.back().rgb == run.rgb) {
      histogram.back().count += run.count;
    } else {
      histogram.push_back(run);
    }
  }
  return histogram;
}

// A box of the median cut: colors[begin, end), its pixels, and its widest channel.
struct Box {
  size_t begin = 0, end = 0;
  uint64_t count = 0;
  int channel = 0, range = 0;
};

Box make_box(const std::vector<ColorCount>& colors, size_t begin, size_t end) {
  Box box{begin, end, 0, 0, 0};
  int low[3] = {255, 255, 255}, high[3] = {0, 0, 0};
  for (size_t i = begin; i < end; ++i) {
    box.count += colors[i].count;
    for (int c = 0; c < 3; ++c) {
      low[c] = std::min(low[c], channel_value(colors[i].rgb, c));
      high[c] = std::max(high[c], channel_value(colors[i].rgb, c));
    }
  }
  for (int c = 0; c < 3; ++c) {
    if (high[c] - low[c] > box.range) box.range = high[c] - low[c], box.channel = c;
  }
  return box;
}

uint32_t weighted_mean(const std::vector<ColorCount>& colors, const Box& box) {
  uint64_t sums[3] = {0, 0, 0};
  for (size_t i = box.begin; i < box.end; ++i) {
    for (int c = 0; c < 3; ++c) sums[c] += colors[i].count * static_cast<uint64_t>(channel_value(colors[i].rgb, c));
  }
  uint32_t rgb = 0;
  for (int c = 0; c < 3; ++c) rgb |= static_cast<uint32_t>((sums[c] + box.count / 2) / box.count) << (8 * c);
  return rgb;
}

// Weighted median cut: split the box with the most pixels x widest range squared at the pixel median of
// that channel until there are `slots` boxes (or no box holds two colours); each box gives its
// pixel-weighted mean colour.
std::vector<uint32_t> median_cut(std::vector<ColorCount> colors, int slots) {
  std::vector<Box> boxes = {make_box(colors, 0, colors.size())};
  while (static_cast<int>(boxes.size()) < slots) {
    int best = -1;
    uint64_t best_score = 0;
    for (size_t b = 0; b < boxes.size(); ++b) {
      const uint64_t range = static_cast<uint64_t>(boxes[b].range), score = boxes[b].count * range * range;
      if (score > best_score) best_score = score, best = static_cast<int>(b);
    }
    if (best < 0) break;
    const Box box = boxes[best];
    std::sort(colors.begin() + static_cast<std::ptrdiff_t>(box.begin),
              colors.begin() + static_cast<std::ptrdiff_t>(box.end), [&](const ColorCount& a, const ColorCount& b) {
                return channel_value(a.rgb, box.channel) < channel_value(b.rgb, box.channel);
              });
    size_t split = box.end - 1;
    uint64_t cumulative = 0;
    for (size_t i = box.begin; i + 1 < box.end; ++i) {
      cumulative += colors[i].count;
      if (cumulative * 2 >= box.count) {
        split = i + 1;
        break;
      }
    }
    boxes[best] = make_box(colors, box.begin, split);
    boxes.push_back(make_box(colors, split, box.end));
  }
  std::vector<uint32_t> palette;
  for (const Box& box : boxes) palette.push_back(weighted_mean(colors, box));
  return palette;
}

size_t exact_slot(uint32_t rgb) { return (rgb * 2654435761u) >> 22; }  // 10 bits: kExactSlots

}  // namespace

std::vector<uint32_t> choose_gif_palette(const std::vector<const Image*>& frames) {
  std::vector<ColorCount> histogram = color_histogram(frames);
  if (histogram.empty()) return {0};
  std::sort(histogram.begin(), histogram.end(), [](const ColorCount& a, const ColorCount& b) {
    return a.count != b.count ? a.count > b.count : a.rgb < b.rgb;
  });
  std::vector<uint32_t> palette;
  if (histogram.size() <= static_cast<size_t>(kGifPaletteColors)) {
    for (const ColorCount& entry : histogram) palette.push_back(entry.rgb);
    return palette;
  }
  uint64_t total = 0;
  for (const ColorCount& entry : histogram) total += entry.count;
  const uint64_t flat_threshold = std::max(kFlatMinPixels, total / kFlatShareInverse);
  size_t kept = 1;  // the most frequent colour (the background) always
  while (kept < static_cast<size_t>(kMaxExactColors) && histogram[kept].count >= flat_threshold) ++kept;
  for (size_t i = 0; i < kept; ++i) palette.push_back(histogram[i].rgb);
  const std::vector<uint32_t> cut = median_cut(
      std::vector<ColorCount>(histogram.begin() + static_cast<std::ptrdiff_t>(kept), histogram.end()),
      kGifPaletteColors - static_cast<int>(kept));
  palette.insert(palette.end(), cut.begin(), cut.end());
  return palette;
}

PaletteMapper::PaletteMapper(std::vector<uint32_t> palette)
    : palette_(std::move(palette)), cells_(size_t{1} << (3 * kCellBits), kUnknownCell) {
  for (size_t i = 0; i < palette_.size(); ++i) {
    const uint32_t key = palette_[i] | 1u << 24;
    size_t slot = exact_slot(palette_[i]);
    while (exact_keys_[slot] != 0 && exact_keys_[slot] != key) slot = (slot + 1) % kExactSlots;
    if (exact_keys_[slot] == key) continue;  // a repeated colour keeps its first index
    exact_keys_[slot] = key;
    exact_indices_[slot] = static_cast<uint8_t>(i);
  }
}

uint8_t PaletteMapper::nearest(uint32_t rgb) const {
  int best = 0, best_distance = std::numeric_limits<int>::max();
  for (size_t i = 0; i < palette_.size(); ++i) {
    int distance = 0;
    for (int c = 0; c < 3; ++c) {
      const int d = channel_value(palette_[i], c) - channel_value(rgb, c);
      distance += d * d;
    }
    if (distance < best_distance) best_distance = distance, best = static_cast<int>(i);
  }
  return static_cast<uint8_t>(best);
}

uint8_t PaletteMapper::index_of(uint32_t rgba) {
  if (transparent_pixel(rgba)) return 0;
  const uint32_t rgb = rgba & 0xFFFFFF, key = rgb | 1u << 24;
  for (size_t slot = exact_slot(rgb); exact_keys_[slot] != 0; slot = (slot + 1) % kExactSlots) {
    if (exact_keys_[slot] == key) return exact_indices_[slot];
  }
  // 6 bits per channel: red bits 2..7 -> cell bits 0..5, green -> 6..11, blue -> 12..17.
  const uint32_t cell = ((rgb >> 2) & 0x3F) | ((rgb >> 4) & 0xFC0) | ((rgb >> 6) & 0x3F000);
  uint16_t& cached = cells_[cell];
  if (cached == kUnknownCell) {
    const uint32_t centre = ((cell & 0x3F) << 2 | 2) | ((cell >> 6 & 0x3F) << 2 | 2) << 8 |
                            ((cell >> 12 & 0x3F) << 2 | 2) << 16;
    cached = nearest(centre);
  }
  return static_cast<uint8_t>(cached);
}

void PaletteMapper::map_pixels(const uint8_t* rgba, int count, uint8_t* out) {
  if (count <= 0) return;
  uint32_t last = pack_rgba(rgba);
  uint8_t last_index = index_of(last);
  for (int i = 0; i < count; ++i) {
    const uint32_t pixel = pack_rgba(rgba + static_cast<size_t>(i) * 4);
    if (pixel != last) last = pixel, last_index = index_of(pixel);
    out[i] = last_index;
  }
}

}  // namespace slgp::render::detail
