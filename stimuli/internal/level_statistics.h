// The statistics of a render whose every value is a function of its texel's
// level (the plane contract with per-level tables, renderer.cc): the
// histogram, the counts and the values of the percentiles' bins come from
// the texture's level counts; the sums and moments from the values, as
// always (docs/PERFORMANCE.md, "Statistics of a render from levels").
#ifndef RELIEF_STIMULI_INTERNAL_LEVEL_STATISTICS_H_
#define RELIEF_STIMULI_INTERNAL_LEVEL_STATISTICS_H_

#include <cstdint>
#include <optional>
#include <span>

#include "relief/stimuli/statistics.h"

namespace relief::stimuli::internal {

struct LevelFrame {
  /// The render's values, which hold level_value[k] level_count[k] times
  /// for each level k, in any order.
  std::span<const float> values;
  std::span<const float> level_value;
  std::span<const int64_t> level_count;
};

/// ComputeStatistics(frame.values, {}, options), bit for bit, or nullopt
/// where the values are found not to be those of the levels (their sum or
/// second moment disagrees with the levels' beyond rounding, a count is
/// off, or a level's value is outside [0, 1]): the caller then computes
/// them from the values alone.
std::optional<ImageStatistics> LevelStatistics(
    const LevelFrame& frame, const StatisticsOptions& options);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_LEVEL_STATISTICS_H_
