// The fields of ImageStatistics by name, for the reports that give all of
// them (`relief stats --json`, `relief render --stats`, the Python module's
// statistics()): one list, so that every report names the same fields in
// the same order.
#ifndef RELIEF_STIMULI_STATISTICS_FIELDS_H_
#define RELIEF_STIMULI_STATISTICS_FIELDS_H_

#include "relief/stimuli/statistics.h"

namespace relief::stimuli {

/// Calls `visit(name, value)` for every field of `s`, in this order, with
/// the value's type: "pixels" (int64_t); "mean", "sd", "p5", "p50", "p95",
/// "contrast", "blackshot" (std::optional<double>); "black_level" (double);
/// "skewness", "kurtosis", "bimodality" (std::optional<double>);
/// "histogram" (std::array<int64_t, 256>); "notes"
/// (std::vector<std::string>). `name` is a const char*; `visit` is usually
/// a generic lambda that tells the types apart with `if constexpr`.
template <typename Visit>
void VisitStatisticsFields(const ImageStatistics& s, Visit&& visit) {
  visit("pixels", s.pixels);
  visit("mean", s.mean);
  visit("sd", s.sd);
  visit("p5", s.p5);
  visit("p50", s.p50);
  visit("p95", s.p95);
  visit("contrast", s.contrast);
  visit("blackshot", s.blackshot);
  visit("black_level", s.black_level);
  visit("skewness", s.skewness);
  visit("kurtosis", s.kurtosis);
  visit("bimodality", s.bimodality);
  visit("histogram", s.histogram);
  visit("notes", s.notes);
}

}  // namespace relief::stimuli

#endif  // RELIEF_STIMULI_STATISTICS_FIELDS_H_
