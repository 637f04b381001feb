// The physical reference (docs/REFERENCE.md): a periodic Gaussian random
// surface (relief/stimuli/rough_surface.h) rendered as seen from straight
// above.
//
// Model. Orthographic view along -z, one image pixel per texel of the
// field. Each of the supersample^2 samples of a pixel is a point of the
// surface with its exact normal n; it receives
//   E = max(0, n.l) V                  direct collimated light
//     + ambient * (fraction of its hemisphere that sees the sky)
//     + albedo * (mean direct E where its hemisphere rays hit the surface)
// (the last two only when asked for; both use `hemisphere_rays` cosine-
// weighted rays per sample), where V is 0 when the ray toward the light is
// blocked by the height field (marched over the periodic field, see
// stimuli/internal/shadow.h) and 1 otherwise. E is relative to the
// collimated irradiance at normal incidence. The surface is Lambertian with
// uniform albedo (matte white); a pixel's value is
//   clamp(exposure * albedo * mean over its samples of E, 0, 1),
// the same fixed exposure at every angle (no auto-exposure).
//
// Shadows. `kBrute` marches every lit sample's ray until it is blocked or
// rises above the highest point of the field; `kFast` skips the samples a
// conservative horizon bound proves unshadowed and marches the rest with
// the same samples, so that the two make identical decisions and images
// (tests/stimuli/reference_test.cc proves it bit for bit).
#ifndef RELIEF_STIMULI_REFERENCE_H_
#define RELIEF_STIMULI_REFERENCE_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relief/stimuli/rough_surface.h"
#include "relief/stimuli/texture.h"

namespace relief::stimuli {

enum class ShadowMethod { kFast, kBrute };
/// "fast", "brute".
std::string_view ShadowMethodName(ShadowMethod method);
std::optional<ShadowMethod> ParseShadowMethod(std::string_view name);

struct ReferenceOptions {
  /// Light angle from the surface's mean normal (the view axis), degrees
  /// in [0, 89.5] (the march grows as cot theta shrinks), and its azimuth
  /// in degrees (0 = light from +x, 90 = from the top of the image).
  double theta_deg = 40.0;
  double phi_deg = 0.0;
  /// Samples per pixel along each axis, in [1, 8].
  int supersample = 2;
  ShadowMethod shadows = ShadowMethod::kFast;
  /// Lambertian albedo in (0, 1].
  double albedo = 0.8;
  /// Image value per unit reflected irradiance, in (0, 100].
  double exposure = 1.0;
  /// Irradiance of a uniform sky on an unoccluded horizontal surface,
  /// relative to the light at normal incidence, in [0, 10].
  double ambient = 0.0;
  /// One bounce of the direct light between points of the surface.
  bool interreflection = false;
  /// Cosine-weighted rays per sample for ambient and interreflection, in
  /// [1, 1024].
  int hemisphere_rays = 16;
  /// Worker threads; 0 uses every core.
  int threads = 0;

  /// False with a one-line reason naming the value otherwise.
  bool IsValid(std::string* why) const;
};

struct ReferenceResult {
  int width = 0;  // the field's size
  int height = 0;
  int supersample = 1;
  /// Row-major, file order, values in [0, 1] before any quantisation.
  std::vector<float> pixels;
  /// Per sample ((width * supersample)^2, file order): 0 lit, 1 in
  /// attached shadow (n.l <= 0), 2 in cast shadow.
  std::vector<uint8_t> shadow;
  int64_t samples = 0;
  int64_t attached = 0;
  int64_t cast = 0;
  /// Pixels whose value was clipped at 1.
  int64_t clipped = 0;
  /// Work of the light's shadow test: ray samples evaluated exactly, lit
  /// samples the bound cleared (fast only), lit samples marched to the
  /// end.
  int64_t march_steps = 0;
  int64_t bound_cleared = 0;
  int64_t fully_marched = 0;

  /// (attached + cast) / samples: the quantity Smith's f(theta) predicts.
  double ShadowedFraction() const;
  double AttachedFraction() const;
};

/// Renders one height field at any number of light directions, keeping its
/// sampled heights and gradients per supersampling factor. Not for
/// concurrent calls on one object (each render is multi-threaded).
class ReferenceRenderer {
 public:
  explicit ReferenceRenderer(std::shared_ptr<const HeightField> field);
  ~ReferenceRenderer();
  ReferenceRenderer(const ReferenceRenderer&) = delete;
  ReferenceRenderer& operator=(const ReferenceRenderer&) = delete;

  const HeightField& field() const;

  /// Renders under `options`; false and a one-line `error` for invalid
  /// options or more than 4096 x 4096 samples (size x supersample).
  bool Render(const ReferenceOptions& options, ReferenceResult* result,
              std::string* error);

  /// The light's shadow test alone (what `options.shadows` selects):
  /// fills `shadow`, the counts and the work counters of `result`, no
  /// pixels. For benchmarks and the Smith comparison.
  bool Shadows(const ReferenceOptions& options, ReferenceResult* result,
               std::string* error);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Smith's prediction for a surface: f(theta) of docs/STIMULI.md "The four
/// modes" (blackshot) with alpha = sqrt(2) times the field's RMS slope along
/// the light's azimuth (the nominal alpha for an isotropic field).
double SmithForField(const HeightField& field, double theta_deg,
                     double phi_deg);

/// The 8-bit gray texture of a render: round(255 v) / 255 per pixel.
TexturePtr ReferenceTexture(const ReferenceResult& result,
                            const std::string& name, std::string* error);

/// The options of the built-in textures: theta 40, phi 0, supersample 2,
/// fast shadows, albedo 0.8, exposure 1, no ambient, no interreflection.
ReferenceOptions BuiltinReferenceOptions();

/// builtin:gaussian-low / builtin:gaussian-high: the preset's surface
/// rendered with BuiltinReferenceOptions(), as an 8-bit texture with that
/// name. Deterministic; LoadTexture caches it.
TexturePtr GenerateReferenceBuiltin(SurfacePreset preset, std::string* error);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_REFERENCE_H_
