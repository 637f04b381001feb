// The marginal likelihood of the population (hierarchical) tan-power model
// of docs/ANALYSIS.md "Population model", by adaptive Gauss-Hermite
// quadrature over each observer's two random effects.
//
// Observer i's thresholds follow threshold_i(theta) = kappa_i *
// tan(theta)^(-k_i) with
//
//   (log kappa_i, k_i) = mu + L z_i,   z_i ~ N(0, I_2),
//   L = [[s1, 0], [s2 sin(w), s2 cos(w)]],
//
// so sd(log kappa_i) = |s1|, sd(k_i) = |s2| and their correlation is
// sign(s1 s2) sin(w). The random effects are integrated in the standardised
// z, which keeps an SD of 0 an ordinary interior point (the likelihood is
// even in s1 and s2). Observer i's marginal likelihood
//
//   m_i = int L_i(mu + L z) phi(z) dz
//
// is approximated by a product Gauss-Hermite rule of Q x Q nodes placed at
// a centre c_i and scaled by B_i (AdaptRule: the mode and the inverse square
// root of the negative Hessian there, then the conditional mean and the
// square root of the conditional covariance): nodes z = c_i + sqrt(2) B_i t,
// weights w_t exp(|t|^2) 2 |det B_i| phi(z). One node at the mode is the
// Laplace approximation. With the rule held fixed the approximation is a
// smooth function of the parameters with an exact analytic gradient
// (MarginalLogLik); the fits re-place the rule at every evaluation
// (population.cc).
#ifndef RELIEF_ANALYSIS_INTERNAL_POPULATION_LIKELIHOOD_H_
#define RELIEF_ANALYSIS_INTERNAL_POPULATION_LIKELIHOOD_H_

#include <vector>

#include "relief/analysis/psychometric_function.h"

namespace relief::analysis::internal {

/// Positions in the natural parameter vector. Per-observer log-spreads
/// follow kFirstLogBeta (one shared value when the spread is shared).
enum PopulationIndex {
  kMuLogKappa = 0,  // population mean of log kappa (kappa: threshold at 45°)
  kMuK = 1,         // population mean of the exponent k
  kSdLogKappa = 2,  // s1 (signed; the SD is |s1|)
  kSdK = 3,         // s2 (signed; the SD is |s2|)
  kCorrAngle = 4,   // w: correlation sin(w) (sign-adjusted)
  kGuess = 5,       // guess rate, shared
  kLapse = 6,       // lapse rate, shared
  kFirstLogBeta = 7,
};

/// n trials at level x under an angle with log(tan(theta)) = log_tan, k of
/// them "yes".
struct PopulationCell {
  double x = 0.0;
  int n = 0;
  int k = 0;
  double log_tan = 0.0;
  double log_choose = 0.0;  // log C(n, k)
  double log_x = 0.0;       // log x (x > 0)
};

/// A cell with its log C(n, k) and log x filled in.
PopulationCell MakeCell(double x, int n, int k, double log_tan);

/// The Weibull F at the cell's x for log threshold eta and shape beta, with
/// dF/deta and dF/dlog(beta): EvaluateAtThreshold(kWeibull, ...) in the
/// log-threshold parameterisation, without pow.
void WeibullAtLogThreshold(const PopulationCell& cell, double eta, double beta,
                           double* f, double* df_deta, double* df_dlogbeta);

struct PopulationModel {
  Family family = Family::kWeibull;
  bool shared_beta = false;
  /// Cells of each observer (cells with n = 0 are left out).
  std::vector<std::vector<PopulationCell>> observers;

  int NumObservers() const { return static_cast<int>(observers.size()); }
  int NumParameters() const {
    return kFirstLogBeta + (shared_beta ? 1 : NumObservers());
  }
  int BetaIndex(int observer) const {
    return kFirstLogBeta + (shared_beta ? 0 : observer);
  }
};

/// Gauss-Hermite nodes and weights for the weight exp(-t^2), by the
/// Golub-Welsch eigenvalue method; q >= 1.
void GaussHermite(int q, std::vector<double>* nodes,
                  std::vector<double>* weights);

/// The product rule on Q x Q nodes: t (two coordinates a node) and
/// log(w_1 w_2) + |t|^2.
struct ProductRule {
  int q = 0;
  std::vector<double> t1, t2, log_w;
  explicit ProductRule(int points);
};

/// Where observer i's rule sits: its centre and scale.
struct ObserverRule {
  double centre[2] = {0.0, 0.0};
  double scale[2][2] = {{1.0, 0.0}, {0.0, 1.0}};  // B: B B^T = H^-1
  int q = 0;  // nodes per effect this observer needs; 0: the fit's default
};

/// The product rule of q x q nodes, q in [1, 25], built once and shared
/// (thread-safe).
const ProductRule& RuleOf(int q);

/// The random effects (log kappa_i - mu1, k_i - mu2) at standardised z.
void RandomEffects(const double* params, const double z[2], double u[2]);

/// log L_i at z (binomial, including log C(n, k)), with optional gradients
/// with respect to the natural parameters (added to grad_params, which has
/// NumParameters() entries) and to z.
double ConditionalLogLik(const PopulationModel& model, int observer,
                         const double* params, const double z[2],
                         double* grad_params, double grad_z[2]);

/// The rule for observer i at params: the mode of log L_i(z) + log phi(z)
/// by Fisher scoring (from `start`'s centre), and the inverse square root of
/// the negative Hessian there (central differences of the analytic gradient;
/// the expected information if that is not positive definite), as Liu and
/// Pierce place it. With `refine` (Q >= 3 nodes), the rule is then moved to
/// the conditional mean and scaled by the square root of the conditional
/// covariance that `refine` computes, twice (Naylor and Smith's adaptive
/// rule): the posteriors of the tan-power model are skewed, and this rule
/// converges an order of magnitude faster in Q than the mode's.
ObserverRule AdaptRule(const PopulationModel& model, int observer,
                       const double* params, const ObserverRule& start,
                       const ProductRule* refine = nullptr);

/// log m_i by the rule; gradient with respect to the natural parameters
/// added to grad (NumParameters() entries) when not null.
double MarginalLogLik(const PopulationModel& model, int observer,
                      const double* params, const ObserverRule& rule,
                      const ProductRule& nodes, double* grad);

/// The conditional (posterior) mean and covariance of z_i given observer
/// i's data, from the same nodes.
void ConditionalMoments(const PopulationModel& model, int observer,
                        const double* params, const ObserverRule& rule,
                        const ProductRule& nodes, double mean[2],
                        double cov[2][2]);

}  // namespace relief::analysis::internal

#endif  // RELIEF_ANALYSIS_INTERNAL_POPULATION_LIKELIHOOD_H_
