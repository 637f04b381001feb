#include "mle.h"

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include "relief/base/check.h"
#include "relief/base/format.h"

namespace relief::analysis::internal {
namespace {

constexpr double kPsiMin = 1e-12;
constexpr double kPsiMax = 1.0 - 1e-12;

double ClampPsi(double psi) { return std::clamp(psi, kPsiMin, kPsiMax); }

double LogChoose(int64_t n, int64_t k) {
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
double BinomialHalfDeviance(int64_t n, int64_t k, double psi) {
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
double SaturatedPsi(int64_t n, int64_t k, double rho) {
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

constexpr double kInf = std::numeric_limits<double>::infinity();

// The prior term's u at p.
double TermU(const PriorTerm& t, const double* p) {
  double u = t.offset;
  for (const auto& [j, c] : t.coef) u += c * p[j];
  return u;
}

// The residual of one prior term and its derivative in u. Beta terms use
// sqrt(1 - 2 g) (the constant changes the cost, not its minimiser), which
// keeps a finite derivative at a mode on the boundary (Beta(1, b) at 0);
// window and normal terms use the signed root, which is smooth through
// their flat region or mode.
double PriorResidual(const PriorTerm& t, double u, double* dr_du) {
  double d1 = 0.0;
  double d2 = 0.0;
  const double g = PriorLogDensity(t, u, &d1, &d2);
  if (!std::isfinite(g)) {
    *dr_du = 0.0;
    return kInf;
  }
  if (t.kind == PriorTerm::Kind::kBeta) {
    const double r = std::sqrt(1.0 - 2.0 * g);
    *dr_du = -d1 / r;
    return r;
  }
  const double v = t.on_exp ? std::exp(u) : u;
  double sign = 1.0;
  if (t.kind == PriorTerm::Kind::kWindow) {
    sign = v < t.lo ? -1.0 : 1.0;
  } else {
    sign = v < t.mean ? -1.0 : 1.0;
  }
  const double r = sign * std::sqrt(std::max(-2.0 * g, 0.0));
  // dr/du = -g' / r; its limit where r = 0 is sqrt(-g'') (0 inside a
  // window's flat region, where g'' = 0).
  *dr_du = std::fabs(r) > 1e-7 ? -d1 / r : std::sqrt(std::max(-d2, 0.0));
  return r;
}

// All observations as one residual block, then one residual per prior
// term; every parameter its own scalar block so that it can be bounded or
// held constant.
class DevianceResiduals : public ceres::CostFunction {
 public:
  DevianceResiduals(const MleProblem& problem, double rho)
      : problem_(problem), rho_(rho) {
    const int m = static_cast<int>(problem.n.size());
    set_num_residuals(m + static_cast<int>(problem.priors.size()));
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
    const int m = static_cast<int>(problem_.n.size());
    std::vector<double> p(np);
    for (int j = 0; j < np; ++j) p[j] = parameters[j][0];
    std::vector<double> grad(np, 0.0);
    for (int i = 0; i < m; ++i) {
      const int64_t n = problem_.n[i];
      const int64_t k = problem_.k[i];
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
    for (size_t t = 0; t < problem_.priors.size(); ++t) {
      const PriorTerm& term = problem_.priors[t];
      double dr_du = 0.0;
      const double r = PriorResidual(term, TermU(term, p.data()), &dr_du);
      if (!std::isfinite(r)) return false;
      const int row = m + static_cast<int>(t);
      residuals[row] = r;
      if (jacobians) {
        for (int j = 0; j < np; ++j) {
          if (jacobians[j] != nullptr) jacobians[j][row] = 0.0;
        }
        for (const auto& [j, c] : term.coef) {
          if (jacobians[j] != nullptr) jacobians[j][row] = dr_du * c;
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
  double objective = -kInf;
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
  out.converged = true;
  if (any_free && !problem.n.empty() && std::isfinite(Objective(problem, p))) {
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
    if (!out.converged) out.message = "Ceres: " + summary.message;
  }
  out.p = p;
  out.objective = Objective(problem, p);
  return out;
}

// Cholesky factorisation and inverse of a symmetric m x m matrix; false if
// it is not positive definite.
bool InvertPositiveDefinite(const std::vector<double>& a, int m,
                            std::vector<double>* inverse) {
  if (m == 0) {
    inverse->clear();
    return true;
  }
  const Eigen::Map<const Eigen::MatrixXd> mat(a.data(), m, m);
  if (!mat.allFinite()) return false;
  const Eigen::LLT<Eigen::MatrixXd> llt(mat);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd inv = llt.solve(Eigen::MatrixXd::Identity(m, m));
  if (!inv.allFinite()) return false;
  inverse->assign(inv.data(), inv.data() + m * m);
  return true;
}

// The smallest eigenvalue of the correlation form D^-1/2 A D^-1/2 of a
// symmetric matrix with a positive diagonal (-inf when the diagonal is not
// positive or the matrix not finite).
double SmallestScaledEigenvalue(const std::vector<double>& a, int m) {
  if (m == 0) return 1.0;
  Eigen::MatrixXd mat = Eigen::Map<const Eigen::MatrixXd>(a.data(), m, m);
  if (!mat.allFinite()) return -kInf;
  Eigen::VectorXd d(m);
  for (int i = 0; i < m; ++i) {
    if (!(mat(i, i) > 0)) return -kInf;
    d(i) = 1.0 / std::sqrt(mat(i, i));
  }
  mat = d.asDiagonal() * mat * d.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(
      mat, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) return -kInf;
  return es.eigenvalues()(0);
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

// The free parameters a Newton step may move: those inside their bounds
// and those at a bound whose gradient points into the box.
std::vector<int> MovableParameters(const MleProblem& problem,
                                   const std::vector<double>& p,
                                   const std::vector<double>& grad) {
  const std::vector<char> at = AtBound(problem, p);
  std::vector<int> idx;
  for (size_t j = 0; j < p.size(); ++j) {
    if (problem.fixed[j]) continue;
    if (at[j]) {
      const double tol = 1e-7 * std::max(1.0, std::fabs(p[j]));
      const bool at_lower = p[j] <= problem.lower[j] + tol;
      if (at_lower ? !(grad[j] > 0) : !(grad[j] < 0)) continue;
    }
    idx.push_back(static_cast<int>(j));
  }
  return idx;
}

// Newton steps on the movable parameters, each kept only if the objective
// does not drop (halving the step up to eight times): sharpens the optimum
// (and the joint optimum in rho after the profile search), and releases a
// parameter from a bound its gradient points away from.
bool Polish(const MleProblem& problem, std::vector<double>* p,
            double* objective, int iterations = 12, int reuse = 1) {
  // The information may be kept for `reuse` steps while it stays positive
  // definite on the same parameters (a chord method: each step is cheap,
  // convergence stays fast near the optimum, as on a profile's path).
  std::vector<int> idx_h;
  std::vector<double> inv;
  bool have_h = false;
  int age = 0;
  for (int it = 0; it < iterations; ++it) {
    std::vector<double> grad;
    Objective(problem, *p, &grad);
    const std::vector<int> idx = MovableParameters(problem, *p, grad);
    if (idx.empty()) return true;
    const int m = static_cast<int>(idx.size());
    std::vector<double> d(m, 0.0);
    int halvings = 8;
    bool pd = true;
    if (!have_h || idx != idx_h || age >= reuse) {
      const std::vector<double> info = Information(problem, *p, idx);
      have_h = InvertPositiveDefinite(info, m, &inv);
      idx_h = idx;
      age = 0;
      if (!have_h) {
        // Not concave here (a flat or curving ridge): a Newton step on the
        // information with its eigenvalues made positive, so that the step
        // climbs, with a longer backtracking search.
        pd = false;
        const Eigen::Map<const Eigen::MatrixXd> h(info.data(), m, m);
        if (!h.allFinite()) return false;
        const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(h);
        if (es.info() != Eigen::Success) return false;
        const Eigen::VectorXd lam = es.eigenvalues();
        const double top = std::max(lam.cwiseAbs().maxCoeff(), 1e-300);
        Eigen::VectorXd g(m);
        for (int r = 0; r < m; ++r) g(r) = grad[idx[r]];
        Eigen::VectorXd proj = es.eigenvectors().transpose() * g;
        for (int r = 0; r < m; ++r) {
          proj(r) /= std::max(std::fabs(lam(r)), 1e-8 * top);
        }
        const Eigen::VectorXd step = es.eigenvectors() * proj;
        for (int r = 0; r < m; ++r) d[r] = step(r);
        halvings = 40;
      }
    }
    double gain = 0.0;
    if (pd) {
      for (int r = 0; r < m; ++r) {
        for (int c = 0; c < m; ++c) d[r] += inv[r * m + c] * grad[idx[c]];
      }
      for (int r = 0; r < m; ++r) gain += 0.5 * d[r] * grad[idx[r]];
      // Converged: a Newton step would gain almost nothing.
      if (gain < 1e-11) return true;
    }
    bool moved = false;
    double scale = 1.0;
    for (int half = 0; half < halvings && !moved; ++half, scale *= 0.5) {
      std::vector<double> q = *p;
      double step = 0.0;
      for (int r = 0; r < m; ++r) {
        const int j = idx[r];
        q[j] = std::clamp((*p)[j] + scale * d[r], problem.lower[j],
                          problem.upper[j]);
        step = std::max(step, std::fabs(q[j] - (*p)[j]) /
                                  std::max(1.0, std::fabs((*p)[j])));
      }
      if (step < 1e-13) return pd && gain < 1e-8;
      const double obj = Objective(problem, q);
      if (obj >= *objective) {
        moved = true;
        *p = q;
        *objective = obj;
      }
    }
    ++age;
    if (!moved) {
      if (age > 1) {
        have_h = false;  // a stale information: recompute and try again
        continue;
      }
      return pd && gain < 1e-8;
    }
  }
  return false;
}

}  // namespace

double PriorLogDensity(const PriorTerm& t, double u, double* d1, double* d2) {
  const double v = t.on_exp ? std::exp(u) : u;
  double g = 0.0;
  double g1 = 0.0;  // d/dv
  double g2 = 0.0;
  switch (t.kind) {
    case PriorTerm::Kind::kBeta: {
      if (!(v >= 0.0 && v < 1.0) || (t.a > 1.0 && !(v > 0.0))) {
        g = -kInf;
        break;
      }
      const double a1 = t.a - 1.0, b1 = t.b - 1.0;
      double mode = 0.0;
      if (a1 > 0 && b1 > 0) {
        mode = a1 / (a1 + b1);
      } else if (a1 > 0) {
        mode = 1.0 - 1e-12;  // b = 1: increasing; the maximum at the top
      }
      auto logp = [&](double x) {
        return (a1 > 0 ? a1 * std::log(x) : 0.0) +
               (b1 > 0 ? b1 * std::log1p(-x) : 0.0);
      };
      g = logp(v) - logp(mode);
      g1 = (a1 > 0 ? a1 / v : 0.0) - (b1 > 0 ? b1 / (1.0 - v) : 0.0);
      g2 = -(a1 > 0 ? a1 / (v * v) : 0.0) -
           (b1 > 0 ? b1 / ((1.0 - v) * (1.0 - v)) : 0.0);
      break;
    }
    case PriorTerm::Kind::kWindow: {
      double dist = 0.0, fall = 0.0, dir = 0.0;
      if (v < t.lo) {
        dist = t.lo - v;
        fall = t.fall_lo;
        dir = -1.0;  // d(dist)/dv
      } else if (v > t.hi) {
        dist = v - t.hi;
        fall = t.fall_hi;
        dir = 1.0;
      }
      if (dist == 0.0) break;
      if (!(fall > 0.0) || dist >= fall) {
        g = -kInf;
        break;
      }
      // (1 + cos w) / 2 = cos^2(w / 2): g = 2 log cos(w / 2), w = pi d / f.
      const double w = M_PI * dist / fall;
      const double dw = dir * M_PI / fall;
      const double c = std::cos(0.5 * w);
      g = 2.0 * std::log(c);
      const double tn = std::tan(0.5 * w);
      g1 = -tn * dw;
      g2 = -0.5 * (1.0 + tn * tn) * dw * dw;
      break;
    }
    case PriorTerm::Kind::kNormal: {
      const double z = (v - t.mean) / t.sd;
      g = -0.5 * z * z;
      g1 = -z / t.sd;
      g2 = -1.0 / (t.sd * t.sd);
      break;
    }
  }
  if (!std::isfinite(g)) {
    if (d1) *d1 = 0.0;
    if (d2) *d2 = 0.0;
    return -kInf;
  }
  if (t.on_exp) {
    // d/du = v d/dv; d2/du2 = v^2 d2/dv2 + v d/dv.
    const double e1 = g1 * v;
    g2 = g2 * v * v + g1 * v;
    g1 = e1;
  }
  if (d1) *d1 = g1;
  if (d2) *d2 = g2;
  return g;
}

double ObservationLogLik(int64_t n, int64_t k, double psi, double rho,
                         double* d_psi, double* d2_psi, double* d_rho,
                         bool with_constant) {
  psi = ClampPsi(psi);
  const double lc = with_constant ? LogChoose(n, k) : 0.0;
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
  for (int64_t j = 0; j < k; ++j) {
    const double v = a + j * rho;
    ll += std::log(v);
    g += s / v;
    g2 -= s * s / (v * v);
    gr += (j - psi) / v;
  }
  for (int64_t j = 0; j < n - k; ++j) {
    const double v = b + j * rho;
    ll += std::log(v);
    g -= s / v;
    g2 -= s * s / (v * v);
    gr += (j - (1.0 - psi)) / v;
  }
  for (int64_t j = 0; j < n; ++j) {
    const double v = s + j * rho;
    ll -= std::log(v);
    gr -= (j - 1.0) / v;
  }
  if (d_psi) *d_psi = g;
  if (d2_psi) *d2_psi = g2;
  if (d_rho) *d_rho = gr;
  return ll;
}

namespace {

double LogLikelihoodImpl(const MleProblem& problem,
                         const std::vector<double>& p,
                         std::vector<double>* grad, bool with_constant) {
  const int np = problem.model->num_parameters();
  const double rho = problem.rho_index >= 0 ? p[problem.rho_index] : 0.0;
  std::vector<double> g(np, 0.0);
  if (grad) grad->assign(np, 0.0);
  double ll = 0.0;
  for (size_t i = 0; i < problem.n.size(); ++i) {
    if (problem.n[i] == 0) continue;
    const double raw = problem.model->Psi(p.data(), static_cast<int>(i),
                                          grad ? g.data() : nullptr);
    if (!std::isfinite(raw)) {
      if (grad) grad->assign(np, 0.0);
      return -kInf;
    }
    const double psi = ClampPsi(raw);
    double d1 = 0.0;
    double dr = 0.0;
    ll += ObservationLogLik(
        problem.n[i], problem.k[i], psi, rho, grad ? &d1 : nullptr, nullptr,
        grad && problem.rho_index >= 0 ? &dr : nullptr, with_constant);
    if (grad) {
      if (psi == raw) {
        for (int j = 0; j < np; ++j) (*grad)[j] += d1 * g[j];
      }
      if (problem.rho_index >= 0) (*grad)[problem.rho_index] += dr;
    }
  }
  return ll;
}

}  // namespace

double LogLikelihood(const MleProblem& problem, const std::vector<double>& p,
                     std::vector<double>* grad) {
  return LogLikelihoodImpl(problem, p, grad, true);
}

double LogPrior(const MleProblem& problem, const std::vector<double>& p,
                std::vector<double>* grad) {
  if (grad) grad->assign(p.size(), 0.0);
  double lp = 0.0;
  for (const PriorTerm& t : problem.priors) {
    double d1 = 0.0;
    lp += PriorLogDensity(t, TermU(t, p.data()), grad ? &d1 : nullptr);
    if (grad) {
      for (const auto& [j, c] : t.coef) (*grad)[j] += d1 * c;
    }
  }
  if (!std::isfinite(lp)) {
    if (grad) grad->assign(p.size(), 0.0);
    return -kInf;
  }
  return lp;
}

double Objective(const MleProblem& problem, const std::vector<double>& p,
                 std::vector<double>* grad) {
  if (problem.priors.empty()) return LogLikelihoodImpl(problem, p, grad, false);
  std::vector<double> gp;
  const double lp = LogPrior(problem, p, grad ? &gp : nullptr);
  if (!std::isfinite(lp)) {
    if (grad) grad->assign(p.size(), 0.0);
    return -kInf;
  }
  const double ll = LogLikelihoodImpl(problem, p, grad, false);
  if (grad) {
    for (size_t j = 0; j < p.size(); ++j) (*grad)[j] += gp[j];
  }
  return ll + lp;
}

double SaturatedLogLikelihood(const MleProblem& problem) {
  double ll = 0.0;
  for (size_t i = 0; i < problem.n.size(); ++i) {
    const int64_t n = problem.n[i];
    const int64_t k = problem.k[i];
    if (n == 0) continue;
    ll += LogChoose(n, k);
    if (k > 0 && k < n) {
      const double star = static_cast<double>(k) / n;
      ll += k * std::log(star) + (n - k) * std::log1p(-star);
    }
  }
  return ll;
}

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
    // Central differences, one-sided where a step would leave the box.
    double up = p[j] + h, down = p[j] - h;
    if (up > problem.upper[j]) up = p[j];
    if (down < problem.lower[j]) down = p[j];
    if (up == down) {
      up = std::min(p[j] + h, problem.upper[j]);
      down = std::max(p[j] - h, problem.lower[j]);
    }
    std::vector<double> q = p;
    q[j] = up;
    Objective(problem, q, &gp);
    q[j] = down;
    Objective(problem, q, &gm);
    const double span = up - down;
    for (int r = 0; r < m; ++r) {
      info[r * m + c] = span > 0 ? -(gp[idx[r]] - gm[idx[r]]) / span
                                 : std::numeric_limits<double>::quiet_NaN();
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

OptimumCheck CheckOptimum(const MleProblem& problem,
                          const std::vector<double>& p) {
  OptimumCheck out;
  std::vector<double> grad;
  const double obj = Objective(problem, p, &grad);
  if (!std::isfinite(obj)) {
    out.message = "the objective is not finite at the estimate";
    return out;
  }
  const std::vector<int> idx = MovableParameters(problem, p, grad);
  const int m = static_cast<int>(idx.size());
  if (m == 0) {
    out.ok = true;
    return out;
  }
  const std::vector<double> info = Information(problem, p, idx);
  Eigen::MatrixXd h = Eigen::Map<const Eigen::MatrixXd>(info.data(), m, m);
  Eigen::VectorXd g(m);
  for (int r = 0; r < m; ++r) g(r) = grad[idx[r]];
  if (!h.allFinite() || !g.allFinite()) {
    out.message = "the Hessian is not finite at the estimate";
    return out;
  }
  // Scale to unit diagonal where it is positive, so the eigenvalues compare
  // across parameters of different units.
  Eigen::VectorXd d = Eigen::VectorXd::Ones(m);
  for (int r = 0; r < m; ++r) {
    if (h(r, r) > 0) d(r) = 1.0 / std::sqrt(h(r, r));
  }
  const Eigen::MatrixXd hs = d.asDiagonal() * h * d.asDiagonal();
  const Eigen::VectorXd gs = d.asDiagonal() * g;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(hs);
  if (es.info() != Eigen::Success) {
    out.message = "the Hessian could not be decomposed";
    return out;
  }
  const Eigen::VectorXd lam = es.eigenvalues();
  const Eigen::VectorXd proj = es.eigenvectors().transpose() * gs;
  const double top = std::max(lam.maxCoeff(), 1e-300);
  double gain = 0.0;
  for (int r = 0; r < m; ++r) {
    if (lam(r) < -1e-6 * top && std::fabs(lam(r)) > 1e-10) {
      out.saddle = true;
    }
    if (lam(r) > 1e-12 * top) {
      gain += 0.5 * proj(r) * proj(r) / lam(r);
    } else if (std::fabs(proj(r)) > 1e-6) {
      // Rising along a flat or downward-curved direction: the step is
      // unbounded; count the slope as the gain of a unit step.
      gain += std::fabs(proj(r));
    }
  }
  out.gain = gain;
  if (out.saddle) {
    out.message =
        "the Hessian has a direction of ascent: a saddle point, not a "
        "maximum";
    return out;
  }
  if (!(gain <= 1e-7)) {
    out.message = "the gradient is not zero: a Newton step would still gain " +
                  FormatSignificant(gain, 3) + " in log-likelihood";
    return out;
  }
  out.ok = true;
  return out;
}

MleResult Maximize(const MleProblem& problem, std::vector<double> start,
                   const MaximizeOptions& options) {
  const int np = problem.model->num_parameters();
  for (int j = 0; j < np; ++j) {
    start[j] = std::clamp(start[j], problem.lower[j], problem.upper[j]);
  }
  InnerResult best;
  if (!options.use_ceres) {
    // Newton from a start known to be close (a profile's neighbour); the
    // check decides whether it got there.
    MleResult out;
    out.p = start;
    out.objective = Objective(problem, out.p);
    out.converged = std::isfinite(out.objective) &&
                    Polish(problem, &out.p, &out.objective, 30, 3);
    out.loglik = LogLikelihood(problem, out.p);
    out.at_bound = AtBound(problem, out.p);
    if (!out.converged) out.message = "Newton steps did not converge";
    return out;
  }
  if (problem.rho_index < 0 || problem.fixed[problem.rho_index]) {
    const double rho = problem.rho_index >= 0 ? start[problem.rho_index] : 0.0;
    best = FitAtRho(problem, start, rho, options.max_iterations);
  } else {
    // Golden-section search of the profile likelihood in rho, warm started.
    const double lo0 = problem.lower[problem.rho_index];
    const double hi0 = problem.upper[problem.rho_index];
    std::vector<double> warm = start;
    int iterations = 0;
    auto profile = [&](double rho) {
      InnerResult r = FitAtRho(problem, warm, rho, options.max_iterations);
      iterations += r.iterations;
      if (r.objective > best.objective) best = r;
      if (std::isfinite(r.objective)) warm = r.p;
      return r.objective;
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
  out.objective = best.objective;
  out.iterations = best.iterations;
  out.ridge = best.ridge;
  if (std::isfinite(out.objective) && options.polish) {
    Polish(problem, &out.p, &out.objective);
  }
  out.loglik = LogLikelihood(problem, out.p);
  out.at_bound = AtBound(problem, out.p);
  if (!std::isfinite(out.objective)) {
    out.converged = false;
    out.message = "the objective is not finite at the start";
  } else if (!options.check) {
    out.converged = best.converged;
    out.message = best.message;
  } else {
    // Converged: Ceres says so (or the run ended on a ridge) and the
    // gradient and Hessian agree at the polished estimate.
    const OptimumCheck check = CheckOptimum(problem, out.p);
    out.converged = best.converged && check.ok;
    if (!best.converged) {
      out.message = best.message;
    } else if (!check.ok) {
      out.message = check.message;
    }
  }
  return out;
}

bool Covariance(const MleProblem& problem, const std::vector<double>& p,
                const std::vector<char>& use, std::vector<double>* cov,
                const std::vector<char>* located) {
  const int np = static_cast<int>(p.size());
  std::vector<int> idx;
  for (int j = 0; j < np; ++j) {
    if (use[j]) idx.push_back(j);
  }
  const int m = static_cast<int>(idx.size());
  std::vector<double> inv;
  if (m > 0) {
    const std::vector<double> info = Information(problem, p, idx);
    if (!(SmallestScaledEigenvalue(info, m) > 1e-9)) return false;
    if (!InvertPositiveDefinite(info, m, &inv)) return false;
    // The data do not locate a parameter within its box: a standard error
    // above a quarter of the box's width says the information is as good as
    // singular in that direction.
    for (int r = 0; r < m && located != nullptr; ++r) {
      const int j = idx[r];
      if (!(*located)[j]) continue;
      const double width = problem.upper[j] - problem.lower[j];
      if (std::isfinite(width) && width > 0 &&
          std::sqrt(inv[r * m + r]) > 0.25 * width) {
        return false;
      }
    }
  }
  cov->assign(np * np, 0.0);
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < m; ++c) (*cov)[idx[r] * np + idx[c]] = inv[r * m + c];
  }
  return true;
}

bool LogDetInformation(const MleProblem& problem, const std::vector<double>& p,
                       const std::vector<int>& idx, double* log_det) {
  const int m = static_cast<int>(idx.size());
  if (m == 0) {
    *log_det = 0.0;
    return true;
  }
  const std::vector<double> info = Information(problem, p, idx);
  const Eigen::Map<const Eigen::MatrixXd> mat(info.data(), m, m);
  if (!mat.allFinite()) return false;
  const Eigen::LLT<Eigen::MatrixXd> llt(mat);
  if (llt.info() != Eigen::Success) return false;
  double s = 0.0;
  for (int i = 0; i < m; ++i) s += 2.0 * std::log(llt.matrixL()(i, i));
  *log_det = s;
  return std::isfinite(s);
}

// --- LinearConstraint

class LinearConstraint::Model : public ProbabilityModel {
 public:
  Model(const LinearConstraint& owner)
      : owner_(owner),
        np_(owner.full_.model->num_parameters()),
        full_p_(np_),
        full_g_(np_) {}
  int num_parameters() const override { return np_ - 1; }
  double Psi(const double* p, int i, double* grad) const override {
    if (!owner_.ExpandInto(p, full_p_.data())) {
      return std::numeric_limits<double>::quiet_NaN();
    }
    const double psi = owner_.full_.model->Psi(full_p_.data(), i,
                                               grad ? full_g_.data() : nullptr);
    if (grad) {
      const int pv = owner_.pivot_;
      const double gp = full_g_[pv] / owner_.a_[pv];
      for (int j = 0, r = 0; j < np_; ++j) {
        if (j == pv) continue;
        grad[r++] = full_g_[j] - gp * owner_.a_[j];
      }
    }
    return psi;
  }

 private:
  const LinearConstraint& owner_;
  int np_;
  // Scratch space: a constrained problem is solved on one thread.
  mutable std::vector<double> full_p_;
  mutable std::vector<double> full_g_;
};

LinearConstraint::LinearConstraint(const MleProblem& full,
                                   std::vector<double> a, int pivot)
    : full_(full), a_(std::move(a)), pivot_(pivot) {
  RELIEF_CHECK(pivot_ >= 0 && pivot_ < static_cast<int>(a_.size()) &&
                   a_[pivot_] != 0.0 && pivot_ != full.rho_index,
               "the pivot must carry the constraint");
  model_ = std::make_unique<Model>(*this);
  const int np = full.model->num_parameters();
  reduced_.model = model_.get();
  reduced_.n = full.n;
  reduced_.k = full.k;
  reduced_.rho_index = full.rho_index < 0        ? -1
                       : full.rho_index > pivot_ ? full.rho_index - 1
                                                 : full.rho_index;
  for (int j = 0; j < np; ++j) {
    if (j == pivot_) continue;
    reduced_.lower.push_back(full.lower[j]);
    reduced_.upper.push_back(full.upper[j]);
    reduced_.fixed.push_back(full.fixed[j]);
  }
  UpdatePriors();
}

LinearConstraint::~LinearConstraint() = default;

void LinearConstraint::set_value(double value) {
  value_ = value;
  UpdatePriors();
}

void LinearConstraint::UpdatePriors() {
  reduced_.priors.clear();
  const int np = static_cast<int>(a_.size());
  for (const PriorTerm& t : full_.priors) {
    PriorTerm r = t;
    r.coef.clear();
    std::vector<double> c(np, 0.0);
    for (const auto& [j, v] : t.coef) c[j] += v;
    const double cp = c[pivot_];
    if (cp != 0.0) {
      r.offset += cp * value_ / a_[pivot_];
      for (int j = 0; j < np; ++j) {
        if (j != pivot_) c[j] -= cp * a_[j] / a_[pivot_];
      }
    }
    for (int j = 0; j < np; ++j) {
      if (j == pivot_ || c[j] == 0.0) continue;
      r.coef.push_back({j < pivot_ ? j : j - 1, c[j]});
    }
    reduced_.priors.push_back(std::move(r));
  }
}

bool LinearConstraint::ExpandInto(const double* reduced, double* full) const {
  const int np = static_cast<int>(a_.size());
  double s = value_;
  for (int j = 0, r = 0; j < np; ++j) {
    if (j == pivot_) continue;
    full[j] = reduced[r++];
    s -= a_[j] * full[j];
  }
  full[pivot_] = s / a_[pivot_];
  return full[pivot_] >= full_.lower[pivot_] &&
         full[pivot_] <= full_.upper[pivot_];
}

std::vector<double> LinearConstraint::Reduce(
    const std::vector<double>& full) const {
  std::vector<double> out;
  for (size_t j = 0; j < full.size(); ++j) {
    if (static_cast<int>(j) != pivot_) out.push_back(full[j]);
  }
  return out;
}

std::vector<double> LinearConstraint::Expand(
    const std::vector<double>& reduced) const {
  std::vector<double> out(a_.size());
  ExpandInto(reduced.data(), out.data());
  return out;
}

}  // namespace relief::analysis::internal
