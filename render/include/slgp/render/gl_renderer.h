// The GL backend: rasterises a Scene off-screen with OpenGL ES 3 through EGL
// and reads it back as an Image. It opens an EGL display itself, trying in
// order the EGL device platform (a GPU, e.g. NVIDIA's), Mesa's surfaceless
// platform (llvmpipe on machines without a GPU) and the default display;
// SLGP_EGL_PLATFORM=device|surfaceless|default forces one. Multisampled
// (4x) rendering antialiases edges; everything in a scene is drawn from one
// vertex buffer in a handful of draw calls. Every EGL and GL call is checked,
// and failures throw slgp::Error naming the call and its error code.
//
// A Renderer owns an EGL context and must be used from one thread at a time;
// it makes its context current on that thread when it renders.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "slgp/engine/error.h"
#include "slgp/render/image.h"
#include "slgp/render/scene.h"

namespace slgp::render {

struct RendererOptions {
  int samples = 4;       // MSAA samples (clamped to what the driver offers; 1 disables)
  std::string platform;  // "", "auto", "device", "surfaceless" or "default"; empty: $SLGP_EGL_PLATFORM or auto
};

// What the renderer runs on, for reports and `--json`.
struct RendererInfo {
  std::string platform;     // e.g. "surfaceless (Mesa)", "device (/dev/dri/renderD128)"
  std::string egl_vendor;   // e.g. "Mesa Project", "NVIDIA"
  std::string gl_renderer;  // e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string gl_version;
  int samples = 1;
  int max_size = 0;  // largest figure side in pixels
};

// Thrown when no EGL display can be opened: there is nothing to render with on
// this machine (as opposed to a failure while rendering). Tests skip on it.
class DisplayUnavailable : public Error {
 public:
  using Error::Error;
};

class Renderer {
 public:
  // Opens an EGL display and a GLES 3 context; throws DisplayUnavailable saying
  // which platforms were tried, their errors, and what to install.
  explicit Renderer(const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // The scene's pixels (row 0 at the top; straight alpha, opaque when the
  // background is).
  Image render(const Scene& scene);
  // Renders and writes a PNG atomically.
  void render_png(const Scene& scene, const std::string& path);
  const RendererInfo& info() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Tries to open (and closes again) a rendering context: nullopt when figures
// can be rendered here, otherwise the error message the Renderer would throw.
std::optional<std::string> renderer_unavailable_reason(const RendererOptions& options = {});

}  // namespace slgp::render
