// Fit time of the psychometric models on a 2,000-trial data set (4 angles x
// 7 levels of s, about 71 trials a point, 2AFC Weibull with free lapse), and
// of 1,000 parametric-bootstrap replicates.
#include <benchmark/benchmark.h>

#include "bench/analysis_data.h"
#include "relief/analysis/psychometric_fit.h"

namespace relief::analysis {
namespace {

std::vector<CurveData> DataSet() { return bench::FitDataSet(); }

PsychometricFitOptions Options(ThetaModel model) {
  return bench::FitOptions(model);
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
