// A reported number of the analysis: value, standard error and interval,
// each possibly undefined (nullopt), never NaN.
#ifndef RELIEF_ANALYSIS_ESTIMATE_H_
#define RELIEF_ANALYSIS_ESTIMATE_H_

#include <optional>

namespace relief::analysis {

struct Estimate {
  std::optional<double> value;
  /// From the observed Fisher information (delta method for derived values).
  std::optional<double> se;
  /// Parametric-bootstrap percentile interval; set only when bootstrapped.
  std::optional<double> lo;
  std::optional<double> hi;
  /// Estimated and away from its bounds (fixed values and values at a bound
  /// have no standard error).
  bool free = false;
};

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_ESTIMATE_H_
