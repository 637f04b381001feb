// A reported number of the analysis: value, standard error and intervals,
// each possibly undefined (nullopt), never NaN.
#ifndef RELIEF_ANALYSIS_ESTIMATE_H_
#define RELIEF_ANALYSIS_ESTIMATE_H_

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace relief::analysis {

/// How an interval was computed (docs/ANALYSIS.md "Uncertainty").
enum class IntervalKind {
  kNone,
  /// value +- z se, se from the observed Fisher information.
  kWald,
  /// {u : 2 (max log L - max log L given u) <= chi^2_1(level)}.
  kProfile,
  /// Equal-tailed interval of the marginal posterior (fits with a prior).
  kPosterior,
  /// Bootstrap percentiles.
  kPercentile,
  /// Bias-corrected and accelerated bootstrap (Efron 1987), acceleration
  /// from the delete-one-trial jackknife.
  kBca,
};

/// "wald", "profile", "posterior", "percentile", "bca" ("none").
std::string_view IntervalKindName(IntervalKind kind);

struct Interval {
  IntervalKind kind = IntervalKind::kNone;
  /// nullopt on a side where the interval is unbounded: the profile or
  /// posterior had not fallen to the level where the parameter meets its
  /// bound (or the bootstrap could not say).
  std::optional<double> lo;
  std::optional<double> hi;
  /// How, where the kind leaves a choice: posterior intervals by "grid"
  /// (numerical integration), "laplace" (checked) or "profile posterior"
  /// (the Laplace approximation failed its check).
  std::string method;
};

struct Estimate {
  std::optional<double> value;
  /// From the observed Fisher information (delta method for derived
  /// values); null at a bound and where the information is near singular.
  std::optional<double> se;
  /// The reported interval, of kind `interval`: profile likelihood for
  /// maximum-likelihood fits, posterior with a prior, bootstrap percentile
  /// for scales. Null sides are unbounded (see `intervals`).
  std::optional<double> lo;
  std::optional<double> hi;
  IntervalKind interval = IntervalKind::kNone;
  /// Every interval computed for this number, the reported one included.
  std::vector<Interval> intervals;
  /// Estimated and away from its bounds (fixed values and values at a bound
  /// have no standard error).
  bool free = false;
  /// A free parameter (or a quantity depending on one) at its bound.
  bool at_bound = false;

  /// The interval of `kind`, or null if none was computed.
  const Interval* Find(IntervalKind kind) const {
    for (const Interval& i : intervals) {
      if (i.kind == kind) return &i;
    }
    return nullptr;
  }
};

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_ESTIMATE_H_
