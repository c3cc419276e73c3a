// The animated-GIF writer and reader (render/gif.h): exact round trips of flat colours, frame
// count, delays and loop count, delta rectangles, an unchanged frame, refused sizes and options,
// an interrupted writer, damaged files refused with an Error, files written byte by byte
// (interlacing, local maps, disposal modes, damaged sizes), and the palette of many colours.
// Images are built by hand: no EGL needed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "slgp/engine/error.h"
#include "slgp/render/gif.h"
#include "slgp/render/image.h"
#include "test_util.h"

// An independent decoder for cross-checking: stb_image's GIF reader, private to this file (the
// render library's stb_image is built for PNG only).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wall"
#pragma GCC diagnostic ignored "-Wextra"
#pragma GCC diagnostic ignored "-Wunused-function"
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_GIF
#include <stb/stb_image.h>
#pragma GCC diagnostic pop

namespace {

using slgp::Error;
using slgp::render::GifFrameRect;
using slgp::render::GifInfo;
using slgp::render::GifOptions;
using slgp::render::GifWriter;
using slgp::render::Image;
using slgp::render::Rgba;
using slgp::test::TempDir;

// The 16,384-colour gradient of AGradientStaysClose... in 256 colours: the mean channel error
// (over RGBA, 0..255) at most this (measured 1.62), and no channel off by more (measured 14).
constexpr double kGradientMaxMeanError = 2.0;
constexpr int kGradientMaxChannelError = 20;

const Rgba kWhite = Rgba::hex(0xFFFFFF), kInk = Rgba::hex(0x222222), kBlue = Rgba::hex(0x1F77B4),
           kRed = Rgba::hex(0xD62728), kGreen = Rgba::hex(0x2CA02C);

void fill_rect(Image& image, int x0, int y0, int width, int height, Rgba color) {
  for (int y = y0; y < y0 + height; ++y) {
    for (int x = x0; x < x0 + width; ++x) image.set(x, y, color);
  }
}

// A figure-like frame: white, an axis, a bar, and a marker that moves with `step`.
Image figure_frame(int width, int height, int step) {
  Image image(width, height, kWhite);
  fill_rect(image, 2, height - 3, width - 4, 1, kInk);
  fill_rect(image, 2, 2, 1, height - 4, kInk);
  fill_rect(image, 6, 6, 5, height - 12, kBlue);
  fill_rect(image, 12 + 3 * step, 10, 4, 4, kRed);
  return image;
}

std::vector<const Image*> pointers(const std::vector<Image>& images) {
  std::vector<const Image*> out;
  for (const Image& image : images) out.push_back(&image);
  return out;
}

// Writes `frames` with the palette chosen from all of them.
size_t write_gif(const std::string& path, const std::vector<Image>& frames, const GifOptions& options = {}) {
  GifWriter writer(path, frames.front().width, frames.front().height, pointers(frames), options);
  for (const Image& frame : frames) writer.add_frame(frame);
  writer.finish();
  EXPECT_EQ(writer.frames(), static_cast<int>(frames.size()));
  EXPECT_EQ(writer.bytes_written(), std::filesystem::file_size(path));
  return writer.bytes_written();
}

void expect_same_frames(const std::vector<Image>& read, const std::vector<Image>& written) {
  ASSERT_EQ(read.size(), written.size());
  for (size_t i = 0; i < read.size(); ++i) {
    ASSERT_EQ(read[i].width, written[i].width);
    ASSERT_EQ(read[i].height, written[i].height);
    int differing = 0;
    for (int y = 0; y < read[i].height; ++y) {
      for (int x = 0; x < read[i].width; ++x) differing += read[i].at(x, y) == written[i].at(x, y) ? 0 : 1;
    }
    EXPECT_EQ(differing, 0) << "frame " << i;
  }
}

std::vector<std::string> folder_entries(const std::filesystem::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) names.push_back(entry.path().filename());
  return names;
}

std::vector<char> file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
void put_bytes(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

template <typename F>
void expect_error_naming(F&& f, const std::string& path, const std::string& what) {
  try {
    f();
    ADD_FAILURE() << "no error for " << path;
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find(what), std::string::npos) << "expected '" << what << "' in: " << message;
  }
}

