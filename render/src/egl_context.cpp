#include "egl_context.h"

#ifdef SLGP_SANITIZER_BUILD
#include <dlfcn.h>
#include <link.h>
#endif

#include <EGL/eglext.h>

#include <cstdlib>
#include <map>
#include <mutex>
#include <optional>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/render/gl_renderer.h"

namespace slgp::render::egl {
namespace {

constexpr int kMaxDevices = 16;

// EGL displays are process-wide: every eglGetPlatformDisplay call for the same
// platform and native display returns the same handle, and eglTerminate ends it
// for everyone. Contexts therefore share initialised displays through this
// reference count, and the last one out terminates.
struct DisplayUsers {
  std::mutex mutex;
  std::map<EGLDisplay, int> count;
};
DisplayUsers& display_users() {
  static DisplayUsers users;
  return users;
}

bool has_extension(const char* list, std::string_view name) {
  if (!list) return false;
  std::string_view all(list);
  size_t at = 0;
  while ((at = all.find(name, at)) != std::string_view::npos) {
    const bool starts = at == 0 || all[at - 1] == ' ';
    const bool ends = at + name.size() == all.size() || all[at + name.size()] == ' ';
    if (starts && ends) return true;
    at += name.size();
  }
  return false;
}

std::string last_error(const char* call) { return fmt::format("{} failed with {}", call, error_name(eglGetError())); }

// A display initialised (and counted) for this process.
struct OpenDisplay {
  EGLDisplay display = EGL_NO_DISPLAY;
  std::string description;
};

#ifdef SLGP_SANITIZER_BUILD
// Sanitizer builds only: marks every loaded library (the EGL and GL driver the
// display just loaded among them) as never unloaded, so that LeakSanitizer,
// which runs after the driver's libraries would have been closed, can still
// name them and tests/lsan.supp can ignore the driver's exit-time allocations.
void keep_driver_libraries_loaded() {
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void*) {
        if (info->dlpi_name && *info->dlpi_name) dlopen(info->dlpi_name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
        return 0;
      },
      nullptr);
}
#endif

bool initialize(EGLDisplay display, std::string& failure) {
  auto& users = display_users();
  std::lock_guard lock(users.mutex);
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor)) {
    failure = last_error("eglInitialize");
    return false;
  }
#ifdef SLGP_SANITIZER_BUILD
  keep_driver_libraries_loaded();
#endif
  ++users.count[display];
  return true;
}

void release(EGLDisplay display) {
  auto& users = display_users();
  std::lock_guard lock(users.mutex);
  auto it = users.count.find(display);
  if (it == users.count.end()) return;
  if (--it->second == 0) {
    users.count.erase(it);
#ifdef SLGP_SANITIZER_BUILD
    keep_driver_libraries_loaded();  // what the contexts loaded since initialize() too
#endif
    eglTerminate(display);
  }
}

struct Attempt {
  std::string platform;
  std::string failure;
};

