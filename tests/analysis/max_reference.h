// A corpus of simulated psychometric data sets (sparse and dense designs)
// and an independent reference for their maximum likelihood: a dense grid
// over the fit's parameter box, refined by Nelder-Mead from the grid's best
// local maxima. Written apart from analysis/ (its own log-likelihood, its
// own optimiser) so that it can say when a fit stops short of the maximum.
// Used by psychometric_fit_test (a small corpus) and bench/fit_maxima.cc
// (the full one).
#ifndef RELIEF_TESTS_ANALYSIS_MAX_REFERENCE_H_
#define RELIEF_TESTS_ANALYSIS_MAX_REFERENCE_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "relief/analysis/psychometric_fit.h"

namespace relief::analysis::reference {

/// One data set of the corpus with the options it is fitted with.
struct CorpusCase {
  std::string design;
  int index = 0;
  PsychometricFitOptions options;
  std::vector<CurveData> curves;
};

/// The designs (each `sets` data sets):
///   protocol  protocols/roughness-2afc.toml's old levels (0 ... 0.12, 10
///             trials each) at 20, 40, 60, 75 degrees, the default simulated
///             observer (weibull, kappa 0.05, k 1, beta 3, lapse 0.02), 2AFC;
///             fitted weibull, guess 0.5, lapse free in [0, 0.06]
///   protocol-normal  the same data fitted with the normal family
///   sparse    5 levels x 5 trials around random thresholds, 2AFC, weibull
///   dense     7 levels x 60 trials, 2AFC, logistic, lapse free
///   yesno     6 levels x 20 trials, guess = lapse = 0, normal (probit)
///   freeguess 6 levels x 15 trials, guess free in [0, 0.5], lapse free,
///             gumbel
/// Every case fits the independent model; the protocol cases also tanpower.
inline std::vector<CorpusCase> MakeCorpus(int sets, std::uint64_t seed) {
  std::vector<CorpusCase> out;
  std::mt19937_64 rng(seed);
  auto simulate = [&](Family f, double t, double beta, double guess,
                      double lapse, const std::vector<double>& xs, int n) {
    std::vector<BinomialPoint> pts;
    const double alpha = AlphaForThreshold(f, t, beta);
    for (double x : xs) {
      std::binomial_distribution<int> bin(n,
                                          Psi(f, x, alpha, beta, guess, lapse));
      pts.push_back({x, n, bin(rng)});
    }
    return pts;
  };
  PsychometricFitOptions two_afc;
  two_afc.guess = {false, 0.5, 0.0, 0.5};
  two_afc.lapse = {true, 0.0, 0.0, 0.06};
  two_afc.band_points = 2;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int i = 0; i < sets; ++i) {
    CorpusCase c;
    c.design = "protocol";
    c.index = i;
    c.options = two_afc;
    c.options.family = Family::kWeibull;
    c.options.models = {ThetaModel::kIndependent, ThetaModel::kTanPower};
    for (double th : {20.0, 40.0, 60.0, 75.0}) {
      c.curves.push_back(
          {th, simulate(Family::kWeibull, TanPowerThreshold(0.05, 1.0, th), 3.0,
                        0.5, 0.02, {0.0, 0.02, 0.04, 0.06, 0.09, 0.12}, 10)});
    }
    out.push_back(c);
    c.design = "protocol-normal";
    c.options.family = Family::kNormal;
    out.push_back(c);
  }
  for (int i = 0; i < sets; ++i) {
    CorpusCase c;
    c.design = "sparse";
    c.index = i;
    c.options = two_afc;
    c.options.family = Family::kWeibull;
    c.options.models = {ThetaModel::kIndependent};
    const double t = 0.02 + 0.1 * u01(rng);
    c.curves.push_back(
        {std::nullopt, simulate(Family::kWeibull, t, 2.0 + 2.0 * u01(rng), 0.5,
                                0.03 * u01(rng),
                                {0.4 * t, 0.7 * t, t, 1.4 * t, 2.0 * t}, 5)});
    out.push_back(c);
  }
  for (int i = 0; i < sets; ++i) {
    CorpusCase c;
    c.design = "dense";
    c.index = i;
    c.options = two_afc;
    c.options.family = Family::kLogistic;
    c.options.models = {ThetaModel::kIndependent};
    const double t = 0.05 + 0.05 * u01(rng);
    std::vector<double> xs;
    for (int j = 0; j < 7; ++j) xs.push_back(t * (0.4 + 0.2 * j));
    c.curves.push_back(
        {std::nullopt, simulate(Family::kLogistic, t, 0.1 * t * (1 + u01(rng)),
                                0.5, 0.04 * u01(rng), xs, 60)});
    out.push_back(c);
  }
  for (int i = 0; i < sets; ++i) {
    CorpusCase c;
    c.design = "yesno";
    c.index = i;
    c.options.family = Family::kNormal;
    c.options.models = {ThetaModel::kIndependent};
    c.options.band_points = 2;
    const double t = -1.0 + 2.0 * u01(rng);
    c.curves.push_back(
        {std::nullopt, simulate(Family::kNormal, t, 0.3 + 0.7 * u01(rng), 0.0,
                                0.0, {-2, -1.2, -0.4, 0.4, 1.2, 2}, 20)});
    out.push_back(c);
  }
  for (int i = 0; i < sets; ++i) {
    CorpusCase c;
    c.design = "freeguess";
    c.index = i;
    c.options.family = Family::kGumbel;
    c.options.guess = {true, 0.0, 0.0, 0.5};
    c.options.lapse = {true, 0.0, 0.0, 0.06};
    c.options.models = {ThetaModel::kIndependent};
    c.options.band_points = 2;
    const double t = 1.0 + u01(rng);
    std::vector<double> xs;
    for (int j = 0; j < 6; ++j) xs.push_back(0.3 + 0.5 * j);
    c.curves.push_back(
        {std::nullopt, simulate(Family::kGumbel, t, 0.2 + 0.4 * u01(rng),
                                0.5 * u01(rng), 0.03 * u01(rng), xs, 15)});
    out.push_back(c);
  }
  return out;
}

