#include "stimuli/internal/kernels.h"

#include <algorithm>
#include <cstdlib>

#include "stimuli/internal/formula.h"
#include "stimuli/internal/kernels_simd.h"

namespace relief::stimuli::internal {

bool UseAvx2Kernels() {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool use = __builtin_cpu_supports("avx2") &&
                          __builtin_cpu_supports("fma") &&
                          std::getenv("RELIEF_NO_SIMD") == nullptr;
  return use;
#else
  return false;
#endif
}

namespace {

inline float Cosine(const KernelInput& in, size_t i) {
  return std::clamp(in.nx[i] * in.lx + in.ny[i] * in.ly + in.nz[i] * in.lz,
                    -1.0f, 1.0f);
}

// The scalar kernels, from sample `begin` to the end of the run. A sample at
// or below skip_cos is certainly 0 and is not evaluated.
void WarpScalar(const KernelTables& tb, const KernelInput& in, size_t begin,
                float* out) {
  for (size_t i = begin; i < in.count; ++i) out[i] = tb.t[in.texel[i]];
}

void DiffuseScalar(const KernelTables& tb, const KernelInput& in,
                   size_t begin, float* out) {
  for (size_t i = begin; i < in.count; ++i) {
    const float c = Cosine(in, i);
    out[i] = c > tb.skip_cos ? formula::ReliefDiffuse(tb.t[in.texel[i]], c)
                             : 0.0f;
  }
}

void BlackshotScalar(const KernelTables& tb, const KernelInput& in,
                     size_t begin, float* out) {
  for (size_t i = begin; i < in.count; ++i) {
    const float c = Cosine(in, i);
    const uint32_t j = in.texel[i];
    out[i] = c > tb.skip_cos
                 ? formula::ReliefBlackshot(tb.t[j], tb.black_cos[j], c)
                 : 0.0f;
  }
}

void Shade25DScalar(const KernelTables& tb, const KernelInput& in,
                    size_t begin, float* out) {
  for (size_t i = begin; i < in.count; ++i) {
    const float c = Cosine(in, i);
    const uint32_t j = in.texel[i];
    out[i] = c > tb.skip_cos
                 ? formula::Relief25D(tb.ab[2 * j], tb.ab[2 * j + 1], c)
                 : 0.0f;
  }
}

}  // namespace

void ShadeRun(Mode mode, const KernelTables& tables, const KernelInput& in,
              float* out) {
  const bool simd = UseAvx2Kernels();
  size_t done = 0;
  switch (mode) {
    case Mode::kWarp:
      if (simd) done = WarpRunAvx2(tables, in, out);
      WarpScalar(tables, in, done, out);
      return;
    case Mode::kDiffuse:
      if (simd) done = DiffuseRunAvx2(tables, in, out);
      DiffuseScalar(tables, in, done, out);
      return;
    case Mode::kBlackshot:
      if (simd) done = BlackshotRunAvx2(tables, in, out);
      BlackshotScalar(tables, in, done, out);
      return;
    case Mode::k25D:
      if (simd) done = Shade25DRunAvx2(tables, in, out);
      Shade25DScalar(tables, in, done, out);
      return;
  }
}

void ShadeRunScalar(Mode mode, const KernelTables& tables,
                    const KernelInput& in, float* out) {
  switch (mode) {
    case Mode::kWarp:
      WarpScalar(tables, in, 0, out);
      return;
    case Mode::kDiffuse:
      DiffuseScalar(tables, in, 0, out);
      return;
    case Mode::kBlackshot:
      BlackshotScalar(tables, in, 0, out);
      return;
    case Mode::k25D:
      Shade25DScalar(tables, in, 0, out);
      return;
  }
}

void ColorizeRun(const float* gain, const uint32_t* texel, const float* gray,
                 size_t count, float* out) {
  for (size_t i = 0; i < count; ++i) {
    const float* g = gain + 3 * size_t(texel[i]);
    out[3 * i] = g[0] * gray[i];
    out[3 * i + 1] = g[1] * gray[i];
    out[3 * i + 2] = g[2] * gray[i];
  }
}

}  // namespace relief::stimuli::internal
