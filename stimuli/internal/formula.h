// The shared shading formulas (stimuli/shading_formula.inc) as C++.
#ifndef RELIEF_STIMULI_INTERNAL_FORMULA_H_
#define RELIEF_STIMULI_INTERNAL_FORMULA_H_

#include <cmath>
#include <glm/common.hpp>

namespace relief::stimuli::formula {

using glm::clamp;
using glm::max;
using glm::step;
using std::sqrt;

#define RELIEF_FN inline
#define RELIEF_FLOAT float
#include "stimuli/shading_formula.inc"
#undef RELIEF_FLOAT
#undef RELIEF_FN

}  // namespace relief::stimuli::formula

#endif  // RELIEF_STIMULI_INTERNAL_FORMULA_H_
