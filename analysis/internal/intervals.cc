#include "intervals.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "replicates.h"

namespace relief::analysis::internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool Cancelled(const std::atomic<bool>* cancel) {
  return cancel != nullptr && cancel->load(std::memory_order_relaxed);
}

// The constrained maximum of the objective at u, warm started from the full
// parameters `warm` (and from `fallback` when that start is infeasible).
struct Point {
  double u = 0.0;
  double objective = -kInf;
  std::vector<double> p;  // full parameters
};

class Profiler {
 public:
  Profiler(const MleProblem& problem, const Functional& f)
      : problem_(problem), f_(f), lc_(problem, f.a, f.pivot) {}

  Point At(double u, const std::vector<double>& warm,
           const std::vector<double>& fallback) {
    lc_.set_value(u - f_.offset);
    Point out;
    out.u = u;
    for (const std::vector<double>* start : {&warm, &fallback}) {
      std::vector<double> s = lc_.Reduce(*start);
      if (!std::isfinite(Objective(lc_.problem(), s))) {
        // Move the start so that the pivot lands inside its bounds: shift
        // the parameter with the largest other coefficient.
        continue;
      }
      MaximizeOptions mo;
      mo.check = false;
      mo.max_iterations = 100;
      const MleResult r = Maximize(lc_.problem(), s, mo);
      ++fits_;
      if (r.objective > out.objective) {
        out.objective = r.objective;
        out.p = lc_.Expand(r.p);
      }
      if (std::isfinite(out.objective)) break;
    }
    return out;
  }

  // -log-det of the information over the free parameters other than the
  // pivot at the constrained optimum p (full parameters).
  bool LogDet(const std::vector<double>& p, double* log_det) {
    lc_.set_value(f_.At(p) - f_.offset);
    const std::vector<double> r = lc_.Reduce(p);
    std::vector<int> idx;
    for (size_t j = 0; j < r.size(); ++j) {
      if (!lc_.problem().fixed[j]) idx.push_back(static_cast<int>(j));
    }
    return LogDetInformation(lc_.problem(), r, idx, log_det);
  }

  int fits() const { return fits_; }

 private:
  const MleProblem& problem_;
  const Functional& f_;
  LinearConstraint lc_;
  int fits_ = 0;
};

}  // namespace