TEST(RenderGif, FlatColoursRoundTripExactly) {
  TempDir dir;
  const std::string path = dir.file("figure.gif");
  std::vector<Image> frames;
  for (int step = 0; step < 6; ++step) frames.push_back(figure_frame(48, 32, step));
  write_gif(path, frames, {.delay_cs = 7, .loop_count = 0});
  expect_same_frames(slgp::render::read_gif_frames(path), frames);
  const GifInfo info = slgp::render::read_gif_info(path);
  EXPECT_EQ(info.width, 48);
  EXPECT_EQ(info.height, 32);
  EXPECT_EQ(info.frames, 6);
  EXPECT_EQ(info.delays_cs, std::vector<int>(6, 7));
  EXPECT_EQ(info.loop_count, 0);
  EXPECT_EQ(info.palette_size, 4);  // white, ink, blue, red: a 2-bit colour map
  EXPECT_EQ(info.rects[0], (GifFrameRect{0, 0, 48, 32}));
}

TEST(RenderGif, DelaysAndLoopCount) {
  TempDir dir;
  const std::string path = dir.file("loop.gif");
  write_gif(path, {figure_frame(20, 20, 0), figure_frame(20, 20, 1)}, {.delay_cs = 4, .loop_count = 3});
  const GifInfo info = slgp::render::read_gif_info(path);
  EXPECT_EQ(info.frames, 2);
  EXPECT_EQ(info.delays_cs, (std::vector<int>{4, 4}));
  EXPECT_EQ(info.loop_count, 3);
}

// 256 colours fill the palette, so the transparent index must be one the changed pixels do not use;
// a frame whose changed pixels use every index is written whole.
TEST(RenderGif, AFullPaletteOf256ColoursRoundTrips) {
  TempDir dir;
  const std::string path = dir.file("full.gif");
  Image all(16, 16), shifted(16, 16);
  for (int i = 0; i < 256; ++i) {
    const Rgba color{static_cast<uint8_t>(i), static_cast<uint8_t>(255 - i), static_cast<uint8_t>(i * 7), 255};
    all.set(i % 16, i / 16, color);
    shifted.set((i + 1) % 16, ((i + 1) % 256) / 16, color);
  }
  Image patched = shifted;
  fill_rect(patched, 3, 4, 5, 2, all.at(0, 0));
  const std::vector<Image> frames = {all, shifted, patched, all};
  GifWriter writer(path, 16, 16, {&all});
  EXPECT_EQ(writer.palette_size(), 256);
  for (const Image& frame : frames) writer.add_frame(frame);
  writer.finish();
  expect_same_frames(slgp::render::read_gif_frames(path), frames);
  EXPECT_EQ(slgp::render::read_gif_info(path).rects[1], (GifFrameRect{0, 0, 16, 16}));
}

TEST(RenderGif, AnUnchangedFrameIsOneTransparentPixel) {
  TempDir dir;
  const std::string path = dir.file("still.gif");
  const std::vector<Image> frames = {figure_frame(30, 20, 0), figure_frame(30, 20, 0), figure_frame(30, 20, 1)};
  write_gif(path, frames);
  const GifInfo info = slgp::render::read_gif_info(path);
  ASSERT_EQ(info.frames, 3);
  EXPECT_EQ(info.rects[1], (GifFrameRect{0, 0, 1, 1}));
  EXPECT_EQ(info.delays_cs[1], GifOptions{}.delay_cs);
  expect_same_frames(slgp::render::read_gif_frames(path), frames);
}

// The work and the bytes of a frame follow what changed: the stored rectangle is exactly the
// bounding box of the changed pixels, and such a frame costs far fewer bytes than the first.
TEST(RenderGif, DeltaFramesStoreOnlyTheChangedRectangle) {
  TempDir dir;
  const std::string path = dir.file("delta.gif");
  Image first = figure_frame(200, 100, 0);
  for (int x = 20; x < 180; ++x) first.set(x, 30 + (x * 7) % 40, kGreen);  // some texture for LZW to chew on
  Image second = first;
  second.set(100, 50, kRed);
  second.set(120, 70, kBlue);
  GifWriter writer(path, 200, 100, {&first, &second});
  writer.add_frame(first);
  const size_t after_first = writer.bytes_written();
  writer.add_frame(second);
  const size_t delta_bytes = writer.bytes_written() - after_first;
  writer.finish();
  EXPECT_EQ(slgp::render::read_gif_info(path).rects[1], (GifFrameRect{100, 50, 21, 21}));
  EXPECT_LT(delta_bytes * 4, after_first) << "delta " << delta_bytes << " bytes, first frame " << after_first;
  expect_same_frames(slgp::render::read_gif_frames(path), {first, second});
}

