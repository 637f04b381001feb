// The physical reference's shadow test (docs/PERFORMANCE.md
// "Shadows: fast against brute force"): the accelerated horizon-bound
// method against the brute-force march, which make identical decisions
// (tests/stimuli/reference_test.cc). A 1024 x 1024 field of each preset's
// parameters, one sample per pixel (BM_Shadows) or the default 2 x 2
// (BM_ShadowsSS2, 2048 x 2048 samples), light azimuth 0 (and 30 degrees,
// where the bound is not exact), one thread, so that the ratio is the work
// ratio. Named BM_Shadows[SS2]/<preset>_<method>/theta:<deg>/phi:<deg>.
//
// Counters: ns_per_sample, steps_per_sample (exact ray samples evaluated
// per surface sample) and shadowed (the fraction in attached or cast
// shadow, the same for both methods).
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <mutex>

#include "relief/stimuli/reference.h"

namespace {

using relief::stimuli::HeightField;
using relief::stimuli::ReferenceOptions;
using relief::stimuli::ReferenceRenderer;
using relief::stimuli::ReferenceResult;
using relief::stimuli::ShadowMethod;
using relief::stimuli::SurfacePreset;

constexpr int kSize = 1024;

ReferenceRenderer* RendererFor(SurfacePreset preset) {
  static std::mutex mutex;
  static std::map<SurfacePreset, std::unique_ptr<ReferenceRenderer>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  auto& r = cache[preset];
  if (!r) {
    relief::stimuli::SurfaceParams p = relief::stimuli::PresetSurface(preset);
    p.size = kSize;
    std::string error;
    r = std::make_unique<ReferenceRenderer>(HeightField::Generate(p, &error));
  }
  return r.get();
}

void Shadows(benchmark::State& state, SurfacePreset preset, ShadowMethod method,
             int supersample) {
  ReferenceRenderer* renderer = RendererFor(preset);
  ReferenceOptions options;
  options.theta_deg = double(state.range(0));
  options.phi_deg = double(state.range(1));
  options.supersample = supersample;
  options.shadows = method;
  options.threads = 1;
  ReferenceResult result;
  std::string error;
  if (!renderer->Shadows(options, &result, &error)) {  // warm the samples
    state.SkipWithError(error.c_str());
    return;
  }
  for (auto _ : state) {
    renderer->Shadows(options, &result, &error);
    benchmark::DoNotOptimize(result.shadow.data());
    benchmark::ClobberMemory();
  }
  const double samples = double(result.samples);
  state.counters["ns_per_sample"] = benchmark::Counter(
      samples * state.iterations(),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["steps_per_sample"] = double(result.march_steps) / samples;
  state.counters["shadowed"] = result.ShadowedFraction();
}

void BM_Shadows(benchmark::State& state, SurfacePreset preset,
                ShadowMethod method) {
  Shadows(state, preset, method, 1);
}

void BM_ShadowsSS2(benchmark::State& state, SurfacePreset preset,
                   ShadowMethod method) {
  Shadows(state, preset, method, 2);
}

void Angles(benchmark::internal::Benchmark* b) {
  for (int theta : {20, 40, 60, 70, 80, 85}) b->Args({theta, 0});
  for (int theta : {40, 80}) b->Args({theta, 30});
  b->ArgNames({"theta", "phi"})->Unit(benchmark::kMillisecond);
}

void FewAngles(benchmark::internal::Benchmark* b) {
  for (int theta : {40, 80}) b->Args({theta, 0});
  b->ArgNames({"theta", "phi"})->Unit(benchmark::kMillisecond);
}

BENCHMARK_CAPTURE(BM_Shadows, low_fast, SurfacePreset::kLow,
                  ShadowMethod::kFast)
    ->Apply(Angles);
BENCHMARK_CAPTURE(BM_Shadows, low_brute, SurfacePreset::kLow,
                  ShadowMethod::kBrute)
    ->Apply(Angles);
BENCHMARK_CAPTURE(BM_Shadows, high_fast, SurfacePreset::kHigh,
                  ShadowMethod::kFast)
    ->Apply(Angles);
BENCHMARK_CAPTURE(BM_Shadows, high_brute, SurfacePreset::kHigh,
                  ShadowMethod::kBrute)
    ->Apply(Angles);

BENCHMARK_CAPTURE(BM_ShadowsSS2, low_fast, SurfacePreset::kLow,
                  ShadowMethod::kFast)
    ->Apply(FewAngles);
BENCHMARK_CAPTURE(BM_ShadowsSS2, low_brute, SurfacePreset::kLow,
                  ShadowMethod::kBrute)
    ->Apply(FewAngles);
BENCHMARK_CAPTURE(BM_ShadowsSS2, high_fast, SurfacePreset::kHigh,
                  ShadowMethod::kFast)
    ->Apply(FewAngles);
BENCHMARK_CAPTURE(BM_ShadowsSS2, high_brute, SurfacePreset::kHigh,
                  ShadowMethod::kBrute)
    ->Apply(FewAngles);

}  // namespace

BENCHMARK_MAIN();
