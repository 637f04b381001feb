#include "relief/analysis/psychometric_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <sstream>

#include "internal/mle.h"
#include "internal/replicates.h"

namespace relief::analysis {
namespace {

using internal::MleProblem;
using internal::MleResult;

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

std::optional<double> Finite(double v) {
  if (std::isfinite(v)) return v;
  return std::nullopt;
}

// Psi of every observation of one or more curves under one model.
// Parameter layout: [location..., log beta, guess, lapse, (rho)] where the
// locations are the curves' thresholds (their logs for weibull), or
// [log kappa, k] for tanpower.
class PsyModel : public internal::ProbabilityModel {
 public:
  PsyModel(Family family, ThetaModel layout, int num_curves,
           std::vector<double> log_tan, bool has_rho)
      : family_(family),
        layout_(layout),
        num_loc_(layout == ThetaModel::kTanPower ? 2 : num_curves),
        log_tan_(std::move(log_tan)),
        has_rho_(has_rho) {}

  void AddObservation(double x, int curve) {
    x_.push_back(x);
    curve_.push_back(curve);
  }

  int num_parameters() const override { return num_loc_ + 3 + has_rho_; }
  int num_loc() const { return num_loc_; }
  int spread() const { return num_loc_; }
  int guess() const { return num_loc_ + 1; }
  int lapse() const { return num_loc_ + 2; }
  int rho() const { return has_rho_ ? num_loc_ + 3 : -1; }
  int curve_of(int i) const { return curve_[i]; }
  double x_of(int i) const { return x_[i]; }
  Family family() const { return family_; }
  ThetaModel layout() const { return layout_; }

  // Threshold of curve c; dt (num_loc values) gets its gradient.
  double Threshold(const double* p, int c, double* dt) const {
    if (dt) std::fill(dt, dt + num_loc_, 0.0);
    if (layout_ == ThetaModel::kTanPower) {
      const double t = std::exp(p[0] - p[1] * log_tan_[c]);
      if (dt) {
        dt[0] = t;
        dt[1] = -t * log_tan_[c];
      }
      return t;
    }
    if (family_ == Family::kWeibull) {
      const double t = std::exp(p[c]);
      if (dt) dt[c] = t;
      return t;
    }
    if (dt) dt[c] = 1.0;
    return p[c];
  }

  double PsiAt(const double* p, int c, double x, double* grad) const {
    double dt[64];
    std::vector<double> dt_big;
    double* dtp = dt;
    if (num_loc_ > 64) {
      dt_big.resize(num_loc_);
      dtp = dt_big.data();
    }
    const double t = Threshold(p, c, grad ? dtp : nullptr);
    const double beta = std::exp(p[spread()]);
    const double g = p[guess()];
    const double l = p[lapse()];
    const SigmoidAtThreshold e = EvaluateAtThreshold(family_, x, t, beta);
    const double scale = 1.0 - g - l;
    if (grad) {
      std::fill(grad, grad + num_parameters(), 0.0);
      for (int j = 0; j < num_loc_; ++j) {
        grad[j] = scale * e.df_dthreshold * dtp[j];
      }
      grad[spread()] = scale * e.df_dbeta * beta;
      grad[guess()] = 1.0 - e.f;
      grad[lapse()] = -e.f;
    }
    return g + scale * e.f;
  }

  double Psi(const double* p, int i, double* grad) const override {
    return PsiAt(p, curve_[i], x_[i], grad);
  }

