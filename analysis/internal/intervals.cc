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
      // Newton from the neighbouring point first; Ceres when that does not
      // reach a verified maximum.
      MaximizeOptions newton;
      newton.use_ceres = false;
      MleResult r = Maximize(lc_.problem(), s, newton);
      if (!r.converged) {
        MaximizeOptions mo;
        mo.check = false;
        mo.polish = false;
        mo.max_iterations = 100;
        MleResult c = Maximize(lc_.problem(), s, mo);
        if (!(r.objective >= c.objective)) r = std::move(c);
      }
      ++fits_;
      if (r.objective > out.objective) {
        out.objective = r.objective;
        out.p = lc_.Expand(r.p);
      }
      if (std::isfinite(out.objective)) break;
    }
    return out;
  }

  int fits() const { return fits_; }

 private:
  const MleProblem& problem_;
  const Functional& f_;
  LinearConstraint lc_;
  int fits_ = 0;
};

// The search of ProfileInterval: the optimum's level, the level the profile
// must fall to, and the walk outward from u(p_hat) on one side at a time.
// Each stage returns false when the search must stop (cancelled, or a
// point better than the optimum found), with `out` already filled in.
class ProfileSearch {
 public:
  ProfileSearch(const MleProblem& problem, const std::vector<double>& p_hat,
                const Functional& f, double drop2,
                const std::atomic<bool>* cancel)
      : p_hat_(p_hat),
        drop2_(drop2),
        cancel_(cancel),
        prof_(problem, f),
        u_hat_(f.At(p_hat)),
        obj_hat_(Objective(problem, p_hat)),
        target_(obj_hat_ - 0.5 * drop2),
        better_tol_(1e-6 * (1.0 + std::fabs(obj_hat_))),
        root_target_(std::sqrt(drop2)) {}

  int fits() const { return prof_.fits(); }

  // Walks the side `dir` (-1 below u_hat, +1 above) toward `limit` and
  // records the interval's end there, if the profile falls to the level.
  bool Side(int dir, double limit, double step, ProfileOutcome* out) {
    const double room = std::fabs(limit - u_hat_);
    double h = FirstStep(step, room);
    if (!(h > 0)) {
      // The estimate sits on the edge of the box on this side.
      return true;
    }
    Point prev{u_hat_, obj_hat_, p_hat_};
    std::optional<double> end;
    bool unbounded = false;
    for (int it = 0; it < 40; ++it) {
      if (Cancelled(cancel_)) {
        out->cancelled = true;
        return false;
      }
      double u = prev.u + dir * h;
      bool at_limit = false;
      if (dir * (u - limit) >= 0) {
        u = limit;
        at_limit = true;
      }
      Point cur = prof_.At(u, prev.p, p_hat_);
      if (Better(cur, out)) return false;
      if (cur.objective <= target_) {
        if (!Refine(prev, cur, &end, &unbounded, out)) return false;
        break;
      }
      if (at_limit || !std::isfinite(cur.objective)) {
        unbounded = true;
        break;
      }
      h = NextStep(cur, h);
      prev = cur;
    }
    if (!unbounded && end) {
      (dir < 0 ? out->lo : out->hi) = *end;
    }
    return true;
  }

 private:
  // The signed root of the drop from the optimum, 0 at the level.
  double Root(double obj) const {
    return std::sqrt(2.0 * std::max(0.0, obj_hat_ - obj)) - root_target_;
  }

  // A point above the optimum: the outcome says so, to refit from there.
  bool Better(const Point& p, ProfileOutcome* out) const {
    if (p.objective > obj_hat_ + better_tol_) {
      out->better = true;
      out->better_p = p.p;
      out->fits = prof_.fits();
      return true;
    }
    return false;
  }

  // The first step: `step` where it is usable, else a tenth of the room
  // (or of |u_hat|), never more than half the room.
  double FirstStep(double step, double room) const {
    double h = step;
    if (!(h > 0) || !std::isfinite(h)) {
      h = std::isfinite(room) ? 0.1 * room
                              : 0.1 * std::max(std::fabs(u_hat_), 1.0);
    }
    if (std::isfinite(room)) h = std::min(h, 0.5 * room);
    return h;
  }

