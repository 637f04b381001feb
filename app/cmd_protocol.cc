// relief protocol check FILE: validates a protocol (protocols/README.md
// "Checking a protocol").
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <string>

#include "command.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/trial_list.h"
#include "relief/stimuli/texture.h"
#include "util.h"

namespace relief::app {
namespace {

// Prints every problem as FILE:LINE: key: what is wrong; exit status 2.
// Checks what a run will need, not only the schema: every texture file
// decodes, every mesh (and the material files it names) loads within its
// limits, every stimulus can be rendered, and the stimuli fit the display
// when the protocol gives its size (the loader's own checks).
int Check(const std::string& file) {
  protocols::LoadOptions options;
  options.check_asset = [](const std::string& path,
                           bool is_mesh) -> std::string {
    if (is_mesh) return "";  // the loader has read it
    std::string why;
    if (!stimuli::LoadTexture(path, {}, &why)) return why;
    return "";
  };
  const protocols::LoadResult result = protocols::LoadProtocol(file, options);
  if (!result.ok()) {
    for (const protocols::Diagnostic& d : result.diagnostics) {
      std::fprintf(stderr, "%s\n", d.ToString().c_str());
    }
    return 2;
  }
  const protocols::Protocol& p = *result.protocol;
  // Built-in textures and the stimuli themselves (throws UsageError).
  RequireRenderable(p, file + ": ");
  const size_t conditions = protocols::Conditions(p).size();
  const size_t planned =
      protocols::GenerateTrialList(p, p.experiment.seed).trials.size();
  const size_t practice = static_cast<size_t>(p.practice.trials);
  std::string design(protocols::DesignName(p.design));
  if (p.design == protocols::DesignType::kStaircase) {
    design +=
        " (" + std::string(protocols::StaircaseMethodName(p.staircase.method)) +
        ", " + std::to_string(protocols::Tracks(p).size()) + " staircases)";
  }
  std::printf(
      "%s: ok: task %s, %s design, %zu conditions, %s%zu trials + %zu "
      "practice in %d block%s\n",
      file.c_str(), p.experiment.task.c_str(), design.c_str(), conditions,
      p.design == protocols::DesignType::kStaircase ? "at most " : "",
      planned - practice, practice, p.blocks, p.blocks == 1 ? "" : "s");
  return 0;
}

}  // namespace

Command AddProtocolCommand(CLI::App& parent) {
  Command command;
  command.app = parent.add_subcommand("protocol", "Work with protocol files");
  command.app->require_subcommand(1);
  CLI::App* check = command.app->add_subcommand(
      "check",
      "Validate a protocol: every problem is printed as FILE:LINE: key: what "
      "is wrong (exit status 2)");
  auto file = std::make_shared<std::string>();
  check->add_option("FILE", *file, "Protocol TOML file")->required();
  command.run = [check, file]() -> int {
    if (check->parsed()) return Check(*file);
    throw UsageError("expected a subcommand: check");
  };
  return command;
}

}  // namespace relief::app
