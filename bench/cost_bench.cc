// relief_cost_bench: every cost ratio of the targets (docs/PERFORMANCE.md
// "Targets") in one Google Benchmark run (docs/PERFORMANCE.md "Cost
// ratios"; JSON with
// --benchmark_out=FILE --benchmark_out_format=json, summarised by
// bench/cost_summary.py).
//
//   BM_Render/<mode>/threads:<n>/theta:<deg>
//       the CPU renderer, 1024 x 1024 orthographic cylinder, builtin:plaster,
//       the CPU's best kernels; counter ns_per_pixel (per image pixel).
//   BM_Ratio25D/<object>/isa:<0 scalar|1 avx2|2 avx512>/threads:<n>/theta:<deg>
//       diffuse and 2.5d (s = 0.09) rendered alternately in every iteration
//       (the order swapped each time) with the given kernels through the
//       whole renderer. Each render is timed in CPU time (of the thread
//       with one thread, of the process with all), so that time slices
//       other processes take on a shared machine do not count; counters
//       diffuse_ns_per_pixel and 25d_ns_per_pixel (medians over the
//       iterations), ratio = their quotient (target <= 1.05), ratio_best of
//       the fastest iterations, and ratio_wall of wall-clock medians.
//       Objects: the plane (every pixel lit for theta < 90) and the
//       cylinder.
//   BM_ShadowSpeedup/<preset>/theta:<deg>
//       the physical reference's shadow test, brute force and fast
//       alternately, 1024 x 1024 field, one sample per pixel, one thread
//       (thread CPU time); counters brute_ns_per_sample, fast_ns_per_sample,
//       speedup.
//   BM_Fit/<model>, BM_Bootstrap1000/<model>/threads:<n>
//       the analysis on 2,016 trials (bench/analysis_data.h).
//   BM_GlFrame/..., BM_GlRatio25D/...            bench/cost_gl.cc
//   BM_StimuliThroughput/..., BM_StimuliRerun/...  bench/cost_stimuli.cc
//
// `threads:0` is every core. The ISA cap applies to the whole process for
// the benchmark's duration (stimuli::internal::SetActiveIsa).
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "bench/analysis_data.h"
#include "bench/cost_bench.h"
#include "relief/stimuli/reference.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/texture.h"
#include "stimuli/internal/kernels.h"

