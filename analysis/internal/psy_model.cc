#include "psy_model.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <set>

#include "relief/base/format.h"

namespace relief::analysis::internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<double> Linspace(double a, double b, int n) {
  std::vector<double> v;
  if (!(b > a) || n < 2) {
    v.push_back(a);
    return v;
  }
  for (int i = 0; i < n; ++i) v.push_back(a + (b - a) * i / (n - 1));
  return v;
}

// The values of a free rate the grids try: its bounds, two between, and its
// nominal value (so that a free rate starts where the fixed one would sit).
std::vector<double> RateAxis(const RateOption& r, int inner) {
  std::vector<double> v = Linspace(r.lower, r.upper, inner + 2);
  v.push_back(std::clamp(r.value, r.lower, r.upper));
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

// Distinct levels with trials of a curve, on the scale the family's
// threshold lives on (logs of the positive levels for weibull).
std::vector<double> ScaleLevels(Family family, const CurveData& c) {
  std::set<double> s;
  for (const BinomialPoint& p : c.points) {
    if (p.n == 0) continue;
    if (family == Family::kWeibull) {
      if (p.x > 0) s.insert(std::log(p.x));
    } else {
      s.insert(p.x);
    }
  }
  return {s.begin(), s.end()};
}

// The maximum over a grid: every point of the cartesian product of `axes`
// is written into the parameters `index` of `base`; the best `count` local
// maxima (against their axis neighbours), best first.
std::vector<std::vector<double>> GridPeaks(
    const MleProblem& problem, const std::vector<double>& base,
    const std::vector<int>& index, const std::vector<std::vector<double>>& axes,
    int count) {
  const size_t d = axes.size();
  std::vector<size_t> dims(d), stride(d, 1);
  size_t total = 1;
  for (size_t j = 0; j < d; ++j) {
    dims[j] = axes[j].size();
    total *= dims[j];
  }
  for (size_t j = d; j-- > 1;) stride[j - 1] = stride[j] * dims[j];
  std::vector<double> values(total, -kInf);
  std::vector<double> p = base;
  auto point = [&](size_t i) {
    std::vector<double> q = base;
    for (size_t j = 0; j < d; ++j) {
      q[index[j]] =
          std::clamp(axes[j][(i / stride[j]) % dims[j]],
                     problem.lower[index[j]], problem.upper[index[j]]);
    }
    return q;
  };
  for (size_t i = 0; i < total; ++i) {
    for (size_t j = 0; j < d; ++j) {
      p[index[j]] =
          std::clamp(axes[j][(i / stride[j]) % dims[j]],
                     problem.lower[index[j]], problem.upper[index[j]]);
    }
    const double v = Objective(problem, p);
    if (std::isfinite(v)) values[i] = v;
  }
  std::vector<std::pair<double, size_t>> peaks;
  for (size_t i = 0; i < total; ++i) {
    if (!std::isfinite(values[i])) continue;
    bool peak = true;
    for (size_t j = 0; j < d && peak; ++j) {
      const size_t coord = (i / stride[j]) % dims[j];
      if (coord > 0 && values[i - stride[j]] > values[i]) peak = false;
      if (coord + 1 < dims[j] && values[i + stride[j]] > values[i]) {
        peak = false;
      }
    }
    if (peak) peaks.push_back({values[i], i});
  }
  std::sort(peaks.begin(), peaks.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<size_t> chosen;
  for (size_t k = 0;
       k < peaks.size() && chosen.size() < static_cast<size_t>(count); ++k) {
    chosen.push_back(peaks[k].second);
  }
  // Sparse data have a local maximum for every gap between levels once the
  // curve is a step, and the rates move between them: the best points of
  // the profile over the spread (axis 1: its local maxima) and over every
  // rate (axes 2...: each value) keep the smooth solutions among the
  // starts.
  if (count > 1) {
    for (size_t axis = 1; axis < d; ++axis) {
      std::vector<std::pair<double, size_t>> profile(dims[axis], {-kInf, 0});
      for (size_t i = 0; i < total; ++i) {
        auto& best = profile[(i / stride[axis]) % dims[axis]];
        if (values[i] > best.first) best = {values[i], i};
      }
      for (size_t v = 0; v < dims[axis]; ++v) {
        const bool up = v == 0 || profile[v].first > profile[v - 1].first;
        const bool down =
            v + 1 == dims[axis] || profile[v].first >= profile[v + 1].first;
        if ((axis >= 2 || (up && down)) && std::isfinite(profile[v].first) &&
            std::find(chosen.begin(), chosen.end(), profile[v].second) ==
                chosen.end()) {
          chosen.push_back(profile[v].second);
        }
      }
    }
  }
  // Starts far below the best (a likelihood ratio above e^8) are left out.
  const double best = peaks.empty() ? -kInf : peaks.front().first;
  std::vector<std::vector<double>> out;
  for (size_t i : chosen) {
    if (values[i] >= best - 8.0) out.push_back(point(i));
  }
  if (out.empty()) out.push_back(base);
  return out;
}

void AddWindowTerm(PriorTerm::Kind kind, const ParameterPrior& spec,
                   std::vector<std::pair<int, double>> coef, double offset,
                   bool on_exp, std::vector<PriorTerm>* out) {
  PriorTerm t;
  t.kind = kind;
  t.coef = std::move(coef);
  t.offset = offset;
  t.on_exp = on_exp;
  t.lo = spec.lo;
  t.hi = spec.hi;
  t.fall_lo = spec.fall_lo;
  t.fall_hi = spec.fall_hi;
  t.mean = spec.mean;
  t.sd = spec.sd;
  t.a = spec.a;
  t.b = spec.b;
  out->push_back(std::move(t));
}

// The support of a window or beta term on its v, or the whole line.
void Support(const PriorTerm& t, double* lo, double* hi) {
  *lo = -kInf;
  *hi = kInf;
  if (t.kind == PriorTerm::Kind::kWindow) {
    // Just inside, where the density is still positive.
    *lo = t.lo - 0.999 * t.fall_lo;
    *hi = t.hi + 0.999 * t.fall_hi;
  } else if (t.kind == PriorTerm::Kind::kBeta) {
    *lo = 0.0;
    *hi = 1.0 - 1e-9;
  }
}

// Narrows the bounds of parameter j to where the single-parameter term
// u = offset + c p_j has positive density.
void NarrowBounds(const PriorTerm& t, MleProblem* pr) {
  if (t.coef.size() != 1) return;
  const auto [j, c] = t.coef[0];
  double lo, hi;
  Support(t, &lo, &hi);
  if (t.on_exp) {
    lo = lo > 0 ? std::log(lo) : -kInf;
    hi = hi > 0 ? std::log(hi) : -kInf;
  }
  // u in [lo, hi]  <=>  p_j in [(lo - offset)/c, (hi - offset)/c] (swapped
  // for c < 0).
  double a = (lo - t.offset) / c, b = (hi - t.offset) / c;
  if (c < 0) std::swap(a, b);
  if (std::isfinite(a)) pr->lower[j] = std::max(pr->lower[j], a);
  if (std::isfinite(b)) pr->upper[j] = std::min(pr->upper[j], b);
  if (pr->lower[j] > pr->upper[j]) {
    // Disjoint from the box: keep the box's nearest edge.
    pr->upper[j] = pr->lower[j];
  }
}

std::string Describe(const ParameterPrior& p, const char* name) {
  using S = ParameterPrior::Shape;
  switch (p.shape) {
    case S::kWindow:
      return std::string(name) + ": flat on [" + FormatSignificant(p.lo, 4) +
             ", " + FormatSignificant(p.hi, 4) + "], cosine fall-offs " +
             FormatSignificant(p.fall_lo, 3) + " below and " +
             FormatSignificant(p.fall_hi, 3) + " above";
    case S::kNormal:
      return std::string(name) + ": normal(" + FormatSignificant(p.mean, 4) +
             ", " + FormatSignificant(p.sd, 3) + ")";
    case S::kBeta:
      return std::string(name) + ": beta(" + FormatSignificant(p.a, 3) + ", " +
             FormatSignificant(p.b, 3) + ")";
    case S::kFlat:
    case S::kDefault:
      return std::string(name) + ": flat within its bounds";
  }
  return name;
}

PriorTerm::Kind KindOf(const ParameterPrior& p) {
  using S = ParameterPrior::Shape;
  return p.shape == S::kWindow ? PriorTerm::Kind::kWindow
         : p.shape == S::kBeta ? PriorTerm::Kind::kBeta
                               : PriorTerm::Kind::kNormal;
}

// Adds the threshold prior terms of a part, one per curve, and narrows its
// box.
void AddThresholdPriors(const PsychometricFitOptions& o,
                        const std::vector<CurveData>& curves, Part* part,
                        const Bounds& b) {
  using S = ParameterPrior::Shape;
  const PsyModel& m = *part->model;
  MleProblem& pr = part->problem;
  const PriorOptions& po = o.prior;
  const bool weibull = o.family == Family::kWeibull;
  const bool tan = m.layout() == ThetaModel::kTanPower;
  const double all_lo = weibull ? std::log(b.pmin) : b.xmin;
  const double all_hi = weibull ? std::log(b.pmax) : b.xmax;
  std::vector<std::string> threshold_notes;
  for (size_t c = 0; c < part->curves.size(); ++c) {
    ParameterPrior spec = po.threshold;
    if (spec.shape == S::kFlat) break;
    if (spec.shape == S::kDefault) {
      const std::vector<double> lv =
          ScaleLevels(o.family, curves[part->curves[c]]);
      double lo = lv.empty() ? all_lo : lv.front();
      double hi = lv.empty() ? all_hi : lv.back();
      if (!(hi > lo)) {
        lo = all_lo;
        hi = all_hi;
      }
      if (!(hi > lo)) continue;  // one level in the whole data set
      spec.shape = S::kWindow;
      spec.lo = lo;
      spec.hi = hi;
      spec.fall_lo = spec.fall_hi = 0.5 * (hi - lo);
    }
    std::vector<std::pair<int, double>> coef;
    if (tan) {
      coef = {{0, 1.0}, {1, -m.log_tan(static_cast<int>(c))}};
    } else {
      coef = {{static_cast<int>(c), 1.0}};
    }
    // u is log threshold for tanpower (any family) and for weibull; the
    // prior is stated on the threshold itself except for weibull.
    const bool on_exp = tan && !weibull;
    AddWindowTerm(KindOf(spec), spec, coef, 0.0, on_exp, &pr.priors);
    NarrowBounds(pr.priors.back(), &pr);
    std::string note = Describe(spec, "threshold");
    if (weibull) note += " (natural log of the threshold)";
    if (threshold_notes.empty() || threshold_notes.back() != note) {
      threshold_notes.push_back(note);
    }
  }
  if (threshold_notes.size() == 1) {
    part->prior_notes.push_back(threshold_notes[0]);
  } else if (!threshold_notes.empty()) {
    part->prior_notes.push_back(
        "threshold: per angle, flat on its tested levels with cosine "
        "fall-offs of half their range" +
        std::string(weibull ? " (natural log of the threshold)" : ""));
  }
}

// Adds the width prior term of a part, one on the shared (or the curve's)
// spread, and narrows its box.
void AddWidthPrior(const PsychometricFitOptions& o,
                   const std::vector<CurveData>& curves, Part* part) {
  using S = ParameterPrior::Shape;
  const PsyModel& m = *part->model;
  MleProblem& pr = part->problem;
  const bool weibull = o.family == Family::kWeibull;
  ParameterPrior spec = o.prior.width;
  bool have = spec.shape != S::kFlat;
  if (spec.shape == S::kDefault) {
    double wmin = kInf, wmax = 0.0;
    for (int ci : part->curves) {
      const std::vector<double> lv = ScaleLevels(o.family, curves[ci]);
      for (size_t i = 1; i < lv.size(); ++i) {
        wmin = std::min(wmin, lv[i] - lv[i - 1]);
      }
      if (lv.size() >= 2) wmax = std::max(wmax, lv.back() - lv.front());
    }
    have = wmax > 0 && std::isfinite(wmin) && wmin > 0;
    if (have) {
      spec.shape = S::kWindow;
      // psignifit's: rising from 0 at G to 1 at 2G (or, when 2G > R,
      // from R/2 to R).
      if (2.0 * wmin <= wmax) {
        spec.lo = 2.0 * wmin;
        spec.fall_lo = wmin;
      } else {
        spec.lo = wmax;
        spec.fall_lo = 0.5 * wmax;
      }
      spec.hi = wmax;
      spec.fall_hi = 2.0 * wmax;
    }
  }
  if (have) {
    // w = C beta (C / beta for weibull in log x): u = log w.
    const double lc = std::log(WidthConstant(o.family));
    const double sign = weibull ? -1.0 : 1.0;
    AddWindowTerm(KindOf(spec), spec, {{m.spread(), sign}}, lc, true,
                  &pr.priors);
    NarrowBounds(pr.priors.back(), &pr);
    part->log_jacobian[m.spread()] = sign;
    part->prior_notes.push_back(
        Describe(spec, "width") +
        (weibull ? " (F = 0.05 to 0.95 in natural-log units of x)"
                 : " (x from F = 0.05 to F = 0.95)"));
  }
}

// Adds the prior terms of a part's free guess and lapse rates and of
// tanpower's k, and narrows its box.
void AddRateAndKPriors(const PsychometricFitOptions& o, Part* part) {
  using S = ParameterPrior::Shape;
  const PsyModel& m = *part->model;
  MleProblem& pr = part->problem;
  const PriorOptions& po = o.prior;
  const bool tan = m.layout() == ThetaModel::kTanPower;
  const std::pair<const RateOption*, const ParameterPrior*> rates[] = {
      {&o.guess, &po.guess}, {&o.lapse, &po.lapse}};
  for (int r = 0; r < 2; ++r) {
    const RateOption& rate = *rates[r].first;
    ParameterPrior spec = *rates[r].second;
    if (!rate.free || spec.shape == S::kFlat) continue;
    if (spec.shape == S::kDefault) {
      spec.shape = S::kBeta;
      spec.a = 1.0;
      spec.b = 10.0;
    }
    const int j = r == 0 ? m.guess() : m.lapse();
    AddWindowTerm(KindOf(spec), spec, {{j, 1.0}}, 0.0, false, &pr.priors);
    NarrowBounds(pr.priors.back(), &pr);
    part->prior_notes.push_back(Describe(spec, r == 0 ? "guess" : "lapse"));
  }
  if (tan && (po.k.shape == S::kWindow || po.k.shape == S::kNormal)) {
    AddWindowTerm(KindOf(po.k), po.k, {{1, 1.0}}, 0.0, false, &pr.priors);
    NarrowBounds(pr.priors.back(), &pr);
    part->prior_notes.push_back(Describe(po.k, "k"));
  } else if (tan) {
    part->prior_notes.push_back("k: flat within its bounds");
  }
}

// Adds the prior terms of a part and narrows its box: thresholds, width,
// rates and k, in that order.
void AddPriors(const PsychometricFitOptions& o,
               const std::vector<CurveData>& curves, Part* part,
               const Bounds& b) {
  part->log_jacobian.assign(part->model->num_parameters(), 0.0);
  AddThresholdPriors(o, curves, part, b);
  AddWidthPrior(o, curves, part);
  AddRateAndKPriors(o, part);
}

}  // namespace

double WidthConstant(Family family) {
  switch (family) {
    case Family::kNormal:
      return 2.0 * 1.6448536269514722;  // Phi^-1(0.95) - Phi^-1(0.05)
    case Family::kLogistic:
      return 2.0 * std::log(19.0);
    case Family::kWeibull:
    case Family::kGumbel:
      return std::log(-std::log(0.05)) - std::log(-std::log(0.95));
  }
  return 1.0;
}

PsyModel::PsyModel(Family family, ThetaModel layout, int num_curves,
                   std::vector<double> log_tan, bool has_rho)
    : family_(family),
      layout_(layout),
      num_curves_(num_curves),
      num_loc_(layout == ThetaModel::kTanPower ? 2 : num_curves),
      log_tan_(std::move(log_tan)),
      has_rho_(has_rho) {}

double PsyModel::Threshold(const double* p, int c, double* dt) const {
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

double PsyModel::PsiAt(const double* p, int c, double x, double* grad) const {
  const double beta = std::exp(p[spread()]);
  const double g = p[guess()];
  const double l = p[lapse()];
  const double scale = 1.0 - g - l;
  // The threshold's gradient touches at most two location parameters.
  double t;
  double dt0 = 0.0, dt1 = 0.0;
  int j0 = -1, j1 = -1;
  if (layout_ == ThetaModel::kTanPower) {
    t = std::exp(p[0] - p[1] * log_tan_[c]);
    j0 = 0;
    j1 = 1;
    dt0 = t;
    dt1 = -t * log_tan_[c];
  } else if (family_ == Family::kWeibull) {
    t = std::exp(p[c]);
    j0 = c;
    dt0 = t;
  } else {
    t = p[c];
    j0 = c;
    dt0 = 1.0;
  }
  if (!std::isfinite(t) || !std::isfinite(beta) || !(beta > 0) ||
      (family_ == Family::kWeibull && !(t > 0))) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (!grad) {
    // Without derivatives: F alone (the grids and line searches).
    return g + scale * SigmoidF(family_, x, AlphaForThreshold(family_, t, beta),
                                beta);
  }
  const SigmoidAtThreshold e = EvaluateAtThreshold(family_, x, t, beta);
  {
    std::fill(grad, grad + num_parameters(), 0.0);
    grad[j0] = scale * e.df_dthreshold * dt0;
    if (j1 >= 0) grad[j1] = scale * e.df_dthreshold * dt1;
    grad[spread()] = scale * e.df_dbeta * beta;
    grad[guess()] = 1.0 - e.f;
    grad[lapse()] = -e.f;
  }
  return g + scale * e.f;
}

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
  b.pmin = pmin;
  b.pmax = pmax;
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

namespace {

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

}  // namespace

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
  part->log_jacobian.assign(np, 0.0);
  if (o.prior.enabled) AddPriors(o, curves, part.get(), b);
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

std::vector<std::vector<double>> GridStarts(const PsychometricFitOptions& o,
                                            const PsyModel& m,
                                            const MleProblem& pr,
                                            const Bounds& b, int count) {
  std::vector<double> base = DefaultStart(o, m);
  for (size_t j = 0; j < base.size(); ++j) {
    base[j] = std::clamp(base[j], pr.lower[j], pr.upper[j]);
  }
  // Location: dense over the data (a quarter of their range beyond), then
  // out to the box's edges.
  double dlo, dhi;
  if (o.family == Family::kWeibull) {
    dlo = std::log(b.pmin);
    dhi = std::log(b.pmax);
  } else {
    dlo = b.xmin;
    dhi = b.xmax;
  }
  double span = dhi - dlo;
  if (!(span > 0))
    span = o.family == Family::kWeibull ? 1.0 : std::max(std::fabs(dhi), 1.0);
  std::vector<double> loc = Linspace(dlo - 0.25 * span, dhi + 0.25 * span, 17);
  for (double f : {1.0, 3.0}) {
    loc.push_back(dlo - f * span);
    loc.push_back(dhi + f * span);
  }
  loc.push_back(pr.lower[0]);
  loc.push_back(pr.upper[0]);
  for (double& v : loc) v = std::clamp(v, pr.lower[0], pr.upper[0]);
  std::sort(loc.begin(), loc.end());
  loc.erase(std::unique(loc.begin(), loc.end()), loc.end());
  std::vector<std::vector<double>> axes = {
      loc, Linspace(pr.lower[m.spread()], pr.upper[m.spread()], 14)};
  std::vector<int> index = {0, m.spread()};
  if (o.guess.free) {
    axes.push_back(RateAxis(o.guess, 2));
    index.push_back(m.guess());
  }
  if (o.lapse.free) {
    axes.push_back(RateAxis(o.lapse, 1));
    index.push_back(m.lapse());
  }
  return GridPeaks(pr, base, index, axes, count);
}

namespace {

// Near a step (a steep spread) the tan-power likelihood has needles where a
// coarse grid cannot see them: a threshold that falls exactly on a level
// gives that level a success rate between the guess and 1 - lapse, and two
// angles' thresholds on levels fix (log kappa, k). Every such vertex (two
// observations at positive levels on different angles) is tried at steep
// spreads and the grid's rates; the best two become starts
// (docs/ANALYSIS.md "Reaching the maximum").
std::vector<std::vector<double>> StepVertexStarts(
    const PsychometricFitOptions& o, const Part& part,
    const std::vector<double>& base) {
  const PsyModel& m = *part.model;
  const MleProblem& pr = part.problem;
  struct Level {
    double log_x, log_tan;
    int curve;
  };
  std::vector<Level> levels;
  std::set<std::pair<int, double>> seen;
  for (size_t i = 0; i < pr.n.size(); ++i) {
    const int ii = static_cast<int>(i);
    if (pr.n[i] == 0 || !(m.x_of(ii) > 0)) continue;
    if (!seen.insert({m.curve_of(ii), m.x_of(ii)}).second) continue;
    levels.push_back(
        {std::log(m.x_of(ii)), m.log_tan(m.curve_of(ii)), m.curve_of(ii)});
  }
  const double lo = pr.lower[m.spread()], hi = pr.upper[m.spread()];
  const std::vector<double> steep =
      o.family == Family::kWeibull
          ? std::vector<double>{hi - 0.2 * (hi - lo), hi - 0.35 * (hi - lo)}
          : std::vector<double>{lo + 0.3 * (hi - lo), lo + 0.45 * (hi - lo)};
  const std::vector<double> lapses = o.lapse.free
                                         ? RateAxis(o.lapse, 2)
                                         : std::vector<double>{base[m.lapse()]};
  std::vector<std::pair<double, std::vector<double>>> tried;
  std::vector<double> p = base;
  for (size_t u = 0; u < levels.size(); ++u) {
    for (size_t w = u + 1; w < levels.size(); ++w) {
      const Level& a = levels[u];
      const Level& b = levels[w];
      if (a.curve == b.curve || a.log_tan == b.log_tan) continue;
      // log x = log kappa - k log tan(theta) at both.
      const double k = (a.log_x - b.log_x) / (b.log_tan - a.log_tan);
      const double logk = a.log_x + k * a.log_tan;
      if (k < pr.lower[1] || k > pr.upper[1] || logk < pr.lower[0] ||
          logk > pr.upper[0]) {
        continue;
      }
      p[0] = logk;
      p[1] = k;
      for (double sp : steep) {
        p[m.spread()] = sp;
        for (double l : lapses) {
          p[m.lapse()] =
              std::clamp(l, pr.lower[m.lapse()], pr.upper[m.lapse()]);
          const double v = Objective(pr, p);
          if (std::isfinite(v)) tried.push_back({v, p});
        }
      }
    }
  }
  std::sort(tried.begin(), tried.end(),
            [](const auto& x, const auto& y) { return x.first > y.first; });
  std::vector<std::vector<double>> starts;
  for (const auto& [v, q] : tried) {
    if (starts.size() == 2) break;
    // A second vertex, not the first at another spread or rate.
    if (!starts.empty() && starts[0][0] == q[0] && starts[0][1] == q[1]) {
      continue;
    }
    starts.push_back(q);
  }
  return starts;
}

}  // namespace

std::vector<std::vector<double>> TanPowerGridStarts(
    const PsychometricFitOptions& o, const Part& part, int count) {
  const PsyModel& m = *part.model;
  const MleProblem& pr = part.problem;
  std::vector<double> base = DefaultStart(o, m);
  for (size_t j = 0; j < base.size(); ++j) {
    base[j] = std::clamp(base[j], pr.lower[j], pr.upper[j]);
  }
  double pmin = kInf, pmax = -kInf;
  for (size_t i = 0; i < pr.n.size(); ++i) {
    if (pr.n[i] > 0 && m.x_of(static_cast<int>(i)) > 0) {
      pmin = std::min(pmin, m.x_of(static_cast<int>(i)));
      pmax = std::max(pmax, m.x_of(static_cast<int>(i)));
    }
  }
  if (!std::isfinite(pmin)) return {base};
  std::vector<std::vector<double>> axes = {
      Linspace(std::log(pmin) - 1.0, std::log(pmax) + 1.0, 11),
      {-0.5, 0.0, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0},
      Linspace(pr.lower[m.spread()], pr.upper[m.spread()], 6)};
  std::vector<int> index = {0, 1, m.spread()};
  if (o.guess.free) {
    axes.push_back(RateAxis(o.guess, 1));
    index.push_back(m.guess());
  }
  if (o.lapse.free) {
    axes.push_back(RateAxis(o.lapse, 1));
    index.push_back(m.lapse());
  }
  std::vector<std::vector<double>> starts =
      GridPeaks(pr, base, index, axes, count);
  for (auto& s : StepVertexStarts(o, part, base)) {
    starts.push_back(std::move(s));
  }
  return starts;
}

void ComputeCovariance(Part* part) {
  const int np = part->model->num_parameters();
  part->use.assign(np, 0);
  for (int j = 0; j < np; ++j) {
    part->use[j] = !part->problem.fixed[j] && !part->result.at_bound[j];
  }
  // Thresholds, spread, kappa and k must be located by the data; the rates
  // live in their own narrow ranges.
  std::vector<char> located(np, 0);
  for (int j = 0; j <= part->model->spread(); ++j) located[j] = 1;
  part->cov_ok = Covariance(part->problem, part->result.p, part->use,
                            &part->cov, &located);
}

int QuantitiesPerCurve(const PsychometricFitOptions& o) {
  return kQCriteria + static_cast<int>(o.criteria.size());
}

std::vector<double> Quantities(const PsychometricFitOptions& o,
                               const PsyModel& m,
                               const std::vector<double>& p) {
  const int per = QuantitiesPerCurve(o);
  const int nc = m.num_curves();
  std::vector<double> q;
  q.reserve(per * nc + 2);
  for (int c = 0; c < nc; ++c) {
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

std::vector<std::optional<double>> QuantitySe(const PsychometricFitOptions& o,
                                              const Part& part) {
  const std::vector<double>& p = part.result.p;
  const int np = static_cast<int>(p.size());
  const std::vector<double> q0 = Quantities(o, *part.model, p);
  std::vector<std::optional<double>> se(q0.size());
  if (!part.cov_ok) return se;
  // Which quantities each parameter touches: a curve's own quantities
  // depend on its location (shared) and on the shared parameters, so the
  // delta method stays linear in the number of curves.
  const PsyModel& m = *part.model;
  const int per = QuantitiesPerCurve(o);
  std::vector<std::vector<double>> jac(np);
  for (int j = 0; j < np; ++j) {
    if (!part.use[j]) continue;
    const double h = 1e-6 * std::max(std::fabs(p[j]), 1e-2);
    std::vector<double> a = p;
    std::vector<double> b = p;
    a[j] += h;
    b[j] -= h;
    jac[j].assign(q0.size(), 0.0);
    const bool local = m.layout() != ThetaModel::kTanPower && j < m.num_loc();
    if (local) {
      // Only curve j's quantities move.
      const double t_a = m.Threshold(a.data(), j, nullptr);
      const double t_b = m.Threshold(b.data(), j, nullptr);
      const double beta = std::exp(p[m.spread()]);
      auto curve_q = [&](double t) {
        const double alpha = AlphaForThreshold(o.family, t, beta);
        std::vector<double> v = {t,
                                 SlopeAtThreshold(o.family, alpha, beta),
                                 alpha,
                                 beta,
                                 p[m.guess()],
                                 p[m.lapse()],
                                 m.rho() >= 0 ? p[m.rho()] : 0.0};
        for (double crit : o.criteria) {
          v.push_back(ThresholdAt(o.family, alpha, beta, crit));
        }
        return v;
      };
      const std::vector<double> qa = curve_q(t_a), qb = curve_q(t_b);
      for (int r = 0; r < per; ++r) {
        jac[j][j * per + r] = (qa[r] - qb[r]) / (2 * h);
      }
      continue;
    }
    const std::vector<double> qa = Quantities(o, m, a);
    const std::vector<double> qb = Quantities(o, m, b);
    for (size_t r = 0; r < q0.size(); ++r) {
      jac[j][r] = (qa[r] - qb[r]) / (2 * h);
    }
  }
  for (size_t r = 0; r < q0.size(); ++r) {
    double v = 0.0;
    for (int a = 0; a < np; ++a) {
      if (!part.use[a] || jac[a][r] == 0.0) continue;
      for (int b = 0; b < np; ++b) {
        if (!part.use[b] || jac[b][r] == 0.0) continue;
        v += jac[a][r] * part.cov[a * np + b] * jac[b][r];
      }
    }
    if (std::isfinite(v) && v >= 0) se[r] = std::sqrt(v);
  }
  return se;
}

QuantityFunctional MakeFunctional(const Part& part, int c, int quantity) {
  const PsyModel& m = *part.model;
  const MleProblem& pr = part.problem;
  const int np = m.num_parameters();
  QuantityFunctional q;
  q.f.a.assign(np, 0.0);
  const bool tan = m.layout() == ThetaModel::kTanPower;
  const bool weibull = m.family() == Family::kWeibull;
  auto log_threshold = [&](double w) {
    // Adds w * (log threshold of curve c) to a.
    if (tan) {
      q.f.a[0] += w;
      q.f.a[1] -= w * m.log_tan(c);
    } else {
      q.f.a[c] += w;
    }
  };
  if (quantity == kQThreshold) {
    if (tan) {
      log_threshold(1.0);
      q.exp = true;
      q.f.pivot = 0;
    } else {
      q.f.a[c] = 1.0;
      q.exp = weibull;
      q.f.pivot = c;
    }
  } else if (quantity == kQSlope) {
    // log slope: linear in log beta and, for weibull, log threshold.
    q.exp = true;
    q.f.pivot = m.spread();
    switch (m.family()) {
      case Family::kNormal:
        q.f.a[m.spread()] = -1.0;
        q.f.offset = -0.5 * std::log(2.0 * M_PI);
        break;
      case Family::kLogistic:
        q.f.a[m.spread()] = -1.0;
        q.f.offset = -std::log(4.0);
        break;
      case Family::kGumbel:
        q.f.a[m.spread()] = -1.0;
        q.f.offset = std::log(0.5 * std::log(2.0));
        break;
      case Family::kWeibull:
        q.f.a[m.spread()] = 1.0;
        q.f.offset = std::log(0.5 * std::log(2.0));
        log_threshold(-1.0);
        break;
    }
  } else if (quantity == -1) {  // kappa
    q.f.a[0] = 1.0;
    q.exp = true;
    q.f.pivot = 0;
  } else {  // k
    q.f.a[1] = 1.0;
    q.f.pivot = 1;
  }
  q.u_lo = q.u_hi = q.f.offset;
  for (int j = 0; j < np; ++j) {
    const double a = q.f.a[j];
    if (a == 0.0) continue;
    const double lo = pr.fixed[j] ? pr.lower[j] : pr.lower[j];
    const double hi = pr.upper[j];
    q.u_lo += a > 0 ? a * lo : a * hi;
    q.u_hi += a > 0 ? a * hi : a * lo;
  }
  return q;
}

std::vector<std::string> DataWarnings(const CurveData& c, int64_t* n_trials,
                                      int* n_levels) {
  std::vector<std::string> w;
  std::map<double, std::pair<int64_t, int64_t>> by_x;
  int64_t n = 0;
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
  } else if (binary && monotone && by_x.size() > 1) {
    w.push_back(
        "complete separation (proportions jump from 0 to 1): the spread runs "
        "to its bound and the threshold is only bracketed");
  }
  return w;
}

}  // namespace relief::analysis::internal
