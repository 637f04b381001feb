#include "analysis/psychometric_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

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

TEST(PsychometricFit, RecoversNormalCurve) {
  std::mt19937_64 rng(3);
  PsychometricFitOptions o;
  o.family = Family::kNormal;
  CurveData c;
  c.points = Simulate(Family::kNormal, 0.1, 0.03, 0, 0,
                      {0.02, 0.05, 0.08, 0.1, 0.12, 0.15, 0.18}, 200, rng);
  PsychometricSummary s = FitPsychometric(o, {c});
  std::printf("%s", s.BriefReport().c_str());
  ASSERT_EQ(s.models.size(), 3u);
  const ModelFit& m = s.models[0];
  ASSERT_TRUE(m.fitted);
  EXPECT_TRUE(m.converged);
  EXPECT_NEAR(*m.curves[0].threshold.value, 0.1, 0.01);
  EXPECT_NEAR(*m.curves[0].beta.value, 0.03, 0.01);
}

}  // namespace
}  // namespace relief::analysis
