// The run-time-against-error study (docs/PERFORMANCE.md "Run time
// against error"): the error measures and the Pareto plot of
// relief_tradeoff.
#ifndef RELIEF_BENCH_TRADEOFF_H_
#define RELIEF_BENCH_TRADEOFF_H_

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "relief/stimuli/statistics.h"

namespace relief::bench {

/// RMS over the angles of ln(c / c_ref); nullopt when a contrast of either
/// curve is undefined (p50 = 0) at some angle.
std::optional<double> ContrastError(
    const std::vector<stimuli::ImageStatistics>& method,
    const std::vector<stimuli::ImageStatistics>& reference);

/// RMS over the angles and over p5, p50, p95 of the difference from the
/// reference, in 8-bit levels (255 times the gray value).
double PercentileError(const std::vector<stimuli::ImageStatistics>& method,
                       const std::vector<stimuli::ImageStatistics>& reference);

/// The earth mover's (Wasserstein-1) distance between two 256-bin
/// histograms of the image statistics (docs/STIMULI.md "Statistics"), each
/// normalised to unit mass, in 8-bit levels: sum over k < 255 of |F(k) -
/// F_ref(k)|, F the cumulative fractions.
double HistogramDistance(const std::array<int64_t, 256>& a,
                         const std::array<int64_t, 256>& b);

/// One method on one surface, as tradeoff.tsv has it.
struct TradeoffRow {
  std::string method;
  std::string surface;
  double ns_per_pixel = 0;
  std::optional<double> contrast_error;
  double percentile_error = 0;
  double histogram_distance = 0;
  double setup_ms = 0;
};

/// Writes stem.png and stem.svg: one panel per error measure, each error
/// against ns per pixel on log axes, one colour per method, one marker per
/// surface, each surface's Pareto front as a line. Errors of exactly 0 are
/// drawn on the panel's floor, marked "0". False and `error` if PLplot
/// cannot.
bool WriteParetoPlot(const std::vector<TradeoffRow>& rows,
                     const std::vector<std::string>& methods,
                     const std::string& title, const std::string& stem,
                     std::string* error);

}  // namespace relief::bench

#endif  // RELIEF_BENCH_TRADEOFF_H_
