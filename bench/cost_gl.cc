// GL cases of relief_cost_bench. The OpenGL backend (relief::stimuli_gl)
// is not merged into this branch yet, so there is nothing to time: one
// benchmark says so as an error in the output (never a number). When the
// backend is merged, replace BM_GlPending with, for every mode,
//
//   BM_GlFrame/<mode>/object:<plane|cylinder>/theta:<deg>
//       GPU time of one frame from GL_TIME_ELAPSED timer queries, vsync
//       off, the scene of BM_Render (1024 x 1024), counter ns_per_pixel;
//   BM_GlRatio25D/object:<...>/theta:<deg>
//       diffuse and 2.5d frames interleaved as in BM_Ratio25D, counters
//       diffuse_ns_per_pixel, 25d_ns_per_pixel, ratio (target <= 1.05);
//
// and link relief_cost_bench with relief::stimuli_gl (bench/CMakeLists.txt).
// The GL stress cases go in tests/stress/gl_stress_test.cc.
#include <benchmark/benchmark.h>

#include "bench/cost_bench.h"

namespace relief::bench {

namespace {

void BM_GlPending(benchmark::State& state) {
  for (auto _ : state) {
  }
  state.SkipWithError(
      "GL cases not built: relief::stimuli_gl is not in this branch yet "
      "(bench/cost_gl.cc)");
}

}  // namespace

void RegisterGlCostBenchmarks() {
  benchmark::RegisterBenchmark("BM_GlFrame/pending", BM_GlPending)
      ->Iterations(1);
}

}  // namespace relief::bench
