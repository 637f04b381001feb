// Intervals of a linear function u = offset + a.p of the parameters of an
// MleProblem at its optimum: the profile likelihood (of the objective, the
// log posterior when the problem has priors), the marginal posterior on a
// grid, and the bootstrap's percentile and BCa intervals of a sample.
#ifndef RELIEF_ANALYSIS_INTERNAL_INTERVALS_H_
#define RELIEF_ANALYSIS_INTERNAL_INTERVALS_H_

#include <atomic>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "mle.h"

namespace relief::analysis::internal {

/// u = offset + a.p; `pivot` is the parameter solved for when u is held (a
/// free parameter with a[pivot] != 0).
struct Functional {
  std::vector<double> a;
  double offset = 0.0;
  int pivot = 0;
  double At(const std::vector<double>& p) const {
    double u = offset;
    for (size_t j = 0; j < a.size(); ++j) u += a[j] * p[j];
    return u;
  }
};

struct ProfileOutcome {
  /// The interval's ends in u; nullopt where the profile had not fallen to
  /// the level at the edge of the parameter box (unbounded on that side).
  std::optional<double> lo, hi;
  bool cancelled = false;
  /// A point better than the optimum turned up (the optimum was a local
  /// one): refit from `better_p`.
  bool better = false;
  std::vector<double> better_p;
  int fits = 0;
};

/// The profile interval {u : 2 (obj(p_hat) - max obj given u) <= drop2} of
/// f, drop2 = chi^2_1 quantile of the level (3.84 for 95 %), searched
/// outward from u(p_hat) in steps starting at `step` (e.g. the Wald
/// standard error) and refined by the secant method on the signed root.
/// `u_lo`, `u_hi`: the range of u over the parameter box.
ProfileOutcome ProfileInterval(const MleProblem& problem,
                               const std::vector<double>& p_hat,
                               const Functional& f, double drop2, double step,
                               double u_lo, double u_hi,
                               const std::atomic<bool>* cancel);

struct PosteriorOutcome {
  std::optional<double> lo, hi;  // equal-tailed, in u
  /// The posterior still carried density (> 1e-3 of its peak) at the edge
  /// of the parameter box (the prior's support): the data say little.
  bool truncated = false;
  bool ok = false;
  bool cancelled = false;
  /// "grid", "laplace", or "profile posterior" (Laplace failed its check).
  std::string method;
};

/// Equal-tailed `level` intervals of the marginal posteriors of several
/// functions of the free parameters of a small problem (at most four free
/// parameters besides a held rho), by numerical integration on a grid: a
/// coarse grid over the box finds where the posterior lives (within 12 of
/// its peak in log density), a finer one over that region integrates it.
/// The density is exp(objective + log_jacobian.p).
std::vector<PosteriorOutcome> GridPosterior(
    const MleProblem& problem, const std::vector<double>& p_hat,
    const std::vector<Functional>& fs, double level,
    const std::vector<double>& log_jacobian, const std::atomic<bool>* cancel);

/// The Laplace approximation's interval for u (Gaussian at p_hat with the
/// inverse negative Hessian of the objective: u_hat +- z se_u), checked:
/// the profiled log posterior must have fallen by z^2/2 within 30 % at both
/// ends; if not, the interval of the profiled log posterior at the same
/// level is returned instead (method "profile posterior").
PosteriorOutcome LaplacePosterior(const MleProblem& problem,
                                  const std::vector<double>& p_hat,
                                  const Functional& f, double level,
                                  double se_u, double u_lo, double u_hi,
                                  const std::atomic<bool>* cancel);

/// Bootstrap percentile interval of `sample` at `level`.
std::optional<std::pair<double, double>> PercentileInterval(
    const std::vector<double>& sample, double level);

/// BCa interval (Efron 1987) of `sample` around `estimate`, with the
/// acceleration from the jackknife values `jack` weighted by `weights`
/// (multiplicities). nullopt when the bias correction is undefined (every
/// replicate on one side of the estimate) or the jackknife is degenerate.
std::optional<std::pair<double, double>> BcaInterval(
    const std::vector<double>& sample, double estimate,
    const std::vector<double>& jack, const std::vector<double>& weights,
    double level);

}  // namespace relief::analysis::internal

#endif  // RELIEF_ANALYSIS_INTERNAL_INTERVALS_H_
