// Private to the GL backend: an EGL display + GLES 3 context made current
// without a window (surfaceless where the display allows it, else a 1x1
// pbuffer), with the platform search described in gl_renderer.h.
#pragma once

#include <EGL/egl.h>

#include <string>

namespace slgp::render::egl {

const char* error_name(EGLint error);

class Context {
 public:
  // `platform`: "auto", "device", "surfaceless" or "default". Throws
  // slgp::Error listing every platform tried with its EGL error.
  explicit Context(const std::string& platform);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  void make_current();
  const std::string& platform() const { return platform_; }
  const std::string& vendor() const { return vendor_; }

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  EGLSurface surface_ = EGL_NO_SURFACE;
  std::string platform_, vendor_;
};

}  // namespace slgp::render::egl