  // Next step from a quadratic model of the drop at `cur`, after step `h`.
  double NextStep(const Point& cur, double h) const {
    const double drop = obj_hat_ - cur.objective;
    const double d = std::fabs(cur.u - u_hat_);
    double next = 2.0 * h;
    if (drop > 1e-12) {
      // Never shorter than the last step: where the profile flattens
      // before a jump, shrinking steps would never cross it.
      const double predicted = d * std::sqrt(0.5 * drop2_ / drop) - d;
      next = std::clamp(1.5 * predicted, h, 4.0 * h);
    }
    return next;
  }

  // The next point tried inside the bracket [a, b]: secant on the signed
  // root where both ends are finite, else bisection.
  double InBracket(const Point& a, const Point& b) const {
    double um;
    if (std::isfinite(b.objective)) {
      const double ra = Root(a.objective), rb = Root(b.objective);
      um = rb != ra ? a.u - ra * (b.u - a.u) / (rb - ra) : 0.5 * (a.u + b.u);
      // Keep inside the bracket, away from its ends.
      const double lo = std::min(a.u, b.u), hi = std::max(a.u, b.u);
      const double margin = 0.02 * (hi - lo);
      um = std::clamp(um, lo + margin, hi - margin);
    } else {
      um = 0.5 * (a.u + b.u);
    }
    return um;
  }

  // Bracketed between a (above the level) and b (below or infeasible):
  // narrows the bracket, then sets the end (or `unbounded` at the edge of
  // the box).
  bool Refine(Point a, Point b, std::optional<double>* end, bool* unbounded,
              ProfileOutcome* out) {
    for (int r = 0; r < 30; ++r) {
      if (Cancelled(cancel_)) {
        out->cancelled = true;
        return false;
      }
      const double um = InBracket(a, b);
      const Point m = prof_.At(um, a.p, p_hat_);
      if (Better(m, out)) return false;
      if (m.objective > target_) {
        a = m;
      } else {
        b = m;
      }
      const bool close =
          std::isfinite(m.objective) &&
          std::fabs(m.objective - target_) < 1e-3 * std::max(1.0, drop2_);
      if (close ||
          std::fabs(b.u - a.u) <= 1e-10 * std::max(1.0, std::fabs(a.u))) {
        break;
      }
    }
    if (!std::isfinite(b.objective) &&
        std::fabs(b.u - a.u) <= 1e-8 * std::max(1.0, std::fabs(a.u))) {
      // The feasible side never fell to the level: the edge of the box.
      *unbounded = true;
    } else if (std::isfinite(b.objective)) {
      // Interpolate between the bracket's ends on the signed root.
      const double ra = Root(a.objective), rb = Root(b.objective);
      *end = rb != ra ? a.u - ra * (b.u - a.u) / (rb - ra) : a.u;
    } else {
      *end = a.u;
    }
    return true;
  }

  const std::vector<double>& p_hat_;
  const double drop2_;
  const std::atomic<bool>* cancel_;
  Profiler prof_;
  const double u_hat_;
  const double obj_hat_;
  const double target_;
  const double better_tol_;
  const double root_target_;
};

}  // namespace

ProfileOutcome ProfileInterval(const MleProblem& problem,
                               const std::vector<double>& p_hat,
                               const Functional& f, double drop2, double step,
                               double u_lo, double u_hi,
                               const std::atomic<bool>* cancel) {
  ProfileOutcome out;
  ProfileSearch search(problem, p_hat, f, drop2, cancel);
  for (int dir : {-1, 1}) {
    if (!search.Side(dir, dir < 0 ? u_lo : u_hi, step, &out)) return out;
  }
  out.fits = search.fits();
  return out;
}

namespace {

// The posterior of a problem's free parameters (at most 4, each in a
// finite box) on a regular grid.
class PosteriorGrid {
 public:
  PosteriorGrid(const MleProblem& problem, const std::vector<double>& p_hat,
                const std::vector<int>& free,
                const std::vector<double>& log_jacobian,
                const std::atomic<bool>* cancel)
      : problem_(problem),
        p_hat_(p_hat),
        free_(free),
        d_(static_cast<int>(free.size())),
        log_jacobian_(log_jacobian),
        cancel_(cancel) {}

  // The log posterior density at p (up to a constant).
  double Density(const std::vector<double>& p) const {
    double s = Objective(problem_, p);
    for (size_t j = 0; j < log_jacobian_.size(); ++j)
      s += log_jacobian_[j] * p[j];
    return s;
  }