// A writer of `frame`'s size whose palette comes from `frame` and whose first frame it is.
std::unique_ptr<GifWriter> writer_with_first_frame(const std::string& path, const Image& frame) {
  auto writer = std::make_unique<GifWriter>(path, frame.width, frame.height, std::vector<const Image*>{&frame});
  writer->add_frame(frame);
  return writer;
}

TEST(RenderGif, AFrameOfAnotherSizeIsRefused) {
  TempDir dir;
  const std::string path = dir.file("size.gif");
  const Image frame = figure_frame(20, 20, 0);
  const auto writer_owner = writer_with_first_frame(path, frame);
  GifWriter& writer = *writer_owner;
  expect_error_naming([&] { writer.add_frame(figure_frame(21, 20, 0)); }, path, "21x20");
  writer.finish();
  EXPECT_EQ(slgp::render::read_gif_info(path).frames, 1);
  expect_error_naming([&] { writer.add_frame(frame); }, path, "already finished");
  expect_error_naming([&] { writer.finish(); }, path, "already finished");
}

TEST(RenderGif, BadArgumentsAreRefusedAndNothingIsWritten) {
  TempDir dir;
  const std::string path = dir.file("bad.gif");
  const Image frame = figure_frame(20, 20, 0), other = figure_frame(20, 21, 0);
  expect_error_naming([&] { GifWriter(path, 0, 20, {&frame}); }, path, "0x20");
  expect_error_naming([&] { GifWriter(path, 4097, 20, {&frame}); }, path, "4097x20");
  expect_error_naming([&] { GifWriter(path, 20, 20, {&frame}, {.delay_cs = 0}); }, path, "delay 0");
  expect_error_naming([&] { GifWriter(path, 20, 20, {&frame}, {.delay_cs = 65536}); }, path, "delay 65536");
  expect_error_naming([&] { GifWriter(path, 20, 20, {&frame}, {.loop_count = -1}); }, path, "loop count -1");
  expect_error_naming([&] { GifWriter(path, 20, 20, {}); }, path, "at least one sample frame");
  expect_error_naming([&] { GifWriter(path, 20, 20, {&frame, &other}); }, path, "palette frame 1 is 20x21");
  expect_error_naming([&] { GifWriter(path, 20, 20, {nullptr}); }, path, "missing");
  {
    GifWriter writer(path, 20, 20, {&frame});
    expect_error_naming([&] { writer.finish(); }, path, "no frame");
  }
  EXPECT_TRUE(folder_entries(dir.path()).empty());
  // A folder that cannot be created: its parent is a file.
  put_bytes(dir.file("blocker"), {'x'});
  const std::string unwritable = dir.file("blocker") + "/out.gif";
  expect_error_naming([&] { GifWriter(unwritable, 20, 20, {&frame}); }, unwritable, "writable");
}

TEST(RenderGif, AnInterruptedWriterLeavesNoFileAndNoTemporary) {
  TempDir dir;
  const std::string path = dir.file("interrupted.gif");
  {
    const auto writer = writer_with_first_frame(path, figure_frame(40, 40, 0));
    writer->add_frame(figure_frame(40, 40, 1));
    EXPECT_GT(writer->bytes_written(), 0u);
  }
  EXPECT_TRUE(folder_entries(dir.path()).empty());
  // A finished file survives an interrupted rewrite.
  write_gif(path, {figure_frame(40, 40, 0), figure_frame(40, 40, 1)});
  const std::vector<char> before = file_bytes(path);
  writer_with_first_frame(path, figure_frame(40, 40, 5));  // destroyed unfinished at once
  EXPECT_EQ(file_bytes(path), before);
  EXPECT_EQ(folder_entries(dir.path()), std::vector<std::string>{"interrupted.gif"});
}

