// Helpers for the GL tests: one offscreen context per test process (a test
// fails, never skips, when none can be had), and the CPU-against-GL parity
// measure (docs/GL.md "Parity with the CPU renderer").
#ifndef RELIEF_TESTS_GL_GL_TEST_UTIL_H_
#define RELIEF_TESTS_GL_GL_TEST_UTIL_H_

#include <cstdint>
#include <string>

#include "relief/stimuli/renderer.h"
#include "relief/stimuli_gl/context.h"
#include "relief/stimuli_gl/renderer.h"

namespace relief::testing {

/// The process's offscreen context and GL renderer, made on first use;
/// nullptr (with the reason in `*error`) when no context can be had.
stimuli::gl::GlRenderer* SharedGlRenderer(std::string* error);
stimuli::gl::OffscreenContext* SharedGlContext();

/// GL against CPU over the pixels that both renders cover and whose
/// neighbours within `margin` pixels are covered too (away from
/// silhouettes and creases of the mask). Differences in units of 1/255,
/// both of the unquantised values and of 8-bit files (round(255 v)).
struct Parity {
  int64_t compared = 0;
  int64_t mask_mismatch = 0;  // pixels in one mask only (anywhere)
  double max_float = 0;       // max |gl - cpu| * 255, unquantised
  int max_8bit = 0;           // max |round(255 gl) - round(255 cpu)|
  double within_2 = 1;        // fraction with |round diff| <= 2
  double within_1 = 1;        // fraction with |round diff| <= 1
  std::string Describe() const;
};
Parity CompareRenders(const stimuli::RenderResult& gl,
                      const stimuli::RenderResult& cpu, int margin);

}  // namespace relief::testing

#endif  // RELIEF_TESTS_GL_GL_TEST_UTIL_H_
