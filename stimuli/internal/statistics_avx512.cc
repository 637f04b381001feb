// The statistics passes (statistics_pass.h) for AVX-512 (F, BW, DQ, VL),
// blocks of 32 values: sums in eight double lanes, the tests and the levels
// of float values sixteen at a time in float. Compiled with the AVX-512
// flags and -ffp-contract=off (the one fused multiply-add below is an
// explicit intrinsic that decides a sign exactly), only called after a
// runtime CPU check; it includes nothing whose inline functions other files
// share.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#include "statistics_pass.h"

namespace relief::stimuli::internal {

namespace {

struct Lanes {
  __m512d s, c;
};

inline Lanes LoadLanes(const StatLanes& l) {
  return {_mm512_loadu_pd(l.s), _mm512_loadu_pd(l.c)};
}

inline void StoreLanes(const Lanes& a, StatLanes* l) {
  _mm512_storeu_pd(l->s, a.s);
  _mm512_storeu_pd(l->c, a.c);
}

inline void TwoSum(Lanes& a, __m512d x) {
  const __m512d t = _mm512_add_pd(a.s, x);
  const __m512d z = _mm512_sub_pd(t, a.s);
  a.c =
      _mm512_add_pd(a.c, _mm512_add_pd(_mm512_sub_pd(a.s, _mm512_sub_pd(t, z)),
                                       _mm512_sub_pd(x, z)));
  a.s = t;
}

inline __mmask8 Tail8(size_t begin, size_t n) {
  return begin >= n ? 0 : n - begin >= 8 ? 0xff : (1u << (n - begin)) - 1;
}
inline __mmask16 Tail16(size_t begin, size_t n) {
  return begin >= n ? 0 : n - begin >= 16 ? 0xffff : (1u << (n - begin)) - 1;
}

// Mask bytes [0, 16) under k that are non-zero (all of k without a mask).
inline __mmask16 MaskBytes(const uint8_t* mask, __mmask16 k) {
  if (!mask) return k;
  return _mm_mask_cmpneq_epi8_mask(k, _mm_maskz_loadu_epi8(k, mask),
                                   _mm_setzero_si128());
}

// Finite lanes of a float or double vector (not NaN, not infinite).
constexpr int kNotFinite = 0x01 | 0x08 | 0x10 | 0x80;
inline __mmask16 Finite(__m512 x) {
  return __mmask16(~_mm512_fpclass_ps_mask(x, kNotFinite));
}
inline __mmask8 Finite(__m512d x) {
  return __mmask8(~_mm512_fpclass_pd_mask(x, kNotFinite));
}

// lround(255 clamp(x, 0, 1)) of sixteen floats, exactly as in double: the
// float product is truncated, lowered by one where it rounded up to an
// integer above the exact 255 x, and raised by one where 255 x - (t + 1/2)
// >= 0; the fused multiply-adds give those signs exactly.
inline __m512i Level(__m512 x) {
  const __m512 xc = _mm512_min_ps(_mm512_max_ps(x, _mm512_setzero_ps()),
                                  _mm512_set1_ps(1.0f));
  const __m512 k255 = _mm512_set1_ps(255.0f);
  __m512i t = _mm512_cvttps_epi32(_mm512_mul_ps(xc, k255));
  __m512 tf = _mm512_cvtepi32_ps(t);
  const __mmask16 over = _mm512_cmp_ps_mask(_mm512_fmsub_ps(xc, k255, tf),
                                            _mm512_setzero_ps(), _CMP_LT_OQ);
  t = _mm512_mask_sub_epi32(t, over, t, _mm512_set1_epi32(1));
  tf = _mm512_mask_sub_ps(tf, over, tf, _mm512_set1_ps(1.0f));
  const __mmask16 up = _mm512_cmp_ps_mask(
      _mm512_fmsub_ps(xc, k255, _mm512_add_ps(tf, _mm512_set1_ps(0.5f))),
      _mm512_setzero_ps(), _CMP_GE_OQ);
  return _mm512_mask_add_epi32(t, up, t, _mm512_set1_epi32(1));
}

// The same for eight doubles.
inline __m256i Level(__m512d x) {
  const __m512d xc =
      _mm512_min_pd(_mm512_max_pd(x, _mm512_setzero_pd()), _mm512_set1_pd(1.0));
  const __m512d y = _mm512_mul_pd(_mm512_set1_pd(255.0), xc);
  const __m256i t = _mm512_cvttpd_epi32(y);
  const __mmask8 up = _mm512_cmp_pd_mask(
      _mm512_sub_pd(y, _mm512_cvtepi32_pd(t)), _mm512_set1_pd(0.5), _CMP_GE_OQ);
  return _mm256_mask_add_epi32(t, up, t, _mm256_set1_epi32(1));
}

// The largest float <= b (so that float x <= it exactly when x <= b).
inline float FloatAtOrBelow(double b) {
  float f = float(b);
  if (double(f) > b) {
    f = _mm_cvtss_f32(_mm_castsi128_ps(
        _mm_sub_epi32(_mm_castps_si128(_mm_set_ss(f)), _mm_set1_epi32(1))));
  }
  return f;
}

// The cache lines of the block of 32 values 4 KiB ahead of `v`: the long
// chains of sums in these loops keep the out-of-order window from reaching
// that far on its own, and an image larger than the caches was read at a
// quarter of the memory's bandwidth (docs/PERFORMANCE.md, "Statistics of a
// render from levels"). A prefetch past the end is harmless.
template <typename T>
inline void PrefetchBlock(const T* v) {
  const char* p = reinterpret_cast<const char*>(v) + 4096;
  for (size_t line = 0; line < 32 * sizeof(T); line += 64) {
    _mm_prefetch(p + line, _MM_HINT_T0);
  }
}

// One block of 32 values: four rows of eight, row r = values [8r, 8r + 8).
// Each row's values as doubles (0 where excluded), its inclusion mask, and
// (for pass 1) its black count and levels (256 where excluded).
struct Block {
  __m512d x[4];
  __mmask8 ok[4];
};

inline void LoadBlock(const float* v, const uint8_t* mask, size_t i, size_t n,
                      Block* b, __m512i* level, int* black, float black_f,
                      int* in_mask) {
  for (int h = 0; h < 2; ++h) {
    const __mmask16 k = Tail16(i + 16 * h, n);
    const __m512 x = _mm512_maskz_loadu_ps(k, v + 16 * h);
    const __mmask16 m = MaskBytes(mask ? mask + 16 * h : nullptr, k);
    const __mmask16 ok = m & Finite(x);
    if (in_mask) *in_mask += __builtin_popcount(m);
    const __m512 xs = _mm512_maskz_mov_ps(ok, x);
    b->x[2 * h] = _mm512_cvtps_pd(_mm512_castps512_ps256(xs));
    b->x[2 * h + 1] = _mm512_cvtps_pd(
        _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(xs), 1)));
    b->ok[2 * h] = __mmask8(ok);
    b->ok[2 * h + 1] = __mmask8(ok >> 8);
    if (level) {
      *black += __builtin_popcount(
          _mm512_mask_cmp_ps_mask(ok, x, _mm512_set1_ps(black_f), _CMP_LE_OQ));
      level[h] = _mm512_mask_mov_epi32(_mm512_set1_epi32(256), ok, Level(x));
    }
  }
}

