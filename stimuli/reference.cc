#include "relief/stimuli/reference.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>

#include "internal/shadow.h"
#include "internal/threads.h"
#include "relief/base/check.h"
#include "relief/base/format.h"
#include "relief/stimuli/random_field.h"
#include "relief/stimuli/shading.h"

namespace relief::stimuli {

namespace {

using internal::MarchOutcome;
using internal::MarchView;

// Six significant digits (printf's %g), for names and messages.
std::string Num(double v) { return FormatSignificant(v, 6); }

// The samples of a field as the marches read them: heights and gradients
// as float (the march's memory traffic halved; every method reads the same
// values), the heights also transposed for y-major rays.
struct Prepared {
  int n = 0;
  int supersample = 1;
  double spacing = 1;
  double min_height = 0;  // of the stored (float) heights
  double max_height = 0;
  std::vector<float> h, gx, gy, h_transposed;
};

std::shared_ptr<const Prepared> Prepare(const HeightField& field, int ss) {
  auto p = std::make_shared<Prepared>();
  {
    const SampledField s = field.Sample(ss);
    p->n = s.n;
    p->supersample = s.supersample;
    p->spacing = s.spacing;
    p->h.assign(s.h.begin(), s.h.end());
    p->gx.assign(s.gx.begin(), s.gx.end());
    p->gy.assign(s.gy.begin(), s.gy.end());
  }
  const int n = p->n;
  const auto [lo, hi] = std::minmax_element(p->h.begin(), p->h.end());
  p->min_height = *lo;
  p->max_height = *hi;
  p->h_transposed.resize(size_t(n) * n);
  tbb::parallel_for(0, n, [&](int r) {
    for (int c = 0; c < n; ++c) {
      p->h_transposed[size_t(c) * n + r] = p->h[size_t(r) * n + c];
    }
  });
  return p;
}

// Whether the light's ray from sample (col, row) is blocked. `sweep` holds
// the bounds of SweepBounds (fast) or is null (brute). Either way the
// answer is whether some step j of March blocks the ray; the bound only
// skips steps that cannot.
bool LightBlocked(const MarchView& v, int col, int row, double h0, double top,
                  const internal::SweepResult* sweep, size_t index,
                  int64_t* steps, bool* cleared) {
  int c0, r0;
  internal::ToView(v, col, row, &c0, &r0);
  int64_t hit = 0;
  int64_t j = 1;
  if (sweep) {
    const uint8_t lv = sweep->level[index];
    if (lv == internal::kNoBound) {
      // The likeliest occluder first: one exact step proves most shadows.
      const int64_t jh = sweep->hint[index];
      if (jh >= 1) {
        ++*steps;
        if (internal::RayHeight(v, c0, r0, jh) > internal::RayZ(v, h0, jh)) {
          return true;
        }
      }
    } else {
      for (int l = 0; l < internal::kBoundLevels; ++l) {
        const int64_t jl = internal::kBoundJ[l];
        const MarchOutcome o =
            internal::March(v, c0, r0, h0, j, jl, top, &hit, steps);
        if (o == MarchOutcome::kBlocked) return true;
        if (o == MarchOutcome::kEscaped) return false;
        j = jl;
        if (lv <= l) {
          *cleared = true;
          return false;
        }
      }
    }
  }
  return internal::March(v, c0, r0, h0, j, std::numeric_limits<int64_t>::max(),
                         top, &hit, steps) == MarchOutcome::kBlocked;
}

// The fused axis-aligned test of a sample its exact bound did not clear:
// the step where the bound peaks first, then the whole march.
bool AxisBlocked(const MarchView& v, int col, int row, double h0, double top,
                 int64_t hint, int64_t* steps) {
  int c0, r0;
  internal::ToView(v, col, row, &c0, &r0);
  if (hint >= 1) {
    ++*steps;
    if (internal::RayHeight(v, c0, r0, hint) > internal::RayZ(v, h0, hint)) {
      return true;
    }
  }
  int64_t hit = 0;
  return internal::March(v, c0, r0, h0, 1, std::numeric_limits<int64_t>::max(),
                         top, &hit, steps) == MarchOutcome::kBlocked;
}

// Direct irradiance at a hit point of a hemisphere ray: linear along the
// minor axis of the ray's view between two samples of one grid line.
double DirectAt(const MarchView& v, const std::vector<double>& direct, int c0,
                int r0, int64_t j) {
  const int n = v.n;
  const int c = internal::Wrap(int64_t(c0) + v.sx * j, n);
  const double y = double(r0) + double(j) * v.m;
  const double fl = std::floor(y);
  const double f = y - fl;
  const int r = internal::Wrap(int64_t(fl), n);
  const int r1 = r + 1 == n ? 0 : r + 1;
  double a, b;
  if (v.transposed) {  // major = file row c, minor = file column r
    a = direct[size_t(c) * n + r];
    b = direct[size_t(c) * n + r1];
  } else {
    a = direct[size_t(r) * n + c];
    b = direct[size_t(r1) * n + c];
  }
  return a + f * (b - a);
}

// The irradiance of sample (col, row): the light's (`direct`), the sky's
// through the hemisphere rays that escape, and one bounce of the light from
// where the others hit.
double SampleIrradiance(const Prepared& p, const ReferenceOptions& options,
                        const std::vector<double>& direct, int col, int row,
                        double ray_top) {
  const Prepared& s = p;
  const int n = s.n;
  const int k = options.hemisphere_rays;
  const double lo = s.min_height;
  const size_t i = size_t(row) * n + col;
  const double gx = s.gx[i], gy = s.gy[i];
  const double inv = 1.0 / std::sqrt(gx * gx + gy * gy + 1.0);
  const double nx = -gx * inv, ny = -gy * inv, nz = inv;
  // A frame (t, b, n): t = n x (1,0,0) or (0,1,0) x n.
  double tx, ty, tz;
  if (std::abs(nx) < 0.9) {
    tx = 0, ty = nz, tz = -ny;
  } else {
    tx = nz, ty = 0, tz = -nx;
  }
  const double tl = 1.0 / std::sqrt(tx * tx + ty * ty + tz * tz);
  tx *= tl, ty *= tl, tz *= tl;
  const double bx = ny * tz - nz * ty, by = nz * tx - nx * tz,
               bz = nx * ty - ny * tx;
  // Stratified directions, rotated by a per-sample random offset.
  SplitMix64 rng(uint64_t(i) * 0x9e3779b97f4a7c15ULL + 0x2545f491ULL);
  const double rotation = rng.Uniform();
  int escaped = 0;
  double bounce = 0;
  for (int q = 0; q < k; ++q) {
    const double u1 = (q + 0.5) / k;
    double u2 = rotation + q * 0.6180339887498949;
    u2 -= std::floor(u2);
    const double rad = std::sqrt(u1), ang = 2.0 * M_PI * u2;
    const double ax = rad * std::cos(ang), ay = rad * std::sin(ang),
                 az = std::sqrt(1.0 - u1);
    const double wx = ax * tx + ay * bx + az * nx;
    const double wy = ax * ty + ay * by + az * ny;
    const double wz = ax * tz + ay * bz + az * nz;
    const double hl = std::sqrt(wx * wx + wy * wy);
    if (hl < 1e-12) {
      escaped += wz > 0;
      continue;
    }
    const MarchView rv =
        internal::MakeView(s.h.data(), p.h_transposed.data(), n, s.spacing,
                           wx / hl, wy / hl, wz / hl);
    // Rising rays end above the field; falling ones hit it before they are
    // below its lowest point; level ones are given four periods.
    int64_t j_end;
    if (rv.rise > 0) {
      j_end = std::numeric_limits<int64_t>::max();
    } else if (rv.rise < 0) {
      j_end = int64_t(std::ceil((s.h[i] - lo + 1.0) / -rv.rise)) + 2;
    } else {
      j_end = 4 * int64_t(n);
    }
    int c0, r0;
    internal::ToView(rv, col, row, &c0, &r0);
    int64_t hit = 0, unused = 0;
    const MarchOutcome o =
        internal::March(rv, c0, r0, s.h[i], 1, j_end, ray_top, &hit, &unused);
    if (o == MarchOutcome::kBlocked) {
      bounce += DirectAt(rv, direct, c0, r0, hit);
    } else {
      ++escaped;
    }
  }
  double e = direct[i] + options.ambient * double(escaped) / k;
  if (options.interreflection) e += options.albedo * bounce / k;
  return e;
}

// The irradiance of every sample (SampleIrradiance), rows in parallel.
std::vector<double> Irradiance(const Prepared& p,
                               const ReferenceOptions& options,
                               const std::vector<double>& direct) {
  const int n = p.n;
  std::vector<double> total(size_t(n) * n);
  const double lo = p.min_height, hi = p.max_height;
  const double ray_top = hi + internal::BoundMargin(lo, hi, 4.0 * n);
  internal::RunWithThreads(options.threads, [&] {
    tbb::parallel_for(0, n, [&](int row) {
      for (int col = 0; col < n; ++col) {
        total[size_t(row) * n + col] =
            SampleIrradiance(p, options, direct, col, row, ray_top);
      }
    });
  });
  return total;
}

// The output pixels: each the mean of its ss x ss samples' irradiance times
// exposure and albedo, clipped at 1 (counted in result->clipped).
void Resolve(const std::vector<double>& irradiance, int n, int size, int ss,
             const ReferenceOptions& options, ReferenceResult* result) {
  result->pixels.assign(size_t(size) * size, 0.0f);
  std::atomic<int64_t> clipped{0};
  const double gain = options.exposure * options.albedo / (ss * ss);
  tbb::parallel_for(0, size, [&](int py) {
    int64_t cl = 0;
    for (int px = 0; px < size; ++px) {
      double sum = 0;
      for (int sy = 0; sy < ss; ++sy) {
        const double* line = &irradiance[size_t(py * ss + sy) * n + px * ss];
        for (int sx = 0; sx < ss; ++sx) sum += line[sx];
      }
      double v = gain * sum;
      if (v > 1.0) {
        v = 1.0;
        ++cl;
      }
      result->pixels[size_t(py) * size + px] = float(v);
    }
    clipped += cl;
  });
  result->clipped = clipped;
}

}  // namespace

std::string_view ShadowMethodName(ShadowMethod method) {
  return method == ShadowMethod::kFast ? "fast" : "brute";
}

std::optional<ShadowMethod> ParseShadowMethod(std::string_view name) {
  if (name == "fast") return ShadowMethod::kFast;
  if (name == "brute") return ShadowMethod::kBrute;
  return std::nullopt;
}

bool ReferenceOptions::IsValid(std::string* why) const {
  why = ReasonSink(why);
  if (!(theta_deg >= 0.0 && theta_deg <= 89.5)) {
    *why = "theta = " + Num(theta_deg) +
           " deg is outside [0, 89.5] for the physical reference";
    return false;
  }
  if (!std::isfinite(phi_deg)) {
    *why = "phi = " + Num(phi_deg) + " is not finite";
    return false;
  }
  if (supersample < 1 || supersample > 8) {
    *why =
        "supersample = " + std::to_string(supersample) + " is outside [1, 8]";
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
  if (!(ambient >= 0.0 && ambient <= 10.0)) {
    *why = "ambient = " + Num(ambient) + " is outside [0, 10]";
    return false;
  }
  if (hemisphere_rays < 1 || hemisphere_rays > 1024) {
    *why = "hemisphere rays = " + std::to_string(hemisphere_rays) +
           " is outside [1, 1024]";
    return false;
  }
  if (threads < 0 || threads > 1024) {
    *why = "threads = " + std::to_string(threads) + " is outside [0, 1024]";
    return false;
  }
  return true;
}

double ReferenceResult::ShadowedFraction() const {
  return samples > 0 ? double(attached + cast) / double(samples) : 0.0;
}

double ReferenceResult::AttachedFraction() const {
  return samples > 0 ? double(attached) / double(samples) : 0.0;
}

struct ReferenceRenderer::Impl {
  std::shared_ptr<const HeightField> field;
  std::shared_ptr<const Prepared> prepared;
  internal::SweepResult sweep;  // storage reused from render to render

  // The samples of `options`' supersampling, prepared on first use.
  const Prepared* Get(const ReferenceOptions& options, std::string* error);
  // The light's shadow test for every sample: result->shadow, the counts
  // and the work counters; `direct` (if not null) gets max(0, n.l) V.
  void ShadowPass(const Prepared& p, const ReferenceOptions& options,
                  ReferenceResult* result, std::vector<double>* direct);
};

const Prepared* ReferenceRenderer::Impl::Get(const ReferenceOptions& options,
                                             std::string* error) {
  if (!options.IsValid(error)) return nullptr;
  const int size = field->size();
  const int ss = options.supersample;
  if (int64_t(size) * ss * int64_t(size) * ss > (int64_t{1} << 24)) {
    *error = "size " + std::to_string(size) + " with supersample " +
             std::to_string(ss) + " exceeds 4096 x 4096 samples";
    return nullptr;
  }
  if (!prepared || prepared->supersample != ss) {
    prepared = nullptr;  // release the old samples first
    prepared = Prepare(*field, ss);
  }
  return prepared.get();
}

namespace {

// What the shadow test of every row shares: the prepared field, the light,
// the march view along it and the choice of bound.
struct ShadowRows {
  const Prepared& s;
  int n;
  double lx, ly, lz;
  bool cast_possible, fused, fast;
  MarchView view;
  double margin, top;
  int64_t t_top;
  const internal::SweepResult* sweep;
  ReferenceResult* result;
  std::vector<double>* direct;
};

// The counts the rows add up (ReferenceResult's attached, cast,
// march_steps, bound_cleared and fully_marched).
struct ShadowCounts {
  int64_t attached = 0, cast = 0, steps = 0, cleared = 0, full = 0;
};

// The light's test of each sample of `row`: attached shadow (facing away),
// cast shadow (the march meets the field) or lit, with the direct
// irradiance of the lit where asked for.
void ShadowRow(const ShadowRows& w, int row, ShadowCounts* k) {
  const Prepared& s = w.s;
  const int n = w.n;
  // The light's test of a sample facing the light.
  auto decide = [&](size_t i, double facing, bool blocked) {
    if (blocked) {
      w.result->shadow[i] = 2;
      ++k->cast;
    } else if (w.direct) {
      const double gx = s.gx[i], gy = s.gy[i];
      (*w.direct)[i] = facing / std::sqrt(gx * gx + gy * gy + 1.0);
    }
  };
  // n.l times |(-gx, -gy, 1)|: its sign decides attached shadow.
  auto facing_of = [&](size_t i) {
    return -double(s.gx[i]) * w.lx - double(s.gy[i]) * w.ly + w.lz;
  };
  if (w.fused) {
    internal::SweepAxisLine(
        w.view, w.t_top, w.margin, row, [&](int col, bool clear, int64_t hint) {
          const size_t i = size_t(row) * n + col;
          const double facing = facing_of(i);
          if (!(facing > 0.0)) {
            w.result->shadow[i] = 1;
            ++k->attached;
            return;
          }
          bool blocked = false;
          if (clear) {
            ++k->cleared;
          } else {
            blocked =
                AxisBlocked(w.view, col, row, s.h[i], w.top, hint, &k->steps);
            if (!blocked) ++k->full;
          }
          decide(i, facing, blocked);
        });
    return;
  }
  for (int col = 0; col < n; ++col) {
    const size_t i = size_t(row) * n + col;
    const double facing = facing_of(i);
    if (!(facing > 0.0)) {
      w.result->shadow[i] = 1;
      ++k->attached;
      continue;
    }
    bool blocked = false;
    if (w.cast_possible) {
      bool was_cleared = false;
      blocked =
          LightBlocked(w.view, col, row, s.h[i], w.top,
                       w.fast ? w.sweep : nullptr, i, &k->steps, &was_cleared);
      if (was_cleared) {
        ++k->cleared;
      } else if (!blocked) {
        ++k->full;
      }
    }
    decide(i, facing, blocked);
  }
}

}  // namespace

void ReferenceRenderer::Impl::ShadowPass(const Prepared& p,
                                         const ReferenceOptions& options,
                                         ReferenceResult* result,
                                         std::vector<double>* direct) {
  const Prepared& s = p;
  const int n = s.n;
  const size_t count = size_t(n) * n;
  double cos_phi, sin_phi;
  CosSinDegrees(options.phi_deg, &cos_phi, &sin_phi);
  double cos_theta, sin_theta;
  CosSinDegrees(options.theta_deg, &cos_theta, &sin_theta);
  const double lo = s.min_height, hi = s.max_height;
  ShadowRows w{s, n, sin_theta * cos_phi, sin_theta * sin_phi, cos_theta,
               // No cast shadow from a light straight above.
               sin_theta > 0.0, false, false, MarchView{}, 0, 0, 0, &sweep,
               result, direct};
  if (w.cast_possible) {
    w.view = internal::MakeView(s.h.data(), p.h_transposed.data(), n, s.spacing,
                                cos_phi, sin_phi, cos_theta / sin_theta);
    w.margin = internal::BoundMargin(lo, hi, (hi - lo) / w.view.rise + 2);
    w.top = hi + w.margin;
  }
  result->width = field->size();
  result->height = field->size();
  result->supersample = s.supersample;
  result->samples = int64_t(count);
  result->shadow.assign(count, 0);
  if (direct) direct->assign(count, 0.0);
  // The bound: exact and cheap for axis-aligned rays (fused with the
  // decisions along the file's rows); for other azimuths a banded bound
  // that costs about as much as six march steps per band and sample, used
  // where the march from mean height (0) to the top is longer than that.
  // Either way every decision is the march's.
  bool bound = w.cast_possible && options.shadows == ShadowMethod::kFast;
  if (bound && w.view.m != 0.0) {
    bound = hi / w.view.rise > 6.0 * (1.0 + std::abs(w.view.m));
  }
  w.fused = bound && w.view.m == 0.0 && !w.view.transposed;
  w.fast = bound && !w.fused;
  std::atomic<int64_t> attached{0}, cast{0}, steps{0}, cleared{0}, full{0};
  internal::RunWithThreads(options.threads, [&] {
    if (w.fast) internal::SweepBounds(w.view, lo, hi, w.margin, &sweep);
    w.t_top = w.fused ? internal::SweepTop(w.view, lo, hi, w.margin) : 0;
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 4),
                      [&](const tbb::blocked_range<int>& r) {
                        ShadowCounts k;
                        for (int row = r.begin(); row < r.end(); ++row) {
                          ShadowRow(w, row, &k);
                        }
                        attached += k.attached;
                        cast += k.cast;
                        steps += k.steps;
                        cleared += k.cleared;
                        full += k.full;
                      });
  });
  result->attached = attached;
  result->cast = cast;
  result->march_steps = steps;
  result->bound_cleared = cleared;
  result->fully_marched = full;
}