// A GIF written byte by byte, for what GifWriter never writes: interlaced frames, the disposal
// modes, local colour maps, damaged headers. Colour maps have a power-of-two size. The pixels are
// LZW codes with a clear code before each, so every code keeps the minimum width: valid, not small.
class GifBytes {
 public:
  GifBytes(int width, int height, const std::vector<Rgba>& global_map) {
    append("GIF89a");
    u16(width), u16(height);
    bytes_.push_back(static_cast<char>(0x80 | map_bits(global_map)));  // a global map, no sort
    bytes_.push_back(0), bytes_.push_back(0);                              // background index, aspect
    colors(global_map);
    global_size_ = global_map.size();
  }
  void loop_count(int count) {
    append("\x21\xFF\x0B" "NETSCAPE2.0" "\x03\x01");
    u16(count);
    bytes_.push_back(0);
  }
  // A graphics control block for the next frame (disposal 1: keep, 2: clear to background, 3: restore).
  void control(int disposal, int delay_cs, int transparent = -1) {
    append("\x21\xF9\x04");
    bytes_.push_back(static_cast<char>(disposal << 2 | (transparent >= 0 ? 1 : 0)));
    u16(delay_cs);
    bytes_.push_back(static_cast<char>(transparent >= 0 ? transparent : 0));
    bytes_.push_back(0);
  }
  // `indices`: the rectangle's colour indices, row-major, top row first (stored in the four
  // interlaced passes when `interlaced`).
  void frame(GifFrameRect rect, const std::vector<uint8_t>& indices, bool interlaced = false,
             const std::vector<Rgba>& local_map = {}) {
    bytes_.push_back(0x2C);
    u16(rect.left), u16(rect.top), u16(rect.width), u16(rect.height);
    bytes_.push_back(static_cast<char>((local_map.empty() ? 0 : 0x80 | map_bits(local_map)) | (interlaced ? 0x40 : 0)));
    colors(local_map);
    std::vector<int> rows;
    if (interlaced) {
      for (const auto& [start, step] : {std::pair{0, 8}, {4, 8}, {2, 4}, {1, 2}}) {
        for (int y = start; y < rect.height; y += step) rows.push_back(y);
      }
    } else {
      for (int y = 0; y < rect.height; ++y) rows.push_back(y);
    }
    const size_t map_size = local_map.empty() ? global_size_ : local_map.size();
    int min_code_size = 2;
    while ((size_t{1} << min_code_size) < map_size) ++min_code_size;
    bytes_.push_back(static_cast<char>(min_code_size));
    const int clear = 1 << min_code_size, width = min_code_size + 1;
    std::vector<char> lzw;
    uint32_t bits = 0;
    int count = 0;
    const auto code = [&](int value) {
      bits |= static_cast<uint32_t>(value) << count;
      for (count += width; count >= 8; count -= 8, bits >>= 8) lzw.push_back(static_cast<char>(bits & 0xFF));
    };
    for (const int y : rows) {
      for (int x = 0; x < rect.width; ++x) code(clear), code(indices[static_cast<size_t>(y) * rect.width + x]);
    }
    code(clear + 1);  // end of information
    if (count > 0) lzw.push_back(static_cast<char>(bits & 0xFF));
    for (size_t at = 0; at < lzw.size(); at += 255) {
      const size_t block = std::min<size_t>(255, lzw.size() - at);
      bytes_.push_back(static_cast<char>(block));
      bytes_.insert(bytes_.end(), lzw.begin() + static_cast<std::ptrdiff_t>(at),
                    lzw.begin() + static_cast<std::ptrdiff_t>(at + block));
    }
    bytes_.push_back(0);
  }
  std::vector<char> finish() {
    bytes_.push_back(0x3B);
    return bytes_;
  }

 private:
  void append(std::string_view text) { bytes_.insert(bytes_.end(), text.begin(), text.end()); }
  void u16(int value) { bytes_.push_back(static_cast<char>(value & 0xFF)), bytes_.push_back(static_cast<char>(value >> 8)); }
  static int map_bits(const std::vector<Rgba>& map) {
    int bits = 0;
    while ((size_t{2} << bits) < map.size()) ++bits;
    return bits;
  }
  void colors(const std::vector<Rgba>& map) {
    for (const Rgba& c : map) bytes_.push_back(static_cast<char>(c.r)), bytes_.push_back(static_cast<char>(c.g)),
        bytes_.push_back(static_cast<char>(c.b));
  }
  std::vector<char> bytes_;
  size_t global_size_ = 0;
};

