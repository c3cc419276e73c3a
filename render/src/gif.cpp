#include "slgp/render/gif.h"

#include <gif_lib.h>

#include <algorithm>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>

#include "gif_palette.h"
#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"

namespace slgp::render {
namespace {

// The reader refuses larger screens: a damaged header must not make it allocate gigabytes.
constexpr int kGifMaxReadSide = 4 * kGifMaxSide;

const char* gif_error_text(int code) {
  const char* text = GifErrorString(code);
  return text ? text : "unknown giflib error";
}

// The smallest power of two >= count (at least 2): the size of a GIF colour map.
int color_map_size(int count) {
  int size = 2;
  while (size < count) size *= 2;
  return size;
}

struct ColorMapDeleter {
  void operator()(ColorMapObject* map) const { GifFreeMapObject(map); }
};

void check_writer_arguments(const std::string& path, int width, int height,
                            const std::vector<const Image*>& palette_frames, const GifOptions& options) {
  const auto refuse = [&](const std::string& problem) {
    throw Error(fmt::format("cannot write GIF '{}': {}", path, problem));
  };
  if (width < 1 || width > kGifMaxSide || height < 1 || height > kGifMaxSide) {
    refuse(fmt::format("size {}x{} is outside 1..{} pixels a side", width, height, kGifMaxSide));
  }
  if (options.delay_cs < 1 || options.delay_cs > kGifMaxDelayCs) {
    refuse(fmt::format("frame delay {} cs is outside 1..{}", options.delay_cs, kGifMaxDelayCs));
  }
  if (options.loop_count < 0 || options.loop_count > kGifMaxLoopCount) {
    refuse(fmt::format("loop count {} is outside 0..{} (0 loops forever)", options.loop_count, kGifMaxLoopCount));
  }
  if (palette_frames.empty()) refuse("no frame to choose the palette from (give at least one sample frame)");
  for (size_t i = 0; i < palette_frames.size(); ++i) {
    const Image* frame = palette_frames[i];
    if (!frame || frame->width != width || frame->height != height ||
        frame->rgba.size() != static_cast<size_t>(width) * height * 4) {
      refuse(fmt::format("palette frame {} is {}, not {}x{} like the animation", i,
                         frame ? fmt::format("{}x{}", frame->width, frame->height) : std::string("missing"), width,
                         height));
    }
  }
}

}  // namespace

struct GifWriter::State {
  std::string path;
  int width = 0, height = 0;
  GifOptions options;
  std::unique_ptr<AtomicFileWriter> file;
  GifFileType* gif = nullptr;
  std::string write_error;  // what the first failed write said (giflib only knows "write failed")
  bool discard_writes = false;
  size_t bytes = 0;
  int frames = 0;
  bool finished = false, broken = false;
  detail::PaletteMapper mapper;
  int map_size = 2;                    // entries of the written colour map (a power of two)
  std::vector<uint8_t> previous_rgba;  // (height, width, 4) the last frame added
  std::vector<uint8_t> previous_indices;  // (height, width) its palette indices
  std::vector<uint8_t> rect_indices;      // scratch: the changed rectangle's new indices
  std::vector<uint8_t> frame_pixels;      // scratch: the indices handed to giflib (it masks them in place)

  explicit State(std::vector<uint32_t> palette) : mapper(std::move(palette)) {}
  // Also runs when the constructor throws: frees giflib's state and removes the temporary unless
  // finish() renamed it.
  ~State() {
    if (gif) {
      discard_writes = true;  // the trailer of an abandoned file goes nowhere
      EGifCloseFile(gif, nullptr);
    }
    file.reset();
  }
  State(const State&) = delete;
  State& operator=(const State&) = delete;

  // giflib's OutputFunc: never lets an exception cross giflib's C frames.
  static int write_bytes(GifFileType* gif, const GifByteType* data, int size) {
    State& state = *static_cast<State*>(gif->UserData);
    if (state.discard_writes) return size;
    try {
      state.file->write_bytes(data, static_cast<size_t>(size));
      state.bytes += static_cast<size_t>(size);
      return size;
    } catch (const std::exception& e) {
      if (state.write_error.empty()) state.write_error = e.what();
      return 0;
    }
  }

