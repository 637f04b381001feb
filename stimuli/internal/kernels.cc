#include "stimuli/internal/kernels.h"

#include <algorithm>
#include <cstring>

#include "stimuli/internal/formula.h"

// Kernels are compiled for AVX2+FMA and for the baseline; the loader picks
// the best one the CPU supports.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define RELIEF_MULTIVERSION \
  __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define RELIEF_MULTIVERSION
#endif

namespace relief::stimuli::internal {

namespace {

constexpr size_t kBlock = 64;

// cos(theta) of each sample in [0, n), clamped to [-1, 1]; returns the
// largest.
inline float Cosines(const KernelInput& in, size_t begin, size_t n, float* c) {
  float most = -2.0f;
  for (size_t k = 0; k < n; ++k) {
    const size_t i = begin + k;
    float v = in.nx[i] * in.lx + in.ny[i] * in.ly + in.nz[i] * in.lz;
    v = std::clamp(v, -1.0f, 1.0f);
    c[k] = v;
    most = std::max(most, v);
  }
  return most;
}

RELIEF_MULTIVERSION
void WarpRun(const KernelTables& tb, const KernelInput& in, float* out) {
  const float* __restrict t = tb.t;
  const uint32_t* __restrict texel = in.texel;
  for (size_t i = 0; i < in.count; ++i) out[i] = t[texel[i]];
}

RELIEF_MULTIVERSION
void DiffuseRun(const KernelTables& tb, const KernelInput& in, float* out) {
  const float* __restrict t = tb.t;
  alignas(64) float c[kBlock];
  for (size_t b = 0; b < in.count; b += kBlock) {
    const size_t n = std::min(kBlock, in.count - b);
    if (!(Cosines(in, b, n, c) > tb.skip_cos)) {
      std::memset(out + b, 0, n * sizeof(float));
      continue;
    }
    const uint32_t* __restrict texel = in.texel + b;
    float* __restrict o = out + b;
    for (size_t k = 0; k < n; ++k) {
      o[k] = formula::ReliefDiffuse(t[texel[k]], c[k]);
    }
  }
}

RELIEF_MULTIVERSION
void BlackshotRun(const KernelTables& tb, const KernelInput& in, float* out) {
  const float* __restrict t = tb.t;
  const float* __restrict bc = tb.black_cos;
  alignas(64) float c[kBlock];
  for (size_t b = 0; b < in.count; b += kBlock) {
    const size_t n = std::min(kBlock, in.count - b);
    if (!(Cosines(in, b, n, c) > tb.skip_cos)) {
      std::memset(out + b, 0, n * sizeof(float));
      continue;
    }
    const uint32_t* __restrict texel = in.texel + b;
    float* __restrict o = out + b;
    for (size_t k = 0; k < n; ++k) {
      const uint32_t j = texel[k];
      o[k] = formula::ReliefBlackshot(t[j], bc[j], c[k]);
    }
  }
}

RELIEF_MULTIVERSION
void Shade25DRun(const KernelTables& tb, const KernelInput& in, float* out) {
  const float* __restrict ab = tb.ab;
  alignas(64) float c[kBlock];
  for (size_t b = 0; b < in.count; b += kBlock) {
    const size_t n = std::min(kBlock, in.count - b);
    if (!(Cosines(in, b, n, c) > tb.skip_cos)) {
      std::memset(out + b, 0, n * sizeof(float));
      continue;
    }
    const uint32_t* __restrict texel = in.texel + b;
    float* __restrict o = out + b;
    for (size_t k = 0; k < n; ++k) {
      const uint32_t j = texel[k];
      o[k] = formula::Relief25D(ab[2 * j], ab[2 * j + 1], c[k]);
    }
  }
}

}  // namespace

void ShadeRun(Mode mode, const KernelTables& tables, const KernelInput& in,
              float* out) {
  switch (mode) {
    case Mode::kWarp:
      WarpRun(tables, in, out);
      return;
    case Mode::kDiffuse:
      DiffuseRun(tables, in, out);
      return;
    case Mode::kBlackshot:
      BlackshotRun(tables, in, out);
      return;
    case Mode::k25D:
      Shade25DRun(tables, in, out);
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
