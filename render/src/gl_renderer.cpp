#include "slgp/render/gl_renderer.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>

#include <fmt/format.h>

#include "egl_context.h"
#include "gl_check.h"
#include "slgp/engine/error.h"
#include "slgp/render/tessellate.h"

namespace slgp::render {
namespace gl {

const char* error_name(GLenum error) {
  switch (error) {
    case GL_NO_ERROR: return "GL_NO_ERROR";
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    default: return "unknown GL error";
  }
}

void check(const char* call, const char* file, int line) {
  const GLenum error = glGetError();
  if (error == GL_NO_ERROR) return;
  std::string codes = error_name(error);
  // Drain any further queued errors so the next check starts clean.
  for (GLenum more = glGetError(); more != GL_NO_ERROR; more = glGetError()) codes += fmt::format(", {}", error_name(more));
  const char* base = std::strrchr(file, '/');
  throw Error(fmt::format("OpenGL ES call {} failed with {} ({}:{})", call, codes, base ? base + 1 : file, line));
}

// A new GL object name from a glGen* function, owned by its handle type.
template <typename Handle>
Handle generated(void (*generate)(GLsizei, GLuint*), const char* call) {
  GLuint id = 0;
  generate(1, &id);
  check(call, __FILE__, __LINE__);
  return Handle(id);
}

Buffer make_buffer() { return generated<Buffer>(glGenBuffers, "glGenBuffers"); }
Texture make_texture() { return generated<Texture>(glGenTextures, "glGenTextures"); }
Framebuffer make_framebuffer() { return generated<Framebuffer>(glGenFramebuffers, "glGenFramebuffers"); }
Renderbuffer make_renderbuffer() { return generated<Renderbuffer>(glGenRenderbuffers, "glGenRenderbuffers"); }
VertexArray make_vertex_array() { return generated<VertexArray>(glGenVertexArrays, "glGenVertexArrays"); }

}  // namespace gl

namespace {

// Positions are pixels with y down; y = 0 maps to the bottom of the GL
// framebuffer, so glReadPixels returns rows top-first without a flip.
constexpr const char* kVertexShader = R"(#version 300 es
layout(location = 0) in vec2 a_position;
layout(location = 1) in vec2 a_uv;
layout(location = 2) in vec4 a_color;
uniform vec2 u_scale;
out vec2 v_uv;
out vec4 v_color;
void main() {
  gl_Position = vec4(a_position * u_scale - 1.0, 0.0, 1.0);
  v_uv = a_uv;
  v_color = a_color;
}
)";

// Mode 0: the texture is the glyph atlas (coverage in .r; solid geometry samples
// an opaque texel). Mode 1: a premultiplied RGBA image. Output is premultiplied.
constexpr const char* kFragmentShader = R"(#version 300 es
precision highp float;
uniform sampler2D u_texture;
uniform int u_mode;
in vec2 v_uv;
in vec4 v_color;
out vec4 frag_color;
void main() {
  if (u_mode == 0) {
    float alpha = v_color.a * texture(u_texture, v_uv).r;
    frag_color = vec4(v_color.rgb * alpha, alpha);
  } else {
    frag_color = texture(u_texture, v_uv) * v_color;
  }
}
)";

// Atlases are rebuilt with the union of sizes seen so far, up to this many.
constexpr size_t kMaxCachedSizes = 16;

gl::Shader compile(GLenum type, const char* source) {
  gl::Shader shader(glCreateShader(type));
  SLGP_GL_CHECK("glCreateShader");
  SLGP_GL(glShaderSource(shader.get(), 1, &source, nullptr));
  SLGP_GL(glCompileShader(shader.get()));
  GLint ok = 0;
  SLGP_GL(glGetShaderiv(shader.get(), GL_COMPILE_STATUS, &ok));
  if (!ok) {
    char log[2048] = {};
    SLGP_GL(glGetShaderInfoLog(shader.get(), sizeof(log), nullptr, log));
    throw Error(fmt::format("the renderer's {} shader does not compile on this driver: {}",
                            type == GL_VERTEX_SHADER ? "vertex" : "fragment", log));
  }
  return shader;
}

std::string gl_string(GLenum name) {
  const auto* s = reinterpret_cast<const char*>(glGetString(name));
  SLGP_GL_CHECK("glGetString");
  return s ? s : "";
}

void upload_r8(GLuint texture, int width, int height, const uint8_t* pixels) {
  SLGP_GL(glBindTexture(GL_TEXTURE_2D, texture));
  SLGP_GL(glPixelStorei(GL_UNPACK_ALIGNMENT, 1));
  SLGP_GL(glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, width, height, 0, GL_RED, GL_UNSIGNED_BYTE, pixels));
  SLGP_GL(glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR));
  SLGP_GL(glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR));
  SLGP_GL(glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE));
  SLGP_GL(glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE));
}

}  // namespace

