// Helpers shared by the subcommands: flag parsing and safe file writing.
#ifndef RELIEF_APP_UTIL_H_
#define RELIEF_APP_UTIL_H_

#include <nlohmann/json.hpp>

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "relief/protocols/protocol.h"
#include "relief/stimuli/statistics.h"

namespace relief::app {

/// Parses "WxH" (positive integers); throws UsageError naming `flag`.
void ParseSize(const std::string& text, const std::string& flag, int* width,
               int* height);

/// Parses "X,Y" (finite numbers); throws UsageError naming `flag`.
void ParsePair(const std::string& text, const std::string& flag, double* x,
               double* y);

/// Parses a comma-separated list of finite numbers, each `lo:hi:step` range
/// expanded (inclusive); throws UsageError naming `flag`.
std::vector<double> ParseNumberList(const std::string& text,
                                    const std::string& flag);

/// A failed write (a full disk, a read-only folder): exit status 1, one line
/// naming the file (main reports it as an internal failure).
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes `content` to `path` through a temporary file in the same folder,
/// every write checked, fsynced, and renamed, so that no partial file is
/// ever left (relief::WriteFileAtomic). Throws UsageError when the folder
/// does not exist, WriteError naming the path when the write fails.
void WriteFileAtomic(const std::string& path, const std::string& content);

/// The statistics as JSON: numbers, `null` (with a note) where undefined.
nlohmann::json StatisticsJson(const stimuli::ImageStatistics& stats);

/// Refuses (UsageError: `context` + why) a protocol whose stimuli cannot be
/// rendered, before any window opens or session is written: every stimulus
/// of its conditions (and practice levels) and every texture they use.
void RequireRenderable(const protocols::Protocol& protocol,
                       const std::string& context);

/// Prints a warning once per process (`relief: warning: ...` on stderr).
void WarnOnce(const std::string& message);

}  // namespace relief::app

#endif  // RELIEF_APP_UTIL_H_
