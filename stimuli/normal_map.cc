#include "relief/stimuli/normal_map.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "internal/threads.h"
#include "relief/base/check.h"
#include "relief/base/format.h"

namespace relief::stimuli {

namespace {

// Six significant digits (printf's %g), for names and messages.
std::string Num(double v) { return FormatSignificant(v, 6); }

// Bilinear height of the periodic field at column x, row r (file order;
// both in texels, any real value).
double HeightAt(const std::vector<double>& h, int n, double x, double r) {
  const double fx = std::floor(x), fr = std::floor(r);
  const double ax = x - fx, ar = r - fr;
  const auto wrap = [n](double v) {
    int64_t k = int64_t(v) % n;
    return int(k < 0 ? k + n : k);
  };
  const int c0 = wrap(fx), r0 = wrap(fr);
  const int c1 = c0 + 1 == n ? 0 : c0 + 1;
  const int r1 = r0 + 1 == n ? 0 : r0 + 1;
  const double h00 = h[size_t(r0) * n + c0], h01 = h[size_t(r0) * n + c1];
  const double h10 = h[size_t(r1) * n + c0], h11 = h[size_t(r1) * n + c1];
  return (1 - ar) * ((1 - ax) * h00 + ax * h01) +
         ar * ((1 - ax) * h10 + ax * h11);
}

}  // namespace

bool HorizonMapOptions::IsValid(std::string* why) const {
  why = ReasonSink(why);
  if (azimuths < 1 || azimuths > 64) {
    *why = "horizon azimuths = " + std::to_string(azimuths) +
           " is outside [1, 64]";
    return false;
  }
  if (!(max_distance > 0.0 && max_distance <= 16384.0)) {
    *why = "horizon distance = " + Num(max_distance) +
           " is outside (0, 16384] texels";
    return false;
  }
  if (!(step > 0.0 && step <= max_distance)) {
    *why = "horizon step = " + Num(step) + " is outside (0, distance]";
    return false;
  }
  return true;
}

bool NormalMapOptions::IsValid(std::string* why) const {
  why = ReasonSink(why);
  if (!(theta_deg >= 0.0 && theta_deg <= 90.0)) {
    *why = "theta = " + Num(theta_deg) + " deg is outside [0, 90]";
    return false;
  }
  if (!std::isfinite(phi_deg)) {
    *why = "phi = " + Num(phi_deg) + " is not finite";
    return false;
  }
  if (!(albedo > 0.0 && albedo <= 1.0)) {
    *why = "albedo = " + Num(albedo) + " is outside (0, 1]";
    return false;
  }
  if (!(exposure > 0.0 && exposure <= 100.0)) {
    *why = "exposure = " + Num(exposure) + " is outside (0, 100]";
    return false;
  }
  if (threads < 0 || threads > 1024) {
    *why = "threads = " + std::to_string(threads) + " is outside [0, 1024]";
    return false;
  }
  return true;
}

struct NormalMapRenderer::Impl {
  std::shared_ptr<const HeightField> field;
  int n = 0;
  std::vector<float> nx, ny, nz;  // unit normals, file order
  int azimuths = 0;               // 0: no horizon map
  std::vector<float> horizon;     // [azimuth][texel]
};

NormalMapRenderer::NormalMapRenderer(
    std::shared_ptr<const HeightField> field,
    const std::optional<HorizonMapOptions>& horizon)
    : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.field = std::move(field);
  const SampledField s = d.field->Sample(1);
  const int n = s.n;
  d.n = n;
  const size_t count = size_t(n) * n;
  d.nx.resize(count);
  d.ny.resize(count);
  d.nz.resize(count);
  for (size_t i = 0; i < count; ++i) {
    const double inv =
        1.0 / std::sqrt(s.gx[i] * s.gx[i] + s.gy[i] * s.gy[i] + 1.0);
    d.nx[i] = float(-s.gx[i] * inv);
    d.ny[i] = float(-s.gy[i] * inv);
    d.nz[i] = float(inv);
  }
  if (!horizon) return;
  std::string why;
  if (!horizon->IsValid(&why)) {
    // A programmer error (the options are the caller's own): say why.
    std::fprintf(stderr, "NormalMapRenderer: %s\n", why.c_str());
    std::abort();
  }
  const int k_count = horizon->azimuths;
  d.azimuths = k_count;
  d.horizon.assign(size_t(k_count) * count, 0.0f);
  const double top = s.max_height;
  const int steps = int(std::floor(horizon->max_distance / horizon->step));
  tbb::parallel_for(0, n, [&](int row) {
    for (int k = 0; k < k_count; ++k) {
      double c, sn;
      CosSinDegrees(360.0 * k / k_count, &c, &sn);
      float* out = d.horizon.data() + size_t(k) * count + size_t(row) * n;
      for (int col = 0; col < n; ++col) {
        const double h0 = s.h[size_t(row) * n + col];
        double best = 0.0;  // tangents below the horizontal do not matter
        for (int j = 1; j <= steps; ++j) {
          const double dist = j * horizon->step;
          // Nothing farther can rise above the best tangent so far.
          if ((top - h0) / dist <= best) break;
          // y runs up, against the file's rows.
          const double h = HeightAt(s.h, n, col + dist * c, row - dist * sn);
          best = std::max(best, (h - h0) / dist);
        }
        out[col] = float(best);
      }
    }
  });
}

