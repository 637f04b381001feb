// The dataset-level files that make a data folder a valid BIDS raw dataset
// (the sessions themselves are written by the session engine, session.h):
//
//   DATA/dataset_description.json  Name, BIDSVersion, DatasetType "raw",
//                                  GeneratedBy (Relief, its version and each
//                                  distinct command line that wrote here)
//   DATA/participants.tsv          one row per sub-<label> folder
//   DATA/participants.json         its column dictionary
//   DATA/README.md                 a stub naming every protocol (task) used
//   DATA/.bidsignore               the session files BIDS does not define
//   DATA/.relief-dataset.lock      the lock below (hidden: BIDS ignores it)
//
// Files a person edited keep their edits: keys, columns, rows and lines
// Relief did not write are never removed or changed; Relief only adds what
// is missing (a key, a participant row, a value in place of "n/a", a
// protocol line, an ignore pattern). Every update happens under an
// exclusive lock (flock) on the lock file, reads the files afresh and
// replaces each one atomically, so two observers starting at once on one
// dataset lose no participant row; participants.tsv is reconciled with the
// sub-<label> folders on disk, so a row missing after a crash is restored by
// the next update.
#ifndef RELIEF_PROTOCOLS_DATASET_H_
#define RELIEF_PROTOCOLS_DATASET_H_

#include <string>
#include <vector>

#include "relief/base/status.h"
#include "relief/protocols/protocol.h"

namespace relief::protocols {

/// The BIDS version the dataset files follow.
inline constexpr const char* kBidsVersion = "1.10.0";

/// The lock file's name at the dataset root.
inline constexpr const char* kDatasetLockName = ".relief-dataset.lock";

/// The .bidsignore patterns for the files Relief writes beside the BIDS
/// ones: `*_session.json`, `*_trials.tsv`, `*_frames.tsv`.
const std::vector<std::string>& BidsIgnorePatterns();

/// The columns Relief fills in participants.tsv, in order:
/// participant_id, observer_type ("person" or "simulated"), observer_model.
const std::vector<std::string>& ParticipantColumns();

struct DatasetUpdate {
  /// The dataset root (the --data folder).
  std::string data_dir;
  /// Relief's version, for GeneratedBy.
  std::string software_version = "unknown";
  /// The command line that is writing, for GeneratedBy; "" when unknown
  /// (then GeneratedBy names the version only).
  std::string command_line;
  /// How long to wait for another process's update, in milliseconds (>= 0).
  int lock_wait_ms = 10000;
};

/// Read-only check of the dataset files that exist under `data_dir` (none
/// need to): each JSON file must be a JSON object (GeneratedBy, if present,
/// an array), participants.tsv a table with a `participant_id` column whose
/// rows all have the header's width. Returns kInvalidInput with a one-line
/// message naming the file (and line) otherwise, so that a command can
/// refuse before it writes anything.
Status CheckDatasetFiles(const std::string& data_dir);

/// Creates the dataset files that are missing under `update.data_dir` and
/// brings the others up to date for `protocol` (README protocol line) and
/// for every sub-<label> folder (participants.tsv; the observer type and
/// model come from the subject's earliest session JSON). Holds the dataset
/// lock while it reads and writes. Errors: kInvalidInput for malformed
/// files (as CheckDatasetFiles), kIoError for write failures and a lock
/// held longer than `lock_wait_ms`; on error the files are as they were or
/// partly updated, each file whole.
Status UpdateDataset(const Protocol& protocol, const DatasetUpdate& update);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_DATASET_H_
