// Image statistics (docs/STIMULI.md "Statistics"; Pont & Koenderink 2005), over
// the pixels of the object only.
#ifndef RELIEF_STIMULI_STATISTICS_H_
#define RELIEF_STIMULI_STATISTICS_H_

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace relief::stimuli {

struct StatisticsOptions {
  /// Pixels at or below this gray level count as blackshot (default 2/255).
  double black_level = 2.0 / 255.0;
  bool IsValid(std::string* why) const;
};

/// Statistics of a set of gray values in [0, 1]. Undefined values are
/// nullopt (and reported in `notes`), never NaN.
struct ImageStatistics {
  int64_t pixels = 0;
  std::optional<double> mean;
  std::optional<double> sd;   // population (ddof = 0)
  std::optional<double> p5;   // percentiles: linear interpolation between
  std::optional<double> p50;  // order statistics (numpy's default)
  std::optional<double> p95;
  /// (p95 - p5) / (2 p50); nullopt when p50 = 0.
  std::optional<double> contrast;
  /// Fraction of pixels <= black_level.
  std::optional<double> blackshot;
  /// Skewness g1 and excess kurtosis g2 (population moments), and Sarle's
  /// bimodality coefficient with the sample-size correction,
  ///   b = (G1^2 + 1) / (G2 + 3 (n - 1)^2 / ((n - 2)(n - 3))),
  /// G1, G2 the bias-corrected skewness and excess kurtosis; b > 5/9 (the
  /// value of a uniform distribution) suggests bimodality. nullopt for
  /// n < 4 or zero variance.
  std::optional<double> skewness;
  std::optional<double> kurtosis;
  std::optional<double> bimodality;
  double black_level = 2.0 / 255.0;
  /// 256 bins centred on the 8-bit levels: bin k counts values v with
  /// round(255 v) = k (values clamped to [0, 1]).
  std::array<int64_t, 256> histogram{};
  std::vector<std::string> notes;
};

/// Statistics of `values`; when `mask` is not empty only values whose mask
/// entry is non-zero count (values past the mask's end do not). Non-finite
/// values are excluded and noted. Two passes over the values, no copy of
/// them, parallel (oneTBB) over fixed chunks: the result does not depend on
/// the number of threads. The percentiles are exact order statistics (as a
/// full sort gives them); mean and moments use compensated sums (within
/// about 2 ulps of the exact value). See docs/PERFORMANCE.md, "Statistics".
ImageStatistics ComputeStatistics(std::span<const double> values,
                                  std::span<const uint8_t> mask,
                                  const StatisticsOptions& options);
ImageStatistics ComputeStatistics(std::span<const float> values,
                                  std::span<const uint8_t> mask,
                                  const StatisticsOptions& options);
ImageStatistics ComputeStatistics(const std::vector<double>& values,
                                  const std::vector<uint8_t>& mask,
                                  const StatisticsOptions& options);
ImageStatistics ComputeStatistics(const std::vector<float>& values,
                                  const std::vector<uint8_t>& mask,
                                  const StatisticsOptions& options);

/// The q-th percentile (q in [0, 100]) of `sorted` (ascending, not empty),
/// linear interpolation between order statistics.
double PercentileOfSorted(const std::vector<double>& sorted, double q);

/// `value` as %.17g, or "n/a" when it is nullopt (TSV convention).
std::string FormatStatistic(const std::optional<double>& value);

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_STATISTICS_H_
