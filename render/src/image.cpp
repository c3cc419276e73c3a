#include "slgp/render/image.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>

#include <fmt/format.h>
#include <stb_image.h>

#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"
#include "stb_png.h"

namespace slgp::render {
Image::Image(int width_, int height_, Rgba fill) : width(width_), height(height_) {
  rgba.resize(static_cast<size_t>(width) * height * 4);
  for (size_t k = 0; k < rgba.size(); k += 4) {
    rgba[k] = fill.r, rgba[k + 1] = fill.g, rgba[k + 2] = fill.b, rgba[k + 3] = fill.a;
  }
}

bool Image::opaque() const {
  for (size_t k = 3; k < rgba.size(); k += 4) {
    if (rgba[k] != 255) return false;
  }
  return true;
}

std::vector<uint8_t> encode_png(const Image& image) {
  if (image.empty()) throw Error("cannot encode an empty image as PNG");
  std::vector<uint8_t> png;
  png.reserve(static_cast<size_t>(image.width) * image.height / 4 + 1024);
  bool ok = false;
  if (image.opaque()) {
    // Opaque figures are written as RGB: a quarter less data to filter and deflate.
    std::vector<uint8_t> rgb(static_cast<size_t>(image.width) * image.height * 3);
    for (size_t p = 0, n = rgb.size() / 3; p < n; ++p) std::memcpy(&rgb[p * 3], &image.rgba[p * 4], 3);
    ok = detail::encode_png_stb(rgb.data(), image.width, image.height, 3, png);
  } else {
    ok = detail::encode_png_stb(image.rgba.data(), image.width, image.height, 4, png);
  }
  if (!ok) throw Error(fmt::format("PNG encoding of a {}x{} image failed (out of memory?)", image.width, image.height));
  return png;
}

void write_png(const Image& image, const std::string& path) {
  const std::vector<uint8_t> png = encode_png(image);
  try {
    AtomicFileWriter writer(path);
    writer.write_bytes(png.data(), png.size());
    writer.commit();
  } catch (const Error& e) {
    throw Error(fmt::format("cannot write PNG '{}': {} (check that the folder exists or can be created and is writable)",
                            path, e.what()));
  }
}

Image read_png(const std::string& path) {
  int width = 0, height = 0, channels = 0;
  std::unique_ptr<stbi_uc, decltype(&stbi_image_free)> pixels(stbi_load(path.c_str(), &width, &height, &channels, 4),
                                                              &stbi_image_free);
  if (!pixels) {
    const char* reason = std::filesystem::exists(path) ? stbi_failure_reason() : "no such file";
    throw Error(fmt::format("cannot read image '{}': {}", path, reason ? reason : "unknown error"));
  }
  Image image;
  image.width = width;
  image.height = height;
  image.rgba.assign(pixels.get(), pixels.get() + static_cast<size_t>(width) * height * 4);
  return image;
}

ImageDifference compare_images(const Image& a, const Image& b, int threshold) {
  ImageDifference d;
  d.same_size = a.width == b.width && a.height == b.height;
  if (!d.same_size || a.empty()) return d;
  uint64_t total = 0, over = 0;
  const size_t pixels = static_cast<size_t>(a.width) * a.height;
  for (size_t p = 0; p < pixels; ++p) {
    int pixel_max = 0;
    for (int c = 0; c < 4; ++c) {
      const int diff = std::abs(static_cast<int>(a.rgba[p * 4 + c]) - static_cast<int>(b.rgba[p * 4 + c]));
      total += static_cast<uint64_t>(diff);
      pixel_max = std::max(pixel_max, diff);
    }
    d.max_channel_difference = std::max(d.max_channel_difference, pixel_max);
    if (pixel_max > threshold) ++over;
  }
  d.mean_channel_difference = static_cast<double>(total) / static_cast<double>(pixels * 4);
  d.fraction_over_threshold = static_cast<double>(over) / static_cast<double>(pixels);
  return d;
}

}  // namespace slgp::render