std::optional<OpenDisplay> open_device(bool allow_software, std::string& failure) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_extension(client, "EGL_EXT_platform_device") || !has_extension(client, "EGL_EXT_device_enumeration")) {
    eglGetError();
    failure = "not offered by the EGL library (no EGL_EXT_platform_device / EGL_EXT_device_enumeration)";
    return std::nullopt;
  }
  auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  auto query_device_string =
      reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
  auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!query_devices || !query_device_string || !get_platform_display) {
    failure = "the EGL library lacks eglQueryDevicesEXT / eglGetPlatformDisplayEXT";
    return std::nullopt;
  }
  EGLDeviceEXT devices[kMaxDevices];
  EGLint count = 0;
  if (!query_devices(kMaxDevices, devices, &count)) {
    failure = last_error("eglQueryDevicesEXT");
    return std::nullopt;
  }
  // Hardware devices first; Mesa's software device only when allowed (surfaceless covers it).
  std::vector<EGLDeviceEXT> candidates;
  for (int pass = 0; pass < 2; ++pass) {
    for (EGLint k = 0; k < count; ++k) {
      const bool software = has_extension(query_device_string(devices[k], EGL_EXTENSIONS), "EGL_MESA_device_software");
      if ((pass == 0 && !software) || (pass == 1 && software && allow_software)) candidates.push_back(devices[k]);
    }
  }
  eglGetError();
  if (candidates.empty()) {
    failure = fmt::format("no GPU among {} EGL device{} (only Mesa's software rasteriser)", count, count == 1 ? "" : "s");
    return std::nullopt;
  }
  std::string failures;
  for (EGLDeviceEXT device : candidates) {
    const char* device_extensions = query_device_string(device, EGL_EXTENSIONS);
    std::string name = has_extension(device_extensions, "EGL_MESA_device_software") ? "software" : "GPU";
    if (has_extension(device_extensions, "EGL_EXT_device_drm")) {
      if (const char* file = query_device_string(device, EGL_DRM_DEVICE_FILE_EXT)) name = file;
    }
    eglGetError();
    EGLDisplay display = get_platform_display(EGL_PLATFORM_DEVICE_EXT, device, nullptr);
    if (display == EGL_NO_DISPLAY) {
      failures += fmt::format("{}{}: {}", failures.empty() ? "" : "; ", name, last_error("eglGetPlatformDisplayEXT"));
      continue;
    }
    std::string why;
    if (initialize(display, why)) return OpenDisplay{display, fmt::format("device ({})", name)};
    failures += fmt::format("{}{}: {}", failures.empty() ? "" : "; ", name, why);
  }
  failure = failures;
  return std::nullopt;
}

std::optional<OpenDisplay> open_surfaceless(std::string& failure) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_extension(client, "EGL_MESA_platform_surfaceless")) {
    eglGetError();
    failure = "not offered by the EGL library (no EGL_MESA_platform_surfaceless: Mesa's libegl-mesa0 is missing)";
    return std::nullopt;
  }
  auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!get_platform_display) {
    failure = "the EGL library lacks eglGetPlatformDisplayEXT";
    return std::nullopt;
  }
  EGLDisplay display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display == EGL_NO_DISPLAY) {
    failure = last_error("eglGetPlatformDisplayEXT");
    return std::nullopt;
  }
  if (!initialize(display, failure)) return std::nullopt;
  return OpenDisplay{display, "surfaceless (Mesa)"};
}

std::optional<OpenDisplay> open_default(std::string& failure) {
  EGLDisplay display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (display == EGL_NO_DISPLAY) {
    failure = last_error("eglGetDisplay");
    return std::nullopt;
  }
  if (!initialize(display, failure)) return std::nullopt;
  return OpenDisplay{display, "default display"};
}

std::string platform_title(std::string_view platform) {
  if (platform == "device") return "EGL device platform (a GPU via EGL_EXT_platform_device)";
  if (platform == "surfaceless") return "Mesa surfaceless platform (EGL_MESA_platform_surfaceless, llvmpipe)";
  return "default display (eglGetDisplay(EGL_DEFAULT_DISPLAY))";
}

}  // namespace

const char* error_name(EGLint error) {
  switch (error) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE: return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP: return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW: return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST: return "EGL_CONTEXT_LOST";
    case EGL_BAD_DEVICE_EXT: return "EGL_BAD_DEVICE_EXT";
    default: return "unknown EGL error";
  }
}

