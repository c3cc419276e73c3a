// Private to the GL backend: error names, checked-call macros and move-only
// RAII owners of GL object names. Every GL call goes through SLGP_GL (or is
// followed by SLGP_GL_CHECK), so a failure throws slgp::Error naming the call,
// the GL error code and the source line.
#pragma once

#include <GLES3/gl3.h>

#include <utility>

namespace slgp::render::gl {

const char* error_name(GLenum error);
// Throws slgp::Error when glGetError() reports an error after `call`.
void check(const char* call, const char* file, int line);

#define SLGP_GL(call)                                      \
  do {                                                     \
    call;                                                  \
    ::slgp::render::gl::check(#call, __FILE__, __LINE__); \
  } while (0)
#define SLGP_GL_CHECK(what) ::slgp::render::gl::check(what, __FILE__, __LINE__)

// Owns one GL object name; `Delete` is called with it on destruction.
template <void (*Delete)(GLuint)>
class Object {
 public:
  Object() = default;
  explicit Object(GLuint id) : id_(id) {}
  ~Object() { reset(); }
  Object(Object&& other) noexcept : id_(std::exchange(other.id_, 0)) {}
  Object& operator=(Object&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, 0);
    }
    return *this;
  }
  Object(const Object&) = delete;
  Object& operator=(const Object&) = delete;
  GLuint get() const { return id_; }
  explicit operator bool() const { return id_ != 0; }
  void reset() {
    if (id_ != 0) Delete(id_);
    id_ = 0;
  }

 private:
  GLuint id_ = 0;
};

// Deleters: errors while deleting are not reported (they run in destructors).
inline void delete_buffer(GLuint id) { glDeleteBuffers(1, &id); }
inline void delete_texture(GLuint id) { glDeleteTextures(1, &id); }
inline void delete_framebuffer(GLuint id) { glDeleteFramebuffers(1, &id); }
inline void delete_renderbuffer(GLuint id) { glDeleteRenderbuffers(1, &id); }
inline void delete_vertex_array(GLuint id) { glDeleteVertexArrays(1, &id); }
inline void delete_program(GLuint id) { glDeleteProgram(id); }
inline void delete_shader(GLuint id) { glDeleteShader(id); }

using Buffer = Object<delete_buffer>;
using Texture = Object<delete_texture>;
using Framebuffer = Object<delete_framebuffer>;
using Renderbuffer = Object<delete_renderbuffer>;
using VertexArray = Object<delete_vertex_array>;
using Program = Object<delete_program>;
using Shader = Object<delete_shader>;

Buffer make_buffer();
Texture make_texture();
Framebuffer make_framebuffer();
Renderbuffer make_renderbuffer();
VertexArray make_vertex_array();

}  // namespace slgp::render::gl