/// log C(n, k) + k log psi + (n - k) log(1 - psi), psi clamped to
/// [1e-12, 1 - 1e-12], summed over the points.
inline double LogLik(const std::vector<BinomialPoint>& pts,
                     const std::function<double(double)>& psi_of_x) {
  double ll = 0.0;
  for (const BinomialPoint& p : pts) {
    if (p.n == 0) continue;
    const double psi = std::clamp(psi_of_x(p.x), 1e-12, 1.0 - 1e-12);
    ll += std::lgamma(p.n + 1.0) - std::lgamma(p.k + 1.0) -
          std::lgamma(p.n - p.k + 1.0) + p.k * std::log(psi) +
          (p.n - p.k) * std::log1p(-psi);
  }
  return ll;
}

/// A box in the fit's working parameters.
struct Box {
  std::vector<double> lo, hi;
};

/// Nelder-Mead on f (to be maximised) inside the box (points are clamped
/// to it), restarted until it stops improving.
inline std::vector<double> NelderMead(
    const std::function<double(const std::vector<double>&)>& f,
    std::vector<double> x, const Box& box, double* best) {
  const size_t d = x.size();
  auto clamp = [&](std::vector<double> v) {
    for (size_t j = 0; j < d; ++j)
      v[j] = std::clamp(v[j], box.lo[j], box.hi[j]);
    return v;
  };
  x = clamp(x);
  double fx = f(x);
  for (int restart = 0; restart < 12; ++restart) {
    std::vector<std::vector<double>> s(d + 1, x);
    std::vector<double> fs(d + 1, fx);
    for (size_t j = 0; j < d; ++j) {
      const double step = std::max(1e-3 * (box.hi[j] - box.lo[j]),
                                   0.05 * std::fabs(x[j]) + 1e-9);
      s[j + 1][j] += (x[j] + step <= box.hi[j]) ? step : -step;
      s[j + 1] = clamp(s[j + 1]);
      fs[j + 1] = f(s[j + 1]);
    }
    for (int it = 0; it < 4000; ++it) {
      std::vector<size_t> order(d + 1);
      for (size_t j = 0; j <= d; ++j) order[j] = j;
      std::sort(order.begin(), order.end(),
                [&](size_t a, size_t b) { return fs[a] > fs[b]; });
      const size_t hi = order[0], lo = order[d], lo2 = order[d - 1];
      if (std::fabs(fs[hi] - fs[lo]) < 1e-13) break;
      std::vector<double> c(d, 0.0);
      for (size_t j = 0; j <= d; ++j) {
        if (j == lo) continue;
        for (size_t q = 0; q < d; ++q) c[q] += s[j][q] / d;
      }
      auto along = [&](double t) {
        std::vector<double> v(d);
        for (size_t q = 0; q < d; ++q) v[q] = c[q] + t * (s[lo][q] - c[q]);
        return clamp(v);
      };
      const std::vector<double> r = along(-1.0);
      const double fr = f(r);
      if (fr > fs[hi]) {
        const std::vector<double> e = along(-2.0);
        const double fe = f(e);
        if (fe > fr) {
          s[lo] = e;
          fs[lo] = fe;
        } else {
          s[lo] = r;
          fs[lo] = fr;
        }
      } else if (fr > fs[lo2]) {
        s[lo] = r;
        fs[lo] = fr;
      } else {
        const std::vector<double> k = along(fr > fs[lo] ? -0.5 : 0.5);
        const double fk = f(k);
        if (fk > std::max(fr, fs[lo])) {
          s[lo] = k;
          fs[lo] = fk;
        } else {
          for (size_t j = 0; j <= d; ++j) {
            if (j == hi) continue;
            for (size_t q = 0; q < d; ++q) {
              s[j][q] = s[hi][q] + 0.5 * (s[j][q] - s[hi][q]);
            }
            s[j] = clamp(s[j]);
            fs[j] = f(s[j]);
          }
        }
      }
    }
    size_t top = 0;
    for (size_t j = 1; j <= d; ++j) {
      if (fs[j] > fs[top]) top = j;
    }
    const bool improved = fs[top] > fx + 1e-12;
    if (fs[top] > fx) {
      x = s[top];
      fx = fs[top];
    }
    if (!improved && restart > 1) break;
  }
  *best = fx;
  return x;
}