  void check(int result, const char* what) {
    if (result == GIF_OK && write_error.empty()) return;
    broken = true;
    const std::string reason = write_error.empty() ? gif_error_text(gif->Error) : write_error;
    throw Error(fmt::format("cannot write GIF '{}': {} failed: {}", path, what, reason));
  }

  void put_header();
  void put_frame(const GifFrameRect& rect, int transparent);
  void add_first_frame(const Image& frame);
  GifFrameRect changed_rgba_rect(const Image& frame) const;
  int transparent_index(const bool (&used)[256]) const;
  void add_delta_frame(const Image& frame);
};

void GifWriter::State::put_header() {
  const std::vector<uint32_t>& palette = mapper.palette();
  map_size = color_map_size(static_cast<int>(palette.size()));
  std::vector<GifColorType> colors(static_cast<size_t>(map_size), GifColorType{0, 0, 0});
  for (size_t i = 0; i < palette.size(); ++i) {
    colors[i] = {static_cast<GifByteType>(palette[i]), static_cast<GifByteType>(palette[i] >> 8),
                 static_cast<GifByteType>(palette[i] >> 16)};
  }
  const std::unique_ptr<ColorMapObject, ColorMapDeleter> color_map(GifMakeMapObject(map_size, colors.data()));
  if (!color_map) throw Error(fmt::format("cannot write GIF '{}': out of memory for the colour map", path));
  EGifSetGifVersion(gif, true);  // GIF89a: graphics control and application extensions
  check(EGifPutScreenDesc(gif, width, height, 8, 0, color_map.get()), "the screen descriptor");
  // NETSCAPE2.0 application extension: sub-block 1 holds the loop count (little-endian).
  const GifByteType loop[3] = {1, static_cast<GifByteType>(options.loop_count & 0xFF),
                               static_cast<GifByteType>(options.loop_count >> 8)};
  check(EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE), "the loop extension");
  check(EGifPutExtensionBlock(gif, 11, "NETSCAPE2.0"), "the loop extension");
  check(EGifPutExtensionBlock(gif, 3, loop), "the loop extension");
  check(EGifPutExtensionTrailer(gif), "the loop extension");
}

// Writes frame_pixels (rect.width x rect.height indices) at `rect`; `transparent` is an index or
// NO_TRANSPARENT_COLOR.
void GifWriter::State::put_frame(const GifFrameRect& rect, int transparent) {
  GraphicsControlBlock control;
  control.DisposalMode = DISPOSE_DO_NOT;
  control.UserInputFlag = false;
  control.DelayTime = options.delay_cs;
  control.TransparentColor = transparent;
  GifByteType extension[4];
  EGifGCBToExtension(&control, extension);
  check(EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, extension), "a frame's control block");
  check(EGifPutImageDesc(gif, rect.left, rect.top, rect.width, rect.height, false, nullptr),
        "a frame's image descriptor");
  check(EGifPutLine(gif, frame_pixels.data(), rect.width * rect.height), "a frame's pixels");
}

void GifWriter::State::add_first_frame(const Image& frame) {
  const int pixels = width * height;
  mapper.map_pixels(frame.rgba.data(), pixels, previous_indices.data());
  previous_rgba = frame.rgba;
  frame_pixels.assign(previous_indices.begin(), previous_indices.end());
  put_frame({0, 0, width, height}, NO_TRANSPARENT_COLOR);
}

// The transparent index of a delta frame: a padding entry of the colour map when there is one, else
// any index no changed pixel uses; none (the rectangle is written whole) when every index is used.
int GifWriter::State::transparent_index(const bool (&used)[256]) const {
  if (static_cast<int>(mapper.palette().size()) < map_size) return map_size - 1;
  for (int i = 0; i < map_size; ++i) {
    if (!used[i]) return i;
  }
  return NO_TRANSPARENT_COLOR;
}

