// relief simulate PROTOCOL --model SPEC --observers N --data DIR: simulated
// observers, headless (protocols/README.md "Simulated observers").
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/version.h"
#include "command.h"
#include "relief/protocols/observers.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/session.h"
#include "relief/protocols/simulate.h"
#include "relief/protocols/stimulus_render.h"
#include "relief/protocols/stimulus_set.h"
#include "relief/stimuli/renderer.h"
#include "relief/stimuli/texture.h"
#include "util.h"

namespace relief::app {
namespace {

struct SimulateFlags {
  std::string protocol;
  std::string model;
  int observers = 1;
  std::string data = "data";
  int session = 0;  // 0: default
  bool resume = false;
  bool quiet = false;
};

std::string RendererDescription() {
  return "relief::stimuli cpu renderer, version " +
         std::to_string(stimuli::kRendererVersion) + ", mapping version " +
         std::to_string(protocols::kStimulusMappingVersion);
}

std::string ObserverLabel(int index) {
  char label[32];
  std::snprintf(label, sizeof(label), "sim%02d", index);
  return label;
}

int Run(const SimulateFlags& flags) {
  const protocols::ModelParse model =
      protocols::ParseObserverModel(flags.model);
  if (!model.model) throw UsageError("--model: " + model.error);
  const protocols::LoadResult loaded = protocols::LoadProtocol(flags.protocol);
  if (!loaded.ok()) {
    for (const protocols::Diagnostic& d : loaded.diagnostics) {
      std::fprintf(stderr, "%s\n", d.ToString().c_str());
    }
    return 2;
  }
  const protocols::Protocol& protocol = *loaded.protocol;
  // The image-computable observer looks at rendered stimuli: the renderer
  // measures each distinct one once, shared by every observer. A
  // psychometric observer renders nothing.
  std::unique_ptr<protocols::StimulusRenderer> renderer;
  std::unique_ptr<protocols::RenderedContrast> measure;
  if (model.model->kind == protocols::ObserverModel::Kind::kContrast) {
    RequireRenderable(protocol, "--model contrast: " + flags.protocol + ": ");
    renderer = std::make_unique<protocols::StimulusRenderer>();
    measure = std::make_unique<protocols::RenderedContrast>(renderer.get());
  }
  for (int i = 1; i <= flags.observers; ++i) {
    protocols::SimulateOptions options;
    options.measure = measure.get();
    if (measure) options.session.renderer = RendererDescription();
    options.observer_index = i;
    options.session.observer = ObserverLabel(i);
    options.session.data_dir = flags.data;
    options.session.software_version = kVersion;
    options.session.command_line = CommandLine();
    if (flags.session > 0) options.session.session = flags.session;
    if (flags.resume) {
      // Continue the batch: resume each observer's unfinished session (the
      // latest, or --session), skip finished ones, begin the observers that
      // have none. Decided under the session's lock, so a second process on
      // the same batch waits or is refused and never runs a session twice.
      options.session.resume = true;
      options.session.create_if_missing = true;
    }
    const protocols::SimulateSummary summary =
        protocols::SimulateSession(protocol, *model.model, options);
    if (measure && !measure->first_error().empty()) {
      // Every stimulus was checked before the run; a render that fails now
      // is a fault of ours.
      std::fprintf(stderr, "relief simulate: cannot render a stimulus: %s\n",
                   measure->first_error().c_str());
      return 1;
    }
    if (summary.already_complete) {
      if (!flags.quiet) {
        std::printf("%s ses-%d: already complete\n",
                    options.session.observer.c_str(), summary.session);
      }
      continue;
    }
    if (!summary.error.empty()) {
      if (summary.input_error) throw UsageError(summary.error);
      std::fprintf(stderr, "relief simulate: %s\n", summary.error.c_str());
      return 1;
    }
    if (!flags.quiet) {
      std::printf("%s ses-%d run %d: %d trials (%d this run), %s -> %s\n",
                  options.session.observer.c_str(), summary.session,
                  summary.run, summary.trials_total, summary.trials_this_run,
                  summary.completed ? "completed" : "stopped",
                  summary.paths.log_tsv.c_str());
    }
  }
  return 0;
}

}  // namespace

Command AddSimulateCommand(CLI::App& parent) {
  Command command;
  command.app = parent.add_subcommand(
      "simulate",
      "Run a protocol with simulated observers sim01..simN, headless, "
      "writing the same files as relief run");
  auto flags = std::make_shared<SimulateFlags>();
  CLI::App* app = command.app;
  app->add_option("PROTOCOL", flags->protocol, "Protocol TOML file")
      ->required();
  app->add_option("--model", flags->model,
                  "Observer model MODEL:key=value,..., e.g. "
                  "psychometric:family=weibull,kappa=0.05,k=1,beta=3,"
                  "lapse=0.02,seed=7 (see protocols/README.md)")
      ->required();
  app->add_option("--observers", flags->observers,
                  "Number of simulated observers (sim01..simN)")
      ->check(CLI::Range(1, 999))
      ->capture_default_str();
  app->add_option("--data", flags->data,
                  "Data folder, kept a BIDS dataset (dataset_description.json, "
                  "participants.tsv, README.md, .bidsignore at its root)")
      ->capture_default_str();
  app->add_option("--session", flags->session,
                  "Session number (default: the next free one; with "
                  "--resume, the latest)")
      ->check(CLI::Range(1, 1000000));
  app->add_flag("--resume", flags->resume,
                "Continue each observer's unfinished session where it "
                "stopped (refused if the protocol changed)");
  app->add_flag("--quiet", flags->quiet, "Print nothing on success");
  command.run = [flags]() -> int { return Run(*flags); };
  return command;
}

}  // namespace relief::app