inline void LoadBlock(const double* v, const uint8_t* mask, size_t i, size_t n,
                      Block* b, __m512i* level, int* black, double black_d,
                      int* in_mask) {
  for (int r = 0; r < 4; ++r) {
    const __mmask8 k = Tail8(i + 8 * r, n);
    const __m512d x = _mm512_maskz_loadu_pd(k, v + 8 * r);
    const __mmask8 m = __mmask8(MaskBytes(mask ? mask + 8 * r : nullptr, k));
    const __mmask8 ok = m & Finite(x);
    if (in_mask) *in_mask += __builtin_popcount(m);
    b->x[r] = _mm512_maskz_mov_pd(ok, x);
    b->ok[r] = ok;
    if (level) {
      *black += __builtin_popcount(
          _mm512_mask_cmp_pd_mask(ok, x, _mm512_set1_pd(black_d), _CMP_LE_OQ));
      const __m256i lv =
          _mm256_mask_mov_epi32(_mm256_set1_epi32(256), ok, Level(x));
      if (r % 2 == 0) {
        level[r / 2] = _mm512_castsi256_si512(lv);
      } else {
        level[r / 2] = _mm512_inserti64x4(level[r / 2], lv, 1);
      }
    }
  }
}

// Row sums of a block: ((row0 + row1) + row2) + row3, as the scalar pass.
inline __m512d RowSum(const __m512d* r) {
  return _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(r[0], r[1]), r[2]), r[3]);
}

