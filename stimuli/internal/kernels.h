// The per-pixel shading kernels of the CPU renderer: one tight loop per
// mode over a run of object samples, through the shared formulas.
#ifndef RELIEF_STIMULI_INTERNAL_KERNELS_H_
#define RELIEF_STIMULI_INTERNAL_KERNELS_H_

#include <cstddef>
#include <cstdint>

#include "kernel_types.h"
#include "relief/stimuli/shading.h"

namespace relief::stimuli::internal {

/// Writes the gray value of each sample to out[0 .. count). Groups of
/// samples whose cos(theta) are all <= skip_cos are set to 0 without
/// evaluating the model or reading the texture. Uses the kernels of
/// ActiveIsa() (the best the CPU has unless capped), the scalar ones for
/// the tail.
void ShadeRun(Mode mode, const KernelTables& tables, const KernelInput& in,
              float* out);

/// The best instruction set of this CPU (AVX-512 needs F, BW, DQ, VL;
/// AVX2 needs FMA and F16C), capped by the environment variable
/// RELIEF_ISA=scalar|avx2|avx512 when it is set.
Isa BestIsa();

/// The instruction set ShadeRun (and so the renderer) uses: BestIsa(),
/// or lower after SetActiveIsa().
Isa ActiveIsa();

/// Caps the instruction set of ShadeRun at `isa` (the lower of it and
/// BestIsa()) for the rest of the process, or until the next call: for
/// benchmarks and tests that compare instruction sets through the whole
/// renderer in one run. Not to be called while a render is running.
void SetActiveIsa(Isa isa);

/// The samples the vector kernels of `isa` take at a time (16, 8; 1 for
/// scalar): a run whose length is a multiple of it has no scalar tail.
size_t KernelWidth(Isa isa);

/// "scalar", "avx2", "avx512".
const char* IsaName(Isa isa);

/// ShadeRun with a given instruction set (which the CPU must have; tests
/// and benchmarks compare them). All give the same values up to float
/// rounding of the same formula.
void ShadeRunIsa(Isa isa, Mode mode, const KernelTables& tables,
                 const KernelInput& in, float* out);

/// Expands gray values to RGB: out[3i + c] = min(gain[3 texel_i + c] *
/// gray[i], 1).
void ColorizeRun(const float* gain, const uint32_t* texel, const float* gray,
                 size_t count, float* out);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_KERNELS_H_
