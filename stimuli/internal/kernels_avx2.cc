// The shading kernels for AVX2 + FMA + F16C, eight samples at a time,
// through the same shared formulas (shading_formula.inc) on an 8-wide float
// type. This file is compiled with -mavx2 -mfma -mf16c and only called after
// a runtime CPU check (kernels.cc); it includes nothing whose inline
// functions other files share.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "kernels_simd.h"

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
#include "shading_formula.inc"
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

// Eight floats by index (the masked form, all lanes on, avoids GCC 12's
// false "uninitialized" warning on the plain gather's undefined source).
inline __m256 Gather(const float* table, __m256i idx) {
  return _mm256_mask_i32gather_ps(_mm256_setzero_ps(), table, idx,
                                  _mm256_castsi256_ps(_mm256_set1_epi32(-1)),
                                  4);
}

inline __m256i Index8(const KernelInput& in, size_t i) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(in.texel + i));
}

// (A, B) of eight texels from their packed binary16 words: one gather, one
// in-lane byte shuffle that puts each 128-bit lane's four A halves before
// its four B halves, one cross-lane permute that joins the lanes' A and B,
// and the two conversions.
inline void GatherAB(const uint32_t* ab_half, __m256i idx, __m256* a,
                     __m256* b) {
  const __m256i g = _mm256_mask_i32gather_epi32(
      _mm256_setzero_si256(), reinterpret_cast<const int*>(ab_half), idx,
      _mm256_set1_epi32(-1), 4);
  // Per lane: A0..A3 B0..B3 (bytes 0,1 4,5 8,9 12,13, then 2,3 6,7 ...).
  const __m256i split = _mm256_shuffle_epi8(
      g,
      _mm256_setr_epi8(0, 1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15, 0,
                       1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15));
  // A0..A3 A4..A7 | B0..B3 B4..B7.
  const __m256i packed = _mm256_permute4x64_epi64(split, 0xD8);
  *a = _mm256_cvtph_ps(_mm256_castsi256_si128(packed));
  *b = _mm256_cvtph_ps(_mm256_extracti128_si256(packed, 1));
}

}  // namespace

size_t WarpRunAvx2(const KernelTables& tb, const KernelInput& in, float* out) {
  size_t i = 0;
  for (; i + 8 <= in.count; i += 8) {
    _mm256_storeu_ps(out + i, Gather(tb.t, Index8(in, i)));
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
    const __m256 t = Gather(tb.t, Index8(in, i));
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
    const __m256 t = Gather(tb.t, idx);
    const __m256 bc = Gather(tb.black_cos, idx);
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
    GatherAB(tb.ab_half, Index8(in, i), &a, &b);
    _mm256_storeu_ps(out + i, Relief25D(a, b, c).v);
  }
  return i;
}

}  // namespace relief::stimuli::internal
