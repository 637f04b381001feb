// Plain data passed to the shading kernels (no includes with inline code,
// so that the AVX2 and AVX-512 translation units can use it safely).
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

/// The per-texel tables a kernel reads (see relief/stimuli/tables.h).
struct KernelTables {
  const float* t = nullptr;           // warp, diffuse, blackshot
  const uint32_t* ab_half = nullptr;  // 2.5d: A | B << 16, binary16
  const float* black_cos = nullptr;   // blackshot
  float skip_cos = -2.0f;             // certainly dark at or below
};

/// Instruction sets the kernels are written for, slowest first.
enum class Isa { kScalar = 0, kAvx2 = 1, kAvx512 = 2 };

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_KERNEL_TYPES_H_
