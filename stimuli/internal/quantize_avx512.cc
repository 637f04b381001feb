// QuantizeTo8 and QuantizeTo16 (png_codec.h) for AVX-512 (F, BW): the same
// operations as the SSE2 code, sixteen floats at a time (clamped with
// max/min, so NaN becomes 0; the product formed in double, where it is
// exact; plus one half, truncated); and the encoder's Paeth filter, 32
// bytes at a time. Compiled with the AVX-512 flags, only called after a
// runtime CPU check.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

namespace relief::stimuli::internal {

namespace {

// round(scale clamp(x, 0, 1)) of sixteen floats as int32.
inline __m512i Round16(const float* p, __m512d scale) {
  const __m512 v =
      _mm512_min_ps(_mm512_max_ps(_mm512_loadu_ps(p), _mm512_setzero_ps()),
                    _mm512_set1_ps(1.0f));
  const __m512d half = _mm512_set1_pd(0.5);
  const __m512d lo = _mm512_add_pd(
      _mm512_mul_pd(_mm512_cvtps_pd(_mm512_castps512_ps256(v)), scale), half);
  const __m512d hi = _mm512_add_pd(
      _mm512_mul_pd(_mm512_cvtps_pd(_mm256_castpd_ps(
                        _mm512_extractf64x4_pd(_mm512_castps_pd(v), 1))),
                    scale),
      half);
  return _mm512_inserti64x4(_mm512_castsi256_si512(_mm512_cvttpd_epi32(lo)),
                            _mm512_cvttpd_epi32(hi), 1);
}

}  // namespace

// The first n / 16 * 16 values; returns how many were done.
size_t QuantizeTo8Avx512(const float* in, size_t n, uint8_t* out) {
  const __m512d scale = _mm512_set1_pd(255.0);
  size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i),
                     _mm512_cvtepi32_epi8(Round16(in + i, scale)));
  }
  return i;
}

size_t QuantizeTo16Avx512(const float* in, size_t n, uint16_t* out) {
  const __m512d scale = _mm512_set1_pd(65535.0);
  size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i),
                        _mm512_cvtepi32_epi16(Round16(in + i, scale)));
  }
  return i;
}

// PNG's Paeth filter of bytes [from, len) of a row (png_codec.cc
// ApplyFilter: the same predictor, every input known when encoding); the
// bytes done, a multiple of 32 from `from`.
size_t PaethFilterAvx512(const uint8_t* cur, const uint8_t* prev, size_t from,
                         size_t len, size_t bpp, uint8_t* out) {
  size_t i = from;
  for (; i + 32 <= len; i += 32) {
    auto load = [](const uint8_t* p) {
      return _mm512_cvtepu8_epi16(
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)));
    };
    const __m512i a = load(cur + i - bpp), b = load(prev + i),
                  c = load(prev + i - bpp), x = load(cur + i);
    // With p = a + b - c: |p - a| = |b - c|, |p - b| = |a - c|,
    // |p - c| = |a + b - 2c|.
    const __m512i pa = _mm512_abs_epi16(_mm512_sub_epi16(b, c));
    const __m512i pb = _mm512_abs_epi16(_mm512_sub_epi16(a, c));
    const __m512i pc = _mm512_abs_epi16(
        _mm512_sub_epi16(_mm512_add_epi16(a, b), _mm512_add_epi16(c, c)));
    // a where pa <= pb and pa <= pc; else b where pb <= pc; else c.
    const __mmask32 use_a =
        _mm512_cmple_epi16_mask(pa, pb) & _mm512_cmple_epi16_mask(pa, pc);
    const __mmask32 use_b = _mm512_cmple_epi16_mask(pb, pc);
    const __m512i pred =
        _mm512_mask_mov_epi16(_mm512_mask_mov_epi16(c, use_b, b), use_a, a);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i),
                        _mm512_cvtepi16_epi8(_mm512_sub_epi16(x, pred)));
  }
  return i - from;
}

}  // namespace relief::stimuli::internal
