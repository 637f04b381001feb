// The inputs of `relief analyse`, read into the counts the fits take:
//
//   trial logs      one trial a row: relief's own (`relief run`, `relief
//                   simulate`), and the long-format files of other tools
//                   (PsychoPy's CSV, jsPsych's CSV and JSON) through the
//                   column mapping below;
//   aggregated      x, n, k (trials and "yes" counts) and condition columns;
//   paired          a, b, a_wins, b_wins, or a paired-comparison trial log.
//
// Formats. Delimited text with one header row: tab-separated, else
// comma-separated, else semicolon-separated (decided from the header
// line), else separated by runs of spaces. Fields may be quoted ("..."
// with "" for a quote; quoted fields may hold delimiters and line breaks);
// LF, CRLF and CR line ends; a UTF-8 byte-order mark is skipped; empty
// trailing header cells (PsychoPy ends every line with a comma) are
// dropped; empty lines, lines of empty fields and lines starting with '#'
// are skipped. A file whose first character is '[' is JSON: an array of
// flat objects, one trial each (jsPsych's `jsPsych.data.get().json()`),
// whose keys are the columns. `n/a`, `NA`, `NaN`, `None`, `null` and the
// empty cell mark a missing value.
//
// Every refusal is one line naming the file, the line (the first line of a
// record; for JSON the line of its '{') and the column:
// "FILE:LINE: column 'k': ...". Limits (InputLimits) are checked as the
// file is read, before the work they bound.
#ifndef RELIEF_ANALYSIS_DATA_INPUT_H_
#define RELIEF_ANALYSIS_DATA_INPUT_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "relief/analysis/paired_scaling.h"
#include "relief/analysis/psychometric_fit.h"
#include "relief/base/file.h"
#include "relief/base/status.h"

namespace relief::analysis {

enum class InputKind {
  kAuto,        // decided from each file's header
  kTrialLog,    // trial log, one psychometric trial a row
  kAggregated,  // x, n, k [, theta_deg, --by condition columns]
  kPaired,      // a, b, a_wins, b_wins, or a paired-comparison trial log
};

/// "auto", "trials", "aggregated", "paired".
std::string_view InputKindName(InputKind kind);
std::optional<InputKind> ParseInputKind(std::string_view name);

/// The most trials one curve (or one pair of a paired comparison) may hold:
/// the fits count trials in 32 bits. The reader counts in 64 bits and
/// refuses, naming the line, a table whose counts add up to more.
inline constexpr int64_t kMaxTrialsPerCurve = 2147483647;
/// Stimulus levels x must lie in [-kMaxAbsLevel, kMaxAbsLevel].
inline constexpr double kMaxAbsLevel = 1e12;
/// Illumination angles (theta) must lie in [0, kMaxThetaDeg] degrees, the
/// range `relief render` takes.
inline constexpr double kMaxThetaDeg = 180.0;

/// Documented limits of one analysis (docs/ANALYSIS.md, "Inputs").
struct InputLimits {
  /// Bytes of one input file; `relief analyse --max-input-mib` raises it.
  int64_t max_file_bytes = kMaxTextFileBytes;
  /// Data rows (records) of one input file.
  int64_t max_rows = 1000000;
  /// Columns of one file (JSON: distinct keys).
  int max_columns = 10000;
  /// Curve groups (observer x condition) over all inputs; each is fitted
  /// and plotted on its own.
  int max_groups = 1000;
  /// Illumination angles of one observer and condition, each a curve fitted
  /// on its own (the models across angle take at most kMaxAnglesAcross of
  /// them; above, only the independent model is fitted).
  int max_angles = 5000;
  bool IsValid(std::string* why) const;
};

struct InputOptions {
  InputKind kind = InputKind::kAuto;
  /// Trial logs: the column giving the stimulus level x. Aggregated
  /// tables: their level column is `x`, or this column when the table has
  /// it and either it is not the default or the table has no `x`.
  std::string x_column = "s";
  /// The illumination-angle column (degrees, [0, 180]); optional in a file
  /// unless changed from the default.
  std::string theta_column = "theta_deg";
  /// Trial logs: the column that says the observer chose the test ("yes").
  /// Empty: `chose_test`. Its values are 1/0, true/false (any case, as
  /// jsPsych and Python write them), unless `response_value` is set.
  std::string response_column;
  /// With response_column: the value that means "yes"; every other
  /// (non-missing) value means "no". The column must take at most two
  /// values in each file, and this one must occur in some file (a file
  /// without it gets a warning).
  std::optional<std::string> response_value;
  /// Accuracy-coded two-alternative data: the column that says the answer
  /// was correct (1/0, true/false); yes = correct. Excludes
  /// response_column.
  std::string correct_column;
  /// The observer column. Empty: the first of participant_id, observer,
  /// participant (PsychoPy), subject that a file has; without one, a trial
  /// log's observer is the sub-<id> of its file name (else its stem) and an
  /// aggregated table's is "all".
  std::string observer_column;
  /// Condition columns: curves are fitted apart for each combination of
  /// their values. theta is always one when present. In aggregated and
  /// paired tables every column that is not x, n, k, theta, the observer
  /// or named here is refused (it would otherwise be silently pooled or
  /// silently split).
  std::vector<std::string> by;
  InputLimits limits;
  bool IsValid(std::string* why) const;
};

/// Parses the argument of `--response COL[=VALUE]` into
/// `response_column` and `response_value` (the text after the first '=').
Status ParseResponseMapping(std::string_view text, InputOptions* options);

/// Curves of one observer under one condition (the values of the condition
/// columns), one curve per angle, sorted by angle.
struct CurveGroup {
  std::string observer;
  std::vector<std::string> condition;  // one value per condition column
  std::vector<CurveData> curves;
};

struct InputData {
  InputKind kind = InputKind::kAuto;  // resolved: never kAuto
  /// Per file: its path and what it was read as, e.g. "trial log (CSV from
  /// PsychoPy); yes = key_resp.corr is 1 or true (the answer was correct:
  /// accuracy-coded two-alternative data)".
  std::vector<std::pair<std::string, std::string>> files;
  /// Psychometric inputs.
  std::vector<std::string> condition_columns;  // without theta
  bool has_theta = false;
  /// The column that gave x, and what counted as "yes" ("chose_test is 1
  /// or true", "key_resp.keys is 'j'", "key_resp.corr is 1 or true (the
  /// answer was correct: ...)"); yes_rule is empty for tables of counts.
  std::string x_column;
  std::string yes_rule;
  std::vector<CurveGroup> groups;  // observers and conditions, input order
  std::vector<std::string> observers;
  /// Paired-comparison inputs (all observers pooled).
  std::vector<PairCount> pairs;
  /// Data rows read and trials counted (skipped rows are in the warnings).
  int64_t rows = 0;
  int64_t trials = 0;
  std::vector<std::string> warnings;
};

/// Reads and merges `paths` (files, or folders searched recursively for
/// *_beh.tsv trial logs). Only regular files are read (a FIFO or a device
/// is refused before anything blocks), each up to limits.max_file_bytes.
/// All files must be of one kind. Bad input comes back as kInvalidInput
/// with one line ("FILE:LINE: column 'k': ..."); never throws for bad data.
Result<InputData> ReadInputs(const InputOptions& options,
                             const std::vector<std::string>& paths);

/// The same, with the error as text: returns false and sets `error`.
bool ReadInputs(const InputOptions& options,
                const std::vector<std::string>& paths, InputData* out,
                std::string* error);

}  // namespace relief::analysis

#endif  // RELIEF_ANALYSIS_DATA_INPUT_H_
