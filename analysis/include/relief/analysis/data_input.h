// The inputs of `relief analyse`: trial logs of `relief run` and `relief
// simulate` (SPEC §4), aggregated tables (x, n, k and condition columns) and
// paired-comparison tables (a, b, a_wins, b_wins), read into the counts the
// fits take.
//
// Tables are delimited text with one header row: tab-separated (the trial
// logs' format), or comma-separated when the header has commas and no tabs.
// Empty lines and lines starting with '#' are skipped; `n/a` marks a missing
// value. Bad input is reported as one line naming the file, the line and the
// column.
#ifndef RELIEF_ANALYSIS_DATA_INPUT_H_
#define RELIEF_ANALYSIS_DATA_INPUT_H_

#include <string>
#include <string_view>
#include <vector>

#include "relief/analysis/paired_scaling.h"
#include "relief/analysis/psychometric_fit.h"

namespace relief::analysis {

enum class InputKind {
  kAuto,        // decided from each file's header
  kTrialLog,    // trial log, one psychometric trial a row
  kAggregated,  // x, n, k [, theta_deg, other condition columns]
  kPaired,      // a, b, a_wins, b_wins, or a paired-comparison trial log
};

/// "auto", "trials", "aggregated", "paired".
std::string_view InputKindName(InputKind kind);
std::optional<InputKind> ParseInputKind(std::string_view name);

struct InputOptions {
  InputKind kind = InputKind::kAuto;
  /// Trial logs: the column giving the stimulus level x.
  std::string x_column = "s";
  /// Trial logs: extra condition columns (theta_deg is always one when
  /// present). Aggregated tables take every column other than x, n, k and
  /// the observer column as a condition.
  std::vector<std::string> by;
  bool IsValid(std::string* why) const;
};

/// Curves of one observer under one condition (the values of the condition
/// columns), one curve per angle, sorted by angle.
struct CurveGroup {
  std::string observer;
  std::vector<std::string> condition;  // one value per condition column
  std::vector<CurveData> curves;
};

struct InputData {
  InputKind kind = InputKind::kAuto;  // resolved: never kAuto
  /// Per file: its path and what it was read as, e.g. "trial log".
  std::vector<std::pair<std::string, std::string>> files;
  /// Psychometric inputs.
  std::vector<std::string> condition_columns;  // without theta_deg
  bool has_theta = false;
  std::vector<CurveGroup> groups;  // observers and conditions, input order
  std::vector<std::string> observers;
  /// Paired-comparison inputs (all observers pooled).
  std::vector<PairCount> pairs;
  std::vector<std::string> warnings;
};

/// Reads and merges `paths` (files, or folders searched recursively for
/// *_beh.tsv trial logs). All files must be of one kind. Returns false and
/// sets `error` to one line ("FILE:LINE: column 'k': ...") on bad input;
/// never throws for bad data.
bool ReadInputs(const InputOptions& options,
                const std::vector<std::string>& paths, InputData* out,
                std::string* error);

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_DATA_INPUT_H_
