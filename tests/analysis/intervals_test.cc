// Intervals that mean what they say: profile likelihood against an
// independent computation, unbounded sides named, Wald withheld where the
// information is near singular, bootstrap percentile and BCa, posterior
// intervals against a brute-force posterior, and the priors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include "relief/analysis/prior.h"
#include "relief/analysis/psychometric_fit.h"

namespace relief::analysis {
namespace {

double LogLik(Family f, const std::vector<BinomialPoint>& pts, double t,
              double beta, double guess = 0.0, double lapse = 0.0) {
  const double alpha = AlphaForThreshold(f, t, beta);
  double ll = 0.0;
  for (const BinomialPoint& p : pts) {
    const double psi =
        std::clamp(Psi(f, p.x, alpha, beta, guess, lapse), 1e-12, 1 - 1e-12);
    ll += std::lgamma(p.n + 1.0) - std::lgamma(p.k + 1.0) -
          std::lgamma(p.n - p.k + 1.0) + p.k * std::log(psi) +
          (p.n - p.k) * std::log1p(-psi);
  }
  return ll;
}

// max over x in [a, b] of f by golden section (f unimodal there).
double GoldenMax(const std::function<double(double)>& f, double a, double b) {
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = f(c), fd = f(d);
  for (int i = 0; i < 200 && b - a > 1e-12; ++i) {
    if (fc > fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = f(d);
    }
  }
  return std::max(fc, fd);
}

const std::vector<BinomialPoint> kProbit = {{0.02, 40, 3},  {0.05, 40, 9},
                                            {0.08, 40, 17}, {0.11, 40, 26},
                                            {0.14, 40, 33}, {0.17, 40, 38}};

PsychometricFitOptions Probit() {
  PsychometricFitOptions o;
  o.family = Family::kNormal;
  o.models = {ThetaModel::kIndependent};
  return o;
}

TEST(Intervals, ProfileEndsDropTheLikelihoodByTheChiSquaredQuantile) {
  const PsychometricSummary s =
      FitPsychometric(Probit(), {{std::nullopt, kProbit}});
  const CurveFit& c = s.models[0].curves[0];
  ASSERT_EQ(c.threshold.interval, IntervalKind::kProfile);
  ASSERT_TRUE(c.threshold.lo && c.threshold.hi);
  const double best = s.models[0].loglik;
  // Threshold held: maximise over log beta (the test's own likelihood).
  for (double end : {*c.threshold.lo, *c.threshold.hi}) {
    const double prof = GoldenMax(
        [&](double lb) {
          return LogLik(Family::kNormal, kProbit, end, std::exp(lb));
        },
        std::log(1e-3), std::log(1.0));
    EXPECT_NEAR(2 * (best - prof), 3.8414588, 2e-3) << end;
  }
  // Slope held (slope = 1 / (beta sqrt(2 pi))): maximise over the
  // threshold.
  ASSERT_EQ(c.slope.interval, IntervalKind::kProfile);
  for (double end : {*c.slope.lo, *c.slope.hi}) {
    const double beta = 1.0 / (end * std::sqrt(2 * M_PI));
    const double prof = GoldenMax(
        [&](double t) { return LogLik(Family::kNormal, kProbit, t, beta); },
        0.0, 0.2);
    EXPECT_NEAR(2 * (best - prof), 3.8414588, 2e-3) << end;
  }
  // The Wald interval is kept beside it, named.
  const Interval* wald = c.threshold.Find(IntervalKind::kWald);
  ASSERT_NE(wald, nullptr);
  EXPECT_NEAR(*wald->lo, *c.threshold.value - 1.959964 * *c.threshold.se, 1e-9);
}

TEST(Intervals, UnboundedSidesAndUntestedThresholdsAreNamed) {
  PsychometricFitOptions o = Probit();
  o.family = Family::kWeibull;
  o.guess = {false, 0.5, 0.0, 0.5};
  // A step between 0.04 and 0.06, and a curve still near chance at the top.
  const std::vector<CurveData> curves = {
      {20.0, {{0.02, 10, 5}, {0.04, 10, 5}, {0.06, 10, 10}, {0.09, 10, 10}}},
      {40.0, {{0.02, 10, 5}, {0.04, 10, 4}, {0.06, 10, 6}, {0.09, 10, 6}}}};
  const PsychometricSummary s = FitPsychometric(o, curves);
  const CurveFit& step = s.models[0].curves[0];
  auto has = [](const CurveFit& c, const std::string& flag) {
    return std::find(c.flags.begin(), c.flags.end(), flag) != c.flags.end();
  };
  EXPECT_TRUE(has(step, "slope_lower_bound_only"));
  EXPECT_FALSE(step.slope.hi.has_value());
  EXPECT_TRUE(step.slope.lo.has_value());
  const CurveFit& flat = s.models[0].curves[1];
  EXPECT_TRUE(has(flat, "threshold_above_levels"));
  bool said = false;
  for (const std::string& w : flat.warnings) {
    said = said || w.find("threshold above the highest level 0.09") !=
                       std::string::npos;
  }
  EXPECT_TRUE(said);
  // Near-singular information: no standard error, no Wald interval.
  EXPECT_FALSE(flat.threshold.se.has_value());
  EXPECT_EQ(flat.threshold.Find(IntervalKind::kWald), nullptr);
}

TEST(Intervals, BootstrapGivesPercentileAndBca) {
  PsychometricFitOptions o = Probit();
  o.bootstrap = 200;
  o.seed = 3;
  const CurveFit p =
      FitPsychometric(o, {{std::nullopt, kProbit}}).models[0].curves[0];
  const Interval* pc = p.threshold.Find(IntervalKind::kPercentile);
  const Interval* bca = p.threshold.Find(IntervalKind::kBca);
  ASSERT_TRUE(pc && bca);
  EXPECT_LT(*pc->lo, *p.threshold.value);
  EXPECT_GT(*pc->hi, *p.threshold.value);
  EXPECT_LT(*bca->lo, *p.threshold.value);
  EXPECT_GT(*bca->hi, *p.threshold.value);
  // The reported interval stays the profile likelihood's.
  EXPECT_EQ(p.threshold.interval, IntervalKind::kProfile);
  o.bootstrap_kind = BootstrapKind::kNonparametric;
  const CurveFit n =
      FitPsychometric(o, {{std::nullopt, kProbit}}).models[0].curves[0];
  const Interval* npc = n.threshold.Find(IntervalKind::kPercentile);
  ASSERT_NE(npc, nullptr);
  EXPECT_NE(*npc->lo, *pc->lo);
  // Both near the profile interval on these well-behaved data.
  EXPECT_NEAR(*npc->lo, *p.threshold.lo, 0.01);
  EXPECT_NEAR(*npc->hi, *p.threshold.hi, 0.01);
}

// The default prior's density (docs/ANALYSIS.md "Priors"), written out.
double Window(double v, double lo, double hi, double fall_lo, double fall_hi) {
  if (v >= lo && v <= hi) return 1.0;
  const double d = v < lo ? lo - v : v - hi;
  const double f = v < lo ? fall_lo : fall_hi;
  if (d >= f) return 0.0;
  return 0.5 * (1.0 + std::cos(M_PI * d / f));
}

TEST(Intervals, GridPosteriorMatchesABruteForcePosterior) {
  PsychometricFitOptions o = Probit();
  o.prior = DefaultPrior();
  const std::vector<BinomialPoint> pts = {
      {0.0, 8, 1}, {0.05, 8, 3}, {0.1, 8, 4}, {0.15, 8, 7}, {0.2, 8, 8}};
  const CurveFit c =
      FitPsychometric(o, {{std::nullopt, pts}}).models[0].curves[0];
  ASSERT_EQ(c.threshold.interval, IntervalKind::kPosterior);
  ASSERT_TRUE(c.threshold.lo && c.threshold.hi);
  // Brute force over (threshold, width) with the default prior: flat on
  // the levels [0, 0.2] with fall-offs of 0.1; width flat on [0.1, 0.2],
  // from 0 at 0.05, to 0 at 0.6. Width = 2 * 1.6449 * beta.
  const double wc = 2 * 1.6448536269514722;
  std::vector<std::pair<double, double>> mass;
  double total = 0.0, top = -1e300;
  std::vector<std::pair<double, double>> logs;
  for (int i = 0; i <= 800; ++i) {
    const double t = -0.1 + 0.4 * i / 800;
    for (int j = 0; j <= 800; ++j) {
      const double w = 0.05 + 0.55 * j / 800;
      const double prior =
          Window(t, 0.0, 0.2, 0.1, 0.1) * Window(w, 0.1, 0.2, 0.05, 0.4);
      if (prior <= 0) continue;
      const double lp =
          LogLik(Family::kNormal, pts, t, w / wc) + std::log(prior);
      logs.push_back({t, lp});
      top = std::max(top, lp);
    }
  }
  for (const auto& [t, lp] : logs) {
    mass.push_back({t, std::exp(lp - top)});
    total += mass.back().second;
  }
  std::sort(mass.begin(), mass.end());
  auto quantile = [&](double q) {
    double acc = 0.0;
    for (const auto& [t, m] : mass) {
      acc += m;
      if (acc >= q * total) return t;
    }
    return mass.back().first;
  };
  const double lo = quantile(0.025), hi = quantile(0.975);
  EXPECT_NEAR(*c.threshold.lo, lo, 0.02 * (hi - lo));
  EXPECT_NEAR(*c.threshold.hi, hi, 0.02 * (hi - lo));
}

// With the default prior, sparse data of the shipped protocol's kind give
// finite estimates and bounded intervals under every model.
TEST(Intervals, DefaultPriorBoundsEveryInterval) {
  PsychometricFitOptions o;
  o.family = Family::kWeibull;
  o.guess = {false, 0.5, 0.0, 0.5};
  o.lapse = {true, 0.0, 0.0, 0.06};
  o.prior = DefaultPrior();
  auto curve = [](double th, std::vector<int> k) {
    CurveData d{th, {}};
    const double xs[] = {0, 0.02, 0.04, 0.06, 0.09, 0.12};
    for (int i = 0; i < 6; ++i) d.points.push_back({xs[i], 10, k[i]});
    return d;
  };
  const std::vector<CurveData> curves = {
      curve(20, {3, 6, 6, 7, 3, 9}), curve(40, {6, 7, 10, 8, 10, 10}),
      curve(60, {4, 7, 8, 10, 10, 10}), curve(75, {3, 10, 10, 10, 10, 10})};
  const PsychometricSummary s = FitPsychometric(o, curves);
  EXPECT_EQ(s.estimator, "maximum a posteriori");
  for (const ModelFit& m : s.models) {
    SCOPED_TRACE(std::string(ThetaModelName(m.model)));
    ASSERT_TRUE(m.fitted);
    for (const CurveFit& c : m.curves) {
      for (const Estimate* e : {&c.threshold, &c.slope}) {
        ASSERT_TRUE(e->value.has_value());
        EXPECT_EQ(e->interval, IntervalKind::kPosterior);
        ASSERT_TRUE(e->lo && e->hi);
        EXPECT_TRUE(std::isfinite(*e->lo) && std::isfinite(*e->hi));
        EXPECT_LT(*e->lo, *e->hi);
      }
    }
    if (m.model == ThetaModel::kTanPower) {
      ASSERT_TRUE(m.k.lo && m.k.hi && m.kappa.lo && m.kappa.hi);
    }
    EXPECT_FALSE(m.prior.empty());
  }
}

TEST(Intervals, FlatPriorIsMaximumLikelihood) {
  PsychometricFitOptions ml = Probit();
  PsychometricFitOptions flat = Probit();
  flat.prior = DefaultPrior();
  flat.prior.threshold.shape = ParameterPrior::Shape::kFlat;
  flat.prior.width.shape = ParameterPrior::Shape::kFlat;
  const CurveFit a =
      FitPsychometric(ml, {{std::nullopt, kProbit}}).models[0].curves[0];
  const CurveFit b =
      FitPsychometric(flat, {{std::nullopt, kProbit}}).models[0].curves[0];
  EXPECT_NEAR(*a.threshold.value, *b.threshold.value, 1e-7);
  EXPECT_NEAR(*a.beta.value, *b.beta.value, 1e-7);
}

TEST(Priors, FilesAreReadAndBadOnesNamed) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::path(RELIEF_BINARY_DIR) / "tests/analysis/scratch/priors";
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const Result<PriorOptions> ok = ReadPriorFile(
      write("ok.toml",
            "[lapse]\nshape = \"beta\"\na = 2\nb = 50\n[k]\nshape = "
            "\"normal\"\nmean = 1\nsd = 0.5\n[threshold]\nshape = "
            "\"window\"\nrange = [0.01, 0.2]\n"));
  ASSERT_TRUE(ok.ok()) << ok.status().message();
  EXPECT_TRUE(ok->enabled);
  EXPECT_EQ(ok->lapse.shape, ParameterPrior::Shape::kBeta);
  EXPECT_EQ(ok->lapse.b, 50.0);
  EXPECT_EQ(ok->k.shape, ParameterPrior::Shape::kNormal);
  EXPECT_EQ(ok->width.shape, ParameterPrior::Shape::kDefault);
  EXPECT_NEAR(ok->threshold.fall_lo, 0.095, 1e-12);
  struct Case {
    const char* text;
    const char* expect;
  };
  for (const Case& c : {
           Case{"[lapse]\nshape = \"beta\"\na = 0.5\nb = 10\n", "ok.toml:"},
           Case{"[lapse]\nshape = \"beta\"\na = 0.5\nb = 10\n", ">= 1"},
           Case{"[threshold]\nshape = \"window\"\nrange = [0.2, 0.1]\n",
                "lo < hi"},
           Case{"[threshold]\nshape = \"window\"\nrange = [0.1, 0.2]\nsd = "
                "1\n",
                ":4: threshold.sd: not used"},
           Case{"[thresh]\nshape = \"flat\"\n", "unknown table"},
           Case{"[lapse]\nshape = \"normal\"\nmean = 0\nsd = 1\n",
                "rates take"},
           Case{"[k]\nshape = \"window\"\n", "needs 'range'"},
           Case{"[k]\nshape = \"cauchy\"\n", "unknown shape"},
           Case{"[k\nshape = 1\n", "bad.toml:1"},
       }) {
    const Result<PriorOptions> r = ReadPriorFile(write("bad.toml", c.text));
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput);
    if (std::string(c.expect) != "ok.toml:") {
      EXPECT_NE(r.status().message().find(c.expect), std::string::npos)
          << r.status().message();
    }
  }
  std::string deep = "a";
  for (int i = 0; i < 5000; ++i) deep += ".a";
  const Result<PriorOptions> d =
      ReadPriorFile(write("deep.toml", deep + " = 1\n"));
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("too deeply nested"), std::string::npos);
  EXPECT_FALSE(ParsePriorOption((dir / "missing.toml").string()).ok());
  EXPECT_FALSE(ParsePriorOption("none")->enabled);
  EXPECT_TRUE(ParsePriorOption("default")->enabled);
}

}  // namespace
}  // namespace relief::analysis
