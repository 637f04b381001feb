// relief view, relief run and relief display-test in a build without the GL and
// window parts (configured with -DRELIEF_WITH_GL=OFF): the subcommands exist,
// so that `relief --help` lists them, and say why they cannot run (exit status
// 2).
#include <CLI/CLI.hpp>

#include <string>

#include "command.h"

namespace relief::app {

namespace {

Command Unavailable(CLI::App& parent, const std::string& name,
                    const std::string& what) {
  CLI::App* app = parent.add_subcommand(
      name, what +
                " (not in this build: relief was built without OpenGL, "
                "RELIEF_WITH_GL=OFF)");
  app->allow_extras();
  return {app, [name, what]() -> int {
            throw UsageError(
                "this relief was built without OpenGL and windows "
                "(RELIEF_WITH_GL=OFF), so it has no relief " +
                name + " (" + what +
                "); rebuild with -DRELIEF_WITH_GL=ON (GLFW, OpenGL, "
                "libepoxy, Dear ImGui)");
          }};
}

}  // namespace

Command AddViewCommand(CLI::App& parent) {
  return Unavailable(parent, "view", "the interactive viewer");
}

Command AddRunCommand(CLI::App& parent) {
  return Unavailable(parent, "run", "the full-screen experiment");
}

Command AddDisplayTestCommand(CLI::App& parent) {
  return Unavailable(parent, "display-test",
                     "the display's sync test and check pattern");
}

}  // namespace relief::app
