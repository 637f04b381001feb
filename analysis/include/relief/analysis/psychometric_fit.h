// Psychometric fits of the psychometric function (docs/ANALYSIS.md) to binomial
// counts, one curve per illumination angle, under three models across
// angle:
//
//   independent  every curve its own threshold, spread, guess and lapse
//   shared       per-angle thresholds; spread, guess and lapse shared
//   tanpower     threshold(theta) = kappa * tan(theta)^(-k); spread, guess
//                and lapse shared (theta in (0, 90) degrees)
//
// Maximum likelihood, or maximum a posteriori with a prior (prior.h).
// Curves are parameterised by their threshold (the x where F = 0.5; its log
// for weibull) and the log of beta (log-spread). Every fit starts from
// several points (a grid over threshold x spread x free rates, and the
// optimum of the nested model) and keeps the best; its convergence is
// Ceres' verdict checked by the gradient and Hessian at the end.
//
// Uncertainty (docs/ANALYSIS.md "Uncertainty"): standard errors from the
// observed Fisher information (negative Hessian of the log-likelihood, or
// log posterior, at the estimate; delta method for derived quantities);
// Wald intervals from them, never where the information is near singular;
// profile-likelihood intervals for threshold, slope, kappa and k (the
// reported interval of maximum-likelihood fits); posterior intervals for
// the same with a prior (the reported interval then); bootstrap intervals
// (parametric or nonparametric; percentile and BCa) when asked for.
// Degenerate data give warnings and null (nullopt) values, never NaN and
// never an exception.
#ifndef RELIEF_ANALYSIS_PSYCHOMETRIC_FIT_H_
#define RELIEF_ANALYSIS_PSYCHOMETRIC_FIT_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relief/analysis/estimate.h"
#include "relief/analysis/prior.h"
#include "relief/analysis/psychometric_function.h"
#include "relief/base/status.h"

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

/// Parametric: counts drawn from the fitted curves. Nonparametric: each
/// stimulus condition's trials resampled with replacement (counts drawn
/// from the observed proportions).
enum class BootstrapKind { kParametric, kNonparametric };

/// "parametric", "nonparametric".
std::string_view BootstrapKindName(BootstrapKind kind);
std::optional<BootstrapKind> ParseBootstrapKind(std::string_view name);

/// Models across angle (shared, tanpower) fit all angles at once; above
/// this many angles they are not fitted (with a warning), so the cost stays
/// linear in the number of angles.
inline constexpr int kMaxAnglesAcross = 100;

struct PsychometricFitOptions {
  /// weibull: a threshold and a spread that cannot be negative, the
  /// family of `relief simulate`'s observers.
  Family family = Family::kWeibull;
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
  /// No prior (maximum likelihood) unless enabled.
  PriorOptions prior;
  /// Profile-likelihood (with a prior: posterior) intervals of threshold,
  /// slope, kappa and k.
  bool profile = true;
  /// Bootstrap replicates (0: none); replicate b is drawn from a generator
  /// seeded by (seed, stream, b), so results do not depend on the thread
  /// count.
  int bootstrap = 0;
  BootstrapKind bootstrap_kind = BootstrapKind::kParametric;
  std::uint64_t seed = 1;
  std::uint64_t stream = 0;  // distinguishes data sets within one run
  int threads = 0;           // 0: all cores
  double ci_level = 0.95;    // level of every interval, (0, 1)
  /// Extra criteria c in (0, 1): the x where F = c is reported as well.
  std::vector<double> criteria;
  int max_iterations = 200;
  /// Points on the plotted curve and its band (>= 2).
  int band_points = 101;
  /// Checked between bootstrap replicates and profile points: once true,
  /// the work stops (Bootstrap() returns kCancelled). Not owned.
  const std::atomic<bool>* cancel = nullptr;
  /// Called after every bootstrap replicate, from any worker thread.
  std::function<void()> on_replicate;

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
  int64_t n_trials = 0;
  int n_levels = 0;                 // distinct x with trials
  double x_min = 0.0, x_max = 0.0;  // lowest and highest level with trials
  /// Short machine-readable flags (fits.tsv `flags`): not_converged,
  /// at_bound:<parameter>, threshold_above_levels, threshold_below_levels,
  /// threshold_below_lowest_nonzero, few_trials_on_slope,
  /// <quantity>_lower_bound_only, <quantity>_upper_bound_only,
  /// <quantity>_unbounded, information_singular.
  std::vector<std::string> flags;
  /// The fitted Psi on a grid and its pointwise band (bootstrap percentile
  /// when bootstrapped, else delta-method Wald; none where the information
  /// is near singular) at ci_level.
  std::vector<double> band_x, band_psi, band_lo, band_hi;
  IntervalKind band = IntervalKind::kNone;
  std::vector<std::string> warnings;
};