ProfileOutcome ProfileInterval(const MleProblem& problem,
                               const std::vector<double>& p_hat,
                               const Functional& f, double drop2, double step,
                               double u_lo, double u_hi,
                               const std::atomic<bool>* cancel) {
  ProfileOutcome out;
  Profiler prof(problem, f);
  const double u_hat = f.At(p_hat);
  const double obj_hat = Objective(problem, p_hat);
  const double target = obj_hat - 0.5 * drop2;
  const double better_tol = 1e-6 * (1.0 + std::fabs(obj_hat));
  const double root_target = std::sqrt(drop2);
  auto root = [&](double obj) {
    return std::sqrt(2.0 * std::max(0.0, obj_hat - obj)) - root_target;
  };
  for (int dir : {-1, 1}) {
    const double limit = dir < 0 ? u_lo : u_hi;
    const double room = std::fabs(limit - u_hat);
    double h = step;
    if (!(h > 0) || !std::isfinite(h)) {
      h = std::isfinite(room) ? 0.1 * room
                              : 0.1 * std::max(std::fabs(u_hat), 1.0);
    }
    if (std::isfinite(room)) h = std::min(h, 0.5 * room);
    if (!(h > 0)) {
      // The estimate sits on the edge of the box on this side.
      continue;
    }
    Point prev{u_hat, obj_hat, p_hat};
    std::optional<double> end;
    bool unbounded = false;
    for (int it = 0; it < 40; ++it) {
      if (Cancelled(cancel)) {
        out.cancelled = true;
        return out;
      }
      double u = prev.u + dir * h;
      bool at_limit = false;
      if (dir * (u - limit) >= 0) {
        u = limit;
        at_limit = true;
      }
      Point cur = prof.At(u, prev.p, p_hat);
      if (cur.objective > obj_hat + better_tol) {
        out.better = true;
        out.better_p = cur.p;
        out.fits = prof.fits();
        return out;
      }
      if (cur.objective <= target) {
        // Bracketed between prev (above) and cur (below or infeasible):
        // secant on the signed root where both are finite, else bisection.
        Point a = prev, b = cur;
        for (int r = 0; r < 30; ++r) {
          if (Cancelled(cancel)) {
            out.cancelled = true;
            return out;
          }
          double um;
          if (std::isfinite(b.objective)) {
            const double ra = root(a.objective), rb = root(b.objective);
            um = rb != ra ? a.u - ra * (b.u - a.u) / (rb - ra)
                          : 0.5 * (a.u + b.u);
            // Keep inside the bracket, away from its ends.
            const double lo = std::min(a.u, b.u), hi = std::max(a.u, b.u);
            const double margin = 0.02 * (hi - lo);
            um = std::clamp(um, lo + margin, hi - margin);
          } else {
            um = 0.5 * (a.u + b.u);
          }
          const Point m = prof.At(um, a.p, p_hat);
          if (m.objective > obj_hat + better_tol) {
            out.better = true;
            out.better_p = m.p;
            out.fits = prof.fits();
            return out;
          }
          if (m.objective > target) {
            a = m;
          } else {
            b = m;
          }
          const bool close =
              std::isfinite(m.objective) &&
              std::fabs(m.objective - target) < 1e-4 * std::max(1.0, drop2);
          if (close ||
              std::fabs(b.u - a.u) <= 1e-10 * std::max(1.0, std::fabs(a.u))) {
            break;
          }
        }
        if (!std::isfinite(b.objective) &&
            std::fabs(b.u - a.u) <= 1e-8 * std::max(1.0, std::fabs(a.u))) {
          // The feasible side never fell to the level: the edge of the box.
          unbounded = true;
        } else if (std::isfinite(b.objective)) {
          // Interpolate between the bracket's ends on the signed root.
          const double ra = root(a.objective), rb = root(b.objective);
          end = rb != ra ? a.u - ra * (b.u - a.u) / (rb - ra) : a.u;
        } else {
          end = a.u;
        }
        break;
      }
      if (at_limit || !std::isfinite(cur.objective)) {
        unbounded = true;
        break;
      }
      // Next step from a quadratic model of the drop.
      const double drop = obj_hat - cur.objective;
      const double d = std::fabs(cur.u - u_hat);
      double next = 2.0 * h;
      if (drop > 1e-12) {
        const double predicted = d * std::sqrt(0.5 * drop2 / drop) - d;
        next = std::clamp(1.2 * predicted, 0.5 * h, 4.0 * h);
      }
      h = next;
      prev = cur;
    }
    if (!unbounded && end) {
      (dir < 0 ? out.lo : out.hi) = *end;
    }
  }
  out.fits = prof.fits();
  return out;
}