TEST(RenderGif, MissingTruncatedAndCorruptFilesAreRefused) {
  TempDir dir;
  const std::string path = dir.file("good.gif"), damaged = dir.file("damaged.gif");
  write_gif(path, {figure_frame(40, 30, 0), figure_frame(40, 30, 1), figure_frame(40, 30, 2)});
  const std::vector<char> bytes = file_bytes(path);
  expect_error_naming([&] { slgp::render::read_gif_info(dir.file("none.gif")); }, dir.file("none.gif"), "no such file");
  put_bytes(damaged, {'n', 'o', 't', ' ', 'a', ' ', 'g', 'i', 'f'});
  expect_error_naming([&] { slgp::render::read_gif_frames(damaged); }, damaged, "GIF");
  // Every truncation (the trailer byte included) is refused.
  for (size_t length = 0; length < bytes.size(); ++length) {
    put_bytes(damaged, std::vector<char>(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(length)));
    EXPECT_THROW(slgp::render::read_gif_frames(damaged), Error) << "truncated to " << length << " bytes";
  }
  // A frame that does not fit the screen: the first image descriptor's left edge moved to 1.
  std::vector<char> shifted = bytes;
  size_t separator = 13 + 3 * 4;  // after the header, the screen descriptor and the 4-entry colour map
  while (separator < shifted.size() && static_cast<uint8_t>(shifted[separator]) != 0x2C) ++separator;
  ASSERT_LT(separator + 1, shifted.size());
  shifted[separator + 1] = 1;
  put_bytes(damaged, shifted);
  expect_error_naming([&] { slgp::render::read_gif_frames(damaged); }, damaged, "not inside the 40x30 screen");
  // Any damaged byte gives a file that reads or an Error, never a crash.
  for (size_t at = 0; at < bytes.size(); ++at) {
    std::vector<char> flipped = bytes;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x5A);
    put_bytes(damaged, flipped);
    try {
      slgp::render::read_gif_frames(damaged);
      slgp::render::read_gif_info(damaged);
    } catch (const Error&) {
    }
  }
}

// A colour index past the frame's map is damage for both readers, not only
// for the one that composes the frames; the transparent index may lie past it.
TEST(RenderGif, AColourPastTheMapIsRefusedByBothReaders) {
  TempDir dir;
  const std::string bad = dir.file("past.gif"), ok = dir.file("transparent.gif");
  GifBytes past(2, 1, {kWhite, kInk});
  past.frame({0, 0, 2, 1}, {1, 3});  // a 2-colour map: colour 3 does not exist
  put_bytes(bad, past.finish());
  expect_error_naming([&] { slgp::render::read_gif_info(bad); }, bad, "uses colour 3 of a 2-colour map");
  expect_error_naming([&] { slgp::render::read_gif_frames(bad); }, bad, "uses colour 3 of a 2-colour map");
  GifBytes transparent(2, 1, {kWhite, kInk});
  transparent.control(1, 2, /*transparent=*/3);
  transparent.frame({0, 0, 2, 1}, {1, 3});
  put_bytes(ok, transparent.finish());
  EXPECT_EQ(slgp::render::read_gif_info(ok).frames, 1);
  EXPECT_EQ(slgp::render::read_gif_frames(ok).at(0).at(1, 0).a, 0);
}