Context::Context(const std::string& requested) {
  std::vector<std::string> platforms;
  if (requested == "auto" || requested.empty()) {
    platforms = {"device", "surfaceless", "default"};
  } else if (requested == "device" || requested == "surfaceless" || requested == "default") {
    platforms = {requested};
  } else {
    throw Error(fmt::format("unknown EGL platform '{}' (SLGP_EGL_PLATFORM): use device, surfaceless, default or auto",
                            requested));
  }
  const bool forced = platforms.size() == 1;
  std::vector<Attempt> attempts;
  for (const std::string& platform : platforms) {
    std::string failure;
    std::optional<OpenDisplay> opened;
    if (platform == "device") opened = open_device(forced, failure);
    if (platform == "surfaceless") opened = open_surfaceless(failure);
    if (platform == "default") opened = open_default(failure);
    if (!opened) {
      attempts.push_back({platform, failure});
      continue;
    }
    // A display is open: make a GLES 3 context on it, or release it and go on.
    display_ = opened->display;
    auto give_up = [&](std::string why) {
      if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
      if (surface_ != EGL_NO_SURFACE) eglDestroySurface(display_, surface_);
      context_ = EGL_NO_CONTEXT;
      surface_ = EGL_NO_SURFACE;
      release(display_);
      display_ = EGL_NO_DISPLAY;
      attempts.push_back({platform, std::move(why)});
    };
    if (!eglBindAPI(EGL_OPENGL_ES_API)) {
      give_up(last_error("eglBindAPI(EGL_OPENGL_ES_API)"));
      continue;
    }
    const char* display_extensions = eglQueryString(display_, EGL_EXTENSIONS);
    const bool surfaceless_context = has_extension(display_extensions, "EGL_KHR_surfaceless_context");
    const EGLint config_attributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT,
                                        EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint config_count = 0;
    if (!eglChooseConfig(display_, config_attributes, &config, 1, &config_count)) {
      give_up(last_error("eglChooseConfig"));
      continue;
    }
    if (config_count == 0) {
      if (!surfaceless_context || !has_extension(display_extensions, "EGL_KHR_no_config_context")) {
        give_up("no EGL config renders OpenGL ES 3 to a pbuffer");
        continue;
      }
      config = EGL_NO_CONFIG_KHR;
    }
    const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE};
    context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, context_attributes);
    if (context_ == EGL_NO_CONTEXT) {
      give_up(last_error("eglCreateContext(OpenGL ES 3.0)"));
      continue;
    }
    if (!surfaceless_context) {
      const EGLint pbuffer_attributes[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
      surface_ = eglCreatePbufferSurface(display_, config, pbuffer_attributes);
      if (surface_ == EGL_NO_SURFACE) {
        give_up(last_error("eglCreatePbufferSurface"));
        continue;
      }
    }
    if (!eglMakeCurrent(display_, surface_, surface_, context_)) {
      give_up(last_error("eglMakeCurrent"));
      continue;
    }
    platform_ = opened->description;
    const char* vendor = eglQueryString(display_, EGL_VENDOR);
    vendor_ = vendor ? vendor : "";
    return;
  }
  std::string tried;
  for (size_t k = 0; k < attempts.size(); ++k) {
    tried += fmt::format("\n  {}. {}: {}", k + 1, platform_title(attempts[k].platform), attempts[k].failure);
  }
  throw DisplayUnavailable(fmt::format(
      "cannot render figures: no EGL display could be opened for off-screen OpenGL ES 3 rendering. Tried:{}\n"
      "On a machine without a GPU install Mesa's EGL and its software rasteriser llvmpipe "
      "(Debian/Ubuntu: sudo apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri libgles2); on an NVIDIA machine "
      "install the driver's EGL library (libnvidia-egl / libegl-nvidia0). SLGP_EGL_PLATFORM=device|surfaceless|default "
      "forces one platform. Only figure export needs this; every other slgp command works without it.",
      tried));
}

Context::~Context() {
  if (display_ == EGL_NO_DISPLAY) return;
  if (eglGetCurrentContext() == context_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
  if (surface_ != EGL_NO_SURFACE) eglDestroySurface(display_, surface_);
  release(display_);
}

void Context::make_current() {
  if (eglGetCurrentContext() == context_) return;
  if (!eglMakeCurrent(display_, surface_, surface_, context_)) {
    throw Error(fmt::format("cannot make the rendering context current: {}", last_error("eglMakeCurrent")));
  }
}

}  // namespace slgp::render::egl
