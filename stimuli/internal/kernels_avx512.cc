// The shading kernels for AVX-512 (F, BW, DQ, VL), sixteen samples at a
// time, through the same shared formulas (shading_formula.inc) on a 16-wide
// float type. Compiled with the AVX-512 flags and only called after a
// runtime CPU check (kernels.cc); it includes nothing whose inline functions
// other files share. Samples are skipped sixteen at a time when all of them
// are certainly dark.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "kernels_simd.h"

namespace relief::stimuli::internal {

namespace {

// A 16-wide float with the GLSL-like operations the formulas use.
struct F16 {
  __m512 v;
  F16(float x) : v(_mm512_set1_ps(x)) {}  // NOLINT: literals convert
  F16(__m512 x) : v(x) {}                 // NOLINT
};
inline F16 operator+(F16 a, F16 b) { return _mm512_add_ps(a.v, b.v); }
inline F16 operator-(F16 a, F16 b) { return _mm512_sub_ps(a.v, b.v); }
inline F16 operator*(F16 a, F16 b) { return _mm512_mul_ps(a.v, b.v); }
inline F16 max(F16 a, F16 b) { return _mm512_max_ps(a.v, b.v); }
inline F16 min(F16 a, F16 b) { return _mm512_min_ps(a.v, b.v); }
inline F16 clamp(F16 x, F16 lo, F16 hi) { return min(max(x, lo), hi); }
inline F16 sqrt(F16 a) { return _mm512_sqrt_ps(a.v); }
// step(edge, x): 0 where x < edge, 1 elsewhere.
inline F16 step(F16 edge, F16 x) {
  const __mmask16 ge = _mm512_cmp_ps_mask(x.v, edge.v, _CMP_NLT_UQ);
  return _mm512_maskz_mov_ps(ge, _mm512_set1_ps(1.0f));
}

#define RELIEF_FN inline
#define RELIEF_FLOAT F16
#include "shading_formula.inc"
#undef RELIEF_FLOAT
#undef RELIEF_FN

// cos(theta) of samples i .. i+15, clamped to [-1, 1].
inline __m512 Cos16(const KernelInput& in, size_t i) {
  __m512 c = _mm512_mul_ps(_mm512_loadu_ps(in.nz + i), _mm512_set1_ps(in.lz));
  c = _mm512_fmadd_ps(_mm512_loadu_ps(in.ny + i), _mm512_set1_ps(in.ly), c);
  c = _mm512_fmadd_ps(_mm512_loadu_ps(in.nx + i), _mm512_set1_ps(in.lx), c);
  return _mm512_min_ps(_mm512_max_ps(c, _mm512_set1_ps(-1.0f)),
                       _mm512_set1_ps(1.0f));
}

inline bool AnyLit(__m512 c, float skip_cos) {
  return _mm512_cmp_ps_mask(c, _mm512_set1_ps(skip_cos), _CMP_GT_OQ) != 0;
}

inline __m512i Index16(const KernelInput& in, size_t i) {
  return _mm512_loadu_si512(in.texel + i);
}

inline __m512 Gather(const float* table, __m512i idx) {
  return _mm512_i32gather_ps(idx, table, 4);
}

}  // namespace

size_t WarpRunAvx512(const KernelTables& tb, const KernelInput& in,
                     float* out) {
  size_t i = 0;
  for (; i + 16 <= in.count; i += 16) {
    _mm512_storeu_ps(out + i, Gather(tb.t, Index16(in, i)));
  }
  return i;
}

size_t DiffuseRunAvx512(const KernelTables& tb, const KernelInput& in,
                        float* out) {
  size_t i = 0;
  for (; i + 16 <= in.count; i += 16) {
    const __m512 c = Cos16(in, i);
    if (!AnyLit(c, tb.skip_cos)) {
      _mm512_storeu_ps(out + i, _mm512_setzero_ps());
      continue;
    }
    const __m512 t = Gather(tb.t, Index16(in, i));
    _mm512_storeu_ps(out + i, ReliefDiffuse(t, c).v);
  }
  return i;
}

size_t BlackshotRunAvx512(const KernelTables& tb, const KernelInput& in,
                          float* out) {
  size_t i = 0;
  for (; i + 16 <= in.count; i += 16) {
    const __m512 c = Cos16(in, i);
    if (!AnyLit(c, tb.skip_cos)) {
      _mm512_storeu_ps(out + i, _mm512_setzero_ps());
      continue;
    }
    const __m512i idx = Index16(in, i);
    _mm512_storeu_ps(
        out + i,
        ReliefBlackshot(Gather(tb.t, idx), Gather(tb.black_cos, idx), c).v);
  }
  return i;
}

size_t Shade25DRunAvx512(const KernelTables& tb, const KernelInput& in,
                         float* out) {
  size_t i = 0;
  for (; i + 16 <= in.count; i += 16) {
    const __m512 c = Cos16(in, i);
    if (!AnyLit(c, tb.skip_cos)) {
      _mm512_storeu_ps(out + i, _mm512_setzero_ps());
      continue;
    }
    // One 32-bit gather per sample, as diffuse: A | B << 16 in binary16.
    const __m512i g = _mm512_i32gather_epi32(
        Index16(in, i), reinterpret_cast<const int*>(tb.ab_half), 4);
    const __m512 a = _mm512_cvtph_ps(_mm512_cvtepi32_epi16(g));
    const __m512 b =
        _mm512_cvtph_ps(_mm512_cvtepi32_epi16(_mm512_srli_epi32(g, 16)));
    _mm512_storeu_ps(out + i, Relief25D(a, b, c).v);
  }
  return i;
}

}  // namespace relief::stimuli::internal
