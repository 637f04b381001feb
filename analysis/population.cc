// The population tan-power model (population.h): starts, the maximum of
// the marginal likelihood (Ceres BFGS on transformed parameters, the
// quadrature rule re-placed between fits), the observed information,
// profile-likelihood intervals, the likelihood-ratio test of k and the
// observers' conditional estimates.
#include "relief/analysis/population.h"

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <tuple>

#include "internal/population_likelihood.h"
#include "relief/base/format.h"

namespace relief::analysis {
namespace {

using internal::kCorrAngle;
using internal::kFirstLogBeta;
using internal::kGuess;
using internal::kLapse;
using internal::kMuK;
using internal::kMuLogKappa;
using internal::kSdK;
using internal::kSdLogKappa;
using internal::ObserverRule;
using internal::PopulationCell;
using internal::PopulationModel;
using internal::ProductRule;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxSd = 5.0;    // |s1|, |s2| within [0, 5]
constexpr double kMaxK = 10.0;    // population k within [-10, 10]
constexpr double kSdZero = 1e-3;  // an SD below this is at its boundary 0

// A bounded natural parameter p in [lo, hi] is p = lo + (hi - lo)(1 +
// sin v) / 2 of an unbounded v (the transformation MINUIT uses), so a bound
// is reachable and the gradient vanishes there; unbounded ones are v.
double ToNatural(double v, double lo, double hi) {
  if (!std::isfinite(lo)) return v;
  return lo + (hi - lo) * 0.5 * (1.0 + std::sin(v));
}
double NaturalDerivative(double v, double lo, double hi) {
  if (!std::isfinite(lo)) return 1.0;
  return (hi - lo) * 0.5 * std::cos(v);
}
double FromNatural(double p, double lo, double hi) {
  if (!std::isfinite(lo)) return p;
  if (!(hi > lo)) return 0.0;
  return std::asin(std::clamp(2.0 * (p - lo) / (hi - lo) - 1.0, -1.0, 1.0));
}

struct Problem {
  PopulationModel model;
  std::vector<double> lo, hi;  // natural bounds (-inf, inf: unbounded)
  std::vector<char> free;      // estimated at all
  int q = 7;                   // nodes per effect (at least)

  int n() const { return model.NumParameters(); }

  // Places every observer's rule at p (from prev's). An observer keeps the
  // node count it had (at least the fit's); with `check`, its count grows
  // by 4 at a time (to 25) while 4 more nodes change its log marginal by
  // more than 1e-3 and that change shrinks: a posterior with a long
  // shoulder (a threshold beyond the tested levels at some angle) needs
  // more nodes than the others.
  std::vector<ObserverRule> Adapt(const std::vector<double>& p,
                                  const std::vector<ObserverRule>* prev,
                                  bool check = false) const {
    std::vector<ObserverRule> rules(model.NumObservers());
    for (int i = 0; i < model.NumObservers(); ++i) {
      const ObserverRule start = prev ? (*prev)[i] : ObserverRule();
      int qi = std::max(start.q, q);
      ObserverRule r =
          internal::AdaptRule(model, i, p.data(), start, &internal::RuleOf(qi));
      r.q = qi;
      double last_change = kInf;
      while (check && qi < 25) {
        const int next = std::min(qi + 4, 25);
        const double a = internal::MarginalLogLik(
            model, i, p.data(), r, internal::RuleOf(qi), nullptr);
        const double b = internal::MarginalLogLik(
            model, i, p.data(), r, internal::RuleOf(next), nullptr);
        const double change = std::fabs(b - a);
        // Accurate, or not converging (a ragged posterior that no
        // Gauss-Hermite rule follows: more nodes would only cost).
        if (change < 1e-3 || !(change < 0.5 * last_change)) break;
        last_change = change;
        qi = next;
        r = internal::AdaptRule(model, i, p.data(), r, &internal::RuleOf(qi));
        r.q = qi;
      }
      rules[i] = r;
    }
    return rules;
  }

  // With `more` > 0, every observer's rule with that many more nodes (the
  // quadrature check).
  double LogLik(const std::vector<double>& p,
                const std::vector<ObserverRule>& rules,
                std::vector<double>* grad, int more = 0) const {
    if (grad) grad->assign(n(), 0.0);
    double ll = 0.0;
    for (int i = 0; i < model.NumObservers(); ++i) {
      const int qi = std::min(std::max(rules[i].q, q) + more, 25);
      ll += internal::MarginalLogLik(model, i, p.data(), rules[i],
                                     internal::RuleOf(qi),
                                     grad ? grad->data() : nullptr);
    }
    return ll;
  }

  void Clamp(std::vector<double>* p) const {
    for (int j = 0; j < n(); ++j) {
      if (std::isfinite(lo[j])) (*p)[j] = std::clamp((*p)[j], lo[j], hi[j]);
    }
  }
};

using Matrix = std::vector<std::vector<double>>;

// Cholesky factor L (lower) of a, a = L L^T; false if a is not positive
// definite.
bool Cholesky(const Matrix& a, Matrix* l) {
  const int n = static_cast<int>(a.size());
  l->assign(n, std::vector<double>(n, 0.0));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) {
      double s = a[i][j];
      for (int k = 0; k < j; ++k) s -= (*l)[i][k] * (*l)[j][k];
      if (i == j) {
        if (!(s > 1e-14 * std::max(1.0, std::fabs(a[i][i])))) return false;
        (*l)[i][i] = std::sqrt(s);
      } else {
        (*l)[i][j] = s / (*l)[j][j];
      }
    }
  }
  return true;
}

// -loglik over the free parameters. The quadrature rule is re-placed at
// every evaluation (from the last one's), so the value is the adaptive
// approximation itself; the gradient is that of the rule held fixed, which
// differs from the approximation's own by the derivative of its quadrature
// error (tiny where the quadrature is accurate). The free parameters are
// transformed (v, see ToNatural) and then preconditioned:
// v = v0 + C y with C C^T the inverse of an estimate of the Hessian in v,
// so that BFGS, which starts from the identity, starts from a good
// curvature model and converges in a few steps from a warm start.
class Objective : public ceres::FirstOrderFunction {
 public:
  Objective(const Problem& pr, const std::vector<ObserverRule>& rules,
            const std::vector<double>& base, const std::vector<int>& index,
            std::vector<double> v0, Matrix c)
      : pr_(pr),
        rules_(rules),
        base_(base),
        index_(index),
        v0_(std::move(v0)),
        c_(std::move(c)) {}

  std::vector<double> V(const double* y) const {
    const size_t m = index_.size();
    std::vector<double> v = v0_;
    if (c_.empty()) {
      for (size_t j = 0; j < m; ++j) v[j] += y[j];
    } else {
      for (size_t i = 0; i < m; ++i) {
        for (size_t j = i; j < m; ++j) v[i] += c_[i][j] * y[j];
      }
    }
    return v;
  }

  std::vector<double> Natural(const std::vector<double>& v) const {
    std::vector<double> p = base_;
    for (size_t j = 0; j < index_.size(); ++j) {
      const int i = index_[j];
      p[i] = ToNatural(v[j], pr_.lo[i], pr_.hi[i]);
    }
    return p;
  }

  bool Evaluate(const double* y, double* cost,
                double* gradient) const override {
    const std::vector<double> v = V(y);
    const std::vector<double> p = Natural(v);
    std::vector<double> g;
    rules_ = pr_.Adapt(p, &rules_);
    const double ll = pr_.LogLik(p, rules_, gradient ? &g : nullptr);
    if (!std::isfinite(ll)) return false;
    *cost = -ll;
    if (gradient) {
      const size_t m = index_.size();
      std::vector<double> gv(m);
      for (size_t j = 0; j < m; ++j) {
        const int i = index_[j];
        gv[j] = -g[i] * NaturalDerivative(v[j], pr_.lo[i], pr_.hi[i]);
        if (!std::isfinite(gv[j])) return false;
      }
      for (size_t j = 0; j < m; ++j) {
        if (c_.empty()) {
          gradient[j] = gv[j];
          continue;
        }
        double s = 0.0;
        for (size_t i = 0; i <= j; ++i) s += c_[i][j] * gv[i];
        gradient[j] = s;
      }
    }
    return true;
  }
  int NumParameters() const override { return static_cast<int>(index_.size()); }

