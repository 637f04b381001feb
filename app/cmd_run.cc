// relief run PROTOCOL --observer ID: the full-screen experiment
// (protocols/README.md, "Running an experiment").
#include <CLI/CLI.hpp>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "app/version.h"
#include "command.h"
#include "presentation.h"
#include "relief/protocols/observers.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/session.h"
#include "relief/protocols/stimulus_render.h"
#include "relief/protocols/stimulus_set.h"
#include "relief/stimuli/texture.h"
#include "runner.h"
#include "util.h"

namespace relief::app {
namespace {

struct RunFlags {
  std::string protocol;
  std::string observer;
  std::string data = "data";
  int session = 0;  // 0: default
  bool resume = false;
  bool windowed = false;
  int monitor = -1;  // -1: the protocol's display.screen
  std::string simulate;
  bool allow_unsynced = false;
  bool assume_refresh = false;
  bool marker = false;
  std::string photodiode;
};

int Run(const RunFlags& flags) {
  RunnerOptions options;
  if (!flags.simulate.empty()) {
    const protocols::ModelParse model =
        protocols::ParseObserverModel(flags.simulate);
    if (!model.model) throw UsageError("--simulate: " + model.error);
    options.model = *model.model;
    options.observer_index = SimulatedObserverIndex(flags.observer);
  }
  const protocols::LoadResult loaded = protocols::LoadProtocol(flags.protocol);
  if (!loaded.ok()) {
    // One line: the first problem (relief protocol check lists them all).
    std::string line = loaded.diagnostics.empty()
                           ? flags.protocol + ": invalid protocol"
                           : loaded.diagnostics.front().ToString();
    if (loaded.diagnostics.size() > 1) {
      line += " (and " + std::to_string(loaded.diagnostics.size() - 1) +
              " more: see relief protocol check)";
    }
    throw UsageError(line);
  }
  const protocols::Protocol& protocol = *loaded.protocol;
  options.session.observer = flags.observer;
  options.session.data_dir = flags.data;
  options.session.software_version = kVersion;
  options.session.command_line = CommandLine();
  options.session.resume = flags.resume;
  if (flags.session > 0) options.session.session = flags.session;
  std::string why;
  if (!options.session.IsValid(&why)) throw UsageError(why);
  if (flags.monitor >= 0) options.monitor = flags.monitor;
  options.windowed = flags.windowed;
  options.allow_unsynced = flags.allow_unsynced;
  options.assume_refresh = flags.assume_refresh;
  options.marker = flags.marker;
  options.photodiode_path = flags.photodiode;
  RequireRenderable(protocol, flags.protocol + ": ");
  return RunExperiment(protocol, options);
}

}  // namespace

Command AddRunCommand(CLI::App& parent) {
  auto flags = std::make_shared<RunFlags>();
  CLI::App* app = parent.add_subcommand(
      "run",
      "Run a protocol with an observer: the full-screen experiment (a sync "
      "test that refuses an unsynced display, vsync, frame-counted "
      "durations, onsets timed after the buffer swap, a per-frame record, "
      "dropped frames logged, gamma or calibration table applied), writing "
      "the session's files under --data");
  app->add_option("PROTOCOL", flags->protocol, "Protocol TOML file")
      ->required();
  app->add_option("--observer", flags->observer,
                  "Observer label, letters and digits (BIDS sub-<ID>)")
      ->required();
  app->add_option("--data", flags->data, "Data folder")->capture_default_str();
  app->add_option("--session", flags->session,
                  "Session number (default: the next free one; with "
                  "--resume, the latest)")
      ->check(CLI::Range(1, 1000000));
  app->add_flag("--resume", flags->resume,
                "Continue the observer's unfinished session where it "
                "stopped (refused if the protocol changed)");
  app->add_flag("--windowed", flags->windowed,
                "A window (the protocol's screen size, else 1280x800) "
                "instead of full screen, for development");
  app->add_option("--monitor", flags->monitor,
                  "Monitor index, 0 = the primary (default: the protocol's "
                  "display.screen)")
      ->check(CLI::Range(0, 63));
  app->add_option("--simulate", flags->simulate,
                  "Answer with an observer model instead of the keyboard, as "
                  "relief simulate --model (e.g. "
                  "psychometric:alpha=0.05,beta=2,realtime=false, or "
                  "contrast:noise=0.02, which judges the stimuli shown); the "
                  "window still runs and draws. Observer simN uses index N, "
                  "others 1");
  app->add_flag("--allow-unsynced", flags->allow_unsynced,
                "Run although the display fails the start-up sync test "
                "(swaps that do not block, a refresh rate off its nominal "
                "value, jittery or missed swaps); every trial row and the "
                "session file then say timing = approximate");
  app->add_flag("--assume-refresh", flags->assume_refresh,
                "Skip the sync test and compute frames at the protocol's "
                "display.refresh_hz (timing = unchecked): for a display known "
                "to run synchronised at that rate");
  app->add_flag("--marker", flags->marker,
                "Draw a photodiode marker in the top-left corner: a square "
                "whose gray level encodes each frame's content (at least 160 "
                "on stimulus frames, at most 143 otherwise; docs/GL.md)");
  app->add_option("--photodiode", flags->photodiode,
                  "Draw the marker, read the window back after every swap "
                  "(from the X server, else the GL front buffer) and write "
                  "each frame's marker level and image hash to this TSV file "
                  "when the run ends (a check of the frame record; slows "
                  "every frame)");
  app->footer(std::string("Keys:\n") + RunnerKeyHelp() +
              "Timing: a sync test at the start (two warm-up swaps, then at "
              "most 0.4 s; relief display-test runs it alone and prints every "
              "figure) measures the refresh rate; every swap goes into the "
              "frame record.\n"
              "Files: DATA/sub-ID/ses-N/beh/ (the trial log, its sidecar, "
              "the session JSON, the trial list, the frame record "
              "_frames.tsv), and DATA kept a BIDS dataset "
              "(dataset_description.json, participants.tsv, README.md, "
              ".bidsignore); see protocols/README.md. relief check-timing "
              "LOG checks the frame record against the log.\n"
              "Exit status: 0 when the session completed or was saved and "
              "quit; 2 for bad input, no display (use xvfb-run or relief "
              "simulate) or a display that fails the sync test; 1 for an "
              "internal failure.");
  return {app, [flags] { return Run(*flags); }};
}

}  // namespace relief::app
