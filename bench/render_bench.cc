// CPU renderer cost per mode (docs/PERFORMANCE.md "Targets"): ns per image
// pixel of a 1024 x 1024 orthographic cylinder with the built-in plaster
// texture, one thread and all threads. Each mode's benchmark is named like its
// diffuse twin: BM_RenderCylinder1024/<mode>/threads:<n> (0 = all cores).
//
// The geometry pass is cached by the renderer (it does not depend on the
// light or the mode), so an iteration is what a new light or mode costs:
// table lookup, background gaps and the shading pass. The shading tables
// are built once before timing, as the renderer caches them per texture.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>

#include "relief/stimuli/renderer.h"
#include "relief/stimuli/tables.h"
#include "relief/stimuli/texture.h"

namespace {

using relief::stimuli::Mode;

void BM_RenderCylinder1024(benchmark::State& state, Mode mode) {
  std::string error;
  const auto texture =
      relief::stimuli::LoadTexture("builtin:plaster", {}, &error);
  if (!texture) {
    state.SkipWithError(error.c_str());
    return;
  }
  relief::stimuli::RenderOptions options;
  options.scene.object = relief::stimuli::ObjectKind::kCylinder;
  options.scene.width = 1024;
  options.scene.height = 1024;
  options.scene.theta_deg = double(state.range(1));
  options.scene.phi_deg = 0;
  options.shading.mode = mode;
  options.shading.s = 0.09;
  options.threads = static_cast<int>(state.range(0));
  relief::stimuli::Renderer renderer;
  relief::stimuli::RenderResult result;
  if (!renderer.Render(texture, options, &result, &error)) {  // warm caches
    state.SkipWithError(error.c_str());
    return;
  }
  for (auto _ : state) {
    renderer.Render(texture, options, &result, &error);
    benchmark::DoNotOptimize(result.pixels.data());
    benchmark::ClobberMemory();
  }
  const double pixels = 1024.0 * 1024.0;
  state.counters["ns_per_pixel"] = benchmark::Counter(
      pixels * state.iterations(),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["object_fraction"] =
      double(result.coverage->object_pixels) / pixels;
}

#define RELIEF_MODE_BENCH(name, mode)                  \
  BENCHMARK_CAPTURE(BM_RenderCylinder1024, name, mode) \
      ->ArgNames({"threads", "theta"})                 \
      ->ArgsProduct({{1, 0}, {0, 40, 60}})             \
      ->Unit(benchmark::kMillisecond)                  \
      ->UseRealTime()

RELIEF_MODE_BENCH(warp, Mode::kWarp);
RELIEF_MODE_BENCH(diffuse, Mode::kDiffuse);
RELIEF_MODE_BENCH(blackshot, Mode::kBlackshot);
RELIEF_MODE_BENCH(2.5d, Mode::k25D);

}  // namespace

BENCHMARK_MAIN();
