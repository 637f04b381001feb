#include "relief/analysis/psychometric_function.h"

#include <gtest/gtest.h>

#include <cmath>

namespace relief::analysis {
namespace {

constexpr Family kAll[] = {Family::kNormal, Family::kLogistic, Family::kWeibull,
                           Family::kGumbel};

TEST(PsychometricFunction, HandValues) {
  // Phi(1), logistic(1), 1 - exp(-1), 1 - exp(-e).
  EXPECT_NEAR(SigmoidF(Family::kNormal, 1.3, 1.0, 0.3), 0.8413447460685429,
              1e-15);
  EXPECT_DOUBLE_EQ(SigmoidF(Family::kNormal, 1.0, 1.0, 0.3), 0.5);
  EXPECT_NEAR(SigmoidF(Family::kLogistic, 1.3, 1.0, 0.3), 0.7310585786300049,
              1e-15);
  EXPECT_NEAR(SigmoidF(Family::kWeibull, 0.2, 0.2, 3.0), 0.6321205588285577,
              1e-15);
  EXPECT_NEAR(SigmoidF(Family::kWeibull, 0.4, 0.2, 1.0), 1 - std::exp(-2.0),
              1e-15);
  EXPECT_EQ(SigmoidF(Family::kWeibull, 0.0, 0.2, 3.0), 0.0);
  EXPECT_EQ(SigmoidF(Family::kWeibull, -1.0, 0.2, 3.0), 0.0);
  EXPECT_NEAR(SigmoidF(Family::kGumbel, 0.5, 0.5, 0.1), 0.6321205588285577,
              1e-15);
  EXPECT_NEAR(SigmoidF(Family::kGumbel, 0.6, 0.5, 0.1),
              1 - std::exp(-std::exp(1.0)), 1e-15);
}

TEST(PsychometricFunction, GuessAndLapseInTheirPlaces) {
  for (Family f : kAll) {
    const double beta = f == Family::kWeibull ? 3.0 : 0.02;
    const double alpha = AlphaForThreshold(f, 0.1, beta);
    // Far below threshold: the guess rate; far above: 1 - lapse.
    EXPECT_NEAR(
        Psi(f, f == Family::kWeibull ? 0.0 : -10.0, alpha, beta, 0.5, 0.04),
        0.5, 1e-12);
    EXPECT_NEAR(Psi(f, 10.0, alpha, beta, 0.5, 0.04), 0.96, 1e-12);
    // At the threshold: halfway between guess and 1 - lapse.
    EXPECT_NEAR(Psi(f, 0.1, alpha, beta, 0.5, 0.04), 0.5 + 0.46 * 0.5, 1e-12);
    EXPECT_NEAR(Psi(f, 0.1, alpha, beta, 0.0, 0.0), 0.5, 1e-12);
  }
}

TEST(PsychometricFunction, ThresholdIdentities) {
  for (Family f : kAll) {
    const double beta = f == Family::kWeibull ? 2.5 : 0.03;
    for (double t : {0.05, 0.1, 0.4}) {
      const double alpha = AlphaForThreshold(f, t, beta);
      EXPECT_NEAR(ThresholdAt(f, alpha, beta), t, 1e-14) << FamilyName(f);
      EXPECT_NEAR(SigmoidF(f, t, alpha, beta), 0.5, 1e-14) << FamilyName(f);
      for (double c : {0.01, 0.25, 0.75, 0.99}) {
        EXPECT_NEAR(SigmoidF(f, ThresholdAt(f, alpha, beta, c), alpha, beta), c,
                    1e-12)
            << FamilyName(f) << " " << c;
      }
    }
  }
  // The families' own alphas: normal and logistic alpha is the threshold,
  // weibull's F(alpha) = 1 - 1/e, gumbel's likewise.
  EXPECT_DOUBLE_EQ(AlphaForThreshold(Family::kNormal, 0.1, 0.2), 0.1);
  EXPECT_DOUBLE_EQ(AlphaForThreshold(Family::kLogistic, 0.1, 0.2), 0.1);
  EXPECT_NEAR(AlphaForThreshold(Family::kWeibull, 0.1, 2.0),
              0.1 / std::sqrt(std::log(2.0)), 1e-15);
  EXPECT_NEAR(AlphaForThreshold(Family::kGumbel, 0.1, 0.2),
              0.1 - 0.2 * std::log(std::log(2.0)), 1e-15);
}

TEST(PsychometricFunction, SlopeAtThresholdClosedForms) {
  const double t = 0.1;
  const double b = 0.03;
  EXPECT_NEAR(SlopeAtThreshold(Family::kNormal, t, b),
              1 / (b * std::sqrt(2 * M_PI)), 1e-10);
  EXPECT_NEAR(SlopeAtThreshold(Family::kLogistic, t, b), 1 / (4 * b), 1e-10);
  EXPECT_NEAR(
      SlopeAtThreshold(Family::kWeibull,
                       AlphaForThreshold(Family::kWeibull, t, 3.0), 3.0),
      0.5 * 3.0 * std::log(2.0) / t, 1e-10);
  EXPECT_NEAR(SlopeAtThreshold(Family::kGumbel,
                               AlphaForThreshold(Family::kGumbel, t, b), b),
              0.5 * std::log(2.0) / b, 1e-10);
  for (Family f : kAll) {
    const double beta = f == Family::kWeibull ? 3.0 : b;
    const double alpha = AlphaForThreshold(f, t, beta);
    const double h = 1e-6;
    const double numeric =
        (SigmoidF(f, t + h, alpha, beta) - SigmoidF(f, t - h, alpha, beta)) /
        (2 * h);
    EXPECT_NEAR(SlopeAtThreshold(f, alpha, beta), numeric, 1e-6 * numeric);
  }
}

TEST(PsychometricFunction, DerivativesAtThresholdMatchDifferences) {
  for (Family f : kAll) {
    const double beta = f == Family::kWeibull ? 2.0 : 0.04;
    const double t = 0.12;
    for (double x : {0.03, 0.1, 0.12, 0.2}) {
      const SigmoidAtThreshold e = EvaluateAtThreshold(f, x, t, beta);
      const double h = 1e-7;
      const double dt = (EvaluateAtThreshold(f, x, t + h, beta).f -
                         EvaluateAtThreshold(f, x, t - h, beta).f) /
                        (2 * h);
      const double db = (EvaluateAtThreshold(f, x, t, beta + h).f -
                         EvaluateAtThreshold(f, x, t, beta - h).f) /
                        (2 * h);
      EXPECT_NEAR(e.df_dthreshold, dt, 1e-5 * (1 + std::fabs(dt)))
          << FamilyName(f) << " x " << x;
      EXPECT_NEAR(e.df_dbeta, db, 1e-5 * (1 + std::fabs(db)))
          << FamilyName(f) << " x " << x;
    }
  }
}

TEST(PsychometricFunction, FiniteAtExtremes) {
  for (Family f : kAll) {
    const double beta = f == Family::kWeibull ? 50.0 : 1e-4;
    const double alpha = AlphaForThreshold(f, 0.1, beta);
    for (double x : {-1e300, -1e6, 0.0, 1e-300, 0.1, 1e6, 1e300}) {
      EXPECT_TRUE(std::isfinite(SigmoidF(f, x, alpha, beta)));
      EXPECT_TRUE(std::isfinite(SigmoidDensity(f, x, alpha, beta)));
      const SigmoidAtThreshold e = EvaluateAtThreshold(f, x, 0.1, beta);
      EXPECT_TRUE(std::isfinite(e.f) && std::isfinite(e.df_dthreshold) &&
                  std::isfinite(e.df_dbeta))
          << FamilyName(f) << " " << x;
    }
  }
}

TEST(PsychometricFunction, NamesAndTanPower) {
  for (Family f : kAll) EXPECT_EQ(ParseFamily(FamilyName(f)), f);
  EXPECT_FALSE(ParseFamily("Normal").has_value());
  EXPECT_NEAR(TanPowerThreshold(0.05, 1.0, 45.0), 0.05, 1e-15);
  EXPECT_NEAR(TanPowerThreshold(0.05, 1.0, 60.0), 0.05 / std::sqrt(3.0), 1e-15);
  EXPECT_NEAR(TanPowerThreshold(0.05, 2.0, 30.0), 0.05 * 3.0, 1e-14);
}

}  // namespace
}  // namespace relief::analysis
