// The per-pixel shading kernels of the CPU renderer: one tight loop per
// mode over a run of object samples, through the shared formulas.
#ifndef RELIEF_STIMULI_INTERNAL_KERNELS_H_
#define RELIEF_STIMULI_INTERNAL_KERNELS_H_

#include <cstddef>
#include <cstdint>

#include "stimuli/shading.h"

namespace relief::stimuli::internal {

/// The inputs of one run of `count` samples.
struct KernelInput {
  const float* nx;
  const float* ny;
  const float* nz;
  const uint32_t* texel;
  size_t count;
  float lx, ly, lz;  // unit direction to the light
};

/// The per-texel tables a kernel reads (see stimuli/tables.h).
struct KernelTables {
  const float* t = nullptr;          // warp, diffuse, blackshot
  const float* ab = nullptr;         // 2.5d, interleaved
  const float* black_cos = nullptr;  // blackshot
  float skip_cos = -2.0f;            // certainly dark at or below
};

/// Writes the gray value of each sample to out[0 .. count). Blocks of
/// samples whose cos(theta) are all <= skip_cos are set to 0 without
/// evaluating the model or reading the texture.
void ShadeRun(Mode mode, const KernelTables& tables, const KernelInput& in,
              float* out);

/// Expands gray values to RGB: out[3i + c] = gain[3 texel_i + c] * gray[i].
void ColorizeRun(const float* gain, const uint32_t* texel, const float* gray,
                 size_t count, float* out);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_KERNELS_H_
