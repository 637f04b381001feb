// The per-pixel shading kernels of the CPU renderer: one tight loop per
// mode over a run of object samples, through the shared formulas.
#ifndef RELIEF_STIMULI_INTERNAL_KERNELS_H_
#define RELIEF_STIMULI_INTERNAL_KERNELS_H_

#include <cstddef>
#include <cstdint>

#include "stimuli/internal/kernel_types.h"
#include "stimuli/shading.h"

namespace relief::stimuli::internal {

/// Writes the gray value of each sample to out[0 .. count). Groups of
/// samples whose cos(theta) are all <= skip_cos are set to 0 without
/// evaluating the model or reading the texture. Uses the AVX2 kernels when
/// the CPU has them, the scalar ones otherwise (and for the tail).
void ShadeRun(Mode mode, const KernelTables& tables, const KernelInput& in,
              float* out);

/// The best instruction set of this CPU (AVX-512 needs F, BW, DQ, VL;
/// AVX2 needs FMA and F16C), capped by the environment variable
/// RELIEF_ISA=scalar|avx2|avx512 when it is set.
Isa BestIsa();

/// ShadeRun with a given instruction set (which the CPU must have; tests
/// and benchmarks compare them). All give the same values up to float
/// rounding of the same formula.
void ShadeRunIsa(Isa isa, Mode mode, const KernelTables& tables,
                 const KernelInput& in, float* out);

/// Expands gray values to RGB: out[3i + c] = gain[3 texel_i + c] * gray[i].
void ColorizeRun(const float* gain, const uint32_t* texel, const float* gray,
                 size_t count, float* out);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_KERNELS_H_
