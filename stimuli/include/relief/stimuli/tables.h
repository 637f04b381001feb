// Per-texture shading tables: everything a mode needs per texel, computed
// once in double precision and stored as float (docs/STIMULI.md "Precision and
// the A/B identity").
//
//   warp, diffuse:  t
//   blackshot:      t and the threshold cosine: the texel is clipped to 0
//                   where cos(theta) < black_cos, i.e. where Smith's
//                   shadowed fraction f(theta) exceeds the texel's rank
//                   (t < Q(f(theta)), docs/STIMULI.md "The four
//                   modes")
//   2.5d:           A = t cos Delta(t), B = t sin Delta(t), signed, as
//                   packed binary16 (and the same values as float)
//
// Colour textures add each channel's gain c/t (0 where t = 0). Tables are
// cached per (texture, mode, s, profile, fiducial, roughness) and only the
// modes a scene uses are built.
#ifndef RELIEF_STIMULI_TABLES_H_
#define RELIEF_STIMULI_TABLES_H_

#include <memory>
#include <string>
#include <vector>

#include "relief/stimuli/caches.h"
#include "relief/stimuli/shading.h"
#include "relief/stimuli/texture.h"

namespace relief::stimuli {

struct ShadingTables {
  Mode mode = Mode::k25D;
  int width = 0;
  int height = 0;
  /// The fiducial used (2.5d) and whether it was usable (m > kMinFiducial).
  double fiducial = 0;
  bool fiducial_usable = true;
  /// Pixels with cos(theta) <= skip_cos are certainly 0 and are not
  /// evaluated: 0 for diffuse and blackshot, -sin(max Delta) for 2.5d (theta
  /// >= 90 deg + max Delta), below -1 for warp (never skipped).
  float skip_cos = -2.0f;
  /// t per texel (warp, diffuse, blackshot).
  std::vector<float> t;
  /// (A, B) per texel as binary16, one word per texel: A in the low 16
  /// bits, B in the high, rounded once from the double values (what the
  /// CPU kernels read: one 32-bit gather per pixel, as diffuse's t; within
  /// 0.09/255 of the double formula). Empty for a texture built from
  /// levels (Texture::has_levels): then ab_level holds the word of each
  /// level (256 or 65536 words, 0 for a 16-bit level no texel has), a
  /// texel's word is ab_level[its level], and the CPU renderer hands the
  /// kernels levels in place of texel indices (docs/STIMULI.md "The CPU
  /// renderer and what it skips").
  std::vector<uint32_t> ab_half;
  std::vector<uint32_t> ab_level;
  /// The word of every texel of `texture` (the texture these tables were
  /// built for): ab_half, or ab_level looked up per texel.
  std::vector<uint32_t> AbHalf(const Texture& texture) const;
  /// The same values widened to float, interleaved A, B per texel (for GL
  /// textures): made on each call, not kept (8 bytes a texel).
  std::vector<float> AbFloat(const Texture& texture) const;
  /// Threshold cosine per texel (blackshot).
  std::vector<float> black_cos;
  /// Interleaved channel gains c/t (colour textures only).
  std::vector<float> color_gain;
  /// Warnings for the user (e.g. an unusable fiducial), each one line.
  std::vector<std::string> warnings;
};

/// The tables of `texture` for `params` (which must be valid), from `cache`
/// (nullptr: Caches::Default().tables(), relief/stimuli/caches.h) or built
/// now and kept there. Concurrent callers with the same key build once.
/// Thread-safe.
std::shared_ptr<const ShadingTables> GetShadingTables(
    const TexturePtr& texture, const ShadingParams& params,
    TableCache* cache = nullptr);

/// Builds the tables without the cache (for tests and benchmarks).
std::shared_ptr<const ShadingTables> BuildShadingTables(
    const Texture& texture, const ShadingParams& params);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_TABLES_H_
