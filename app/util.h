// Helpers shared by the subcommands: flag parsing and safe file writing.
#ifndef RELIEF_APP_UTIL_H_
#define RELIEF_APP_UTIL_H_

#include <nlohmann/json.hpp>

#include <optional>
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

/// Writes `content` to `path` through a temporary file in the same folder
/// and a rename, so that no partial file is ever left. Throws UsageError
/// when the folder does not exist, StatusError (kIoError, exit status 1)
/// naming the path when writing fails.
void WriteFileAtomic(const std::string& path, const std::string& content);

/// The statistics as JSON: numbers, `null` (with a note) where undefined.
nlohmann::json StatisticsJson(const stimuli::ImageStatistics& stats);

/// Refuses (UsageError: `context` + why) a protocol whose stimuli cannot be
/// rendered, before any window opens or session is written: every stimulus
/// of its conditions (and practice levels) and every texture they use (a
/// file is read; a built-in texture's name is checked).
void RequireRenderable(const protocols::Protocol& protocol,
                       const std::string& context);

/// Prints a warning once per process (`relief: warning: ...` on stderr).
void WarnOnce(const std::string& message);

/// Records the process's arguments (main() calls it once) for provenance.
void SetCommandLine(int argc, const char* const* argv);

/// The command line as a shell would take it back: "relief" and the
/// arguments after the program name, each quoted where it needs to be
/// ('...'); "" before SetCommandLine.
const std::string& CommandLine();

}  // namespace relief::app

#endif  // RELIEF_APP_UTIL_H_
