// CPU images (8-bit RGBA, straight alpha, row 0 at the top) and PNG files:
// atomic writes through stb_image_write (compressed with zlib), reads through
// stb_image. Used for rendered figures, image primitives and golden tests.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "slgp/render/color.h"

namespace slgp::render {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  // (height, width, 4), row-major, row 0 at the top

  Image() = default;
  Image(int width, int height, Rgba fill = {0, 0, 0, 0});
  Rgba at(int x, int y) const {
    const uint8_t* p = &rgba[(static_cast<size_t>(y) * width + x) * 4];
    return {p[0], p[1], p[2], p[3]};
  }
  void set(int x, int y, Rgba color) {
    uint8_t* p = &rgba[(static_cast<size_t>(y) * width + x) * 4];
    p[0] = color.r, p[1] = color.g, p[2] = color.b, p[3] = color.a;
  }
  bool empty() const { return width == 0 || height == 0; }
  bool opaque() const;
};

// PNG bytes of an image (RGB when every pixel is opaque, RGBA otherwise).
std::vector<uint8_t> encode_png(const Image& image);
// Writes a PNG atomically (temporary file, then rename); parent folders are
// created. Throws slgp::Error naming the path when it cannot be written.
void write_png(const Image& image, const std::string& path);
// Reads a PNG (or any format stb_image knows) as RGBA; throws slgp::Error.
Image read_png(const std::string& path);

// How two images differ, for golden tests: the largest channel difference,
// the mean absolute channel difference, and the fraction of pixels whose
// largest channel difference exceeds `threshold`.
struct ImageDifference {
  bool same_size = false;
  int max_channel_difference = 0;
  double mean_channel_difference = 0;
  double fraction_over_threshold = 0;
};
ImageDifference compare_images(const Image& a, const Image& b, int threshold);

}  // namespace slgp::render