// Files GifWriter does not write, read as the format says: interlaced rows in their passes, a
// local colour map, a transparent index, and each disposal mode (2 clears the frame's rectangle
// to transparent, 3 restores the canvas from before the frame).
TEST(RenderGif, InterlacingLocalMapsAndDisposalModesAreHonoured) {
  TempDir dir;
  const std::string path = dir.file("formats.gif");
  std::vector<Rgba> map;
  for (int i = 0; i < 8; ++i) map.push_back({static_cast<uint8_t>(30 * i), static_cast<uint8_t>(200 - 20 * i), 90, 255});
  const std::vector<Rgba> local = {kWhite, kInk, kBlue, kRed, kGreen, kWhite, kInk, kBlue};
  GifBytes gif(3, 8, map);
  gif.loop_count(2);
  std::vector<uint8_t> rows;  // row y in colour y
  for (int y = 0; y < 8; ++y) rows.insert(rows.end(), 3, static_cast<uint8_t>(y));
  gif.frame({0, 0, 3, 8}, rows, /*interlaced=*/true);
  gif.control(3, 3);
  gif.frame({1, 1, 2, 2}, {7, 7, 7, 7});
  gif.control(2, 4, /*transparent=*/6);
  gif.frame({0, 0, 1, 1}, {5});
  gif.control(1, 5, /*transparent=*/6);
  gif.frame({0, 0, 2, 1}, {6, 4}, false, local);
  put_bytes(path, gif.finish());

  const GifInfo info = slgp::render::read_gif_info(path);
  EXPECT_EQ(info.width, 3);
  EXPECT_EQ(info.height, 8);
  EXPECT_EQ(info.frames, 4);
  EXPECT_EQ(info.delays_cs, (std::vector<int>{0, 3, 4, 5}));
  EXPECT_EQ(info.loop_count, 2);
  EXPECT_EQ(info.palette_size, 8);
  EXPECT_EQ(info.rects[1], (GifFrameRect{1, 1, 2, 2}));
  const std::vector<Image> frames = slgp::render::read_gif_frames(path);
  ASSERT_EQ(frames.size(), 4u);
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 3; ++x) ASSERT_EQ(frames[0].at(x, y), map[static_cast<size_t>(y)]) << x << "," << y;
  }
  EXPECT_EQ(frames[1].at(1, 1), map[7]);
  EXPECT_EQ(frames[1].at(2, 2), map[7]);
  EXPECT_EQ(frames[1].at(0, 1), map[1]);
  EXPECT_EQ(frames[2].at(0, 0), map[5]);
  EXPECT_EQ(frames[2].at(1, 1), map[1]) << "frame 1 restored the canvas from before it";
  EXPECT_EQ(frames[3].at(0, 0), (Rgba{0, 0, 0, 0})) << "frame 2 cleared its pixel; frame 3's is transparent";
  EXPECT_EQ(frames[3].at(1, 0), kGreen) << "frame 3's local map";
  EXPECT_EQ(frames[3].at(2, 7), map[7]);
}

// A damaged screen size must not make read_gif_frames allocate gigabytes (fuzz finding 7): the
// screen of a 16x16 animation of four frames (three unchanged: 1x1 delta frames) patched to
// 16384x16384 would take 4 GiB composed. read_gif_info keeps no pixels and reads it.
TEST(RenderGif, AHugeScreenOfTinyFramesIsRefusedBeforeItIsComposed) {
  TempDir dir;
  const std::string path = dir.file("huge.gif");
  const Image frame = figure_frame(16, 16, 0);
  write_gif(path, {frame, frame, frame, frame});
  std::vector<char> bytes = file_bytes(path);
  bytes[6] = 0x00, bytes[7] = 0x40, bytes[8] = 0x00, bytes[9] = 0x40;  // logical screen 16384 x 16384
  put_bytes(path, bytes);
  const GifInfo info = slgp::render::read_gif_info(path);
  EXPECT_EQ(info.width, 16384);
  EXPECT_EQ(info.frames, 4);
  expect_error_naming([&] { slgp::render::read_gif_frames(path); }, path, "MiB of RGBA, past read_gif_frames' limit");
  // A legitimate frame count at a size the writer produces is composed.
  write_gif(path, {frame, frame, frame, frame});
  EXPECT_EQ(slgp::render::read_gif_frames(path).size(), 4u);
}

// A frame descriptor far larger than the screen is refused from the descriptor, before giflib
// decodes (and allocates) its 65535 x 32767 pixels.
TEST(RenderGif, AFrameLargerThanTheScreenIsRefusedBeforeItsPixels) {
  TempDir dir;
  const std::string path = dir.file("descriptor.gif");
  GifBytes gif(2, 2, {kWhite, kInk});
  gif.frame({0, 0, 2, 2}, {0, 1, 1, 0});
  std::vector<char> bytes = gif.finish();
  bytes.pop_back();  // the trailer: a second frame's descriptor and the start of its pixels follow
  for (const int byte : {0x2C, 0, 0, 0, 0, 0xFF, 0xFF, 0xFF, 0x7F, 0, 2, 255}) bytes.push_back(static_cast<char>(byte));
  bytes.resize(bytes.size() + 255, '\x55');
  put_bytes(path, bytes);
  expect_error_naming([&] { slgp::render::read_gif_info(path); }, path, "frame 1 at (0, 0) size 65535x32767 is not inside the 2x2 screen");
  expect_error_naming([&] { slgp::render::read_gif_frames(path); }, path, "is not inside the 2x2 screen");
}

