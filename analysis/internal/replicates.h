// Seeding, parallel loops and percentiles shared by the bootstraps.
#ifndef RELIEF_ANALYSIS_INTERNAL_REPLICATES_H_
#define RELIEF_ANALYSIS_INTERNAL_REPLICATES_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace relief::analysis::internal {

/// SplitMix64 finaliser: a well-mixed 64-bit hash of x.
std::uint64_t Mix64(std::uint64_t x);

/// The seed of replicate `index` of stream `stream` under user seed `seed`:
/// a pure function of the three, so replicates do not depend on threads.
std::uint64_t ReplicateSeed(std::uint64_t seed, std::uint64_t stream,
                            std::uint64_t index);

/// Calls fn(i) for every i in [0, n), in any order, on `threads` worker
/// threads (0: all cores). fn must be safe to call concurrently for
/// different i.
void ParallelFor(int n, int threads, const std::function<void(int)>& fn);

/// The q-quantile (q in [0, 1]) of the values with linear interpolation
/// between order statistics (numpy's default); nullopt when empty.
std::optional<double> Quantile(std::vector<double> values, double q);

/// Phi^-1(p) for p in (0, 1).
double NormalQuantile(double p);

/// Phi(z).
double NormalCdf(double z);

/// The chi^2_df quantile of p in (0, 1).
double ChiSquaredQuantile(double p, int df);

/// P(chi^2_df > x), df >= 1, x >= 0.
double ChiSquaredSurvival(double x, int df);

}  // namespace relief::analysis::internal

#endif  // RELIEF_ANALYSIS_INTERNAL_REPLICATES_H_