struct Renderer::Impl {
  // Declaration order matters: GL objects are destroyed before the context.
  egl::Context context;
  RendererInfo info;
  gl::Program program;
  GLint u_scale = -1, u_texture = -1, u_mode = -1;
  gl::VertexArray vertex_array;
  gl::Buffer vertex_buffer, index_buffer;
  gl::Texture atlas_texture, solid_texture;
  std::unique_ptr<GlyphAtlas> atlas;
  gl::Framebuffer msaa_framebuffer, resolve_framebuffer;
  gl::Renderbuffer msaa_color, resolve_color;
  int framebuffer_width = 0, framebuffer_height = 0;
  Mesh mesh;

  explicit Impl(const RendererOptions& options) : context(platform_of(options)) {
    info.platform = context.platform();
    info.egl_vendor = context.vendor();
    info.gl_renderer = gl_string(GL_RENDERER);
    info.gl_version = gl_string(GL_VERSION);
    GLint max_samples = 1, max_renderbuffer = 0, max_texture = 0;
    SLGP_GL(glGetInternalformativ(GL_RENDERBUFFER, GL_RGBA8, GL_SAMPLES, 1, &max_samples));
    SLGP_GL(glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_renderbuffer));
    SLGP_GL(glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_texture));
    info.samples = std::max(1, std::min(options.samples, static_cast<int>(max_samples)));
    info.max_size = std::min(max_renderbuffer, max_texture);
    build_program();
    vertex_array = gl::make_vertex_array();
    vertex_buffer = gl::make_buffer();
    index_buffer = gl::make_buffer();
    SLGP_GL(glBindVertexArray(vertex_array.get()));
    SLGP_GL(glBindBuffer(GL_ARRAY_BUFFER, vertex_buffer.get()));
    SLGP_GL(glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, index_buffer.get()));
    SLGP_GL(glEnableVertexAttribArray(0));
    SLGP_GL(glEnableVertexAttribArray(1));
    SLGP_GL(glEnableVertexAttribArray(2));
    SLGP_GL(glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                                  reinterpret_cast<const void*>(offsetof(Vertex, x))));
    SLGP_GL(glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                                  reinterpret_cast<const void*>(offsetof(Vertex, u))));
    SLGP_GL(glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(Vertex),
                                  reinterpret_cast<const void*>(offsetof(Vertex, color))));
    SLGP_GL(glBindVertexArray(0));
    solid_texture = gl::make_texture();
    const uint8_t opaque[16] = {255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255};
    upload_r8(solid_texture.get(), 4, 4, opaque);
  }

  // GL objects are deleted in this renderer's context, whichever is current now.
  ~Impl() {
    try {
      context.make_current();
    } catch (const Error&) {
    }
  }

  static std::string platform_of(const RendererOptions& options) {
    if (!options.platform.empty()) return options.platform;
    const char* env = std::getenv("SLGP_EGL_PLATFORM");
    return env && *env ? env : "auto";
  }

  void build_program() {
    const gl::Shader vertex = compile(GL_VERTEX_SHADER, kVertexShader);
    const gl::Shader fragment = compile(GL_FRAGMENT_SHADER, kFragmentShader);
    program = gl::Program(glCreateProgram());
    SLGP_GL_CHECK("glCreateProgram");
    SLGP_GL(glAttachShader(program.get(), vertex.get()));
    SLGP_GL(glAttachShader(program.get(), fragment.get()));
    SLGP_GL(glLinkProgram(program.get()));
    GLint ok = 0;
    SLGP_GL(glGetProgramiv(program.get(), GL_LINK_STATUS, &ok));
    if (!ok) {
      char log[2048] = {};
      SLGP_GL(glGetProgramInfoLog(program.get(), sizeof(log), nullptr, log));
      throw Error(fmt::format("the renderer's shader program does not link on this driver: {}", log));
    }
    u_scale = glGetUniformLocation(program.get(), "u_scale");
    SLGP_GL_CHECK("glGetUniformLocation(u_scale)");
    u_texture = glGetUniformLocation(program.get(), "u_texture");
    SLGP_GL_CHECK("glGetUniformLocation(u_texture)");
    u_mode = glGetUniformLocation(program.get(), "u_mode");
    SLGP_GL_CHECK("glGetUniformLocation(u_mode)");
  }

  // The atlas holds every text size of the scene, in the scene's font.
  const GlyphAtlas* prepare_atlas(const Scene& scene) {
    const std::vector<float> sizes = text_sizes(scene);
    if (sizes.empty()) return nullptr;
    const bool same_font = atlas && atlas->font_ptr() == scene.font_ptr();
    if (same_font && std::all_of(sizes.begin(), sizes.end(), [&](float s) { return atlas->has_size(s); })) {
      return atlas.get();
    }
    std::vector<float> wanted = sizes;
    if (same_font && atlas->sizes().size() + sizes.size() <= kMaxCachedSizes) {
      wanted.insert(wanted.end(), atlas->sizes().begin(), atlas->sizes().end());
    }
    atlas = std::make_unique<GlyphAtlas>(scene.font_ptr(), wanted);
    if (atlas->width() > info.max_size || atlas->height() > info.max_size) {
      throw Error(fmt::format("the glyph atlas ({}x{}) exceeds this GL's texture limit {}", atlas->width(),
                              atlas->height(), info.max_size));
    }
    if (!atlas_texture) atlas_texture = gl::make_texture();
    upload_r8(atlas_texture.get(), atlas->width(), atlas->height(), atlas->pixels().data());
    return atlas.get();
  }

  void ensure_framebuffers(int width, int height) {
    if (width == framebuffer_width && height == framebuffer_height) return;
    framebuffer_width = framebuffer_height = 0;
    resolve_framebuffer = gl::make_framebuffer();
    resolve_color = gl::make_renderbuffer();
    SLGP_GL(glBindRenderbuffer(GL_RENDERBUFFER, resolve_color.get()));
    SLGP_GL(glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height));
    SLGP_GL(glBindFramebuffer(GL_FRAMEBUFFER, resolve_framebuffer.get()));
    SLGP_GL(glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolve_color.get()));
    check_complete("resolve");
    if (info.samples > 1) {
      msaa_framebuffer = gl::make_framebuffer();
      msaa_color = gl::make_renderbuffer();
      SLGP_GL(glBindRenderbuffer(GL_RENDERBUFFER, msaa_color.get()));
      SLGP_GL(glRenderbufferStorageMultisample(GL_RENDERBUFFER, info.samples, GL_RGBA8, width, height));
      SLGP_GL(glBindFramebuffer(GL_FRAMEBUFFER, msaa_framebuffer.get()));
      SLGP_GL(glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_color.get()));
      check_complete("multisampled");
    }
    framebuffer_width = width;
    framebuffer_height = height;
  }

  static void check_complete(const char* which) {
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    SLGP_GL_CHECK("glCheckFramebufferStatus");
    if (status != GL_FRAMEBUFFER_COMPLETE) {
      throw Error(fmt::format("the {} framebuffer is incomplete (status 0x{:04X})", which, status));
    }
  }

  Image render(const Scene& scene) {
    context.make_current();
    const int width = scene.width(), height = scene.height();
    if (width <= 0 || height <= 0 || width > info.max_size || height > info.max_size) {
      throw Error(fmt::format("cannot render a {}x{} figure: each side must be between 1 and {} pixels on this GL",
                              width, height, info.max_size));
    }
    const GlyphAtlas* scene_atlas = prepare_atlas(scene);
    tessellate_scene(scene, scene_atlas, mesh);
    ensure_framebuffers(width, height);

    SLGP_GL(glBindFramebuffer(GL_FRAMEBUFFER, info.samples > 1 ? msaa_framebuffer.get() : resolve_framebuffer.get()));
    SLGP_GL(glViewport(0, 0, width, height));
    SLGP_GL(glDisable(GL_DEPTH_TEST));
    SLGP_GL(glDisable(GL_CULL_FACE));
    SLGP_GL(glDisable(GL_SCISSOR_TEST));
    const Rgba bg = scene.background();
    const float alpha = bg.a / 255.0f;
    SLGP_GL(glClearColor(bg.r / 255.0f * alpha, bg.g / 255.0f * alpha, bg.b / 255.0f * alpha, alpha));
    SLGP_GL(glClear(GL_COLOR_BUFFER_BIT));

    if (!mesh.indices.empty()) draw_mesh(width, height, scene_atlas);

    if (info.samples > 1) {
      SLGP_GL(glBindFramebuffer(GL_READ_FRAMEBUFFER, msaa_framebuffer.get()));
      SLGP_GL(glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_framebuffer.get()));
      SLGP_GL(glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST));
    }
    SLGP_GL(glBindFramebuffer(GL_READ_FRAMEBUFFER, resolve_framebuffer.get()));
    Image image;
    image.width = width;
    image.height = height;
    image.rgba.resize(static_cast<size_t>(width) * height * 4);
    SLGP_GL(glPixelStorei(GL_PACK_ALIGNMENT, 1));
    SLGP_GL(glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, image.rgba.data()));
    SLGP_GL(glBindFramebuffer(GL_FRAMEBUFFER, 0));
    unpremultiply(image);
    return image;
  }

  void draw_mesh(int width, int height, const GlyphAtlas* scene_atlas) {
    SLGP_GL(glEnable(GL_BLEND));
    SLGP_GL(glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA));
    SLGP_GL(glUseProgram(program.get()));
    SLGP_GL(glUniform2f(u_scale, 2.0f / static_cast<float>(width), 2.0f / static_cast<float>(height)));
    SLGP_GL(glUniform1i(u_texture, 0));
    SLGP_GL(glActiveTexture(GL_TEXTURE0));
    SLGP_GL(glBindVertexArray(vertex_array.get()));
    SLGP_GL(glBindBuffer(GL_ARRAY_BUFFER, vertex_buffer.get()));
    SLGP_GL(glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.vertices.size() * sizeof(Vertex)),
                         mesh.vertices.data(), GL_STREAM_DRAW));
    SLGP_GL(glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.indices.size() * sizeof(uint32_t)),
                         mesh.indices.data(), GL_STREAM_DRAW));
    std::vector<gl::Texture> image_textures(mesh.images.size());
    for (const DrawBatch& batch : mesh.batches) {
      if (batch.image < 0) {
        SLGP_GL(glBindTexture(GL_TEXTURE_2D, scene_atlas ? atlas_texture.get() : solid_texture.get()));
        SLGP_GL(glUniform1i(u_mode, 0));
      } else {
        auto& texture = image_textures[static_cast<size_t>(batch.image)];
        if (!texture) texture = upload_image(*mesh.images[static_cast<size_t>(batch.image)]);
        SLGP_GL(glBindTexture(GL_TEXTURE_2D, texture.get()));
        const GLint filter = batch.smooth ? GL_LINEAR : GL_NEAREST;
        SLGP_GL(glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter));
        SLGP_GL(glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter));
        SLGP_GL(glUniform1i(u_mode, 1));
      }
      SLGP_GL(glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(batch.index_count), GL_UNSIGNED_INT,
                             reinterpret_cast<const void*>(static_cast<uintptr_t>(batch.first_index) * sizeof(uint32_t))));
    }
    SLGP_GL(glBindVertexArray(0));
    SLGP_GL(glUseProgram(0));
  }

  gl::Texture upload_image(const Image& image) {
    if (image.width > info.max_size || image.height > info.max_size) {
      throw Error(fmt::format("an image primitive of {}x{} exceeds this GL's texture limit {}", image.width,
                              image.height, info.max_size));
    }
    std::vector<uint8_t> premultiplied(image.rgba.size());
    for (size_t k = 0; k < image.rgba.size(); k += 4) {
      const unsigned a = image.rgba[k + 3];
      for (size_t c = 0; c < 3; ++c) premultiplied[k + c] = static_cast<uint8_t>((image.rgba[k + c] * a + 127) / 255);
      premultiplied[k + 3] = static_cast<uint8_t>(a);
    }
    gl::Texture texture = gl::make_texture();
    SLGP_GL(glBindTexture(GL_TEXTURE_2D, texture.get()));
    SLGP_GL(glPixelStorei(GL_UNPACK_ALIGNMENT, 1));
    SLGP_GL(glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, image.width, image.height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                         premultiplied.data()));
    SLGP_GL(glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE));
    SLGP_GL(glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE));
    return texture;
  }

  static void unpremultiply(Image& image) {
    for (size_t k = 0; k < image.rgba.size(); k += 4) {
      const unsigned a = image.rgba[k + 3];
      if (a == 255) continue;
      for (size_t c = 0; c < 3; ++c) {
        image.rgba[k + c] = a == 0 ? 0 : static_cast<uint8_t>(std::min(255u, (image.rgba[k + c] * 255u + a / 2) / a));
      }
    }
  }
};

Renderer::Renderer(const RendererOptions& options) : impl_(std::make_unique<Impl>(options)) {}
Renderer::~Renderer() = default;

Image Renderer::render(const Scene& scene) { return impl_->render(scene); }

void Renderer::render_png(const Scene& scene, const std::string& path) { write_png(render(scene), path); }

const RendererInfo& Renderer::info() const { return impl_->info; }

std::optional<std::string> renderer_unavailable_reason(const RendererOptions& options) {
  try {
    Renderer renderer(options);
    return std::nullopt;
  } catch (const Error& e) {
    return std::string(e.what());
  }
}

}  // namespace slgp::render
