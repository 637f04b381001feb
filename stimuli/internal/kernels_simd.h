// The vectorized kernels: AVX2 + FMA + F16C (kernels_avx2.cc, eight samples
// at a time) and AVX-512 (kernels_avx512.cc, sixteen). Each processes the
// largest multiple of its width from the start of the run and returns how
// many samples it did; the caller finishes the rest with the scalar kernel.
// Call only on CPUs that have the instructions (see BestIsa()).
#ifndef RELIEF_STIMULI_INTERNAL_KERNELS_SIMD_H_
#define RELIEF_STIMULI_INTERNAL_KERNELS_SIMD_H_

#include <cstddef>

#include "kernel_types.h"

namespace relief::stimuli::internal {

size_t WarpRunAvx2(const KernelTables& tables, const KernelInput& in,
                   float* out);
size_t DiffuseRunAvx2(const KernelTables& tables, const KernelInput& in,
                      float* out);
size_t BlackshotRunAvx2(const KernelTables& tables, const KernelInput& in,
                        float* out);
size_t Shade25DRunAvx2(const KernelTables& tables, const KernelInput& in,
                       float* out);

size_t WarpRunAvx512(const KernelTables& tables, const KernelInput& in,
                     float* out);
size_t DiffuseRunAvx512(const KernelTables& tables, const KernelInput& in,
                        float* out);
size_t BlackshotRunAvx512(const KernelTables& tables, const KernelInput& in,
                          float* out);
size_t Shade25DRunAvx512(const KernelTables& tables, const KernelInput& in,
                         float* out);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_KERNELS_SIMD_H_
