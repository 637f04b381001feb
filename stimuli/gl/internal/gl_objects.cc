#include "relief/stimuli_gl/gl_objects.h"

#include <algorithm>
#include <cstdio>
#include <vector>

namespace relief::stimuli::gl {

GlTexture MakeTexture() {
  GLuint n = 0;
  glGenTextures(1, &n);
  return GlTexture(n);
}
GlBuffer MakeBuffer() {
  GLuint n = 0;
  glGenBuffers(1, &n);
  return GlBuffer(n);
}
GlVertexArray MakeVertexArray() {
  GLuint n = 0;
  glGenVertexArrays(1, &n);
  return GlVertexArray(n);
}
GlFramebuffer MakeFramebuffer() {
  GLuint n = 0;
  glGenFramebuffers(1, &n);
  return GlFramebuffer(n);
}
GlRenderbuffer MakeRenderbuffer() {
  GLuint n = 0;
  glGenRenderbuffers(1, &n);
  return GlRenderbuffer(n);
}
GlQuery MakeQuery() {
  GLuint n = 0;
  glGenQueries(1, &n);
  return GlQuery(n);
}

std::string GlErrorName(GLenum code) {
  switch (code) {
    case GL_NO_ERROR:
      return "GL_NO_ERROR";
    case GL_INVALID_ENUM:
      return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
      return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
      return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
      return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY:
      return "GL_OUT_OF_MEMORY";
    default: {
      char buf[32];
      std::snprintf(buf, sizeof buf, "GL error 0x%04x", code);
      return buf;
    }
  }
}

bool CheckGlError(const std::string& what, std::string* error) {
  std::string codes;
  // A lost context can report errors forever; a bounded drain suffices.
  for (int i = 0; i < 16; ++i) {
    const GLenum code = glGetError();
    if (code == GL_NO_ERROR) break;
    if (!codes.empty()) codes += ", ";
    codes += GlErrorName(code);
  }
  if (codes.empty()) return true;
  *error = what + ": " + codes;
  return false;
}

namespace {

// A driver log on one line: newlines become "; ", trailing space dropped.
std::string OneLine(std::string log) {
  std::string out;
  for (char c : log) {
    if (c == '\n' || c == '\r') {
      if (!out.empty() && out.back() != ' ') out += "; ";
    } else if (c != '\0') {
      out += c;
    }
  }
  while (!out.empty() && (out.back() == ' ' || out.back() == ';')) {
    out.pop_back();
  }
  return out.empty() ? "(no log)" : out;
}

bool CompileStage(GLenum stage, const std::string& source, GlShader* shader,
                  std::string* log) {
  shader->reset(glCreateShader(stage));
  if (!*shader) {
    *log = "glCreateShader failed";
    return false;
  }
  const char* text = source.c_str();
  const GLint length = static_cast<GLint>(source.size());
  glShaderSource(shader->get(), 1, &text, &length);
  glCompileShader(shader->get());
  GLint ok = GL_FALSE;
  glGetShaderiv(shader->get(), GL_COMPILE_STATUS, &ok);
  if (ok == GL_TRUE) return true;
  GLint size = 0;
  glGetShaderiv(shader->get(), GL_INFO_LOG_LENGTH, &size);
  std::vector<char> buf(size_t(std::max(size, 1)), '\0');
  glGetShaderInfoLog(shader->get(), size, nullptr, buf.data());
  *log = OneLine(std::string(buf.data()));
  return false;
}

}  // namespace

bool BuildProgram(const std::string& name, const std::string& vertex_source,
                  const std::string& fragment_source, GlProgram* program,
                  std::string* error) {
  GlShader vs, fs;
  std::string log;
  if (!CompileStage(GL_VERTEX_SHADER, vertex_source, &vs, &log)) {
    *error = name + ": vertex shader: " + log;
    return false;
  }
  if (!CompileStage(GL_FRAGMENT_SHADER, fragment_source, &fs, &log)) {
    *error = name + ": fragment shader: " + log;
    return false;
  }
  GlProgram p(glCreateProgram());
  if (!p) {
    *error = name + ": glCreateProgram failed";
    return false;
  }
  glAttachShader(p.get(), vs.get());
  glAttachShader(p.get(), fs.get());
  glLinkProgram(p.get());
  glDetachShader(p.get(), vs.get());
  glDetachShader(p.get(), fs.get());
  GLint ok = GL_FALSE;
  glGetProgramiv(p.get(), GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint size = 0;
    glGetProgramiv(p.get(), GL_INFO_LOG_LENGTH, &size);
    std::vector<char> buf(size_t(std::max(size, 1)), '\0');
    glGetProgramInfoLog(p.get(), size, nullptr, buf.data());
    *error = name + ": link: " + OneLine(std::string(buf.data()));
    return false;
  }
  if (!CheckGlError(name + ": building the program", error)) return false;
  *program = std::move(p);
  return true;
}

}  // namespace relief::stimuli::gl
