// Intervals of a linear function u = offset + a.p of the parameters of an
// MleProblem at its optimum: the profile likelihood (of the objective, the
// log posterior when the problem has priors), the marginal posterior on a
// grid, and the bootstrap's percentile and BCa intervals of a sample.
#ifndef RELIEF_ANALYSIS_INTERNAL_INTERVALS_H_
#define RELIEF_ANALYSIS_INTERNAL_INTERVALS_H_

#include <atomic>
#include <optional>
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
  /// The grid's ends still carried density (> 1e-3 of the peak) where the
  /// parameter box ends: the interval reaches the edge of the prior's
  /// support.
  bool truncated = false;
  bool ok = false;
  bool cancelled = false;
};

/// The equal-tailed `level` interval of the marginal posterior of u: on a
/// grid of 41 values of u over the profile's range at drop 2 * 9 (about 4
/// standard deviations), the other parameters integrated by the Laplace
/// approximation at each point (the profiled log posterior minus half the
/// log determinant of its negative Hessian in the other free parameters),
/// plus `log_jacobian`.p (the log Jacobian of the working parameters
/// against those the prior is stated in).
PosteriorOutcome PosteriorInterval(const MleProblem& problem,
                                   const std::vector<double>& p_hat,
                                   const Functional& f, double level,
                                   double step, double u_lo, double u_hi,
                                   const std::vector<double>& log_jacobian,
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
