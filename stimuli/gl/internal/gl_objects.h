// The GL object handles of relief/stimuli_gl/gl_objects.h under the names
// the backend's own sources use (internal::GlTexture, ...).
#ifndef RELIEF_STIMULI_GL_INTERNAL_GL_OBJECTS_H_
#define RELIEF_STIMULI_GL_INTERNAL_GL_OBJECTS_H_

#include "relief/stimuli_gl/gl_objects.h"

namespace relief::stimuli::gl::internal {

using gl::BuildProgram;
using gl::CheckGlError;
using gl::GlBuffer;
using gl::GlErrorName;
using gl::GlFramebuffer;
using gl::GlProgram;
using gl::GlQuery;
using gl::GlRenderbuffer;
using gl::GlShader;
using gl::GlTexture;
using gl::GlVertexArray;
using gl::MakeBuffer;
using gl::MakeFramebuffer;
using gl::MakeQuery;
using gl::MakeRenderbuffer;
using gl::MakeTexture;
using gl::MakeVertexArray;

}  // namespace relief::stimuli::gl::internal

#endif  // RELIEF_STIMULI_GL_INTERNAL_GL_OBJECTS_H_