  // Evaluates the grid with `n[a]` points from lo[a] to hi[a] on axis a;
  // calls visit(p, log density) for every point. False when cancelled.
  template <typename Visit>
  bool Sweep(const std::vector<double>& lo, const std::vector<double>& hi,
             const std::vector<int>& n, const Visit& visit) const {
    size_t total = 1;
    for (int a = 0; a < d_; ++a) total *= n[a];
    std::vector<double> p = p_hat_;
    for (size_t i = 0; i < total; ++i) {
      if ((i & 4095) == 0 && Cancelled(cancel_)) return false;
      size_t r = i;
      for (int a = d_ - 1; a >= 0; --a) {
        const int k = static_cast<int>(r % n[a]);
        r /= n[a];
        p[free_[a]] =
            n[a] == 1 ? lo[a] : lo[a] + (hi[a] - lo[a]) * k / (n[a] - 1);
      }
      visit(p, Density(p));
    }
    return true;
  }

 private:
  const MleProblem& problem_;
  const std::vector<double>& p_hat_;
  const std::vector<int>& free_;
  const int d_;
  const std::vector<double>& log_jacobian_;
  const std::atomic<bool>* cancel_;
};

// The q-quantile of the values of `uw` (value, weight; sorted by value,
// weights summing to `total`), each point's mass spread over the half-gaps
// around it.
double WeightedQuantile(const std::vector<std::pair<double, double>>& uw,
                        double total, double q) {
  const double target = q * total;
  double acc = 0.0;
  for (size_t i = 0; i < uw.size(); ++i) {
    const double next = acc + uw[i].second;
    if (next >= target) {
      const double left =
          i == 0 ? uw[i].first : 0.5 * (uw[i - 1].first + uw[i].first);
      const double right = i + 1 == uw.size()
                               ? uw[i].first
                               : 0.5 * (uw[i].first + uw[i + 1].first);
      const double frac =
          uw[i].second > 0 ? (target - acc) / uw[i].second : 0.5;
      return left + frac * (right - left);
    }
    acc = next;
  }
  return uw.back().first;
}

// The box of the second pass: the first pass's points within 12 log units
// of the top (and p_hat), one coarse cell wider, within the full box
// lo..hi; with its point counts.
void FineBox(const std::vector<std::pair<std::vector<double>, double>>& coarse,
             double top, const std::vector<double>& p_hat,
             const std::vector<int>& free, const std::vector<double>& lo,
             const std::vector<double>& hi, const std::vector<int>& n1,
             std::vector<double>* rlo, std::vector<double>* rhi,
             std::vector<int>* n2) {
  const int d = static_cast<int>(free.size());
  rlo->assign(d, 0.0);
  rhi->assign(d, 0.0);
  n2->assign(d, 0);
  for (int a = 0; a < d; ++a) {
    (*rlo)[a] = p_hat[free[a]];
    (*rhi)[a] = p_hat[free[a]];
  }
  for (const auto& [p, v] : coarse) {
    if (v < top - 12.0) continue;
    for (int a = 0; a < d; ++a) {
      (*rlo)[a] = std::min((*rlo)[a], p[free[a]]);
      (*rhi)[a] = std::max((*rhi)[a], p[free[a]]);
    }
  }
  for (int a = 0; a < d; ++a) {
    // One coarse cell beyond what carried mass, within the box.
    const double cell = (hi[a] - lo[a]) / (n1[a] - 1);
    (*rlo)[a] = std::max(lo[a], (*rlo)[a] - cell);
    (*rhi)[a] = std::min(hi[a], (*rhi)[a] + cell);
    (*n2)[a] = a < 2 ? 81 : (d == 3 ? 17 : 11);
  }
}

}  // namespace

