// Paired-comparison scaling of items (the shading modes) by maximum
// likelihood:
//
//   thurstone      P(a beats b) = Phi(mu_a - mu_b)     (Case V; the unit is
//                  the standard deviation of the difference of two
//                  discriminal processes; multiply by sqrt(2) for the unit
//                  of one process)
//   bradley-terry  P(a beats b) = 1 / (1 + exp(-(mu_a - mu_b)))  (mu is the
//                  natural log of the Bradley-Terry ability)
//
// The first item (in order of first appearance) is fixed at 0. Standard
// errors from the observed Fisher information; percentile intervals from a
// parametric bootstrap when asked for.
#ifndef RELIEF_ANALYSIS_PAIRED_SCALING_H_
#define RELIEF_ANALYSIS_PAIRED_SCALING_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relief/analysis/estimate.h"

namespace relief::analysis {

/// Item a won a_wins of its comparisons with item b and lost b_wins.
struct PairCount {
  std::string a;
  std::string b;
  int a_wins = 0;
  int b_wins = 0;
};

enum class ScalingMethod { kThurstone, kBradleyTerry };

/// "thurstone", "bradley-terry".
std::string_view ScalingMethodName(ScalingMethod method);
std::optional<ScalingMethod> ParseScalingMethod(std::string_view name);

struct ScalingOptions {
  ScalingMethod method = ScalingMethod::kBradleyTerry;
  int bootstrap = 0;  // parametric bootstrap replicates
  std::uint64_t seed = 1;
  int threads = 0;  // 0: all cores
  double ci_level = 0.95;
  bool IsValid(std::string* why) const;
};

struct ScaleValue {
  std::string item;
  Estimate value;       // the scale value, 0 (fixed) for the first item
  int comparisons = 0;  // trials involving the item
};

struct ScalingResult {
  ScalingMethod method = ScalingMethod::kBradleyTerry;
  std::vector<ScaleValue> items;  // in order of first appearance
  double loglik = 0.0;            // including log C(n, k) per pair
  double deviance = 0.0;          // against the saturated model
  int deviance_df = 0;            // pairs with trials - (items - 1)
  std::optional<double> deviance_p_chi2;
  std::optional<double> deviance_p_mc;
  bool converged = false;
  int bootstrap_ok = 0;
  std::vector<std::string> warnings;
};

/// Fits the scale. Rows with a == b or no trials are ignored (with a
/// warning); a disconnected comparison graph or an item that always wins or
/// always loses gives warnings and null standard errors, never NaN.
/// Requires options.IsValid().
ScalingResult FitScaling(const ScalingOptions& options,
                         const std::vector<PairCount>& pairs);

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_PAIRED_SCALING_H_
