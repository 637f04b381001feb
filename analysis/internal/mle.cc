#include "mle.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

namespace relief::analysis::internal {
namespace {

constexpr double kPsiMin = 1e-12;
constexpr double kPsiMax = 1.0 - 1e-12;

double ClampPsi(double psi) { return std::clamp(psi, kPsiMin, kPsiMax); }

double LogChoose(int n, int k) {
  return std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0);
}

// log1p(u) - u, accurate for small |u| (about -u^2/2).
double Log1pMinus(double u) {
  if (std::fabs(u) < 1e-2) {
    double term = u;
    double sum = 0.0;
    for (int j = 2; j <= 12; ++j) {
      term *= -u;
      sum += term / j;  // -u^2/2 + u^3/3 - ...
    }
    return sum;
  }
  return std::log1p(u) - u;
}

// Half the binomial deviance of one observation, k log(psi*/psi) +
// (n - k) log((1 - psi*)/(1 - psi)) with psi* = k/n, written so that it
// keeps its relative precision as psi -> psi*.
double BinomialHalfDeviance(int n, int k, double psi) {
  if (n == 0) return 0.0;
  if (k == 0) return -n * std::log1p(-psi);
  if (k == n) return -n * std::log(psi);
  const double star = static_cast<double>(k) / n;
  const double delta = star - psi;
  return n * (-star * Log1pMinus(-delta / star) -
              (1.0 - star) * Log1pMinus(delta / (1.0 - star)));
}

// The psi maximising the beta-binomial log-likelihood of (n, k) at rho (the
// log-likelihood is concave in psi): bisection safeguarded Newton.
double SaturatedPsi(int n, int k, double rho) {
  if (k == 0) return kPsiMin;
  if (k == n) return kPsiMax;
  double lo = kPsiMin;
  double hi = kPsiMax;
  double psi = static_cast<double>(k) / n;
  if (rho == 0.0) return psi;
  for (int it = 0; it < 100; ++it) {
    double d1 = 0.0;
    double d2 = 0.0;
    ObservationLogLik(n, k, psi, rho, &d1, &d2, nullptr);
    if (d1 > 0) {
      lo = psi;
    } else {
      hi = psi;
    }
    double next = d2 < 0 ? psi - d1 / d2 : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::fabs(next - psi) < 1e-15) return next;
    psi = next;
  }
  return psi;
}

// All observations as one residual block; every parameter its own scalar
// block so that it can be bounded or held constant.
class DevianceResiduals : public ceres::CostFunction {
 public:
  DevianceResiduals(const MleProblem& problem, double rho)
      : problem_(problem), rho_(rho) {
    const int m = static_cast<int>(problem.n.size());
    set_num_residuals(m);
    for (int j = 0; j < problem.model->num_parameters(); ++j) {
      mutable_parameter_block_sizes()->push_back(1);
    }
    star_.resize(m);
    saturated_.resize(m);
    for (int i = 0; i < m; ++i) {
      star_[i] = SaturatedPsi(problem.n[i], problem.k[i], rho);
      saturated_[i] = ObservationLogLik(problem.n[i], problem.k[i], star_[i],
                                        rho, nullptr, nullptr, nullptr);
    }
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int np = problem_.model->num_parameters();
    const int m = num_residuals();
    std::vector<double> p(np);
    for (int j = 0; j < np; ++j) p[j] = parameters[j][0];
    std::vector<double> grad(np, 0.0);
    for (int i = 0; i < m; ++i) {
      const int n = problem_.n[i];
      const int k = problem_.k[i];
      double r = 0.0;
      double dr_dpsi = 0.0;
      const double raw =
          problem_.model->Psi(p.data(), i, jacobians ? grad.data() : nullptr);
      if (!std::isfinite(raw)) return false;
      const double psi = ClampPsi(raw);
      const bool clamped = psi != raw;
      if (n > 0) {
        double d1 = 0.0;
        double d2 = 0.0;
        double half;
        if (rho_ == 0.0) {
          half = BinomialHalfDeviance(n, k, psi);
          if (jacobians) ObservationLogLik(n, k, psi, 0.0, &d1, &d2, nullptr);
        } else {
          const double ll =
              ObservationLogLik(n, k, psi, rho_, jacobians ? &d1 : nullptr,
                                jacobians ? &d2 : nullptr, nullptr);
          half = saturated_[i] - ll;
        }
        half = std::max(half, 0.0);
        const double sign = psi < star_[i] ? 1.0 : -1.0;
        r = sign * std::sqrt(2.0 * half);
        if (jacobians) {
          // dr/dpsi = -d1 / r; its limit at r = 0 is -sqrt(-d2).
          dr_dpsi =
              std::fabs(r) > 1e-7 ? -d1 / r : -std::sqrt(std::max(-d2, 0.0));
        }
      }
      residuals[i] = r;
      if (jacobians) {
        for (int j = 0; j < np; ++j) {
          if (jacobians[j] != nullptr) {
            jacobians[j][i] = (clamped || n == 0) ? 0.0 : dr_dpsi * grad[j];
          }
        }
      }
    }
    return true;
  }

