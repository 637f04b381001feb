// The statistics as relief computed them before the two-pass selection of
// stimuli/statistics.cc (a copy of every included value, a full std::sort,
// long double moments): the oracle that the selection is tested against
// bit for bit (tests/stimuli/statistics_test.cc) and timed against
// (bench/end_to_end_bench.cc). Header-only, for tests and benchmarks.
#ifndef RELIEF_TESTS_STIMULI_STATISTICS_REFERENCE_H_
#define RELIEF_TESTS_STIMULI_STATISTICS_REFERENCE_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "relief/stimuli/statistics.h"

namespace relief::testing {

template <typename T>
stimuli::ImageStatistics SortingStatistics(
    const std::vector<T>& values, const std::vector<uint8_t>& mask,
    const stimuli::StatisticsOptions& options) {
  stimuli::ImageStatistics st;
  st.black_level = options.black_level;
  std::vector<double> v;
  v.reserve(values.size());
  int64_t non_finite = 0;
  for (size_t i = 0; i < values.size(); ++i) {
    if (!mask.empty() && (i >= mask.size() || !mask[i])) continue;
    const double x = values[i];
    if (!std::isfinite(x)) {
      ++non_finite;
      continue;
    }
    v.push_back(x);
  }
  if (non_finite > 0) {
    st.notes.push_back(std::to_string(non_finite) +
                       " non-finite values were excluded");
  }
  st.pixels = int64_t(v.size());
  if (v.empty()) {
    st.notes.push_back("no object pixels: statistics undefined");
    return st;
  }
  const double n = double(v.size());
  int64_t black = 0;
  long double sum = 0;
  for (double x : v) {
    sum += x;
    black += x <= options.black_level;
    const long k = std::lround(255.0 * std::clamp(x, 0.0, 1.0));
    ++st.histogram[size_t(k)];
  }
  const double mean = double(sum / n);
  long double m2 = 0, m3 = 0, m4 = 0;
  for (double x : v) {
    const long double d = x - mean;
    m2 += d * d;
    m3 += d * d * d;
    m4 += d * d * d * d;
  }
  m2 /= n;
  m3 /= n;
  m4 /= n;
  st.mean = mean;
  st.sd = std::sqrt(double(m2));
  st.blackshot = double(black) / n;
  std::sort(v.begin(), v.end());
  st.p5 = stimuli::PercentileOfSorted(v, 5);
  st.p50 = stimuli::PercentileOfSorted(v, 50);
  st.p95 = stimuli::PercentileOfSorted(v, 95);
  if (*st.p50 > 0) {
    st.contrast = (*st.p95 - *st.p5) / (2.0 * *st.p50);
  } else {
    st.notes.push_back("contrast undefined: the median p50 is 0");
  }
  if (m2 > 0 && v.size() >= 4) {
    const double g1 = double(m3 / std::pow(m2, 1.5L));
    const double g2 = double(m4 / (m2 * m2)) - 3.0;
    st.skewness = g1;
    st.kurtosis = g2;
    const double G1 = g1 * std::sqrt(n * (n - 1)) / (n - 2);
    const double G2 = (n - 1) / ((n - 2) * (n - 3)) * ((n + 1) * g2 + 6.0);
    const double denom = G2 + 3.0 * (n - 1) * (n - 1) / ((n - 2) * (n - 3));
    if (denom > 0) st.bimodality = (G1 * G1 + 1.0) / denom;
  } else {
    st.notes.push_back(
        "skewness, kurtosis and bimodality undefined: zero variance or fewer "
        "than 4 pixels");
  }
  return st;
}

}  // namespace relief::testing

#endif  // RELIEF_TESTS_STIMULI_STATISTICS_REFERENCE_H_
