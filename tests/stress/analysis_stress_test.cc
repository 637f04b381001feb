// The analysis on extreme data (docs/ANALYSIS.md "Uncertainty and fit
// quality": warnings, never NaN, never a crash): every family, model and rate
// setting on all-correct, all-wrong, single-level, single-trial and 10^6-trial
// data sets, with a few bootstrap replicates; paired scaling with an item that
// always wins, ties, no trials and 10^6 trials. Every reported number is
// finite.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "relief/analysis/paired_scaling.h"
#include "relief/analysis/psychometric_fit.h"

namespace relief::analysis {
namespace {

// Every number a fit reports is finite where it is set.
void ExpectFinite(const Estimate& e, const std::string& what) {
  for (const auto& v : {e.value, e.se, e.lo, e.hi}) {
    if (v) {
      EXPECT_TRUE(std::isfinite(*v)) << what << " = " << *v;
    }
  }
}

void ExpectFinite(const PsychometricSummary& s, const std::string& what) {
  for (const ModelFit& m : s.models) {
    const std::string w = what + " " + std::string(ThetaModelName(m.model));
    for (double v : {m.loglik, m.deviance, m.aic}) {
      EXPECT_TRUE(std::isfinite(v)) << w << ": " << v;
    }
    for (const auto& p : {m.deviance_p_chi2, m.deviance_p_mc}) {
      if (p) {
        EXPECT_TRUE(*p >= 0.0 && *p <= 1.0) << w << " p = " << *p;
      }
    }
    ExpectFinite(m.kappa, w + " kappa");
    ExpectFinite(m.k, w + " k");
    for (const CurveFit& c : m.curves) {
      for (const Estimate* e : {&c.threshold, &c.slope, &c.alpha, &c.beta,
                                &c.guess, &c.lapse, &c.rho}) {
        ExpectFinite(*e, w + " curve");
      }
      for (const auto& [criterion, e] : c.thresholds_at) {
        ExpectFinite(e, w + " criterion");
      }
      for (double v : {c.loglik, c.deviance}) {
        EXPECT_TRUE(std::isfinite(v)) << w << ": " << v;
      }
      for (const auto* band :
           {&c.band_x, &c.band_psi, &c.band_lo, &c.band_hi}) {
        for (double v : *band) EXPECT_TRUE(std::isfinite(v)) << w << " band";
      }
      for (double v : c.band_psi) {
        EXPECT_TRUE(v >= 0.0 && v <= 1.0) << w << " psi " << v;
      }
    }
  }
  for (const ModelComparison& c : s.comparisons) {
    EXPECT_TRUE(std::isfinite(c.statistic)) << what;
    if (c.p_value) {
      EXPECT_TRUE(*c.p_value >= 0.0 && *c.p_value <= 1.0);
    }
  }
  EXPECT_FALSE(s.BriefReport().empty());
}

enum class Shape { kAllCorrect, kAllWrong, kOneLevel, kOneTrial, kMillion };

const char* ShapeName(Shape s) {
  switch (s) {
    case Shape::kAllCorrect:
      return "all correct";
    case Shape::kAllWrong:
      return "all wrong";
    case Shape::kOneLevel:
      return "one level";
    case Shape::kOneTrial:
      return "one trial a level";
    case Shape::kMillion:
      return "10^6 trials";
  }
  return "";
}

// Four angles (so that every model applies), 5 levels each (1 for
// kOneLevel); kMillion has 10^6 trials in all, from a 2AFC Weibull
// observer following the tan-power law.
std::vector<CurveData> Data(Shape shape) {
  std::mt19937_64 rng(11);
  std::vector<CurveData> curves;
  for (double th : {20.0, 40.0, 60.0, 80.0}) {
    CurveData c{th, {}};
    const double t = TanPowerThreshold(0.05, 1.0, th);
    const int levels = shape == Shape::kOneLevel ? 1 : 5;
    for (int i = 0; i < levels; ++i) {
      const double x = t * (0.4 + 0.4 * i);
      BinomialPoint p{x, 40, 0};
      switch (shape) {
        case Shape::kAllCorrect:
          p.k = p.n;
          break;
        case Shape::kAllWrong:
          p.k = 0;
          break;
        case Shape::kOneLevel:
          p.k = 30;
          break;
        case Shape::kOneTrial:
          p.n = 1;
          p.k = i % 2;
          break;
        case Shape::kMillion: {
          p.n = 1000000 / 20;
          const double psi =
              Psi(Family::kWeibull, x,
                  AlphaForThreshold(Family::kWeibull, t, 3.0), 3.0, 0.5, 0.02);
          p.k = std::binomial_distribution<int>(p.n, psi)(rng);
          break;
        }
      }
      c.points.push_back(p);
    }
    curves.push_back(c);
  }
  return curves;
}

class ExtremeDataTest : public ::testing::TestWithParam<Shape> {};

TEST_P(ExtremeDataTest, EveryFamilyAndModelStaysFinite) {
  const Shape shape = GetParam();
  const std::vector<CurveData> data = Data(shape);
  for (Family family : {Family::kNormal, Family::kLogistic, Family::kWeibull,
                        Family::kGumbel}) {
    for (bool free_lapse : {false, true}) {
      PsychometricFitOptions o;
      o.family = family;
      o.guess = {false, 0.5, 0.0, 0.5};
      o.lapse = {free_lapse, free_lapse ? 0.0 : 0.02, 0.0, 0.06};
      o.criteria = {0.25, 0.75};
      o.bootstrap = shape == Shape::kMillion ? 0 : 4;
      o.threads = 1;
      o.band_points = 11;
      std::string why;
      ASSERT_TRUE(o.IsValid(&why)) << why;
      const std::string what = std::string(ShapeName(shape)) + ", " +
                               std::string(FamilyName(family)) +
                               (free_lapse ? ", free lapse" : "");
      const PsychometricSummary s = FitPsychometric(o, data);
      ASSERT_EQ(s.models.size(), 3u) << what;
      ExpectFinite(s, what);
      if (shape == Shape::kAllCorrect || shape == Shape::kAllWrong ||
          shape == Shape::kOneLevel) {
        // Separated or single-level data cannot fix a slope: said so.
        size_t warnings = s.warnings.size();
        for (const ModelFit& m : s.models) {
          warnings += m.warnings.size();
          for (const CurveFit& c : m.curves) warnings += c.warnings.size();
        }
        EXPECT_GT(warnings, 0u) << what;
      }
      if (shape == Shape::kMillion && family == Family::kWeibull) {
        // With 10^6 trials the truth is recovered closely.
        const ModelFit* tp = s.Find(ThetaModel::kTanPower);
        ASSERT_TRUE(tp && tp->fitted && tp->k.value) << what;
        EXPECT_NEAR(*tp->k.value, 1.0, 0.02) << what;
        EXPECT_NEAR(*tp->kappa.value, 0.05, 0.001) << what;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, ExtremeDataTest,
                         ::testing::Values(Shape::kAllCorrect, Shape::kAllWrong,
                                           Shape::kOneLevel, Shape::kOneTrial,
                                           Shape::kMillion),
                         [](const ::testing::TestParamInfo<Shape>& info) {
                           std::string n = ShapeName(info.param);
                           for (char& c : n) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) {
                               c = '_';
                             }
                           }
                           return n;
                         });

// Yes/no with guess 0 and lapse 0 (probit and logit regression), where
// all-correct data are perfectly separated.
TEST(ExtremeDataTest, SeparatedRegressionStaysFinite) {
  for (Shape shape : {Shape::kAllCorrect, Shape::kAllWrong}) {
    for (Family family : {Family::kNormal, Family::kLogistic}) {
      PsychometricFitOptions o;
      o.family = family;
      o.threads = 1;
      const PsychometricSummary s = FitPsychometric(o, Data(shape));
      ExpectFinite(s, std::string(ShapeName(shape)) + " regression");
    }
  }
}

void ExpectFinite(const ScalingResult& r, const std::string& what) {
  EXPECT_TRUE(std::isfinite(r.loglik)) << what;
  EXPECT_TRUE(std::isfinite(r.deviance)) << what;
  for (const ScaleValue& v : r.items)
    ExpectFinite(v.value, what + " " + v.item);
}

TEST(ExtremeScalingTest, AlwaysWinsTiesAndMillions) {
  const std::vector<std::vector<PairCount>> sets = {
      // 2.5d always wins
      {{"2.5d", "diffuse", 50, 0},
       {"2.5d", "warp", 50, 0},
       {"diffuse", "warp", 25, 25}},
      // everything tied
      {{"a", "b", 10, 10}, {"b", "c", 10, 10}, {"a", "c", 10, 10}},
      // no trials at all in one pair, a self-pair
      {{"a", "b", 0, 0}, {"a", "a", 5, 5}, {"b", "c", 3, 7}},
      // 10^6 trials
      {{"2.5d", "diffuse", 600000, 400000},
       {"diffuse", "warp", 550000, 450000},
       {"2.5d", "warp", 650000, 350000}},
      // disconnected
      {{"a", "b", 3, 7}, {"c", "d", 6, 4}}};
  for (ScalingMethod method :
       {ScalingMethod::kThurstone, ScalingMethod::kBradleyTerry}) {
    for (size_t i = 0; i < sets.size(); ++i) {
      ScalingOptions o;
      o.method = method;
      o.bootstrap = 4;
      o.threads = 1;
      const ScalingResult r = FitScaling(o, sets[i]);
      ExpectFinite(r, std::string(ScalingMethodName(method)) + " set " +
                          std::to_string(i));
    }
  }
}

}  // namespace
}  // namespace relief::analysis