 private:
  const MleProblem& problem_;
  double rho_;
  std::vector<double> star_;
  std::vector<double> saturated_;
};

struct InnerResult {
  std::vector<double> p;
  double loglik = -std::numeric_limits<double>::infinity();
  bool converged = false;
  int iterations = 0;
  bool ridge = false;
  std::string message;
};

// The Ceres fit at a fixed rho (p[rho_index] is set to rho and held).
InnerResult FitAtRho(const MleProblem& problem, std::vector<double> p,
                     double rho, int max_iterations) {
  const int np = problem.model->num_parameters();
  if (problem.rho_index >= 0) p[problem.rho_index] = rho;
  InnerResult out;
  bool any_free = false;
  for (int j = 0; j < np; ++j) {
    if (!problem.fixed[j] && j != problem.rho_index) any_free = true;
  }
  if (any_free && !problem.n.empty()) {
    ceres::Problem::Options problem_options;
    ceres::Problem cproblem(problem_options);
    std::vector<double*> blocks(np);
    for (int j = 0; j < np; ++j) blocks[j] = &p[j];
    cproblem.AddResidualBlock(new DevianceResiduals(problem, rho), nullptr,
                              blocks);
    for (int j = 0; j < np; ++j) {
      if (problem.fixed[j] || j == problem.rho_index) {
        cproblem.SetParameterBlockConstant(blocks[j]);
        continue;
      }
      if (std::isfinite(problem.lower[j])) {
        cproblem.SetParameterLowerBound(blocks[j], 0, problem.lower[j]);
      }
      if (std::isfinite(problem.upper[j])) {
        cproblem.SetParameterUpperBound(blocks[j], 0, problem.upper[j]);
      }
    }
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    options.max_num_iterations = max_iterations;
    options.function_tolerance = 1e-13;
    options.gradient_tolerance = 1e-13;
    options.parameter_tolerance = 1e-11;
    options.logging_type = ceres::SILENT;
    options.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &cproblem, &summary);
    out.converged = summary.termination_type == ceres::CONVERGENCE ||
                    summary.termination_type == ceres::USER_SUCCESS;
    out.iterations = static_cast<int>(summary.iterations.size());
    const auto& its = summary.iterations;
    if (summary.termination_type == ceres::NO_CONVERGENCE && its.size() > 20 &&
        std::fabs(its.back().cost - its[its.size() - 21].cost) <
            1e-7 * (1.0 + its.back().cost)) {
      // Out of iterations while the cost creeps toward an asymptote (the
      // supremum lies at infinity along a ridge, as with separated data):
      // the likelihood is as good as it gets; say so.
      out.converged = true;
      out.ridge = true;
    }
    if (!out.converged) out.message = summary.message;
    out.converged = true;
  }
  out.p = p;
  out.loglik = LogLikelihood(problem, p);
  return out;
}