/// The maximum of f over a grid (axes given), refined by Nelder-Mead from
/// the `refine` best grid points that are local maxima of the grid.
inline double GridMaximum(
    const std::function<double(const std::vector<double>&)>& f,
    const std::vector<std::vector<double>>& axes, const Box& box,
    int refine = 6, std::vector<double>* argmax = nullptr) {
  const size_t d = axes.size();
  std::vector<size_t> dims(d);
  size_t total = 1;
  for (size_t j = 0; j < d; ++j) {
    dims[j] = axes[j].size();
    total *= dims[j];
  }
  std::vector<double> values(total);
  std::vector<double> x(d);
  for (size_t i = 0; i < total; ++i) {
    size_t r = i;
    for (size_t j = d; j-- > 0;) {
      x[j] = axes[j][r % dims[j]];
      r /= dims[j];
    }
    values[i] = f(x);
  }
  // Local maxima of the grid (against the 2d axis neighbours).
  std::vector<std::pair<double, size_t>> peaks;
  std::vector<size_t> stride(d, 1);
  for (size_t j = d - 1; j-- > 0;) stride[j] = stride[j + 1] * dims[j + 1];
  for (size_t i = 0; i < total; ++i) {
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
  double best = -std::numeric_limits<double>::infinity();
  for (size_t p = 0; p < peaks.size() && p < static_cast<size_t>(refine); ++p) {
    size_t r = peaks[p].second;
    for (size_t j = d; j-- > 0;) {
      x[j] = axes[j][r % dims[j]];
      r /= dims[j];
    }
    double v = 0.0;
    const std::vector<double> at = NelderMead(f, x, box, &v);
    if (v > best) {
      best = v;
      if (argmax) *argmax = at;
    }
  }
  return best;
}

inline std::vector<double> Linspace(double a, double b, int n) {
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) v[i] = n == 1 ? a : a + (b - a) * i / (n - 1);
  return v;
}

/// The fit's parameter box (docs/ANALYSIS.md "Fitting"), for a curve or
/// curves: threshold (log threshold for weibull) and log beta.
struct FitBox {
  double loc_lo, loc_hi, spread_lo, spread_hi, logk_lo, logk_hi;
};

