// relief run: the full-screen experiment runner. It drives the display-free
// session engine (relief/protocols/session.h) in a window (app/window.h): a
// sync test at the start measures the refresh rate and refuses a display
// whose swaps are not synchronised to it, every duration is counted in
// frames, stimulus onsets are timed right after the buffer swap that first
// shows them, every swap goes into the per-frame record
// (relief/protocols/frame_record.h), dropped frames are counted per trial,
// the stimuli are rendered by the GL renderer (physical ones by the CPU
// reference) once each and shown through the display's transfer function
// (gamma or calibration table, optional dithering; app/display_program.h),
// and the instruction, break, pause and end screens are drawn with Dear
// ImGui.
#ifndef RELIEF_APP_RUNNER_H_
#define RELIEF_APP_RUNNER_H_

#include <optional>
#include <string>

#include "relief/protocols/observers.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/session.h"

namespace relief::app {

struct RunnerOptions {
  /// Where and as whom (data_dir, observer, session, resume, version); the
  /// runner fills renderer, screen, refresh_hz and observer_model.
  protocols::SessionOptions session;
  /// A window (1280 x 800 or the protocol's screen size, at most the
  /// monitor's) instead of full screen.
  bool windowed = false;
  /// glfwGetMonitors() index; nullopt: the protocol's display.screen.
  std::optional<int> monitor;
  /// Responses from this model instead of the keyboard (the pause key and
  /// closing the window still work).
  std::optional<protocols::ObserverModel> model;
  /// Seeds the model's responses (SimulatedObserverIndex of the observer).
  int observer_index = 1;
  /// Run although the display fails the sync test (timing = approximate).
  /// A simulated observer always runs.
  bool allow_unsynced = false;
  /// Trust the protocol's display.refresh_hz: no sync test (timing =
  /// unchecked).
  bool assume_refresh = false;
  /// Draw the photodiode marker (MarkerLevel of each frame's content) in
  /// the top-left corner.
  bool marker = false;
  /// When set: also draw the marker, read the front buffer back after every
  /// swap and write "frame, level, image" rows to this file at the end of
  /// the run (the marker's level and a hash of every other pixel).
  std::string photodiode_path;
};

/// The keys and screens, for --help and the docs.
const char* RunnerKeyHelp();

/// Runs (or resumes) one session of `protocol` in a window. Returns 0 when
/// the session completed or was saved and quit (pause, then Q; or the
/// window closed). Throws UsageError (exit 2) for input errors: no display
/// or no OpenGL 3.3 context ("use xvfb-run or relief simulate"), a monitor
/// index that does not exist, a display that fails the sync test (without
/// allow_unsynced or a model; nothing is written then), a session that
/// cannot be opened (already exists, nothing to resume, changed protocol),
/// a model the protocol cannot use; std::runtime_error for GL or write
/// failures (exit 1).
int RunExperiment(const protocols::Protocol& protocol,
                  const RunnerOptions& options);

}  // namespace relief::app

#endif  // RELIEF_APP_RUNNER_H_