 private:
  Family family_;
  ThetaModel layout_;
  int num_loc_;
  std::vector<double> log_tan_;
  bool has_rho_;
  std::vector<double> x_;
  std::vector<int> curve_;
};

// Per-curve quantities: threshold, slope, alpha, beta, guess, lapse, rho,
// then one threshold per criterion.
constexpr int kQThreshold = 0, kQSlope = 1, kQAlpha = 2, kQBeta = 3,
              kQGuess = 4, kQLapse = 5, kQRho = 6, kQCriteria = 7;

// One Ceres problem of a model: all curves for shared and tanpower, one
// curve for each part of the independent model.
struct Part {
  std::unique_ptr<PsyModel> model;
  MleProblem problem;
  std::vector<int> curves;  // indices into the input curves
  MleResult result;
  std::vector<char> use;    // parameters in the covariance
  std::vector<double> cov;  // P x P, valid if cov_ok
  bool cov_ok = false;
  int num_quantities = 0;
};

int QuantitiesPerCurve(const PsychometricFitOptions& o) {
  return kQCriteria + static_cast<int>(o.criteria.size());
}

// The quantities of a part at parameters p, concatenated over its curves,
// then kappa and k for tanpower.
std::vector<double> Quantities(const PsychometricFitOptions& o,
                               const PsyModel& m, int num_curves,
                               const std::vector<double>& p) {
  const int per = QuantitiesPerCurve(o);
  std::vector<double> q;
  q.reserve(per * num_curves + 2);
  for (int c = 0; c < num_curves; ++c) {
    const double t = m.Threshold(p.data(), c, nullptr);
    const double beta = std::exp(p[m.spread()]);
    const double alpha = AlphaForThreshold(o.family, t, beta);
    q.push_back(t);
    q.push_back(SlopeAtThreshold(o.family, alpha, beta));
    q.push_back(alpha);
    q.push_back(beta);
    q.push_back(p[m.guess()]);
    q.push_back(p[m.lapse()]);
    q.push_back(m.rho() >= 0 ? p[m.rho()] : 0.0);
    for (double crit : o.criteria) {
      q.push_back(ThresholdAt(o.family, alpha, beta, crit));
    }
  }
  if (m.layout() == ThetaModel::kTanPower) {
    q.push_back(std::exp(p[0]));
    q.push_back(p[1]);
  }
  return q;
}

// Delta-method standard errors of the quantities.
std::vector<std::optional<double>> QuantitySe(const PsychometricFitOptions& o,
                                              const Part& part) {
  const std::vector<double>& p = part.result.p;
  const int np = static_cast<int>(p.size());
  const int nc = static_cast<int>(part.curves.size());
  const std::vector<double> q0 = Quantities(o, *part.model, nc, p);
  std::vector<std::optional<double>> se(q0.size());
  if (!part.cov_ok) return se;
  std::vector<std::vector<double>> jac(np);
  for (int j = 0; j < np; ++j) {
    if (!part.use[j]) continue;
    const double h = 1e-6 * std::max(std::fabs(p[j]), 1e-2);
    std::vector<double> a = p;
    std::vector<double> b = p;
    a[j] += h;
    b[j] -= h;
    const std::vector<double> qa = Quantities(o, *part.model, nc, a);
    const std::vector<double> qb = Quantities(o, *part.model, nc, b);
    jac[j].resize(q0.size());
    for (size_t r = 0; r < q0.size(); ++r) {
      jac[j][r] = (qa[r] - qb[r]) / (2 * h);
    }
  }
  for (size_t r = 0; r < q0.size(); ++r) {
    double v = 0.0;
    for (int a = 0; a < np; ++a) {
      if (!part.use[a]) continue;
      for (int b = 0; b < np; ++b) {
        if (!part.use[b]) continue;
        v += jac[a][r] * part.cov[a * np + b] * jac[b][r];
      }
    }
    if (std::isfinite(v) && v >= 0) se[r] = std::sqrt(v);
  }
  return se;
}

double CurveLogLik(const Part& part, const std::vector<double>& p, int local,
                   double* saturated) {
  const MleProblem& pr = part.problem;
  const double rho = part.model->rho() >= 0 ? p[part.model->rho()] : 0.0;
  double ll = 0.0;
  double sat = 0.0;
  for (size_t i = 0; i < pr.n.size(); ++i) {
    if (part.model->curve_of(static_cast<int>(i)) != local || pr.n[i] == 0) {
      continue;
    }
    const double psi = part.model->Psi(p.data(), static_cast<int>(i), nullptr);
    ll += internal::ObservationLogLik(pr.n[i], pr.k[i], psi, rho);
    sat += internal::ObservationLogLik(
        pr.n[i], pr.k[i], static_cast<double>(pr.k[i]) / pr.n[i], 0.0);
  }
  if (saturated) *saturated = sat;
  return ll;
}

double Deviance(const MleProblem& problem, const std::vector<double>& p) {
  return 2.0 * (internal::SaturatedLogLikelihood(problem) -
                internal::LogLikelihood(problem, p));
}

struct Bounds {
  double loc_lo, loc_hi;        // threshold, or log threshold for weibull
  double spread_lo, spread_hi;  // log beta
  double logk_lo, logk_hi;      // log kappa
  bool positive_x = false;
  double xmin = 0, xmax = 1;
};

Bounds MakeBounds(const PsychometricFitOptions& o,
                  const std::vector<CurveData>& curves) {
  Bounds b;
  double xmin = kInf, xmax = -kInf, pmin = kInf, pmax = -kInf;
  for (const CurveData& c : curves) {
    for (const BinomialPoint& pt : c.points) {
      if (pt.n == 0) continue;
      xmin = std::min(xmin, pt.x);
      xmax = std::max(xmax, pt.x);
      if (pt.x > 0) {
        pmin = std::min(pmin, pt.x);
        pmax = std::max(pmax, pt.x);
      }
    }
  }
  if (!std::isfinite(xmin)) xmin = xmax = 0.0;
  double span = xmax - xmin;
  if (!(span > 0)) span = std::max(std::fabs(xmax), 1.0);
  b.xmin = xmin;
  b.xmax = xmax;
  b.positive_x = std::isfinite(pmin);
  if (!b.positive_x) pmin = pmax = 1.0;
  if (o.family == Family::kWeibull) {
    b.loc_lo = std::log(pmin) - std::log(1000.0);
    b.loc_hi = std::log(pmax) + std::log(1000.0);
    b.spread_lo = std::log(0.05);
    b.spread_hi = std::log(100.0);
  } else {
    b.loc_lo = xmin - 10 * span;
    b.loc_hi = xmax + 10 * span;
    b.spread_lo = std::log(1e-4 * span);
    b.spread_hi = std::log(1e2 * span);
  }
  b.logk_lo = std::log(pmin) - std::log(1e4);
  b.logk_hi = std::log(pmax) + std::log(1e4);
  return b;
}

void SetRateParameters(const PsychometricFitOptions& o, const PsyModel& m,
                       MleProblem* pr, std::vector<double>* start) {
  const int g = m.guess(), l = m.lapse();
  pr->fixed[g] = !o.guess.free;
  pr->fixed[l] = !o.lapse.free;
  pr->lower[g] = o.guess.free ? o.guess.lower : o.guess.value;
  pr->upper[g] = o.guess.free ? o.guess.upper : o.guess.value;
  pr->lower[l] = o.lapse.free ? o.lapse.lower : o.lapse.value;
  pr->upper[l] = o.lapse.free ? o.lapse.upper : o.lapse.value;
  (*start)[g] = o.guess.free
                    ? std::clamp(o.guess.value, o.guess.lower, o.guess.upper)
                    : o.guess.value;
  (*start)[l] = o.lapse.free ? std::clamp(0.01, o.lapse.lower, o.lapse.upper)
                             : o.lapse.value;
  if (m.rho() >= 0) {
    pr->fixed[m.rho()] = 0;
    pr->lower[m.rho()] = 0.0;
    pr->upper[m.rho()] = o.rho_max;
    (*start)[m.rho()] = 0.0;
  }
}

// Builds a part over the given curves (indices into `curves`).
std::unique_ptr<Part> MakePart(const PsychometricFitOptions& o,
                               ThetaModel layout,
                               const std::vector<CurveData>& curves,
                               const std::vector<int>& which, const Bounds& b) {
  auto part = std::make_unique<Part>();
  std::vector<double> log_tan;
  for (int c : which) {
    const double th = curves[c].theta_deg.value_or(45.0) * M_PI / 180.0;
    log_tan.push_back(std::log(std::tan(th)));
  }
  part->curves = which;
  part->model = std::make_unique<PsyModel>(o.family, layout,
                                           static_cast<int>(which.size()),
                                           log_tan, o.beta_binomial);
  for (size_t c = 0; c < which.size(); ++c) {
    for (const BinomialPoint& pt : curves[which[c]].points) {
      part->model->AddObservation(pt.x, static_cast<int>(c));
      part->problem.n.push_back(pt.n);
      part->problem.k.push_back(pt.k);
    }
  }
  const PsyModel& m = *part->model;
  const int np = m.num_parameters();
  MleProblem& pr = part->problem;
  pr.model = part->model.get();
  pr.rho_index = m.rho();
  pr.lower.assign(np, -kInf);
  pr.upper.assign(np, kInf);
  pr.fixed.assign(np, 0);
  std::vector<double> unused(np, 0.0);
  SetRateParameters(o, m, &pr, &unused);
  if (layout == ThetaModel::kTanPower) {
    pr.lower[0] = b.logk_lo;
    pr.upper[0] = b.logk_hi;
    pr.lower[1] = -20.0;
    pr.upper[1] = 20.0;
  } else {
    for (int j = 0; j < m.num_loc(); ++j) {
      pr.lower[j] = b.loc_lo;
      pr.upper[j] = b.loc_hi;
    }
  }
  pr.lower[m.spread()] = b.spread_lo;
  pr.upper[m.spread()] = b.spread_hi;
  return part;
}

std::vector<double> DefaultStart(const PsychometricFitOptions& o,
                                 const PsyModel& m) {
  std::vector<double> start(m.num_parameters(), 0.0);
  MleProblem scratch;
  scratch.lower.resize(start.size());
  scratch.upper.resize(start.size());
  scratch.fixed.resize(start.size());
  SetRateParameters(o, m, &scratch, &start);
  return start;
}

// Coarse grid over (location, log beta) for a one-curve part, rates at
// their starting values; the best point.
std::vector<double> GridStart(const PsychometricFitOptions& o,
                              const PsyModel& m, const MleProblem& problem,
                              const Bounds& b) {
  std::vector<double> p = DefaultStart(o, m);
  const double span =
      b.xmax - b.xmin > 0 ? b.xmax - b.xmin : std::max(std::fabs(b.xmax), 1.0);
  std::vector<double> locs;
  std::vector<double> spreads;
  constexpr int kLoc = 21;
  constexpr int kSpread = 12;
  for (int i = 0; i < kLoc; ++i) {
    const double f = static_cast<double>(i) / (kLoc - 1);
    if (o.family == Family::kWeibull) {
      const double lo = std::log(b.positive_x ? std::max(b.xmin, 1e-300) : 1.0);
      const double l0 = b.xmin > 0 ? lo : b.loc_lo + std::log(1000.0) - 0.7;
      const double l1 = b.loc_hi - std::log(1000.0) + 0.7;
      locs.push_back(l0 - 0.7 + f * (l1 - l0 + 0.7));
    } else {
      locs.push_back(b.xmin - 0.5 * span + f * 2.0 * span);
    }
  }
  for (int i = 0; i < kSpread; ++i) {
    const double f = static_cast<double>(i) / (kSpread - 1);
    if (o.family == Family::kWeibull) {
      spreads.push_back(std::log(0.5) + f * (std::log(20.0) - std::log(0.5)));
    } else {
      spreads.push_back(std::log(span / 100) + f * std::log(200.0));
    }
  }
  double best = -kInf;
  std::vector<double> best_p = p;
  for (double loc : locs) {
    for (double s : spreads) {
      p[0] = std::clamp(loc, problem.lower[0], problem.upper[0]);
      p[m.spread()] = s;
      const double ll = internal::LogLikelihood(problem, p);
      if (ll > best) {
        best = ll;
        best_p = p;
      }
    }
  }
  return best_p;
}

std::string ParameterName(const PsyModel& m, int j) {
  if (j == m.spread()) return "beta";
  if (j == m.guess()) return "guess";
  if (j == m.lapse()) return "lapse";
  if (j == m.rho()) return "rho";
  if (m.layout() == ThetaModel::kTanPower) return j == 0 ? "kappa" : "k";
  return "threshold";
}

// Fits a part from the given starts (the best is kept) and its covariance.
void Solve(const PsychometricFitOptions& o, Part* part,
           const std::vector<std::vector<double>>& starts) {
  bool have = false;
  for (const std::vector<double>& s : starts) {
    MleResult r = internal::Maximize(part->problem, s, o.max_iterations);
    if (!have || (r.converged && !part->result.converged) ||
        (r.converged == part->result.converged &&
         r.loglik > part->result.loglik)) {
      part->result = std::move(r);
      have = true;
    }
  }
  const int np = part->model->num_parameters();
  part->use.assign(np, 0);
  for (int j = 0; j < np; ++j) {
    part->use[j] = !part->problem.fixed[j] && !part->result.at_bound[j];
  }
  part->cov_ok = internal::Covariance(part->problem, part->result.p, part->use,
                                      &part->cov);
}

std::vector<std::string> DataWarnings(const CurveData& c, int* n_trials,
                                      int* n_levels) {
  std::vector<std::string> w;
  std::map<double, std::pair<int, int>> by_x;
  int n = 0;
  for (const BinomialPoint& p : c.points) {
    if (p.n == 0) continue;
    by_x[p.x].first += p.n;
    by_x[p.x].second += p.k;
    n += p.n;
  }
  *n_trials = n;
  *n_levels = static_cast<int>(by_x.size());
  if (n == 0) {
    w.push_back("no trials: nothing to fit");
    return w;
  }
  if (by_x.size() == 1) {
    w.push_back(
        "single stimulus level: threshold and spread are not identified "
        "(values at their bounds, standard errors undefined)");
  }
  bool all_zero = true, all_n = true, binary = true, monotone = true;
  double last = -1;
  for (const auto& [x, nk] : by_x) {
    if (nk.second != 0) all_zero = false;
    if (nk.second != nk.first) all_n = false;
    const double prop = static_cast<double>(nk.second) / nk.first;
    if (nk.second != 0 && nk.second != nk.first) binary = false;
    if (prop < last) monotone = false;
    last = prop;
  }
  if (all_zero || all_n) {
    w.push_back(std::string("constant responses (every trial ") +
                (all_zero ? "no" : "yes") + "): the curve is not identified");
  } else if (binary && monotone) {
    w.push_back(
        "complete separation (proportions jump from 0 to 1): the spread runs "
        "to its bound and the threshold is only bracketed");
  }
  return w;
}

Estimate MakeEstimate(double value, std::optional<double> se, bool free) {
  Estimate e;
  e.value = Finite(value);
  e.free = free;
  if (free && e.value) e.se = se;
  return e;
}

struct Replicate {
  bool ok = false;
  std::vector<double> q;                    // concatenated over parts
  std::vector<std::vector<double>> params;  // per part
  double deviance = 0.0;
};

// Draws counts from the fitted probabilities of a part.
void Simulate(const Part& part, std::mt19937_64& rng, MleProblem* out) {
  const std::vector<double>& p = part.result.p;
  const double rho = part.model->rho() >= 0 ? p[part.model->rho()] : 0.0;
  *out = part.problem;
  for (size_t i = 0; i < out->n.size(); ++i) {
    const int n = out->n[i];
    if (n == 0) continue;
    double psi = std::clamp(
        part.model->Psi(p.data(), static_cast<int>(i), nullptr), 0.0, 1.0);
    if (rho > 0 && psi > 0 && psi < 1) {
      std::gamma_distribution<double> ga(psi * (1 - rho) / rho, 1.0);
      std::gamma_distribution<double> gb((1 - psi) * (1 - rho) / rho, 1.0);
      const double a = ga(rng), bb = gb(rng);
      psi = a + bb > 0 ? a / (a + bb) : psi;
    }
    std::binomial_distribution<int> bin(n, psi);
    out->k[i] = bin(rng);
  }
}

class ModelBuilder {
 public:
  ModelBuilder(const PsychometricFitOptions& o,
               const std::vector<CurveData>& curves, const Bounds& b)
      : o_(o), curves_(curves), b_(b) {}