 private:
  const Problem& pr_;
  mutable std::vector<ObserverRule> rules_;  // the last evaluation's
  std::vector<double> base_;
  std::vector<int> index_;
  std::vector<double> v0_;
  Matrix c_;  // upper triangular; empty: the identity
};

// The Hessian of -loglik in the transformed coordinates of the parameters
// marked free in the problem (zero rows elsewhere), by central differences
// of the analytic gradient, the rule held fixed.
Matrix HessianV(const Problem& pr, const std::vector<double>& p,
                const std::vector<ObserverRule>& rules) {
  const int n = pr.n();
  Matrix h(n, std::vector<double>(n, 0.0));
  std::vector<double> v(n);
  for (int j = 0; j < n; ++j) v[j] = FromNatural(p[j], pr.lo[j], pr.hi[j]);
  auto grad_v = [&](const std::vector<double>& vv, std::vector<double>* gv) {
    std::vector<double> q(n), g;
    for (int j = 0; j < n; ++j) q[j] = ToNatural(vv[j], pr.lo[j], pr.hi[j]);
    pr.LogLik(q, rules, &g);
    gv->assign(n, 0.0);
    for (int j = 0; j < n; ++j) {
      (*gv)[j] = -g[j] * NaturalDerivative(vv[j], pr.lo[j], pr.hi[j]);
    }
  };
  for (int j = 0; j < n; ++j) {
    if (!pr.free[j]) continue;
    const double step = 1e-5 * std::max(1.0, std::fabs(v[j]));
    std::vector<double> vp = v, vm = v, gp, gm;
    vp[j] += step;
    vm[j] -= step;
    grad_v(vp, &gp);
    grad_v(vm, &gm);
    for (int i = 0; i < n; ++i) h[i][j] = (gp[i] - gm[i]) / (2 * step);
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < i; ++j) h[i][j] = h[j][i] = 0.5 * (h[i][j] + h[j][i]);
  }
  return h;
}

// C (upper triangular) with C C^T = (H_sub + ridge)^-1 for the parameters
// in `index`; the ridge grows until the Cholesky factorisation succeeds
// (an SD at 0 or a bound leaves a flat direction), and a diagonal C is the
// last resort. Empty when h is empty.
Matrix Preconditioner(const Matrix& h, const std::vector<int>& index) {
  if (h.empty()) return {};
  const int m = static_cast<int>(index.size());
  double top = 0.0;
  for (int a = 0; a < m; ++a) top = std::max(top, h[index[a]][index[a]]);
  if (!(top > 0) || !std::isfinite(top)) return {};
  std::vector<double> d(m);
  for (int a = 0; a < m; ++a) {
    d[a] = std::max(h[index[a]][index[a]], 1e-6 * top);
  }
  Matrix l;
  bool ok = false;
  for (double ridge : {0.0, 1e-6, 1e-4, 1e-2, 1.0}) {
    Matrix a(m, std::vector<double>(m, 0.0));
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < m; ++j) a[i][j] = h[index[i]][index[j]];
      a[i][i] = d[i] * (1.0 + ridge);
    }
    if (Cholesky(a, &l)) {
      ok = true;
      break;
    }
  }
  Matrix c(m, std::vector<double>(m, 0.0));
  if (!ok) {
    for (int a = 0; a < m; ++a) c[a][a] = 1.0 / std::sqrt(d[a]);
    return c;
  }
  // L^-1 (lower) by forward substitution; C = L^-T.
  Matrix inv(m, std::vector<double>(m, 0.0));
  for (int col = 0; col < m; ++col) {
    for (int i = col; i < m; ++i) {
      double s = i == col ? 1.0 : 0.0;
      for (int k = col; k < i; ++k) s -= l[i][k] * inv[k][col];
      inv[i][col] = s / l[i][i];
    }
  }
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) c[i][j] = inv[j][i];
  }
  return c;
}

struct FitState {
  std::vector<double> p;
  std::vector<ObserverRule> rules;
  double ll = -kInf;
  bool converged = false;
};

// Maximises the marginal likelihood over the parameters marked in `free`,
// from p, by BFGS; `hv` (HessianV at a nearby point, or null)
// preconditions the search.
FitState Fit(const Problem& pr, std::vector<double> p,
             const std::vector<char>& free,
             const std::vector<ObserverRule>* start_rules,
             const Matrix* hv = nullptr) {
  pr.Clamp(&p);
  FitState s;
  s.rules = pr.Adapt(p, start_rules, true);
  s.p = p;
  s.ll = pr.LogLik(p, s.rules, nullptr);
  std::vector<int> index;
  for (int j = 0; j < pr.n(); ++j) {
    if (free[j]) index.push_back(j);
  }
  if (index.empty()) {
    s.converged = std::isfinite(s.ll);
    return s;
  }
  const Matrix c = hv ? Preconditioner(*hv, index) : Matrix();
  for (int round = 0; round < 4; ++round) {
    std::vector<double> v(index.size());
    for (size_t j = 0; j < index.size(); ++j) {
      v[j] = FromNatural(s.p[index[j]], pr.lo[index[j]], pr.hi[index[j]]);
    }
    auto* objective = new Objective(pr, s.rules, s.p, index, v, c);
    ceres::GradientProblem problem(objective);  // takes ownership
    ceres::GradientProblemSolver::Options options;
    options.line_search_direction_type = ceres::BFGS;
    options.max_num_iterations = 2000;
    options.function_tolerance = 1e-14;
    options.gradient_tolerance = 1e-9;
    options.parameter_tolerance = 1e-13;
    options.logging_type = ceres::SILENT;
    ceres::GradientProblemSolver::Summary summary;
    std::vector<double> y(index.size(), 0.0);
    ceres::Solve(options, problem, y.data(), &summary);
    const std::vector<double> next = objective->Natural(objective->V(y.data()));
    // The node counts checked again: where one grew, the objective changed
    // and the search goes on.
    std::vector<ObserverRule> rules = pr.Adapt(next, &s.rules, true);
    bool grew = false;
    for (size_t i = 0; i < rules.size(); ++i) {
      grew = grew || rules[i].q > std::max(s.rules[i].q, pr.q);
    }
    const double ll = pr.LogLik(next, rules, nullptr);
    if (std::isfinite(ll) && (ll >= s.ll || grew)) {
      s.p = next;
      s.rules = std::move(rules);
      s.ll = ll;
    }
    const bool stopped = summary.termination_type == ceres::CONVERGENCE ||
                         summary.termination_type == ceres::FAILURE;
    if (grew) continue;
    // Converged: the solver stopped without running out of iterations, and a
    // Newton step (the gradient at the re-placed rule, the preconditioner's
    // curvature) gains less than 1e-4 in the likelihood itself.
    s.converged = stopped && std::isfinite(s.ll);
    if (!c.empty() && s.converged) {
      std::vector<double> g;
      pr.LogLik(s.p, s.rules, &g);
      const size_t m = index.size();
      std::vector<double> gv(m), step(m, 0.0);
      for (size_t j = 0; j < m; ++j) {
        const int i = index[j];
        gv[j] =
            g[i] * NaturalDerivative(FromNatural(s.p[i], pr.lo[i], pr.hi[i]),
                                     pr.lo[i], pr.hi[i]);
      }
      // step = C C^T gv (C upper triangular).
      std::vector<double> ct(m, 0.0);
      for (size_t j = 0; j < m; ++j) {
        for (size_t i = 0; i <= j; ++i) ct[j] += c[i][j] * gv[i];
      }
      for (size_t i = 0; i < m; ++i) {
        for (size_t j = i; j < m; ++j) step[i] += c[i][j] * ct[j];
      }
      std::vector<double> q = s.p;
      for (size_t j = 0; j < m; ++j) {
        const int i = index[j];
        q[i] = ToNatural(FromNatural(s.p[i], pr.lo[i], pr.hi[i]) + step[j],
                         pr.lo[i], pr.hi[i]);
      }
      std::vector<ObserverRule> qr = pr.Adapt(q, &s.rules);
      const double lq = pr.LogLik(q, qr, nullptr);
      if (std::isfinite(lq) && lq > s.ll + 1e-4) {
        s.p = q;  // a better point: take it and search on from there
        s.rules = std::move(qr);
        s.ll = lq;
        s.converged = false;
        continue;
      }
    }
    break;
  }
  return s;
}

