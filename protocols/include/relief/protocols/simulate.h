// Headless simulated sessions (`relief simulate`): the session engine driven
// by a simulated observer on a nominal clock.
//
// Timing columns are computed from the protocol's nominal timing at the
// session's refresh rate, never measured, so that they are deterministic:
// each trial takes fixation + stimulus interval(s) (+ ISI) + the model's
// response time `rt` (or the stimulus duration, if longer) + ITI; breaks and
// instruction screens take no time. With `realtime=false` every wait and the
// response time last one frame. `onset` restarts at 0 in each run.
#ifndef RELIEF_PROTOCOLS_SIMULATE_H_
#define RELIEF_PROTOCOLS_SIMULATE_H_

#include <string>

#include "relief/protocols/observers.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/session.h"

namespace relief::protocols {

struct SimulateOptions {
  /// Where and as whom; `observer_model` is set from the model's text and
  /// `log_sync` to kEveryBlock (the responses can be regenerated).
  SessionOptions session;
  /// The observer index (sim01 is 1) that seeds the responses, >= 1.
  int observer_index = 1;
  /// Measures stimuli for the contrast observer (not owned); may be null for
  /// the psychometric observer.
  StimulusMeasure* measure = nullptr;
  /// Quit the run after this many trials (as Esc + quit would); < 0: run to
  /// the end.
  int stop_after = -1;
  bool IsValid(std::string* why) const;
};

struct SimulateSummary {
  /// Empty on success; else one line. `input_error` tells bad input (exit 2)
  /// from a failure to write the data (exit 1).
  std::string error;
  bool input_error = false;
  /// A resume found the session already complete (`error` says so).
  bool already_complete = false;
  SessionPaths paths;
  int session = 0;
  int run = 0;
  int trials_this_run = 0;
  int trials_total = 0;
  bool completed = false;
};

/// Runs (or resumes) one simulated session of `protocol` with `model`.
SimulateSummary SimulateSession(const Protocol& protocol,
                                const ObserverModel& model,
                                const SimulateOptions& options);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_SIMULATE_H_
