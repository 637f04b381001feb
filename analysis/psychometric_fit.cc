#include "relief/analysis/psychometric_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <sstream>

#include "internal/intervals.h"
#include "internal/mle.h"
#include "internal/psy_model.h"
#include "internal/replicates.h"
#include "relief/base/format.h"

namespace relief::analysis {
namespace {

using internal::kQAlpha;
using internal::kQBeta;
using internal::kQCriteria;
using internal::kQGuess;
using internal::kQLapse;
using internal::kQRho;
using internal::kQSlope;
using internal::kQThreshold;
using internal::MleProblem;
using internal::MleResult;
using internal::Part;
using internal::PsyModel;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int64_t kMaxBetaBinomialTrials = 1000000;

std::optional<double> Finite(double v) {
  if (std::isfinite(v)) return v;
  return std::nullopt;
}

// A quantity's value at u: exp(u) where u is its log.
double QuantityValue(const internal::QuantityFunctional& q, double u) {
  return q.exp ? std::exp(u) : u;
}

std::string Sig(double v, int digits = 4) {
  return FormatSignificant(v, digits);
}

bool Cancelled(const PsychometricFitOptions& o) {
  return o.cancel != nullptr && o.cancel->load(std::memory_order_relaxed);
}

std::string ParameterName(const PsyModel& m, int j) {
  if (j == m.spread()) return "beta";
  if (j == m.guess()) return "guess";
  if (j == m.lapse()) return "lapse";
  if (j == m.rho()) return "rho";
  if (m.layout() == ThetaModel::kTanPower) return j == 0 ? "kappa" : "k";
  return "threshold";
}

// Keeps the best of `r` and `*best`: the higher objective, a converged one
// among equals.
void KeepBest(MleResult r, MleResult* best, bool* have) {
  const double tie = 1e-9 * (1.0 + std::fabs(best->objective));
  if (!*have || r.objective > best->objective + tie ||
      (r.objective > best->objective - tie && r.converged &&
       !best->converged)) {
    *best = std::move(r);
    *have = true;
  }
}

// When the best fit did not converge because it creeps along a ridge
// toward a bound (a step-like curve, a threshold running away), tries each
// parameter whose gradient points at a bound from that bound.
void EscapeRidge(const internal::MaximizeOptions& mo, Part* part, bool* have,
                 bool always = false) {
  if (part->result.converged && !always) return;
  const MleProblem& pr = part->problem;
  std::vector<double> grad;
  internal::Objective(pr, part->result.p, &grad);
  for (size_t j = 0; j < grad.size(); ++j) {
    if (pr.fixed[j] || !(grad[j] != 0.0)) continue;
    const double edge = grad[j] > 0 ? pr.upper[j] : pr.lower[j];
    if (!std::isfinite(edge) || edge == part->result.p[j]) continue;
    std::vector<double> s = part->result.p;
    s[j] = edge;
    KeepBest(internal::Maximize(pr, s, mo), &part->result, have);
  }
}

// Fits a part from every start, keeps the best, and its covariance.
void Solve(const PsychometricFitOptions& o, Part* part,
           const std::vector<std::vector<double>>& starts) {
  bool have = false;
  internal::MaximizeOptions mo;
  mo.max_iterations = o.max_iterations;
  for (const std::vector<double>& s : starts) {
    KeepBest(internal::Maximize(part->problem, s, mo), &part->result, &have);
  }
  EscapeRidge(mo, part, &have);
  internal::ComputeCovariance(part);
  if (!part->cov_ok) {
    // A near-singular information: often a flat ridge that still rises
    // toward a bound.
    const double before = part->result.objective;
    EscapeRidge(mo, part, &have, true);
    if (part->result.objective > before) internal::ComputeCovariance(part);
  }
}

// Refits a solved part from more starts; true when one of them is better.
bool Improve(const PsychometricFitOptions& o, Part* part,
             const std::vector<std::vector<double>>& starts) {
  internal::MaximizeOptions mo;
  mo.max_iterations = o.max_iterations;
  bool have = true;
  const double before = part->result.objective;
  for (const std::vector<double>& s : starts) {
    KeepBest(internal::Maximize(part->problem, s, mo), &part->result, &have);
  }
  EscapeRidge(mo, part, &have);
  if (part->result.objective > before) {
    internal::ComputeCovariance(part);
    return true;
  }
  return false;
}

// A profile or posterior interval of one quantity of a part.
struct QuantityInterval {
  bool computed = false;
  IntervalKind kind = IntervalKind::kNone;
  std::optional<double> lo, hi;  // in the quantity's units
  bool lo_unbounded = false, hi_unbounded = false;
  bool truncated = false;  // posterior reaching the prior's support
  std::string method;
};

// Intervals of one part: per local curve threshold and slope; kappa, k.
struct PartIntervals {
  std::vector<QuantityInterval> threshold, slope;
  QuantityInterval kappa, k;
};

struct Replicate {
  bool ok = false;
  std::vector<double> q;                    // concatenated over parts
  std::vector<std::vector<double>> params;  // per part
  double deviance = 0.0;
};

// Jackknife values of every quantity of a part (delete one trial), with
// their multiplicities.
struct Jackknife {
  std::vector<std::vector<double>> q;  // per deleted trial kind
  std::vector<double> weight;
};

double Deviance(const MleProblem& problem, const std::vector<double>& p) {
  return 2.0 * (internal::SaturatedLogLikelihood(problem) -
                internal::LogLikelihood(problem, p));
}

// Draws counts: from the fitted probabilities of a part (parametric), or
// from each condition's observed proportion (nonparametric: its trials
// resampled with replacement).
void Simulate(const Part& part, BootstrapKind kind, std::mt19937_64& rng,
              MleProblem* out) {
  const std::vector<double>& p = part.result.p;
  const double rho = part.model->rho() >= 0 ? p[part.model->rho()] : 0.0;
  *out = part.problem;
  for (size_t i = 0; i < out->n.size(); ++i) {
    const int64_t n = out->n[i];
    if (n == 0) continue;
    double psi;
    if (kind == BootstrapKind::kNonparametric) {
      psi = static_cast<double>(part.problem.k[i]) / n;
    } else {
      psi = std::clamp(part.model->Psi(p.data(), static_cast<int>(i), nullptr),
                       0.0, 1.0);
      if (rho > 0 && psi > 0 && psi < 1) {
        std::gamma_distribution<double> ga(psi * (1 - rho) / rho, 1.0);
        std::gamma_distribution<double> gb((1 - psi) * (1 - rho) / rho, 1.0);
        const double a = ga(rng), bb = gb(rng);
        psi = a + bb > 0 ? a / (a + bb) : psi;
      }
    }
    std::binomial_distribution<int64_t> bin(n, psi);
    out->k[i] = bin(rng);
  }
}

// The fits of one model (its parts), their intervals and bootstrap.
class ModelBuilder {
 public:
  ModelBuilder(const PsychometricFitOptions& o,
               const std::vector<CurveData>& curves, const internal::Bounds& b,
               ThetaModel model)
      : o_(o), curves_(curves), b_(b), model_(model) {}

  ThetaModel model() const { return model_; }
  const std::vector<std::unique_ptr<Part>>& parts() const { return parts_; }
  std::vector<std::unique_ptr<Part>>& parts() { return parts_; }
  const std::vector<PartIntervals>& intervals() const { return intervals_; }

