// Text on the CPU: a TrueType font loaded with stb_truetype, measured and laid
// out without GL (so tick labels and legends can be placed and tested), and a
// glyph atlas baked at the sizes a scene uses, which the GL backend uploads.
//
// Sizes are em sizes in pixels (like CSS font-size). Text may carry a tiny
// markup: "SLGP_{lang}" sets "lang" as a subscript, "x^{2}" as a superscript;
// any other '_' or '^' is literal.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "slgp/engine/text.h"

#include "slgp/render/geometry.h"

namespace slgp::render {

// Vertical metrics at one size, in pixels; descent is positive below the baseline.
struct FontMetrics {
  float ascent = 0, descent = 0, line_gap = 0, cap_height = 0;
  float line_height() const { return ascent + descent + line_gap; }
};

// One glyph of a laid-out string: its pen position relative to the string's
// origin on the baseline (y down, so a superscript has a negative y).
struct PlacedGlyph {
  char32_t codepoint = 0;
  float x = 0, y = 0;
  float size = 0;  // em size of this glyph (smaller in sub/superscripts)
};

struct TextLayout {
  std::vector<PlacedGlyph> glyphs;
  float width = 0;    // advance width of the whole string
  float ascent = 0;   // above the baseline, including superscripts
  float descent = 0;  // below the baseline, including subscripts
};

// Text sizes are rounded to this step so that layout and atlas agree exactly.
inline constexpr float kTextSizeStep = 0.5f;
float quantize_text_size(float size);

class Font {
 public:
  // Loads a .ttf file; throws slgp::Error when it is missing or not a font.
  static std::shared_ptr<const Font> load(const std::string& path);
  // The bundled DejaVu Sans (assets/fonts/DejaVuSans.ttf, found with find_asset).
  static std::shared_ptr<const Font> load_default();
  // A font from bytes already in memory (`name` is used in messages).
  Font(std::vector<uint8_t> bytes, std::string name);
  ~Font();
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;

  const std::string& name() const { return name_; }
  std::span<const uint8_t> bytes() const { return bytes_; }
  FontMetrics metrics(float size) const;
  bool has_glyph(char32_t codepoint) const;
  // Horizontal advance and kerning, in pixels at `size`.
  float advance(char32_t codepoint, float size) const;
  float kerning(char32_t left, char32_t right, float size) const;
  // Lays out UTF-8 text (with the sub/superscript markup) at `size`.
  TextLayout layout(std::string_view utf8, float size) const;
  float measure(std::string_view utf8, float size) const { return layout(utf8, size).width; }

 private:
  std::vector<uint8_t> bytes_;
  std::string name_;
  struct Info;
  std::unique_ptr<Info> info_;  // stbtt_fontinfo, kept out of this header
  float cap_height_em_ = 0.7f;
};

// The codepoints baked into every atlas: printable ASCII, Latin-1, Greek, and
// the dashes, arrows and maths signs figures use (−, ≤, ≥, ±, ×, ·, ℓ, ★, …).
std::span<const char32_t> atlas_codepoints();
// Glyphs missing from the atlas are drawn as this one.
inline constexpr char32_t kReplacementCodepoint = U'?';

// Decodes UTF-8; invalid bytes become U+FFFD (slgp::text, text.h).
using text::decode_utf8;

// A single-channel coverage bitmap holding the glyphs of one font at several
// sizes, plus a small opaque block whose texel colours solid geometry, so that
// shapes and text share one texture and one draw call.
class GlyphAtlas {
 public:
  // The quad of a glyph relative to its pen position (pixels, y down) and its
  // texture coordinates in [0, 1].
  struct Quad {
    float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    float u0 = 0, v0 = 0, u1 = 0, v1 = 0;
  };

  // Bakes `font` at each of `sizes` (quantized); grows the bitmap as needed.
  GlyphAtlas(std::shared_ptr<const Font> font, std::vector<float> sizes);
  ~GlyphAtlas();
  GlyphAtlas(GlyphAtlas&&) noexcept;
  GlyphAtlas& operator=(GlyphAtlas&&) noexcept;

  const Font& font() const { return *font_; }
  const std::shared_ptr<const Font>& font_ptr() const { return font_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const std::vector<uint8_t>& pixels() const { return pixels_; }  // (height, width), row 0 first
  const std::vector<float>& sizes() const { return sizes_; }
  bool has_size(float size) const;
  // The glyph's quad at `size`; the replacement glyph when the codepoint is not
  // baked; nullopt for a size the atlas does not hold.
  std::optional<Quad> glyph(char32_t codepoint, float size) const;
  // A texture coordinate whose texel is fully opaque.
  Point solid_uv() const { return solid_uv_; }

 private:
  struct SizeTable;
  std::shared_ptr<const Font> font_;
  std::vector<float> sizes_;
  std::vector<SizeTable> tables_;
  std::vector<char32_t> codepoints_;  // baked codepoints, sorted; parallel to each table's glyphs
  int width_ = 0, height_ = 0;
  std::vector<uint8_t> pixels_;
  Point solid_uv_;
};

}  // namespace slgp::render
