// The shared shading formulas (stimuli/internal/shading_formula.inc) as C++.
#ifndef RELIEF_STIMULI_INTERNAL_FORMULA_H_
#define RELIEF_STIMULI_INTERNAL_FORMULA_H_

#include <cmath>
#include <glm/common.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace relief::stimuli::formula {

using glm::step;
using std::sqrt;

// max and clamp as the SSE instructions where there are some (lane 0 of a
// broadcast; the broadcast is cheaper than zeroing the other lanes): no
// data-dependent branch, which GCC otherwise makes of clamp's lower bound
// (shared with the store of skipped samples) and which mispredicts wherever
// lit and dark 2.5D samples mix, at grazing angles (the scalar 2.5D kernel
// went from 3 to 5.5 ns per pixel between 60 and 85 degrees; now 2.9 at
// every angle). NaN goes to the lower bound.
#if defined(__SSE2__)
inline float max(float x, float y) {
  return _mm_cvtss_f32(_mm_max_ss(_mm_set1_ps(x), _mm_set1_ps(y)));
}
inline float clamp(float x, float lo, float hi) {
  return _mm_cvtss_f32(
      _mm_min_ss(_mm_max_ss(_mm_set1_ps(x), _mm_set1_ps(lo)), _mm_set1_ps(hi)));
}
#else
using glm::clamp;
using glm::max;
#endif

#define RELIEF_FN inline
#define RELIEF_FLOAT float
#include "shading_formula.inc"
#undef RELIEF_FLOAT
#undef RELIEF_FN

}  // namespace relief::stimuli::formula

#endif  // RELIEF_STIMULI_INTERNAL_FORMULA_H_
