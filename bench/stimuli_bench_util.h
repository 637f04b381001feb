// Shared by the `relief stimuli` benchmarks (bench/stimuli_bench.cc and the
// BM_Stimuli* cases of relief_cost_bench, bench/cost_stimuli.cc): the
// example protocols' stimulus sets, temporary output folders and the
// generation options both time.
#ifndef RELIEF_BENCH_STIMULI_BENCH_UTIL_H_
#define RELIEF_BENCH_STIMULI_BENCH_UTIL_H_

#include <cstdint>
#include <string>
#include <vector>

#include "relief/protocols/stimulus_generate.h"
#include "relief/protocols/stimulus_set.h"

namespace relief::bench {

/// Creates an empty folder under the system's temporary folder whose name
/// starts with `prefix`. Returns its path, or "" if it cannot be made.
std::string MakeTempDir(const std::string& prefix);

/// The distinct stimuli of protocols/<protocol>.toml in the source tree.
/// `size` > 0 replaces the protocol's stimulus size by `size` x `size`
/// pixels (0 keeps it). `observer` empty: each condition at offset 0; else
/// that observer's first session. The built-in textures the set uses are
/// loaded once here (LoadTexture caches them), so that timing excludes
/// their generation. Returns false and a one-line `error` when the protocol
/// cannot be read or expanded.
bool ProtocolItems(const std::string& protocol, int size,
                   const std::string& observer,
                   std::vector<protocols::StimulusItem>* items,
                   std::string* error);

/// Output pixels of the whole set (the sum of width x height).
int64_t SetPixels(const std::vector<protocols::StimulusItem>& items);

/// What the benchmarks pass to GenerateStimuli: the CPU backend, every
/// core, PNG files into `out_dir`.
protocols::GenerateOptions BenchGenerateOptions(const std::string& out_dir);

}  // namespace relief::bench

#endif  // RELIEF_BENCH_STIMULI_BENCH_UTIL_H_