inline FitBox MakeFitBox(Family family, const std::vector<CurveData>& curves) {
  double xmin = 1e300, xmax = -1e300, pmin = 1e300, pmax = -1e300;
  for (const CurveData& c : curves) {
    for (const BinomialPoint& p : c.points) {
      if (p.n == 0) continue;
      xmin = std::min(xmin, p.x);
      xmax = std::max(xmax, p.x);
      if (p.x > 0) {
        pmin = std::min(pmin, p.x);
        pmax = std::max(pmax, p.x);
      }
    }
  }
  double span = xmax - xmin;
  if (!(span > 0)) span = std::max(std::fabs(xmax), 1.0);
  FitBox b;
  if (family == Family::kWeibull) {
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

/// Grid resolution: points along the location, spread and each free rate.
struct GridSize {
  int loc = 240;
  int spread = 120;
  int rate = 7;
  int k = 81;  // tanpower exponent, over [-3, 5]
};

/// The reference maximum log-likelihood of one curve under the independent
/// model with the options' family, guess and lapse.
inline double CurveMaximum(const PsychometricFitOptions& o,
                           const CurveData& curve, const FitBox& b,
                           const GridSize& g = {},
                           std::vector<double>* argmax = nullptr) {
  const bool weibull = o.family == Family::kWeibull;
  auto f = [&](const std::vector<double>& p) {
    const double t = weibull ? std::exp(p[0]) : p[0];
    const double beta = std::exp(p[1]);
    const double guess = o.guess.free ? p[2] : o.guess.value;
    const double lapse = o.lapse.free ? p[o.guess.free ? 3 : 2] : o.lapse.value;
    const double alpha = AlphaForThreshold(o.family, t, beta);
    return LogLik(curve.points, [&](double x) {
      return Psi(o.family, x, alpha, beta, guess, lapse);
    });
  };
  std::vector<std::vector<double>> axes = {
      Linspace(b.loc_lo, b.loc_hi, g.loc),
      Linspace(b.spread_lo, b.spread_hi, g.spread)};
  Box box{{b.loc_lo, b.spread_lo}, {b.loc_hi, b.spread_hi}};
  for (const RateOption* r : {&o.guess, &o.lapse}) {
    if (!r->free) continue;
    axes.push_back(Linspace(r->lower, r->upper, g.rate));
    box.lo.push_back(r->lower);
    box.hi.push_back(r->upper);
  }
  return GridMaximum(f, axes, box, 6, argmax);
}

/// The reference maximum of the tanpower model over the curves (every
/// curve with an angle in (0, 90)): log kappa x k x log beta x free rates;
/// the grid spans k in [-3, 5] and log kappa over the positive levels' range
/// widened by a factor e^2, Nelder-Mead the whole box.
inline double TanPowerMaximum(const PsychometricFitOptions& o,
                              const std::vector<CurveData>& curves,
                              const FitBox& b, const GridSize& g = {},
                              std::vector<double>* argmax = nullptr) {
  std::vector<double> log_tan;
  double pmin = 1e300, pmax = -1e300;
  for (const CurveData& c : curves) {
    log_tan.push_back(std::log(std::tan(*c.theta_deg * M_PI / 180.0)));
    for (const BinomialPoint& p : c.points) {
      if (p.n > 0 && p.x > 0) {
        pmin = std::min(pmin, p.x);
        pmax = std::max(pmax, p.x);
      }
    }
  }
  auto f = [&](const std::vector<double>& p) {
    const double beta = std::exp(p[2]);
    const double guess = o.guess.free ? p[3] : o.guess.value;
    const double lapse = o.lapse.free ? p[o.guess.free ? 4 : 3] : o.lapse.value;
    double ll = 0.0;
    for (size_t c = 0; c < curves.size(); ++c) {
      const double t = std::exp(p[0] - p[1] * log_tan[c]);
      const double alpha = AlphaForThreshold(o.family, t, beta);
      ll += LogLik(curves[c].points, [&](double x) {
        return Psi(o.family, x, alpha, beta, guess, lapse);
      });
    }
    return ll;
  };
  std::vector<std::vector<double>> axes = {
      Linspace(std::log(pmin) - 2, std::log(pmax) + 2, g.loc / 3),
      Linspace(-3.0, 5.0, g.k),
      Linspace(b.spread_lo, b.spread_hi, g.spread / 4)};
  Box box{{b.logk_lo, -20.0, b.spread_lo}, {b.logk_hi, 20.0, b.spread_hi}};
  for (const RateOption* r : {&o.guess, &o.lapse}) {
    if (!r->free) continue;
    axes.push_back(Linspace(r->lower, r->upper, std::max(3, g.rate / 2)));
    box.lo.push_back(r->lower);
    box.hi.push_back(r->upper);
  }
  return GridMaximum(f, axes, box, 6, argmax);
}

}  // namespace relief::analysis::reference

#endif  // RELIEF_TESTS_ANALYSIS_MAX_REFERENCE_H_
