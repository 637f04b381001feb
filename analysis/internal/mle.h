// Maximum likelihood for binomial and beta-binomial counts whose success
// probabilities are a differentiable function of a parameter vector. The
// one place in analysis/ that talks to Ceres (mle.cc); callers see plain
// vectors.
//
// Ceres minimises a sum of squares. The residual of observation i is its
// signed deviance residual r_i = sign(psi*_i - psi_i) sqrt(2 (c_i - l_i)),
// where l_i is the observation's log-likelihood and c_i its maximum over
// psi (the saturated value; psi*_i its argmax). sum r_i^2 is then the
// deviance, minimising it maximises the likelihood, and near the optimum
// Gauss-Newton on these residuals is Fisher scoring. Parameters are scalar
// parameter blocks with Ceres bounds; fixed ones are constant blocks. The
// beta-binomial intra-class correlation rho is profiled: a golden-section
// search over rho around the inner Ceres fit.
//
// Standard errors do not come from Ceres' covariance of the least-squares
// problem: Covariance() inverts the observed Fisher information, the
// negative Hessian of the log-likelihood, taken by central differences of
// the analytic gradient.
#ifndef RELIEF_ANALYSIS_INTERNAL_MLE_H_
#define RELIEF_ANALYSIS_INTERNAL_MLE_H_

#include <string>
#include <vector>

namespace relief::analysis::internal {

/// Success probabilities psi_i(p) of observations i = 0..n-1.
class ProbabilityModel {
 public:
  virtual ~ProbabilityModel() = default;
  virtual int num_parameters() const = 0;
  /// psi of observation i at parameters p (num_parameters() values); when
  /// grad is not null it receives dpsi/dp (num_parameters() values).
  virtual double Psi(const double* p, int i, double* grad) const = 0;
};

/// The likelihood: counts, the model, bounds and fixed parameters.
struct MleProblem {
  const ProbabilityModel* model = nullptr;
  std::vector<int> n;  // trials per observation, >= 0
  std::vector<int> k;  // successes, 0 <= k <= n
  /// Index of the beta-binomial rho in the parameter vector, or -1 for
  /// plain binomial counts. The model's Psi ignores that parameter.
  int rho_index = -1;
  std::vector<double> lower;  // per parameter; -inf allowed
  std::vector<double> upper;  // per parameter; +inf allowed
  std::vector<char> fixed;    // per parameter; 1 = held at its start value
};

/// Log-likelihood of one observation with success probability psi (clamped
/// to [1e-12, 1 - 1e-12]) and intra-class correlation rho in [0, 1),
/// including log C(n, k). Optional derivatives with respect to psi (first
/// and second) and rho.
double ObservationLogLik(int n, int k, double psi, double rho,
                         double* d_psi = nullptr, double* d2_psi = nullptr,
                         double* d_rho = nullptr);

/// Sum of ObservationLogLik; grad (resized) gets d/dp when not null.
double LogLikelihood(const MleProblem& problem, const std::vector<double>& p,
                     std::vector<double>* grad = nullptr);

/// The binomial saturated log-likelihood, sum over i of the maximum over
/// psi of the binomial log-likelihood (psi = k/n).
double SaturatedLogLikelihood(const MleProblem& problem);

struct MleResult {
  std::vector<double> p;
  double loglik = 0.0;
  bool converged = false;
  int iterations = 0;
  std::vector<char> at_bound;  // free parameters within 1e-7 of a bound
  /// Stopped on a ridge: out of iterations while the likelihood still crept
  /// up by less than 1e-7 over 20 iterations (optimum at infinity).
  bool ridge = false;
  std::string message;  // Ceres' termination message when not converged
};

/// Maximises the likelihood from `start` (within bounds; values outside are
/// clamped). Never throws on bad data; a problem with no free parameters
/// returns the start.
MleResult Maximize(const MleProblem& problem, std::vector<double> start,
                   int max_iterations = 200);

/// Covariance of the parameters flagged in `use` (others get 0 rows and
/// columns): the inverse of the observed information over them. Returns
/// false (cov untouched) when the information is not positive definite or
/// not finite. cov is row-major P x P.
bool Covariance(const MleProblem& problem, const std::vector<double>& p,
                const std::vector<char>& use, std::vector<double>* cov);

}  // namespace relief::analysis::internal

#endif  // RELIEF_ANALYSIS_INTERNAL_MLE_H_