  // Independent: one part per curve, from the grid's best local maxima.
  void FitIndependent(const std::vector<int>& usable) {
    for (int c : usable) {
      auto part = internal::MakePart(o_, model_, curves_, {c}, b_);
      Solve(o_, part.get(),
            internal::GridStarts(o_, *part->model, part->problem, b_, 3));
      parts_.push_back(std::move(part));
    }
  }

  // Shared and tanpower: one part; starts from the independent fits, from
  // a grid (tanpower), and from the nested model's optimum (`nested`:
  // tanpower for shared).
  void FitAcross(const std::vector<int>& usable, const ModelBuilder& ind,
                 const ModelBuilder* nested) {
    auto part = internal::MakePart(o_, model_, curves_, usable, b_);
    const PsyModel& m = *part->model;
    std::vector<double> start = internal::DefaultStart(o_, m);
    std::vector<double> t;
    double spread = 0, g = 0, l = 0;
    for (const auto& ip : ind.parts()) {
      const std::vector<double>& q = ip->result.p;
      t.push_back(ip->model->Threshold(q.data(), 0, nullptr));
      spread += q[ip->model->spread()];
      g += q[ip->model->guess()];
      l += q[ip->model->lapse()];
    }
    const double nc = static_cast<double>(ind.parts().size());
    start[m.spread()] = spread / nc;
    if (o_.guess.free) start[m.guess()] = g / nc;
    if (o_.lapse.free) start[m.lapse()] = l / nc;
    std::vector<std::vector<double>> starts;
    if (model_ == ThetaModel::kShared) {
      for (size_t c = 0; c < t.size(); ++c) {
        start[c] = o_.family == Family::kWeibull
                       ? std::log(std::max(t[c], 1e-300))
                       : t[c];
      }
      starts.push_back(start);
    } else {
      // log t = log kappa - k log tan(theta): least squares over the
      // independent thresholds that are positive, then k = 1.
      double sx = 0, sy = 0, sxx = 0, sxy = 0;
      int m_pos = 0;
      for (size_t c = 0; c < t.size(); ++c) {
        if (!(t[c] > 0)) continue;
        const double xv = m.log_tan(static_cast<int>(c));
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
    // between two levels fits a step): add starts over a range of spreads
    // (tanpower's grid covers them).
    const size_t base_starts =
        model_ == ThetaModel::kTanPower ? 0 : starts.size();
    for (size_t s = 0; s < base_starts; ++s) {
      for (int i = 0; i < 5; ++i) {
        std::vector<double> alt = starts[s];
        const double lo = part->problem.lower[m.spread()];
        const double hi = part->problem.upper[m.spread()];
        alt[m.spread()] =
            o_.family == Family::kWeibull
                ? std::clamp(i * (std::log(10.0) / 4), lo, hi)
                : std::clamp(lo + std::log(2.0) + (hi - lo) * (0.35 + 0.07 * i),
                             lo, hi);
        starts.push_back(alt);
      }
    }
    if (model_ == ThetaModel::kTanPower) {
      for (auto& s : internal::TanPowerGridStarts(o_, *part, 4)) {
        starts.push_back(std::move(s));
      }
    }
    if (nested != nullptr && !nested->parts().empty()) {
      starts.push_back(FromNested(*part, *nested->parts()[0], 0));
    }
    Solve(o_, part.get(), starts);
    retry_starts_ = starts;
    parts_.push_back(std::move(part));
  }

  // Refits every part from the optimum of a nested model (shared for
  // independent, tanpower for shared and independent): a bigger model is
  // then never below the smaller one.
  void RefitFrom(const ModelBuilder& nested) {
    if (nested.parts().empty()) return;
    const Part& np = *nested.parts()[0];
    for (size_t pi = 0; pi < parts_.size(); ++pi) {
      Part& part = *parts_[pi];
      if (model_ == ThetaModel::kIndependent) {
        // The nested part's local curve for this curve.
        for (size_t c = 0; c < np.curves.size(); ++c) {
          if (np.curves[c] == part.curves[0]) {
            Improve(o_, &part, {FromNested(part, np, static_cast<int>(c))});
          }
        }
      } else {
        Improve(o_, &part, {FromNested(part, np, 0)});
      }
    }
  }

  // Profile (maximum likelihood) or posterior (prior) intervals of the
  // thresholds, slopes, kappa and k. A profile point above the optimum
  // means the optimum was a local one: the part is refitted from there and
  // its intervals begin again.
  Status ComputeIntervals() {
    intervals_.assign(parts_.size(), {});
    if (!o_.profile) return Status::Ok();
    const double drop2 = internal::ChiSquaredQuantile(o_.ci_level, 1);
    for (size_t pi = 0; pi < parts_.size(); ++pi) {
      RELIEF_RETURN_IF_ERROR(ComputePartIntervals(pi, drop2));
    }
    return Status::Ok();
  }

  // The bootstrap replicates (empty when options.bootstrap is 0). Returns
  // kCancelled when options.cancel stopped it.
  Status Bootstrap(std::vector<Replicate>* reps) const {
    reps->assign(o_.bootstrap, {});
    const std::uint64_t stream =
        internal::Mix64(o_.stream) ^ static_cast<std::uint64_t>(model_) ^
        (o_.bootstrap_kind == BootstrapKind::kNonparametric ? 0x5eedULL : 0);
    std::atomic<bool> stopped{false};
    internal::ParallelFor(o_.bootstrap, o_.threads, [&](int bi) {
      if (stopped.load(std::memory_order_relaxed)) return;
      if (Cancelled(o_)) {
        stopped.store(true);
        return;
      }
      std::mt19937_64 rng(internal::ReplicateSeed(o_.seed, stream, bi));
      Replicate& rep = (*reps)[bi];
      rep.ok = true;
      internal::MaximizeOptions mo;
      mo.max_iterations = o_.max_iterations;
      for (const auto& part : parts_) {
        MleProblem sim;
        Simulate(*part, o_.bootstrap_kind, rng, &sim);
        MleResult best;
        bool have = false;
        KeepBest(internal::Maximize(sim, part->result.p, mo), &best, &have);
        if (!best.converged && model_ == ThetaModel::kIndependent) {
          KeepBest(
              internal::Maximize(
                  sim, internal::GridStarts(o_, *part->model, sim, b_, 1)[0],
                  mo),
              &best, &have);
        }
        for (size_t s = 0; !best.converged && s < retry_starts_.size(); ++s) {
          KeepBest(internal::Maximize(sim, retry_starts_[s], mo), &best, &have);
        }
        if (!best.converged) {
          rep.ok = false;
          break;
        }
        const std::vector<double> q =
            internal::Quantities(o_, *part->model, best.p);
        rep.deviance += Deviance(sim, best.p);
        rep.q.insert(rep.q.end(), q.begin(), q.end());
        rep.params.push_back(best.p);
      }
      if (o_.on_replicate) o_.on_replicate();
    });
    if (stopped.load() || Cancelled(o_)) {
      reps->clear();
      return Status::Cancelled("bootstrap cancelled");
    }
    return Status::Ok();
  }

  // Delete-one-trial jackknife of every part (for the BCa acceleration).
  std::vector<Jackknife> Jackknives() const {
    std::vector<Jackknife> out(parts_.size());
    internal::MaximizeOptions mo;
    mo.max_iterations = o_.max_iterations;
    for (size_t pi = 0; pi < parts_.size(); ++pi) {
      const Part& part = *parts_[pi];
      if (Cancelled(o_)) break;
      for (size_t i = 0; i < part.problem.n.size(); ++i) {
        const int64_t n = part.problem.n[i], k = part.problem.k[i];
        if (n == 0) continue;
        for (int success = 0; success < 2; ++success) {
          const int64_t w = success ? k : n - k;
          if (w == 0) continue;
          MleProblem del = part.problem;
          del.n[i] = n - 1;
          del.k[i] = k - success;
          const MleResult r = internal::Maximize(del, part.result.p, mo);
          out[pi].q.push_back(internal::Quantities(o_, *part.model, r.p));
          out[pi].weight.push_back(static_cast<double>(w));
        }
      }
    }
    return out;
  }

 private:
  // ---- intervals

  // The intervals of part pi, begun again (at most four attempts) while a
  // profile point above the optimum refits the part. `drop2`: the chi^2_1
  // quantile of the level.
  Status ComputePartIntervals(size_t pi, double drop2) {
    Part& part = *parts_[pi];
    for (int attempt = 0; attempt < 4; ++attempt) {
      PartIntervals out;
      bool restart = false;
      const int nc = static_cast<int>(part.curves.size());
      out.threshold.resize(nc);
      out.slope.resize(nc);
      if (o_.prior.enabled && model_ == ThetaModel::kIndependent) {
        bool done = false;
        RELIEF_RETURN_IF_ERROR(GridIntervals(part, &out, &done));
        if (done) {
          intervals_[pi] = std::move(out);
          break;
        }
      }
      for (int c = 0; c < nc; ++c) {
        RELIEF_RETURN_IF_ERROR(IntervalOf(&part, c, kQThreshold, drop2,
                                          &restart, &out.threshold[c]));
        RELIEF_RETURN_IF_ERROR(
            IntervalOf(&part, c, kQSlope, drop2, &restart, &out.slope[c]));
      }
      if (model_ == ThetaModel::kTanPower) {
        RELIEF_RETURN_IF_ERROR(
            IntervalOf(&part, 0, -1, drop2, &restart, &out.kappa));
        RELIEF_RETURN_IF_ERROR(
            IntervalOf(&part, 0, -2, drop2, &restart, &out.k));
      }
      intervals_[pi] = std::move(out);
      if (!restart) break;
    }
    return Status::Ok();
  }

  // With a prior, an independent part (one curve): the posterior of its
  // threshold and slope integrated on a grid. `done`: both intervals set;
  // false when the grid did not work out (each is then computed alone).
  Status GridIntervals(const Part& part, PartIntervals* out, bool* done) const {
    const internal::QuantityFunctional qt =
        internal::MakeFunctional(part, 0, kQThreshold);
    const internal::QuantityFunctional qs =
        internal::MakeFunctional(part, 0, kQSlope);
    const std::vector<internal::PosteriorOutcome> r =
        internal::GridPosterior(part.problem, part.result.p, {qt.f, qs.f},
                                o_.ci_level, part.log_jacobian, o_.cancel);
    if (!r.empty() && r[0].cancelled) return Status::Cancelled("cancelled");
    if (!r.empty() && r[0].ok) {
      const internal::QuantityFunctional* q[] = {&qt, &qs};
      QuantityInterval* dst[] = {&out->threshold[0], &out->slope[0]};
      for (int k = 0; k < 2; ++k) {
        dst[k]->computed = true;
        dst[k]->kind = IntervalKind::kPosterior;
        dst[k]->method = r[k].method;
        dst[k]->lo = Finite(QuantityValue(*q[k], *r[k].lo));
        dst[k]->hi = Finite(QuantityValue(*q[k], *r[k].hi));
        dst[k]->truncated = r[k].truncated;
      }
      *done = true;
    }
    return Status::Ok();
  }

  // The interval of one quantity of local curve c of `part` (kQThreshold,
  // kQSlope; -1 kappa and -2 k for tanpower) into `qi`: a posterior one
  // with a prior, else a profile one. Nothing once `restart` is set, which
  // a profile point above the optimum sets after refitting the part.
  Status IntervalOf(Part* part, int c, int quantity, double drop2,
                    bool* restart, QuantityInterval* qi) {
    if (*restart || !std::isfinite(part->result.objective)) {
      return Status::Ok();
    }
    const internal::QuantityFunctional qf =
        internal::MakeFunctional(*part, c, quantity);
    if (part->problem.fixed[qf.f.pivot]) return Status::Ok();
    if (quantity >= 0 && model_ != ThetaModel::kTanPower) {
      // A curve with one level has neither threshold nor slope to
      // bound (its data warnings say so).
      int64_t n_trials = 0;
      int n_levels = 0;
      internal::DataWarnings(curves_[part->curves[c]], &n_trials, &n_levels);
      if (n_levels < 2) return Status::Ok();
    }
    const double step = WaldStep(*part, qf);
    if (o_.prior.enabled) return PosteriorIntervalOf(*part, qf, step, qi);
    return ProfileIntervalOf(part, qf, drop2, step, restart, qi);
  }

  // The Wald standard error of u where the covariance is valid, the first
  // step of the searches; 0 otherwise.
  static double WaldStep(const Part& part,
                         const internal::QuantityFunctional& qf) {
    double step = 0.0;
    if (part.cov_ok) {
      const int np = static_cast<int>(qf.f.a.size());
      double v = 0.0;
      for (int a = 0; a < np; ++a) {
        for (int b = 0; b < np; ++b) {
          v += qf.f.a[a] * part.cov[a * np + b] * qf.f.a[b];
        }
      }
      if (v > 0 && std::isfinite(v)) step = std::sqrt(v);
    }
    return step;
  }

  // The posterior interval of the quantity `qf` (Laplace, checked).
  Status PosteriorIntervalOf(const Part& part,
                             const internal::QuantityFunctional& qf,
                             double step, QuantityInterval* qi) const {
    const internal::PosteriorOutcome r = internal::LaplacePosterior(
        part.problem, part.result.p, qf.f, o_.ci_level, step, qf.u_lo, qf.u_hi,
        o_.cancel);
    if (r.cancelled) return Status::Cancelled("cancelled");
    qi->computed = true;
    qi->kind = IntervalKind::kPosterior;
    qi->method = r.method;
    if (r.lo) qi->lo = Finite(QuantityValue(qf, *r.lo));
    if (r.hi) qi->hi = Finite(QuantityValue(qf, *r.hi));
    qi->truncated = r.truncated;
    return Status::Ok();
  }

  // The profile interval of the quantity `qf`; a point above the optimum
  // refits the part from there and sets `restart` instead.
  Status ProfileIntervalOf(Part* part, const internal::QuantityFunctional& qf,
                           double drop2, double step, bool* restart,
                           QuantityInterval* qi) const {
    const internal::ProfileOutcome r =
        internal::ProfileInterval(part->problem, part->result.p, qf.f, drop2,
                                  step, qf.u_lo, qf.u_hi, o_.cancel);
    if (r.cancelled) return Status::Cancelled("cancelled");
    if (r.better) {
      Improve(o_, part, {r.better_p});
      *restart = true;
      return Status::Ok();
    }
    qi->computed = true;
    qi->kind = IntervalKind::kProfile;
    if (r.lo) qi->lo = Finite(QuantityValue(qf, *r.lo));
    if (r.hi) qi->hi = Finite(QuantityValue(qf, *r.hi));
    qi->lo_unbounded = !qi->lo;
    qi->hi_unbounded = !qi->hi;
    return Status::Ok();
  }

  // A start for `part` from the optimum of the nested part `np`, at the
  // nested part's local curve c (independent) or whole (across angle).
  std::vector<double> FromNested(const Part& part, const Part& np,
                                 int c) const {
    const PsyModel& m = *part.model;
    const PsyModel& nm = *np.model;
    const std::vector<double>& q = np.result.p;
    std::vector<double> s = internal::DefaultStart(o_, m);
    s[m.spread()] = q[nm.spread()];
    s[m.guess()] = q[nm.guess()];
    s[m.lapse()] = q[nm.lapse()];
    if (m.rho() >= 0 && nm.rho() >= 0) s[m.rho()] = q[nm.rho()];
    auto loc = [&](double t) {
      return o_.family == Family::kWeibull ? std::log(std::max(t, 1e-300)) : t;
    };
    if (m.layout() == ThetaModel::kIndependent) {
      s[0] = loc(nm.Threshold(q.data(), c, nullptr));
    } else if (m.layout() == ThetaModel::kShared) {
      for (int j = 0; j < m.num_curves(); ++j) {
        s[j] = loc(nm.Threshold(q.data(), j, nullptr));
      }
    } else {
      s[0] = q[0];
      s[1] = q[1];
    }
    return s;
  }

  const PsychometricFitOptions& o_;
  const std::vector<CurveData>& curves_;
  const internal::Bounds& b_;
  ThetaModel model_;
  std::vector<std::unique_ptr<Part>> parts_;
  std::vector<PartIntervals> intervals_;
  std::vector<std::vector<double>> retry_starts_;  // shared and tanpower
};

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

Estimate MakeEstimate(double value, std::optional<double> se, bool free,
                      bool at_bound) {
  Estimate e;
  e.value = Finite(value);
  e.free = free;
  e.at_bound = at_bound;
  if (free && e.value) e.se = se;
  return e;
}

// Sets the reported interval: the first of profile/posterior, bootstrap
// percentile, Wald that was computed.
void ChooseReported(Estimate* e) {
  for (IntervalKind k : {IntervalKind::kProfile, IntervalKind::kPosterior,
                         IntervalKind::kPercentile, IntervalKind::kWald}) {
    if (const Interval* i = e->Find(k)) {
      e->interval = k;
      e->lo = i->lo;
      e->hi = i->hi;
      return;
    }
  }
}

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
  bool any_rep = false;
  for (const Replicate& r : reps) any_rep = any_rep || r.ok;
  fit->band = any_rep       ? IntervalKind::kPercentile
              : part.cov_ok ? IntervalKind::kWald
                            : IntervalKind::kNone;
  std::vector<double> values;
  for (int i = 0; i < m; ++i) {
    const double x = lo + (hi - lo) * i / (m - 1);
    const double psi =
        part.model->PsiAt(part.result.p.data(), local, x, grad.data());
    fit->band_x.push_back(x);
    fit->band_psi.push_back(std::isfinite(psi) ? psi : 0.5);
    double blo = fit->band_psi.back(), bhi = blo;
    values.clear();
    for (const Replicate& r : reps) {
      if (!r.ok) continue;
      const double v =
          part.model->PsiAt(r.params[part_index].data(), local, x, nullptr);
      if (std::isfinite(v)) values.push_back(v);
    }
    if (!values.empty()) {
      blo = internal::Quantile(values, 0.5 - 0.5 * o.ci_level).value_or(psi);
      bhi = internal::Quantile(values, 0.5 + 0.5 * o.ci_level).value_or(psi);
    } else if (part.cov_ok) {
      double v = 0;
      for (int a = 0; a < np; ++a) {
        for (int b = 0; b < np; ++b) {
          v += grad[a] * part.cov[a * np + b] * grad[b];
        }
      }
      if (std::isfinite(v) && v > 0) {
        // Psi cannot leave [lowest guess, 1 - lowest lapse].
        const double floor = o.guess.free ? o.guess.lower : o.guess.value;
        const double ceiling =
            1.0 - (o.lapse.free ? o.lapse.lower : o.lapse.value);
        blo = std::clamp(psi - z * std::sqrt(v), floor, ceiling);
        bhi = std::clamp(psi + z * std::sqrt(v), floor, ceiling);
      }
    }
    fit->band_lo.push_back(blo);
    fit->band_hi.push_back(bhi);
  }
}

std::string LevelText(double level) {
  return FormatSignificant(100.0 * level, 3) + " %";
}

// Flags and warnings of a profile/posterior interval of quantity `name`.
void IntervalWarnings(const std::string& name, const QuantityInterval& qi,
                      double level, std::vector<std::string>* flags,
                      std::vector<std::string>* warnings) {
  if (!qi.computed) return;
  if (qi.kind == IntervalKind::kProfile) {
    if (qi.lo_unbounded && qi.hi_unbounded) {
      flags->push_back(name + "_unbounded");
      warnings->push_back(name +
                          ": unbounded (the profile likelihood stays above "
                          "its " +
                          LevelText(level) +
                          " level up to both of the parameter's bounds)");
    } else if (qi.hi_unbounded) {
      flags->push_back(name + "_lower_bound_only");
      warnings->push_back(name +
                          ": lower bound only (the profile likelihood "
                          "stays above its " +
                          LevelText(level) +
                          " level up to the parameter's upper bound)");
    } else if (qi.lo_unbounded) {
      flags->push_back(name + "_upper_bound_only");
      warnings->push_back(name +
                          ": upper bound only (the profile likelihood "
                          "stays above its " +
                          LevelText(level) +
                          " level down to the parameter's lower bound)");
    }
  } else if (qi.kind == IntervalKind::kPosterior) {
    // A Laplace approximation that failed its check is named in the
    // interval's method and flagged; the profile interval replacing it is
    // the better approximation, not a fault of the data.
    if (qi.method == "profile posterior") {
      flags->push_back(name + "_laplace_failed");
    }
    if (!qi.lo || !qi.hi) {
      flags->push_back(name + "_posterior_failed");
      warnings->push_back(name +
                          ": the posterior interval could not be "
                          "computed");
    } else if (qi.truncated) {
      flags->push_back(name + "_posterior_at_prior_edge");
      warnings->push_back(name +
                          ": the posterior interval reaches the edge of the "
                          "prior's support (the data say little)");
    }
  }
}

void AddInterval(IntervalKind kind, std::optional<double> lo,
                 std::optional<double> hi, Estimate* e) {
  Interval i;
  i.kind = kind;
  i.lo = lo;
  i.hi = hi;
  e->intervals.push_back(i);
}

void AddWald(double z, Estimate* e) {
  if (e->value && e->se) {
    AddInterval(IntervalKind::kWald, *e->value - z * *e->se,
                *e->value + z * *e->se, e);
  }
}

void AddQuantityInterval(const QuantityInterval& qi, Estimate* e) {
  if (qi.computed) {
    AddInterval(qi.kind, qi.lo, qi.hi, e);
    e->intervals.back().method = qi.method;
  }
}

// The bootstrap result of one model.
struct BootstrapResult {
  bool ran = false;
  bool cancelled = false;
  std::vector<Replicate> reps;
  std::vector<Jackknife> jack;  // per part
};

// One part of a model as BuildModelFit reads it: its quantities (per curve
// QuantitiesPerCurve of them, then those of the angle model), their
// standard errors, its profile intervals and the bootstrap replicates.
struct PartView {
  const PsychometricFitOptions& o;
  const Part& part;
  const PsyModel& m;
  const PartIntervals* pint;  // may be null
  std::vector<double> q;
  std::vector<std::optional<double>> se;
  const Jackknife* jack;  // may be null
  const std::vector<Replicate>& reps;
  int ok;      // converged replicates
  int offset;  // of this part's quantities in each replicate's
  double z;    // the Wald multiplier