// More than 256 colours: the median cut stays close, and the flat inks among them stay exact.
TEST(RenderGif, AGradientStaysCloseAndFlatInksStayExact) {
  TempDir dir;
  const std::string path = dir.file("gradient.gif");
  Image gradient(256, 64);
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 256; ++x) gradient.set(x, y, {static_cast<uint8_t>(x), static_cast<uint8_t>(y * 4), 96, 255});
  }
  const Rgba inks[] = {kInk, kBlue, kRed, kGreen, Rgba::hex(0xE0B000)};
  for (int i = 0; i < 5; ++i) fill_rect(gradient, 10 + 40 * i, 20, 30, 20, inks[i]);
  GifWriter writer(path, 256, 64, {&gradient});
  EXPECT_EQ(writer.palette_size(), 256);
  writer.add_frame(gradient);
  writer.finish();
  const Image read = slgp::render::read_gif_frames(path).at(0);
  const slgp::render::ImageDifference difference = slgp::render::compare_images(read, gradient, 0);
  EXPECT_LE(difference.mean_channel_difference, kGradientMaxMeanError);
  EXPECT_LE(difference.max_channel_difference, kGradientMaxChannelError);
  for (int i = 0; i < 5; ++i) {
    for (int y = 20; y < 40; ++y) {
      for (int x = 10 + 40 * i; x < 40 + 40 * i; ++x) ASSERT_EQ(read.at(x, y), inks[i]) << x << "," << y;
    }
  }
}

// The frames as stb_image's GIF decoder composes them, and each frame's delay in 1/100 s.
std::vector<Image> stb_gif_frames(const std::string& path, std::vector<int>& delays_cs) {
  const std::vector<char> bytes = file_bytes(path);
  int* delays_ms = nullptr;
  int width = 0, height = 0, count = 0, channels = 0;
  stbi_uc* pixels = stbi_load_gif_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()),
                                              static_cast<int>(bytes.size()), &delays_ms, &width, &height, &count,
                                              &channels, 4);
  std::vector<Image> frames;
  if (!pixels) return frames;
  for (int i = 0; i < count; ++i) {
    Image frame;
    frame.width = width, frame.height = height;
    const size_t size = static_cast<size_t>(width) * height * 4;
    frame.rgba.assign(pixels + i * size, pixels + (i + 1) * size);
    frames.push_back(std::move(frame));
    delays_cs.push_back(delays_ms[i] / 10);
  }
  stbi_image_free(pixels);
  stbi_image_free(delays_ms);
  return frames;
}

// Another implementation reads the delta frames, their transparent pixels and delays the same way.
TEST(RenderGif, AnotherDecoderReadsTheSameAnimation) {
  TempDir dir;
  const std::string path = dir.file("stb.gif");
  std::vector<Image> frames;
  for (int step = 0; step < 5; ++step) frames.push_back(figure_frame(48, 32, step % 3));
  // 252 more colours (the palette is full), then the figure again: a whole-frame delta.
  Image all(48, 32);
  for (int i = 0; i < 48 * 32; ++i) all.set(i % 48, i / 48, {static_cast<uint8_t>(i % 252), 40, 200, 255});
  frames.push_back(all);
  frames.push_back(frames.front());
  std::vector<const Image*> sample = {&frames.front(), &all};
  GifWriter writer(path, 48, 32, sample, {.delay_cs = 3});
  for (const Image& frame : frames) writer.add_frame(frame);
  writer.finish();
  std::vector<int> delays_cs;
  const std::vector<Image> read = stb_gif_frames(path, delays_cs);
  ASSERT_FALSE(read.empty()) << stbi_failure_reason();
  EXPECT_EQ(writer.palette_size(), 256);
  expect_same_frames(read, frames);
  expect_same_frames(slgp::render::read_gif_frames(path), frames);
  EXPECT_EQ(delays_cs, std::vector<int>(frames.size(), 3));
}

TEST(RenderGif, TransparentPixelsBecomeTheBackground) {
  TempDir dir;
  const std::string path = dir.file("alpha.gif");
  Image frame = figure_frame(20, 20, 0);
  fill_rect(frame, 14, 14, 3, 3, {10, 200, 30, 0});
  write_gif(path, {frame});
  const Image read = slgp::render::read_gif_frames(path).at(0);
  EXPECT_EQ(read.at(15, 15), kWhite);
  EXPECT_EQ(read.at(7, 7), kBlue);
}

}  // namespace
