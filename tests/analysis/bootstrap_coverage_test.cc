#include "relief/analysis/psychometric_fit.h"

#include <gtest/gtest.h>

#include <chrono>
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

// The same design with a parametric bootstrap of 100 replicates each:
// coverage of the percentile intervals (reported; loosely bounded, since
// 500 x 100 is a small Monte-Carlo for a percentile interval).
TEST(PsychometricFit, BootstrapCoverageOver500DataSets) {
  std::mt19937_64 rng(7);
  PsychometricFitOptions o;
  o.family = Family::kWeibull;
  o.models = {ThetaModel::kIndependent};
  o.guess = {false, 0.5, 0.0, 0.5};
  o.bootstrap = 100;
  o.band_points = 2;
  const double t = 0.06, beta = 3.0;
  const double slope = SlopeAtThreshold(
      Family::kWeibull, AlphaForThreshold(Family::kWeibull, t, beta), beta);
  const std::vector<double> xs = {0.02, 0.035, 0.05, 0.06, 0.07, 0.085, 0.1};
  int covered_t = 0, covered_s = 0;
  const int kSets = 500;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kSets; ++i) {
    o.seed = i + 1;
    CurveData c{std::nullopt,
                Simulate(Family::kWeibull, t, beta, 0.5, 0.0, xs, 60, rng)};
    const CurveFit f = FitPsychometric(o, {c}).models[0].curves[0];
    covered_t += f.threshold.lo && *f.threshold.lo <= t && t <= *f.threshold.hi;
    covered_s += f.slope.lo && *f.slope.lo <= slope && slope <= *f.slope.hi;
  }
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::printf(
      "bootstrap (100 replicates) percentile coverage over %d data "
      "sets: threshold %.3f, slope %.3f (%.1f s)\n",
      kSets, static_cast<double>(covered_t) / kSets,
      static_cast<double>(covered_s) / kSets, secs);
  EXPECT_GE(covered_t, 0.88 * kSets);
  EXPECT_LE(covered_t, 0.99 * kSets);
  EXPECT_GE(covered_s, 0.85 * kSets);
  EXPECT_LE(covered_s, 0.99 * kSets);
}

}  // namespace
}  // namespace relief::analysis
