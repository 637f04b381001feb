#include "relief/analysis/psychometric_function.h"

#include <cmath>

namespace relief::analysis {

std::string_view FamilyName(Family family) {
  switch (family) {
    case Family::kNormal:
      return "normal";
    case Family::kLogistic:
      return "logistic";
    case Family::kWeibull:
      return "weibull";
    case Family::kGumbel:
      return "gumbel";
  }
  return "normal";
}

std::optional<Family> ParseFamily(std::string_view name) {
  for (Family f : {Family::kNormal, Family::kLogistic, Family::kWeibull,
                   Family::kGumbel}) {
    if (FamilyName(f) == name) return f;
  }
  return std::nullopt;
}

double SigmoidF(Family family, double x, double alpha, double beta) {
  switch (family) {
    case Family::kNormal:
      return 0.5 * std::erfc(-(x - alpha) / (beta * M_SQRT2));
    case Family::kLogistic: {
      const double z = (x - alpha) / beta;
      // Written so that neither branch overflows.
      if (z >= 0) return 1.0 / (1.0 + std::exp(-z));
      const double e = std::exp(z);
      return e / (1.0 + e);
    }
    case Family::kWeibull:
      if (x <= 0) return 0.0;
      return -std::expm1(-std::pow(x / alpha, beta));
    case Family::kGumbel:
      return -std::expm1(-std::exp((x - alpha) / beta));
  }
  return 0.0;
}

double SigmoidDensity(Family family, double x, double alpha, double beta) {
  switch (family) {
    case Family::kNormal: {
      const double z = (x - alpha) / beta;
      return std::exp(-0.5 * z * z) / (beta * std::sqrt(2.0 * M_PI));
    }
    case Family::kLogistic: {
      const double f = SigmoidF(family, x, alpha, beta);
      return f * (1.0 - f) / beta;
    }
    case Family::kWeibull: {
      if (x <= 0) return 0.0;
      const double u = std::pow(x / alpha, beta);
      // u * exp(-u) underflows to 0 long before u overflows; guard inf * 0.
      if (!(u < 700.0)) return 0.0;
      return beta / x * u * std::exp(-u);
    }
    case Family::kGumbel: {
      const double z = (x - alpha) / beta;
      if (z > 6.5) return 0.0;  // exp(-exp(6.5)) < 1e-290
      const double u = std::exp(z);
      return u * std::exp(-u) / beta;
    }
  }
  return 0.0;
}

SigmoidAtThreshold EvaluateAtThreshold(Family family, double x,
                                       double threshold, double beta) {
  SigmoidAtThreshold out;
  const double alpha = AlphaForThreshold(family, threshold, beta);
  out.f = SigmoidF(family, x, alpha, beta);
  // dF/dalpha and dF/dbeta at fixed alpha, then the chain rule through
  // alpha(threshold, beta).
  double df_dalpha = 0.0;
  double df_dbeta_alpha = 0.0;
  double dalpha_dthreshold = 1.0;
  double dalpha_dbeta = 0.0;
  const double lnln2 = std::log(std::log(2.0));
  switch (family) {
    case Family::kNormal:
    case Family::kLogistic:
    case Family::kGumbel: {
      const double z = (x - alpha) / beta;
      const double density = SigmoidDensity(family, x, alpha, beta) * beta;
      df_dalpha = -density / beta;
      df_dbeta_alpha = -density * z / beta;
      if (family == Family::kGumbel) dalpha_dbeta = -lnln2;
      break;
    }
    case Family::kWeibull: {
      dalpha_dthreshold = alpha / threshold;
      dalpha_dbeta = alpha * lnln2 / (beta * beta);
      if (x > 0) {
        const double w = std::pow(x / alpha, beta);
        const double e = w < 700.0 ? std::exp(-w) : 0.0;
        df_dalpha = e == 0.0 ? 0.0 : -e * beta * w / alpha;
        df_dbeta_alpha = e == 0.0 ? 0.0 : e * w * std::log(x / alpha);
      }
      break;
    }
  }
  out.df_dthreshold = df_dalpha * dalpha_dthreshold;
  out.df_dbeta = df_dbeta_alpha + df_dalpha * dalpha_dbeta;
  return out;
}

namespace {
// Inverse standard normal CDF (Acklam's rational approximation refined by
// one Halley step, accurate to double precision for p in (0, 1)).
double InverseNormalCdf(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                             -2.759285104469687e+02, 1.383577518672690e+02,
                             -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                             -1.556989798598866e+02, 6.680131188771972e+01,
                             -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                             -2.400758277161838e+00, -2.549732539343734e+00,
                             4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                             2.445134137142996e+00, 3.754408661907416e+00};
  const double plow = 0.02425;
  double x;
  if (p < plow) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - plow) {
    const double q = p - 0.5;
    const double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) *
        q / (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  const double e = 0.5 * std::erfc(-x / M_SQRT2) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}
}  // namespace

double ThresholdAt(Family family, double alpha, double beta, double criterion) {
  const double p = criterion;
  switch (family) {
    case Family::kNormal:
      return alpha + beta * InverseNormalCdf(p);
    case Family::kLogistic:
      return alpha + beta * std::log(p / (1.0 - p));
    case Family::kWeibull:
      return alpha * std::pow(-std::log1p(-p), 1.0 / beta);
    case Family::kGumbel:
      return alpha + beta * std::log(-std::log1p(-p));
  }
  return alpha;
}

double SlopeAtThreshold(Family family, double alpha, double beta) {
  return SigmoidDensity(family, ThresholdAt(family, alpha, beta, 0.5), alpha,
                        beta);
}

double AlphaForThreshold(Family family, double threshold, double beta) {
  switch (family) {
    case Family::kNormal:
    case Family::kLogistic:
      return threshold;
    case Family::kWeibull:
      return threshold / std::pow(std::log(2.0), 1.0 / beta);
    case Family::kGumbel:
      return threshold - beta * std::log(std::log(2.0));
  }
  return threshold;
}

}  // namespace relief::analysis