  // Fits the model's parts; starts from the independent fits for the
  // models across angle.
  void Fit(ThetaModel model, const std::vector<int>& usable,
           const std::vector<std::unique_ptr<Part>>* independent) {
    model_ = model;
    if (model == ThetaModel::kIndependent) {
      for (int c : usable) {
        auto part = MakePart(o_, model, curves_, {c}, b_);
        Solve(o_, part.get(), {GridStart(o_, *part->model, part->problem, b_)});
        parts_.push_back(std::move(part));
      }
      return;
    }
    auto part = MakePart(o_, model, curves_, usable, b_);
    const PsyModel& m = *part->model;
    std::vector<double> start = DefaultStart(o_, m);
    // From the independent fits: thresholds, mean log spread, mean rates.
    std::vector<double> t;
    double spread = 0, g = 0, l = 0;
    for (const auto& ip : *independent) {
      const std::vector<double>& q = ip->result.p;
      t.push_back(ip->model->Threshold(q.data(), 0, nullptr));
      spread += q[ip->model->spread()];
      g += q[ip->model->guess()];
      l += q[ip->model->lapse()];
    }
    const double nc = static_cast<double>(independent->size());
    start[m.spread()] = spread / nc;
    if (o_.guess.free) start[m.guess()] = g / nc;
    if (o_.lapse.free) start[m.lapse()] = l / nc;
    std::vector<std::vector<double>> starts;
    if (model == ThetaModel::kShared) {
      for (size_t c = 0; c < t.size(); ++c) {
        start[c] = o_.family == Family::kWeibull
                       ? std::log(std::max(t[c], 1e-300))
                       : t[c];
      }
      starts.push_back(start);
    } else {
      // log t = log kappa - k log tan(theta): least squares over the
      // independent thresholds that are positive, then k = 1 as a second
      // start.
      double sx = 0, sy = 0, sxx = 0, sxy = 0;
      int m_pos = 0;
      for (size_t c = 0; c < t.size(); ++c) {
        if (!(t[c] > 0)) continue;
        const double th = *curves_[usable[c]].theta_deg * M_PI / 180.0;
        const double xv = std::log(std::tan(th));
        const double yv = std::log(t[c]);
        sx += xv;
        sy += yv;
        sxx += xv * xv;
        sxy += xv * yv;
        ++m_pos;
      }
      double k = 1.0;
      double logk = std::log(std::max(b_.xmax, 1e-6) / 2);
      if (m_pos >= 2 && sxx * m_pos - sx * sx > 1e-12) {
        const double slope = (m_pos * sxy - sx * sy) / (m_pos * sxx - sx * sx);
        k = std::clamp(-slope, -10.0, 10.0);
        logk = (sy + k * sx) / m_pos;
      } else if (m_pos >= 1) {
        logk = (sy + sx) / m_pos;
      }
      start[0] = logk;
      start[1] = k;
      starts.push_back(start);
      std::vector<double> unit = start;
      unit[1] = 1.0;
      if (m_pos >= 1) unit[0] = (sy + sx) / m_pos;
      starts.push_back(unit);
    }
    // The independent spreads can be far off (a curve whose threshold falls
    // between two levels fits a step): add starts over a range of spreads.
    const size_t base_starts = starts.size();
    for (size_t s = 0; s < base_starts; ++s) {
      for (int i = 0; i < 5; ++i) {
        std::vector<double> alt = starts[s];
        const double lo = part->problem.lower[m.spread()];
        const double hi = part->problem.upper[m.spread()];
        // From 1/50 of the level span up to the span (weibull: shape 1..10).
        alt[m.spread()] =
            o_.family == Family::kWeibull
                ? std::log(1.0) + i * (std::log(10.0) / 4)
                : std::clamp(lo + std::log(2.0) + (hi - lo) * (0.35 + 0.07 * i),
                             lo, hi);
        starts.push_back(alt);
      }
    }
    Solve(o_, part.get(), starts);
    retry_starts_ = starts;
    parts_.push_back(std::move(part));
  }

