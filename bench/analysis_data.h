// The data set of the fit and bootstrap benchmarks (analysis_bench.cc,
// cost_bench.cc): 2,016 trials of a 2AFC Weibull observer with lapse, 4
// angles x 7 levels of s (72 trials a point), and the fit options.
#ifndef RELIEF_BENCH_ANALYSIS_DATA_H_
#define RELIEF_BENCH_ANALYSIS_DATA_H_

#include <random>
#include <vector>

#include "relief/analysis/psychometric_fit.h"

namespace relief::bench {

inline std::vector<analysis::CurveData> FitDataSet() {
  using namespace relief::analysis;
  std::mt19937_64 rng(1);
  std::vector<CurveData> curves;
  const int per_point = 2000 / 28 + 1;  // 72 x 28 = 2,016 trials
  for (double th : {20.0, 40.0, 60.0, 80.0}) {
    const double t = TanPowerThreshold(0.05, 1.0, th);
    CurveData c{th, {}};
    for (double f : {0.3, 0.55, 0.8, 1.0, 1.25, 1.6, 2.2}) {
      const double x = f * t;
      const double p =
          Psi(Family::kWeibull, x, AlphaForThreshold(Family::kWeibull, t, 3.0),
              3.0, 0.5, 0.02);
      std::binomial_distribution<int> bin(per_point, p);
      c.points.push_back({x, per_point, bin(rng)});
    }
    curves.push_back(c);
  }
  return curves;
}

/// 2AFC Weibull, guess 0.5 fixed, lapse free in [0, 0.06], one model.
inline analysis::PsychometricFitOptions FitOptions(analysis::ThetaModel model) {
  analysis::PsychometricFitOptions o;
  o.family = analysis::Family::kWeibull;
  o.guess = {false, 0.5, 0.0, 0.5};
  o.lapse = {true, 0.0, 0.0, 0.06};
  o.models = {model};
  return o;
}

}  // namespace relief::bench

#endif  // RELIEF_BENCH_ANALYSIS_DATA_H_
