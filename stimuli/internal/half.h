// IEEE 754 binary16 ("half") conversions, portable, for the 2.5D tables
// (docs/STIMULI.md "Precision and the A/B identity": A and B are stored in
// binary16; the CPU kernels gather them as
// one 32-bit word per texel).
#ifndef RELIEF_STIMULI_INTERNAL_HALF_H_
#define RELIEF_STIMULI_INTERNAL_HALF_H_

#include <cmath>
#include <cstdint>
#include <cstring>

namespace relief::stimuli::internal {

/// The half nearest to `x` (ties to even), for |x| <= 65504; larger
/// magnitudes saturate to the largest finite half. NaN gives a quiet NaN.
inline uint16_t DoubleToHalf(double x) {
  if (std::isnan(x)) return 0x7e00;
  const uint16_t sign = std::signbit(x) ? 0x8000 : 0;
  const double a = std::fabs(x);
  if (a >= 65504.0) return sign | 0x7bff;
  int e = 0;
  std::frexp(a, &e);     // a = m 2^e, m in [0.5, 1)
  int exponent = e - 1;  // a in [2^exponent, 2^(exponent + 1))
  if (a == 0.0 || exponent < -14) {
    // Subnormal (or zero): units of 2^-24; 1024 units is the smallest normal.
    const double r = std::nearbyint(std::ldexp(a, 24));
    return sign | static_cast<uint16_t>(r);
  }
  double r = std::nearbyint(std::ldexp(a, 10 - exponent));  // in [1024, 2048]
  if (r >= 2048.0) {
    r = 1024.0;
    ++exponent;
  }
  if (exponent > 15) return sign | 0x7bff;
  return sign | static_cast<uint16_t>(((exponent + 15) << 10) |
                                      (static_cast<int>(r) - 1024));
}

/// The value of a half, exactly, as float.
inline float HalfToFloat(uint16_t h) {
  const uint32_t sign = uint32_t(h & 0x8000) << 16;
  const uint32_t exponent = (h >> 10) & 0x1f;
  const uint32_t mantissa = h & 0x3ff;
  float value;
  if (exponent == 0) {
    value = std::ldexp(float(mantissa), -24);
    return sign ? -value : value;
  }
  uint32_t bits;
  if (exponent == 31) {
    bits = sign | 0x7f800000u | (mantissa << 13);
  } else {
    bits = sign | ((exponent + 112) << 23) | (mantissa << 13);
  }
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

/// HalfToFloat for finite halves (exponent < 31), without branches, for the
/// scalar kernels: equal to HalfToFloat for every finite half, subnormals
/// and signed zeros included.
inline float HalfToFloatFinite(uint32_t h) {
  const uint32_t magnitude = h & 0x7fffu;
  // Normal: rebias the exponent (15 -> 127) in place; subnormal: m 2^-24.
  const uint32_t normal_bits = (magnitude << 13) + (112u << 23);
  float normal;
  std::memcpy(&normal, &normal_bits, sizeof normal);
  const float subnormal = float(magnitude) * 0x1p-24f;
  const float value = magnitude < 0x400u ? subnormal : normal;
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  bits |= (h & 0x8000u) << 16;
  float out;
  std::memcpy(&out, &bits, sizeof out);
  return out;
}

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_HALF_H_
