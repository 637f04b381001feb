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
#include <stdlib.h>

#include <filesystem>
#include <string>
#include <vector>

#include "protocols/protocol.h"
#include "protocols/stimulus_generate.h"
#include "protocols/stimulus_set.h"
#include "stimuli/texture.h"

namespace {

namespace fs = std::filesystem;
using namespace relief;

std::string MakeTempDir() {
  std::string pattern =
      (fs::temp_directory_path() / "relief-stimuli-bench-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) return "";
  return pattern;
}

// The default protocol at `size` x `size` pixels; `observer` empty: each
// condition at offset 0, else that observer's first session.
std::vector<protocols::StimulusItem> DefaultItems(int size,
                                                  const std::string& observer) {
  const protocols::LoadResult loaded = protocols::LoadProtocol(
      std::string(RELIEF_SOURCE_DIR) + "/protocols/roughness-2afc.toml");
  if (!loaded.ok()) return {};
  protocols::Protocol p = *loaded.protocol;
  p.stimulus.width_px = p.stimulus.height_px = size;
  protocols::StimulusSetOptions o;
  o.observer = observer;
  std::vector<protocols::StimulusItem> items;
  std::string error;
  protocols::ProtocolStimuli(p, o, &items, &error);
  std::string why;
  stimuli::LoadTexture("builtin:plaster", {}, &why);  // cached from here on
  return items;
}

protocols::GenerateOptions Options(const std::string& out) {
  protocols::GenerateOptions o;
  o.out_dir = out;
  o.generator = {{"source", "bench"}};
  return o;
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
      DefaultItems(static_cast<int>(state.range(0)), observer);
  const std::string root = MakeTempDir();
  int rendered = 0;
  int n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const std::string out = root + "/" + std::to_string(n++);
    state.ResumeTiming();
    const protocols::GenerateSummary s =
        protocols::GenerateStimuli(items, Options(out));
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
      DefaultItems(static_cast<int>(state.range(0)), observer);
  const std::string root = MakeTempDir();
  protocols::GenerateStimuli(items, Options(root));
  int rendered = -1;
  for (auto _ : state) {
    const protocols::GenerateSummary s =
        protocols::GenerateStimuli(items, Options(root));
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
