// Normal mapping of a height field: the two cheap stand-ins for the
// physical reference (relief/stimuli/reference.h) that the
// run-time-against-error study measures (bench/tradeoff.cc,
// docs/PERFORMANCE.md).
//
// Both see a HeightField as the reference does (orthographic from straight
// above, one pixel per texel, Lambertian with uniform albedo, the same
// fixed exposure at every angle) but take one normal per pixel, at the
// texel centre, from a precomputed normal map (the exact gradients of the
// field, stored as float):
//
//   value = clamp(exposure * albedo * max(0, n.l) * V, 0, 1)
//
// with V = 1 (plain normal mapping: no cast shadows) or V from a horizon
// map (Max 1988; Sloan & Cohen 2000): per texel p and for K azimuths
// phi_k = 360 k / K degrees, the tangent of the elevation of the horizon
//
//   H_k(p) = max(0, max over d = step, 2 step, ... <= max_distance of
//                  (h(p + d u_k) - h(p)) / d),   u_k = (cos phi_k, sin phi_k)
//
// (heights interpolated bilinearly on the periodic field's own samples).
// A light at (theta, phi) is blocked where H(phi) > cot theta, H(phi)
// interpolated linearly between the two azimuths around phi. Exact for the
// azimuths of the map up to the sampling of the march; between them, and
// for occluders farther than max_distance, an approximation.
#ifndef RELIEF_STIMULI_NORMAL_MAP_H_
#define RELIEF_STIMULI_NORMAL_MAP_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "relief/stimuli/rough_surface.h"

namespace relief::stimuli {

struct HorizonMapOptions {
  /// Azimuths of the map, evenly spaced from 0, in [1, 64].
  int azimuths = 8;
  /// How far the horizon is searched, texels, in (0, 4 * size].
  double max_distance = 128.0;
  /// Distance between the search's height samples, texels, in (0,
  /// max_distance].
  double step = 1.0;
  bool IsValid(std::string* why) const;
};

struct NormalMapOptions {
  /// Light angle from the mean normal, degrees in [0, 90], and azimuth in
  /// degrees (0 = light from +x, 90 = from the top of the image).
  double theta_deg = 40.0;
  double phi_deg = 0.0;
  /// As ReferenceOptions: Lambertian albedo in (0, 1], exposure in (0, 100].
  double albedo = 0.8;
  double exposure = 1.0;
  /// Cast shadows from the horizon map (the renderer must have one).
  bool horizon_shadows = false;
  /// Worker threads; 0 uses every core, 1 runs on the calling thread.
  int threads = 0;
  bool IsValid(std::string* why) const;
};

struct NormalMapResult {
  int width = 0;
  int height = 0;
  /// Row-major, file order, values in [0, 1].
  std::vector<float> pixels;
  /// Pixels with n.l <= 0, and lit ones the horizon map shadows.
  int64_t attached = 0;
  int64_t cast = 0;
};

/// Renders one height field with a normal map and, optionally, a horizon
/// map, both built once by the constructor at the field's resolution (one
/// sample per texel). Not for concurrent calls on one object.
class NormalMapRenderer {
 public:
  /// `horizon`: build a horizon map too (its options must be valid: the
  /// process aborts with the reason otherwise); nullopt: normal map only.
  NormalMapRenderer(std::shared_ptr<const HeightField> field,
                    const std::optional<HorizonMapOptions>& horizon);
  ~NormalMapRenderer();
  NormalMapRenderer(const NormalMapRenderer&) = delete;
  NormalMapRenderer& operator=(const NormalMapRenderer&) = delete;

  int size() const;
  bool has_horizon_map() const;

  /// The horizon tangent H_k of texel (col, row) (file order), k <
  /// azimuths; for tests.
  float Horizon(int k, int col, int row) const;

  /// Renders under `options`; false and a one-line `error` for invalid
  /// options, or horizon shadows without a horizon map.
  bool Render(const NormalMapOptions& options, NormalMapResult* result,
              std::string* error) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_NORMAL_MAP_H_
