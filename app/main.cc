// relief: one executable, one subcommand per job (SPEC §6).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <vector>

#include "app/version.h"
#include "command.h"

int main(int argc, char** argv) {
  CLI::App app{
      "Relief: stimuli, experiments and analysis for perceived surface "
      "roughness and 2.5D texture mapping (Pont, Sen & Hanrahan 2007)."};
  app.name("relief");
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(relief::app::kVersion));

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
    // One line, exit status 2 (SPEC §6).
    std::fprintf(stderr, "relief: %s (see relief --help)\n", e.what());
    return 2;
  }

  for (const relief::app::Command& command : commands) {
    if (!command.app->parsed()) continue;
    try {
      return command.run();
    } catch (const relief::app::UsageError& e) {
      std::fprintf(stderr, "relief %s: %s\n", command.app->get_name().c_str(),
                   e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "relief %s: internal error: %s\n",
                   command.app->get_name().c_str(), e.what());
      return 1;
    }
  }
  return 1;
}