// Puts s1, s2 >= 0 (the likelihood is the same) and w into (-pi, pi].
void Normalise(std::vector<double>* p) {
  if ((*p)[kSdLogKappa] < 0) {
    (*p)[kSdLogKappa] = -(*p)[kSdLogKappa];
    (*p)[kCorrAngle] = -(*p)[kCorrAngle];
  }
  if ((*p)[kSdK] < 0) {
    (*p)[kSdK] = -(*p)[kSdK];
    (*p)[kCorrAngle] += M_PI;
  }
  (*p)[kCorrAngle] = std::remainder((*p)[kCorrAngle], 2 * M_PI);
}

// Inverts a symmetric positive definite matrix by Cholesky; false if it is
// not positive definite.
bool InvertSpd(std::vector<std::vector<double>> a,
               std::vector<std::vector<double>>* inv) {
  const int n = static_cast<int>(a.size());
  std::vector<std::vector<double>> l(n, std::vector<double>(n, 0.0));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) {
      double s = a[i][j];
      for (int k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
      if (i == j) {
        if (!(s > 1e-14 * std::max(1.0, std::fabs(a[i][i])))) return false;
        l[i][i] = std::sqrt(s);
      } else {
        l[i][j] = s / l[j][j];
      }
    }
  }
  inv->assign(n, std::vector<double>(n, 0.0));
  for (int c = 0; c < n; ++c) {
    std::vector<double> y(n, 0.0), x(n, 0.0);
    for (int i = 0; i < n; ++i) {
      double s = i == c ? 1.0 : 0.0;
      for (int k = 0; k < i; ++k) s -= l[i][k] * y[k];
      y[i] = s / l[i][i];
    }
    for (int i = n - 1; i >= 0; --i) {
      double s = y[i];
      for (int k = i + 1; k < n; ++k) s -= l[k][i] * x[k];
      x[i] = s / l[i][i];
    }
    for (int i = 0; i < n; ++i) (*inv)[i][c] = x[i];
  }
  return true;
}

bool AtBound(const Problem& pr, const std::vector<double>& p, int j) {
  if (!std::isfinite(pr.lo[j])) return false;
  const double tol = 1e-6 * (pr.hi[j] - pr.lo[j]);
  return p[j] - pr.lo[j] < tol || pr.hi[j] - p[j] < tol;
}

// Standard errors of the natural parameters from the observed information
// (central differences of the analytic gradient, the rule fixed); empty
// where not defined (fixed, at a bound, an SD at 0 and, then, the
// correlation).
std::vector<std::optional<double>> WaldErrors(const Problem& pr,
                                              const FitState& s,
                                              bool* singular) {
  std::vector<int> idx;
  const bool sd_zero =
      std::fabs(s.p[kSdLogKappa]) < kSdZero || std::fabs(s.p[kSdK]) < kSdZero;
  for (int j = 0; j < pr.n(); ++j) {
    if (!pr.free[j] || AtBound(pr, s.p, j)) continue;
    if ((j == kSdLogKappa || j == kSdK) && std::fabs(s.p[j]) < kSdZero) {
      continue;
    }
    if (j == kCorrAngle && sd_zero) continue;
    idx.push_back(j);
  }
  const int m = static_cast<int>(idx.size());
  std::vector<std::vector<double>> h(m, std::vector<double>(m, 0.0));
  for (int a = 0; a < m; ++a) {
    const int j = idx[a];
    const double step = 1e-5 * std::max(1.0, std::fabs(s.p[j]));
    std::vector<double> pp = s.p, pm = s.p, gp, gm;
    pp[j] += step;
    pm[j] -= step;
    pr.LogLik(pp, s.rules, &gp);
    pr.LogLik(pm, s.rules, &gm);
    for (int b = 0; b < m; ++b) {
      h[b][a] = -(gp[idx[b]] - gm[idx[b]]) / (2 * step);
    }
  }
  for (int a = 0; a < m; ++a) {
    for (int b = 0; b < a; ++b) h[a][b] = h[b][a] = 0.5 * (h[a][b] + h[b][a]);
  }
  std::vector<std::optional<double>> se(pr.n());
  std::vector<std::vector<double>> inv;
  *singular = false;
  if (m == 0) return se;
  if (!InvertSpd(h, &inv)) {
    *singular = true;
    return se;
  }
  for (int a = 0; a < m; ++a) {
    if (inv[a][a] > 0 && std::isfinite(inv[a][a])) {
      se[idx[a]] = std::sqrt(inv[a][a]);
    }
  }
  return se;
}

struct ProfileSide {
  std::optional<double> limit;  // empty: open (not reached in range)
  bool at_zero = false;         // an SD whose interval reaches 0
  std::optional<FitState> better;
};

// The end of the profile-likelihood interval of parameter j in direction
// dir (+1, -1): where ll_max - ll_profile reaches delta. Trial points lie
// at distances first, first * grow, first * grow^2, ... from the maximum
// (clipped to `bound`) until one is outside; then regula falsi on
// g = sqrt(drop) - sqrt(delta), which is nearly linear near the ends, to
// |g| < tol.
ProfileSide ProfileEnd(const Problem& pr, const FitState& mle, int j, int dir,
                       double first, double grow, double bound, double delta,
                       double tol, const Matrix* hv) {
  ProfileSide out;
  std::vector<char> free = pr.free;
  free[j] = 0;
  auto fit_at = [&](const FitState& from, double value) {
    std::vector<double> p = from.p;
    p[j] = value;
    return Fit(pr, p, free, &from.rules, hv);
  };
  auto g_of = [&](const FitState& s) {
    return std::sqrt(std::max(mle.ll - s.ll, 0.0)) - std::sqrt(delta);
  };
  double in_v = mle.p[j], in_g = -std::sqrt(delta);
  FitState in_state = mle;
  double out_v = 0.0, out_g = 0.0;
  FitState out_state;
  bool bracketed = false;
  double distance = first;
  for (int n = 0; n < 25; ++n) {
    double v = mle.p[j] + dir * distance;
    const bool clipped = dir > 0 ? v >= bound : v <= bound;
    if (clipped) v = bound;
    FitState s = fit_at(in_state, v);
    if (s.ll > mle.ll + 1e-6) {
      out.better = s;
      return out;
    }
    const double g = g_of(s);
    if (g >= 0) {
      out_v = v;
      out_g = g;
      out_state = s;
      bracketed = true;
      break;
    }
    in_v = v;
    in_g = g;
    in_state = s;
    if (std::fabs(g) < tol) {
      out.limit = v;
      return out;
    }
    if (clipped) {
      out.at_zero = bound == 0.0;
      if (out.at_zero) out.limit = 0.0;
      return out;
    }
    distance *= grow;
  }
  if (!bracketed) return out;
  int side = 0;
  for (int it = 0; it < 15 && std::fabs(out_g) >= tol; ++it) {
    double v = in_v - in_g * (out_v - in_v) / (out_g - in_g);
    if (!(std::isfinite(v) && (v - in_v) * (v - out_v) < 0)) {
      v = 0.5 * (in_v + out_v);
    }
    const bool near_in = std::fabs(v - in_v) < std::fabs(v - out_v);
    FitState s = fit_at(near_in ? in_state : out_state, v);
    if (s.ll > mle.ll + 1e-6) {
      out.better = s;
      return out;
    }
    const double g = g_of(s);
    if (g < 0) {
      in_v = v;
      in_g = g;
      in_state = s;
      if (side == -1) out_g *= 0.5;
      side = -1;
      if (-g < tol) break;
    } else {
      out_v = v;
      out_g = g;
      out_state = s;
      if (side == 1) in_g *= 0.5;
      side = 1;
    }
    if (std::fabs(out_v - in_v) < 1e-8 * std::max(1.0, std::fabs(v))) break;
  }
  out.limit = std::fabs(in_g) < std::fabs(out_g) ? in_v : out_v;
  return out;
}

