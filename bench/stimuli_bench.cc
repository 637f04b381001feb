// Throughput of stimulus-set generation (`relief stimuli`), in process:
// the default protocol (protocols/roughness-2afc.toml: 28 distinct stimuli
// at offset 0, or 496 for one observer's session) at a small size, a first
// run into an empty folder against a rerun that finds everything up to
// date. Counter `stimuli/s` is the set's size over the time of one call.
//
//   build/release/bench/relief_stimuli_bench --benchmark_min_time=2
//
// The built-in texture is generated once per process (before timing), as
// LoadTexture caches it; a `relief stimuli` process also pays its start-up
// and that generation (see docs/PERFORMANCE.md).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include "bench/stimuli_bench_util.h"
#include "relief/protocols/stimulus_generate.h"
#include "relief/protocols/stimulus_set.h"

namespace {

namespace fs = std::filesystem;
using namespace relief;
using bench::BenchGenerateOptions;

// The default protocol at `size` x `size` pixels; `observer` empty: each
// condition at offset 0, else that observer's first session. Empty (and
// the benchmark skipped with the reason) when it cannot be expanded.
std::vector<protocols::StimulusItem> DefaultItems(benchmark::State& state,
                                                  int size,
                                                  const std::string& observer) {
  std::vector<protocols::StimulusItem> items;
  std::string error;
  if (!bench::ProtocolItems("roughness-2afc", size, observer, &items, &error)) {
    state.SkipWithError(error.c_str());
    items.clear();
  }
  return items;
}

void Report(benchmark::State& state, size_t stimuli, int rendered) {
  state.counters["stimuli"] = static_cast<double>(stimuli);
  state.counters["rendered"] = rendered;
  state.counters["stimuli/s"] =
      benchmark::Counter(static_cast<double>(stimuli),
                         benchmark::Counter::kIsIterationInvariantRate);
}

void FirstRun(benchmark::State& state, const std::string& observer) {
  const std::vector<protocols::StimulusItem> items =
      DefaultItems(state, static_cast<int>(state.range(0)), observer);
  if (items.empty()) return;
  const std::string root = bench::MakeTempDir("relief-stimuli-bench");
  int rendered = 0;
  int n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const std::string out = root + "/" + std::to_string(n++);
    state.ResumeTiming();
    const protocols::GenerateSummary s =
        protocols::GenerateStimuli(items, BenchGenerateOptions(out));
    if (!s.error.empty()) state.SkipWithError(s.error.c_str());
    rendered = s.rendered;
    state.PauseTiming();
    fs::remove_all(out);
    state.ResumeTiming();
  }
  Report(state, items.size(), rendered);
  fs::remove_all(root);
}

void Rerun(benchmark::State& state, const std::string& observer) {
  const std::vector<protocols::StimulusItem> items =
      DefaultItems(state, static_cast<int>(state.range(0)), observer);
  if (items.empty()) return;
  const std::string root = bench::MakeTempDir("relief-stimuli-bench");
  protocols::GenerateStimuli(items, BenchGenerateOptions(root));
  int rendered = -1;
  for (auto _ : state) {
    const protocols::GenerateSummary s =
        protocols::GenerateStimuli(items, BenchGenerateOptions(root));
    if (!s.error.empty()) state.SkipWithError(s.error.c_str());
    rendered = s.rendered;
  }
  Report(state, items.size(), rendered);
  fs::remove_all(root);
}

void BM_DefaultProtocolFirstRun(benchmark::State& state) {
  FirstRun(state, "");
}
void BM_DefaultProtocolRerun(benchmark::State& state) { Rerun(state, ""); }
void BM_OneSessionFirstRun(benchmark::State& state) {
  FirstRun(state, "sim01");
}
void BM_OneSessionRerun(benchmark::State& state) { Rerun(state, "sim01"); }

BENCHMARK(BM_DefaultProtocolFirstRun)
    ->Arg(64)
    ->Arg(289)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_DefaultProtocolRerun)
    ->Arg(64)
    ->Arg(289)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_OneSessionFirstRun)
    ->Arg(64)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_OneSessionRerun)
    ->Arg(64)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
