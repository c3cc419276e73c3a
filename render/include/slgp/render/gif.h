// Animated GIF files through giflib: a streaming writer (one global palette chosen once per
// animation, frames mapped to it without dithering, each frame after the first stored as the
// rectangle that changed) and a reader that composes the frames back, for tests and for checking
// an export. Not a general GIF toolkit: no local palettes, no interlacing, no dithering.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "slgp/render/image.h"

namespace slgp::render {

// Limits of the writer (the reader takes screens up to 4 x kGifMaxSide a side).
inline constexpr int kGifMaxSide = 4096;      // width and height are 1..kGifMaxSide
inline constexpr int kGifMaxDelayCs = 65535;  // the format's 16-bit delay field
inline constexpr int kGifMaxLoopCount = 65535;

struct GifOptions {
  int delay_cs = 10;   // delay of each frame in 1/100 s, 1..kGifMaxDelayCs (frame rate = 100 / delay_cs)
  int loop_count = 0;  // 0: loop forever; n: play n + 1 times (NETSCAPE2.0 extension), 0..kGifMaxLoopCount
};

// Writes an animated GIF frame by frame, atomically: the bytes go to PATH.tmp.PID (binary_io's
// AtomicFileWriter, which also removes the stale temporaries of killed writers) and finish()
// renames it to PATH. A writer destroyed without finish() removes its temporary and leaves no file
// under PATH (nor touches one already there).
//
// The palette (at most 256 colours) is chosen once, from `palette_frames`: a sample of the
// animation's frames (first, a few in between, last), all width x height. When the samples hold at
// most 256 colours they are all kept exactly; otherwise the frequent exact colours (a figure's flat
// inks, up to half the palette) are kept exactly and a weighted median cut of the other pixels fills
// the rest. Index 0 is the most frequent colour (the background); input pixels with alpha < 128 are
// written as it. Each added frame is mapped to the palette without dithering: palette colours map
// exactly, others to the nearest entry of a table cached over 6 bits per channel. Every frame after
// the first stores only the bounding rectangle of the pixels whose palette index changed, with the
// unchanged pixels in it written as a transparent index (disposal: do not dispose); an unchanged
// frame is a 1x1 transparent frame, so the frame count and timing stay right.
class GifWriter {
 public:
  // Throws slgp::Error on a size outside 1..kGifMaxSide, options out of range, no palette frame or
  // one of another size, or a path that cannot be written.
  GifWriter(const std::string& path, int width, int height, const std::vector<const Image*>& palette_frames,
            const GifOptions& options = {});
  ~GifWriter();
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;

  // Throws slgp::Error when the frame's size differs, after finish(), or when writing fails.
  void add_frame(const Image& frame);
  // Writes the trailer and renames the temporary to the path; throws slgp::Error naming the path on
  // an I/O failure (the temporary is then removed by the destructor), when no frame was added, or
  // when called twice.
  void finish();

  int frames() const;
  size_t bytes_written() const;  // GIF bytes produced so far (the file's size after finish())
  int palette_size() const;      // colours in the global palette (before padding to a power of two)
  const std::string& path() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// A frame's stored rectangle, in screen pixels.
struct GifFrameRect {
  int left = 0, top = 0, width = 0, height = 0;
  friend bool operator==(const GifFrameRect&, const GifFrameRect&) = default;
};

struct GifInfo {
  int width = 0, height = 0, frames = 0;
  std::vector<int> delays_cs;       // per frame; 0 where a frame has no graphics control block
  std::vector<GifFrameRect> rects;  // per frame
  int loop_count = -1;              // -1: no NETSCAPE2.0 extension (play once)
  int palette_size = 0;             // entries of the global colour map (0: none)
};

// Reads a whole GIF (every frame is decoded, a row at a time, and no pixels are kept, so a damaged
// file is refused and a small one cannot make it allocate much): the screen and each frame's size
// and place are checked before the frame's pixels are read. Throws slgp::Error with the path and
// the reason (giflib's, or ours) on a missing, truncated or corrupt file.
GifInfo read_gif_info(const std::string& path);
// Every frame composed over the previous ones (disposal modes honoured) as RGBA, row 0 at the top;
// the canvas starts transparent black. Refuses a file whose composed frames would take more than
// 512 MiB (e.g. 436 frames of 640 x 480), saying so, before composing any.
std::vector<Image> read_gif_frames(const std::string& path);

}  // namespace slgp::render
