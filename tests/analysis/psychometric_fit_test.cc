#include "relief/analysis/psychometric_fit.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

namespace relief::analysis {
namespace {

std::vector<BinomialPoint> Simulate(Family family, double threshold,
                                    double beta, double guess, double lapse,
                                    const std::vector<double>& xs, int n,
                                    std::mt19937_64& rng) {
  std::vector<BinomialPoint> pts;
  const double alpha = AlphaForThreshold(family, threshold, beta);
  for (double x : xs) {
    std::binomial_distribution<int> bin(
        n, Psi(family, x, alpha, beta, guess, lapse));
    pts.push_back({x, n, bin(rng)});
  }
  return pts;
}

void ExpectNoNan(const Estimate& e) {
  for (const auto& v : {e.value, e.se, e.lo, e.hi}) {
    if (v) {
      EXPECT_TRUE(std::isfinite(*v));
    }
  }
}

void ExpectNoNan(const PsychometricSummary& s) {
  for (const ModelFit& m : s.models) {
    EXPECT_TRUE(std::isfinite(m.loglik));
    EXPECT_TRUE(std::isfinite(m.deviance));
    ExpectNoNan(m.kappa);
    ExpectNoNan(m.k);
    for (const CurveFit& c : m.curves) {
      for (const Estimate* e : {&c.threshold, &c.slope, &c.alpha, &c.beta,
                                &c.guess, &c.lapse, &c.rho}) {
        ExpectNoNan(*e);
      }
      EXPECT_TRUE(std::isfinite(c.loglik));
      for (double v : c.band_lo) {
        EXPECT_TRUE(std::isfinite(v));
      }
      for (double v : c.band_hi) {
        EXPECT_TRUE(std::isfinite(v));
      }
    }
  }
}

PsychometricFitOptions Plain(Family f) {
  PsychometricFitOptions o;
  o.family = f;
  o.models = {ThetaModel::kIndependent};
  return o;
}

// Probit and logit regression (guess = lapse = 0) against statsmodels'
// GLM, numbers recorded by tests/analysis/glm_reference.py.
TEST(PsychometricFit, AgreesWithStatsmodelsGlm) {
  const std::map<std::string, std::vector<BinomialPoint>> data = {
      {"beetles",
       {{1.6907, 59, 6},
        {1.7242, 60, 13},
        {1.7552, 62, 18},
        {1.7842, 56, 28},
        {1.8113, 63, 52},
        {1.8369, 59, 53},
        {1.8610, 62, 61},
        {1.8839, 60, 60}}},
      {"synthetic_a",
       {{0.02, 40, 3},
        {0.05, 40, 9},
        {0.08, 40, 17},
        {0.11, 40, 26},
        {0.14, 40, 33},
        {0.17, 40, 38}}},
      {"synthetic_b",
       {{-2.0, 12, 1},
        {-1.0, 15, 4},
        {0.0, 10, 5},
        {1.0, 14, 9},
        {2.5, 11, 10}}},
  };
  std::ifstream in(RELIEF_SOURCE_DIR "/tests/analysis/data/glm_reference.tsv");
  ASSERT_TRUE(in.good());
  std::string line;
  std::getline(in, line);
  int rows = 0;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string name, family;
    double alpha, beta, alpha_se, beta_se, loglik, deviance;
    s >> name >> family >> alpha >> beta >> alpha_se >> beta_se >> loglik >>
        deviance;
    SCOPED_TRACE(name + " " + family);
    PsychometricFitOptions o = Plain(*ParseFamily(family));
    const PsychometricSummary fit =
        FitPsychometric(o, {{std::nullopt, data.at(name)}});
    const CurveFit& c = fit.models[0].curves[0];
    EXPECT_TRUE(fit.models[0].converged);
    EXPECT_NEAR(*c.alpha.value, alpha, 1e-7 * std::fabs(alpha));
    EXPECT_NEAR(*c.threshold.value, alpha, 1e-7 * std::fabs(alpha));
    EXPECT_NEAR(*c.beta.value, beta, 1e-7 * beta);
    EXPECT_NEAR(fit.models[0].loglik, loglik, 1e-9 * std::fabs(loglik));
    EXPECT_NEAR(fit.models[0].deviance, deviance, 1e-7 * deviance);
    // Standard errors: numerical Hessian against statsmodels' analytic one.
    EXPECT_NEAR(*c.threshold.se, alpha_se, 1e-5 * alpha_se);
    EXPECT_NEAR(*c.beta.se, beta_se, 1e-5 * beta_se);
    ++rows;
  }
  EXPECT_EQ(rows, 6);
}

// 500 simulated 2AFC observers (Weibull, guess 0.5, no lapse): coverage of
// the 95% Wald intervals of threshold and slope.
TEST(PsychometricFit, WaldCoverageOver500DataSets) {
  std::mt19937_64 rng(20240611);
  PsychometricFitOptions o = Plain(Family::kWeibull);
  o.guess = {false, 0.5, 0.0, 0.5};
  const double t = 0.06, beta = 3.0;
  const double slope = SlopeAtThreshold(
      Family::kWeibull, AlphaForThreshold(Family::kWeibull, t, beta), beta);
  const std::vector<double> xs = {0.02, 0.035, 0.05, 0.06, 0.07, 0.085, 0.1};
  int covered_t = 0, covered_s = 0, fitted = 0;
  const int kSets = 500;
  for (int i = 0; i < kSets; ++i) {
    CurveData c{std::nullopt,
                Simulate(Family::kWeibull, t, beta, 0.5, 0.0, xs, 60, rng)};
    const PsychometricSummary s = FitPsychometric(o, {c});
    const CurveFit& f = s.models[0].curves[0];
    if (!f.threshold.se || !f.slope.se) continue;
    ++fitted;
    covered_t +=
        std::fabs(*f.threshold.value - t) <= 1.959964 * *f.threshold.se;
    covered_s += std::fabs(*f.slope.value - slope) <= 1.959964 * *f.slope.se;
  }
  const double rate_t = static_cast<double>(covered_t) / kSets;
  const double rate_s = static_cast<double>(covered_s) / kSets;
  std::printf(
      "Wald coverage over %d data sets (%d with standard errors): "
      "threshold %.3f, slope %.3f\n",
      kSets, fitted, rate_t, rate_s);
  EXPECT_GE(rate_t, 0.93);
  EXPECT_LE(rate_t, 0.97);
  EXPECT_GE(rate_s, 0.90);
  EXPECT_LE(rate_s, 0.98);
}

// Four angles from the tan-power law with k = 1: recovered, and the models
// nest (independent >= shared >= tanpower in log-likelihood).
TEST(PsychometricFit, TanPowerRecovery) {
  std::mt19937_64 rng(11);
  PsychometricFitOptions o;
  o.family = Family::kWeibull;
  o.guess = {false, 0.5, 0.0, 0.5};
  o.lapse = {true, 0.0, 0.0, 0.06};
  std::vector<CurveData> curves;
  for (double th : {20.0, 40.0, 60.0, 80.0}) {
    const double t = TanPowerThreshold(0.05, 1.0, th);
    std::vector<double> xs;
    for (double f : {0.3, 0.55, 0.8, 1.0, 1.25, 1.6, 2.2}) xs.push_back(f * t);
    curves.push_back(
        {th, Simulate(Family::kWeibull, t, 3.0, 0.5, 0.02, xs, 80, rng)});
  }
  const PsychometricSummary s = FitPsychometric(o, curves);
  ExpectNoNan(s);
  const ModelFit* tan = s.Find(ThetaModel::kTanPower);
  const ModelFit* shared = s.Find(ThetaModel::kShared);
  const ModelFit* ind = s.Find(ThetaModel::kIndependent);
  ASSERT_TRUE(tan && tan->fitted && shared->fitted && ind->fitted);
  ASSERT_TRUE(tan->k.se.has_value());
  EXPECT_NEAR(*tan->k.value, 1.0, 3 * *tan->k.se);
  EXPECT_NEAR(*tan->kappa.value, 0.05, 3 * *tan->kappa.se);
  EXPECT_GE(ind->loglik, shared->loglik - 1e-6);
  EXPECT_GE(shared->loglik, tan->loglik - 1e-6);
  EXPECT_EQ(tan->num_free_parameters, 4);  // kappa, k, beta, lapse
  EXPECT_EQ(shared->num_free_parameters, 6);
  EXPECT_EQ(ind->num_free_parameters, 12);
  ASSERT_EQ(s.comparisons.size(), 3u);
  for (const ModelComparison& c : s.comparisons) {
    ASSERT_TRUE(c.p_value.has_value());
    EXPECT_GE(*c.p_value, 0.0);
    EXPECT_LE(*c.p_value, 1.0);
  }
}

TEST(PsychometricFit, DegenerateDataGiveWarningsNotNan) {
  PsychometricFitOptions o;
  o.family = Family::kNormal;
  o.guess = {false, 0.5, 0.0, 0.5};
  o.lapse = {true, 0.0, 0.0, 0.06};
  o.bootstrap = 20;
  const std::vector<std::pair<std::string, std::vector<BinomialPoint>>> cases =
      {
          {"empty", {}},
          {"no trials", {{0.1, 0, 0}, {0.2, 0, 0}}},
          {"single level", {{0.1, 30, 20}}},
          {"constant yes", {{0.1, 10, 10}, {0.2, 10, 10}, {0.3, 10, 10}}},
          {"constant no", {{0.1, 10, 0}, {0.2, 10, 0}, {0.3, 10, 0}}},
          {"separated",
           {{0.1, 10, 0}, {0.2, 10, 0}, {0.3, 10, 10}, {0.4, 10, 10}}},
          {"one trial", {{0.1, 1, 1}}},
      };
  for (const auto& [name, pts] : cases) {
    SCOPED_TRACE(name);
    for (Family f : {Family::kNormal, Family::kWeibull}) {
      o.family = f;
      const PsychometricSummary s =
          FitPsychometric(o, {{30.0, pts}, {60.0, pts}});
      ExpectNoNan(s);
      bool warned = !s.warnings.empty();
      for (const ModelFit& m : s.models) {
        warned = warned || !m.warnings.empty();
        for (const CurveFit& c : m.curves)
          warned = warned || !c.warnings.empty();
      }
      EXPECT_TRUE(warned);
    }
  }
}

TEST(PsychometricFit, BetaBinomialFindsOverdispersion) {
  std::mt19937_64 rng(5);
  PsychometricFitOptions o = Plain(Family::kNormal);
  o.beta_binomial = true;
  // Overdispersed: each level's probability drawn from a beta around Psi.
  std::vector<BinomialPoint> pts;
  for (int rep = 0; rep < 3; ++rep) {
    for (double x : {0.02, 0.05, 0.08, 0.1, 0.12, 0.15, 0.18}) {
      const double p = SigmoidF(Family::kNormal, x, 0.1, 0.04);
      const double rho = 0.15;
      std::gamma_distribution<double> ga(p * (1 - rho) / rho, 1.0);
      std::gamma_distribution<double> gb((1 - p) * (1 - rho) / rho, 1.0);
      const double a = ga(rng), b = gb(rng);
      std::binomial_distribution<int> bin(50, a / (a + b));
      pts.push_back({x, 50, bin(rng)});
    }
  }
  const PsychometricSummary bb = FitPsychometric(o, {{std::nullopt, pts}});
  const PsychometricSummary bin =
      FitPsychometric(Plain(Family::kNormal), {{std::nullopt, pts}});
  ExpectNoNan(bb);
  const CurveFit& c = bb.models[0].curves[0];
  ASSERT_TRUE(c.rho.value.has_value());
  EXPECT_GT(*c.rho.value, 0.03);
  EXPECT_LT(*c.rho.value, 0.5);
  EXPECT_GT(bb.models[0].loglik, bin.models[0].loglik);
  // Wider threshold uncertainty than the binomial fit claims.
  EXPECT_GT(*c.threshold.se, *bin.models[0].curves[0].threshold.se);
}

TEST(PsychometricFit, BootstrapIndependentOfThreadCount) {
  std::mt19937_64 rng(9);
  PsychometricFitOptions o = Plain(Family::kLogistic);
  o.bootstrap = 64;
  o.seed = 42;
  CurveData c{std::nullopt, Simulate(Family::kLogistic, 0.1, 0.02, 0, 0,
                                     {0.05, 0.08, 0.1, 0.12, 0.15}, 30, rng)};
  o.threads = 1;
  const CurveFit a = FitPsychometric(o, {c}).models[0].curves[0];
  o.threads = 2;
  const CurveFit b = FitPsychometric(o, {c}).models[0].curves[0];
  ASSERT_TRUE(a.threshold.lo && b.threshold.lo);
  EXPECT_EQ(*a.threshold.lo, *b.threshold.lo);
  EXPECT_EQ(*a.threshold.hi, *b.threshold.hi);
  EXPECT_EQ(*a.slope.lo, *b.slope.lo);
}

TEST(PsychometricFit, OptionsValidation) {
  PsychometricFitOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.lapse = {true, 0.0, 0.1, 0.05};
  EXPECT_FALSE(o.IsValid(&why));
  o = PsychometricFitOptions();
  o.guess = {false, 0.7, 0.0, 0.5};
  o.lapse = {false, 0.4, 0.0, 0.5};
  EXPECT_FALSE(o.IsValid(&why));
  o = PsychometricFitOptions();
  o.criteria = {1.5};
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(ParseThetaModel("tanpower"), ThetaModel::kTanPower);
  EXPECT_FALSE(ParseThetaModel("power").has_value());
}

}  // namespace
}  // namespace relief::analysis