// The bounding rectangle of the pixels whose RGBA differs from previous_rgba (width 0: none):
// rows by memcmp, columns from both ends of each changed row.
GifFrameRect GifWriter::State::changed_rgba_rect(const Image& frame) const {
  const size_t row_bytes = static_cast<size_t>(width) * 4;
  int top = -1, bottom = -1, left = width, right = -1;
  for (int y = 0; y < height; ++y) {
    const uint8_t* now = &frame.rgba[y * row_bytes];
    const uint8_t* before = &previous_rgba[y * row_bytes];
    if (std::memcmp(now, before, row_bytes) == 0) continue;
    if (top < 0) top = y;
    bottom = y;
    int first = 0, last = width - 1;
    while (std::memcmp(now + first * 4, before + first * 4, 4) == 0) ++first;
    while (std::memcmp(now + last * 4, before + last * 4, 4) == 0) --last;
    left = std::min(left, first), right = std::max(right, last);
  }
  if (top < 0) return {0, 0, 0, 0};
  return {left, top, right - left + 1, bottom - top + 1};
}

void GifWriter::State::add_delta_frame(const Image& frame) {
  // 1. The rectangle of pixels whose RGBA changed.
  const GifFrameRect changed = changed_rgba_rect(frame);
  const GifFrameRect unchanged_rect{0, 0, 1, 1};
  if (changed.width == 0) {
    frame_pixels.assign(1, 0);
    put_frame(unchanged_rect, 0);
    return;
  }
  const int left = changed.left, top = changed.top, rect_width = changed.width, rect_height = changed.height;
  // 2. Map it, and shrink it to the pixels whose palette index changed; note the indices they use.
  rect_indices.resize(static_cast<size_t>(rect_width) * rect_height);
  bool used[256] = {};
  int index_top = rect_height, index_bottom = -1, index_left = rect_width, index_right = -1;
  for (int y = 0; y < rect_height; ++y) {
    uint8_t* mapped = &rect_indices[static_cast<size_t>(y) * rect_width];
    const size_t offset = static_cast<size_t>(top + y) * width + left;
    mapper.map_pixels(&frame.rgba[offset * 4], rect_width, mapped);
    const uint8_t* before = &previous_indices[offset];
    for (int x = 0; x < rect_width; ++x) {
      if (mapped[x] == before[x]) continue;
      used[mapped[x]] = true;
      index_top = std::min(index_top, y), index_bottom = y;
      index_left = std::min(index_left, x), index_right = std::max(index_right, x);
    }
  }
  const size_t row_bytes = static_cast<size_t>(width) * 4;
  std::memcpy(&previous_rgba[top * row_bytes], &frame.rgba[top * row_bytes], rect_height * row_bytes);
  if (index_bottom < 0) {
    frame_pixels.assign(1, 0);
    put_frame(unchanged_rect, 0);
    return;
  }
  // 3. Unchanged pixels in the rectangle become the transparent index.
  const int transparent = transparent_index(used);
  const GifFrameRect rect{left + index_left, top + index_top, index_right - index_left + 1,
                          index_bottom - index_top + 1};
  frame_pixels.resize(static_cast<size_t>(rect.width) * rect.height);
  for (int y = 0; y < rect.height; ++y) {
    const uint8_t* mapped = &rect_indices[static_cast<size_t>(index_top + y) * rect_width + index_left];
    uint8_t* before = &previous_indices[static_cast<size_t>(rect.top + y) * width + rect.left];
    uint8_t* out = &frame_pixels[static_cast<size_t>(y) * rect.width];
    for (int x = 0; x < rect.width; ++x) {
      out[x] = (transparent >= 0 && mapped[x] == before[x]) ? static_cast<uint8_t>(transparent) : mapped[x];
    }
    std::memcpy(before, mapped, static_cast<size_t>(rect.width));
  }
  put_frame(rect, transparent);
}

GifWriter::GifWriter(const std::string& path, int width, int height, const std::vector<const Image*>& palette_frames,
                     const GifOptions& options) {
  check_writer_arguments(path, width, height, palette_frames, options);
  state_ = std::make_unique<State>(detail::choose_gif_palette(palette_frames));
  State& s = *state_;
  s.path = path, s.width = width, s.height = height, s.options = options;
  s.previous_indices.resize(static_cast<size_t>(width) * height);
  try {
    s.file = std::make_unique<AtomicFileWriter>(path);
  } catch (const Error& e) {
    throw Error(fmt::format("cannot write GIF '{}': {} (check that the folder exists or can be created and is writable)",
                            path, e.what()));
  }
  int error = 0;
  s.gif = EGifOpen(&s, &State::write_bytes, &error);
  if (!s.gif) throw Error(fmt::format("cannot write GIF '{}': {}", path, gif_error_text(error)));
  s.put_header();
}

