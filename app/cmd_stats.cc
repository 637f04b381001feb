// relief stats (being written; see issue 2).
#include <CLI/CLI.hpp>

#include "app/command.h"

namespace relief::app {

Command AddStatsCommand(CLI::App& parent) {
  Command command;
  command.app = parent.add_subcommand("stats", "not yet available");
  command.run = []() -> int { throw UsageError("not yet available"); };
  return command;
}

}  // namespace relief::app
