// Owning handles for OpenGL objects, shader compilation and GL error
// checks, reported as values. Public so that the windows of the app (the
// experiment runner, the viewer) hold their GL objects the same way the
// renderer does.
//
// Every handle owns one GL name: copy is deleted, move transfers ownership,
// destruction deletes the name. A handle must be destroyed while the
// context that created it (or one sharing with it) is current.
#ifndef RELIEF_STIMULI_GL_GL_OBJECTS_H_
#define RELIEF_STIMULI_GL_GL_OBJECTS_H_

#include <epoxy/gl.h>

#include <string>
#include <utility>

namespace relief::stimuli::gl {

template <typename Deleter>
class UniqueName {
 public:
  UniqueName() = default;
  explicit UniqueName(GLuint name) : name_(name) {}
  ~UniqueName() { reset(); }
  UniqueName(const UniqueName&) = delete;
  UniqueName& operator=(const UniqueName&) = delete;
  UniqueName(UniqueName&& other) noexcept
      : name_(std::exchange(other.name_, 0)) {}
  UniqueName& operator=(UniqueName&& other) noexcept {
    if (this != &other) {
      reset();
      name_ = std::exchange(other.name_, 0);
    }
    return *this;
  }

  GLuint get() const { return name_; }
  explicit operator bool() const { return name_ != 0; }
  /// Deletes the owned name (if any) and takes `name`.
  void reset(GLuint name = 0) {
    if (name_ != 0) Deleter()(name_);
    name_ = name;
  }

 private:
  GLuint name_ = 0;
};

struct TextureDeleter {
  void operator()(GLuint n) const { glDeleteTextures(1, &n); }
};
struct BufferDeleter {
  void operator()(GLuint n) const { glDeleteBuffers(1, &n); }
};
struct VertexArrayDeleter {
  void operator()(GLuint n) const { glDeleteVertexArrays(1, &n); }
};
struct FramebufferDeleter {
  void operator()(GLuint n) const { glDeleteFramebuffers(1, &n); }
};
struct RenderbufferDeleter {
  void operator()(GLuint n) const { glDeleteRenderbuffers(1, &n); }
};
struct QueryDeleter {
  void operator()(GLuint n) const { glDeleteQueries(1, &n); }
};
struct ShaderDeleter {
  void operator()(GLuint n) const { glDeleteShader(n); }
};
struct ProgramDeleter {
  void operator()(GLuint n) const { glDeleteProgram(n); }
};

using GlTexture = UniqueName<TextureDeleter>;
using GlBuffer = UniqueName<BufferDeleter>;
using GlVertexArray = UniqueName<VertexArrayDeleter>;
using GlFramebuffer = UniqueName<FramebufferDeleter>;
using GlRenderbuffer = UniqueName<RenderbufferDeleter>;
using GlQuery = UniqueName<QueryDeleter>;
using GlShader = UniqueName<ShaderDeleter>;
using GlProgram = UniqueName<ProgramDeleter>;

GlTexture MakeTexture();
GlBuffer MakeBuffer();
GlVertexArray MakeVertexArray();
GlFramebuffer MakeFramebuffer();
GlRenderbuffer MakeRenderbuffer();
GlQuery MakeQuery();

/// The name of a GL error code ("GL_INVALID_OPERATION", ...).
std::string GlErrorName(GLenum code);

/// Drains glGetError. Returns true when no error was pending; otherwise
/// false and `error` = "<what>: GL_..." (every pending code).
bool CheckGlError(const std::string& what, std::string* error);

/// Compiles and links a program from vertex and fragment sources. Returns
/// false and `error` = "<name>: <stage> shader: <log>" (the driver's log,
/// on one line) when compilation or linking fails.
bool BuildProgram(const std::string& name, const std::string& vertex_source,
                  const std::string& fragment_source, GlProgram* program,
                  std::string* error);

}  // namespace relief::stimuli::gl

#endif  // RELIEF_STIMULI_GL_GL_OBJECTS_H_