// Pass 2's moments of a block: d = x - mean (0 where not ok), d^2 into the
// compensated m2 (row sums first), d^3 and d^4 into the plain m3, m4.
inline void AddMoments(const Block& b, __m512d mu, Lanes* m2, __m512d* m3,
                       __m512d* m4) {
  __m512d d2[4];
  for (int r = 0; r < 4; ++r) {
    const __m512d d = _mm512_maskz_sub_pd(b.ok[r], b.x[r], mu);
    d2[r] = _mm512_mul_pd(d, d);
    *m3 = _mm512_add_pd(*m3, _mm512_mul_pd(d2[r], d));
    *m4 = _mm512_add_pd(*m4, _mm512_mul_pd(d2[r], d2[r]));
  }
  TwoSum(*m2, RowSum(d2));
}

template <typename T, typename B>
void Pass1(const T* v, const uint8_t* mask, size_t n, B black_b,
           StatPass1* out) {
  Lanes sum = LoadLanes(out->sum);
  int64_t count = 0, black = 0, in_mask = 0;
  alignas(64) int32_t level[32];
  for (size_t i = 0; i < n; i += 32) {
    PrefetchBlock(v + i);
    Block b;
    __m512i lv[2];
    int nb = 0, nm = 0;
    LoadBlock(v + i, mask ? mask + i : nullptr, i, n, &b, lv, &nb, black_b,
              &nm);
    in_mask += nm;
    TwoSum(sum, RowSum(b.x));
    count += __builtin_popcount(b.ok[0]) + __builtin_popcount(b.ok[1]) +
             __builtin_popcount(b.ok[2]) + __builtin_popcount(b.ok[3]);
    black += nb;
    _mm512_store_si512(level, lv[0]);
    _mm512_store_si512(level + 16, lv[1]);
    // Eight histograms: neighbouring values, often of one level, go to
    // different counters.
    for (int j = 0; j < 32; j += kStatHistograms) {
      for (int k = 0; k < kStatHistograms; ++k) ++out->hist[k][level[j + k]];
    }
  }
  StoreLanes(sum, &out->sum);
  out->count += count;
  out->black += black;
  out->in_mask += in_mask;
}

// The included values of a block inside one of the targets' intervals:
// sixteen floats at a time against the float intervals, eight doubles
// against the double ones; their levels computed only where there is a
// hit; appended in index order.
inline void Append(__m512d x, __m256i lv, __mmask8 hit, double* hits,
                   int32_t* hit_levels, size_t* nh) {
  if (!hit) return;
  // +0 for -0.
  _mm512_mask_compressstoreu_pd(hits + *nh, hit,
                                _mm512_add_pd(x, _mm512_setzero_pd()));
  _mm256_mask_compressstoreu_epi32(hit_levels + *nh, hit, lv);
  *nh += size_t(__builtin_popcount(hit));
}

inline void CollectHits(const float* v, size_t i, size_t n, const Block& b,
                        const StatTargets& t, double* hits, int32_t* hit_levels,
                        size_t* nh) {
  for (int h = 0; h < 2; ++h) {
    const __mmask16 ok = __mmask16(b.ok[2 * h] | (b.ok[2 * h + 1] << 8));
    if (!ok) continue;
    const __m512 x = _mm512_maskz_loadu_ps(Tail16(i + 16 * h, n), v + 16 * h);
    __mmask16 hit = 0;
    for (int k = 0; k < t.intervals; ++k) {
      hit |= _mm512_mask_cmp_ps_mask(
          _mm512_cmp_ps_mask(x, _mm512_set1_ps(t.lo_f[k]), _CMP_GE_OQ), x,
          _mm512_set1_ps(t.hi_f[k]), _CMP_LT_OQ);
    }
    hit &= ok;
    if (!hit) continue;
    const __m512i lv = Level(x);
    Append(b.x[2 * h], _mm512_castsi512_si256(lv), __mmask8(hit), hits,
           hit_levels, nh);
    Append(b.x[2 * h + 1], _mm512_extracti64x4_epi64(lv, 1), __mmask8(hit >> 8),
           hits, hit_levels, nh);
  }
}