NormalMapRenderer::~NormalMapRenderer() = default;

int NormalMapRenderer::size() const { return impl_->n; }

bool NormalMapRenderer::has_horizon_map() const { return impl_->azimuths > 0; }

float NormalMapRenderer::Horizon(int k, int col, int row) const {
  const Impl& d = *impl_;
  return d.horizon[size_t(k) * d.n * d.n + size_t(row) * d.n + col];
}

bool NormalMapRenderer::Render(const NormalMapOptions& options,
                               NormalMapResult* result,
                               std::string* error) const {
  if (!options.IsValid(error)) return false;
  const Impl& d = *impl_;
  if (options.horizon_shadows && d.azimuths == 0) {
    *error = "horizon shadows need a horizon map";
    return false;
  }
  double cos_theta, sin_theta, cos_phi, sin_phi;
  CosSinDegrees(options.theta_deg, &cos_theta, &sin_theta);
  CosSinDegrees(options.phi_deg, &cos_phi, &sin_phi);
  const float lx = float(sin_theta * cos_phi), ly = float(sin_theta * sin_phi);
  const float lz = float(cos_theta);
  const int n = d.n;
  const size_t count = size_t(n) * n;
  result->width = n;
  result->height = n;
  result->pixels.resize(count);
  const float gain = float(options.exposure * options.albedo);
  // The two azimuths of the map around phi and the weight of the second.
  const float* h0 = nullptr;
  const float* h1 = nullptr;
  float w1 = 0;
  const bool shadows = options.horizon_shadows && sin_theta > 0.0;
  if (shadows) {
    double u = std::fmod(options.phi_deg, 360.0) / (360.0 / d.azimuths);
    if (u < 0) u += d.azimuths;
    const double fl = std::floor(u);
    const int k0 = int(fl) % d.azimuths;
    const int k1 = (k0 + 1) % d.azimuths;
    w1 = float(u - fl);
    h0 = d.horizon.data() + size_t(k0) * count;
    h1 = d.horizon.data() + size_t(k1) * count;
  }
  // Blocked where H > cot theta, tested as H sin theta > cos theta.
  const float st = float(sin_theta), ct = float(cos_theta);
  std::atomic<int64_t> attached{0}, cast{0};
  internal::RunWithThreads(options.threads == 1 ? 0 : options.threads, [&] {
    auto rows = [&](int begin, int end) {
      int64_t a = 0, c = 0;
      for (size_t i = size_t(begin) * n; i < size_t(end) * n; ++i) {
        const float facing = d.nx[i] * lx + d.ny[i] * ly + d.nz[i] * lz;
        float v = 0.0f;
        if (!(facing > 0.0f)) {
          ++a;
        } else if (shadows && ((1.0f - w1) * h0[i] + w1 * h1[i]) * st > ct) {
          ++c;
        } else {
          v = std::min(gain * facing, 1.0f);
        }
        result->pixels[i] = v;
      }
      attached += a;
      cast += c;
    };
    if (options.threads == 1) {
      rows(0, n);
    } else {
      tbb::parallel_for(
          tbb::blocked_range<int>(0, n, 8),
          [&](const tbb::blocked_range<int>& r) { rows(r.begin(), r.end()); });
    }
  });
  result->attached = attached;
  result->cast = cast;
  return true;
}

}  // namespace relief::stimuli