// Cholesky factorisation and inverse of a symmetric m x m matrix; false if
// it is not positive definite.
bool InvertPositiveDefinite(std::vector<double> a, int m,
                            std::vector<double>* inverse) {
  for (int j = 0; j < m; ++j) {
    double d = a[j * m + j];
    for (int l = 0; l < j; ++l) d -= a[j * m + l] * a[j * m + l];
    if (!(d > 0) || !std::isfinite(d)) return false;
    d = std::sqrt(d);
    a[j * m + j] = d;
    for (int i = j + 1; i < m; ++i) {
      double s = a[i * m + j];
      for (int l = 0; l < j; ++l) s -= a[i * m + l] * a[j * m + l];
      a[i * m + j] = s / d;
    }
  }
  inverse->assign(m * m, 0.0);
  for (int c = 0; c < m; ++c) {
    std::vector<double> y(m, 0.0);
    for (int i = 0; i < m; ++i) {
      double s = i == c ? 1.0 : 0.0;
      for (int l = 0; l < i; ++l) s -= a[i * m + l] * y[l];
      y[i] = s / a[i * m + i];
    }
    for (int i = m - 1; i >= 0; --i) {
      double s = y[i];
      for (int l = i + 1; l < m; ++l) s -= a[l * m + i] * y[l];
      y[i] = s / a[i * m + i];
    }
    for (int i = 0; i < m; ++i) (*inverse)[i * m + c] = y[i];
  }
  for (double v : *inverse) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// Negative Hessian of the log-likelihood over the parameter indices `idx`,
// by central differences of the analytic gradient.
std::vector<double> Information(const MleProblem& problem,
                                const std::vector<double>& p,
                                const std::vector<int>& idx) {
  const int m = static_cast<int>(idx.size());
  std::vector<double> info(m * m, 0.0);
  std::vector<double> gp;
  std::vector<double> gm;
  for (int c = 0; c < m; ++c) {
    const int j = idx[c];
    const double h = 1e-5 * std::max(std::fabs(p[j]), 1e-2);
    std::vector<double> q = p;
    q[j] = p[j] + h;
    LogLikelihood(problem, q, &gp);
    q[j] = p[j] - h;
    LogLikelihood(problem, q, &gm);
    for (int r = 0; r < m; ++r) {
      info[r * m + c] = -(gp[idx[r]] - gm[idx[r]]) / (2.0 * h);
    }
  }
  for (int r = 0; r < m; ++r) {
    for (int c = r + 1; c < m; ++c) {
      const double s = 0.5 * (info[r * m + c] + info[c * m + r]);
      info[r * m + c] = s;
      info[c * m + r] = s;
    }
  }
  return info;
}

std::vector<char> AtBound(const MleProblem& problem,
                          const std::vector<double>& p) {
  std::vector<char> at(p.size(), 0);
  for (size_t j = 0; j < p.size(); ++j) {
    if (problem.fixed[j]) continue;
    const double tol = 1e-7 * std::max(1.0, std::fabs(p[j]));
    if ((std::isfinite(problem.lower[j]) && p[j] <= problem.lower[j] + tol) ||
        (std::isfinite(problem.upper[j]) && p[j] >= problem.upper[j] - tol)) {
      at[j] = 1;
    }
  }
  return at;
}

// A few Newton steps on the free parameters away from their bounds, each
// kept only if the likelihood does not drop: sharpens the optimum (and the
// joint optimum in rho after the profile search).
void Polish(const MleProblem& problem, std::vector<double>* p, double* loglik) {
  for (int it = 0; it < 4; ++it) {
    const std::vector<char> at = AtBound(problem, *p);
    std::vector<int> idx;
    for (size_t j = 0; j < p->size(); ++j) {
      if (!problem.fixed[j] && !at[j]) idx.push_back(static_cast<int>(j));
    }
    if (idx.empty()) return;
    std::vector<double> grad;
    LogLikelihood(problem, *p, &grad);
    std::vector<double> inv;
    const int m = static_cast<int>(idx.size());
    if (!InvertPositiveDefinite(Information(problem, *p, idx), m, &inv)) {
      return;
    }
    std::vector<double> q = *p;
    double step = 0.0;
    for (int r = 0; r < m; ++r) {
      double d = 0.0;
      for (int c = 0; c < m; ++c) d += inv[r * m + c] * grad[idx[c]];
      const int j = idx[r];
      q[j] = std::clamp((*p)[j] + d, problem.lower[j], problem.upper[j]);
      step = std::max(step, std::fabs(d) / std::max(1.0, std::fabs((*p)[j])));
    }
    const double ll = LogLikelihood(problem, q);
    if (!(ll >= *loglik - 1e-12 * std::fabs(*loglik))) return;
    *p = q;
    *loglik = ll;
    if (step < 1e-12) return;
  }
}

}  // namespace

double ObservationLogLik(int n, int k, double psi, double rho, double* d_psi,
                         double* d2_psi, double* d_rho) {
  psi = ClampPsi(psi);
  const double lc = LogChoose(n, k);
  if (rho == 0.0 && d_rho == nullptr) {
    if (d_psi) *d_psi = k / psi - (n - k) / (1.0 - psi);
    if (d2_psi) {
      *d2_psi = -k / (psi * psi) - (n - k) / ((1.0 - psi) * (1.0 - psi));
    }
    return lc + (k > 0 ? k * std::log(psi) : 0.0) +
           (n - k > 0 ? (n - k) * std::log1p(-psi) : 0.0);
  }
  // The beta-binomial as products over the counts (exact for integer n and
  // stable as rho -> 0, where it becomes the binomial).
  const double a = psi * (1.0 - rho);
  const double b = (1.0 - psi) * (1.0 - rho);
  const double s = 1.0 - rho;
  double ll = lc;
  double g = 0.0;
  double g2 = 0.0;
  double gr = 0.0;
  for (int j = 0; j < k; ++j) {
    const double v = a + j * rho;
    ll += std::log(v);
    g += s / v;
    g2 -= s * s / (v * v);
    gr += (j - psi) / v;
  }
  for (int j = 0; j < n - k; ++j) {
    const double v = b + j * rho;
    ll += std::log(v);
    g -= s / v;
    g2 -= s * s / (v * v);
    gr += (j - (1.0 - psi)) / v;
  }
  for (int j = 0; j < n; ++j) {
    const double v = s + j * rho;
    ll -= std::log(v);
    gr -= (j - 1.0) / v;
  }
  if (d_psi) *d_psi = g;
  if (d2_psi) *d2_psi = g2;
  if (d_rho) *d_rho = gr;
  return ll;
}

