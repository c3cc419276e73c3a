#include "slgp/render/font.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>

#include <fmt/format.h>
#include <stb_truetype.h>

#include "slgp/engine/error.h"
#include "slgp/render/assets.h"

namespace slgp::render {
namespace {

constexpr float kScriptScale = 0.7f;       // sub/superscript size relative to its parent
constexpr float kSubscriptDrop = 0.22f;    // baseline shift, in parent em
constexpr float kSuperscriptRise = 0.42f;  // baseline shift, in parent em
constexpr int kReservedRows = 4;           // atlas rows above the glyphs; the solid block lives there
constexpr int kMaxAtlasSide = 4096;

std::vector<char32_t> make_atlas_codepoints() {
  std::vector<char32_t> cps;
  for (char32_t c = 0x20; c <= 0x7E; ++c) cps.push_back(c);
  for (char32_t c = 0xA0; c <= 0xFF; ++c) cps.push_back(c);
  for (char32_t c = 0x391; c <= 0x3C9; ++c) cps.push_back(c);  // Greek
  for (char32_t c = 0x2080; c <= 0x2089; ++c) cps.push_back(c);  // subscript digits
  for (char32_t c = 0x2500; c <= 0x259F; ++c) cps.push_back(c);  // box drawing and block elements (screenshots)
  for (char32_t c : {0x2070, 0x2074, 0x2075, 0x2076, 0x2077, 0x2078, 0x2079, 0x207A, 0x207B}) cps.push_back(c);
  for (char32_t c : {0x2013, 0x2014, 0x2018, 0x2019, 0x201C, 0x201D, 0x2022, 0x2026, 0x2032, 0x2113, 0x2190, 0x2191,
                     0x2192, 0x2193, 0x2194, 0x21D2, 0x2200, 0x2202, 0x2208, 0x2211, 0x2212, 0x221A, 0x221E, 0x2225,
                     0x2227, 0x2228, 0x2229, 0x222A, 0x2248, 0x2260, 0x2261, 0x2264, 0x2265, 0x22C5, 0x25A0, 0x25CF,
                     0x2605, 0x2713, 0x2717}) {
    cps.push_back(c);
  }
  std::sort(cps.begin(), cps.end());
  cps.erase(std::unique(cps.begin(), cps.end()), cps.end());
  return cps;
}

std::vector<uint8_t> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("cannot open font file '{}'", path));
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

struct Font::Info {
  stbtt_fontinfo info;
  float em_scale = 0;  // font units to pixels for a 1-pixel em
};

float quantize_text_size(float size) {
  return std::max(kTextSizeStep, std::round(size / kTextSizeStep) * kTextSizeStep);
}

std::shared_ptr<const Font> Font::load(const std::string& path) {
  return std::make_shared<const Font>(read_file(path), path);
}

std::shared_ptr<const Font> Font::load_default() { return load(find_asset("fonts/DejaVuSans.ttf").string()); }

Font::Font(std::vector<uint8_t> bytes, std::string name)
    : bytes_(std::move(bytes)), name_(std::move(name)), info_(std::make_unique<Info>()) {
  const int offset = bytes_.empty() ? -1 : stbtt_GetFontOffsetForIndex(bytes_.data(), 0);
  if (offset < 0 || !stbtt_InitFont(&info_->info, bytes_.data(), offset)) {
    throw Error(fmt::format("'{}' is not a TrueType font (stb_truetype could not parse it); reinstall the bundled "
                            "assets/fonts/DejaVuSans.ttf",
                            name_));
  }
  info_->em_scale = stbtt_ScaleForMappingEmToPixels(&info_->info, 1.0f);
  int x0, y0, x1, y1;
  if (stbtt_GetCodepointBox(&info_->info, 'H', &x0, &y0, &x1, &y1)) cap_height_em_ = y1 * info_->em_scale;
}

Font::~Font() = default;

FontMetrics Font::metrics(float size) const {
  int ascent, descent, line_gap;
  stbtt_GetFontVMetrics(&info_->info, &ascent, &descent, &line_gap);
  const float scale = info_->em_scale * size;
  return {ascent * scale, -descent * scale, line_gap * scale, cap_height_em_ * size};
}

bool Font::has_glyph(char32_t codepoint) const {
  return stbtt_FindGlyphIndex(&info_->info, static_cast<int>(codepoint)) != 0;
}

float Font::advance(char32_t codepoint, float size) const {
  int advance_width, left_bearing;
  stbtt_GetCodepointHMetrics(&info_->info, static_cast<int>(codepoint), &advance_width, &left_bearing);
  return advance_width * info_->em_scale * size;
}

float Font::kerning(char32_t left, char32_t right, float size) const {
  return stbtt_GetCodepointKernAdvance(&info_->info, static_cast<int>(left), static_cast<int>(right)) *
         info_->em_scale * size;
}

TextLayout Font::layout(std::string_view utf8, float size) const {
  const std::u32string text = decode_utf8(utf8);
  const std::span<const char32_t> baked = atlas_codepoints();
  struct Level {
    float size, y;
  };
  std::vector<Level> levels = {{quantize_text_size(size), 0.0f}};
  TextLayout layout;
  const FontMetrics base = metrics(levels.front().size);
  layout.ascent = base.ascent;
  layout.descent = base.descent;
  float pen = 0;
  char32_t previous = 0;
  int previous_glyph = 0;
  for (size_t k = 0; k < text.size(); ++k) {
    const char32_t c = text[k];
    if ((c == U'_' || c == U'^') && k + 1 < text.size() && text[k + 1] == U'{') {
      const Level& parent = levels.back();
      const float shift = c == U'_' ? kSubscriptDrop * parent.size : -kSuperscriptRise * parent.size;
      levels.push_back({quantize_text_size(parent.size * kScriptScale), parent.y + shift});
      ++k;
      previous = 0;
      continue;
    }
    if (c == U'}' && levels.size() > 1) {
      levels.pop_back();
      previous = 0;
      continue;
    }
    char32_t shown = c;
    if (!std::binary_search(baked.begin(), baked.end(), c) || !has_glyph(c)) shown = kReplacementCodepoint;
    const Level& level = levels.back();
    const int glyph = stbtt_FindGlyphIndex(&info_->info, static_cast<int>(shown));
    if (previous != 0) {
      pen += stbtt_GetGlyphKernAdvance(&info_->info, previous_glyph, glyph) * info_->em_scale * level.size;
    }
    layout.glyphs.push_back({shown, pen, level.y, level.size});
    int advance_width, left_bearing;
    stbtt_GetGlyphHMetrics(&info_->info, glyph, &advance_width, &left_bearing);
    pen += advance_width * info_->em_scale * level.size;
    if (levels.size() > 1) {
      const FontMetrics m = metrics(level.size);
      layout.ascent = std::max(layout.ascent, m.ascent - level.y);
      layout.descent = std::max(layout.descent, m.descent + level.y);
    }
    previous = shown;
    previous_glyph = glyph;
  }
  layout.width = pen;
  return layout;
}

std::span<const char32_t> atlas_codepoints() {
  static const std::vector<char32_t> codepoints = make_atlas_codepoints();
  return codepoints;
}


// ---------------------------------------------------------------------------
// GlyphAtlas

struct GlyphAtlas::SizeTable {
  float size = 0;
  std::vector<stbtt_packedchar> chars;  // parallel to the atlas codepoints present in the font
};

namespace {

// Horizontal oversampling: small text gains sub-pixel positioning, large text does not need it.
unsigned int oversampling_for(float size) { return size < 40 ? 2u : 1u; }

}  // namespace

GlyphAtlas::GlyphAtlas(std::shared_ptr<const Font> font, std::vector<float> sizes) : font_(std::move(font)) {
  for (float& s : sizes) s = quantize_text_size(s);
  std::sort(sizes.begin(), sizes.end());
  sizes.erase(std::unique(sizes.begin(), sizes.end()), sizes.end());
  sizes_ = sizes;

  std::vector<int> codepoints;
  for (char32_t c : atlas_codepoints()) {
    if (font_->has_glyph(c)) codepoints.push_back(static_cast<int>(c));
  }
  // Start from the area the glyphs need (about size^2 * 0.6 per glyph, doubled by oversampling).
  double area = 0;
  for (float s : sizes_) area += codepoints.size() * (s + 2.0) * (s * 0.62 * oversampling_for(s) + 2.0);
  int side = 256;
  while (static_cast<double>(side) * side < area * 1.15 && side < kMaxAtlasSide) side *= 2;
  int width = side, height = side;
  for (;;) {
    std::vector<uint8_t> pixels(static_cast<size_t>(width) * height, 0);
    std::vector<SizeTable> tables(sizes_.size());
    stbtt_pack_context pack;
    bool packed = stbtt_PackBegin(&pack, pixels.data() + static_cast<size_t>(kReservedRows) * width, width,
                                  height - kReservedRows, width, 1, nullptr) != 0;
    for (size_t k = 0; packed && k < sizes_.size(); ++k) {
      tables[k].size = sizes_[k];
      tables[k].chars.resize(codepoints.size());
      stbtt_PackSetOversampling(&pack, oversampling_for(sizes_[k]), 1);
      stbtt_pack_range range{};
      range.font_size = STBTT_POINT_SIZE(sizes_[k]);
      range.array_of_unicode_codepoints = codepoints.data();
      range.num_chars = static_cast<int>(codepoints.size());
      range.chardata_for_range = tables[k].chars.data();
      packed = stbtt_PackFontRanges(&pack, font_->bytes().data(), 0, &range, 1) != 0;
    }
    stbtt_PackEnd(&pack);
    if (packed) {
      for (int y = 0; y < kReservedRows; ++y) {
        for (int x = 0; x < kReservedRows; ++x) pixels[static_cast<size_t>(y) * width + x] = 255;
      }
      width_ = width;
      height_ = height;
      pixels_ = std::move(pixels);
      tables_ = std::move(tables);
      solid_uv_ = {kReservedRows * 0.5f / width, kReservedRows * 0.5f / height};
      break;
    }
    if (width >= kMaxAtlasSide && height >= kMaxAtlasSide) {
      throw Error(fmt::format("the glyph atlas for {} text sizes does not fit in {}x{} pixels; use fewer or smaller "
                              "text sizes",
                              sizes_.size(), kMaxAtlasSide, kMaxAtlasSide));
    }
    (height < width ? height : width) *= 2;
  }
  // The codepoint list is needed for lookups; keep it in the first table's order.
  codepoints_.assign(codepoints.begin(), codepoints.end());
}

GlyphAtlas::~GlyphAtlas() = default;
GlyphAtlas::GlyphAtlas(GlyphAtlas&&) noexcept = default;
GlyphAtlas& GlyphAtlas::operator=(GlyphAtlas&&) noexcept = default;

bool GlyphAtlas::has_size(float size) const {
  return std::binary_search(sizes_.begin(), sizes_.end(), quantize_text_size(size));
}

std::optional<GlyphAtlas::Quad> GlyphAtlas::glyph(char32_t codepoint, float size) const {
  const float key = quantize_text_size(size);
  const auto size_it = std::lower_bound(sizes_.begin(), sizes_.end(), key);
  if (size_it == sizes_.end() || *size_it != key) return std::nullopt;
  const SizeTable& table = tables_[static_cast<size_t>(size_it - sizes_.begin())];
  auto it = std::lower_bound(codepoints_.begin(), codepoints_.end(), codepoint);
  if (it == codepoints_.end() || *it != codepoint) {
    it = std::lower_bound(codepoints_.begin(), codepoints_.end(), kReplacementCodepoint);
  }
  const stbtt_packedchar& c = table.chars[static_cast<size_t>(it - codepoints_.begin())];
  if (c.x1 <= c.x0 || c.y1 <= c.y0) return Quad{};  // no ink (a space)
  const float inv_w = 1.0f / static_cast<float>(width_), inv_h = 1.0f / static_cast<float>(height_);
  return Quad{c.xoff,
              c.yoff,
              c.xoff2,
              c.yoff2,
              c.x0 * inv_w,
              (c.y0 + kReservedRows) * inv_h,
              c.x1 * inv_w,
              (c.y1 + kReservedRows) * inv_h};
}

}  // namespace slgp::render
