// Plain data passed to the shading kernels (no includes with inline code,
// so that the AVX2 translation unit can use it safely).
#ifndef RELIEF_STIMULI_INTERNAL_KERNEL_TYPES_H_
#define RELIEF_STIMULI_INTERNAL_KERNEL_TYPES_H_

#include <cstddef>
#include <cstdint>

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

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_KERNEL_TYPES_H_
