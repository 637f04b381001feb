// Periodic Gaussian random height fields: the surfaces of the physical
// reference (docs/REFERENCE.md "1. The surface").
//
// Units: horizontal positions and heights are in texels of the field (one
// texel = one pixel of the reference image seen from straight above);
// slopes are dimensionless. Image x runs right along a row, the surface's y
// runs up (against the file's row order), heights run toward the camera.
//
// A field is a stationary Gaussian process on the torus of size x size
// texels with the Gaussian correlation function
//   C(r) = sigma^2 exp(-r^2 / l^2)        (l: correlation length),
// made by spectral synthesis: seeded white noise, its discrete Fourier
// transform filtered by exp(-|k|^2 l^2 / 8), DC and Nyquist terms removed.
// The result is a trigonometric polynomial, so heights and exact gradients
// can be sampled at any resolution (supersampling) from the same surface.
// Its RMS slope alpha = RMS |grad h| (the Beckmann roughness of Walter et
// al. 2007) is 2 sigma / l for the continuous process; the field is scaled
// so that the alpha (or the RMS height) measured on the generated field
// equals the requested value exactly, up to rounding.
#ifndef RELIEF_STIMULI_ROUGH_SURFACE_H_
#define RELIEF_STIMULI_ROUGH_SURFACE_H_

#include <complex>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace relief::stimuli {

struct SurfaceParams {
  /// Texels per side, in [8, 4096].
  int size = 512;
  /// Correlation length l of C(r) = sigma^2 exp(-r^2/l^2), texels, in
  /// [1, size / 2].
  double correlation_length = 12.0;
  /// Exactly one of the two is > 0: the RMS slope alpha = RMS |grad h| (in
  /// (0, 5]) or the RMS height sigma (texels, in (0, size]).
  double alpha = 0.15;
  double rms_height = 0.0;
  uint64_t seed = 1;

  /// False with a one-line reason naming the value otherwise.
  bool IsValid(std::string* why) const;
};

/// The two documented surfaces of docs/REFERENCE.md: `low` (alpha 0.15) and
/// `high` (alpha 0.40), 512 x 512 texels, l = 12 texels.
enum class SurfacePreset { kLow, kHigh };
std::string_view PresetName(SurfacePreset preset);
std::optional<SurfacePreset> ParsePreset(std::string_view name);
SurfaceParams PresetSurface(SurfacePreset preset);

/// Measured on the generated field (exact means over the torus, from the
/// spectrum by Parseval's theorem, so equal to the means over the samples
/// at any supersampling).
struct SurfaceStatistics {
  double rms_height = 0;     // texels (the mean height is 0)
  double alpha = 0;          // RMS |grad h|
  double rms_slope_x = 0;    // RMS dh/dx
  double rms_slope_y = 0;    // RMS dh/dy (y up)
  double mean_slope_xy = 0;  // mean of dh/dx * dh/dy
  double min_height = 0;     // over the samples at the field's own resolution
  double max_height = 0;
};

/// The field sampled at `supersample` x `supersample` points per texel:
/// sample (i, j) (column i, row j, file order) lies at x = (i + 0.5) /
/// supersample - 0.5 texels, and the samples of pixel (x, y) are those with
/// i / supersample == x and j / supersample == y.
struct SampledField {
  int n = 0;  // samples per side: size * supersample
  int supersample = 1;
  double spacing = 1.0;    // texels between samples: 1 / supersample
  std::vector<double> h;   // heights, texels, row-major
  std::vector<double> gx;  // dh/dx (x right)
  std::vector<double> gy;  // dh/dy (y up)
  double min_height = 0;
  double max_height = 0;
};

class HeightField {
 public:
  /// Generates the field; nullptr and a one-line `error` for invalid
  /// parameters. Deterministic in the parameters.
  static std::shared_ptr<const HeightField> Generate(
      const SurfaceParams& params, std::string* error);
  ~HeightField();
  HeightField(const HeightField&) = delete;
  HeightField& operator=(const HeightField&) = delete;

  const SurfaceParams& params() const { return params_; }
  int size() const { return params_.size; }
  const SurfaceStatistics& statistics() const { return stats_; }

  /// RMS of the slope along the horizontal direction of azimuth phi
  /// (degrees, 0 = +x, 90 = +y up): sqrt(mean((grad h . (cos, sin))^2)).
  /// Smith's shadowing depends on the slope along the light's azimuth.
  double RmsSlopeAlong(double phi_deg) const;

  /// Heights and exact gradients at supersample^2 samples per texel
  /// (supersample in [1, 8]; size * supersample at most 8192).
  SampledField Sample(int supersample) const;

 private:
  HeightField() = default;
  SurfaceParams params_;
  SurfaceStatistics stats_;
  // The discrete spectrum H_k, size x size, k in FFT order (row-major,
  // rows are the file's rows): h(x, row) = sum_k H_k e^{2 pi i k.(x, row)/N}
  // / N^2.
  std::vector<std::complex<double>> spectrum_;
};

/// cos and sin of an angle in degrees, exact at multiples of 90.
void CosSinDegrees(double degrees, double* c, double* s);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_ROUGH_SURFACE_H_
