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
  /// A texture built from levels (Texture::has_levels: read from an 8- or
  /// 16-bit gray file) gets its tables per level, not per texel: t_level,
  /// black_cos_level and ab_level hold the value of each level (256 or
  /// 65536 entries, 0 for a 16-bit level no texel has), the per-texel
  /// vectors t, black_cos and ab_half stay empty, and the CPU renderer
  /// hands the kernels each sample's level in place of its texel index
  /// (docs/STIMULI.md "The CPU renderer and what it skips"). Every pixel
  /// reads the values it would read per texel. Other textures get the
  /// per-texel vectors and no per-level ones.
  bool by_level = false;
  /// t per texel (warp, diffuse, blackshot).
  std::vector<float> t;
  std::vector<float> t_level;
  /// (A, B) per texel as binary16, one word per texel: A in the low 16
  /// bits, B in the high, rounded once from the double values (what the
  /// CPU kernels read: one 32-bit gather per pixel, as diffuse's t; within
  /// 0.09/255 of the double formula).
  std::vector<uint32_t> ab_half;
  std::vector<uint32_t> ab_level;
  /// Threshold cosine per texel (blackshot).
  std::vector<float> black_cos;
  std::vector<float> black_cos_level;
  /// The values of every texel of `texture` (the texture these tables were
  /// built for), whichever way they are kept, for GL uploads and tests: the
  /// per-texel vector itself, or (by_level) the per-level one looked up per
  /// texel into `*expanded`.
  const std::vector<float>& PerTexelT(const Texture& texture,
                                      std::vector<float>* expanded) const;
  const std::vector<float>& PerTexelBlackCos(
      const Texture& texture, std::vector<float>* expanded) const;
  const std::vector<uint32_t>& PerTexelAbHalf(
      const Texture& texture, std::vector<uint32_t>* expanded) const;
  /// PerTexelAbHalf widened to float, interleaved A, B per texel (for GL
  /// textures): made on each call, not kept (8 bytes a texel).
  std::vector<float> AbFloat(const Texture& texture) const;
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
