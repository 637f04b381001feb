// Fit time of the psychometric models on a 2,000-trial data set (4 angles x
// 7 levels of s, about 71 trials a point, 2AFC Weibull with free lapse), and
// of 1,000 parametric-bootstrap replicates.
#include <benchmark/benchmark.h>

#include <random>

#include "analysis/psychometric_fit.h"

namespace relief::analysis {
namespace {

std::vector<CurveData> DataSet() {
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

PsychometricFitOptions Options(ThetaModel model) {
  PsychometricFitOptions o;
  o.family = Family::kWeibull;
  o.guess = {false, 0.5, 0.0, 0.5};
  o.lapse = {true, 0.0, 0.0, 0.06};
  o.models = {model};
  return o;
}

// Note: shared and tanpower include the independent fits they start from.
void BM_Fit(benchmark::State& state) {
  const std::vector<CurveData> data = DataSet();
  const PsychometricFitOptions o =
      Options(static_cast<ThetaModel>(state.range(0)));
  for (auto _ : state) {
    benchmark::DoNotOptimize(FitPsychometric(o, data));
  }
  state.SetLabel(std::string(ThetaModelName(o.models[0])));
}
BENCHMARK(BM_Fit)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_Bootstrap1000(benchmark::State& state) {
  const std::vector<CurveData> data = DataSet();
  PsychometricFitOptions o = Options(static_cast<ThetaModel>(state.range(0)));
  o.bootstrap = 1000;
  o.threads = static_cast<int>(state.range(1));
  for (auto _ : state) {
    benchmark::DoNotOptimize(FitPsychometric(o, data));
  }
  state.SetLabel(std::string(ThetaModelName(o.models[0])) + ", threads " +
                 std::to_string(o.threads));
}
BENCHMARK(BM_Bootstrap1000)
    ->Args({0, 1})
    ->Args({2, 1})
    ->Args({0, 0})
    ->Args({2, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace relief::analysis

BENCHMARK_MAIN();
