// Fit time of the psychometric models on a 2,000-trial data set (4 angles x
// 7 levels of s, about 71 trials a point, 2AFC Weibull with free lapse):
// point estimates with profile-likelihood intervals (the default), without
// them, with the default prior (posterior intervals); 1,000 bootstrap
// replicates (percentile and BCa); and the independent fits of 5,000
// one-level angles (the cost per condition).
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
  state.SetLabel(std::string(ThetaModelName(o.models[0])) +
                 ", profile intervals");
}
BENCHMARK(BM_Fit)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_FitNoProfile(benchmark::State& state) {
  const std::vector<CurveData> data = DataSet();
  PsychometricFitOptions o = Options(static_cast<ThetaModel>(state.range(0)));
  o.profile = false;
  for (auto _ : state) {
    benchmark::DoNotOptimize(FitPsychometric(o, data));
  }
  state.SetLabel(std::string(ThetaModelName(o.models[0])) + ", Wald only");
}
BENCHMARK(BM_FitNoProfile)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_FitPrior(benchmark::State& state) {
  const std::vector<CurveData> data = DataSet();
  PsychometricFitOptions o = Options(static_cast<ThetaModel>(state.range(0)));
  o.prior = DefaultPrior();
  for (auto _ : state) {
    benchmark::DoNotOptimize(FitPsychometric(o, data));
  }
  state.SetLabel(std::string(ThetaModelName(o.models[0])) +
                 ", default prior, posterior intervals");
}
BENCHMARK(BM_FitPrior)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);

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
    ->UseRealTime()
    ->Iterations(1);

// 5,000 angles with one level each: independent fits only (the models
// across angle stop at kMaxAnglesAcross).
void BM_ManyAngles(benchmark::State& state) {
  std::vector<CurveData> data;
  const int n = static_cast<int>(state.range(0));
  for (int i = 0; i < n; ++i) {
    data.push_back({0.01 + 89.98 * i / n, {{0.05, 10, i % 11}}});
  }
  PsychometricFitOptions o = Options(ThetaModel::kIndependent);
  o.models = {ThetaModel::kIndependent, ThetaModel::kShared,
              ThetaModel::kTanPower};
  for (auto _ : state) {
    benchmark::DoNotOptimize(FitPsychometric(o, data));
  }
  state.SetLabel(std::to_string(n) + " one-level angles");
}
BENCHMARK(BM_ManyAngles)
    ->Arg(500)
    ->Arg(5000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace relief::analysis

BENCHMARK_MAIN();