ReferenceRenderer::ReferenceRenderer(std::shared_ptr<const HeightField> field)
    : impl_(std::make_unique<Impl>()) {
  impl_->field = std::move(field);
}

ReferenceRenderer::~ReferenceRenderer() = default;

const HeightField& ReferenceRenderer::field() const { return *impl_->field; }

bool ReferenceRenderer::Shadows(const ReferenceOptions& options,
                                ReferenceResult* result, std::string* error) {
  const Prepared* p = impl_->Get(options, error);
  if (!p) return false;
  result->pixels.clear();
  result->clipped = 0;
  impl_->ShadowPass(*p, options, result, nullptr);
  return true;
}

bool ReferenceRenderer::Render(const ReferenceOptions& options,
                               ReferenceResult* result, std::string* error) {
  const Prepared* prepared = impl_->Get(options, error);
  if (!prepared) return false;
  const Prepared& p = *prepared;
  std::vector<double> direct;
  impl_->ShadowPass(p, options, result, &direct);
  // Sky and one bounce through cosine-weighted hemisphere rays.
  const bool rays = options.ambient > 0 || options.interreflection;
  const std::vector<double> total =
      rays ? Irradiance(p, options, direct) : std::vector<double>();
  Resolve(rays ? total : direct, p.n, impl_->field->size(), p.supersample,
          options, result);
  return true;
}

