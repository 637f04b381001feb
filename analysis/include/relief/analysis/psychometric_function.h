// The psychometric function (docs/ANALYSIS.md "Models"), written once for the
// fits in analysis/ and the simulated observers in protocols/.
//
//   Psi(x) = guess + (1 - guess - lapse) * F(x; alpha, beta)
//
// with each family's own parameters:
//   normal    F = Phi((x - alpha) / beta)
//   logistic  F = 1 / (1 + exp(-(x - alpha) / beta))
//   weibull   F = 1 - exp(-(x / alpha)^beta), x >= 0 (F = 0 for x <= 0)
//   gumbel    F = 1 - exp(-exp((x - alpha) / beta))
// beta > 0 always; alpha > 0 for weibull. `threshold` is the x where
// F = 0.5 and `slope` dF/dx there, whatever the family.
#ifndef RELIEF_ANALYSIS_PSYCHOMETRIC_FUNCTION_H_
#define RELIEF_ANALYSIS_PSYCHOMETRIC_FUNCTION_H_

#include <cmath>
#include <optional>
#include <string>
#include <string_view>

namespace relief::analysis {

enum class Family { kNormal, kLogistic, kWeibull, kGumbel };

/// "normal", "logistic", "weibull", "gumbel".
std::string_view FamilyName(Family family);
/// Parses a family name (exact, lower case); nullopt if unknown.
std::optional<Family> ParseFamily(std::string_view name);

/// F(x; alpha, beta) in [0, 1]. Requires beta > 0 (and alpha > 0 for
/// weibull); x may be any finite value.
double SigmoidF(Family family, double x, double alpha, double beta);

/// dF/dx at x.
double SigmoidDensity(Family family, double x, double alpha, double beta);

/// Psi(x) = guess + (1 - guess - lapse) F(x; alpha, beta).
inline double Psi(Family family, double x, double alpha, double beta,
                  double guess, double lapse) {
  return guess + (1.0 - guess - lapse) * SigmoidF(family, x, alpha, beta);
}

/// The x where F = criterion, criterion in (0, 1).
double ThresholdAt(Family family, double alpha, double beta,
                   double criterion = 0.5);

/// dF/dx at the x where F = 0.5.
double SlopeAtThreshold(Family family, double alpha, double beta);

/// The family's alpha that puts F = 0.5 at `threshold` for spread `beta`
/// (the inverse of ThresholdAt(..., 0.5) in alpha). For weibull the
/// threshold must be > 0.
double AlphaForThreshold(Family family, double threshold, double beta);

/// F at x and its partial derivatives with respect to the threshold (the x
/// where F = 0.5) and to beta at a fixed threshold: the parameterisation the
/// fits use. Requires threshold > 0 for weibull and beta > 0; finite values
/// for any finite x.
struct SigmoidAtThreshold {
  double f = 0.0;
  double df_dthreshold = 0.0;
  double df_dbeta = 0.0;
};
SigmoidAtThreshold EvaluateAtThreshold(Family family, double x,
                                       double threshold, double beta);

/// The tan-power threshold law (docs/ANALYSIS.md): kappa * tan(theta)^(-k),
/// with theta in degrees, in (0, 90).
inline double TanPowerThreshold(double kappa, double k, double theta_deg) {
  const double theta = theta_deg * M_PI / 180.0;
  return kappa * std::pow(std::tan(theta), -k);
}

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_PSYCHOMETRIC_FUNCTION_H_