PosteriorOutcome PosteriorInterval(const MleProblem& problem,
                                   const std::vector<double>& p_hat,
                                   const Functional& f, double level,
                                   double step, double u_lo, double u_hi,
                                   const std::vector<double>& log_jacobian,
                                   const std::atomic<bool>* cancel) {
  PosteriorOutcome out;
  // The range: where the profiled log posterior has fallen by 9.
  const ProfileOutcome range =
      ProfileInterval(problem, p_hat, f, 18.0, step, u_lo, u_hi, cancel);
  if (range.cancelled) {
    out.cancelled = true;
    return out;
  }
  if (range.better) return out;
  const double r_lo = range.lo.value_or(u_lo);
  const double r_hi = range.hi.value_or(u_hi);
  if (!std::isfinite(r_lo) || !std::isfinite(r_hi) || !(r_hi > r_lo)) {
    return out;
  }
  constexpr int kGrid = 41;
  std::vector<double> u(kGrid), logm(kGrid, -kInf);
  for (int i = 0; i < kGrid; ++i) u[i] = r_lo + (r_hi - r_lo) * i / (kGrid - 1);
  Profiler prof(problem, f);
  const double u_hat = f.At(p_hat);
  int centre = 0;
  for (int i = 1; i < kGrid; ++i) {
    if (std::fabs(u[i] - u_hat) < std::fabs(u[centre] - u_hat)) centre = i;
  }
  auto jac = [&](const std::vector<double>& p) {
    double s = 0.0;
    for (size_t j = 0; j < log_jacobian.size(); ++j)
      s += log_jacobian[j] * p[j];
    return s;
  };
  for (int dir : {-1, 1}) {
    std::vector<double> warm = p_hat;
    for (int i = dir < 0 ? centre : centre + 1; i >= 0 && i < kGrid; i += dir) {
      if (Cancelled(cancel)) {
        out.cancelled = true;
        return out;
      }
      const Point pt = prof.At(u[i], warm, p_hat);
      if (!std::isfinite(pt.objective)) continue;
      warm = pt.p;
      double log_det = 0.0;
      if (!prof.LogDet(pt.p, &log_det)) continue;
      logm[i] = pt.objective + jac(pt.p) - 0.5 * log_det;
    }
  }
  double top = -kInf;
  for (double v : logm) top = std::max(top, v);
  if (!std::isfinite(top)) return out;
  std::vector<double> w(kGrid);
  for (int i = 0; i < kGrid; ++i) {
    w[i] = std::isfinite(logm[i]) ? std::exp(logm[i] - top) : 0.0;
  }
  std::vector<double> cdf(kGrid, 0.0);
  for (int i = 1; i < kGrid; ++i) {
    cdf[i] = cdf[i - 1] + 0.5 * (w[i] + w[i - 1]) * (u[i] - u[i - 1]);
  }
  const double total = cdf.back();
  if (!(total > 0)) return out;
  auto quantile = [&](double q) {
    const double target = q * total;
    for (int i = 1; i < kGrid; ++i) {
      if (cdf[i] >= target) {
        // Inside the trapezoid [u_{i-1}, u_i]: solve the quadratic for the
        // linearly varying density.
        const double du = u[i] - u[i - 1];
        const double w0 = w[i - 1], w1 = w[i];
        const double need = target - cdf[i - 1];
        const double slope = (w1 - w0) / du;
        double t;
        if (std::fabs(slope) < 1e-12 * std::max(w0, 1e-300)) {
          t = w0 > 0 ? need / w0 : 0.5 * du;
        } else {
          const double disc = w0 * w0 + 2.0 * slope * need;
          t = (-w0 + std::sqrt(std::max(disc, 0.0))) / slope;
        }
        return u[i - 1] + std::clamp(t, 0.0, du);
      }
    }
    return u.back();
  };
  out.lo = quantile(0.5 * (1.0 - level));
  out.hi = quantile(0.5 * (1.0 + level));
  out.truncated =
      (w.front() > 1e-3 && !range.lo) || (w.back() > 1e-3 && !range.hi);
  out.ok = true;
  return out;
}

std::optional<std::pair<double, double>> PercentileInterval(
    const std::vector<double>& sample, double level) {
  const std::optional<double> lo = Quantile(sample, 0.5 - 0.5 * level);
  const std::optional<double> hi = Quantile(sample, 0.5 + 0.5 * level);
  if (!lo || !hi) return std::nullopt;
  return std::pair{*lo, *hi};
}

std::optional<std::pair<double, double>> BcaInterval(
    const std::vector<double>& sample, double estimate,
    const std::vector<double>& jack, const std::vector<double>& weights,
    double level) {
  if (sample.empty() || jack.empty() || jack.size() != weights.size()) {
    return std::nullopt;
  }
  double below = 0.0;
  for (double v : sample)
    below += v < estimate ? 1.0 : v == estimate ? 0.5 : 0.0;
  const double p0 = below / sample.size();
  if (!(p0 > 0.0 && p0 < 1.0)) return std::nullopt;
  const double z0 = NormalQuantile(p0);
  double wsum = 0.0, mean = 0.0;
  for (size_t i = 0; i < jack.size(); ++i) {
    wsum += weights[i];
    mean += weights[i] * jack[i];
  }
  if (!(wsum > 0)) return std::nullopt;
  mean /= wsum;
  double s2 = 0.0, s3 = 0.0;
  for (size_t i = 0; i < jack.size(); ++i) {
    const double d = mean - jack[i];
    s2 += weights[i] * d * d;
    s3 += weights[i] * d * d * d;
  }
  const double a = s2 > 0 ? s3 / (6.0 * std::pow(s2, 1.5)) : 0.0;
  if (!std::isfinite(a)) return std::nullopt;
  auto adjusted = [&](double q) {
    const double z = NormalQuantile(q);
    const double denom = 1.0 - a * (z0 + z);
    if (!(denom > 0)) return std::optional<double>();
    return std::optional<double>(NormalCdf(z0 + (z0 + z) / denom));
  };
  const std::optional<double> q_lo = adjusted(0.5 - 0.5 * level);
  const std::optional<double> q_hi = adjusted(0.5 + 0.5 * level);
  if (!q_lo || !q_hi) return std::nullopt;
  const std::optional<double> lo = Quantile(sample, *q_lo);
  const std::optional<double> hi = Quantile(sample, *q_hi);
  if (!lo || !hi) return std::nullopt;
  return std::pair{*lo, *hi};
}

}  // namespace relief::analysis::internal
