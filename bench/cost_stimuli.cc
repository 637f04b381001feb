// `relief stimuli` cases of relief_cost_bench, in process through the
// library call the command makes (protocols::GenerateStimuli, CPU backend,
// every core, PNG files):
//
//   BM_StimuliThroughput/<protocol>
//       every distinct stimulus of protocols/<protocol>.toml (each condition
//       at offset 0, at the protocol's own size) rendered once into a fresh
//       temporary folder each iteration, so nothing is cached on disk;
//       counters stimuli_per_second and ns_per_pixel (wall time of the call
//       per output pixel of the whole set, statistics and PNG writing
//       included);
//   BM_StimuliRerun/<protocol>
//       the same call again into a folder that already holds the set:
//       nothing to render, the cost of deciding so (hashing the inputs,
//       reading the manifest, checking the files); counter
//       stimuli_per_second.
//
// Counters `stimuli` and `rendered` say how many the set has and how many
// the last call rendered (all of them, and 0 for a rerun). Built-in
// textures are generated before timing (LoadTexture caches them); the
// process start-up of `relief` is not included (docs/PERFORMANCE.md,
// "relief stimuli throughput", measures the command end to end).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include "bench/cost_bench.h"
#include "bench/stimuli_bench_util.h"
#include "relief/protocols/stimulus_generate.h"

namespace relief::bench {

namespace {

namespace fs = std::filesystem;

// The protocols timed: the default one.
const char* const kProtocols[] = {"roughness-2afc"};

void Report(benchmark::State& state, size_t stimuli, int rendered) {
  state.counters["stimuli"] = double(stimuli);
  state.counters["rendered"] = rendered;
  state.counters["stimuli_per_second"] = benchmark::Counter(
      double(stimuli), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_StimuliThroughput(benchmark::State& state,
                          const std::string& protocol) {
  std::vector<protocols::StimulusItem> items;
  std::string error;
  if (!ProtocolItems(protocol, 0, "", &items, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  const std::string root = MakeTempDir("relief-cost-bench");
  if (root.empty()) {
    state.SkipWithError("cannot make a temporary folder");
    return;
  }
  int rendered = 0;
  int n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const std::string out = root + "/" + std::to_string(n++);
    state.ResumeTiming();
    const protocols::GenerateSummary s =
        protocols::GenerateStimuli(items, BenchGenerateOptions(out));
    state.PauseTiming();
    if (!s.error.empty()) {
      state.SkipWithError(s.error.c_str());
      state.ResumeTiming();
      break;
    }
    rendered = s.rendered;
    fs::remove_all(out);
    state.ResumeTiming();
  }
  fs::remove_all(root);
  Report(state, items.size(), rendered);
  state.counters["ns_per_pixel"] = benchmark::Counter(
      double(SetPixels(items)), benchmark::Counter::kIsIterationInvariantRate |
                                    benchmark::Counter::kInvert);
}

void BM_StimuliRerun(benchmark::State& state, const std::string& protocol) {
  std::vector<protocols::StimulusItem> items;
  std::string error;
  if (!ProtocolItems(protocol, 0, "", &items, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  const std::string root = MakeTempDir("relief-cost-bench");
  if (root.empty()) {
    state.SkipWithError("cannot make a temporary folder");
    return;
  }
  const protocols::GenerateSummary first =
      protocols::GenerateStimuli(items, BenchGenerateOptions(root));
  if (!first.error.empty()) {
    state.SkipWithError(first.error.c_str());
    fs::remove_all(root);
    return;
  }
  int rendered = -1;
  for (auto _ : state) {
    const protocols::GenerateSummary s =
        protocols::GenerateStimuli(items, BenchGenerateOptions(root));
    if (!s.error.empty()) {
      state.SkipWithError(s.error.c_str());
      break;
    }
    rendered = s.rendered;
  }
  fs::remove_all(root);
  Report(state, items.size(), rendered);
}

}  // namespace

void RegisterStimuliCostBenchmarks() {
  for (const char* protocol : kProtocols) {
    const std::string name(protocol);
    benchmark::RegisterBenchmark(("BM_StimuliThroughput/" + name).c_str(),
                                 BM_StimuliThroughput, name)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("BM_StimuliRerun/" + name).c_str(),
                                 BM_StimuliRerun, name)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

}  // namespace relief::bench
