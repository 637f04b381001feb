// relief: one executable, one subcommand per job (docs/ARCHITECTURE.md).
//
// Exit status: 0 success, 2 bad input, 1 internal failure (write errors
// included), each failure with one line on stderr. Nothing thrown anywhere
// below leaves main(): every exception is caught here and mapped.
#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include "app/version.h"
#include "command.h"
#include "relief/base/text.h"
#include "util.h"

namespace {

// One line: whatever a library put in an exception's message.
void PrintError(const std::string& prefix, const std::string& what) {
  std::fprintf(stderr, "%s%s\n", prefix.c_str(),
               relief::EscapeOneLine(what).c_str());
}

// Standard output is checked like any file: a full disk or a closed pipe
// behind it is a write failure (exit status 1), not success.
int FinishOutput(int status) {
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    const int error = errno;
    std::fprintf(stderr, "relief: cannot write standard output: %s\n",
                 std::strerror(error));
    return status == 0 ? 1 : status;
  }
  return status;
}

int Main(int argc, char** argv) {
  relief::app::SetCommandLine(argc, argv);
  CLI::App app{
      "Relief: stimuli, experiments and analysis for perceived surface "
      "roughness and 2.5D texture mapping (Pont, Sen & Hanrahan 2007)."};
  app.name("relief");
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(relief::app::kVersion));
  app.footer(
      "Exit status: 0 success, 2 bad input (one line naming what is wrong), "
      "1 internal failure (write errors included).");

  std::vector<relief::app::Command> commands = {
      relief::app::AddRenderCommand(app),
      relief::app::AddStatsCommand(app),
      relief::app::AddAnalyseCommand(app),
      relief::app::AddProtocolCommand(app),
      relief::app::AddRunCommand(app),
      relief::app::AddDisplayTestCommand(app),
      relief::app::AddCheckTimingCommand(app),
      relief::app::AddSimulateCommand(app),
      relief::app::AddReferenceCommand(app),
      relief::app::AddCalibrateCommand(app),
      relief::app::AddFiguresCommand(app),
      relief::app::AddStimuliCommand(app),
      relief::app::AddViewCommand(app),
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, exit status 2 (docs/ARCHITECTURE.md "Errors and exit
    // statuses").
    PrintError("relief: ", std::string(e.what()) + " (see relief --help)");
    return 2;
  }

  for (const relief::app::Command& command : commands) {
    if (!command.app->parsed()) continue;
    const std::string prefix = "relief " + command.app->get_name() + ": ";
    try {
      return command.run();
    } catch (const relief::app::UsageError& e) {
      PrintError(prefix, e.what());
      return 2;
    } catch (const relief::app::StatusError& e) {
      PrintError(prefix, e.status().message());
      return e.status().ExitCode();
    } catch (const CLI::ParseError& e) {
      PrintError(prefix, e.what());
      return 2;
    } catch (const std::bad_alloc&) {
      PrintError(prefix, "internal error: out of memory");
      return 1;
    } catch (const std::exception& e) {
      PrintError(prefix, std::string("internal error: ") + e.what());
      return 1;
    } catch (...) {
      PrintError(prefix, "internal error: an unknown exception");
      return 1;
    }
  }
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  int status = 1;
  try {
    status = Main(argc, argv);
  } catch (const std::bad_alloc&) {
    PrintError("relief: ", "internal error: out of memory");
    return 1;
  } catch (const std::exception& e) {
    PrintError("relief: ", std::string("internal error: ") + e.what());
    return 1;
  } catch (...) {
    PrintError("relief: ", "internal error: an unknown exception");
    return 1;
  }
  return FinishOutput(status);
}