double ChiSquaredQuantile(double level) {
  boost::math::chi_squared chi(1.0);
  return boost::math::quantile(chi, level);
}

double ChiSquaredSurvival(double x) {
  if (!(x > 0)) return 1.0;
  boost::math::chi_squared chi(1.0);
  return boost::math::cdf(boost::math::complement(chi, x));
}

std::optional<double> Finite(double v) {
  if (std::isfinite(v)) return v;
  return std::nullopt;
}

std::string Num(double v) { return FormatSignificant(v, 4); }
std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + v[i];
  return out;
}
std::string Num(const std::optional<double>& v) {
  return v ? FormatSignificant(*v, 4) : std::string("n/a");
}

// ---- data and starts -------------------------------------------------------

struct Built {
  Problem pr;
  std::vector<std::string> names;        // observers kept
  std::vector<long long> trials;         // per observer
  std::vector<std::set<double>> angles;  // per observer
  std::vector<double> all_angles;
  double x_min = 0.0, x_max = 0.0, x_pos_min = 0.0;
  long long n_trials = 0;
  std::vector<std::string> warnings;
};

// One observer's cells (the curves' levels with trials), the angles and
// levels they cover, and its trials and 'yes' responses.
struct ObserverCells {
  std::vector<PopulationCell> cells;
  std::set<double> angles;
  std::set<double> levels;
  long long n = 0, k = 0;
};

// The cells of one observer; refused when a curve has no angle or one
// outside (0, 90), or a level is not a finite number.
Result<ObserverCells> CellsOf(const ObserverCurves& obs) {
  ObserverCells out;
  for (const CurveData& c : obs.curves) {
    if (!c.theta_deg) {
      return Status::InvalidInput(
          "population model: observer " + obs.observer +
          " has trials without theta_deg; the tan-power law needs the "
          "angle of every curve");
    }
    const double theta = *c.theta_deg;
    if (!(theta > 0 && theta < 90)) {
      return Status::InvalidInput(
          "population model: observer " + obs.observer + " has theta_deg " +
          FormatNumber(theta) +
          ", outside (0, 90) where the tan-power law is defined");
    }
    const double lt = std::log(std::tan(theta * M_PI / 180.0));
    for (const BinomialPoint& pt : c.points) {
      if (pt.n <= 0) continue;
      if (!std::isfinite(pt.x)) {
        return Status::InvalidInput("population model: observer " +
                                    obs.observer +
                                    " has a level that is "
                                    "not a finite number");
      }
      out.cells.push_back(internal::MakeCell(pt.x, pt.n, pt.k, lt));
      out.angles.insert(theta);
      out.levels.insert(pt.x);
      out.n += pt.n;
      out.k += pt.k;
    }
  }
  return out;
}

// Refuses data the model cannot take: every response the same, fewer than
// 2 observers kept, 2 angles or 2 levels. `all_n` and `all_yes` count the
// trials and 'yes' responses of every observer with trials, kept or not.
Status CheckCoverage(const Built& b, const std::set<double>& angles,
                     const std::set<double>& levels, long long all_n,
                     long long all_yes) {
  if (all_n > 0 && (all_yes == 0 || all_yes == all_n)) {
    return Status::InvalidInput(
        std::string("population model: every response is ") +
        (all_yes == 0 ? "'no' (chose_test 0)" : "'yes' (chose_test 1)") +
        ", so the thresholds lie outside the tested levels and cannot be "
        "estimated");
  }
  const int nobs = b.pr.model.NumObservers();
  if (nobs < 2) {
    return Status::InvalidInput(
        "population model: needs at least 2 observers with trials, the "
        "input has " +
        std::to_string(nobs) + (nobs == 1 ? " (" + b.names[0] + ")" : ""));
  }
  if (angles.size() < 2) {
    return Status::InvalidInput(
        "population model: needs at least 2 distinct angles (theta_deg) to "
        "separate kappa from k; the input has " +
        std::to_string(angles.size()));
  }
  if (levels.size() < 2) {
    return Status::InvalidInput(
        "population model: needs at least 2 distinct stimulus levels; the "
        "input has 1");
  }
  return Status::Ok();
}

// Bounds of the natural parameters, which of them are free, and the
// quadrature, from the options and the range of the levels.
void SetBounds(const PopulationOptions& o, Built* b) {
  Problem& pr = b->pr;
  const int np = pr.n();
  pr.lo.assign(np, -kInf);
  pr.hi.assign(np, kInf);
  pr.free.assign(np, 1);
  pr.lo[kMuLogKappa] = std::log(b->x_pos_min) - 10.0;
  pr.hi[kMuLogKappa] = std::log(b->x_max) + 10.0;
  pr.lo[kMuK] = -kMaxK;
  pr.hi[kMuK] = kMaxK;
  pr.lo[kSdLogKappa] = pr.lo[kSdK] = -kMaxSd;
  pr.hi[kSdLogKappa] = pr.hi[kSdK] = kMaxSd;
  if (o.random_effects == RandomEffectsForm::kIndependent)
    pr.free[kCorrAngle] = 0;
  pr.lo[kGuess] = o.guess.lower;
  pr.hi[kGuess] = o.guess.upper;
  pr.free[kGuess] = o.guess.free && o.guess.upper > o.guess.lower;
  pr.lo[kLapse] = o.lapse.lower;
  pr.hi[kLapse] = o.lapse.upper;
  pr.free[kLapse] = o.lapse.free && o.lapse.upper > o.lapse.lower;
  const double span = b->x_max - b->x_min;
  for (int j = kFirstLogBeta; j < np; ++j) {
    if (o.family == Family::kWeibull) {
      pr.lo[j] = std::log(0.05);
      pr.hi[j] = std::log(100.0);
    } else {
      pr.lo[j] = std::log(1e-4 * span);
      pr.hi[j] = std::log(1e2 * span);
    }
  }
  pr.q = o.quadrature_points;
}

