#include "slgp/render/gif.h"

#include <gif_lib.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "gif_palette.h"
#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"

namespace slgp::render {
namespace {

// The reader refuses larger screens (it decodes a frame row by row, so this bounds its row buffer;
// read_gif_frames' canvas is bounded by kGifMaxComposedBytes below).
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

// read_gif_frames composes every frame as a whole screen of RGBA, so its output grows with
// frames x screen, not with the file: 1x1 delta frames cost a few bytes each. It refuses files
// whose frames would take more than this (a damaged header must not make it allocate gigabytes);
// 436 frames of 640x480, 8 of 4096x4096. read_gif_info keeps no pixels and has no such limit.
constexpr size_t kGifMaxComposedBytes = size_t{512} << 20;

struct GifFileCloser {
  void operator()(GifFileType* gif) const { DGifCloseFile(gif, nullptr); }
};
using GifHandle = std::unique_ptr<GifFileType, GifFileCloser>;

// One frame as the decoder hands it over: its rectangle (inside the screen), its colour map (the
// local one, else the global one) and the graphics control block before it (defaults if none).
struct GifFrameHeader {
  int index = 0;
  GifFrameRect rect;
  const ColorMapObject* map = nullptr;
  GraphicsControlBlock control;
};

// What is done with the decoded frames: nothing (read_gif_info) or composing them (read_gif_frames).
class GifFrameSink {
 public:
  virtual ~GifFrameSink() = default;
  virtual void begin_screen(int /*width*/, int /*height*/) {}
  virtual void begin_frame(const GifFrameHeader&) {}
  // Row `y` of the frame (0 = its top row): rect.width colour indices.
  virtual void frame_row(const GifFrameHeader&, int /*y*/, const GifPixelType* /*indices*/) {}
  virtual void end_frame(const GifFrameHeader&) {}
};

GraphicsControlBlock default_control_block() {
  GraphicsControlBlock control;
  control.DisposalMode = DISPOSAL_UNSPECIFIED;
  control.UserInputFlag = false;
  control.DelayTime = 0;
  control.TransparentColor = NO_TRANSPARENT_COLOR;
  return control;
}

// Decodes the frame giflib has just read the descriptor of, row by row into `sink` (interlaced
// frames in their four passes), so no frame is ever held whole.
void decode_frame_rows(GifFileType* gif, const GifFrameHeader& frame, GifFrameSink& sink,
                       std::vector<GifPixelType>& row, const std::function<void()>& giflib_failed,
                       const std::function<void(const std::string&)>& corrupt) {
  const int width = frame.rect.width, height = frame.rect.height;
  const int transparent = frame.control.TransparentColor;
  const auto decode_row = [&](int y) {
    if (DGifGetLine(gif, row.data(), width) == GIF_ERROR) giflib_failed();
    // A colour past the frame's map is damage, whether or not the frames are composed.
    for (int x = 0; x < width; ++x) {
      const int index = row[static_cast<size_t>(x)];
      if (index != transparent && index >= frame.map->ColorCount) {
        corrupt(fmt::format("frame {} uses colour {} of a {}-colour map", frame.index, index, frame.map->ColorCount));
      }
    }
    sink.frame_row(frame, y, row.data());
  };
  if (gif->Image.Interlace) {
    constexpr int kPassStart[] = {0, 4, 2, 1}, kPassStep[] = {8, 8, 4, 2};
    for (int pass = 0; pass < 4; ++pass) {
      for (int y = kPassStart[pass]; y < height; y += kPassStep[pass]) decode_row(y);
    }
  } else {
    for (int y = 0; y < height; ++y) decode_row(y);
  }
}

// Walks the whole file record by record (every frame is decoded, so a damaged file is refused).
// The screen and each frame's descriptor are checked before any of its pixels are decoded: a
// frame must lie inside the screen and have a colour map. Returns the file's GifInfo.
GifInfo decode_gif(const std::string& path, GifFrameSink& sink) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw Error(fmt::format("cannot read GIF '{}': {}", path,
                            std::filesystem::exists(path, ec) ? "not a regular file" : "no such file"));
  }
  int error = 0;
  GifHandle handle(DGifOpenFileName(path.c_str(), &error));
  if (!handle) throw Error(fmt::format("cannot read GIF '{}': {}", path, gif_error_text(error)));
  GifFileType* gif = handle.get();
  const std::function<void()> giflib_failed = [&] {
    throw Error(fmt::format("cannot read GIF '{}': {} (the file is truncated or damaged)", path,
                            gif_error_text(gif->Error)));
  };
  const auto corrupt = [&](const std::string& problem) {
    throw Error(fmt::format("cannot read GIF '{}': {} (the file is damaged)", path, problem));
  };
  if (gif->SWidth < 1 || gif->SHeight < 1 || gif->SWidth > kGifMaxReadSide || gif->SHeight > kGifMaxReadSide) {
    corrupt(fmt::format("screen size {}x{} (this reader takes 1..{} a side)", gif->SWidth, gif->SHeight,
                        kGifMaxReadSide));
  }
  sink.begin_screen(gif->SWidth, gif->SHeight);
  GifInfo info;
  info.width = gif->SWidth, info.height = gif->SHeight;
  info.palette_size = gif->SColorMap ? gif->SColorMap->ColorCount : 0;
  std::vector<GifPixelType> row(static_cast<size_t>(gif->SWidth));  // a frame is at most the screen's width
  GraphicsControlBlock control = default_control_block();
  bool frame_has_control = false;  // the first graphics control block before a frame is its own
  GifRecordType type = UNDEFINED_RECORD_TYPE;
  do {
    if (DGifGetRecordType(gif, &type) == GIF_ERROR) giflib_failed();
    if (type == IMAGE_DESC_RECORD_TYPE) {
      if (DGifGetImageDesc(gif) == GIF_ERROR) giflib_failed();
      const GifImageDesc& desc = gif->Image;
      const int index = info.frames;
      if (desc.Left < 0 || desc.Top < 0 || desc.Width < 1 || desc.Height < 1 || desc.Left + desc.Width > gif->SWidth ||
          desc.Top + desc.Height > gif->SHeight) {
        corrupt(fmt::format("frame {} at ({}, {}) size {}x{} is not inside the {}x{} screen", index, desc.Left,
                            desc.Top, desc.Width, desc.Height, gif->SWidth, gif->SHeight));
      }
      const ColorMapObject* map = desc.ColorMap ? desc.ColorMap : gif->SColorMap;
      if (!map) corrupt(fmt::format("frame {} has no colour map", index));
      const GifFrameHeader frame{index, {desc.Left, desc.Top, desc.Width, desc.Height}, map, control};
      sink.begin_frame(frame);
      decode_frame_rows(gif, frame, sink, row, giflib_failed, corrupt);
      sink.end_frame(frame);
      ++info.frames;
      info.delays_cs.push_back(control.DelayTime);
      info.rects.push_back(frame.rect);
      control = default_control_block();
      frame_has_control = false;
    } else if (type == EXTENSION_RECORD_TYPE) {
      // data[0] is a sub-block's length, data + 1 its bytes; null after the last sub-block.
      int function = 0;
      GifByteType* data = nullptr;
      if (DGifGetExtension(gif, &function, &data) == GIF_ERROR) giflib_failed();
      if (data && function == GRAPHICS_EXT_FUNC_CODE && !frame_has_control) {
        frame_has_control = true;
        DGifExtensionToGCB(data[0], data + 1, &control);  // leaves the defaults when the block is malformed
      }
      const bool netscape = data && function == APPLICATION_EXT_FUNC_CODE && data[0] == 11 &&
                            std::memcmp(data + 1, "NETSCAPE2.0", 11) == 0;
      for (bool first = true; data; first = false) {
        if (DGifGetExtensionNext(gif, &data) == GIF_ERROR) giflib_failed();
        // The loop count: the first NETSCAPE2.0 block's first sub-block, id 1 and a 16-bit count.
        if (netscape && first && data && data[0] >= 3 && data[1] == 1 && info.loop_count < 0) {
          info.loop_count = data[2] | data[3] << 8;
        }
      }
    }
  } while (type != TERMINATE_RECORD_TYPE);
  if (info.frames < 1) corrupt("no frame");
  return info;
}