inline void CollectHits(const double*, size_t, size_t, const Block& b,
                        const StatTargets& t, double* hits, int32_t* hit_levels,
                        size_t* nh) {
  for (int r = 0; r < 4; ++r) {
    if (!b.ok[r]) continue;
    __mmask8 hit = 0;
    for (int k = 0; k < t.intervals; ++k) {
      hit |= _mm512_mask_cmp_pd_mask(
          _mm512_cmp_pd_mask(b.x[r], _mm512_set1_pd(t.lo[k]), _CMP_GE_OQ),
          b.x[r], _mm512_set1_pd(t.hi[k]), _CMP_LT_OQ);
    }
    hit &= b.ok[r];
    if (hit) Append(b.x[r], Level(b.x[r]), hit, hits, hit_levels, nh);
  }
}

template <typename T>
void Pass2(const T* v, const uint8_t* mask, size_t n, double mean,
           const StatTargets& targets, StatPass2* out, double* hits,
           int32_t* hit_levels, size_t* n_hits) {
  Lanes m2 = LoadLanes(out->m2);
  __m512d m3 = _mm512_loadu_pd(out->m3.s), m4 = _mm512_loadu_pd(out->m4.s);
  const __m512d mu = _mm512_set1_pd(mean);
  size_t nh = *n_hits;
  for (size_t i = 0; i < n; i += 32) {
    PrefetchBlock(v + i);
    Block b;
    LoadBlock(v + i, mask ? mask + i : nullptr, i, n, &b, nullptr, nullptr,
              T(0), nullptr);
    AddMoments(b, mu, &m2, &m3, &m4);
    if (targets.intervals > 0) {
      CollectHits(v + i, i, n, b, targets, hits, hit_levels, &nh);
    }
  }
  *n_hits = nh;
  StoreLanes(m2, &out->m2);
  _mm512_storeu_pd(out->m3.s, m3);
  _mm512_storeu_pd(out->m4.s, m4);
}

}  // namespace

void StatsSumAndMomentsAvx512(const float* v, size_t n, double mean,
                              StatLanes* sum_out, StatPass2* out) {
  Lanes sum = LoadLanes(*sum_out);
  Lanes m2 = LoadLanes(out->m2);
  __m512d m3 = _mm512_loadu_pd(out->m3.s), m4 = _mm512_loadu_pd(out->m4.s);
  const __m512d mu = _mm512_set1_pd(mean);
  for (size_t i = 0; i < n; i += 32) {
    PrefetchBlock(v + i);
    // As pass 1 and pass 2 without a mask, every value finite: the tail 0
    // in the sum, d = 0 there.
    Block b;
    for (int h = 0; h < 2; ++h) {
      const __mmask16 k = Tail16(i + 16 * h, n);
      const __m512 xs = _mm512_maskz_loadu_ps(k, v + i + 16 * h);
      b.x[2 * h] = _mm512_cvtps_pd(_mm512_castps512_ps256(xs));
      b.x[2 * h + 1] = _mm512_cvtps_pd(
          _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(xs), 1)));
      b.ok[2 * h] = __mmask8(k);
      b.ok[2 * h + 1] = __mmask8(k >> 8);
    }
    TwoSum(sum, RowSum(b.x));
    AddMoments(b, mu, &m2, &m3, &m4);
  }
  StoreLanes(sum, sum_out);
  StoreLanes(m2, &out->m2);
  _mm512_storeu_pd(out->m3.s, m3);
  _mm512_storeu_pd(out->m4.s, m4);
}

void StatsPass1Avx512(const float* v, const uint8_t* mask, size_t n,
                      double black_level, StatPass1* out) {
  Pass1(v, mask, n, FloatAtOrBelow(black_level), out);
}
void StatsPass1Avx512(const double* v, const uint8_t* mask, size_t n,
                      double black_level, StatPass1* out) {
  Pass1(v, mask, n, black_level, out);
}
void StatsPass2Avx512(const float* v, const uint8_t* mask, size_t n,
                      double mean, const StatTargets& targets, StatPass2* out,
                      double* hits, int32_t* hit_levels, size_t* n_hits) {
  Pass2(v, mask, n, mean, targets, out, hits, hit_levels, n_hits);
}
void StatsPass2Avx512(const double* v, const uint8_t* mask, size_t n,
                      double mean, const StatTargets& targets, StatPass2* out,
                      double* hits, int32_t* hit_levels, size_t* n_hits) {
  Pass2(v, mask, n, mean, targets, out, hits, hit_levels, n_hits);
}

}  // namespace relief::stimuli::internal