Result<Built> Build(const PopulationOptions& o,
                    const std::vector<ObserverCurves>& data) {
  Built b;
  b.pr.model.family = o.family;
  b.pr.model.shared_beta = o.spread == PopulationSpread::kShared;
  std::set<double> angles;
  std::set<double> levels;
  long long all_n = 0, all_yes = 0;
  for (const ObserverCurves& obs : data) {
    RELIEF_ASSIGN_OR_RETURN(ObserverCells mine, CellsOf(obs));
    levels.insert(mine.levels.begin(), mine.levels.end());
    if (mine.cells.empty()) {
      b.warnings.push_back("observer " + obs.observer +
                           " has no trials and is left out");
      continue;
    }
    const long long n = mine.n, k = mine.k;
    all_n += n;
    all_yes += k;
    if (k == 0 || k == n) {
      // Its thresholds lie beyond every level: it bounds the population
      // from one side only, and its integrand (a smoothed step) defeats
      // Gauss-Hermite quadrature. Left out, and said so.
      b.warnings.push_back("observer " + obs.observer +
                           " is left out: every response is " +
                           (k == 0 ? "'no'" : "'yes'") +
                           ", so its thresholds lie outside the tested levels");
      continue;
    }
    b.pr.model.observers.push_back(std::move(mine.cells));
    b.names.push_back(obs.observer);
    b.trials.push_back(n);
    b.angles.push_back(mine.angles);
    angles.insert(mine.angles.begin(), mine.angles.end());
    b.n_trials += n;
  }
  RELIEF_RETURN_IF_ERROR(CheckCoverage(b, angles, levels, all_n, all_yes));
  b.all_angles.assign(angles.begin(), angles.end());
  b.x_min = *levels.begin();
  b.x_max = *levels.rbegin();
  b.x_pos_min = kInf;
  for (double x : levels) {
    if (x > 0) b.x_pos_min = std::min(b.x_pos_min, x);
  }
  if (!std::isfinite(b.x_pos_min)) {
    return Status::InvalidInput(
        "population model: no positive stimulus level; the tan-power "
        "threshold is positive");
  }
  SetBounds(o, &b);
  return b;
}

std::vector<double> BetaGrid(const PopulationOptions& o, double span) {
  if (o.family == Family::kWeibull) return {1.0, 2.0, 3.5, 6.0};
  return {0.03 * span, 0.1 * span, 0.3 * span, 1.0 * span};
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Each observer on its own (SDs 0): a grid over (kappa, k, beta), then a
// BFGS polish; guess and lapse held at their starts. Returns (log kappa,
// k, log beta) per observer.
std::vector<std::array<double, 3>> ObserverStarts(
    const Built& b, const PopulationOptions& o, const std::vector<double>& p0) {
  const int nobs = b.pr.model.NumObservers();
  std::vector<std::array<double, 3>> out(nobs);
  const double span = b.x_max - b.x_min;
  const std::vector<double> betas = BetaGrid(o, span);
  const double k_grid[] = {-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0, 3.0};
  const double lk_lo = std::log(b.x_pos_min / 3), lk_hi = std::log(b.x_max * 3);
  for (int i = 0; i < nobs; ++i) {
    Problem one;
    one.model.family = b.pr.model.family;
    one.model.shared_beta = true;
    one.model.observers = {b.pr.model.observers[i]};
    one.q = 1;
    const int np = one.n();
    one.lo.assign(np, -kInf);
    one.hi.assign(np, kInf);
    one.free.assign(np, 0);
    for (int j : {static_cast<int>(kMuLogKappa), static_cast<int>(kMuK)}) {
      one.lo[j] = b.pr.lo[j];
      one.hi[j] = b.pr.hi[j];
    }
    one.lo[kFirstLogBeta] = b.pr.lo[kFirstLogBeta];
    one.hi[kFirstLogBeta] = b.pr.hi[kFirstLogBeta];
    std::vector<double> p(np, 0.0);
    p[kGuess] = p0[kGuess];
    p[kLapse] = p0[kLapse];
    const bool one_angle = b.angles[i].size() < 2;
    double best = -kInf;
    std::vector<double> best_p = p;
    const double z[2] = {0.0, 0.0};
    for (int a = 0; a < 25; ++a) {
      p[kMuLogKappa] = lk_lo + (lk_hi - lk_lo) * a / 24.0;
      for (double kk : k_grid) {
        if (one_angle && kk != 1.0) continue;
        p[kMuK] = kk;
        for (double beta : betas) {
          p[kFirstLogBeta] = std::log(beta);
          const double ll = internal::ConditionalLogLik(one.model, 0, p.data(),
                                                        z, nullptr, nullptr);
          if (ll > best) {
            best = ll;
            best_p = p;
          }
        }
      }
    }
    one.free[kMuLogKappa] = 1;
    one.free[kMuK] = one_angle ? 0 : 1;
    one.free[kFirstLogBeta] = 1;
    FitState s = Fit(one, best_p, one.free, nullptr);
    const std::vector<double>& q = s.ll >= best ? s.p : best_p;
    out[i] = {q[kMuLogKappa], q[kMuK], q[kFirstLogBeta]};
  }
  return out;
}

}  // namespace

std::string_view RandomEffectsFormName(RandomEffectsForm form) {
  return form == RandomEffectsForm::kCorrelated ? "correlated" : "independent";
}
std::optional<RandomEffectsForm> ParseRandomEffectsForm(std::string_view s) {
  if (s == "correlated") return RandomEffectsForm::kCorrelated;
  if (s == "independent") return RandomEffectsForm::kIndependent;
  return std::nullopt;
}
std::string_view PopulationSpreadName(PopulationSpread spread) {
  return spread == PopulationSpread::kPerObserver ? "observer" : "shared";
}
std::optional<PopulationSpread> ParsePopulationSpread(std::string_view s) {
  if (s == "observer") return PopulationSpread::kPerObserver;
  if (s == "shared") return PopulationSpread::kShared;
  return std::nullopt;
}

bool PopulationOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  for (const auto& [name, r] : {std::pair{"guess", guess}, {"lapse", lapse}}) {
    if (!(r.lower >= 0 && r.upper < 1 && r.lower <= r.upper)) {
      return fail(std::string(name) +
                  " bounds must satisfy 0 <= lower <= upper < 1");
    }
    if (!r.free && !(r.value >= 0 && r.value < 1)) {
      return fail(std::string(name) + " must be in [0, 1)");
    }
  }
  const double gmax = guess.free ? guess.upper : guess.value;
  const double lmax = lapse.free ? lapse.upper : lapse.value;
  if (!(gmax + lmax < 1)) return fail("guess + lapse must stay below 1");
  if (quadrature_points < 3 || quadrature_points > 25) {
    return fail("quadrature points must be in [3, 25], not " +
                std::to_string(quadrature_points));
  }
  if (!(ci_level > 0 && ci_level < 1))
    return fail("ci level must be in (0, 1)");
  if (!(std::isfinite(test_k) && std::fabs(test_k) < kMaxK)) {
    return fail("the tested k must be in (-10, 10)");
  }
  if (threads < 0) return fail("threads must be >= 0");
  return true;
}

