// `relief stimuli` cases of relief_cost_bench. The command is not merged
// into this branch yet, so there is nothing to time: one benchmark says so
// as an error in the output (never a number). When it is merged, replace
// BM_StimuliPending with
//
//   BM_StimuliThroughput/<protocol>
//       every distinct stimulus of protocols/<protocol>.toml rendered once
//       into a temporary folder (a fresh cache each iteration), counters
//       stimuli_per_second and ns_per_pixel;
//   BM_StimuliRerun/<protocol>
//       the same folder again, where nothing changed (the cost of deciding
//       that nothing needs rendering).
#include <benchmark/benchmark.h>

#include "bench/cost_bench.h"

namespace relief::bench {

namespace {

void BM_StimuliPending(benchmark::State& state) {
  for (auto _ : state) {
  }
  state.SkipWithError(
      "relief stimuli cases not built: the command is not in this branch "
      "yet (bench/cost_stimuli.cc)");
}

}  // namespace

void RegisterStimuliCostBenchmarks() {
  benchmark::RegisterBenchmark("BM_StimuliThroughput/pending",
                               BM_StimuliPending)
      ->Iterations(1);
}

}  // namespace relief::bench
