// The per-pixel shading formulas (docs/STIMULI.md "The four modes";
// docs/GL.md "One formula"), written once in the common
// subset of GLSL 3.30 and C++ with GLM. The CPU renderer includes this file
// inside a C++ namespace (stimuli/internal/formula.h); the GL backend
// prepends it to its fragment shaders. Inputs are the per-texel tables
// (computed in double on the CPU, stored as float) and the clamped cosine
// of the local illumination angle; nothing here decides a sign.
//
// RELIEF_FN is `inline` in C++ and empty in GLSL. RELIEF_FLOAT is `float`
// in GLSL and in the scalar C++ kernels, and an 8-wide SIMD type with the
// same operators (max, clamp, sqrt, step) in the vectorized kernels.

// sin(theta) from cos(theta) for theta in [0, pi]: never negative.
RELIEF_FN RELIEF_FLOAT ReliefSinFromCos(RELIEF_FLOAT c) {
  return sqrt(max((1.0f - c) * (1.0f + c), 0.0f));
}

// Conventional 2D texture mapping: t * max(cos(theta), 0).
RELIEF_FN RELIEF_FLOAT ReliefDiffuse(RELIEF_FLOAT t, RELIEF_FLOAT c) {
  return t * max(c, 0.0f);
}

// Blackshot clipping: diffuse, but 0 where the texel's rank is below the
// shadowed fraction at theta, i.e. where cos(theta) < black_cos (the
// texel's precomputed threshold cosine; step(edge, x) is 0 for x < edge,
// 1 otherwise).
RELIEF_FN RELIEF_FLOAT ReliefBlackshot(RELIEF_FLOAT t, RELIEF_FLOAT black_cos,
                                       RELIEF_FLOAT c) {
  return step(black_cos, c) * ReliefDiffuse(t, c);
}

// 2.5D texture mapping through the identity
// t cos(theta - Delta) = A cos(theta) + B sin(theta), clamped to [0, 1].
RELIEF_FN RELIEF_FLOAT Relief25D(RELIEF_FLOAT a, RELIEF_FLOAT b,
                                 RELIEF_FLOAT c) {
  return clamp(a * c + b * ReliefSinFromCos(c), 0.0f, 1.0f);
}
