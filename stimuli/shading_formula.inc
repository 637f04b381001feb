// The per-pixel shading formulas of SPEC §1, written once in the common
// subset of GLSL 3.30 and C++ with GLM. The CPU renderer includes this file
// inside a C++ namespace (stimuli/internal/formula.h); the GL backend
// prepends it to its fragment shaders. Inputs are the per-texel tables
// (computed in double on the CPU, stored as float) and the clamped cosine
// of the local illumination angle; nothing here decides a sign.
//
// RELIEF_FN is `inline` in C++ and empty in GLSL.

// sin(theta) from cos(theta) for theta in [0, pi]: never negative.
RELIEF_FN float ReliefSinFromCos(float c) {
  return sqrt(max((1.0f - c) * (1.0f + c), 0.0f));
}

// Conventional 2D texture mapping: t * max(cos(theta), 0).
RELIEF_FN float ReliefDiffuse(float t, float c) { return t * max(c, 0.0f); }

// Blackshot clipping: diffuse, but 0 where the texel's rank is below the
// shadowed fraction at theta, i.e. where cos(theta) < black_cos (the
// texel's precomputed threshold cosine).
RELIEF_FN float ReliefBlackshot(float t, float black_cos, float c) {
  return c < black_cos ? 0.0f : t * max(c, 0.0f);
}

// 2.5D texture mapping through the identity
// t cos(theta - Delta) = A cos(theta) + B sin(theta), clamped to [0, 1].
RELIEF_FN float Relief25D(float a, float b, float c) {
  return clamp(a * c + b * ReliefSinFromCos(c), 0.0f, 1.0f);
}