std::vector<PosteriorOutcome> GridPosterior(
    const MleProblem& problem, const std::vector<double>& p_hat,
    const std::vector<Functional>& fs, double level,
    const std::vector<double>& log_jacobian, const std::atomic<bool>* cancel) {
  std::vector<PosteriorOutcome> out(fs.size());
  std::vector<int> free;
  for (size_t j = 0; j < p_hat.size(); ++j) {
    if (!problem.fixed[j] && static_cast<int>(j) != problem.rho_index) {
      free.push_back(static_cast<int>(j));
    }
  }
  const int d = static_cast<int>(free.size());
  if (d == 0 || d > 4) return out;
  for (int j : free) {
    if (!std::isfinite(problem.lower[j]) || !std::isfinite(problem.upper[j])) {
      return out;
    }
  }
  const PosteriorGrid grid(problem, p_hat, free, log_jacobian, cancel);
  // Pass 1: where the posterior lives.
  std::vector<double> lo(d), hi(d);
  std::vector<int> n1(d);
  for (int a = 0; a < d; ++a) {
    lo[a] = problem.lower[free[a]];
    hi[a] = problem.upper[free[a]];
    n1[a] = a < 2 ? 41 : 9;
  }
  double top = grid.Density(p_hat);
  std::vector<std::pair<std::vector<double>, double>> coarse;
  if (!grid.Sweep(lo, hi, n1, [&](const std::vector<double>& p, double v) {
        if (std::isfinite(v)) {
          coarse.push_back({p, v});
          top = std::max(top, v);
        }
      })) {
    for (auto& o : out) o.cancelled = true;
    return out;
  }
  if (!std::isfinite(top)) return out;
  std::vector<double> rlo, rhi;
  std::vector<int> n2;
  FineBox(coarse, top, p_hat, free, lo, hi, n1, &rlo, &rhi, &n2);
  // Pass 2: integrate. Each point carries its weight and the functions.
  struct Mass {
    double w;
    std::vector<double> u;
  };
  std::vector<Mass> masses;
  double peak = -kInf;
  if (!grid.Sweep(rlo, rhi, n2, [&](const std::vector<double>& p, double v) {
        if (!std::isfinite(v)) return;
        Mass m;
        m.w = v;
        for (const Functional& f : fs) m.u.push_back(f.At(p));
        masses.push_back(std::move(m));
        peak = std::max(peak, v);
      })) {
    for (auto& o : out) o.cancelled = true;
    return out;
  }
  if (masses.empty()) return out;
  double total = 0.0;
  for (Mass& m : masses) {
    m.w = std::exp(m.w - peak);
    total += m.w;
  }
  // Density left at the edge of the box in threshold or spread (the rates'
  // bounds are their natural ends): the interval is cut there.
  bool truncated = false;
  for (const auto& [q, v] : coarse) {
    if (v < peak + std::log(1e-3)) continue;
    for (int a = 0; a < std::min(d, 2); ++a) {
      if (q[free[a]] <= lo[a] || q[free[a]] >= hi[a]) truncated = true;
    }
  }
  for (size_t k = 0; k < fs.size(); ++k) {
    std::vector<std::pair<double, double>> uw;
    uw.reserve(masses.size());
    for (const Mass& m : masses) uw.push_back({m.u[k], m.w});
    std::sort(uw.begin(), uw.end());
    out[k].lo = WeightedQuantile(uw, total, 0.5 * (1.0 - level));
    out[k].hi = WeightedQuantile(uw, total, 0.5 * (1.0 + level));
    out[k].truncated = truncated;
    out[k].ok = true;
    out[k].method = "grid";
  }
  return out;
}

PosteriorOutcome LaplacePosterior(const MleProblem& problem,
                                  const std::vector<double>& p_hat,
                                  const Functional& f, double level,
                                  double se_u, double u_lo, double u_hi,
                                  const std::atomic<bool>* cancel) {
  PosteriorOutcome out;
  const double z = NormalQuantile(0.5 + 0.5 * level);
  const double drop2 = z * z;
  const double u_hat = f.At(p_hat);
  bool laplace_ok = se_u > 0 && std::isfinite(se_u);
  if (laplace_ok) {
    Profiler prof(problem, f);
    const double obj_hat = Objective(problem, p_hat);
    for (int dir : {-1, 1}) {
      if (Cancelled(cancel)) {
        out.cancelled = true;
        return out;
      }
      const double u = u_hat + dir * z * se_u;
      if (u < u_lo || u > u_hi) {
        laplace_ok = false;
        break;
      }
      const Point pt = prof.At(u, p_hat, p_hat);
      const double drop = 2.0 * (obj_hat - pt.objective);
      if (!(std::fabs(drop - drop2) <= 0.3 * drop2)) laplace_ok = false;
    }
  }
  if (laplace_ok) {
    out.lo = u_hat - z * se_u;
    out.hi = u_hat + z * se_u;
    out.ok = true;
    out.method = "laplace";
    return out;
  }
  const ProfileOutcome r =
      ProfileInterval(problem, p_hat, f, drop2, se_u, u_lo, u_hi, cancel);
  if (r.cancelled) {
    out.cancelled = true;
    return out;
  }
  if (r.better) return out;
  out.lo = r.lo;
  out.hi = r.hi;
  out.ok = r.lo.has_value() && r.hi.has_value();
  out.truncated = !r.lo || !r.hi;
  out.method = "profile posterior";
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
