// What the calibration of s (relief calibrate) evaluates many times: the
// percentiles and contrast of a texture's plane-contract image (the plane
// contract of docs/STIMULI.md "Scenes": pixel = texel, theta everywhere) in a
// shading mode, straight from the texel values.
#ifndef RELIEF_STIMULI_CALIBRATION_H_
#define RELIEF_STIMULI_CALIBRATION_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "relief/stimuli/shading.h"
#include "relief/stimuli/texture.h"

namespace relief::stimuli {

/// The statistics of one plane image; contrast nullopt when p50 = 0.
struct PlanePoint {
  std::optional<double> p5, p50, p95, contrast;
};

/// Groups a texture's texels by value once (an 8-bit texture has at most
/// 256 groups), then evaluates any mode at any angle in O(groups log
/// groups).
class PlaneStatistics {
 public:
  explicit PlaneStatistics(TexturePtr texture);

  const Texture& texture() const { return *texture_; }
  /// Number of distinct texel values.
  size_t groups() const { return values_.size(); }

  /// p5, p50, p95 and contrast (docs/STIMULI.md "Statistics", numpy's linear
  /// percentiles) of ShadeDirect(texture, params, t, theta) over every texel t,
  /// in double precision, theta_deg in degrees. `params` must be valid. Equal
  /// to ComputeStatistics of the same per-texel values; the renderer's float
  /// tables differ from these by float rounding (about 1e-7 relative).
  PlanePoint At(const ShadingParams& params, double theta_deg) const;

 private:
  TexturePtr texture_;
  std::vector<double> values_;  // distinct t, ascending
  std::vector<int64_t> counts_;
};

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_CALIBRATION_H_
