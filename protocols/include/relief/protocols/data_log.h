// The data files of a session (protocols/README.md "Data files"):
// BIDS-style names, the trial log
// (`_beh.tsv`) and its column dictionary (`_beh.json`).
//
//   DATA/sub-<observer>/ses-<n>/beh/sub-<observer>_ses-<n>_task-<task>_beh.tsv
//                                  ..._beh.json      column descriptions
//                                  ..._session.json  provenance and status
//                                  ..._trials.tsv    the planned trial list
//                                  ..._frames.tsv    relief run's per-frame
//                                                    record (frame_record.h)
//
// The log is tab-separated with a header row; missing values are "n/a".
// protocols/README.md and the sidecar describe every column.
#ifndef RELIEF_PROTOCOLS_DATA_LOG_H_
#define RELIEF_PROTOCOLS_DATA_LOG_H_

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relief/protocols/protocol.h"
#include "relief/protocols/trial.h"

namespace relief::protocols {

/// The files of one session.
struct SessionPaths {
  std::string subject_dir;  // DATA/sub-<observer>
  std::string session_dir;  // DATA/sub-<observer>/ses-<n>
  std::string beh_dir;      // .../beh
  std::string log_tsv;
  std::string sidecar_json;
  std::string session_json;
  std::string trial_list_tsv;
  std::string frames_tsv;  // written by relief run only
};

/// The paths of session `session` (>= 1) of `observer` for `task`, under
/// `data_dir`.
SessionPaths MakeSessionPaths(const std::string& data_dir,
                              const std::string& observer, int session,
                              const std::string& task);

/// The log's columns, in order.
const std::vector<std::string>& LogColumns();

/// The columns that hold timing measurements (`response_time`, `onset`,
/// `dropped_frames`, `timing`) or that count runs (`run`): the ones a
/// resumed session may differ from an uninterrupted one in.
const std::vector<std::string>& TimingColumns();

/// The header line, with its newline.
std::string LogHeader();

/// What happened on a trial, as the runner measured it.
struct TrialOutcome {
  std::optional<std::string> key;  // the response key; nullopt: none came
  std::optional<bool> chose_test;  // derived from key and placement
  std::optional<double> response_time_s;  // from the last interval's onset
  double onset_s = 0;      // from the run's start to the first interval
  int run = 1;             // 1, +1 per resume
  int dropped_frames = 0;  // frames missed while the trial was shown
  /// The run's timing: synchronized, approximate, unchecked (relief run)
  /// or nominal (relief simulate).
  std::string timing = "nominal";
  std::optional<double> test_contrast;
  std::optional<double> reference_contrast;
};

/// One log line (with its newline) for `trial` and `outcome`.
std::string FormatLogRow(const Trial& trial, const TrialOutcome& outcome);

/// The `_beh.json` sidecar: the BIDS task metadata `TaskName` (the task
/// label), `TaskDescription` (experiment.description, when given) and
/// `Instructions` (the instructions screen's text), then LongName,
/// Description, Levels and Units of every column, with the protocol's own
/// levels where it has them.
std::string SidecarJson(const Protocol& protocol);

/// A log read back.
struct LogTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  /// Index of a column in `header`, or -1.
  int Column(std::string_view name) const;
  /// rows[row][Column(name)]; "" when the column is missing.
  const std::string& Get(size_t row, std::string_view name) const;
};

struct LogRead {
  std::optional<LogTable> table;
  std::string error;
};

/// Parses TSV text whose every line ends in '\n' (a last line without one
/// is rejected: repair it first). Every row must have the header's width.
LogRead ParseLog(std::string_view text);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_DATA_LOG_H_