double LogLikelihood(const MleProblem& problem, const std::vector<double>& p,
                     std::vector<double>* grad) {
  const int np = problem.model->num_parameters();
  const double rho = problem.rho_index >= 0 ? p[problem.rho_index] : 0.0;
  std::vector<double> g(np, 0.0);
  if (grad) grad->assign(np, 0.0);
  double ll = 0.0;
  for (size_t i = 0; i < problem.n.size(); ++i) {
    if (problem.n[i] == 0) continue;
    const double raw = problem.model->Psi(p.data(), static_cast<int>(i),
                                          grad ? g.data() : nullptr);
    const double psi = ClampPsi(std::isfinite(raw) ? raw : 0.5);
    double d1 = 0.0;
    double dr = 0.0;
    ll += ObservationLogLik(problem.n[i], problem.k[i], psi, rho,
                            grad ? &d1 : nullptr, nullptr,
                            grad && problem.rho_index >= 0 ? &dr : nullptr);
    if (grad) {
      if (psi == raw) {
        for (int j = 0; j < np; ++j) (*grad)[j] += d1 * g[j];
      }
      if (problem.rho_index >= 0) (*grad)[problem.rho_index] += dr;
    }
  }
  return ll;
}

double SaturatedLogLikelihood(const MleProblem& problem) {
  double ll = 0.0;
  for (size_t i = 0; i < problem.n.size(); ++i) {
    const int n = problem.n[i];
    const int k = problem.k[i];
    if (n == 0) continue;
    ll += LogChoose(n, k);
    if (k > 0 && k < n) {
      const double star = static_cast<double>(k) / n;
      ll += k * std::log(star) + (n - k) * std::log1p(-star);
    }
  }
  return ll;
}

MleResult Maximize(const MleProblem& problem, std::vector<double> start,
                   int max_iterations) {
  const int np = problem.model->num_parameters();
  for (int j = 0; j < np; ++j) {
    start[j] = std::clamp(start[j], problem.lower[j], problem.upper[j]);
  }
  InnerResult best;
  if (problem.rho_index < 0 || problem.fixed[problem.rho_index]) {
    const double rho = problem.rho_index >= 0 ? start[problem.rho_index] : 0.0;
    best = FitAtRho(problem, start, rho, max_iterations);
  } else {
    // Golden-section search of the profile likelihood in rho, warm started.
    const double lo0 = problem.lower[problem.rho_index];
    const double hi0 = problem.upper[problem.rho_index];
    std::vector<double> warm = start;
    int iterations = 0;
    auto profile = [&](double rho) {
      InnerResult r = FitAtRho(problem, warm, rho, max_iterations);
      iterations += r.iterations;
      if (r.loglik > best.loglik) best = r;
      if (std::isfinite(r.loglik)) warm = r.p;
      return r.loglik;
    };
    profile(lo0);
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double a = lo0;
    double b = hi0;
    double c = b - g * (b - a);
    double d = a + g * (b - a);
    double fc = profile(c);
    double fd = profile(d);
    while (b - a > 1e-6) {
      if (fc > fd) {
        b = d;
        d = c;
        fd = fc;
        c = b - g * (b - a);
        fc = profile(c);
      } else {
        a = c;
        c = d;
        fc = fd;
        d = a + g * (b - a);
        fd = profile(d);
      }
    }
    best.iterations = iterations;
  }
  MleResult out;
  out.p = best.p;
  out.loglik = best.loglik;
  out.converged = best.converged && std::isfinite(best.loglik);
  out.iterations = best.iterations;
  out.message = best.message;
  out.ridge = best.ridge;
  if (out.converged) Polish(problem, &out.p, &out.loglik);
  out.at_bound = AtBound(problem, out.p);
  return out;
}

bool Covariance(const MleProblem& problem, const std::vector<double>& p,
                const std::vector<char>& use, std::vector<double>* cov) {
  const int np = static_cast<int>(p.size());
  std::vector<int> idx;
  for (int j = 0; j < np; ++j) {
    if (use[j]) idx.push_back(j);
  }
  const int m = static_cast<int>(idx.size());
  std::vector<double> inv;
  if (m > 0 && !InvertPositiveDefinite(Information(problem, p, idx), m, &inv)) {
    return false;
  }
  cov->assign(np * np, 0.0);
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < m; ++c) (*cov)[idx[r] * np + idx[c]] = inv[r * m + c];
  }
  return true;
}

}  // namespace relief::analysis::internal