double SmithForField(const HeightField& field, double theta_deg,
                     double phi_deg) {
  const double alpha = std::sqrt(2.0) * field.RmsSlopeAlong(phi_deg);
  return SmithShadowFraction(theta_deg * M_PI / 180.0, alpha);
}

TexturePtr ReferenceTexture(const ReferenceResult& result,
                            const std::string& name, std::string* error) {
  std::vector<double> gray(result.pixels.size());
  for (size_t i = 0; i < gray.size(); ++i) {
    const double v = std::clamp(double(result.pixels[i]), 0.0, 1.0);
    gray[i] = double(std::lround(255.0 * v)) / 255.0;
  }
  return Texture::FromGray(name, result.width, result.height, std::move(gray),
                           SampleFormat::kUInt8, error);
}

ReferenceOptions BuiltinReferenceOptions() {
  ReferenceOptions o;
  o.theta_deg = 40.0;
  o.phi_deg = 0.0;
  o.supersample = 2;
  o.shadows = ShadowMethod::kFast;
  o.albedo = 0.8;
  o.exposure = 1.0;
  o.ambient = 0.0;
  o.interreflection = false;
  return o;
}

TexturePtr GenerateReferenceBuiltin(SurfacePreset preset, std::string* error) {
  const auto field = HeightField::Generate(PresetSurface(preset), error);
  if (!field) return nullptr;
  ReferenceRenderer renderer(field);
  ReferenceResult result;
  if (!renderer.Render(BuiltinReferenceOptions(), &result, error)) {
    return nullptr;
  }
  return ReferenceTexture(
      result, "builtin:gaussian-" + std::string(PresetName(preset)), error);
}

}  // namespace relief::stimuli
