#include "relief/stimuli/rough_surface.h"

#include <algorithm>
#include <cmath>

#include "internal/fft.h"
#include "relief/base/check.h"
#include "relief/base/format.h"
#include "relief/stimuli/random_field.h"

namespace relief::stimuli {

namespace {

using internal::Complex;

// Signed frequency of FFT index i for length n; the Nyquist index of an
// even length is reported as `nyquist`.
int SignedFrequency(int i, int n, bool* nyquist) {
  *nyquist = (n % 2 == 0) && i == n / 2;
  return i <= n / 2 ? i : i - n;
}

// Six significant digits (printf's %g), for names and messages.
std::string Num(double v) { return FormatSignificant(v, 6); }

// Seeds are mixed with a fixed key so that a surface's noise differs from
// the other users of SplitMix64 with the same seed (the built-in plaster).
constexpr uint64_t kSeedKey = 0x5265666572656e63ULL;  // "Referenc"

}  // namespace

bool SurfaceParams::IsValid(std::string* why) const {
  why = ReasonSink(why);
  if (size < 8 || size > 4096) {
    *why = "surface size " + std::to_string(size) + " is outside [8, 4096]";
    return false;
  }
  if (!(correlation_length >= 1.0 && correlation_length <= size / 2.0)) {
    *why = "correlation length " + Num(correlation_length) +
           " texels is outside [1, size/2 = " + Num(size / 2.0) + "]";
    return false;
  }
  const bool has_alpha = alpha > 0;
  const bool has_rms = rms_height > 0;
  if (!std::isfinite(alpha) || !std::isfinite(rms_height) || alpha < 0 ||
      rms_height < 0 || has_alpha == has_rms) {
    *why =
        "give exactly one of the RMS slope alpha (in (0, 5]) and the RMS "
        "height (texels, > 0); got alpha = " +
        Num(alpha) + ", RMS height = " + Num(rms_height);
    return false;
  }
  if (has_alpha && alpha > 5.0) {
    *why = "RMS slope alpha = " + Num(alpha) + " is outside (0, 5]";
    return false;
  }
  if (has_rms && rms_height > size) {
    *why = "RMS height " + Num(rms_height) + " texels exceeds the size " +
           std::to_string(size);
    return false;
  }
  return true;
}

std::string_view PresetName(SurfacePreset preset) {
  return preset == SurfacePreset::kLow ? "low" : "high";
}

std::optional<SurfacePreset> ParsePreset(std::string_view name) {
  if (name == "low") return SurfacePreset::kLow;
  if (name == "high") return SurfacePreset::kHigh;
  return std::nullopt;
}

SurfaceParams PresetSurface(SurfacePreset preset) {
  SurfaceParams p;
  p.size = 512;
  p.correlation_length = 12.0;
  p.rms_height = 0.0;
  if (preset == SurfacePreset::kLow) {
    p.alpha = 0.15;
    p.seed = 1;
  } else {
    p.alpha = 0.40;
    p.seed = 2;
  }
  return p;
}

void CosSinDegrees(double degrees, double* c, double* s) {
  double d = std::fmod(degrees, 360.0);
  if (d < 0) d += 360.0;
  if (d == 0.0) {
    *c = 1, *s = 0;
  } else if (d == 90.0) {
    *c = 0, *s = 1;
  } else if (d == 180.0) {
    *c = -1, *s = 0;
  } else if (d == 270.0) {
    *c = 0, *s = -1;
  } else {
    const double r = d * M_PI / 180.0;
    *c = std::cos(r);
    *s = std::sin(r);
  }
}

HeightField::~HeightField() = default;

std::shared_ptr<const HeightField> HeightField::Generate(
    const SurfaceParams& params, std::string* error) {
  if (!params.IsValid(error)) return nullptr;
  const int n = params.size;
  auto field = std::shared_ptr<HeightField>(new HeightField());
  field->params_ = params;

  // White noise, its spectrum, the Gaussian filter.
  std::vector<Complex>& spec = field->spectrum_;
  spec.resize(size_t(n) * n);
  SplitMix64 rng(params.seed ^ kSeedKey);
  for (Complex& v : spec) v = Complex(rng.Normal(), 0.0);
  internal::Fft2d(&spec, n, n, -1);
  const double l2 = params.correlation_length * params.correlation_length;
  double sum_h = 0, sum_xx = 0, sum_rr = 0, sum_xr = 0;
  for (int iy = 0; iy < n; ++iy) {
    bool ny_y = false;
    const int ky = SignedFrequency(iy, n, &ny_y);
    const double wy = 2.0 * M_PI * ky / n;
    for (int ix = 0; ix < n; ++ix) {
      bool ny_x = false;
      const int kx = SignedFrequency(ix, n, &ny_x);
      const double wx = 2.0 * M_PI * kx / n;
      Complex& v = spec[size_t(iy) * n + ix];
      if (ny_x || ny_y || (kx == 0 && ky == 0)) {
        v = 0.0;
        continue;
      }
      v *= std::exp(-(wx * wx + wy * wy) * l2 / 8.0);
      const double p = std::norm(v);
      sum_h += p;
      sum_xx += wx * wx * p;
      sum_rr += wy * wy * p;
      sum_xr += wx * wy * p;
    }
  }
  const double n4 = double(n) * n * double(n) * n;
  const double ms_h = sum_h / n4;
  const double ms_slope = (sum_xx + sum_rr) / n4;
  const double scale = params.alpha > 0 ? params.alpha / std::sqrt(ms_slope)
                                        : params.rms_height / std::sqrt(ms_h);
  for (Complex& v : spec) v *= scale;
  const double s2 = scale * scale;
  SurfaceStatistics& st = field->stats_;
  st.rms_height = std::sqrt(ms_h * s2);
  st.alpha = std::sqrt(ms_slope * s2);
  st.rms_slope_x = std::sqrt(sum_xx / n4 * s2);
  st.rms_slope_y = std::sqrt(sum_rr / n4 * s2);
  // dh/dy (up) = -dh/drow.
  st.mean_slope_xy = -sum_xr / n4 * s2;
  const SampledField own = field->Sample(1);
  st.min_height = own.min_height;
  st.max_height = own.max_height;
  return field;
}

double HeightField::RmsSlopeAlong(double phi_deg) const {
  double c, s;
  CosSinDegrees(phi_deg, &c, &s);
  const double ms = c * c * stats_.rms_slope_x * stats_.rms_slope_x +
                    s * s * stats_.rms_slope_y * stats_.rms_slope_y +
                    2.0 * c * s * stats_.mean_slope_xy;
  return std::sqrt(std::max(ms, 0.0));
}

SampledField HeightField::Sample(int supersample) const {
  const int n = params_.size;
  const int ss = std::clamp(supersample, 1, 8);
  const int m = n * ss;
  SampledField out;
  out.n = m;
  out.supersample = ss;
  out.spacing = 1.0 / ss;
  std::vector<Complex> hs(size_t(m) * m, Complex(0, 0));
  std::vector<Complex> gs(size_t(m) * m, Complex(0, 0));
  // Sample i lies at i / ss + delta texels.
  const double delta = 0.5 / ss - 0.5;
  const double norm = 1.0 / (double(n) * n);
  for (int iy = 0; iy < n; ++iy) {
    bool ny_y = false;
    const int ky = SignedFrequency(iy, n, &ny_y);
    const double wy = 2.0 * M_PI * ky / n;
    for (int ix = 0; ix < n; ++ix) {
      bool ny_x = false;
      const int kx = SignedFrequency(ix, n, &ny_x);
      const Complex v = spectrum_[size_t(iy) * n + ix];
      if (ny_x || ny_y || v == Complex(0, 0)) continue;
      const double wx = 2.0 * M_PI * kx / n;
      const double angle = (wx + wy) * delta;
      const Complex b = v * Complex(std::cos(angle), std::sin(angle)) * norm;
      const size_t bx = size_t((kx % m + m) % m);
      const size_t by = size_t((ky % m + m) % m);
      hs[by * m + bx] = b;
      // gx + i g_row from one transform: i wx B + i (i wy B).
      gs[by * m + bx] = b * Complex(-wy, wx);
    }
  }
  internal::Fft2d(&hs, m, m, +1);
  internal::Fft2d(&gs, m, m, +1);
  const size_t count = size_t(m) * m;
  out.h.resize(count);
  out.gx.resize(count);
  out.gy.resize(count);
  double lo = 0, hi = 0;
  for (size_t i = 0; i < count; ++i) {
    out.h[i] = hs[i].real();
    out.gx[i] = gs[i].real();
    out.gy[i] = -gs[i].imag();
    if (i == 0 || out.h[i] < lo) lo = out.h[i];
    if (i == 0 || out.h[i] > hi) hi = out.h[i];
  }
  out.min_height = lo;
  out.max_height = hi;
  return out;
}

}  // namespace relief::stimuli
