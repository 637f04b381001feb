// The display transfer's shared source
// (stimuli/include/relief/stimuli/display_transfer.inc) as C++, in double
// precision: what DisplayTransfer (app/presentation.h) evaluates and the
// runner's shader is tested against, and what image encodings for a display
// (relief/stimuli/image_encoding.h) apply to the files they write.
#ifndef RELIEF_STIMULI_DISPLAY_FORMULA_H_
#define RELIEF_STIMULI_DISPLAY_FORMULA_H_

#include <algorithm>
#include <cmath>

namespace relief::stimuli::display_formula {

// GLSL's names for the functions the shared source calls.
using std::clamp;
using std::floor;
using std::min;
using std::pow;
inline double ReliefRound(double x) { return std::round(x); }

/// The parameters (`relief_transfer`) and the functions of the shared
/// source as const members.
class Formula {
 public:
#define RELIEF_FLOAT double
#define RELIEF_STORAGE
#define RELIEF_CONST const
#include "relief/stimuli/display_transfer.inc"
#undef RELIEF_CONST
#undef RELIEF_STORAGE
#undef RELIEF_FLOAT
};

}  // namespace relief::stimuli::display_formula

#endif  // RELIEF_STIMULI_DISPLAY_FORMULA_H_
