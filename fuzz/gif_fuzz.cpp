// Fuzz target: the animated-GIF reader (render/gif.h: read_gif_info and
// read_gif_frames, giflib underneath). Any bytes are either refused with
// slgp::Error or give a GifInfo and frames that agree: as many frames as
// GifInfo::frames, each the screen's width x height with w * h * 4 bytes of
// RGBA, a delay and a rectangle per frame, every rectangle inside the screen,
// and pixels that are opaque or transparent black, transparent outside the
// rectangles drawn so far (the canvas starts transparent). Both readers refuse
// the same files (read_gif_frames may also refuse a colour index past the
// frame's map, which read_gif_info does not look at, and files whose frames
// would take more than its limit composed).
//
// Input: the bytes of a GIF file (read back through a memfd path).
//
// giflib is the system library, not instrumented: libFuzzer's coverage sees
// only the reader in render/src/gif.cpp, while ASan still sees giflib's heap
// (malloc is intercepted) and libFuzzer's -rss_limit_mb / malloc limit its
// allocations.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "slgp/render/gif.h"
#include "slgp/render/image.h"

namespace {

using namespace slgp;

constexpr int kMaxReadSide = 4 * render::kGifMaxSide;  // gif.h: the reader's largest screen side

void check_info(const render::GifInfo& info) {
  fuzz::require(info.width >= 1 && info.height >= 1 && info.width <= kMaxReadSide && info.height <= kMaxReadSide,
                "the screen is 1..16384 pixels a side");
  fuzz::require(info.frames >= 1, "an accepted GIF has a frame");
  fuzz::require(info.delays_cs.size() == static_cast<size_t>(info.frames), "one delay per frame");
  fuzz::require(info.rects.size() == static_cast<size_t>(info.frames), "one rectangle per frame");
  for (const int delay : info.delays_cs) {
    fuzz::require(delay >= 0 && delay <= render::kGifMaxDelayCs, "a delay fits the format's 16-bit field");
  }
  for (const render::GifFrameRect& r : info.rects) {
    fuzz::require(r.left >= 0 && r.top >= 0 && r.width >= 1 && r.height >= 1 && r.left + r.width <= info.width &&
                      r.top + r.height <= info.height,
                  "every frame's rectangle lies inside the screen");
  }
  fuzz::require(info.loop_count >= -1 && info.loop_count <= render::kGifMaxLoopCount, "the loop count is -1..65535");
  fuzz::require(info.palette_size == 0 || (info.palette_size >= 2 && info.palette_size <= 256 &&
                                           (info.palette_size & (info.palette_size - 1)) == 0),
                "a global colour map has 2..256 entries, a power of two");
}

// True when `count` bytes at `p` are all zero (memcmp against a zero block: fast under the
// sanitizers, where a per-byte loop over a screen of 16384 x 16384 would time out).
bool all_zero(const uint8_t* p, size_t count) {
  static const std::vector<uint8_t> zeros(size_t{1} << 16, 0);
  for (size_t done = 0; done < count;) {
    const size_t n = std::min(zeros.size(), count - done);
    if (std::memcmp(p + done, zeros.data(), n) != 0) return false;
    done += n;
  }
  return true;
}

// Each pixel is checked (opaque or transparent black) while the frames hold at most this many;
// beyond it only the transparency outside the rectangles drawn so far, with memcmp.
constexpr size_t kPixelCheckLimit = size_t{1} << 24;

void check_frames(const render::GifInfo& info, const std::vector<render::Image>& frames) {
  fuzz::require(frames.size() == static_cast<size_t>(info.frames), "read_gif_frames gives GifInfo::frames frames");
  const size_t width = static_cast<size_t>(info.width), height = static_cast<size_t>(info.height);
  const bool every_pixel = frames.size() * width * height <= kPixelCheckLimit;
  // The bounding box of the rectangles drawn so far: the canvas outside it is still transparent.
  size_t x0 = width, y0 = height, x1 = 0, y1 = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    const render::Image& image = frames[k];
    fuzz::require(image.width == info.width && image.height == info.height, "every frame is the screen's size");
    fuzz::require(image.rgba.size() == width * height * 4, "a frame holds width * height * 4 bytes");
    const render::GifFrameRect& r = info.rects[k];
    x0 = std::min(x0, static_cast<size_t>(r.left)), y0 = std::min(y0, static_cast<size_t>(r.top));
    x1 = std::max(x1, static_cast<size_t>(r.left + r.width)), y1 = std::max(y1, static_cast<size_t>(r.top + r.height));
    for (size_t y = 0; y < height; ++y) {
      const uint8_t* row = image.rgba.data() + y * width * 4;
      const bool outside = y < y0 || y >= y1;
      fuzz::require(outside ? all_zero(row, width * 4) : all_zero(row, x0 * 4) && all_zero(row + x1 * 4, (width - x1) * 4),
                    "the canvas outside the rectangles drawn so far stays transparent");
      if (!every_pixel || outside) continue;
      for (size_t x = x0; x < x1; ++x) {
        const uint8_t* p = row + x * 4;
        fuzz::require(p[3] == 255 || (p[3] == 0 && p[0] == 0 && p[1] == 0 && p[2] == 0),
                      "a pixel is opaque or transparent black");
      }
    }
  }
}

void check(const std::string& path) {
  render::GifInfo info;
  try {
    info = render::read_gif_info(path);
  } catch (const Error&) {
    // Refused: read_gif_frames must refuse it too (both decode the whole file the same way).
    bool refused = false;
    try {
      render::read_gif_frames(path);
    } catch (const Error&) {
      refused = true;
    }
    fuzz::require(refused, "read_gif_frames refuses what read_gif_info refuses");
    return;
  }
  check_info(info);
  check_frames(info, render::read_gif_frames(path));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* input, size_t size) {
  return fuzz::check_file_input(input, size, check);
}