  // Percentile and BCa intervals of quantity `index` from the replicates.
  void Bootstrap(int index, Estimate* e) const {
    if (ok == 0 || !e->value) return;
    std::vector<double> v;
    for (const Replicate& r : reps) {
      if (r.ok && std::isfinite(r.q[offset + index])) {
        v.push_back(r.q[offset + index]);
      }
    }
    if (const auto pc = internal::PercentileInterval(v, o.ci_level)) {
      AddInterval(IntervalKind::kPercentile, pc->first, pc->second, e);
    }
    if (jack != nullptr && !jack->q.empty()) {
      std::vector<double> jv;
      for (const auto& jq : jack->q) jv.push_back(jq[index]);
      if (const auto bca = internal::BcaInterval(v, *e->value, jv, jack->weight,
                                                 o.ci_level)) {
        AddInterval(IntervalKind::kBca, bca->first, bca->second, e);
      }
    }
  }

  // Quantity `index` with its Wald and bootstrap intervals.
  Estimate Est(int index, bool free, bool at_bound) const {
    Estimate e = MakeEstimate(q[index], se[index], free, at_bound);
    AddWald(z, &e);
    Bootstrap(index, &e);
    return e;
  }
};

// The flags and warnings of a part, given to each of its curves.
struct PartNotes {
  std::vector<std::string> flags, warnings;
};

// Not converged, on a ridge, parameters at their bounds, singular
// information.
PartNotes NotesOfPart(const PartView& v) {
  const PsychometricFitOptions& o = v.o;
  const Part& part = v.part;
  const PsyModel& m = v.m;
  PartNotes notes;
  if (!part.result.converged) {
    notes.flags.push_back("not_converged");
    notes.warnings.push_back("fit did not converge: " + part.result.message);
  }
  if (part.result.ridge) {
    notes.flags.push_back("ridge");
    notes.warnings.push_back(
        "the likelihood keeps rising toward an asymptote (a flat ridge, as "
        "with separated data): estimates are points on it");
  }
  for (int j = 0; j < m.num_parameters(); ++j) {
    if (!part.result.at_bound[j]) continue;
    const std::string name = ParameterName(m, j);
    const double pj = part.result.p[j];
    const bool tan = m.layout() == ThetaModel::kTanPower;
    const bool logged =
        j == m.spread() || (tan && j == 0) ||
        (!tan && j < m.num_loc() && o.family == Family::kWeibull);
    const double shown = logged ? std::exp(pj) : pj;
    notes.flags.push_back("at_bound:" + name);
    const bool rate = j == m.guess() || j == m.lapse() || j == m.rho();
    notes.warnings.push_back(
        name + " at its bound " + Sig(shown) +
        (o.prior.enabled && !rate ? " (the edge of the prior's support)" : "") +
        ": no standard error; the others are conditional on it");
  }
  if (!part.cov_ok) {
    notes.flags.push_back("information_singular");
    notes.warnings.push_back(
        "observed information near singular: standard errors and Wald "
        "intervals not reported");
  }
  return notes;
}

// The estimates of curve `c` of the part (threshold, slope, parameters,
// thresholds at the criteria), each with its intervals.
void AddCurveEstimates(const PartView& v, int c, CurveFit* cf) {
  const PsychometricFitOptions& o = v.o;
  const Part& part = v.part;
  const PsyModel& m = v.m;
  const int base = c * internal::QuantitiesPerCurve(o);
  const bool spread_free = !part.result.at_bound[m.spread()];
  const bool loc_ok =
      m.layout() == ThetaModel::kTanPower
          ? !(part.result.at_bound[0] || part.result.at_bound[1])
          : !part.result.at_bound[c];
  auto est = [&](int index, bool free, bool at_bound) {
    return v.Est(base + index, free, at_bound);
  };
  cf->threshold = est(kQThreshold, loc_ok, !loc_ok);
  cf->slope = est(kQSlope, loc_ok && spread_free, !(loc_ok && spread_free));
  if (v.pint != nullptr && static_cast<size_t>(c) < v.pint->threshold.size()) {
    AddQuantityInterval(v.pint->threshold[c], &cf->threshold);
    AddQuantityInterval(v.pint->slope[c], &cf->slope);
    IntervalWarnings("threshold", v.pint->threshold[c], o.ci_level, &cf->flags,
                     &cf->warnings);
    IntervalWarnings("slope", v.pint->slope[c], o.ci_level, &cf->flags,
                     &cf->warnings);
  }
  cf->alpha = est(kQAlpha, loc_ok && spread_free, !(loc_ok && spread_free));
  cf->beta = est(kQBeta, spread_free, !spread_free);
  cf->guess = est(kQGuess, o.guess.free && !part.result.at_bound[m.guess()],
                  o.guess.free && part.result.at_bound[m.guess()]);
  cf->lapse = est(kQLapse, o.lapse.free && !part.result.at_bound[m.lapse()],
                  o.lapse.free && part.result.at_bound[m.lapse()]);
  if (o.beta_binomial) {
    cf->rho = est(kQRho, !part.result.at_bound[m.rho()],
                  part.result.at_bound[m.rho()]);
  }
  for (size_t k = 0; k < o.criteria.size(); ++k) {
    cf->thresholds_at.emplace_back(
        o.criteria[k], est(kQCriteria + static_cast<int>(k),
                           loc_ok && spread_free, !(loc_ok && spread_free)));
  }
  for (Estimate* e : {&cf->threshold, &cf->slope, &cf->alpha, &cf->beta,
                      &cf->guess, &cf->lapse, &cf->rho}) {
    ChooseReported(e);
  }
  for (auto& [crit, e] : cf->thresholds_at) ChooseReported(&e);
}

// The levels where the fitted F of curve `c` is between 0.1 and 0.9.
struct Rise {
  int levels = 0;
  int64_t trials = 0;
};

// Where the threshold of curve `c` lies against the tested levels, and
// whether the rising part of the curve was sampled: flags and warnings in
// `cf`; the curve's rise.
Rise AddDesignWarnings(const PartView& v, int c, const CurveData& curve,
                       CurveFit* cf) {
  const PsychometricFitOptions& o = v.o;
  const PsyModel& m = v.m;
  double xmin = kInf, xmax = -kInf, pmin = kInf;
  Rise rise;
  std::map<double, int64_t> by_x;
  for (const BinomialPoint& p : curve.points) {
    if (p.n > 0) by_x[p.x] += p.n;
  }
  const double beta = std::exp(v.part.result.p[m.spread()]);
  const double t = v.q[c * internal::QuantitiesPerCurve(o) + kQThreshold];
  const double alpha = AlphaForThreshold(o.family, t, beta);
  for (const auto& [x, n] : by_x) {
    xmin = std::min(xmin, x);
    xmax = std::max(xmax, x);
    if (x > 0) pmin = std::min(pmin, x);
    const double f = SigmoidF(o.family, x, alpha, beta);
    if (f >= 0.1 && f <= 0.9) {
      ++rise.levels;
      rise.trials += n;
    }
  }
  if (!std::isfinite(xmin)) return rise;
  cf->x_min = xmin;
  cf->x_max = xmax;
  if (!std::isfinite(t) || cf->n_levels < 2) return rise;
  if (t > xmax) {
    cf->flags.push_back("threshold_above_levels");
    cf->warnings.push_back("threshold above the highest level " + Sig(xmax) +
                           ": the design does not bracket it");
  } else if (t < xmin) {
    cf->flags.push_back("threshold_below_levels");
    cf->warnings.push_back("threshold below the lowest level " + Sig(xmin) +
                           ": the design does not bracket it");
  } else if (xmin <= 0 && std::isfinite(pmin) && t < pmin) {
    cf->flags.push_back("threshold_below_lowest_nonzero");
    cf->warnings.push_back("threshold below the lowest non-zero level " +
                           Sig(pmin) +
                           ": the rise of the curve is not sampled");
  }
  if (m.layout() == ThetaModel::kIndependent &&
      (rise.levels < 2 || rise.trials < 40)) {
    cf->flags.push_back("few_trials_on_slope");
    cf->warnings.push_back(
        "too few trials to estimate the slope: " + std::to_string(rise.trials) +
        " trials at " + std::to_string(rise.levels) +
        " level(s) where F is between 0.1 and 0.9 (want >= 2 levels "
        "and >= 40 trials)");
  }
  return rise;
}

// kappa and k of the tan-power model, with their intervals.
void AddTanPowerEstimates(const PartView& v, const PartNotes& notes,
                          ModelFit* fit) {
  const Part& part = v.part;
  const int base =
      static_cast<int>(part.curves.size()) * internal::QuantitiesPerCurve(v.o);
  fit->kappa = MakeEstimate(v.q[base], v.se[base], !part.result.at_bound[0],
                            part.result.at_bound[0]);
  fit->k = MakeEstimate(v.q[base + 1], v.se[base + 1], !part.result.at_bound[1],
                        part.result.at_bound[1]);
  AddWald(v.z, &fit->kappa);
  AddWald(v.z, &fit->k);
  if (v.pint != nullptr) {
    AddQuantityInterval(v.pint->kappa, &fit->kappa);
    AddQuantityInterval(v.pint->k, &fit->k);
    IntervalWarnings("kappa", v.pint->kappa, v.o.ci_level, &fit->flags,
                     &fit->warnings);
    IntervalWarnings("k", v.pint->k, v.o.ci_level, &fit->flags, &fit->warnings);
  }
  v.Bootstrap(base, &fit->kappa);
  v.Bootstrap(base + 1, &fit->k);
  ChooseReported(&fit->kappa);
  ChooseReported(&fit->k);
  for (const std::string& f : notes.flags) fit->flags.push_back(f);
}

// The curves of one part (and, for the tan-power model, its angle
// parameters) into `fit`.
void AddPart(const PartView& v, int part_index,
             const std::vector<CurveData>& curves,
             const std::vector<std::vector<std::string>>& data_warnings,
             ModelFit* fit) {
  const Part& part = v.part;
  for (const std::string& note : part.prior_notes) {
    if (std::find(fit->prior.begin(), fit->prior.end(), note) ==
        fit->prior.end()) {
      fit->prior.push_back(note);
    }
  }
  const PartNotes notes = NotesOfPart(v);
  if (!part.result.converged) fit->converged = false;
  Rise part_rise;
  for (size_t c = 0; c < part.curves.size(); ++c) {
    const int ci = part.curves[c];
    CurveFit cf;
    cf.theta_deg = curves[ci].theta_deg;
    cf.warnings = data_warnings[ci];
    cf.warnings.insert(cf.warnings.end(), notes.warnings.begin(),
                       notes.warnings.end());
    cf.flags = notes.flags;
    AddCurveEstimates(v, static_cast<int>(c), &cf);
    double csat = 0.0;
    cf.loglik = CurveLogLik(part, part.result.p, static_cast<int>(c), &csat);
    cf.deviance = std::max(0.0, 2.0 * (csat - cf.loglik));
    internal::DataWarnings(curves[ci], &cf.n_trials, &cf.n_levels);
    const Rise rise =
        AddDesignWarnings(v, static_cast<int>(c), curves[ci], &cf);
    part_rise.levels += rise.levels;
    part_rise.trials += rise.trials;
    FillBand(v.o, part, static_cast<int>(c), curves[ci], v.reps, part_index,
             &cf);
    fit->curves.push_back(std::move(cf));
  }
  if (v.m.layout() != ThetaModel::kIndependent &&
      (part_rise.levels < 2 || part_rise.trials < 40)) {
    // The spread is shared: what counts is the rise over every angle.
    fit->flags.push_back("few_trials_on_slope");
    fit->warnings.push_back(
        "too few trials to estimate the shared slope: " +
        std::to_string(part_rise.trials) + " trials at " +
        std::to_string(part_rise.levels) +
        " level(s) over all angles where F is between 0.1 and 0.9 (want "
        ">= 2 levels and >= 40 trials)");
  }
  if (v.m.layout() == ThetaModel::kTanPower) {
    AddTanPowerEstimates(v, notes, fit);
  }
}

// Builds the reported fit of one model from its fitted parts, their
// profile intervals and the bootstrap: estimates with their intervals,
// flags and warnings per curve and per model, likelihood, deviance, AIC.
ModelFit BuildModelFit(
    const PsychometricFitOptions& o, const ModelBuilder& builder,
    const std::vector<CurveData>& curves,
    const std::vector<std::vector<std::string>>& data_warnings,
    const BootstrapResult& boot) {
  ModelFit fit;
  fit.model = builder.model();
  fit.fitted = true;
  fit.converged = true;
  const double z = internal::NormalQuantile(0.5 + 0.5 * o.ci_level);
  const std::vector<Replicate>& reps = boot.reps;
  int ok = 0;
  for (const Replicate& r : reps) ok += r.ok;
  fit.bootstrap_ok = ok;
  fit.bootstrap_cancelled = boot.cancelled;
  if (boot.cancelled) {
    fit.flags.push_back("bootstrap_cancelled");
    fit.warnings.push_back(
        "bootstrap cancelled before it finished: no bootstrap intervals");
  }
  if (boot.ran && !boot.cancelled && ok < o.bootstrap) {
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
    const PartView v{
        o,
        part,
        m,
        pi < builder.intervals().size() ? &builder.intervals()[pi] : nullptr,
        internal::Quantities(o, m, part.result.p),
        internal::QuantitySe(o, part),
        pi < boot.jack.size() ? &boot.jack[pi] : nullptr,
        reps,
        ok,
        offset,
        z};
    AddPart(v, static_cast<int>(pi), curves, data_warnings, &fit);
    offset += static_cast<int>(v.q.size());
    fit.loglik += part.result.loglik;
    sat += internal::SaturatedLogLikelihood(part.problem);
    for (int j = 0; j < m.num_parameters(); ++j) {
      fit.num_free_parameters += !part.problem.fixed[j];
    }
    for (int64_t n : part.problem.n) fit.num_observations += n > 0;
  }
  if (!fit.converged && std::find(fit.flags.begin(), fit.flags.end(),
                                  "not_converged") == fit.flags.end()) {
    fit.flags.push_back("not_converged");
  }
  if (!fit.converged && std::none_of(fit.warnings.begin(), fit.warnings.end(),
                                     [](const std::string& w) {
                                       return w.find("did not converge") !=
                                              std::string::npos;
                                     })) {
    // Said of the model too (the curves' rows say which part).
    fit.warnings.push_back(
        "the fit did not converge: its estimates may not be the maximum");
  }
  fit.deviance = std::max(0.0, 2.0 * (sat - fit.loglik));
  fit.ml_loglik = fit.loglik;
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

std::string_view IntervalKindName(IntervalKind kind) {
  switch (kind) {
    case IntervalKind::kNone:
      return "none";
    case IntervalKind::kWald:
      return "wald";
    case IntervalKind::kProfile:
      return "profile";
    case IntervalKind::kPosterior:
      return "posterior";
    case IntervalKind::kPercentile:
      return "percentile";
    case IntervalKind::kBca:
      return "bca";
  }
  return "none";
}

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

std::string_view BootstrapKindName(BootstrapKind kind) {
  return kind == BootstrapKind::kParametric ? "parametric" : "nonparametric";
}

std::optional<BootstrapKind> ParseBootstrapKind(std::string_view name) {
  if (name == "parametric") return BootstrapKind::kParametric;
  if (name == "nonparametric") return BootstrapKind::kNonparametric;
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
  if (!prior.IsValid(why)) return false;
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
  auto interval = [](const Estimate& e) -> std::string {
    if (e.interval == IntervalKind::kNone) return "";
    if (!e.lo && !e.hi) return " [unbounded]";
    return std::string(" [") + (e.lo ? Sig(*e.lo) : "unbounded") + ", " +
           (e.hi ? Sig(*e.hi) : "unbounded") + "] " +
           std::string(IntervalKindName(e.interval));
  };
  for (const ModelFit& m : models) {
    s << ThetaModelName(m.model) << ": ";
    if (!m.fitted) {
      s << "not fitted";
      for (const std::string& w : m.warnings) s << " (" << w << ")";
      s << "\n";
      continue;
    }
    s << "loglik " << Sig(m.loglik, 6) << ", deviance " << Sig(m.deviance, 6)
      << " (df " << m.deviance_df << "), AIC " << Sig(m.aic, 6);
    if (m.k.value) s << ", k " << Sig(*m.k.value) << interval(m.k);
    if (!m.converged) s << ", NOT CONVERGED";
    s << "\n";
    for (const CurveFit& c : m.curves) {
      s << "  theta " << (c.theta_deg ? Sig(*c.theta_deg, 6) : "n/a")
        << ": threshold "
        << (c.threshold.value ? Sig(*c.threshold.value, 6) : "n/a")
        << interval(c.threshold) << "\n";
      for (const std::string& w : c.warnings) {
        s << "    warning: " << w << "\n";
      }
    }
    if (m.model == ThetaModel::kTanPower) {
      for (const std::string& w : m.warnings) s << "  warning: " << w << "\n";
    }
  }
  for (const ModelComparison& c : comparisons) {
    s << ThetaModelName(c.reduced) << " vs " << ThetaModelName(c.full)
      << ": LR " << Sig(c.statistic, 6) << ", df " << c.df << ", p "
      << (c.p_value ? Sig(*c.p_value) : "n/a") << "\n";
  }
  return s.str();
}

struct PsychometricFitter::Impl {
  PsychometricFitOptions o;
  std::vector<CurveData> curves;
  internal::Bounds bounds;
  std::vector<std::vector<std::string>> data_warnings;
  std::vector<int> usable;
  std::map<ThetaModel, std::unique_ptr<ModelBuilder>> builders;
  std::map<ThetaModel, std::string> not_fitted;
  std::map<ThetaModel, BootstrapResult> boot;
  std::vector<std::string> warnings;
  /// With a prior: the models' maximum log-likelihoods, for AIC and the
  /// likelihood-ratio tests.
  std::map<ThetaModel, double> ml_loglik;
  PsychometricSummary summary;
  bool fitted = false;

  // Fit()'s stages, in order.

  // The beta-binomial takes at most kMaxBetaBinomialTrials trials at a
  // level: beyond, the fit is binomial (with a warning).
  void CheckBetaBinomial() {
    if (!o.beta_binomial) return;
    for (const CurveData& c : curves) {
      for (const BinomialPoint& p : c.points) {
        if (p.n > kMaxBetaBinomialTrials && o.beta_binomial) {
          o.beta_binomial = false;
          warnings.push_back(
              "beta-binomial overdispersion needs at most 10^6 trials at a "
              "level; fitted binomial");
        }
      }
    }
  }

  // The bounds, each curve's data warnings and the usable curves (with
  // trials); `all_theta`: every curve has an angle, `tan_ok`: none is
  // outside (0, 90) degrees.
  void ReadCurves(bool* all_theta, bool* tan_ok) {
    bounds = internal::MakeBounds(o, curves);
    data_warnings.assign(curves.size(), {});
    *all_theta = !curves.empty();
    *tan_ok = true;
    for (size_t c = 0; c < curves.size(); ++c) {
      int64_t n = 0;
      int levels = 0;
      data_warnings[c] = internal::DataWarnings(curves[c], &n, &levels);
      if (n > 0) usable.push_back(static_cast<int>(c));
      if (!curves[c].theta_deg) {
        *all_theta = false;
      } else if (!(*curves[c].theta_deg > 0 && *curves[c].theta_deg < 90)) {
        *tan_ok = false;
      }
      if (o.family == Family::kWeibull) {
        for (const BinomialPoint& p : curves[c].points) {
          if (p.n > 0 && p.x <= 0 && p.x != 0.0) {
            data_warnings[c].push_back(
                "levels below 0: the weibull's F is 0 there");
            break;
          }
        }
      }
    }
    if (usable.empty()) warnings.push_back("no trials in any curve");
  }

  bool Wants(ThetaModel m) const {
    return std::find(o.models.begin(), o.models.end(), m) != o.models.end();
  }

  // Why the models across angle cannot be fitted; "" when they can.
  std::string AcrossReason(bool all_theta) const {
    std::string across_reason;
    if (!all_theta || usable.size() < 2) {
      across_reason = "needs at least two illumination angles";
    } else if (static_cast<int>(usable.size()) > kMaxAnglesAcross) {
      across_reason = "not fitted: " + std::to_string(usable.size()) +
                      " angles, more than the " +
                      std::to_string(kMaxAnglesAcross) +
                      " the models across angle take";
    }
    return across_reason;
  }

  // The models' point estimates and then their intervals.
  Status FitModels(bool all_theta, bool tan_ok) {
    if (usable.empty()) return Status::Ok();
    FitEstimates(all_theta, tan_ok);
    return FitIntervals();
  }

  // Independent, then tanpower and shared from it, then independent again
  // from the nested optima; the wanted ones kept in `builders`.
  void FitEstimates(bool all_theta, bool tan_ok) {
    auto ind = std::make_unique<ModelBuilder>(o, curves, bounds,
                                              ThetaModel::kIndependent);
    ind->FitIndependent(usable);
    const std::string across_reason = AcrossReason(all_theta);
    std::unique_ptr<ModelBuilder> tan, shared;
    if (Wants(ThetaModel::kTanPower)) {
      if (!across_reason.empty()) {
        not_fitted[ThetaModel::kTanPower] = "tanpower " + across_reason;
      } else if (!tan_ok || !bounds.positive_x) {
        not_fitted[ThetaModel::kTanPower] =
            "tanpower needs every angle in (0, 90) degrees and positive "
            "stimulus levels";
      } else {
        tan = std::make_unique<ModelBuilder>(o, curves, bounds,
                                             ThetaModel::kTanPower);
        tan->FitAcross(usable, *ind, nullptr);
      }
    }
    if (Wants(ThetaModel::kShared)) {
      if (!across_reason.empty()) {
        not_fitted[ThetaModel::kShared] = "shared " + across_reason;
      } else {
        shared = std::make_unique<ModelBuilder>(o, curves, bounds,
                                                ThetaModel::kShared);
        shared->FitAcross(usable, *ind, tan.get());
      }
    }
    // The bigger models from the smaller ones' optima: independent from
    // shared (or tanpower), so that the nested likelihoods are ordered.
    if (shared) {
      ind->RefitFrom(*shared);
    } else if (tan) {
      ind->RefitFrom(*tan);
    }
    if (Wants(ThetaModel::kIndependent)) {
      builders[ThetaModel::kIndependent] = std::move(ind);
    }
    if (shared) builders[ThetaModel::kShared] = std::move(shared);
    if (tan) builders[ThetaModel::kTanPower] = std::move(tan);
  }

  // Every kept model's intervals.
  Status FitIntervals() {
    for (auto& [model, b] : builders) {
      RELIEF_RETURN_IF_ERROR(b->ComputeIntervals());
    }
    // Intervals may have moved an optimum: keep the nesting.
    auto find = [&](ThetaModel m) -> ModelBuilder* {
      auto it = builders.find(m);
      return it == builders.end() ? nullptr : it->second.get();
    };
    if (ModelBuilder* sh = find(ThetaModel::kShared)) {
      if (ModelBuilder* tp = find(ThetaModel::kTanPower)) sh->RefitFrom(*tp);
    }
    return Status::Ok();
  }

  // With a prior: the maximum-likelihood fits, whose log-likelihoods the
  // model comparisons use.
  void FitMaximumLikelihood() {
    PsychometricFitOptions ml = o;
    ml.prior = PriorOptions();
    ml.profile = false;
    ml.bootstrap = 0;
    PsychometricFitter inner(ml, curves);
    if (inner.Fit().ok()) {
      for (const ModelFit& m : inner.summary().models) {
        if (m.fitted) ml_loglik[m.model] = m.loglik;
      }
    }
  }

  void Summarise() {
    summary = PsychometricSummary();
    summary.estimator =
        o.prior.enabled ? "maximum a posteriori" : "maximum likelihood";
    summary.warnings = warnings;
    for (ThetaModel model : o.models) {
      auto it = builders.find(model);
      if (it == builders.end() || it->second->parts().empty()) {
        ModelFit fit;
        fit.model = model;
        auto nf = not_fitted.find(model);
        fit.warnings.push_back(nf != not_fitted.end() ? nf->second : "no data");
        summary.models.push_back(std::move(fit));
        continue;
      }
      static const BootstrapResult kNone;
      auto b = boot.find(model);
      summary.models.push_back(
          BuildModelFit(o, *it->second, curves, data_warnings,
                        b == boot.end() ? kNone : b->second));
      ModelFit& fit = summary.models.back();
      if (auto ml = ml_loglik.find(model); ml != ml_loglik.end()) {
        fit.ml_loglik = ml->second;
        fit.aic = 2.0 * fit.num_free_parameters - 2.0 * fit.ml_loglik;
      }
    }
    const std::pair<ThetaModel, ThetaModel> nested[] = {
        {ThetaModel::kShared, ThetaModel::kIndependent},
        {ThetaModel::kTanPower, ThetaModel::kShared},
        {ThetaModel::kTanPower, ThetaModel::kIndependent}};
    for (const auto& [reduced, full] : nested) {
      const ModelFit* r = summary.Find(reduced);
      const ModelFit* f = summary.Find(full);
      if (!r || !f || !r->fitted || !f->fitted) continue;
      ModelComparison c;
      c.reduced = reduced;
      c.full = full;
      c.df = f->num_free_parameters - r->num_free_parameters;
      c.statistic = std::max(0.0, 2.0 * (f->ml_loglik - r->ml_loglik));
      if (c.df > 0) {
        c.p_value = Finite(internal::ChiSquaredSurvival(c.statistic, c.df));
      }
      summary.comparisons.push_back(c);
    }
  }
};

PsychometricFitter::PsychometricFitter(const PsychometricFitOptions& options,
                                       std::vector<CurveData> curves)
    : impl_(std::make_unique<Impl>()) {
  impl_->o = options;
  impl_->curves = std::move(curves);
}

PsychometricFitter::~PsychometricFitter() = default;

const PsychometricSummary& PsychometricFitter::summary() const {
  return impl_->summary;
}

Status PsychometricFitter::Fit() {
  Impl& s = *impl_;
  RELIEF_CHECK(s.o.IsValid(nullptr), "PsychometricFitter needs valid options");
  s.CheckBetaBinomial();
  bool all_theta = false;
  bool tan_ok = false;
  s.ReadCurves(&all_theta, &tan_ok);
  const Status done = s.FitModels(all_theta, tan_ok);
  if (done.ok() && s.o.prior.enabled) s.FitMaximumLikelihood();
  s.fitted = true;
  s.Summarise();
  return done;
}

Status PsychometricFitter::Bootstrap() {
  Impl& s = *impl_;
  RELIEF_CHECK(s.fitted, "Bootstrap() needs Fit() first");
  if (s.o.bootstrap == 0) return Status::Ok();
  Status status;
  for (auto& [model, b] : s.builders) {
    BootstrapResult& r = s.boot[model];
    r.ran = true;
    if (!status.ok()) {
      r.cancelled = true;
      continue;
    }
    status = b->Bootstrap(&r.reps);
    if (!status.ok()) {
      r.cancelled = true;
      continue;
    }
    r.jack = b->Jackknives();
    if (Cancelled(s.o)) {
      r.cancelled = true;
      r.reps.clear();
      r.jack.clear();
      status = Status::Cancelled("bootstrap cancelled");
    }
  }
  s.Summarise();
  return status;
}

PsychometricSummary FitPsychometric(const PsychometricFitOptions& options,
                                    const std::vector<CurveData>& curves) {
  PsychometricFitter fitter(options, curves);
  if (fitter.Fit().ok()) fitter.Bootstrap().IgnoreError();
  return fitter.summary();
}

}  // namespace relief::analysis
