// The subcommand boundary of the `relief` executable.
//
// Each subcommand lives in its own app/cmd_*.cc and offers one Add*Command
// function that declares its flags on the parent CLI11 app and returns the
// function main() calls when that subcommand was chosen. Errors the user can
// fix (bad flags, unreadable or invalid files, values out of range) are
// thrown as UsageError and become exit status 2 with a one-line message; a
// relief::Status is thrown as StatusError and exits with Status::ExitCode()
// (write failures are kIoError: exit status 1); anything else, whatever was
// thrown, becomes exit status 1 with one line. No exception leaves main().
#ifndef RELIEF_APP_COMMAND_H_
#define RELIEF_APP_COMMAND_H_

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "relief/base/status.h"

namespace CLI {
class App;
}

namespace relief::app {

/// A user or data error: exit status 2, message printed as `relief: <what>`.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A failure carried as a relief::Status: main() prints its message and
/// exits with status.ExitCode().
class StatusError : public std::runtime_error {
 public:
  explicit StatusError(Status status)
      : std::runtime_error(status.message()), status_(std::move(status)) {}
  const Status& status() const { return status_; }

 private:
  Status status_;
};

/// Throws StatusError unless `status` is ok.
inline void ThrowIfError(const Status& status) {
  if (!status.ok()) throw StatusError(status);
}

/// A registered subcommand: its CLI11 node and the function that runs it
/// (returns the exit status).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

// One per subcommand file.
Command AddRenderCommand(CLI::App& parent);
Command AddStatsCommand(CLI::App& parent);
Command AddAnalyseCommand(CLI::App& parent);
Command AddProtocolCommand(CLI::App& parent);
Command AddSimulateCommand(CLI::App& parent);
Command AddReferenceCommand(CLI::App& parent);
Command AddCalibrateCommand(CLI::App& parent);
Command AddFiguresCommand(CLI::App& parent);
Command AddStimuliCommand(CLI::App& parent);
Command AddViewCommand(CLI::App& parent);
Command AddRunCommand(CLI::App& parent);
Command AddDisplayTestCommand(CLI::App& parent);
Command AddCheckTimingCommand(CLI::App& parent);

}  // namespace relief::app

#endif  // RELIEF_APP_COMMAND_H_