namespace {

// The starting points of the search: the medians of the observers' own
// fits, the same with smaller SDs, and (with several angles) k = 1, the
// micro-facet k.
std::vector<std::vector<double>> PopulationStarts(
    const Built& b, const PopulationOptions& options) {
  const Problem& pr = b.pr;
  const int nobs = pr.model.NumObservers();
  std::vector<double> p0(pr.n(), 0.0);
  p0[kGuess] = options.guess.free
                   ? std::clamp(options.guess.value, options.guess.lower,
                                options.guess.upper)
                   : options.guess.value;
  p0[kLapse] = options.lapse.free
                   ? std::clamp(0.01, options.lapse.lower, options.lapse.upper)
                   : options.lapse.value;
  const auto own = ObserverStarts(b, options, p0);
  std::vector<double> lks, ks, lbs;
  for (int i = 0; i < nobs; ++i) {
    lks.push_back(own[i][0]);
    if (b.angles[i].size() >= 2) ks.push_back(own[i][1]);
    lbs.push_back(own[i][2]);
  }
  if (ks.empty()) ks.push_back(1.0);
  auto mad = [](const std::vector<double>& v) {
    const double m = Median(v);
    std::vector<double> d;
    for (double x : v) d.push_back(std::fabs(x - m));
    return 1.4826 * Median(d);
  };
  std::vector<double> a = p0;
  a[kMuLogKappa] = Median(lks);
  a[kMuK] = Median(ks);
  a[kSdLogKappa] = std::clamp(mad(lks), 0.05, 2.0);
  a[kSdK] = std::clamp(mad(ks), 0.05, 2.0);
  a[kCorrAngle] = 0.0;
  for (int i = 0; i < nobs; ++i) a[pr.model.BetaIndex(i)] = own[i][2];
  if (pr.model.shared_beta) a[kFirstLogBeta] = Median(lbs);
  std::vector<std::vector<double>> starts = {a};
  std::vector<double> small = a;
  small[kSdLogKappa] *= 0.3;
  small[kSdK] *= 0.3;
  starts.push_back(small);
  if (ks.size() >= 2) {
    std::vector<double> micro = a;  // from the micro-facet k
    micro[kMuK] = 1.0;
    starts.push_back(micro);
  }
  return starts;
}

// The best fit from `starts`: searched with the coarse rule, refined with
// the full one.
FitState MaximumFromStarts(const Problem& pr, const Problem& coarse,
                           const std::vector<std::vector<double>>& starts) {
  FitState best;
  {
    const auto rules = coarse.Adapt(starts.front(), nullptr);
    const Matrix h0 = HessianV(coarse, starts.front(), rules);
    for (const auto& st : starts) {
      FitState s = Fit(coarse, st, pr.free, nullptr, &h0);
      if (s.ll > best.ll) best = s;
    }
  }
  const Matrix h = HessianV(coarse, best.p, best.rules);
  return Fit(pr, best.p, pr.free, &best.rules, &h);
}

// The profile-likelihood ends of mu log kappa, mu k, SD log kappa and SD k,
// each side (8, in that order, lower end first), in parallel.
std::vector<ProfileSide> ProfileSides(
    const Problem& pr, const Problem& coarse, const FitState& best,
    const FitState& best_coarse, const std::vector<std::optional<double>>& se,
    const Matrix& hv, double delta, int threads_option) {
  const int targets[] = {kMuLogKappa, kMuK, kSdLogKappa, kSdK};
  std::vector<ProfileSide> sides(8);
  auto run = [&](int t) {
    const int j = targets[t / 2];
    const int dir = t % 2 ? 1 : -1;
    const bool sd = j == kSdLogKappa || j == kSdK;
    double step = se[j].value_or(0.0);
    if (!(step > 0)) step = sd ? std::max(0.05, 0.3 * best.p[j]) : 0.1;
    step = std::min(step, sd ? 1.0 : 2.0);
    double bound = dir > 0 ? pr.hi[j] : pr.lo[j];
    if (sd && dir < 0) bound = 0.0;
    if (dir < 0 ? best.p[j] <= bound : best.p[j] >= bound) {
      sides[t].limit = bound;
      sides[t].at_zero = sd && dir < 0;
      if (!sides[t].at_zero) sides[t].limit.reset();
      return;
    }
    // The coarse profile finds the end roughly; the full rule's search
    // starts just inside it.
    double first = step, grow = 2.0;
    if (coarse.q < pr.q) {
      const ProfileSide c = ProfileEnd(coarse, best_coarse, j, dir, step, 2.0,
                                       bound, delta, 1e-2, &hv);
      if (c.limit) {
        first = 0.97 * std::fabs(*c.limit - best.p[j]);
        grow = 1.06;
      } else if (!c.better) {
        first = std::fabs(bound - best.p[j]);  // open or at 0: check it
      }
      if (!(first > 0)) first = step;
    }
    sides[t] =
        ProfileEnd(pr, best, j, dir, first, grow, bound, delta, 2e-3, &hv);
  };
  const int threads = threads_option > 0
                          ? threads_option
                          : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(std::max(1, threads));
  arena.execute([&] { tbb::parallel_for(0, 8, run); });
  return sides;
}

// The profile intervals and their notes, from ProfileSides, into
// est[0..3].
void ApplyProfileSides(const std::vector<ProfileSide>& sides,
                       std::vector<PopulationEstimate>* est) {
  for (int t = 0; t < 8; ++t) {
    PopulationEstimate& e = (*est)[t / 2];
    const ProfileSide& s = sides[t];
    if (t % 2 == 0) {
      e.lo = s.limit;
    } else {
      e.hi = s.limit;
    }
    if (s.at_zero) e.note = "interval reaches the boundary 0";
    if (!s.limit) {
      const std::string side = t % 2 ? "upper" : "lower";
      e.note += std::string(e.note.empty() ? "" : "; ") + side +
                " end open (the profile stays within the interval up to "
                "the parameter's range)";
    }
  }
}

// The maximum with what is reported about it: the null fit of k = k0, the
// Wald errors and the profile intervals.
struct Settled {
  FitState best;
  FitState null_fit;
  std::vector<PopulationEstimate> est;  // mu log kappa, mu k, the two SDs
  std::vector<std::optional<double>> se;
  bool singular = false;
  // False when constrained fits kept finding higher likelihoods.
  bool settled = false;
};

// Fits k = k0 and the profiles from `start`; when one of them finds a
// higher likelihood than the maximum, refits from there and begins again
// (3 attempts at most).
Settled SettleMaximum(const Problem& pr, const Problem& coarse,
                      const std::vector<std::vector<double>>& starts,
                      FitState start, const PopulationOptions& options) {
  Settled out;
  out.best = std::move(start);
  out.est.resize(4);
  out.se.resize(pr.n());
  FitState& best = out.best;
  FitState& null_fit = out.null_fit;
  const double delta = 0.5 * ChiSquaredQuantile(options.ci_level);
  std::vector<char> free_null = pr.free;
  free_null[kMuK] = 0;
  for (int attempt = 0; attempt < 3 && !out.settled; ++attempt) {
    // s1, s2 >= 0 (the same likelihood); the rules re-placed for it.
    Normalise(&best.p);
    best.rules = pr.Adapt(best.p, nullptr);
    best.ll = pr.LogLik(best.p, best.rules, nullptr);
    FitState best_coarse = best;
    best_coarse.rules = coarse.Adapt(best.p, nullptr);
    best_coarse.ll = coarse.LogLik(best.p, best_coarse.rules, nullptr);
    const Matrix hv = HessianV(coarse, best.p, best_coarse.rules);
    null_fit = FitState();
    for (const std::vector<double>& from : {best.p, starts.front()}) {
      std::vector<double> p = from;
      p[kMuK] = options.test_k;
      FitState s = Fit(coarse, p, free_null, nullptr, &hv);
      if (s.ll > null_fit.ll) null_fit = s;
    }
    null_fit = Fit(pr, null_fit.p, free_null, &null_fit.rules, &hv);
    if (null_fit.ll > best.ll + 1e-8) {
      // The constrained fit is higher: the maximum was not found. Refit
      // from there.
      best = Fit(pr, null_fit.p, pr.free, &null_fit.rules, &hv);
      continue;
    }
    out.se = WaldErrors(pr, best, &out.singular);
    if (options.profile_intervals) {
      const std::vector<ProfileSide> sides = ProfileSides(
          pr, coarse, best, best_coarse, out.se, hv, delta, options.threads);
      std::optional<FitState> better;
      for (int t = 0; t < 8; ++t) {
        if (sides[t].better && (!better || sides[t].better->ll > better->ll)) {
          better = sides[t].better;
        }
      }
      if (better) {
        best = Fit(pr, better->p, pr.free, &better->rules, &hv);
        continue;
      }
      ApplyProfileSides(sides, &out.est);
    }
    out.settled = true;
  }
  return out;
}

// An SD of the random effects is at its boundary 0.
bool SdAtZero(const std::vector<double>& p) {
  return std::fabs(p[kSdLogKappa]) < kSdZero || std::fabs(p[kSdK]) < kSdZero;
}

// The population estimates (kappa, k, the SDs and their correlation, the
// guess and lapse rates, a shared beta) and the AIC.
void SetPopulationEstimates(const Problem& pr, const PopulationOptions& options,
                            const Settled& s, PopulationFit* fit) {
  const std::vector<double>& p = s.best.p;
  const std::vector<std::optional<double>>& se = s.se;
  auto set = [&](PopulationEstimate* e, int j, double value) {
    e->value = Finite(value);
    e->se = se[j];
    e->free = pr.free[j] != 0;
  };
  fit->kappa = s.est[0];
  set(&fit->kappa, kMuLogKappa, std::exp(p[kMuLogKappa]));
  if (fit->kappa.se) fit->kappa.se = *fit->kappa.se * std::exp(p[kMuLogKappa]);
  if (fit->kappa.lo) fit->kappa.lo = std::exp(*fit->kappa.lo);
  if (fit->kappa.hi) fit->kappa.hi = std::exp(*fit->kappa.hi);
  fit->k = s.est[1];
  set(&fit->k, kMuK, p[kMuK]);
  fit->sd_log_kappa = s.est[2];
  set(&fit->sd_log_kappa, kSdLogKappa, std::fabs(p[kSdLogKappa]));
  fit->sd_k = s.est[3];
  set(&fit->sd_k, kSdK, std::fabs(p[kSdK]));
  if (options.random_effects == RandomEffectsForm::kCorrelated) {
    fit->correlation.free = true;
    if (!SdAtZero(p)) {
      const double rho = std::sin(p[kCorrAngle]);
      fit->correlation.value = rho;
      if (se[kCorrAngle]) {
        fit->correlation.se =
            std::fabs(std::cos(p[kCorrAngle])) * *se[kCorrAngle];
      }
      if (std::fabs(rho) > 0.99) {
        fit->correlation.note = "at +-1: not identified by these data";
        fit->warnings.push_back(
            "the correlation of log kappa and k is at " + Num(rho) +
            ": the data do not identify it (try --random-effects "
            "independent)");
      }
    } else {
      fit->correlation.note = "not identified: an SD is 0";
    }
  } else {
    fit->correlation.value = 0.0;
    fit->correlation.note = "fixed at 0 (independent random effects)";
  }
  set(&fit->guess, kGuess, p[kGuess]);
  set(&fit->lapse, kLapse, p[kLapse]);
  for (auto [e, j, name] :
       {std::tuple{&fit->guess, static_cast<int>(kGuess), "guess"},
        std::tuple{&fit->lapse, static_cast<int>(kLapse), "lapse"}}) {
    if (pr.free[j] && AtBound(pr, p, j)) {
      e->note = "at a bound";
      fit->warnings.push_back(std::string(name) + " rate at a bound (" +
                              Num(p[j]) + "); its SE is not defined");
    }
    if (!pr.free[j]) e->note = "fixed";
  }
  if (pr.model.shared_beta) {
    set(&fit->beta, kFirstLogBeta, std::exp(p[kFirstLogBeta]));
    if (fit->beta.se) {
      fit->beta.se = *fit->beta.se * std::exp(p[kFirstLogBeta]);
    }
  }
  int nfree = 0;
  for (int j = 0; j < pr.n(); ++j) nfree += pr.free[j] ? 1 : 0;
  fit->num_free_parameters = nfree;
  fit->aic = 2.0 * nfree - 2.0 * fit->loglik;
}

// The quadrature's error: what 4 more nodes an effect change, in all and
// per observer; a warning when it matters.
void CheckQuadrature(const Problem& pr, const Built& b, const FitState& best,
                     PopulationFit* fit) {
  const std::vector<double>& p = best.p;
  double total = 0.0;
  std::vector<std::string> inexact;
  for (int i = 0; i < pr.model.NumObservers(); ++i) {
    const int qi = std::max(best.rules[i].q, pr.q);
    const int other = qi < 25 ? std::min(qi + 4, 25) : 21;
    const double at_q = internal::MarginalLogLik(
        pr.model, i, p.data(), best.rules[i], internal::RuleOf(qi), nullptr);
    const double at_other = internal::MarginalLogLik(
        pr.model, i, p.data(), best.rules[i], internal::RuleOf(other), nullptr);
    total += at_other - at_q;
    if (!(std::fabs(at_other - at_q) < 0.05)) inexact.push_back(b.names[i]);
  }
  fit->quadrature_error = std::isfinite(total) ? std::fabs(total) : kInf;
  if (!(fit->quadrature_error < 0.05) || !inexact.empty()) {
    fit->warnings.push_back(
        "the quadrature may be inaccurate: 4 more nodes per effect change "
        "the log-likelihood by " +
        Num(fit->quadrature_error) +
        (inexact.empty()
             ? std::string(" (raise --quadrature-points)")
             : " (by more than 0.05 for observer(s) " + Join(inexact) +
                   ", whose posteriors no Gauss-Hermite rule "
                   "follows: a very steep spread, or a "
                   "threshold far beyond the tested levels)"));
  }
}

// Warnings about the population fit, and its threshold at each angle.
void AddFitWarnings(const Problem& pr, const Built& b,
                    const std::vector<double>& p, bool singular,
                    PopulationFit* fit) {
  const int nobs = pr.model.NumObservers();
  if (!fit->converged) {
    fit->warnings.push_back(
        "the marginal likelihood's maximisation did not converge (gradient "
        "not ~0)");
  }
  if (singular) {
    fit->warnings.push_back(
        "the observed information matrix is not positive definite: no "
        "standard errors");
  }
  if (nobs < 5) {
    fit->warnings.push_back(
        "only " + std::to_string(nobs) +
        " observers: the between-observer SDs rest on few values, their "
        "intervals are wide and approximate");
  }
  if (AtBound(pr, p, kMuLogKappa)) {
    fit->warnings.push_back(
        "the population kappa is at the edge of its range: the data do not "
        "bracket the thresholds");
  }
  if (AtBound(pr, p, kMuK)) {
    fit->warnings.push_back("the population k is at the edge of its range (" +
                            Num(p[kMuK]) + ")");
  }
  for (int j : {static_cast<int>(kSdLogKappa), static_cast<int>(kSdK)}) {
    const std::string name = j == kSdK ? "k" : "log kappa";
    PopulationEstimate& sd = j == kSdK ? fit->sd_k : fit->sd_log_kappa;
    if (std::fabs(p[j]) < kSdZero) {
      sd.note = std::string("at the boundary 0") +
                (sd.note.empty() ? "" : "; " + sd.note);
      fit->warnings.push_back(
          "the between-observer SD of " + name +
          " is at its boundary 0: the observers do not differ in " + name +
          " beyond what their trials explain (their conditional " + name +
          " is the population's, with an interval of no width)");
    } else if (std::fabs(p[j]) > kMaxSd * (1 - 1e-6)) {
      fit->warnings.push_back("the between-observer SD of " + name +
                              " is at the edge of its range (" + Num(kMaxSd) +
                              ")");
    }
  }
  for (double theta : b.all_angles) {
    const double t =
        TanPowerThreshold(std::exp(p[kMuLogKappa]), p[kMuK], theta);
    fit->theta_deg.push_back(theta);
    fit->threshold.push_back(t);
    if (t > b.x_max) {
      fit->warnings.push_back("population threshold at theta " +
                              FormatNumber(theta) + " (" + Num(t) +
                              ") is above the highest level " + Num(b.x_max));
    } else if (t < b.x_pos_min) {
      fit->warnings.push_back(
          "population threshold at theta " + FormatNumber(theta) + " (" +
          Num(t) + ") is below the lowest positive level " + Num(b.x_pos_min));
    }
  }
}

// Observer i's conditional estimates of kappa, k and their thresholds, with
// intervals of +-z conditional SDs.
PopulationObserver ConditionalObserver(const Problem& pr, const Built& b,
                                       const FitState& best, int i, double z) {
  const std::vector<double>& p = best.p;
  PopulationObserver o;
  o.observer = b.names[i];
  o.n_trials = b.trials[i];
  double m[2], c[2][2];
  internal::ConditionalMoments(
      pr.model, i, p.data(), best.rules[i],
      internal::RuleOf(std::max(best.rules[i].q, pr.q)), m, c);
  double u[2];
  internal::RandomEffects(p.data(), m, u);
  // Cov(u) = L Cov(z) L^T.
  const double sw = std::sin(p[kCorrAngle]), cw = std::cos(p[kCorrAngle]);
  const double l[2][2] = {{p[kSdLogKappa], 0.0}, {p[kSdK] * sw, p[kSdK] * cw}};
  double cu[2][2] = {{0, 0}, {0, 0}};
  for (int r = 0; r < 2; ++r) {
    for (int s = 0; s < 2; ++s) {
      for (int x = 0; x < 2; ++x) {
        for (int y = 0; y < 2; ++y) cu[r][s] += l[r][x] * c[x][y] * l[s][y];
      }
    }
  }
  const double lk = p[kMuLogKappa] + u[0];
  const double kk = p[kMuK] + u[1];
  o.log_kappa_sd = std::sqrt(std::max(cu[0][0], 0.0));
  o.k_sd = std::sqrt(std::max(cu[1][1], 0.0));
  o.kappa.value = Finite(std::exp(lk));
  o.kappa.lo = Finite(std::exp(lk - z * o.log_kappa_sd));
  o.kappa.hi = Finite(std::exp(lk + z * o.log_kappa_sd));
  o.k.value = Finite(kk);
  o.k.lo = Finite(kk - z * o.k_sd);
  o.k.hi = Finite(kk + z * o.k_sd);
  o.kappa.free = o.k.free = true;
  const int bj = pr.model.BetaIndex(i);
  o.beta = std::exp(p[bj]);
  o.beta_at_bound = AtBound(pr, p, bj);
  for (double theta : b.angles[i]) {
    o.theta_deg.push_back(theta);
    o.threshold.push_back(TanPowerThreshold(std::exp(lk), kk, theta));
  }
  if (b.angles[i].size() < 2) {
    o.warnings.push_back("one angle only: its k comes from the population");
  }
  if (o.beta_at_bound && !pr.model.shared_beta) {
    o.warnings.push_back("spread at a bound of its range (" + Num(o.beta) +
                         ")");
  }
  return o;
}

// The likelihood-ratio test of k = k0, with the caveats of its chi^2
// reference.
void TestK(const Problem& pr, const PopulationOptions& options,
           const std::vector<double>& p, const FitState& null_fit,
           PopulationFit* fit) {
  const int nobs = pr.model.NumObservers();
  PopulationTest& t = fit->k_test;
  t.k0 = options.test_k;
  t.loglik_null = null_fit.ll;
  t.statistic = std::max(0.0, 2.0 * (fit->loglik - null_fit.ll));
  t.p_value = Finite(ChiSquaredSurvival(t.statistic));
  if (nobs < 30 && std::fabs(p[kSdK]) >= kSdZero) {
    t.caveats.push_back(
        "only " + std::to_string(nobs) +
        " observers and a between-observer SD of k above 0: the chi^2 "
        "reference treats that SD as known, so p is too small (a z test "
        "where a t test with " +
        std::to_string(nobs - 1) +
        " df belongs; docs/ANALYSIS.md has the measured size)");
  }
  if (SdAtZero(p) || SdAtZero(null_fit.p)) {
    t.caveats.push_back(
        "a between-observer SD is at its boundary 0 in the full or the "
        "k = " +
        FormatNumber(t.k0) +
        " fit: the statistic's null distribution is then not exactly "
        "chi^2 with 1 df");
  }
  if (!fit->converged || !null_fit.converged) {
    t.caveats.push_back("a fit did not converge");
  }
  if (AtBound(pr, p, kMuK)) {
    t.caveats.push_back("the population k is at the edge of its range");
  }
  t.chi2_reliable = t.caveats.empty();
}

}  // namespace

