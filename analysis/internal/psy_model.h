// The psychometric models of psychometric_fit.cc as MLE problems: the
// probability model of one or more curves, its parameter box, its priors,
// its starting points, the reported quantities and the linear functions of
// the parameters that the profile and posterior intervals follow.
//
// Parameter layout: [location..., log beta, guess, lapse, (rho)] where the
// locations are the curves' thresholds (their logs for weibull), or
// [log kappa, k] for tanpower.
#ifndef RELIEF_ANALYSIS_INTERNAL_PSY_MODEL_H_
#define RELIEF_ANALYSIS_INTERNAL_PSY_MODEL_H_

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "intervals.h"
#include "mle.h"
#include "relief/analysis/psychometric_fit.h"

namespace relief::analysis::internal {

class PsyModel : public ProbabilityModel {
 public:
  PsyModel(Family family, ThetaModel layout, int num_curves,
           std::vector<double> log_tan, bool has_rho);

  void AddObservation(double x, int curve) {
    x_.push_back(x);
    curve_.push_back(curve);
  }

  int num_parameters() const override { return num_loc_ + 3 + has_rho_; }
  int num_loc() const { return num_loc_; }
  int num_curves() const { return num_curves_; }
  int spread() const { return num_loc_; }
  int guess() const { return num_loc_ + 1; }
  int lapse() const { return num_loc_ + 2; }
  int rho() const { return has_rho_ ? num_loc_ + 3 : -1; }
  int curve_of(int i) const { return curve_[i]; }
  double x_of(int i) const { return x_[i]; }
  double log_tan(int c) const { return log_tan_[c]; }
  Family family() const { return family_; }
  ThetaModel layout() const { return layout_; }

  /// Threshold of curve c; dt (num_loc values) gets its gradient.
  double Threshold(const double* p, int c, double* dt) const;
  /// Psi of curve c at x; grad (num_parameters values) gets dPsi/dp.
  double PsiAt(const double* p, int c, double x, double* grad) const;
  double Psi(const double* p, int i, double* grad) const override {
    return PsiAt(p, curve_[i], x_[i], grad);
  }

 private:
  Family family_;
  ThetaModel layout_;
  int num_curves_;
  int num_loc_;
  std::vector<double> log_tan_;
  bool has_rho_;
  std::vector<double> x_;
  std::vector<int> curve_;
};

/// The maximum-likelihood box (docs/ANALYSIS.md "Fitting") over all curves
/// of a data set.
struct Bounds {
  double loc_lo, loc_hi;        // threshold, or log threshold for weibull
  double spread_lo, spread_hi;  // log beta
  double logk_lo, logk_hi;      // log kappa
  bool positive_x = false;
  double xmin = 0, xmax = 1;  // levels with trials
  double pmin = 1, pmax = 1;  // positive levels with trials
};

Bounds MakeBounds(const PsychometricFitOptions& o,
                  const std::vector<CurveData>& curves);

/// One MLE problem of a model: all curves for shared and tanpower, one
/// curve for each part of the independent model.
struct Part {
  std::unique_ptr<PsyModel> model;
  MleProblem problem;
  std::vector<int> curves;  // indices into the input curves
  MleResult result;
  std::vector<char> use;    // parameters in the covariance
  std::vector<double> cov;  // P x P, valid if cov_ok
  bool cov_ok = false;
  /// Log Jacobian (per parameter, linear) of the working parameters
  /// against those the prior is stated in (the width): for posterior
  /// intervals.
  std::vector<double> log_jacobian;
  /// What the prior of this part is, in words (empty without a prior).
  std::vector<std::string> prior_notes;
};

/// Builds a part over the curves `which` (indices into `curves`), with the
/// options' prior when enabled: its terms, and the parameter box narrowed
/// to the prior's support.
std::unique_ptr<Part> MakePart(const PsychometricFitOptions& o,
                               ThetaModel layout,
                               const std::vector<CurveData>& curves,
                               const std::vector<int>& which, const Bounds& b);

/// The rates at their starting values, the rest 0.
std::vector<double> DefaultStart(const PsychometricFitOptions& o,
                                 const PsyModel& m);

/// Starts of a one-curve part: the best `count` local maxima of the
/// objective on a grid over (location, log beta, free guess, free lapse),
/// best first.
std::vector<std::vector<double>> GridStarts(const PsychometricFitOptions& o,
                                            const PsyModel& m,
                                            const MleProblem& problem,
                                            const Bounds& b, int count);

/// Starts of a tanpower part: the best `count` local maxima on a grid over
/// (log kappa, k, log beta, free lapse), best first.
std::vector<std::vector<double>> TanPowerGridStarts(
    const PsychometricFitOptions& o, const Part& part, int count);

/// Computes the covariance (use, cov, cov_ok) of a solved part.
void ComputeCovariance(Part* part);

/// Per-curve quantities: threshold, slope, alpha, beta, guess, lapse, rho,
/// then one threshold per criterion; after the curves, kappa and k for
/// tanpower.
constexpr int kQThreshold = 0, kQSlope = 1, kQAlpha = 2, kQBeta = 3,
              kQGuess = 4, kQLapse = 5, kQRho = 6, kQCriteria = 7;
int QuantitiesPerCurve(const PsychometricFitOptions& o);
std::vector<double> Quantities(const PsychometricFitOptions& o,
                               const PsyModel& m, const std::vector<double>& p);
/// Delta-method standard errors of the quantities (null where the
/// covariance is not valid).
std::vector<std::optional<double>> QuantitySe(const PsychometricFitOptions& o,
                                              const Part& part);

/// A quantity with a profile/posterior interval: the linear function u of
/// the parameters and whether the quantity is exp(u).
struct QuantityFunctional {
  Functional f;
  bool exp = false;
  double u_lo = 0.0, u_hi = 0.0;  // range of u over the part's box
};
/// threshold (kQThreshold) and slope (kQSlope) of local curve c; kappa
/// (index -1) and k (index -2) for tanpower.
QuantityFunctional MakeFunctional(const Part& part, int c, int quantity);

/// The data warnings of a curve (no trials, single level, constant
/// responses, separation); n_trials and n_levels set.
std::vector<std::string> DataWarnings(const CurveData& c, int64_t* n_trials,
                                      int* n_levels);

/// The width of F from 0.05 to 0.95 per unit beta (normal, logistic,
/// gumbel), or times beta in log x (weibull).
double WidthConstant(Family family);

}  // namespace relief::analysis::internal

#endif  // RELIEF_ANALYSIS_INTERNAL_PSY_MODEL_H_