namespace relief::bench {
namespace {

using stimuli::Mode;
using stimuli::internal::Isa;
using Clock = std::chrono::steady_clock;

constexpr double kPixels = 1024.0 * 1024.0;

stimuli::TexturePtr Plaster(benchmark::State& state) {
  std::string error;
  auto t = stimuli::LoadTexture("builtin:plaster", {}, &error);
  if (!t) state.SkipWithError(error.c_str());
  return t;
}

stimuli::RenderOptions Scene(stimuli::ObjectKind object, Mode mode,
                             double theta, int threads) {
  stimuli::RenderOptions o;
  o.scene.object = object;
  o.scene.width = 1024;
  o.scene.height = 1024;
  o.scene.theta_deg = theta;
  o.scene.phi_deg = 0;
  o.shading.mode = mode;
  o.shading.s = 0.09;
  o.threads = threads;
  return o;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// CPU seconds of the calling thread or of the whole process.
double CpuSeconds(bool process) {
  timespec ts{};
  clock_gettime(process ? CLOCK_PROCESS_CPUTIME_ID : CLOCK_THREAD_CPUTIME_ID,
                &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double Min(const std::vector<double>& v) {
  return v.empty() ? 0 : *std::min_element(v.begin(), v.end());
}

// ---------------------------------------------------------------- render

void BM_Render(benchmark::State& state, Mode mode) {
  const auto texture = Plaster(state);
  if (!texture) return;
  const auto o = Scene(stimuli::ObjectKind::kCylinder, mode,
                       double(state.range(1)), int(state.range(0)));
  stimuli::Renderer renderer;
  stimuli::RenderResult result;
  std::string error;
  if (!renderer.Render(texture, o, &result, &error)) {  // warm the caches
    state.SkipWithError(error.c_str());
    return;
  }
  for (auto _ : state) {
    renderer.Render(texture, o, &result, &error);
    benchmark::DoNotOptimize(result.pixels.data());
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_pixel"] = benchmark::Counter(
      kPixels * double(state.iterations()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetLabel(stimuli::internal::IsaName(stimuli::internal::ActiveIsa()));
}

#define RELIEF_RENDER_BENCH(name, mode)    \
  BENCHMARK_CAPTURE(BM_Render, name, mode) \
      ->ArgNames({"threads", "theta"})     \
      ->ArgsProduct({{1, 0}, {40, 60}})    \
      ->Unit(benchmark::kMillisecond)      \
      ->UseRealTime()

RELIEF_RENDER_BENCH(warp, Mode::kWarp);
RELIEF_RENDER_BENCH(diffuse, Mode::kDiffuse);
RELIEF_RENDER_BENCH(blackshot, Mode::kBlackshot);
RELIEF_RENDER_BENCH(2.5d, Mode::k25D);

// ------------------------------------------------------ 2.5D / diffuse

void BM_Ratio25D(benchmark::State& state, stimuli::ObjectKind object) {
  const Isa isa = Isa(state.range(0));
  if (int(isa) > int(stimuli::internal::BestIsa())) {
    state.SkipWithError("this CPU lacks the instruction set");
    return;
  }
  const auto texture = Plaster(state);
  if (!texture) return;
  stimuli::internal::SetActiveIsa(isa);
  const double theta = double(state.range(2));
  const int threads = int(state.range(1));
  const auto diffuse = Scene(object, Mode::kDiffuse, theta, threads);
  const auto shade25 = Scene(object, Mode::k25D, theta, threads);
  stimuli::Renderer renderer;
  stimuli::RenderResult result;
  std::string error;
  if (!renderer.Render(texture, diffuse, &result, &error) ||
      !renderer.Render(texture, shade25, &result, &error)) {
    state.SkipWithError(error.c_str());
    stimuli::internal::SetActiveIsa(Isa::kAvx512);
    return;
  }
  const bool process = threads != 1;
  std::vector<double> td, t25, wd, w25;
  auto time = [&](const stimuli::RenderOptions& o, std::vector<double>* cpu,
                  std::vector<double>* wall) {
    const auto w0 = Clock::now();
    const double c0 = CpuSeconds(process);
    renderer.Render(texture, o, &result, &error);
    benchmark::DoNotOptimize(result.pixels.data());
    benchmark::ClobberMemory();
    cpu->push_back(CpuSeconds(process) - c0);
    wall->push_back(std::chrono::duration<double>(Clock::now() - w0).count());
  };
  bool swap = false;
  for (auto _ : state) {
    if (swap) {
      time(shade25, &t25, &w25);
      time(diffuse, &td, &wd);
    } else {
      time(diffuse, &td, &wd);
      time(shade25, &t25, &w25);
    }
    swap = !swap;
    state.SetIterationTime(td.back() + t25.back());
  }
  stimuli::internal::SetActiveIsa(Isa::kAvx512);
  const double md = Median(td), m25 = Median(t25);
  state.counters["diffuse_ns_per_pixel"] = 1e9 * md / kPixels;
  state.counters["25d_ns_per_pixel"] = 1e9 * m25 / kPixels;
  state.counters["ratio"] = md > 0 ? m25 / md : 0;
  state.counters["ratio_best"] = Min(td) > 0 ? Min(t25) / Min(td) : 0;
  state.counters["ratio_wall"] = Median(wd) > 0 ? Median(w25) / Median(wd) : 0;
  state.counters["object_fraction"] =
      double(result.coverage->object_pixels) / kPixels;
  state.SetLabel(stimuli::internal::IsaName(isa));
}

#define RELIEF_RATIO_BENCH(name, object)                      \
  BENCHMARK_CAPTURE(BM_Ratio25D, name, object)                \
      ->ArgNames({"isa", "threads", "theta"})                 \
      ->ArgsProduct({{0, 1, 2}, {1, 0}, {0, 40, 60, 80, 95}}) \
      ->MinTime(0.3)                                          \
      ->UseManualTime()                                       \
      ->Unit(benchmark::kMillisecond)

RELIEF_RATIO_BENCH(plane, stimuli::ObjectKind::kPlane);
RELIEF_RATIO_BENCH(cylinder, stimuli::ObjectKind::kCylinder);

// --------------------------------------------------- shadows fast/brute

stimuli::ReferenceRenderer* ShadowRenderer(stimuli::SurfacePreset preset) {
  static std::mutex mutex;
  static std::map<stimuli::SurfacePreset,
                  std::unique_ptr<stimuli::ReferenceRenderer>>
      cache;
  std::lock_guard<std::mutex> lock(mutex);
  auto& r = cache[preset];
  if (!r) {
    stimuli::SurfaceParams p = stimuli::PresetSurface(preset);
    p.size = 1024;
    std::string error;
    r = std::make_unique<stimuli::ReferenceRenderer>(
        stimuli::HeightField::Generate(p, &error));
  }
  return r.get();
}

void BM_ShadowSpeedup(benchmark::State& state, stimuli::SurfacePreset preset) {
  stimuli::ReferenceRenderer* renderer = ShadowRenderer(preset);
  stimuli::ReferenceOptions fast;
  fast.theta_deg = double(state.range(0));
  fast.supersample = 1;
  fast.threads = 1;
  fast.shadows = stimuli::ShadowMethod::kFast;
  stimuli::ReferenceOptions brute = fast;
  brute.shadows = stimuli::ShadowMethod::kBrute;
  stimuli::ReferenceResult result;
  std::string error;
  if (!renderer->Shadows(fast, &result, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  auto time = [&](const stimuli::ReferenceOptions& o) {
    // One thread: ReferenceRenderer runs it in an arena of its own, so the
    // process's CPU time is that thread's.
    const double c0 = CpuSeconds(true);
    renderer->Shadows(o, &result, &error);
    benchmark::DoNotOptimize(result.shadow.data());
    return CpuSeconds(true) - c0;
  };
  std::vector<double> tb, tf;
  for (auto _ : state) {
    const double b = time(brute);
    const double f = time(fast);
    tb.push_back(b);
    tf.push_back(f);
    state.SetIterationTime(b + f);
  }
  const double samples = double(result.samples);
  const double mb = Median(tb), mf = Median(tf);
  state.counters["brute_ns_per_sample"] = 1e9 * mb / samples;
  state.counters["fast_ns_per_sample"] = 1e9 * mf / samples;
  state.counters["speedup"] = mf > 0 ? mb / mf : 0;
  state.counters["shadowed"] = result.ShadowedFraction();
}

BENCHMARK_CAPTURE(BM_ShadowSpeedup, low, stimuli::SurfacePreset::kLow)
    ->ArgName("theta")
    ->Arg(40)
    ->Arg(80)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ShadowSpeedup, high, stimuli::SurfacePreset::kHigh)
    ->ArgName("theta")
    ->Arg(40)
    ->Arg(80)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------- fit and bootstrap

void BM_Fit(benchmark::State& state, analysis::ThetaModel model) {
  const auto data = FitDataSet();
  const auto o = FitOptions(model);
  for (auto _ : state) {
    benchmark::DoNotOptimize(analysis::FitPsychometric(o, data));
  }
}
BENCHMARK_CAPTURE(BM_Fit, independent, analysis::ThetaModel(0))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fit, shared, analysis::ThetaModel(1))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fit, tanpower, analysis::ThetaModel(2))
    ->Unit(benchmark::kMillisecond);

void BM_Bootstrap1000(benchmark::State& state, analysis::ThetaModel model) {
  const auto data = FitDataSet();
  auto o = FitOptions(model);
  o.bootstrap = 1000;
  o.threads = int(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(analysis::FitPsychometric(o, data));
  }
}
BENCHMARK_CAPTURE(BM_Bootstrap1000, independent, analysis::ThetaModel(0))
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(0)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Bootstrap1000, tanpower, analysis::ThetaModel(2))
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(0)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string line;
  std::getline(in, line);
  return line;
}

}  // namespace
}  // namespace relief::bench

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  namespace si = relief::stimuli::internal;
  benchmark::AddCustomContext("loadavg_at_start", relief::bench::LoadAverage());
  benchmark::AddCustomContext("best_isa", si::IsaName(si::BestIsa()));
  relief::bench::RegisterGlCostBenchmarks();
  relief::bench::RegisterStimuliCostBenchmarks();
  benchmark::RunSpecifiedBenchmarks();
  std::fprintf(stderr, "loadavg at end: %s\n",
               relief::bench::LoadAverage().c_str());
  benchmark::Shutdown();
  return 0;
}