GifWriter::~GifWriter() = default;

void GifWriter::add_frame(const Image& frame) {
  State& s = *state_;
  if (s.finished) throw Error(fmt::format("cannot add a frame to GIF '{}': the file is already finished", s.path));
  if (s.broken) throw Error(fmt::format("cannot add a frame to GIF '{}': an earlier write failed", s.path));
  if (frame.width != s.width || frame.height != s.height ||
      frame.rgba.size() != static_cast<size_t>(s.width) * s.height * 4) {
    throw Error(fmt::format("cannot add a {}x{} frame to GIF '{}': the animation is {}x{}", frame.width, frame.height,
                            s.path, s.width, s.height));
  }
  if (s.frames == 0) {
    s.add_first_frame(frame);
  } else {
    s.add_delta_frame(frame);
  }
  ++s.frames;
}

void GifWriter::finish() {
  State& s = *state_;
  if (s.finished) throw Error(fmt::format("GIF '{}' is already finished", s.path));
  if (s.broken) throw Error(fmt::format("cannot finish GIF '{}': an earlier write failed", s.path));
  if (s.frames == 0) throw Error(fmt::format("cannot finish GIF '{}': no frame was added", s.path));
  int error = 0;
  GifFileType* gif = s.gif;
  s.gif = nullptr;  // EGifCloseFile frees it, whatever it returns
  const int result = EGifCloseFile(gif, &error);
  s.broken = true;  // until the rename succeeds
  if (result != GIF_OK || !s.write_error.empty()) {
    throw Error(fmt::format("cannot write GIF '{}': closing failed: {}", s.path,
                            s.write_error.empty() ? gif_error_text(error) : s.write_error));
  }
  try {
    s.file->commit();
  } catch (const Error& e) {
    throw Error(fmt::format("cannot write GIF '{}': {}", s.path, e.what()));
  }
  s.broken = false;
  s.finished = true;
}

int GifWriter::frames() const { return state_->frames; }
size_t GifWriter::bytes_written() const { return state_->bytes; }
int GifWriter::palette_size() const { return static_cast<int>(state_->mapper.palette().size()); }
const std::string& GifWriter::path() const { return state_->path; }

// ---- Reading -------------------------------------------------------------------------------------

namespace {

struct GifFileCloser {
  void operator()(GifFileType* gif) const { DGifCloseFile(gif, nullptr); }
};
using GifHandle = std::unique_ptr<GifFileType, GifFileCloser>;

// The whole file decoded by DGifSlurp, its frames checked to lie inside the screen and to have a
// colour map and raster.
GifHandle read_whole_gif(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw Error(fmt::format("cannot read GIF '{}': {}", path,
                            std::filesystem::exists(path, ec) ? "not a regular file" : "no such file"));
  }
  int error = 0;
  GifHandle gif(DGifOpenFileName(path.c_str(), &error));
  if (!gif) throw Error(fmt::format("cannot read GIF '{}': {}", path, gif_error_text(error)));
  if (DGifSlurp(gif.get()) != GIF_OK) {
    throw Error(fmt::format("cannot read GIF '{}': {} (the file is truncated or damaged)", path,
                            gif_error_text(gif->Error)));
  }
  const auto corrupt = [&](const std::string& problem) {
    throw Error(fmt::format("cannot read GIF '{}': {} (the file is damaged)", path, problem));
  };
  if (gif->SWidth < 1 || gif->SHeight < 1 || gif->SWidth > kGifMaxReadSide || gif->SHeight > kGifMaxReadSide) {
    corrupt(fmt::format("screen size {}x{} (this reader takes 1..{} a side)", gif->SWidth, gif->SHeight,
                        kGifMaxReadSide));
  }
  if (gif->ImageCount < 1) corrupt("no frame");
  for (int i = 0; i < gif->ImageCount; ++i) {
    const GifImageDesc& desc = gif->SavedImages[i].ImageDesc;
    if (desc.Left < 0 || desc.Top < 0 || desc.Width < 1 || desc.Height < 1 || desc.Left + desc.Width > gif->SWidth ||
        desc.Top + desc.Height > gif->SHeight) {
      corrupt(fmt::format("frame {} at ({}, {}) size {}x{} is not inside the {}x{} screen", i, desc.Left, desc.Top,
                          desc.Width, desc.Height, gif->SWidth, gif->SHeight));
    }
    if (!desc.ColorMap && !gif->SColorMap) corrupt(fmt::format("frame {} has no colour map", i));
    if (!gif->SavedImages[i].RasterBits) corrupt(fmt::format("frame {} has no pixels", i));
  }
  return gif;
}

