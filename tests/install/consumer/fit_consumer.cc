// Fits a psychometric curve through the installed relief::analysis: known
// counts of a cumulative normal with threshold 0.05 and spread 0.02 give
// back a threshold near 0.05. Exit status 0 when they do.
#include <cmath>
#include <cstdio>
#include <vector>

#include "relief/analysis/psychometric_fit.h"

int main() {
  namespace an = relief::analysis;
  an::CurveData curve;
  const double xs[] = {0.01, 0.03, 0.05, 0.07, 0.09};
  for (double x : xs) {
    const int n = 200;
    const double p = 0.5 * std::erfc(-(x - 0.05) / (0.02 * std::sqrt(2.0)));
    curve.points.push_back({x, n, static_cast<int>(std::lround(n * p))});
  }
  an::PsychometricFitOptions options;
  options.models = {an::ThetaModel::kIndependent};
  const an::PsychometricSummary summary = an::FitPsychometric(options, {curve});
  const an::ModelFit* fit = summary.Find(an::ThetaModel::kIndependent);
  if (fit == nullptr || !fit->converged || fit->curves.size() != 1 ||
      !fit->curves[0].threshold.value) {
    std::fprintf(stderr, "fit_consumer: no converged fit\n");
    return 1;
  }
  const double threshold = *fit->curves[0].threshold.value;
  std::printf("threshold %.6f\n", threshold);
  return std::fabs(threshold - 0.05) < 0.002 ? 0 : 1;
}
