// Every fit reaches the maximum: a small corpus of simulated data sets
// (tests/analysis/max_reference.h; the full one is bench/fit_maxima.cc)
// against a dense grid refined by Nelder-Mead, and the orderings that must
// hold between nested fits.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "relief/analysis/psychometric_fit.h"
#include "tests/analysis/max_reference.h"

namespace relief::analysis {
namespace {

namespace ref = reference;

TEST(FitMaxima, SmallCorpusReachesTheGridMaximum) {
  const std::vector<ref::CorpusCase> corpus = ref::MakeCorpus(2, 77);
  ref::GridSize coarse;
  coarse.loc = 90;
  coarse.spread = 45;
  coarse.rate = 5;
  coarse.k = 33;
  int fits = 0;
  for (const ref::CorpusCase& c : corpus) {
    SCOPED_TRACE(c.design + " #" + std::to_string(c.index));
    const PsychometricSummary s = FitPsychometric(c.options, c.curves);
    const ref::FitBox box = ref::MakeFitBox(c.options.family, c.curves);
    const ModelFit* ind = s.Find(ThetaModel::kIndependent);
    ASSERT_TRUE(ind && ind->fitted);
    for (size_t k = 0; k < ind->curves.size(); ++k) {
      const double best =
          ref::CurveMaximum(c.options, c.curves[k], box, coarse);
      EXPECT_GE(ind->curves[k].loglik, best - 1e-6) << "curve " << k;
      ++fits;
    }
    if (const ModelFit* tan = s.Find(ThetaModel::kTanPower)) {
      ASSERT_TRUE(tan->fitted);
      EXPECT_GE(tan->loglik,
                ref::TanPowerMaximum(c.options, c.curves, box, coarse) - 1e-6);
      ++fits;
    }
  }
  EXPECT_GE(fits, 20);
}

// The tan-power fits that once ended on a lower plateau: the normal family
// fitted to Weibull data on the protocol's levels, where the best fit is
// nearly a step. The maxima are bench/fit_maxima's dense grid refined by
// Nelder-Mead (FIT_MAXIMA_DESIGN=protocol-normal FIT_MAXIMA_INDEX=N
// FIT_MAXIMA_VERBOSE=1 relief_fit_maxima 200 1): needles where two angles'
// thresholds sit exactly on levels. The fits ended 0.031, 0.39 and 0.82
// below them before TanPowerGridStarts tried those vertices.
TEST(FitMaxima, TanPowerFindsTheNeedlesOfAStep) {
  const std::vector<ref::CorpusCase> corpus = ref::MakeCorpus(153, 20240611);
  const std::map<int, double> maxima = {
      {65, -28.7467683}, {97, -33.3276675}, {152, -31.5695258}};
  int checked = 0;
  for (const ref::CorpusCase& c : corpus) {
    if (c.design != "protocol-normal" || !maxima.count(c.index)) continue;
    SCOPED_TRACE("protocol-normal #" + std::to_string(c.index));
    PsychometricFitOptions o = c.options;
    o.profile = false;  // no profile to find a better optimum on its way
    const PsychometricSummary s = FitPsychometric(o, c.curves);
    const ModelFit* tan = s.Find(ThetaModel::kTanPower);
    ASSERT_TRUE(tan && tan->fitted);
    // The maxima are printed to 9 significant digits.
    EXPECT_GE(tan->loglik, maxima.at(c.index) - 1e-6);
    ++checked;
  }
  EXPECT_EQ(checked, 3);
}

// A free rate's fit is never below the same model with the rate fixed
// anywhere inside its free range (by more than the 1e-6 the fits promise).
TEST(FitMaxima, FreeRateNeverBelowFixed) {
  std::mt19937_64 rng(5);
  for (int set = 0; set < 6; ++set) {
    SCOPED_TRACE("set " + std::to_string(set));
    const double t = 0.05 + 0.01 * set;
    std::vector<BinomialPoint> pts;
    for (double f : {0.4, 0.7, 1.0, 1.4, 2.0, 2.8}) {
      const double x = f * t;
      const double p =
          Psi(Family::kWeibull, x, AlphaForThreshold(Family::kWeibull, t, 2.5),
              2.5, 0.1 * set / 5.0 + 0.3, 0.02);
      std::binomial_distribution<int> bin(12, p);
      pts.push_back({x, 12, bin(rng)});
    }
    const std::vector<CurveData> curves = {{std::nullopt, pts}};
    PsychometricFitOptions o;
    o.family = Family::kWeibull;
    o.models = {ThetaModel::kIndependent};
    o.profile = false;
    o.lapse = {true, 0.0, 0.0, 0.06};
    o.guess = {true, 0.0, 0.0, 0.5};
    const double free_ll = FitPsychometric(o, curves).models[0].loglik;
    for (double g : {0.0, 0.1, 0.25, 0.4, 0.5}) {
      o.guess = {false, g, 0.0, 0.5};
      const double fixed_ll = FitPsychometric(o, curves).models[0].loglik;
      EXPECT_GE(free_ll, fixed_ll - 1e-6) << "guess fixed at " << g;
    }
    o.guess = {false, 0.5, 0.0, 0.5};
    o.lapse = {true, 0.0, 0.0, 0.06};
    const double free_lapse = FitPsychometric(o, curves).models[0].loglik;
    for (double l : {0.0, 0.02, 0.04, 0.06}) {
      o.lapse = {false, l, 0.0, 0.06};
      const double fixed = FitPsychometric(o, curves).models[0].loglik;
      EXPECT_GE(free_lapse, fixed - 1e-6)
          << "lapse fixed at " << l << ": " << free_lapse - fixed;
    }
  }
}

// independent >= shared >= tanpower in log-likelihood (each bigger model
// starts from the smaller one's optimum), on the sparse protocol design.
TEST(FitMaxima, NestedModelsAreOrdered) {
  const std::vector<ref::CorpusCase> corpus = ref::MakeCorpus(6, 3);
  int checked = 0;
  for (const ref::CorpusCase& c : corpus) {
    if (c.design != "protocol") continue;
    PsychometricFitOptions o = c.options;
    o.models = {ThetaModel::kIndependent, ThetaModel::kShared,
                ThetaModel::kTanPower};
    o.profile = false;
    const PsychometricSummary s = FitPsychometric(o, c.curves);
    const double ind = s.Find(ThetaModel::kIndependent)->loglik;
    const double shared = s.Find(ThetaModel::kShared)->loglik;
    const double tan = s.Find(ThetaModel::kTanPower)->loglik;
    EXPECT_GE(ind, shared - 1e-9) << c.index;
    EXPECT_GE(shared, tan - 1e-9) << c.index;
    for (const ModelComparison& m : s.comparisons) {
      EXPECT_GE(m.statistic, 0.0);
    }
    ++checked;
  }
  EXPECT_EQ(checked, 6);
}

// Convergence is the solver's: out of iterations is "not converged", in
// the fit, its flags and its warnings.
TEST(FitMaxima, NotConvergedIsReported) {
  PsychometricFitOptions o;
  o.family = Family::kLogistic;
  o.models = {ThetaModel::kIndependent};
  o.max_iterations = 1;
  o.profile = false;
  const std::vector<CurveData> curves = {
      {std::nullopt,
       {{0.1, 40, 5}, {0.2, 40, 12}, {0.3, 40, 21}, {0.4, 40, 33}}}};
  const PsychometricSummary s = FitPsychometric(o, curves);
  const ModelFit& m = s.models[0];
  EXPECT_FALSE(m.converged);
  const CurveFit& c = m.curves[0];
  EXPECT_NE(std::find(c.flags.begin(), c.flags.end(), "not_converged"),
            c.flags.end());
  bool warned = false;
  for (const std::string& w : c.warnings) {
    warned = warned || w.find("did not converge") != std::string::npos;
  }
  EXPECT_TRUE(warned);
  bool model_warned = false;
  for (const std::string& w : m.warnings) {
    model_warned =
        model_warned || w.find("did not converge") != std::string::npos;
  }
  EXPECT_TRUE(model_warned);
  o.max_iterations = 200;
  EXPECT_TRUE(FitPsychometric(o, curves).models[0].converged);
}

}  // namespace
}  // namespace relief::analysis
