#include "display_program.h"

#include <algorithm>
#include <vector>

#include "app/display_transfer_glsl.h"

namespace relief::app {

namespace {

namespace gl = stimuli::gl;

constexpr char kVertexShader[] = R"(#version 330 core
uniform vec4 u_rect;  // x, y (top-left, pixels from the top), w, h
uniform vec2 u_size;  // target size
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
  vec2 p = u_rect.xy + corner * u_rect.zw;
  gl_Position = vec4(2.0 * p.x / u_size.x - 1.0, 1.0 - 2.0 * p.y / u_size.y,
                     0.0, 1.0);
}
)";

constexpr char kFragmentPrelude[] = R"(#version 330 core
#define RELIEF_FLOAT float
#define RELIEF_STORAGE uniform
#define RELIEF_CONST
float ReliefRound(float x) { return floor(x + 0.5); }
)";

constexpr char kFragmentBody[] = R"(
uniform int u_source;        // 0 constant, 1 image, 2 stripes, 3 raw level
uniform float u_value;       // 0: linear gray; 3: level / 255
uniform sampler2D u_image;   // R (gray) or RGB, rows top-down
uniform int u_gray;
uniform vec4 u_rect;
uniform vec2 u_size;
uniform ivec2 u_stripes;     // period, rows on
out vec4 colour;

float Show(float v, ivec2 q) {
  return ReliefDisplayQuantize(ReliefDisplayMap(v), q.x, q.y) / 255.0;
}

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  // Target pixel (x, y from the top), as DisplayTransfer::Quantize sees it.
  ivec2 q = ivec2(p.x, int(u_size.y) - 1 - p.y);
  if (u_source == 3) {
    colour = vec4(vec3(u_value), 1.0);
    return;
  }
  vec3 v = vec3(u_value);
  if (u_source == 1) {
    vec4 s = texelFetch(u_image, q - ivec2(u_rect.xy), 0);
    v = u_gray == 1 ? s.rrr : s.rgb;
  } else if (u_source == 2) {
    int row = q.y - int(u_rect.y);
    v = vec3(row % u_stripes.x < u_stripes.y ? 1.0 : 0.0);
  }
  colour = vec4(Show(v.r, q), Show(v.g, q), Show(v.b, q), 1.0);
}
)";

}  // namespace

std::string DisplayProgram::FragmentSource() {
  return std::string(kFragmentPrelude) + kDisplayTransferSource + kFragmentBody;
}

Result<DisplayProgram> DisplayProgram::Create(const DisplayTransfer& transfer) {
  DisplayProgram p;
  std::string error;
  if (!gl::BuildProgram("display program", kVertexShader, FragmentSource(),
                        &p.program_, &error)) {
    return Status::Internal(error);
  }
  p.vao_ = gl::MakeVertexArray();
  const GLuint program = p.program_.get();
  auto loc = [program](const char* name) {
    return glGetUniformLocation(program, name);
  };
  p.u_source_ = loc("u_source");
  p.u_value_ = loc("u_value");
  p.u_gray_ = loc("u_gray");
  p.u_rect_ = loc("u_rect");
  p.u_size_ = loc("u_size");
  p.u_stripes_ = loc("u_stripes");
  glUseProgram(program);
  glUniform1i(loc("u_image"), 0);
  const auto& params = transfer.formula().relief_transfer;
  glUniform1i(loc("relief_transfer.kind"), params.kind);
  glUniform1f(loc("relief_transfer.gamma"), static_cast<float>(params.gamma));
  glUniform1i(loc("relief_transfer.table_n"), params.table_n);
  std::vector<float> d(256), l(256);
  for (size_t i = 0; i < 256; ++i) {
    d[i] = static_cast<float>(params.table_d[i]);
    l[i] = static_cast<float>(params.table_l[i]);
  }
  glUniform1fv(loc("relief_transfer.table_d"), 256, d.data());
  glUniform1fv(loc("relief_transfer.table_l"), 256, l.data());
  glUniform1i(loc("relief_transfer.dither_bits"), params.dither_bits);
  glUseProgram(0);
  if (!gl::CheckGlError("setting up the display program", &error)) {
    return Status::Internal(error);
  }
  return p;
}

void DisplayProgram::Begin(int width, int height) const {
  glViewport(0, 0, width, height);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
  glUseProgram(program_.get());
  glBindVertexArray(vao_.get());
  glUniform2f(u_size_, float(width), float(height));
}

void DisplayProgram::Draw(PixelRect r, int source) const {
  glUniform1i(u_source_, source);
  glUniform4f(u_rect_, r.x, r.y, r.w, r.h);
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
}

void DisplayProgram::Fill(PixelRect r, double linear) const {
  glUniform1f(u_value_, float(std::clamp(linear, 0.0, 1.0)));
  Draw(r, 0);
}

void DisplayProgram::FillLevel(PixelRect r, int level) const {
  glUniform1f(u_value_, float(std::clamp(level, 0, 255)) / 255.0f);
  Draw(r, 3);
}

void DisplayProgram::Stripes(PixelRect r, int period, int on) const {
  glUniform2i(u_stripes_, std::max(period, 1), std::clamp(on, 0, period));
  Draw(r, 2);
}

void DisplayProgram::Image(PixelRect r, GLuint texture, bool gray) const {
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, texture);
  glUniform1i(u_gray_, gray ? 1 : 0);
  Draw(r, 1);
  glBindTexture(GL_TEXTURE_2D, 0);
}

void DisplayProgram::End() const {
  glBindVertexArray(0);
  glUseProgram(0);
}

}  // namespace relief::app