  const std::vector<std::unique_ptr<Part>>& parts() const { return parts_; }

  std::vector<Replicate> Bootstrap() const {
    std::vector<Replicate> reps(o_.bootstrap);
    const std::uint64_t stream =
        internal::Mix64(o_.stream) ^ static_cast<std::uint64_t>(model_);
    internal::ParallelFor(o_.bootstrap, o_.threads, [&](int bi) {
      std::mt19937_64 rng(internal::ReplicateSeed(o_.seed, stream, bi));
      Replicate& rep = reps[bi];
      rep.ok = true;
      for (const auto& part : parts_) {
        MleProblem sim;
        Simulate(*part, rng, &sim);
        std::vector<std::vector<double>> starts = {part->result.p};
        MleResult best;
        bool have = false;
        auto attempt = [&](const std::vector<double>& s) {
          MleResult r = internal::Maximize(sim, s, o_.max_iterations);
          if (!have || (r.converged && r.loglik > best.loglik) ||
              (!best.converged && r.converged)) {
            best = std::move(r);
            have = true;
          }
        };
        for (const auto& s : starts) attempt(s);
        if (!best.converged && model_ == ThetaModel::kIndependent) {
          attempt(GridStart(o_, *part->model, sim, b_));
        }
        // The other starts of the original fit, only when needed.
        for (size_t s = 0; !best.converged && s < retry_starts_.size(); ++s) {
          attempt(retry_starts_[s]);
        }
        if (!best.converged) {
          rep.ok = false;
          return;
        }
        const std::vector<double> q = Quantities(
            o_, *part->model, static_cast<int>(part->curves.size()), best.p);
        rep.deviance += Deviance(sim, best.p);
        rep.q.insert(rep.q.end(), q.begin(), q.end());
        rep.params.push_back(best.p);
      }
    });
    return reps;
  }