Result<PopulationFit> FitPopulation(const PopulationOptions& options,
                                    const std::vector<ObserverCurves>& data) {
  std::string why;
  RELIEF_CHECK(options.IsValid(&why), why);
  RELIEF_ASSIGN_OR_RETURN(Built b, Build(options, data));
  const Problem& pr = b.pr;
  const int nobs = pr.model.NumObservers();
  PopulationFit fit;
  fit.options = options;
  fit.warnings = b.warnings;
  fit.n_observers = nobs;
  fit.n_trials = b.n_trials;
  fit.x_min = b.x_min;
  fit.x_max = b.x_max;

  const std::vector<std::vector<double>> starts = PopulationStarts(b, options);
  // The searches (starts, the null fit, the profiles' brackets) use a
  // coarse 5 x 5 rule; what is reported is refined with the full rule.
  Problem coarse = pr;
  coarse.q = std::min(5, options.quadrature_points);
  FitState best = MaximumFromStarts(pr, coarse, starts);
  if (!std::isfinite(best.ll)) {
    return Status::Internal(
        "population model: the marginal likelihood is not finite at any "
        "start");
  }
  const Settled settled =
      SettleMaximum(pr, coarse, starts, std::move(best), options);
  if (!settled.settled) {
    fit.warnings.push_back(
        "constrained fits kept finding higher likelihoods than the maximum: "
        "the estimates and intervals may not be the global maximum's");
  }
  fit.converged = settled.best.converged;
  fit.loglik = settled.best.ll;
  SetPopulationEstimates(pr, options, settled, &fit);
  CheckQuadrature(pr, b, settled.best, &fit);
  AddFitWarnings(pr, b, settled.best.p, settled.singular, &fit);
  const double z = boost::math::quantile(boost::math::normal(),
                                         0.5 + 0.5 * options.ci_level);
  for (int i = 0; i < nobs; ++i) {
    PopulationObserver o = ConditionalObserver(pr, b, settled.best, i, z);
    for (const std::string& w : o.warnings) {
      fit.warnings.push_back("observer " + o.observer + ": " + w);
    }
    fit.observers.push_back(std::move(o));
  }
  TestK(pr, options, settled.best.p, settled.null_fit, &fit);
  return fit;
}