struct ModelFit {
  ThetaModel model = ThetaModel::kIndependent;
  bool fitted = false;  // false: not applicable to these data (see warnings)
  /// Every part converged: Ceres' verdict and the gradient/Hessian check.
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
  /// 2 p - 2 log L at the maximum-likelihood fit (with a prior too: the
  /// comparisons between models are made between maximum-likelihood fits).
  double aic = 0.0;
  /// The maximum log-likelihood of the model (equal to loglik without a
  /// prior; from a separate maximum-likelihood fit with one).
  double ml_loglik = 0.0;
  int bootstrap_ok = 0;  // replicates whose refit converged
  /// The bootstrap was stopped (options.cancel) before it finished; its
  /// intervals are then not reported.
  bool bootstrap_cancelled = false;
  std::vector<std::string> flags;  // as CurveFit::flags, for the model
  /// The prior of the fit, one line per parameter (empty without one).
  std::vector<std::string> prior;
  std::vector<std::string> warnings;
};

/// Likelihood-ratio test of `reduced` nested in `full`, between their
/// maximum-likelihood fits (also when the reported fits are maximum a
/// posteriori).
struct ModelComparison {
  ThetaModel reduced = ThetaModel::kShared;
  ThetaModel full = ThetaModel::kIndependent;
  double statistic = 0.0;  // 2 (loglik_full - loglik_reduced), >= 0
  int df = 0;
  std::optional<double> p_value;
};

struct PsychometricSummary {
  /// "maximum likelihood" or "maximum a posteriori".
  std::string estimator;
  std::vector<ModelFit> models;  // in the order of options.models
  std::vector<ModelComparison> comparisons;
  std::vector<std::string> warnings;  // about the data as a whole

  /// The fit of `model`, or null if it was not asked for.
  const ModelFit* Find(ThetaModel model) const;
  /// A few lines for a terminal.
  std::string BriefReport() const;
};

/// Fits the asked-for models to the curves (one per angle; curves without
/// an angle are fitted with the independent model only) in two steps: the
/// point estimates and their profile (or posterior) intervals, then the
/// bootstrap, so that a cancelled bootstrap keeps the estimates. Requires
/// options.IsValid(); points with n = 0 are ignored; k must be in [0, n].
class PsychometricFitter {
 public:
  PsychometricFitter(const PsychometricFitOptions& options,
                     std::vector<CurveData> curves);
  ~PsychometricFitter();
  PsychometricFitter(const PsychometricFitter&) = delete;
  PsychometricFitter& operator=(const PsychometricFitter&) = delete;

  /// The point estimates, standard errors and Wald, profile or posterior
  /// intervals. kCancelled when options.cancel was set during the profiles
  /// (the estimates stand; the intervals not computed are missing).
  Status Fit();
  /// The bootstrap (options.bootstrap replicates; nothing when 0) and its
  /// intervals. Requires Fit(). kCancelled when options.cancel was set
  /// before it finished: the summary keeps the point estimates and says so.
  Status Bootstrap();
  const PsychometricSummary& summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Fit() then Bootstrap() (cancellation leaves what was computed).
PsychometricSummary FitPsychometric(const PsychometricFitOptions& options,
                                    const std::vector<CurveData>& curves);

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_PSYCHOMETRIC_FIT_H_