 private:
  const PsychometricFitOptions& o_;
  const std::vector<CurveData>& curves_;
  const Bounds& b_;
  ThetaModel model_ = ThetaModel::kIndependent;
  std::vector<std::unique_ptr<Part>> parts_;
  std::vector<std::vector<double>> retry_starts_;  // shared and tanpower
};

void FillBand(const PsychometricFitOptions& o, const Part& part, int local,
              const CurveData& data, const std::vector<Replicate>& reps,
              int part_index, CurveFit* fit) {
  double lo = kInf, hi = -kInf;
  for (const BinomialPoint& p : data.points) {
    if (p.n == 0) continue;
    lo = std::min(lo, p.x);
    hi = std::max(hi, p.x);
  }
  if (!std::isfinite(lo)) return;
  const double pad =
      hi > lo ? 0.05 * (hi - lo) : std::max(0.1 * std::fabs(hi), 0.1);
  lo -= pad;
  hi += pad;
  if (o.family == Family::kWeibull) lo = std::max(lo, 0.0);
  const int np = part.model->num_parameters();
  const double z = internal::NormalQuantile(0.5 + 0.5 * o.ci_level);
  std::vector<double> grad(np);
  const int m = std::max(o.band_points, 2);
  for (int i = 0; i < m; ++i) {
    const double x = lo + (hi - lo) * i / (m - 1);
    const double psi =
        part.model->PsiAt(part.result.p.data(), local, x, grad.data());
    fit->band_x.push_back(x);
    fit->band_psi.push_back(psi);
    double blo = psi, bhi = psi;
    std::vector<double> values;
    for (const Replicate& r : reps) {
      if (!r.ok) continue;
      values.push_back(
          part.model->PsiAt(r.params[part_index].data(), local, x, nullptr));
    }
    if (!values.empty()) {
      blo = internal::Quantile(values, 0.5 - 0.5 * o.ci_level).value_or(psi);
      bhi = internal::Quantile(values, 0.5 + 0.5 * o.ci_level).value_or(psi);
    } else if (part.cov_ok) {
      double v = 0;
      for (int a = 0; a < np; ++a) {
        for (int b = 0; b < np; ++b)
          v += grad[a] * part.cov[a * np + b] * grad[b];
      }
      if (std::isfinite(v) && v > 0) {
        blo = std::clamp(psi - z * std::sqrt(v), 0.0, 1.0);
        bhi = std::clamp(psi + z * std::sqrt(v), 0.0, 1.0);
      }
    }
    fit->band_lo.push_back(blo);
    fit->band_hi.push_back(bhi);
  }
}

ModelFit Report(const PsychometricFitOptions& o, ThetaModel model,
                const ModelBuilder& builder,
                const std::vector<CurveData>& curves,
                const std::vector<std::vector<std::string>>& data_warnings) {
  ModelFit fit;
  fit.model = model;
  fit.fitted = true;
  fit.converged = true;
  const int per = QuantitiesPerCurve(o);
  std::vector<Replicate> reps;
  if (o.bootstrap > 0) reps = builder.Bootstrap();
  int ok = 0;
  for (const Replicate& r : reps) ok += r.ok;
  fit.bootstrap_ok = ok;
  if (o.bootstrap > 0 && ok < o.bootstrap) {
    fit.warnings.push_back(std::to_string(o.bootstrap - ok) + " of " +
                           std::to_string(o.bootstrap) +
                           " bootstrap refits did not converge and were left "
                           "out");
  }
  double sat = 0.0;
  int offset = 0;  // into the concatenated replicate quantities
  for (size_t pi = 0; pi < builder.parts().size(); ++pi) {
    const Part& part = *builder.parts()[pi];
    const PsyModel& m = *part.model;
    const std::vector<double> q =
        Quantities(o, m, static_cast<int>(part.curves.size()), part.result.p);
    const std::vector<std::optional<double>> se = QuantitySe(o, part);
    auto interval = [&](int index, Estimate* e) {
      if (ok == 0 || !e->free) return;
      std::vector<double> v;
      for (const Replicate& r : reps) {
        if (r.ok) v.push_back(r.q[offset + index]);
      }
      e->lo = internal::Quantile(v, 0.5 - 0.5 * o.ci_level);
      e->hi = internal::Quantile(v, 0.5 + 0.5 * o.ci_level);
    };
    std::vector<std::string> part_warnings;
    if (!part.result.converged) {
      fit.converged = false;
      part_warnings.push_back("fit did not converge: " + part.result.message);
    }
    if (part.result.ridge) {
      part_warnings.push_back(
          "the likelihood keeps rising toward an asymptote (a flat ridge, as "
          "with separated data): estimates are points on it");
    }
    for (int j = 0; j < m.num_parameters(); ++j) {
      if (part.result.at_bound[j]) {
        part_warnings.push_back(
            ParameterName(m, j) +
            " at its bound; its standard error is undefined and the others "
            "are conditional on it");
      }
    }
    if (!part.cov_ok) {
      part_warnings.push_back(
          "observed information not positive definite: standard errors "
          "undefined");
    }
    const bool loc_free = true;
    const bool spread_free = !part.result.at_bound[m.spread()];
    for (size_t c = 0; c < part.curves.size(); ++c) {
      const int ci = part.curves[c];
      const int base = static_cast<int>(c) * per;
      CurveFit cf;
      cf.theta_deg = curves[ci].theta_deg;
      cf.warnings = data_warnings[ci];
      cf.warnings.insert(cf.warnings.end(), part_warnings.begin(),
                         part_warnings.end());
      const bool loc_ok =
          m.layout() == ThetaModel::kTanPower
              ? !(part.result.at_bound[0] || part.result.at_bound[1])
              : !part.result.at_bound[c];
      auto est = [&](int index, bool free) {
        Estimate e = MakeEstimate(q[base + index], se[base + index], free);
        interval(base + index, &e);
        return e;
      };
      cf.threshold = est(kQThreshold, loc_free && loc_ok);
      cf.slope = est(kQSlope, loc_ok && spread_free);
      cf.alpha = est(kQAlpha, loc_ok && spread_free);
      cf.beta = est(kQBeta, spread_free);
      cf.guess = est(kQGuess, o.guess.free && !part.result.at_bound[m.guess()]);
      cf.lapse = est(kQLapse, o.lapse.free && !part.result.at_bound[m.lapse()]);
      if (o.beta_binomial) {
        cf.rho = est(kQRho, !part.result.at_bound[m.rho()]);
      }
      for (size_t k = 0; k < o.criteria.size(); ++k) {
        cf.thresholds_at.emplace_back(
            o.criteria[k],
            est(kQCriteria + static_cast<int>(k), loc_ok && spread_free));
      }
      double csat = 0.0;
      cf.loglik = CurveLogLik(part, part.result.p, static_cast<int>(c), &csat);
      cf.deviance = std::max(0.0, 2.0 * (csat - cf.loglik));
      DataWarnings(curves[ci], &cf.n_trials, &cf.n_levels);
      FillBand(o, part, static_cast<int>(c), curves[ci], reps,
               static_cast<int>(pi), &cf);
      fit.curves.push_back(std::move(cf));
    }
    if (m.layout() == ThetaModel::kTanPower) {
      const int base = static_cast<int>(part.curves.size()) * per;
      fit.kappa = MakeEstimate(q[base], se[base], !part.result.at_bound[0]);
      fit.k = MakeEstimate(q[base + 1], se[base + 1], !part.result.at_bound[1]);
      interval(base, &fit.kappa);
      interval(base + 1, &fit.k);
    }
    offset += static_cast<int>(q.size());
    fit.loglik += part.result.loglik;
    sat += internal::SaturatedLogLikelihood(part.problem);
    for (int j = 0; j < m.num_parameters(); ++j) {
      fit.num_free_parameters += !part.problem.fixed[j];
    }
    for (int n : part.problem.n) fit.num_observations += n > 0;
  }
  fit.deviance = std::max(0.0, 2.0 * (sat - fit.loglik));
  fit.aic = 2.0 * fit.num_free_parameters - 2.0 * fit.loglik;
  fit.deviance_df = fit.num_observations - fit.num_free_parameters;
  if (fit.deviance_df > 0) {
    fit.deviance_p_chi2 =
        Finite(internal::ChiSquaredSurvival(fit.deviance, fit.deviance_df));
  }
  if (ok > 0) {
    int exceed = 0;
    for (const Replicate& r : reps) {
      if (r.ok && r.deviance >= fit.deviance - 1e-9) ++exceed;
    }
    fit.deviance_p_mc = (1.0 + exceed) / (1.0 + ok);
  }
  return fit;
}

}  // namespace

std::string_view ThetaModelName(ThetaModel model) {
  switch (model) {
    case ThetaModel::kIndependent:
      return "independent";
    case ThetaModel::kShared:
      return "shared";
    case ThetaModel::kTanPower:
      return "tanpower";
  }
  return "independent";
}

std::optional<ThetaModel> ParseThetaModel(std::string_view name) {
  for (ThetaModel m :
       {ThetaModel::kIndependent, ThetaModel::kShared, ThetaModel::kTanPower}) {
    if (ThetaModelName(m) == name) return m;
  }
  return std::nullopt;
}

bool PsychometricFitOptions::IsValid(std::string* why) const {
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
  if (beta_binomial && !(rho_max > 0 && rho_max < 1)) {
    return fail("rho_max must be in (0, 1)");
  }
  if (models.empty()) return fail("no model to fit");
  if (bootstrap < 0) return fail("bootstrap must be >= 0");
  if (threads < 0) return fail("threads must be >= 0");
  if (!(ci_level > 0 && ci_level < 1))
    return fail("ci level must be in (0, 1)");
  for (double c : criteria) {
    if (!(c > 0 && c < 1)) return fail("criteria must be in (0, 1)");
  }
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (band_points < 2) return fail("band_points must be >= 2");
  return true;
}

const ModelFit* PsychometricSummary::Find(ThetaModel model) const {
  for (const ModelFit& m : models) {
    if (m.model == model) return &m;
  }
  return nullptr;
}

std::string PsychometricSummary::BriefReport() const {
  std::ostringstream s;
  for (const ModelFit& m : models) {
    s << ThetaModelName(m.model) << ": ";
    if (!m.fitted) {
      s << "not fitted\n";
      continue;
    }
    s << "loglik " << Format("%.6g", m.loglik) << ", deviance "
      << Format("%.6g", m.deviance) << " (df " << m.deviance_df << "), AIC "
      << Format("%.6g", m.aic);
    if (m.k.value) s << ", k " << Format("%.4g", *m.k.value);
    s << "\n";
    for (const CurveFit& c : m.curves) {
      s << "  theta " << (c.theta_deg ? Format("%g", *c.theta_deg) : "n/a")
        << ": threshold "
        << (c.threshold.value ? Format("%.6g", *c.threshold.value) : "n/a")
        << " (se " << (c.threshold.se ? Format("%.3g", *c.threshold.se) : "n/a")
        << ")\n";
    }
  }
  for (const ModelComparison& c : comparisons) {
    s << ThetaModelName(c.reduced) << " vs " << ThetaModelName(c.full)
      << ": LR " << Format("%.6g", c.statistic) << ", df " << c.df << ", p "
      << (c.p_value ? Format("%.4g", *c.p_value) : "n/a") << "\n";
  }
  return s.str();
}

PsychometricSummary FitPsychometric(const PsychometricFitOptions& options,
                                    const std::vector<CurveData>& curves) {
  PsychometricSummary out;
  const Bounds bounds = MakeBounds(options, curves);
  std::vector<std::vector<std::string>> data_warnings(curves.size());
  std::vector<int> usable;
  bool all_theta = !curves.empty();
  bool tan_ok = true;
  for (size_t c = 0; c < curves.size(); ++c) {
    int n = 0, levels = 0;
    data_warnings[c] = DataWarnings(curves[c], &n, &levels);
    if (n > 0) usable.push_back(static_cast<int>(c));
    if (!curves[c].theta_deg) {
      all_theta = false;
    } else if (!(*curves[c].theta_deg > 0 && *curves[c].theta_deg < 90)) {
      tan_ok = false;
    }
  }
  if (usable.empty()) out.warnings.push_back("no trials in any curve");
  ModelBuilder independent(options, curves, bounds);
  independent.Fit(ThetaModel::kIndependent, usable, nullptr);
  for (ThetaModel model : options.models) {
    ModelFit fit;
    fit.model = model;
    if (usable.empty()) {
      fit.warnings.push_back("no data");
      out.models.push_back(std::move(fit));
      continue;
    }
    if (model == ThetaModel::kIndependent) {
      out.models.push_back(
          Report(options, model, independent, curves, data_warnings));
      continue;
    }
    if (!all_theta || usable.size() < 2) {
      fit.warnings.push_back(std::string(ThetaModelName(model)) +
                             " needs at least two illumination angles");
      out.models.push_back(std::move(fit));
      continue;
    }
    if (model == ThetaModel::kTanPower && (!tan_ok || !bounds.positive_x)) {
      fit.warnings.push_back(
          "tanpower needs every angle in (0, 90) degrees and positive "
          "stimulus levels");
      out.models.push_back(std::move(fit));
      continue;
    }
    ModelBuilder builder(options, curves, bounds);
    builder.Fit(model, usable, &independent.parts());
    out.models.push_back(
        Report(options, model, builder, curves, data_warnings));
  }
  // Likelihood-ratio tests between the nested pairs that were fitted.
  const std::pair<ThetaModel, ThetaModel> nested[] = {
      {ThetaModel::kShared, ThetaModel::kIndependent},
      {ThetaModel::kTanPower, ThetaModel::kShared},
      {ThetaModel::kTanPower, ThetaModel::kIndependent}};
  for (const auto& [reduced, full] : nested) {
    const ModelFit* r = out.Find(reduced);
    const ModelFit* f = out.Find(full);
    if (!r || !f || !r->fitted || !f->fitted) continue;
    ModelComparison c;
    c.reduced = reduced;
    c.full = full;
    c.df = f->num_free_parameters - r->num_free_parameters;
    c.statistic = std::max(0.0, 2.0 * (f->loglik - r->loglik));
    if (c.df > 0) {
      c.p_value = Finite(internal::ChiSquaredSurvival(c.statistic, c.df));
    }
    out.comparisons.push_back(c);
  }
  return out;
}

}  // namespace relief::analysis