std::string PopulationFit::BriefReport() const {
  std::ostringstream s;
  auto est = [](const PopulationEstimate& e) {
    std::string out = Num(e.value);
    if (e.lo || e.hi) out += " [" + Num(e.lo) + ", " + Num(e.hi) + "]";
    return out;
  };
  s << "population model (" << n_observers << " observers, " << n_trials
    << " trials; " << RandomEffectsFormName(options.random_effects)
    << " random effects on log kappa and k, "
    << (options.spread == PopulationSpread::kPerObserver
            ? "a spread per observer"
            : "one shared spread")
    << ", " << options.quadrature_points << "x" << options.quadrature_points
    << "-node adaptive Gauss-Hermite"
    << (options.profile_intervals ? "; profile-likelihood intervals" : "")
    << "):\n";
  s << "  kappa " << est(kappa) << ", k " << est(k)
    << "; between-observer SD of log kappa " << est(sd_log_kappa) << ", of k "
    << est(sd_k);
  if (options.random_effects == RandomEffectsForm::kCorrelated) {
    s << ", correlation " << Num(correlation.value);
  }
  s << "\n  likelihood-ratio test of k = " << FormatNumber(k_test.k0)
    << ": chi^2 " << Num(k_test.statistic) << " (1 df), p "
    << Num(k_test.p_value)
    << (k_test.chi2_reliable ? "" : " (approximate: see the report)") << "\n";
  for (const std::string& w : warnings) s << "  warning: " << w << "\n";
  return s.str();
}

}  // namespace relief::analysis
