// Maximum-likelihood fits of the psychometric function of SPEC §5 to
// binomial counts, one curve per illumination angle, under three models
// across angle:
//
//   independent  every curve its own threshold, spread, guess and lapse
//   shared       per-angle thresholds; spread, guess and lapse shared
//   tanpower     threshold(theta) = kappa * tan(theta)^(-k); spread, guess
//                and lapse shared (theta in (0, 90) degrees)
//
// Curves are parameterised by their threshold (the x where F = 0.5; its log
// for weibull) and the log of beta (log-spread), so the threshold's
// standard error comes straight from the observed information. Standard
// errors are the square roots of the diagonal of the inverse observed
// Fisher information (negative Hessian of the log-likelihood at the
// maximum); derived quantities (slope, alpha, beta, kappa) by the delta
// method. Intervals come from a parametric bootstrap (percentile method)
// when asked for. Degenerate data give warnings and null (nullopt) values,
// never NaN and never an exception.
#ifndef RELIEF_ANALYSIS_PSYCHOMETRIC_FIT_H_
#define RELIEF_ANALYSIS_PSYCHOMETRIC_FIT_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relief/analysis/estimate.h"
#include "relief/analysis/psychometric_function.h"

namespace relief::analysis {

/// n trials at stimulus level x, k of them "yes" (chose the test).
struct BinomialPoint {
  double x = 0.0;
  int n = 0;
  int k = 0;
};

/// The data of one psychometric curve.
struct CurveData {
  /// Illumination angle in degrees; nullopt when the data have none.
  std::optional<double> theta_deg;
  std::vector<BinomialPoint> points;
};

/// A guess or lapse rate: fixed at `value`, or free in [lower, upper].
struct RateOption {
  bool free = false;
  double value = 0.0;
  double lower = 0.0;
  double upper = 0.06;
};

enum class ThetaModel { kIndependent, kShared, kTanPower };

/// "independent", "shared", "tanpower".
std::string_view ThetaModelName(ThetaModel model);
std::optional<ThetaModel> ParseThetaModel(std::string_view name);

struct PsychometricFitOptions {
  Family family = Family::kNormal;
  /// Guess rate gamma; default fixed at 0. Free bounds default [0, 0.5].
  RateOption guess{false, 0.0, 0.0, 0.5};
  /// Lapse rate lambda; default fixed at 0. Free bounds default [0, 0.06].
  RateOption lapse{false, 0.0, 0.0, 0.06};
  /// Beta-binomial counts with intra-class correlation rho in [0, rho_max]
  /// (rho = 1 / (a + b + 1) of the beta mixing distribution) in place of
  /// binomial ones.
  bool beta_binomial = false;
  double rho_max = 0.5;
  /// Models to fit; shared and tanpower need at least two angles, and
  /// tanpower angles in (0, 90) degrees and positive stimulus levels.
  std::vector<ThetaModel> models = {ThetaModel::kIndependent,
                                    ThetaModel::kShared, ThetaModel::kTanPower};
  /// Parametric bootstrap replicates (0: none); replicate b is drawn from a
  /// generator seeded by (seed, stream, b), so results do not depend on the
  /// thread count.
  int bootstrap = 0;
  std::uint64_t seed = 1;
  std::uint64_t stream = 0;  // distinguishes data sets within one run
  int threads = 0;           // 0: all cores
  double ci_level = 0.95;    // bootstrap percentile interval level, (0, 1)
  /// Extra criteria c in (0, 1): the x where F = c is reported as well.
  std::vector<double> criteria;
  int max_iterations = 200;
  /// Points on the plotted curve and its band (>= 2).
  int band_points = 101;

  bool IsValid(std::string* why) const;
};

struct CurveFit {
  std::optional<double> theta_deg;
  Estimate threshold;  // x where F = 0.5
  Estimate slope;      // dF/dx at the threshold
  Estimate alpha;      // the family's own parameters
  Estimate beta;
  Estimate guess;
  Estimate lapse;
  Estimate rho;  // beta-binomial only
  /// (criterion, x where F = criterion) for each requested criterion.
  std::vector<std::pair<double, Estimate>> thresholds_at;
  double loglik = 0.0;    // this curve's share, including log C(n, k)
  double deviance = 0.0;  // against the binomial saturated model
  int n_trials = 0;
  int n_levels = 0;  // distinct x with trials
  /// The fitted Psi on a grid and its pointwise band (bootstrap percentile
  /// when bootstrapped, else delta-method Wald) at ci_level.
  std::vector<double> band_x, band_psi, band_lo, band_hi;
  std::vector<std::string> warnings;
};

struct ModelFit {
  ThetaModel model = ThetaModel::kIndependent;
  bool fitted = false;  // false: not applicable to these data (see warnings)
  bool converged = false;
  std::vector<CurveFit> curves;
  Estimate kappa;  // tanpower only: threshold at 45 degrees
  Estimate k;      // tanpower only: the exponent (1 = micro-facet)
  double loglik = 0.0;
  double deviance = 0.0;
  int deviance_df = 0;  // observations with trials - free parameters
  std::optional<double> deviance_p_chi2;
  std::optional<double> deviance_p_mc;  // bootstrap (Monte-Carlo) p-value
  int num_free_parameters = 0;
  int num_observations = 0;
  double aic = 0.0;
  int bootstrap_ok = 0;  // replicates whose refit converged
  std::vector<std::string> warnings;
};

/// Likelihood-ratio test of `reduced` nested in `full`.
struct ModelComparison {
  ThetaModel reduced = ThetaModel::kShared;
  ThetaModel full = ThetaModel::kIndependent;
  double statistic = 0.0;  // 2 (loglik_full - loglik_reduced), >= 0
  int df = 0;
  std::optional<double> p_value;
};

struct PsychometricSummary {
  std::vector<ModelFit> models;  // in the order of options.models
  std::vector<ModelComparison> comparisons;
  std::vector<std::string> warnings;  // about the data as a whole

  /// The fit of `model`, or null if it was not asked for.
  const ModelFit* Find(ThetaModel model) const;
  /// A few lines for a terminal.
  std::string BriefReport() const;
};

/// Fits the asked-for models to the curves (one per angle; curves without
/// an angle are fitted with the independent model only). Requires
/// options.IsValid(); points with n = 0 are ignored; k must be in [0, n].
PsychometricSummary FitPsychometric(const PsychometricFitOptions& options,
                                    const std::vector<CurveData>& curves);

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_PSYCHOMETRIC_FIT_H_
