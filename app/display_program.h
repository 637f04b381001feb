// What the experiment runner draws with: one GL program that shows constant
// grays, stimulus images and stripe patterns through the display transfer
// (gamma or a calibration table, optional dithering) of the shared source
// stimuli/include/relief/stimuli/display_transfer.inc, evaluated per pixel in
// the fragment shader, and raw 8-bit patches that bypass it (the photodiode
// marker). The C++ side of the same source is DisplayTransfer
// (app/presentation.h).
#ifndef RELIEF_APP_DISPLAY_PROGRAM_H_
#define RELIEF_APP_DISPLAY_PROGRAM_H_

#include <epoxy/gl.h>

#include <string>

#include "presentation.h"
#include "relief/base/status.h"
#include "relief/stimuli_gl/gl_objects.h"

namespace relief::app {

/// A rectangle of the target, in pixels, y from the top.
struct PixelRect {
  float x = 0, y = 0, w = 0, h = 0;
};

/// The runner's program for one display transfer. Needs a current OpenGL
/// 3.3 core context, which must outlive it; movable, not copyable.
///
///   DisplayProgram p = ...;           // Create
///   p.Begin(width, height);           // the bound draw framebuffer's size
///   p.Fill({0, 0, w, h}, 0.5);        // background, linear 0.5
///   p.Image(rect, texture, true);     // a stimulus, texel per pixel
///   p.End();
///
/// Pixel (x, y) of the target (y from the top, the target's GL rows bottom
/// up) shows DisplayTransfer::Quantize(Map(v), x, y) / 255 for the linear
/// value v drawn there, to float precision.
class DisplayProgram {
 public:
  /// Compiles and links; an internal error with the driver's log if that
  /// fails.
  static Result<DisplayProgram> Create(const DisplayTransfer& transfer);

  DisplayProgram(DisplayProgram&&) = default;
  DisplayProgram& operator=(DisplayProgram&&) = default;

  /// Binds the program for a target of `width` x `height` pixels (the
  /// viewport is set to all of it; blending, depth and scissor tests off).
  void Begin(int width, int height) const;
  /// Linear gray `linear` (clamped to [0, 1]) over `r`.
  void Fill(PixelRect r, double linear) const;
  /// The 8-bit level `level` (0..255) over `r`, not through the transfer.
  void FillLevel(PixelRect r, int level) const;
  /// Rows of linear 1 and 0 over `r`: of every `period` rows from r's top,
  /// the first `on` are 1. Their mean luminance is on / period of the
  /// display's range, whatever its gamma: the gamma check pattern.
  void Stripes(PixelRect r, int period, int on) const;
  /// The float texture `texture` (GL_R32F when `gray`, else GL_RGB32F,
  /// rows top-down) one texel per pixel with its top-left texel at r's
  /// top-left corner.
  void Image(PixelRect r, GLuint texture, bool gray) const;
  /// Unbinds the program.
  void End() const;

  /// The fragment shader's source (the shared source embedded verbatim).
  static std::string FragmentSource();

 private:
  DisplayProgram() = default;
  void Draw(PixelRect r, int source) const;

  stimuli::gl::GlProgram program_;
  stimuli::gl::GlVertexArray vao_;
  GLint u_source_ = -1, u_value_ = -1, u_gray_ = -1, u_rect_ = -1, u_size_ = -1,
        u_stripes_ = -1;
};

}  // namespace relief::app

#endif  // RELIEF_APP_DISPLAY_PROGRAM_H_
