// The shading kernels for AVX2 + FMA, eight samples at a time, through the
// same shared formulas (shading_formula.inc) on an 8-wide float type. This
// file is compiled with -mavx2 -mfma and only called after a runtime CPU
// check (kernels.cc); it includes nothing whose inline functions other
// files share.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "stimuli/internal/kernels_simd.h"

namespace relief::stimuli::internal {

namespace {

// An 8-wide float with the GLSL-like operations the formulas use.
struct F8 {
  __m256 v;
  F8(float x) : v(_mm256_set1_ps(x)) {}  // NOLINT: literals convert
  F8(__m256 x) : v(x) {}                 // NOLINT
};
inline F8 operator+(F8 a, F8 b) { return _mm256_add_ps(a.v, b.v); }
inline F8 operator-(F8 a, F8 b) { return _mm256_sub_ps(a.v, b.v); }
inline F8 operator*(F8 a, F8 b) { return _mm256_mul_ps(a.v, b.v); }
inline F8 max(F8 a, F8 b) { return _mm256_max_ps(a.v, b.v); }
inline F8 min(F8 a, F8 b) { return _mm256_min_ps(a.v, b.v); }
inline F8 clamp(F8 x, F8 lo, F8 hi) { return min(max(x, lo), hi); }
inline F8 sqrt(F8 a) { return _mm256_sqrt_ps(a.v); }
// step(edge, x): 0 where x < edge, 1 elsewhere.
inline F8 step(F8 edge, F8 x) {
  return _mm256_and_ps(_mm256_cmp_ps(x.v, edge.v, _CMP_NLT_UQ),
                       _mm256_set1_ps(1.0f));
}

#define RELIEF_FN inline
#define RELIEF_FLOAT F8
#include "stimuli/shading_formula.inc"
#undef RELIEF_FLOAT
#undef RELIEF_FN

// cos(theta) of samples i .. i+7, clamped to [-1, 1].
inline __m256 Cos8(const KernelInput& in, size_t i) {
  const __m256 x = _mm256_loadu_ps(in.nx + i);
  const __m256 y = _mm256_loadu_ps(in.ny + i);
  const __m256 z = _mm256_loadu_ps(in.nz + i);
  __m256 c = _mm256_mul_ps(z, _mm256_set1_ps(in.lz));
  c = _mm256_fmadd_ps(y, _mm256_set1_ps(in.ly), c);
  c = _mm256_fmadd_ps(x, _mm256_set1_ps(in.lx), c);
  return _mm256_min_ps(_mm256_max_ps(c, _mm256_set1_ps(-1.0f)),
                       _mm256_set1_ps(1.0f));
}

// True when some lane is above the skip threshold (needs evaluating).
inline bool AnyLit(__m256 c, float skip_cos) {
  return _mm256_movemask_ps(
             _mm256_cmp_ps(c, _mm256_set1_ps(skip_cos), _CMP_GT_OQ)) != 0;
}

inline __m256i Index8(const KernelInput& in, size_t i) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(in.texel + i));
}

// (A, B) pairs of eight texels: two 4 x 64-bit gathers, then deinterleaved.
inline void GatherAB(const float* ab, __m256i idx, __m256* a, __m256* b) {
  // The masked form (all lanes on) avoids GCC 12's false "uninitialized"
  // warning on the plain gather's undefined source.
  const double* pairs = reinterpret_cast<const double*>(ab);
  const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
  const __m256 lo = _mm256_castpd_ps(_mm256_mask_i32gather_pd(
      _mm256_setzero_pd(), pairs, _mm256_castsi256_si128(idx), all, 8));
  const __m256 hi = _mm256_castpd_ps(_mm256_mask_i32gather_pd(
      _mm256_setzero_pd(), pairs, _mm256_extracti128_si256(idx, 1), all, 8));
  // lo = A0 B0 A1 B1 | A2 B2 A3 B3, hi = A4 B4 A5 B5 | A6 B6 A7 B7.
  const __m256 as = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(2, 0, 2, 0));
  const __m256 bs = _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(3, 1, 3, 1));
  // as = A0 A1 A4 A5 | A2 A3 A6 A7: swap the middle 64-bit lanes.
  *a = _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(as), 0xD8));
  *b = _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(bs), 0xD8));
}

}  // namespace

size_t WarpRunAvx2(const KernelTables& tb, const KernelInput& in, float* out) {
  size_t i = 0;
  for (; i + 8 <= in.count; i += 8) {
    _mm256_storeu_ps(out + i, _mm256_i32gather_ps(tb.t, Index8(in, i), 4));
  }
  return i;
}

size_t DiffuseRunAvx2(const KernelTables& tb, const KernelInput& in,
                      float* out) {
  size_t i = 0;
  for (; i + 8 <= in.count; i += 8) {
    const __m256 c = Cos8(in, i);
    if (!AnyLit(c, tb.skip_cos)) {
      _mm256_storeu_ps(out + i, _mm256_setzero_ps());
      continue;
    }
    const __m256 t = _mm256_i32gather_ps(tb.t, Index8(in, i), 4);
    _mm256_storeu_ps(out + i, ReliefDiffuse(t, c).v);
  }
  return i;
}

size_t BlackshotRunAvx2(const KernelTables& tb, const KernelInput& in,
                        float* out) {
  size_t i = 0;
  for (; i + 8 <= in.count; i += 8) {
    const __m256 c = Cos8(in, i);
    if (!AnyLit(c, tb.skip_cos)) {
      _mm256_storeu_ps(out + i, _mm256_setzero_ps());
      continue;
    }
    const __m256i idx = Index8(in, i);
    const __m256 t = _mm256_i32gather_ps(tb.t, idx, 4);
    const __m256 bc = _mm256_i32gather_ps(tb.black_cos, idx, 4);
    _mm256_storeu_ps(out + i, ReliefBlackshot(t, bc, c).v);
  }
  return i;
}

size_t Shade25DRunAvx2(const KernelTables& tb, const KernelInput& in,
                       float* out) {
  size_t i = 0;
  for (; i + 8 <= in.count; i += 8) {
    const __m256 c = Cos8(in, i);
    if (!AnyLit(c, tb.skip_cos)) {
      _mm256_storeu_ps(out + i, _mm256_setzero_ps());
      continue;
    }
    __m256 a, b;
    GatherAB(tb.ab, Index8(in, i), &a, &b);
    _mm256_storeu_ps(out + i, Relief25D(a, b, c).v);
  }
  return i;
}

}  // namespace relief::stimuli::internal
