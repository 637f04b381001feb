// The population (hierarchical) tan-power model: one fit across observers
// in which every observer's thresholds follow
//
//   threshold_i(theta) = kappa_i * tan(theta)^(-k_i),  theta in (0, 90) deg,
//
// and (log kappa_i, k_i) are random effects, bivariate normal across
// observers with population means (log kappa, k), SDs and a correlation
// (or independent normals: correlation fixed at 0). The spread beta is one
// for all observers unless each is given its own (a fixed effect); guess
// and lapse rates are one for the population (fixed or free within bounds).
// Parameters are estimated by maximum marginal likelihood: each observer's
// random effects are integrated out by adaptive Gauss-Hermite quadrature,
// and the marginal likelihood is maximised with
// Ceres (BFGS). Intervals are profile-likelihood intervals; k = 1 (the
// micro-facet prediction) is tested at the population level by a
// likelihood-ratio test. docs/ANALYSIS.md "Population model" has the
// details and the validation on simulated observers.
#ifndef RELIEF_ANALYSIS_POPULATION_H_
#define RELIEF_ANALYSIS_POPULATION_H_

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relief/analysis/psychometric_fit.h"
#include "relief/analysis/psychometric_function.h"
#include "relief/base/status.h"

namespace relief::analysis {

enum class RandomEffectsForm {
  kCorrelated,   // bivariate normal: SD(log kappa), SD(k), correlation
  kIndependent,  // two independent normals: correlation fixed at 0
};
/// "correlated", "independent".
std::string_view RandomEffectsFormName(RandomEffectsForm form);
std::optional<RandomEffectsForm> ParseRandomEffectsForm(std::string_view s);

enum class PopulationSpread {
  kPerObserver,  // each observer its own beta (a fixed effect)
  kShared,       // one beta for every observer
};
/// "observer", "shared".
std::string_view PopulationSpreadName(PopulationSpread spread);
std::optional<PopulationSpread> ParsePopulationSpread(std::string_view s);

struct PopulationOptions {
  Family family = Family::kWeibull;
  /// Shared by all observers; free rates are estimated within their bounds.
  RateOption guess{false, 0.5, 0.0, 0.5};
  RateOption lapse{true, 0.0, 0.0, 0.06};
  RandomEffectsForm random_effects = RandomEffectsForm::kCorrelated;
  PopulationSpread spread = PopulationSpread::kShared;
  /// Gauss-Hermite nodes per random effect, in [3, 25]. (One node, the
  /// Laplace approximation, is not offered: see docs/ANALYSIS.md.)
  int quadrature_points = 7;
  /// Interval level in (0, 1).
  double ci_level = 0.95;
  /// false: no profile intervals (lo, hi stay empty); the fit is faster.
  bool profile_intervals = true;
  /// The population value of k tested by the likelihood-ratio test.
  double test_k = 1.0;
  int threads = 0;  // profile searches in parallel; 0: all cores
  bool IsValid(std::string* why) const;
};

/// The trials of one observer (one curve per angle).
struct ObserverCurves {
  std::string observer;
  std::vector<CurveData> curves;
};

/// A population quantity: value, standard error from the observed
/// information of the marginal likelihood (Wald), and the profile-likelihood
/// interval at ci_level. An interval end that the profile did not reach
/// within the parameter's range is empty (open), with a note.
struct PopulationEstimate {
  std::optional<double> value;
  std::optional<double> se;
  std::optional<double> lo;
  std::optional<double> hi;
  bool free = false;  // estimated (not fixed)
  std::string note;   // e.g. "at the boundary 0", "upper end open"
};

/// One observer's conditional (empirical-Bayes, shrunken) estimates: the
/// mean and SD of its random effects given its data and the fitted
/// population. Intervals are mean +- z SD (on the log scale for kappa) and
/// do not include the uncertainty of the population parameters.
struct PopulationObserver {
  std::string observer;
  PopulationEstimate kappa;  // exp(E[log kappa_i | data])
  PopulationEstimate k;      // E[k_i | data]
  double log_kappa_sd = 0.0;
  double k_sd = 0.0;
  double beta = 0.0;  // its spread (the shared one when shared)
  bool beta_at_bound = false;
  /// The observer's angles and conditional thresholds there.
  std::vector<double> theta_deg, threshold;
  long long n_trials = 0;
  std::vector<std::string> warnings;
};

/// Likelihood-ratio test of the population k = test_k (SDs, correlation,
/// spreads and rates free under both).
struct PopulationTest {
  double k0 = 1.0;
  double statistic = 0.0;  // 2 (loglik - loglik_null), >= 0
  int df = 1;
  std::optional<double> p_value;  // chi^2_1 reference
  double loglik_null = 0.0;
  /// false when the chi^2 reference is not to be trusted; `caveats` says
  /// why (few observers, a variance at its boundary, ...).
  bool chi2_reliable = true;
  std::vector<std::string> caveats;
};

struct PopulationFit {
  bool converged = false;
  PopulationEstimate kappa;         // exp(mean log kappa): the median kappa
  PopulationEstimate k;             // mean k
  PopulationEstimate sd_log_kappa;  // between-observer SD of log kappa
  PopulationEstimate sd_k;          // between-observer SD of k
  PopulationEstimate correlation;   // of log kappa and k (0 if independent)
  PopulationEstimate guess;
  PopulationEstimate lapse;
  PopulationEstimate beta;  // the shared spread (kShared only)
  double loglik = 0.0;      // marginal, including log C(n, k)
  int num_free_parameters = 0;
  int n_observers = 0;
  long long n_trials = 0;
  double aic = 0.0;
  /// |loglik with quadrature_points + 4 nodes - loglik|: the quadrature's
  /// error estimate.
  double quadrature_error = 0.0;
  PopulationTest k_test;
  std::vector<PopulationObserver> observers;
  /// Tested angles (degrees), and the population threshold there.
  std::vector<double> theta_deg, threshold;
  /// Tested stimulus levels: lowest and highest.
  double x_min = 0.0, x_max = 0.0;
  std::vector<std::string> warnings;
  PopulationOptions options;  // as used

  /// A few lines for a terminal.
  std::string BriefReport() const;
};

/// Fits the population model to the observers' curves. Refuses (invalid
/// input, one line) data it cannot fit: fewer than two observers, fewer
/// than two distinct angles, an angle outside (0, 90), a curve without an
/// angle, no positive stimulus level, or responses that are all the same.
/// Requires options.IsValid(). Degenerate but fittable data give warnings;
/// no value is ever NaN.
Result<PopulationFit> FitPopulation(const PopulationOptions& options,
                                    const std::vector<ObserverCurves>& data);

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_POPULATION_H_