// Composes each frame over the previous ones (disposal modes honoured), within kGifMaxComposedBytes.
class GifComposer : public GifFrameSink {
 public:
  explicit GifComposer(const std::string& path) : path_(path) {}

  void begin_screen(int width, int height) override { width_ = width, height_ = height; }
  // Refuses the file before the frame that would pass the limit; the canvas is allocated on the
  // first frame, and kept before a frame that restores it.
  void begin_frame(const GifFrameHeader& frame) override {
    const size_t frame_bytes = static_cast<size_t>(width_) * static_cast<size_t>(height_) * 4;
    const size_t composed_bytes = (frames_.size() + 1) * frame_bytes;
    if (composed_bytes > kGifMaxComposedBytes) {
      throw Error(fmt::format("cannot read GIF '{}': frame {} of the {}x{} screen would take the frames composed to "
                              "{} MiB of RGBA, past read_gif_frames' limit of {} MiB (read_gif_info reads any length)",
                              path_, frame.index, width_, height_, composed_bytes >> 20, kGifMaxComposedBytes >> 20));
    }
    if (canvas_.empty()) {
      // Transparent black is all zero bytes: one memset, not a loop over the pixels.
      canvas_.width = width_, canvas_.height = height_;
      canvas_.rgba.assign(frame_bytes, 0);
    }
    if (frame.control.DisposalMode == DISPOSE_PREVIOUS) before_ = canvas_;
  }
  void frame_row(const GifFrameHeader& frame, int y, const GifPixelType* indices) override {
    const int transparent = frame.control.TransparentColor;
    for (int x = 0; x < frame.rect.width; ++x) {
      const int index = indices[x];
      if (index == transparent) continue;  // decode_frame_rows checked the index against the map
      const GifColorType& color = frame.map->Colors[index];
      canvas_.set(frame.rect.left + x, frame.rect.top + y, {color.Red, color.Green, color.Blue, 255});
    }
  }
  void end_frame(const GifFrameHeader& frame) override {
    frames_.push_back(canvas_);
    const GifFrameRect& r = frame.rect;
    if (frame.control.DisposalMode == DISPOSE_BACKGROUND) {
      for (int y = r.top; y < r.top + r.height; ++y) {
        for (int x = r.left; x < r.left + r.width; ++x) canvas_.set(x, y, {0, 0, 0, 0});
      }
    } else if (frame.control.DisposalMode == DISPOSE_PREVIOUS) {
      canvas_ = std::move(before_);
    }
  }

  std::vector<Image> take_frames() { return std::move(frames_); }

 private:
  const std::string& path_;
  int width_ = 0, height_ = 0;
  Image canvas_, before_;
  std::vector<Image> frames_;
};

}  // namespace

GifInfo read_gif_info(const std::string& path) {
  GifFrameSink nothing;
  return decode_gif(path, nothing);
}

std::vector<Image> read_gif_frames(const std::string& path) {
  GifComposer composer(path);
  decode_gif(path, composer);
  return composer.take_frames();
}

}  // namespace slgp::render
