// Maximum likelihood (and maximum a posteriori) for binomial and
// beta-binomial counts whose success probabilities are a differentiable
// function of a parameter vector. The one place in analysis/ that talks to
// Ceres (mle.cc); callers see plain vectors.
//
// Ceres minimises a sum of squares. The residual of observation i is its
// signed deviance residual r_i = sign(psi*_i - psi_i) sqrt(2 (c_i - l_i)),
// where l_i is the observation's log-likelihood and c_i its maximum over
// psi (the saturated value; psi*_i its argmax). sum r_i^2 is then the
// deviance, minimising it maximises the likelihood, and near the optimum
// Gauss-Newton on these residuals is Fisher scoring. A prior term with log
// density g (relative to its maximum, so g <= 0) adds the residual
// sign * sqrt(-2 g), so the cost is the deviance minus twice the log prior.
// Parameters are scalar parameter blocks with Ceres bounds; fixed ones are
// constant blocks. The beta-binomial intra-class correlation rho is
// profiled: a golden-section search over rho around the inner Ceres fit.
//
// Convergence is Ceres' own verdict (its termination type), checked at the
// end by the gradient and Hessian of the objective (CheckOptimum): the
// expected gain of a Newton step on the free parameters away from their
// bounds must be below 1e-7, every parameter at a bound must have its
// gradient pointing out of the box, and the Hessian must not have a
// direction of ascent (a saddle).
//
// Standard errors do not come from Ceres' covariance of the least-squares
// problem: Covariance() inverts the observed Fisher information, the
// negative Hessian of the log-likelihood (log posterior, with a prior),
// taken by central differences of the analytic gradient.
#ifndef RELIEF_ANALYSIS_INTERNAL_MLE_H_
#define RELIEF_ANALYSIS_INTERNAL_MLE_H_

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace relief::analysis::internal {

/// Success probabilities psi_i(p) of observations i = 0..n-1.
class ProbabilityModel {
 public:
  virtual ~ProbabilityModel() = default;
  virtual int num_parameters() const = 0;
  /// psi of observation i at parameters p (num_parameters() values); when
  /// grad is not null it receives dpsi/dp (num_parameters() values). A
  /// non-finite value marks p as outside the model's domain.
  virtual double Psi(const double* p, int i, double* grad) const = 0;
};

/// A prior density on u = offset + sum_j coef_j p_j (a linear function of
/// the parameters), or on v = exp(u) when `on_exp`:
///   kBeta    Beta(a, b) with a, b >= 1 on v in (0, 1)
///   kWindow  1 on [lo, hi], a raised-cosine fall-off to 0 over `fall_lo`
///            below lo and `fall_hi` above hi, 0 beyond (the shape of
///            psignifit 4's default threshold and width priors)
///   kNormal  Normal(mean, sd)
/// Only the log density relative to its maximum matters (<= 0).
struct PriorTerm {
  enum class Kind { kBeta, kWindow, kNormal };
  Kind kind = Kind::kNormal;
  std::vector<std::pair<int, double>> coef;
  double offset = 0.0;
  bool on_exp = false;
  double a = 1.0, b = 1.0;                                  // kBeta
  double lo = 0.0, hi = 0.0, fall_lo = 0.0, fall_hi = 0.0;  // kWindow
  double mean = 0.0, sd = 1.0;                              // kNormal
};

/// The log density of `term` at u relative to its maximum (<= 0, -inf
/// outside the support); d1 and d2 (when not null) get its first and second
/// derivatives in u.
double PriorLogDensity(const PriorTerm& term, double u, double* d1 = nullptr,
                       double* d2 = nullptr);

/// The likelihood: counts, the model, bounds, fixed parameters, priors.
struct MleProblem {
  const ProbabilityModel* model = nullptr;
  std::vector<int64_t> n;  // trials per observation, >= 0
  std::vector<int64_t> k;  // successes, 0 <= k <= n
  /// Index of the beta-binomial rho in the parameter vector, or -1 for
  /// plain binomial counts. The model's Psi ignores that parameter.
  int rho_index = -1;
  std::vector<double> lower;  // per parameter; -inf allowed
  std::vector<double> upper;  // per parameter; +inf allowed
  std::vector<char> fixed;    // per parameter; 1 = held at its start value
  /// Empty: maximum likelihood. Otherwise the objective is the log
  /// likelihood plus the sum of the terms' log densities (maximum a
  /// posteriori).
  std::vector<PriorTerm> priors;
};

/// Log-likelihood of one observation with success probability psi (clamped
/// to [1e-12, 1 - 1e-12]) and intra-class correlation rho in [0, 1),
/// including log C(n, k). Optional derivatives with respect to psi (first
/// and second) and rho.
double ObservationLogLik(int64_t n, int64_t k, double psi, double rho,
                         double* d_psi = nullptr, double* d2_psi = nullptr,
                         double* d_rho = nullptr, bool with_constant = true);

/// Sum of ObservationLogLik; grad (resized) gets d/dp when not null. -inf
/// where the model's Psi is not finite.
double LogLikelihood(const MleProblem& problem, const std::vector<double>& p,
                     std::vector<double>* grad = nullptr);

/// The sum of the prior terms' log densities (0 without priors); grad
/// (resized) gets d/dp when not null.
double LogPrior(const MleProblem& problem, const std::vector<double>& p,
                std::vector<double>* grad = nullptr);

/// LogLikelihood + LogPrior less the constant sum of log C(n, k): what
/// Maximize maximises (MleResult::objective).
double Objective(const MleProblem& problem, const std::vector<double>& p,
                 std::vector<double>* grad = nullptr);

/// The binomial saturated log-likelihood, sum over i of the maximum over
/// psi of the binomial log-likelihood (psi = k/n).
double SaturatedLogLikelihood(const MleProblem& problem);

/// The verdict of CheckOptimum.
struct OptimumCheck {
  bool ok = false;
  /// Expected gain of the objective from one more Newton step (or from
  /// leaving a bound the gradient points away from).
  double gain = 0.0;
  bool saddle = false;  // the Hessian has a direction of ascent
  std::string message;  // why not ok
};

/// Checks that p is a local maximum of the objective over the box.
OptimumCheck CheckOptimum(const MleProblem& problem,
                          const std::vector<double>& p);

struct MleResult {
  std::vector<double> p;
  double loglik = 0.0;     // the log-likelihood at p
  double objective = 0.0;  // loglik + log prior (= loglik without priors)
  bool converged = false;  // Ceres converged and CheckOptimum agrees
  int iterations = 0;
  std::vector<char> at_bound;  // free parameters within 1e-7 of a bound
  /// Stopped on a ridge: out of iterations while the likelihood still crept
  /// up by less than 1e-7 over 20 iterations (optimum at infinity).
  bool ridge = false;
  std::string message;  // why it did not converge (empty when it did)
};

struct MaximizeOptions {
  int max_iterations = 200;
  /// Run CheckOptimum at the end (profiles skip it on their inner fits).
  bool check = true;
  /// Newton steps after Ceres (profiles skip them on their inner fits).
  bool polish = true;
  /// false: Newton steps only, from a start near the optimum (a profile's
  /// neighbouring point); `converged` then says that the last Newton step
  /// on a positive definite information would gain below 1e-8.
  bool use_ceres = true;
};

/// Maximises the objective from `start` (within bounds; values outside are
/// clamped). Never throws on bad data; a problem with no free parameters
/// returns the start.
MleResult Maximize(const MleProblem& problem, std::vector<double> start,
                   const MaximizeOptions& options = {});

/// Negative Hessian of the objective over the parameter indices `idx`
/// (row-major, idx.size() squared), by central differences of the analytic
/// gradient.
std::vector<double> Information(const MleProblem& problem,
                                const std::vector<double>& p,
                                const std::vector<int>& idx);

/// Covariance of the parameters flagged in `use` (others get 0 rows and
/// columns): the inverse of the observed information of the objective over
/// them. Returns false (cov untouched) when the information is not positive
/// definite, not finite, or near singular: the smallest eigenvalue of its
/// correlation form below 1e-9 (some combination of the parameters is not
/// determined by the data), or, for the parameters flagged in `located`, a
/// standard error above a quarter of the parameter's box (the data do not
/// locate it). cov is row-major P x P.
bool Covariance(const MleProblem& problem, const std::vector<double>& p,
                const std::vector<char>& use, std::vector<double>* cov,
                const std::vector<char>* located = nullptr);

/// log det of the information over `idx` when it is positive definite.
bool LogDetInformation(const MleProblem& problem, const std::vector<double>& p,
                       const std::vector<int>& idx, double* log_det);

/// The problem with the linear function a.p held at a value: parameter
/// `pivot` (a[pivot] != 0, free) is eliminated and solved for, the others
/// keep their indices shifted past it. For profile likelihoods.
class LinearConstraint {
 public:
  LinearConstraint(const MleProblem& full, std::vector<double> a, int pivot);
  ~LinearConstraint();
  LinearConstraint(const LinearConstraint&) = delete;
  LinearConstraint& operator=(const LinearConstraint&) = delete;

  /// Holds a.p at `value`.
  void set_value(double value);
  double value() const { return value_; }
  /// The reduced problem (valid while this object lives).
  const MleProblem& problem() const { return reduced_; }
  std::vector<double> Reduce(const std::vector<double>& full) const;
  std::vector<double> Expand(const std::vector<double>& reduced) const;

 private:
  class Model;
  const MleProblem& full_;
  std::vector<double> a_;
  int pivot_;
  double value_ = 0.0;
  std::unique_ptr<Model> model_;
  MleProblem reduced_;
  void UpdatePriors();
  // The full parameters of `reduced`; false when the pivot leaves its
  // bounds.
  bool ExpandInto(const double* reduced, double* full) const;
};

}  // namespace relief::analysis::internal

#endif  // RELIEF_ANALYSIS_INTERNAL_MLE_H_