// The NETSCAPE2.0 loop count among `blocks`, or -1.
int loop_count_in(const ExtensionBlock* blocks, int count) {
  for (int i = 0; i + 1 < count; ++i) {
    const ExtensionBlock& app = blocks[i];
    const ExtensionBlock& data = blocks[i + 1];
    if (app.Function == APPLICATION_EXT_FUNC_CODE && app.ByteCount == 11 &&
        std::memcmp(app.Bytes, "NETSCAPE2.0", 11) == 0 && data.Function == CONTINUE_EXT_FUNC_CODE &&
        data.ByteCount >= 3 && data.Bytes[0] == 1) {
      return data.Bytes[1] | data.Bytes[2] << 8;
    }
  }
  return -1;
}

GraphicsControlBlock control_block(GifFileType* gif, int frame) {
  GraphicsControlBlock control;
  control.DisposalMode = DISPOSAL_UNSPECIFIED;
  control.UserInputFlag = false;
  control.DelayTime = 0;
  control.TransparentColor = NO_TRANSPARENT_COLOR;
  DGifSavedExtensionToGCB(gif, frame, &control);  // leaves the defaults when the frame has none
  return control;
}

}  // namespace

GifInfo read_gif_info(const std::string& path) {
  const GifHandle gif = read_whole_gif(path);
  GifInfo info;
  info.width = gif->SWidth, info.height = gif->SHeight, info.frames = gif->ImageCount;
  info.palette_size = gif->SColorMap ? gif->SColorMap->ColorCount : 0;
  for (int i = 0; i < gif->ImageCount; ++i) {
    const SavedImage& image = gif->SavedImages[i];
    info.delays_cs.push_back(control_block(gif.get(), i).DelayTime);
    info.rects.push_back({image.ImageDesc.Left, image.ImageDesc.Top, image.ImageDesc.Width, image.ImageDesc.Height});
    if (info.loop_count < 0) info.loop_count = loop_count_in(image.ExtensionBlocks, image.ExtensionBlockCount);
  }
  if (info.loop_count < 0) info.loop_count = loop_count_in(gif->ExtensionBlocks, gif->ExtensionBlockCount);
  return info;
}

std::vector<Image> read_gif_frames(const std::string& path) {
  const GifHandle gif = read_whole_gif(path);
  std::vector<Image> frames;
  Image canvas(gif->SWidth, gif->SHeight, {0, 0, 0, 0});
  for (int i = 0; i < gif->ImageCount; ++i) {
    const SavedImage& image = gif->SavedImages[i];
    const GifImageDesc& desc = image.ImageDesc;
    const ColorMapObject* map = desc.ColorMap ? desc.ColorMap : gif->SColorMap;
    const GraphicsControlBlock control = control_block(gif.get(), i);
    const Image before = control.DisposalMode == DISPOSE_PREVIOUS ? canvas : Image();
    for (int y = 0; y < desc.Height; ++y) {
      for (int x = 0; x < desc.Width; ++x) {
        const int index = image.RasterBits[static_cast<size_t>(y) * desc.Width + x];
        if (index == control.TransparentColor) continue;
        if (index >= map->ColorCount) {
          throw Error(fmt::format("cannot read GIF '{}': frame {} uses colour {} of a {}-colour map (the file is damaged)",
                                  path, i, index, map->ColorCount));
        }
        const GifColorType& color = map->Colors[index];
        canvas.set(desc.Left + x, desc.Top + y, {color.Red, color.Green, color.Blue, 255});
      }
    }
    frames.push_back(canvas);
    if (control.DisposalMode == DISPOSE_BACKGROUND) {
      for (int y = 0; y < desc.Height; ++y) {
        for (int x = 0; x < desc.Width; ++x) canvas.set(desc.Left + x, desc.Top + y, {0, 0, 0, 0});
      }
    } else if (control.DisposalMode == DISPOSE_PREVIOUS) {
      canvas = before;
    }
  }
  return frames;
}

}  // namespace slgp::render
