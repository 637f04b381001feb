#include "relief/stimuli/calibration.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace relief::stimuli {

PlaneStatistics::PlaneStatistics(TexturePtr texture)
    : texture_(std::move(texture)) {
  std::vector<double> t = texture_->gray();
  std::sort(t.begin(), t.end());
  for (size_t i = 0; i < t.size();) {
    size_t j = i;
    while (j < t.size() && t[j] == t[i]) ++j;
    values_.push_back(t[i]);
    counts_.push_back(int64_t(j - i));
    i = j;
  }
}

PlanePoint PlaneStatistics::At(const ShadingParams& params,
                               double theta_deg) const {
  const double theta = theta_deg * M_PI / 180.0;
  // Shaded value and count of every group, sorted by shaded value.
  std::vector<std::pair<double, int64_t>> shaded(values_.size());
  for (size_t g = 0; g < values_.size(); ++g) {
    shaded[g] = {ShadeDirect(*texture_, params, values_[g], theta), counts_[g]};
  }
  std::sort(shaded.begin(), shaded.end());
  std::vector<int64_t> end(shaded.size());  // cumulative counts
  int64_t total = 0;
  for (size_t g = 0; g < shaded.size(); ++g) end[g] = total += shaded[g].second;
  // The idx-th order statistic of the expanded values.
  auto order = [&](int64_t idx) {
    const size_t g =
        size_t(std::upper_bound(end.begin(), end.end(), idx) - end.begin());
    return shaded[std::min(g, shaded.size() - 1)].first;
  };
  // PercentileOfSorted's formula on the expanded values.
  auto percentile = [&](double q) {
    const double h = double(total - 1) * q / 100.0;
    const int64_t lo = int64_t(std::floor(h));
    if (lo + 1 >= total) return order(total - 1);
    const double a = order(lo), b = order(lo + 1);
    return a + (h - double(lo)) * (b - a);
  };
  PlanePoint p;
  if (total == 0) return p;
  p.p5 = percentile(5);
  p.p50 = percentile(50);
  p.p95 = percentile(95);
  if (*p.p50 > 0) p.contrast = (*p.p95 - *p.p5) / (2.0 * *p.p50);
  return p;
}

}  // namespace relief::stimuli
