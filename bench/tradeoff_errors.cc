// The error measures of the run-time-against-error study
// (docs/PERFORMANCE.md "What the errors mean").
#include <algorithm>
#include <cmath>

#include "bench/tradeoff.h"

namespace relief::bench {

std::optional<double> ContrastError(
    const std::vector<stimuli::ImageStatistics>& method,
    const std::vector<stimuli::ImageStatistics>& reference) {
  double sum = 0;
  for (size_t i = 0; i < method.size(); ++i) {
    if (!method[i].contrast || !reference[i].contrast) return std::nullopt;
    const double c = *method[i].contrast, r = *reference[i].contrast;
    if (!(c > 0 && r > 0)) return std::nullopt;  // ln undefined
    const double d = std::log(c / r);
    sum += d * d;
  }
  return method.empty() ? 0.0 : std::sqrt(sum / method.size());
}

double PercentileError(const std::vector<stimuli::ImageStatistics>& method,
                       const std::vector<stimuli::ImageStatistics>& reference) {
  double sum = 0;
  int count = 0;
  for (size_t i = 0; i < method.size(); ++i) {
    const std::optional<double> stimuli::ImageStatistics::*q[3] = {
        &stimuli::ImageStatistics::p5, &stimuli::ImageStatistics::p50,
        &stimuli::ImageStatistics::p95};
    for (auto p : q) {
      const double d =
          255.0 * ((method[i].*p).value_or(0) - (reference[i].*p).value_or(0));
      sum += d * d;
      ++count;
    }
  }
  return count ? std::sqrt(sum / count) : 0.0;
}

double HistogramDistance(const std::array<int64_t, 256>& a,
                         const std::array<int64_t, 256>& b) {
  double na = 0, nb = 0;
  for (int k = 0; k < 256; ++k) {
    na += double(a[k]);
    nb += double(b[k]);
  }
  if (!(na > 0 && nb > 0)) return 0.0;
  double fa = 0, fb = 0, distance = 0;
  for (int k = 0; k < 255; ++k) {
    fa += double(a[k]) / na;
    fb += double(b[k]) / nb;
    distance += std::abs(fa - fb);
  }
  return distance;
}

}  // namespace relief::bench
