// The cost-ratio benchmark (relief_cost_bench, docs/PERFORMANCE.md "Cost
// ratios"): the parts that come from other libraries register here, each
// in its own file, so that a backend merged later adds its cases in one
// place.
#ifndef RELIEF_BENCH_COST_BENCH_H_
#define RELIEF_BENCH_COST_BENCH_H_

namespace relief::bench {

/// GL frame time per mode and the GL 2.5D/diffuse ratio, the scene of the
/// CPU cases (bench/cost_gl.cc; GPU timer queries where they measure the
/// rendering, process CPU time on a software rasterizer).
void RegisterGlCostBenchmarks();

/// `relief stimuli` throughput and rerun cost for the example protocols
/// (bench/cost_stimuli.cc).
void RegisterStimuliCostBenchmarks();

}  // namespace relief::bench

#endif  // RELIEF_BENCH_COST_BENCH_H_
