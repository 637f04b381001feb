// The AVX2 + FMA kernels (kernels_avx2.cc). Each processes the largest
// multiple of eight samples from the start of the run and returns how many
// it did; the caller finishes the rest with the scalar kernel. Call only on
// CPUs with AVX2 and FMA.
#ifndef RELIEF_STIMULI_INTERNAL_KERNELS_SIMD_H_
#define RELIEF_STIMULI_INTERNAL_KERNELS_SIMD_H_

#include <cstddef>

#include "stimuli/internal/kernel_types.h"

namespace relief::stimuli::internal {

size_t WarpRunAvx2(const KernelTables& tables, const KernelInput& in,
                   float* out);
size_t DiffuseRunAvx2(const KernelTables& tables, const KernelInput& in,
                      float* out);
size_t BlackshotRunAvx2(const KernelTables& tables, const KernelInput& in,
                        float* out);
size_t Shade25DRunAvx2(const KernelTables& tables, const KernelInput& in,
                       float* out);

/// True when this CPU runs the AVX2 + FMA kernels (and the environment
/// variable RELIEF_NO_SIMD is unset).
bool UseAvx2Kernels();

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_KERNELS_SIMD_H_
